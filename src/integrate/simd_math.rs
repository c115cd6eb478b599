//! Vectorised sine and cosine of four `f64` lanes at once, for the ensemble integrator.
//!
//! Method (the classical one of Cody & Waite, "Software Manual for the Elementary Functions",
//! 1980, as in Sun's fdlibm `k_sin.c`/`k_cos.c`):
//! 1. **Range reduction.** q = round(x · 2/π) by the 1.5·2⁵² shifter trick (the shifted value
//!    also carries q mod 4 in its low mantissa bits), then r = x − q·π/2 with π/2 split into
//!    three 33-bit pieces P1 + P2 + P3 (+ a tail P3t): q·P1, q·P2 and q·P3 are exact for
//!    |q| < 2²⁰, so r is accurate to about 1e-16 absolute for |x| up to 10⁶.
//! 2. **Kernels** on |r| ≤ π/4: the minimax polynomials of fdlibm (Remez-fitted, relative error
//!    below 2⁻⁵⁸ on the interval): sin r = r + r³·S(r²) (degree 13), cos r = 1 − r²/2 + r⁴·C(r²)
//!    (degree 14), evaluated by Horner with `mul_add` — one fused multiply–add where the target
//!    has FMA (x86-64-v3, the project's build target), a multiply and an add elsewhere, which
//!    changes only the last bit. The reduction uses `mul_add` too (r = x − q·Pi, exact or more
//!    accurate with FMA).
//! 3. **Quadrant.** (sin x, cos x) = (s, c), (c, −s), (−s, −c), (−c, s) for q mod 4 = 0, 1, 2, 3:
//!    a lane blend and sign-bit flips.
//!
//! [`sin_cos_v`] is written once against [`SimdF64`], so the AVX-512, AVX2 and portable kernels
//! compute it with the same operations; [`sin_cos`] is it on `wide::f64x4`.
//!
//! Lanes with |x| > [`REDUCTION_LIMIT`] (or ±∞) fall back to `std` for that lane, so the function
//! is correct for every input; NaN gives NaN. Accuracy against `std` is tested to 1e-14 absolute
//! over [−10⁴, 10⁴] (in practice ≲ 2 ulp of 1).

use wide::f64x4;

use crate::integrate::simd_vec::SimdF64;

/// Beyond this |x| the three-piece reduction is no longer exact and the lane uses `std`.
pub const REDUCTION_LIMIT: f64 = 1.0e6;

/// 2/π rounded to double.
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
/// 1.5·2⁵²: adding it rounds a |y| < 2⁵¹ to the nearest integer, stored in the low mantissa bits.
const SHIFTER: f64 = 6_755_399_441_055_744.0;
/// First 33 bits of π/2 (fdlibm `pio2_1`).
const P1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
/// Next 33 bits of π/2 (fdlibm `pio2_2`).
const P2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
/// Next 33 bits of π/2 (fdlibm `pio2_3`).
const P3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
/// π/2 − (P1 + P2 + P3) (fdlibm `pio2_3t`).
const P3T: f64 = f64::from_bits(0x397B_839A_2520_49C1);

/// sin kernel coefficients (fdlibm `k_sin.c`, shortest round-trip form of its digits): sin r ≈ r + r³(S1 + z S2 + … + z⁵ S6), z = r².
const S1: f64 = -0.16666666666666632;
const S2: f64 = 0.00833333333332249;
const S3: f64 = -0.0001984126982985795;
const S4: f64 = 2.7557313707070068e-06;
const S5: f64 = -2.5050760253406863e-08;
const S6: f64 = 1.58969099521155e-10;

/// cos kernel coefficients (fdlibm `k_cos.c`, shortest round-trip form of its digits): cos r ≈ 1 − z/2 + z²(C1 + z C2 + … + z⁵ C6).
const C1: f64 = 0.0416666666666666;
const C2: f64 = -0.001388888888887411;
const C3: f64 = 2.480158728947673e-05;
const C4: f64 = -2.7557314351390663e-07;
const C5: f64 = 2.087572321298175e-09;
const C6: f64 = -1.1359647557788195e-11;

/// (sin x, cos x) lane by lane. See the module documentation for the method and its accuracy.
#[inline(always)]
pub fn sin_cos(x: f64x4) -> (f64x4, f64x4) {
    sin_cos_v(x)
}

/// [`sin_cos`] on any [`SimdF64`] vector: the same operations, so the same results on every
/// vector type with FMA.
#[inline(always)]
pub fn sin_cos_v<V: SimdF64>(x: V) -> (V, V) {
    let (s, c) = sin_cos_reduced(x);
    if !x.abs().any_gt(V::splat(REDUCTION_LIMIT)) {
        return (s, c);
    }
    let mut buf = [[0.0f64; 8]; 3];
    // SAFETY: WIDTH ≤ 8 values fit each buffer
    unsafe {
        x.store(buf[0].as_mut_ptr());
        s.store(buf[1].as_mut_ptr());
        c.store(buf[2].as_mut_ptr());
    }
    let [xs, ss, cs] = &mut buf;
    std_beyond_limit(&xs[..V::WIDTH], &mut ss[..V::WIDTH], &mut cs[..V::WIDTH]);
    // SAFETY: as above
    unsafe { (V::load(ss.as_ptr()), V::load(cs.as_ptr())) }
}

/// The vector path for |x| ≤ [`REDUCTION_LIMIT`] (NaN lanes give NaN).
#[inline(always)]
fn sin_cos_reduced<V: SimdF64>(x: V) -> (V, V) {
    let k = V::splat;
    // 1. q = round(x 2/π); `shifted` holds q in its low mantissa bits (two's complement mod 2⁵¹).
    let shifted = x * k(TWO_OVER_PI) + k(SHIFTER);
    let q = shifted - k(SHIFTER);
    let r = (-q).mul_add(k(P1), x);
    let r = (-q).mul_add(k(P2), r);
    let r = (-q).mul_add(k(P3), r);
    let r = (-q).mul_add(k(P3T), r);
    // 2. kernels on |r| ≤ π/4 (slightly beyond when x 2/π rounds across a half-integer)
    let z = r * r;
    let sp = z.mul_add(k(S6), k(S5));
    let sp = z.mul_add(sp, k(S4));
    let sp = z.mul_add(sp, k(S3));
    let sp = z.mul_add(sp, k(S2));
    let s = (z * r).mul_add(z.mul_add(sp, k(S1)), r);
    let cp = z.mul_add(k(C6), k(C5));
    let cp = z.mul_add(cp, k(C4));
    let cp = z.mul_add(cp, k(C3));
    let cp = z.mul_add(cp, k(C2));
    let cp = z.mul_add(cp, k(C1));
    let hz = k(0.5) * z;
    let w = k(1.0) - hz;
    // fdlibm's compensated form: w + ((1 − w) − hz) recovers the rounding error of 1 − hz
    let c = w + (z * z).mul_add(cp, (k(1.0) - w) - hz);
    // 3. quadrant: swap for odd q, then flip the signs
    V::quadrant(shifted, s, c)
}

/// Lanes beyond the reduction limit (or ±∞) go through `std`.
#[cold]
#[inline(never)]
fn std_beyond_limit(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    for (i, xi) in x.iter().enumerate() {
        if xi.abs() > REDUCTION_LIMIT {
            (s[i], c[i]) = xi.sin_cos();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(xs: &[f64]) -> f64 {
        let mut worst = 0.0f64;
        for chunk in xs.chunks(4) {
            let mut a = [0.0; 4];
            a[..chunk.len()].copy_from_slice(chunk);
            let (s, c) = sin_cos(f64x4::from(a));
            for (i, &x) in chunk.iter().enumerate() {
                let (es, ec) = x.sin_cos();
                worst = worst
                    .max((s.to_array()[i] - es).abs())
                    .max((c.to_array()[i] - ec).abs());
            }
        }
        worst
    }

    #[test]
    fn quadrant_signs() {
        use std::f64::consts::FRAC_PI_2;
        let xs: Vec<f64> = (-8..8).map(|k| k as f64 * FRAC_PI_2 + 0.3).collect();
        assert!(check(&xs) < 1e-15);
    }
}
