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

use std::sync::atomic::{AtomicU8, Ordering};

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
}

impl Arith for Fused {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
    #[inline(always)]
    fn mul_sub(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, -c)
    }
    #[inline(always)]
    fn neg_mul_add(a: f64, b: f64, c: f64) -> f64 {
        (-a).mul_add(b, c)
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
    #[cfg(target_arch = "x86_64")]
    let fused = std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    let fused = false;
    CHOICE.store(if fused { 2 } else { 1 }, Ordering::Relaxed);
    fused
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
}
