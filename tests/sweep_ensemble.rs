//! The SIMD ensemble integrator against the scalar RK4 on the same grid: 1e-9 on regular orbits
//! over the whole run, the first 20 periods on chaotic ones, for every kind of parameter that can
//! differ between lanes (γ, η — hence the step size —, d, c, ρ) and a non-periodic drive.

use pendulab::analysis::bench_sweep::{bench_params, BENCH_X0};
use pendulab::integrate::ensemble::{ensemble_section_points, Ensemble, LANES};
use pendulab::integrate::{Rk4, Section, Trajectory};
use pendulab::model::{Model, Params};

/// Largest deviation of ensemble section points from scalar RK4 ones over `periods` periods.
fn max_deviation(
    models: &[Model],
    x0: [f64; 2],
    section: Section,
    n: usize,
    periods: usize,
) -> f64 {
    let x0s = vec![x0; models.len()];
    let ens = ensemble_section_points(models, &x0s, section, n, 0.0, 0, periods).unwrap();
    let mut worst = 0.0f64;
    for (m, pts) in models.iter().zip(ens) {
        let pts = pts.unwrap();
        let mut t = Trajectory::new(Rk4::new(*m, section, n, 0.0), x0);
        for p in pts {
            let q = t.advance_period().unwrap();
            worst = worst.max((p[0] - q[0]).abs()).max((p[1] - q[1]).abs());
        }
    }
    worst
}

#[test]
fn regular_orbits_match_scalar_rk4_to_1e9() {
    // γ = 1.80, 1.81, …, 1.90 of the benchmark model settle on period-1/period-2 orbits (each
    // repeated, to fill more than one batch at several lane positions)
    let models: Vec<Model> = (0..LANES + 3)
        .map(|i| Model::new(bench_params(1.80 + 0.01 * (i % 11) as f64)).unwrap())
        .collect();
    let dev = max_deviation(&models, BENCH_X0, Section::Eta, 100, 400);
    assert!(dev < 1e-9, "deviation {dev:e}");
}

#[test]
fn chaotic_orbits_match_for_20_periods() {
    let models: Vec<Model> = [2.6, 2.7, 2.8, 3.0]
        .iter()
        .map(|&g| Model::new(bench_params(g)).unwrap())
        .collect();
    // rounding-level differences (sin/cos ≲ 2 ulp) grow like e^(λ1 τ), λ1 ≈ 0.3: about 1e8 over
    // 20 periods (τ = 20π), so the orbits agree to 1e-6 there and separate later, as they must
    let dev = max_deviation(&models, BENCH_X0, Section::Eta, 100, 20);
    assert!(dev < 1e-6, "deviation {dev:e}");
    let later = max_deviation(&models, BENCH_X0, Section::Eta, 100, 200);
    assert!(
        later > 1e-3,
        "chaotic orbits cannot stay together: {later:e}"
    );
}

#[test]
fn lanes_may_differ_in_any_parameter_and_drive_may_be_aperiodic() {
    let base = bench_params(1.3);
    let vary: [(&str, f64); 6] = [
        ("eta", 2.3),
        ("d", 0.35),
        ("c", 0.5),
        ("rho", 0.9),
        ("gamma", 0.4),
        ("j23", 0.1),
    ];
    let models: Vec<Model> = vary
        .iter()
        .map(|&(name, value)| {
            let mut p: Params = base;
            *p.get_mut(name).unwrap() = value;
            Model::new(p).unwrap()
        })
        .collect();
    let dev = max_deviation(&models, [0.4, 0.1], Section::Eta, 64, 60);
    assert!(dev < 1e-9, "deviation {dev:e}");
    // η_s ≠ η: the drive is not periodic in Ts, the ensemble refills its table every period
    let mut p = base;
    p.eta_s = 1.37;
    let dev = max_deviation(&[Model::new(p).unwrap()], [0.4, 0.1], Section::Eta, 64, 60);
    assert!(dev < 1e-9, "aperiodic drive: deviation {dev:e}");
}

#[test]
fn divergence_is_reported_per_lane() {
    // a huge vibration amplitude with a coarse grid blows up; the other lane (20 steps a
    // period resolve its speed, |v| h ≤ 1) is untouched
    let wild = Model::new(Params {
        gamma: 1e7,
        ..bench_params(0.0)
    })
    .unwrap();
    let tame = Model::new(bench_params(1.8)).unwrap();
    let mut e = Ensemble::new(&[wild, tame], &[BENCH_X0; 2], Section::Eta, 20, 0.0).unwrap();
    e.skip_periods(50);
    assert!(e.status(0).is_err());
    assert!(e.status(1).is_ok());
    let mut t = Trajectory::new(Rk4::new(tame, Section::Eta, 20, 0.0), BENCH_X0);
    t.skip_periods(50).unwrap();
    let s = e.state(1);
    assert!((s[0] - t.x[0]).abs() < 1e-9 && (s[1] - t.x[1]).abs() < 1e-9);
}

#[test]
fn a_lane_does_not_depend_on_its_batch() {
    // bit-identical results for a value alone or in any position of a full batch: the basis of
    // thread-count independence of the sweeps
    let models: Vec<Model> = (0..LANES)
        .map(|i| Model::new(bench_params(2.0 + 0.07 * i as f64)).unwrap())
        .collect();
    let full = ensemble_section_points(&models, &[BENCH_X0; LANES], Section::Eta, 50, 0.0, 30, 10)
        .unwrap();
    for (i, m) in models.iter().enumerate() {
        let alone =
            ensemble_section_points(&[*m], &[BENCH_X0], Section::Eta, 50, 0.0, 30, 10).unwrap();
        assert_eq!(full[i], alone[0], "lane {i}");
    }
    let mut reversed = models.clone();
    reversed.reverse();
    let rev = ensemble_section_points(&reversed, &[BENCH_X0; LANES], Section::Eta, 50, 0.0, 30, 10)
        .unwrap();
    for i in 0..LANES {
        assert_eq!(full[i], rev[LANES - 1 - i], "lane {i} reversed");
    }
}

#[test]
fn every_vector_kernel_gives_the_same_bits() {
    // AVX-512 (8 lanes per vector) and AVX2 (4) do the same operations, fused multiply–adds in
    // the same places: identical results; the portable kernel agrees to rounding level
    use pendulab::integrate::ensemble::Kernel;
    let models: Vec<Model> = (0..LANES)
        .map(|i| Model::new(bench_params(1.8 + 0.04 * i as f64)).unwrap())
        .collect();
    let run = |kernel: Kernel| {
        let e = Ensemble::new(&models, &[BENCH_X0; LANES], Section::Eta, 100, 0.0).unwrap();
        let mut e = e.with_kernel(kernel).unwrap();
        assert_eq!(e.kernel(), kernel);
        e.skip_periods(10);
        (0..LANES).map(|i| e.state(i)).collect::<Vec<_>>()
    };
    let kernels: Vec<Kernel> = Kernel::ALL
        .into_iter()
        .filter(|k| k.is_available())
        .collect();
    assert_eq!(kernels[0], Kernel::detect());
    let first = run(kernels[0]);
    for &k in &kernels[1..] {
        let other = run(k);
        if k == Kernel::Portable {
            for (a, b) in first.iter().zip(&other) {
                assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
            }
        } else {
            assert_eq!(first, other, "{} vs {}", kernels[0].name(), k.name());
        }
    }
}
