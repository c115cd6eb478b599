//! The vectorised sin/cos against `std`: 1e-14 absolute over [−1e4, 1e4] (dense sampling, the
//! quadrant boundaries, tiny arguments), plus the fallback beyond the reduction
//! limit and non-finite inputs.

use pendulab::integrate::simd_math::{sin_cos, REDUCTION_LIMIT};
use wide::f64x4;

/// Largest |error| of sin and cos over `xs` against std.
fn worst_error(xs: &[f64]) -> (f64, f64) {
    let mut worst = (0.0f64, 0.0f64);
    for chunk in xs.chunks(4) {
        let mut a = [0.0; 4];
        a[..chunk.len()].copy_from_slice(chunk);
        let (s, c) = sin_cos(f64x4::from(a));
        let (s, c) = (s.to_array(), c.to_array());
        for (i, &x) in chunk.iter().enumerate() {
            let (es, ec) = x.sin_cos();
            worst.0 = worst.0.max((s[i] - es).abs());
            worst.1 = worst.1.max((c[i] - ec).abs());
        }
    }
    worst
}

#[test]
fn dense_sampling_of_the_whole_range() {
    // 4 million points over [−1e4, 1e4], with an irrational stride so all phases are visited
    let n = 4_000_000;
    let xs: Vec<f64> = (0..n)
        .map(|i| -1.0e4 + 2.0e4 * ((i as f64 + 0.5) / n as f64) + 1e-3 * (i as f64 * 0.618).sin())
        .collect();
    let (es, ec) = worst_error(&xs);
    eprintln!("[-1e4, 1e4]: largest |error| sin {es:e}, cos {ec:e}");
    assert!(
        es < 1e-14 && ec < 1e-14,
        "sin error {es:e}, cos error {ec:e}"
    );
}

#[test]
fn near_multiples_of_half_pi_and_small_arguments() {
    use std::f64::consts::FRAC_PI_2;
    let mut xs = vec![0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e-8, -1e-8, 1e4, -1e4];
    for k in -6366..=6366 {
        // the boundaries of the quadrants (where q changes) and the zeros of sin and cos
        let centre = k as f64 * FRAC_PI_2;
        for d in [0.0, 1e-12, -1e-12, FRAC_PI_2 / 2.0, -FRAC_PI_2 / 2.0] {
            xs.push(centre + d);
            xs.push(f64::from_bits((centre + d).to_bits() + 1));
        }
    }
    let (es, ec) = worst_error(&xs);
    assert!(
        es < 1e-14 && ec < 1e-14,
        "sin error {es:e}, cos error {ec:e}"
    );
}

#[test]
fn beyond_the_limit_and_non_finite() {
    let big = [REDUCTION_LIMIT * 3.7, -1e12, 1e300, 0.5];
    let (es, ec) = worst_error(&big);
    assert!(
        es < 1e-14 && ec < 1e-14,
        "sin error {es:e}, cos error {ec:e}"
    );
    let (s, c) = sin_cos(f64x4::from([
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1.0,
    ]));
    for i in 0..3 {
        assert!(
            s.to_array()[i].is_nan() && c.to_array()[i].is_nan(),
            "lane {i}"
        );
    }
    assert_eq!(s.to_array()[3], 1.0f64.sin());
}
