//! The arithmetic that generated code is written in, and the choice of it at run time.
//!
//! `gait_model!` emits each function body once, generic over [`Arith`], and instantiates it
//! twice: with [`Portable`] (plain IEEE multiplications and additions, the same on every CPU)
//! and, on x86-64, with [`Fused`] inside a function compiled for AVX2 and FMA, where each
//! product that feeds a single sum becomes one fused multiply-add and the sines and cosines run
//! four to a register ([`crate::trig::x86::sin_cos`]). The generated method calls the fused
//! version when [`fused_available`] says the CPU has the features.
//!
//! The two give the same values to round-off (a fused multiply-add rounds once instead of
//! twice). [`force_portable`] selects the portable code everywhere, for results that are
//! bit-identical across machines.
//!
//! The fused code of the derivative functions also runs on *lanes* ([`Arith::Lanes`]): four
//! `f64`, the derivatives of one quantity along four joints, in one AVX2 register
//! ([`simd::F64x4`]) for [`Fused`] and an array for [`Portable`]. A lane value can only be made
//! with an [`Arith::Simd`] token, which [`Fused`] gets by checking the CPU, so holding one proves
//! that its instructions can run.

use core::sync::atomic::{AtomicU8, Ordering};

/// Operations of generated code whose rounding may differ between CPUs.
pub trait Arith {
    /// `a * b + c`.
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
    /// `a * b - c`.
    fn mul_sub(a: f64, b: f64, c: f64) -> f64;
    /// `c - a * b`.
    fn neg_mul_add(a: f64, b: f64, c: f64) -> f64;
    /// The sines and cosines of several angles ([`crate::trig::sin_cos`]).
    fn sin_cos<const K: usize>(x: [f64; K]) -> [(f64, f64); K];

    /// Proof that the lane operations may run on this CPU: a zero-sized token, obtained once per
    /// function body. ([`Fused`] checks for AVX2 and FMA and panics without them; the generated
    /// code only reaches it after [`fused_available`] said yes.)
    type Simd: Copy;
    /// Four `f64` lanes: a Jacobian row of generated code, the derivatives of one quantity
    /// along four inputs, carried together (one register with AVX2).
    type Lanes: Copy;
    /// The token of [`Arith::Simd`].
    fn simd() -> Self::Simd;
    /// The lanes `x` (constant seeds of the derivative sweeps).
    fn lanes(simd: Self::Simd, x: [f64; 4]) -> Self::Lanes;
    /// The lanes as an array.
    fn to_array(a: Self::Lanes) -> [f64; 4];
    /// `a + b`, lane by lane.
    fn l_add(a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// `a - b`, lane by lane.
    fn l_sub(a: Self::Lanes, b: Self::Lanes) -> Self::Lanes;
    /// `-a`, lane by lane.
    fn l_neg(a: Self::Lanes) -> Self::Lanes;
    /// `a * s`, every lane times the scalar `s`.
    fn l_mul(a: Self::Lanes, s: f64) -> Self::Lanes;
    /// `a * s + c`.
    fn l_mul_add(a: Self::Lanes, s: f64, c: Self::Lanes) -> Self::Lanes;
    /// `a * s - c`.
    fn l_mul_sub(a: Self::Lanes, s: f64, c: Self::Lanes) -> Self::Lanes;
    /// `c - a * s`.
    fn l_neg_mul_add(a: Self::Lanes, s: f64, c: Self::Lanes) -> Self::Lanes;
}

/// Lane by lane on arrays: `f` on each lane of `a` (and `b`).
#[inline(always)]
fn zip4(a: [f64; 4], b: [f64; 4], f: impl Fn(f64, f64) -> f64) -> [f64; 4] {
    [f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])]
}

/// Plain IEEE arithmetic: every product and sum rounded on its own.
#[derive(Clone, Copy, Debug)]
pub enum Portable {}

/// Fused multiply-adds and the AVX2 sines and cosines. Correct on any CPU (`f64::mul_add` and
/// the sine kernel fall back to software), fast only in code compiled for FMA.
#[derive(Clone, Copy, Debug)]
pub enum Fused {}

impl Arith for Portable {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
    #[inline(always)]
    fn mul_sub(a: f64, b: f64, c: f64) -> f64 {
        a * b - c
    }
    #[inline(always)]
    fn neg_mul_add(a: f64, b: f64, c: f64) -> f64 {
        c - a * b
    }
    #[inline(always)]
    fn sin_cos<const K: usize>(x: [f64; K]) -> [(f64, f64); K] {
        crate::trig::sin_cos(x)
    }

    type Simd = ();
    type Lanes = [f64; 4];
    #[inline(always)]
    fn simd() {}
    #[inline(always)]
    fn lanes(_: (), x: [f64; 4]) -> [f64; 4] {
        x
    }
    #[inline(always)]
    fn to_array(a: [f64; 4]) -> [f64; 4] {
        a
    }
    #[inline(always)]
    fn l_add(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        zip4(a, b, |x, y| x + y)
    }
    #[inline(always)]
    fn l_sub(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        zip4(a, b, |x, y| x - y)
    }
    #[inline(always)]
    fn l_neg(a: [f64; 4]) -> [f64; 4] {
        a.map(|x| -x)
    }
    #[inline(always)]
    fn l_mul(a: [f64; 4], s: f64) -> [f64; 4] {
        a.map(|x| x * s)
    }
    #[inline(always)]
    fn l_mul_add(a: [f64; 4], s: f64, c: [f64; 4]) -> [f64; 4] {
        zip4(a, c, |x, z| x * s + z)
    }
    #[inline(always)]
    fn l_mul_sub(a: [f64; 4], s: f64, c: [f64; 4]) -> [f64; 4] {
        zip4(a, c, |x, z| x * s - z)
    }
    #[inline(always)]
    fn l_neg_mul_add(a: [f64; 4], s: f64, c: [f64; 4]) -> [f64; 4] {
        zip4(a, c, |x, z| z - x * s)
    }
}

impl Arith for Fused {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        crate::float::mul_add(a, b, c)
    }
    #[inline(always)]
    fn mul_sub(a: f64, b: f64, c: f64) -> f64 {
        crate::float::mul_add(a, b, -c)
    }
    #[inline(always)]
    fn neg_mul_add(a: f64, b: f64, c: f64) -> f64 {
        crate::float::mul_add(-a, b, c)
    }
    #[inline(always)]
    fn sin_cos<const K: usize>(x: [f64; K]) -> [(f64, f64); K] {
        #[cfg(target_arch = "x86_64")]
        if fused_available() {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe { crate::trig::x86::sin_cos(x) };
        }
        crate::trig::sin_cos(x)
    }

    type Simd = simd::Token;
    type Lanes = simd::F64x4;
    #[inline(always)]
    fn simd() -> simd::Token {
        simd::Token::detect()
    }
    #[inline(always)]
    fn lanes(t: simd::Token, x: [f64; 4]) -> simd::F64x4 {
        simd::F64x4::new(t, x)
    }
    #[inline(always)]
    fn to_array(a: simd::F64x4) -> [f64; 4] {
        a.to_array()
    }
    #[inline(always)]
    fn l_add(a: simd::F64x4, b: simd::F64x4) -> simd::F64x4 {
        a + b
    }
    #[inline(always)]
    fn l_sub(a: simd::F64x4, b: simd::F64x4) -> simd::F64x4 {
        a - b
    }
    #[inline(always)]
    fn l_neg(a: simd::F64x4) -> simd::F64x4 {
        -a
    }
    #[inline(always)]
    fn l_mul(a: simd::F64x4, s: f64) -> simd::F64x4 {
        a * s
    }
    #[inline(always)]
    fn l_mul_add(a: simd::F64x4, s: f64, c: simd::F64x4) -> simd::F64x4 {
        a.mul_add(s, c)
    }
    #[inline(always)]
    fn l_mul_sub(a: simd::F64x4, s: f64, c: simd::F64x4) -> simd::F64x4 {
        a.mul_sub(s, c)
    }
    #[inline(always)]
    fn l_neg_mul_add(a: simd::F64x4, s: f64, c: simd::F64x4) -> simd::F64x4 {
        a.neg_mul_add(s, c)
    }
}

/// The lanes of [`Fused`] on x86-64: AVX2 registers.
#[cfg(target_arch = "x86_64")]
pub mod simd {
    use core::arch::x86_64::*;

    /// Proof that this CPU has AVX2 and FMA: only [`Token::detect`] makes one, after checking.
    #[derive(Clone, Copy, Debug)]
    pub struct Token(());

    impl Token {
        /// Checks the CPU (two cached loads).
        ///
        /// # Panics
        /// Without AVX2 and FMA. Generated code only gets here after
        /// [`super::fused_available`] said yes.
        #[inline(always)]
        pub fn detect() -> Token {
            assert!(
                crate::arith::cpu_has_avx2_fma(),
                "gaitgen::arith::Fused lanes need a CPU with AVX2 and FMA"
            );
            Token(())
        }
    }

    /// Four `f64` in one AVX register. Made only from a [`Token`], so holding one proves the
    /// CPU can run the instructions of its operations. They are written to be inlined into
    /// functions compiled with `target_feature(enable = "avx2,fma")`, as generated code is.
    #[derive(Clone, Copy, Debug)]
    pub struct F64x4(__m256d);

    // SAFETY (every `unsafe` below): an `F64x4` exists only if a `Token` was made, which
    // checked that the CPU has AVX2 and FMA; the intrinsics need nothing else.
    impl F64x4 {
        /// The lanes `x`.
        #[inline(always)]
        pub fn new(_: Token, x: [f64; 4]) -> F64x4 {
            F64x4(unsafe { _mm256_loadu_pd(x.as_ptr()) })
        }
        /// The lanes as an array.
        #[inline(always)]
        pub fn to_array(self) -> [f64; 4] {
            let mut out = [0.0; 4];
            unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
            out
        }
        /// `self * s + c`, rounded once.
        #[inline(always)]
        pub fn mul_add(self, s: f64, c: F64x4) -> F64x4 {
            F64x4(unsafe { _mm256_fmadd_pd(self.0, _mm256_set1_pd(s), c.0) })
        }
        /// `self * s - c`, rounded once.
        #[inline(always)]
        pub fn mul_sub(self, s: f64, c: F64x4) -> F64x4 {
            F64x4(unsafe { _mm256_fmsub_pd(self.0, _mm256_set1_pd(s), c.0) })
        }
        /// `c - self * s`, rounded once.
        #[inline(always)]
        pub fn neg_mul_add(self, s: f64, c: F64x4) -> F64x4 {
            F64x4(unsafe { _mm256_fnmadd_pd(self.0, _mm256_set1_pd(s), c.0) })
        }
    }

    impl core::ops::Add for F64x4 {
        type Output = F64x4;
        #[inline(always)]
        fn add(self, b: F64x4) -> F64x4 {
            F64x4(unsafe { _mm256_add_pd(self.0, b.0) })
        }
    }

    impl core::ops::Sub for F64x4 {
        type Output = F64x4;
        #[inline(always)]
        fn sub(self, b: F64x4) -> F64x4 {
            F64x4(unsafe { _mm256_sub_pd(self.0, b.0) })
        }
    }

    impl core::ops::Neg for F64x4 {
        type Output = F64x4;
        #[inline(always)]
        fn neg(self) -> F64x4 {
            F64x4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl core::ops::Mul<f64> for F64x4 {
        type Output = F64x4;
        #[inline(always)]
        fn mul(self, s: f64) -> F64x4 {
            F64x4(unsafe { _mm256_mul_pd(self.0, _mm256_set1_pd(s)) })
        }
    }
}

/// The lanes of [`Fused`] off x86-64: arrays, with fused multiply-adds lane by lane.
#[cfg(not(target_arch = "x86_64"))]
pub mod simd {
    /// The lane token; every CPU can run the portable lanes.
    #[derive(Clone, Copy, Debug)]
    pub struct Token(());

    impl Token {
        /// The token.
        #[inline(always)]
        pub fn detect() -> Token {
            Token(())
        }
    }

    /// Four `f64` lanes.
    #[derive(Clone, Copy, Debug)]
    pub struct F64x4([f64; 4]);

    impl F64x4 {
        /// The lanes `x`.
        #[inline(always)]
        pub fn new(_: Token, x: [f64; 4]) -> F64x4 {
            F64x4(x)
        }
        /// The lanes as an array.
        #[inline(always)]
        pub fn to_array(self) -> [f64; 4] {
            self.0
        }
        /// `self * s + c`, rounded once.
        #[inline(always)]
        pub fn mul_add(self, s: f64, c: F64x4) -> F64x4 {
            F64x4(super::zip4(self.0, c.0, |x, z| {
                crate::float::mul_add(x, s, z)
            }))
        }
        /// `self * s - c`, rounded once.
        #[inline(always)]
        pub fn mul_sub(self, s: f64, c: F64x4) -> F64x4 {
            F64x4(super::zip4(self.0, c.0, |x, z| {
                crate::float::mul_add(x, s, -z)
            }))
        }
        /// `c - self * s`, rounded once.
        #[inline(always)]
        pub fn neg_mul_add(self, s: f64, c: F64x4) -> F64x4 {
            F64x4(super::zip4(self.0, c.0, |x, z| {
                crate::float::mul_add(-x, s, z)
            }))
        }
    }

    impl core::ops::Add for F64x4 {
        type Output = F64x4;
        #[inline(always)]
        fn add(self, b: F64x4) -> F64x4 {
            F64x4(super::zip4(self.0, b.0, |x, y| x + y))
        }
    }

    impl core::ops::Sub for F64x4 {
        type Output = F64x4;
        #[inline(always)]
        fn sub(self, b: F64x4) -> F64x4 {
            F64x4(super::zip4(self.0, b.0, |x, y| x - y))
        }
    }

    impl core::ops::Neg for F64x4 {
        type Output = F64x4;
        #[inline(always)]
        fn neg(self) -> F64x4 {
            F64x4(self.0.map(|x| -x))
        }
    }

    impl core::ops::Mul<f64> for F64x4 {
        type Output = F64x4;
        #[inline(always)]
        fn mul(self, s: f64) -> F64x4 {
            F64x4(self.0.map(|x| x * s))
        }
    }
}

/// The choice, made once: 0 undecided, 1 portable, 2 fused.
static CHOICE: AtomicU8 = AtomicU8::new(0);

/// Whether the [`Fused`] code runs: an x86-64 CPU with AVX2 and FMA, and [`force_portable`]
/// not set. One relaxed load after the first call, which asks the CPU.
#[inline]
pub fn fused_available() -> bool {
    match CHOICE.load(Ordering::Relaxed) {
        2 => true,
        1 => false,
        _ => decide(),
    }
}

#[cold]
fn decide() -> bool {
    let fused = cpu_has_avx2_fma();
    CHOICE.store(if fused { 2 } else { 1 }, Ordering::Relaxed);
    fused
}

/// Whether this CPU runs AVX2 and FMA instructions: asked at run time with `std`, known from
/// the target's features without it (where no run-time detection exists).
#[inline]
pub fn cpu_has_avx2_fma() -> bool {
    #[cfg(all(target_arch = "x86_64", feature = "std"))]
    return std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
    #[cfg(not(all(target_arch = "x86_64", feature = "std")))]
    return cfg!(all(
        target_arch = "x86_64",
        target_feature = "avx2",
        target_feature = "fma"
    ));
}

/// Runs the [`Portable`] code from now on (`true`) or lets the CPU decide again (`false`),
/// process-wide (set it before starting threads that evaluate models): for results
/// bit-identical across machines, and for testing both versions.
pub fn force_portable(on: bool) {
    CHOICE.store(if on { 1 } else { 0 }, Ordering::Relaxed);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn portable_and_fused_agree_to_round_off() {
        let (a, b, c) = (0.1, 3.0, -0.3);
        assert_eq!(Portable::mul_add(a, b, c), a * b + c);
        assert_eq!(Portable::mul_sub(a, b, c), a * b - c);
        assert_eq!(Portable::neg_mul_add(a, b, c), c - a * b);
        assert_eq!(Fused::mul_add(a, b, c), a.mul_add(b, c));
        // 0.1 * 3 - 0.3 is 5.55e-17 rounded twice, 1.67e-17 (the exact residue) fused.
        assert!((Fused::mul_add(a, b, c) - Portable::mul_add(a, b, c)).abs() < 1e-16);
        assert_eq!(Fused::mul_sub(a, b, -c), Fused::mul_add(a, b, c));
        assert_eq!(Fused::neg_mul_add(-a, b, c), Fused::mul_add(a, b, c));
        let x = [0.3, -2.0, 7.5];
        for (f, p) in Fused::sin_cos(x).iter().zip(Portable::sin_cos(x)) {
            assert!((f.0 - p.0).abs() <= 4.0 * f64::EPSILON);
            assert!((f.1 - p.1).abs() <= 4.0 * f64::EPSILON);
        }
    }

    #[test]
    fn lane_operations_are_lanewise_scalar_operations() {
        let (a, b, s) = ([0.1, -2.0, 3.5, 1e-3], [0.7, 0.25, -1.5, 4.0], 3.0);
        let p = |f: fn(f64, f64) -> f64| zip4(a, b, f);
        Portable::simd();
        let (la, lb) = (Portable::lanes((), a), Portable::lanes((), b));
        assert_eq!(Portable::to_array(Portable::l_add(la, lb)), p(|x, y| x + y));
        assert_eq!(Portable::to_array(Portable::l_sub(la, lb)), p(|x, y| x - y));
        assert_eq!(Portable::to_array(Portable::l_neg(la)), a.map(|x| -x));
        assert_eq!(Portable::to_array(Portable::l_mul(la, s)), a.map(|x| x * s));
        let fma = Portable::to_array(Portable::l_mul_add(la, s, lb));
        assert_eq!(fma, p(|x, y| x * 3.0 + y));
        let fms = Portable::to_array(Portable::l_mul_sub(la, s, lb));
        assert_eq!(fms, p(|x, y| x * 3.0 - y));
        let fnma = Portable::to_array(Portable::l_neg_mul_add(la, s, lb));
        assert_eq!(fnma, p(|x, y| y - x * 3.0));
        #[cfg(target_arch = "x86_64")]
        if !cpu_has_avx2_fma() {
            return; // no AVX2 lanes to test on this CPU
        }
        let t = Fused::simd();
        let (fa, fb) = (Fused::lanes(t, a), Fused::lanes(t, b));
        assert_eq!(Fused::to_array(Fused::l_add(fa, fb)), p(|x, y| x + y));
        assert_eq!(Fused::to_array(Fused::l_sub(fa, fb)), p(|x, y| x - y));
        assert_eq!(Fused::to_array(Fused::l_neg(fa)), a.map(|x| -x));
        assert_eq!(Fused::to_array(Fused::l_mul(fa, s)), a.map(|x| x * s));
        // Rounded once, as `f64::mul_add`.
        let fma = Fused::to_array(Fused::l_mul_add(fa, s, fb));
        assert_eq!(fma, p(|x, y| x.mul_add(3.0, y)));
        let fms = Fused::to_array(Fused::l_mul_sub(fa, s, fb));
        assert_eq!(fms, p(|x, y| x.mul_add(3.0, -y)));
        let fnma = Fused::to_array(Fused::l_neg_mul_add(fa, s, fb));
        assert_eq!(fnma, p(|x, y| (-x).mul_add(3.0, y)));
    }
}
