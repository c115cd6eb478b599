//! The vector types the SIMD kernels are written against, and the choice among them at run time.
//!
//! [`SimdF64`] is the handful of lane-wise operations the ensemble kernels and the vectorised
//! sin/cos use. It has three implementations with the same results bit for bit (every `mul_add`
//! is one fused multiply–add, every other operation one IEEE operation):
//! - [`Avx512`]: eight lanes in one `__m512d` (AVX-512F);
//! - [`Avx2`]: four lanes in one `__m256d` (AVX2 and FMA);
//! - `wide::f64x4`: the portable fallback (one AVX register when the build targets AVX, two SSE2
//!   registers otherwise; without FMA in the build target its `mul_add` is a multiply and an add,
//!   which changes the last bit of sin/cos).
//!
//! [`Kernel::detect`] picks the widest one the CPU has (`is_x86_feature_detected!`), so one
//! binary runs on any x86-64. The AVX types are only built by code that runs after that check
//! (the `#[target_feature]` entry points of the kernels); their operations are `#[inline(always)]`
//! so that they compile into those entry points as single instructions.

use std::ops::{Add, Mul, Neg, Sub};

use bytemuck::cast;
use wide::{f64x4, u64x4, CmpGe, CmpGt};

/// Lane-wise f64 operations of one SIMD vector of [`SimdF64::WIDTH`] lanes.
pub trait SimdF64:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// Lanes per vector.
    const WIDTH: usize;
    fn splat(x: f64) -> Self;
    /// Load [`Self::WIDTH`] values.
    ///
    /// # Safety
    /// `p` must be valid for reading `WIDTH` f64 (no alignment needed).
    unsafe fn load(p: *const f64) -> Self;
    /// Store [`Self::WIDTH`] values.
    ///
    /// # Safety
    /// `p` must be valid for writing `WIDTH` f64 (no alignment needed).
    unsafe fn store(self, p: *mut f64);
    /// self · m + a, rounded once.
    fn mul_add(self, m: Self, a: Self) -> Self;
    fn abs(self) -> Self;
    /// Lane-wise maximum (a NaN in `o` gives NaN).
    fn max(self, o: Self) -> Self;
    /// Whether any lane of self is greater than the same lane of `o` (false for NaN).
    fn any_gt(self, o: Self) -> bool;
    /// Lane-wise choice: `x` where self ≥ `o`, `y` elsewhere (and where either is NaN).
    fn select_ge(self, o: Self, x: Self, y: Self) -> Self;
    /// The quadrant step of sin/cos: `shifted` holds q in its low mantissa bits, (s, c) are
    /// sin and cos of the reduced argument; returns (sin x, cos x) = (s, c), (c, −s), (−s, −c),
    /// (−c, s) for q mod 4 = 0, 1, 2, 3.
    fn quadrant(shifted: Self, s: Self, c: Self) -> (Self, Self);
}

impl SimdF64 for f64x4 {
    const WIDTH: usize = 4;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        f64x4::splat(x)
    }

    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self {
        f64x4::from(unsafe { p.cast::<[f64; 4]>().read_unaligned() })
    }

    #[inline(always)]
    unsafe fn store(self, p: *mut f64) {
        unsafe { p.cast::<[f64; 4]>().write_unaligned(self.to_array()) }
    }

    #[inline(always)]
    fn mul_add(self, m: Self, a: Self) -> Self {
        f64x4::mul_add(self, m, a)
    }

    #[inline(always)]
    fn abs(self) -> Self {
        f64x4::abs(self)
    }

    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64x4::max(self, o)
    }

    #[inline(always)]
    fn any_gt(self, o: Self) -> bool {
        self.cmp_gt(o).any()
    }

    #[inline(always)]
    fn select_ge(self, o: Self, x: Self, y: Self) -> Self {
        self.cmp_ge(o).blend(x, y)
    }

    #[inline(always)]
    fn quadrant(shifted: Self, s: Self, c: Self) -> (Self, Self) {
        let qbits: u64x4 = cast(shifted);
        let one = u64x4::splat(1);
        let odd: f64x4 = cast((qbits & one).cmp_eq(one));
        // sin is negative in quadrants 2, 3 (bit 1 of q); cos in quadrants 1, 2 (bit 1 of q + 1)
        let sin_sign: f64x4 = cast((qbits & u64x4::splat(2)) << 62);
        let cos_sign: f64x4 = cast(((qbits + one) & u64x4::splat(2)) << 62);
        (odd.blend(c, s) ^ sin_sign, odd.blend(s, c) ^ cos_sign)
    }
}

#[cfg(target_arch = "x86_64")]
pub use x86::{Avx2, Avx512};

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;
    use std::ops::{Add, Mul, Neg, Sub};

    use super::SimdF64;

    /// Four lanes in an AVX register (needs AVX2 and FMA; built only after the CPU check).
    #[derive(Debug, Clone, Copy)]
    pub struct Avx2(__m256d);

    /// Eight lanes in an AVX-512 register (needs AVX-512F; built only after the CPU check).
    #[derive(Debug, Clone, Copy)]
    pub struct Avx512(__m512d);

    /// The four arithmetic operators of one vector type by its intrinsics.
    macro_rules! ops {
        ($t:ident, $add:ident, $sub:ident, $mul:ident, |$x:ident| $neg:expr) => {
            impl Add for $t {
                type Output = $t;
                #[inline(always)]
                fn add(self, o: $t) -> $t {
                    $t(unsafe { $add(self.0, o.0) })
                }
            }
            impl Sub for $t {
                type Output = $t;
                #[inline(always)]
                fn sub(self, o: $t) -> $t {
                    $t(unsafe { $sub(self.0, o.0) })
                }
            }
            impl Mul for $t {
                type Output = $t;
                #[inline(always)]
                fn mul(self, o: $t) -> $t {
                    $t(unsafe { $mul(self.0, o.0) })
                }
            }
            impl Neg for $t {
                type Output = $t;
                #[inline(always)]
                fn neg(self) -> $t {
                    let $x = self;
                    $neg
                }
            }
        };
    }

    ops!(Avx2, _mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd, |x| Avx2(
        unsafe { _mm256_xor_pd(x.0, _mm256_set1_pd(-0.0)) }
    ));
    ops!(Avx512, _mm512_add_pd, _mm512_sub_pd, _mm512_mul_pd, |x| {
        Avx512(unsafe {
            _mm512_castsi512_pd(_mm512_xor_si512(
                _mm512_castpd_si512(x.0),
                _mm512_set1_epi64(i64::MIN),
            ))
        })
    });

    impl SimdF64 for Avx2 {
        const WIDTH: usize = 4;

        #[inline(always)]
        fn splat(x: f64) -> Self {
            Avx2(unsafe { _mm256_set1_pd(x) })
        }

        #[inline(always)]
        unsafe fn load(p: *const f64) -> Self {
            Avx2(unsafe { _mm256_loadu_pd(p) })
        }

        #[inline(always)]
        unsafe fn store(self, p: *mut f64) {
            unsafe { _mm256_storeu_pd(p, self.0) }
        }

        #[inline(always)]
        fn mul_add(self, m: Self, a: Self) -> Self {
            Avx2(unsafe { _mm256_fmadd_pd(self.0, m.0, a.0) })
        }

        #[inline(always)]
        fn abs(self) -> Self {
            Avx2(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }

        #[inline(always)]
        fn max(self, o: Self) -> Self {
            Avx2(unsafe { _mm256_max_pd(self.0, o.0) })
        }

        #[inline(always)]
        fn any_gt(self, o: Self) -> bool {
            unsafe { _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0)) != 0 }
        }

        #[inline(always)]
        fn select_ge(self, o: Self, x: Self, y: Self) -> Self {
            unsafe {
                let ge = _mm256_cmp_pd::<_CMP_GE_OQ>(self.0, o.0);
                Avx2(_mm256_blendv_pd(y.0, x.0, ge))
            }
        }

        #[inline(always)]
        fn quadrant(shifted: Self, s: Self, c: Self) -> (Self, Self) {
            unsafe {
                let q = _mm256_castpd_si256(shifted.0);
                // bit 0 of q into the sign bit: the blend mask of the odd quadrants
                let odd = _mm256_castsi256_pd(_mm256_slli_epi64::<63>(q));
                let two = _mm256_set1_epi64x(2);
                let sin_sign = _mm256_slli_epi64::<62>(_mm256_and_si256(q, two));
                let q1 = _mm256_add_epi64(q, _mm256_set1_epi64x(1));
                let cos_sign = _mm256_slli_epi64::<62>(_mm256_and_si256(q1, two));
                (
                    Avx2(_mm256_xor_pd(
                        _mm256_blendv_pd(s.0, c.0, odd),
                        _mm256_castsi256_pd(sin_sign),
                    )),
                    Avx2(_mm256_xor_pd(
                        _mm256_blendv_pd(c.0, s.0, odd),
                        _mm256_castsi256_pd(cos_sign),
                    )),
                )
            }
        }
    }

    impl SimdF64 for Avx512 {
        const WIDTH: usize = 8;

        #[inline(always)]
        fn splat(x: f64) -> Self {
            Avx512(unsafe { _mm512_set1_pd(x) })
        }

        #[inline(always)]
        unsafe fn load(p: *const f64) -> Self {
            Avx512(unsafe { _mm512_loadu_pd(p) })
        }

        #[inline(always)]
        unsafe fn store(self, p: *mut f64) {
            unsafe { _mm512_storeu_pd(p, self.0) }
        }

        #[inline(always)]
        fn mul_add(self, m: Self, a: Self) -> Self {
            Avx512(unsafe { _mm512_fmadd_pd(self.0, m.0, a.0) })
        }

        #[inline(always)]
        fn abs(self) -> Self {
            Avx512(unsafe { _mm512_abs_pd(self.0) })
        }

        #[inline(always)]
        fn max(self, o: Self) -> Self {
            Avx512(unsafe { _mm512_max_pd(self.0, o.0) })
        }

        #[inline(always)]
        fn any_gt(self, o: Self) -> bool {
            unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0) != 0 }
        }

        #[inline(always)]
        fn select_ge(self, o: Self, x: Self, y: Self) -> Self {
            unsafe {
                let ge = _mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.0, o.0);
                Avx512(_mm512_mask_blend_pd(ge, y.0, x.0))
            }
        }

        #[inline(always)]
        fn quadrant(shifted: Self, s: Self, c: Self) -> (Self, Self) {
            unsafe {
                let q = _mm512_castpd_si512(shifted.0);
                let odd = _mm512_test_epi64_mask(q, _mm512_set1_epi64(1));
                let two = _mm512_set1_epi64(2);
                let sin_sign = _mm512_slli_epi64::<62>(_mm512_and_si512(q, two));
                let q1 = _mm512_add_epi64(q, _mm512_set1_epi64(1));
                let cos_sign = _mm512_slli_epi64::<62>(_mm512_and_si512(q1, two));
                let flip = |x: __m512d, sign: __m512i| {
                    _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(x), sign))
                };
                (
                    Avx512(flip(_mm512_mask_blend_pd(odd, s.0, c.0), sin_sign)),
                    Avx512(flip(_mm512_mask_blend_pd(odd, c.0, s.0), cos_sign)),
                )
            }
        }
    }
}

/// Which vector type the kernels run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kernel {
    /// 8-lane AVX-512F vectors.
    Avx512,
    /// 4-lane AVX2 + FMA vectors.
    Avx2,
    /// `wide::f64x4`, whatever the build target gives.
    Portable,
}

impl Kernel {
    /// Every kernel, widest first.
    pub const ALL: [Kernel; 3] = [Kernel::Avx512, Kernel::Avx2, Kernel::Portable];

    /// Whether this CPU can run the kernel.
    pub fn is_available(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"),
            #[cfg(not(target_arch = "x86_64"))]
            Kernel::Avx512 | Kernel::Avx2 => false,
            Kernel::Portable => true,
        }
    }

    /// The widest kernel this CPU runs.
    pub fn detect() -> Kernel {
        Kernel::ALL
            .into_iter()
            .find(|k| k.is_available())
            .unwrap_or(Kernel::Portable)
    }

    /// Its name, as the benchmark prints it.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Avx512 => "avx512",
            Kernel::Avx2 => "avx2",
            Kernel::Portable => "portable",
        }
    }
}
