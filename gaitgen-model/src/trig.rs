//! Sines and cosines of several angles at once, for the generated code.
//!
//! A 4-joint chain spends more time in `sin_cos` than in all its arithmetic. This computes the
//! sines and cosines of `K` angles together, in straight-line code over arrays that the compiler
//! vectorises: Cody-Waite reduction by `pi/2` in three parts, then the fdlibm minimax kernels on
//! `[-pi/4, pi/4]` (errors below 1 ulp there), evaluated by Estrin's scheme for latency. Arguments beyond `2^19 pi/2` in magnitude, or not
//! finite, take the library's `sin` and `cos` (std's, or `libm`'s without it) (one predictable branch for the whole array).
//!
//! On x86-64 CPUs with AVX2 and FMA, [`x86::sin_cos`] runs the same algorithm four angles to a
//! register with fused multiply-adds; [`crate::arith::Fused`] calls it.

/// `pi/2` in three parts (fdlibm's `pio2_1`, `pio2_2`, `pio2_2t`); the first two have 33 bits
/// so that `n * part` is exact for `|n| < 2^20`.
const PIO2_1: f64 = 1.5707963267341256;
const PIO2_2: f64 = 6.077100506303966e-11;
const PIO2_2T: f64 = 2.0222662487959506e-21;
const TWO_OVER_PI: f64 = core::f64::consts::FRAC_2_PI;
/// Largest argument reduced here.
const LIMIT: f64 = 823549.6645827173; // 2^19 * pi / 2

const S1: f64 = -0.16666666666666632;
const S2: f64 = 0.00833333333332249;
const S3: f64 = -0.0001984126982985795;
const S4: f64 = 2.7557313707070068e-06;
const S5: f64 = -2.5050760253406863e-08;
const S6: f64 = 1.58969099521155e-10;
const C1: f64 = 0.0416666666666666;
const C2: f64 = -0.001388888888887411;
const C3: f64 = 2.480158728947673e-05;
const C4: f64 = -2.7557314351390663e-07;
const C5: f64 = 2.087572321298175e-09;
const C6: f64 = -1.1359647557788195e-11;

/// `(sin x_k, cos x_k)` for every `k`.
#[inline]
pub fn sin_cos<const K: usize>(x: [f64; K]) -> [(f64, f64); K] {
    if !x.iter().all(|v| v.abs() <= LIMIT) {
        return x.map(crate::float::sin_cos);
    }
    // Round to nearest by the 1.5 * 2^52 shift: exact below 2^51, and no libm call. The
    // shifted value's low mantissa bits are then `n mod 4` (two's complement for n < 0).
    const SHIFT: f64 = 6755399441055744.0;
    let shifted = x.map(|v| v * TWO_OVER_PI + SHIFT);
    let n = shifted.map(|s| s - SHIFT);
    let r: [f64; K] =
        core::array::from_fn(|k| ((x[k] - n[k] * PIO2_1) - n[k] * PIO2_2) - n[k] * PIO2_2T);
    let z = r.map(|r| r * r);
    // The kernels' tails by Estrin's scheme (a shorter dependency chain than Horner's; the
    // leading terms, which carry the accuracy, are added last as in fdlibm).
    let s: [f64; K] = core::array::from_fn(|k| {
        let (r, z) = (r[k], z[k]);
        let z2 = z * z;
        let p = (S2 + z * S3) + z2 * ((S4 + z * S5) + z2 * S6);
        r + r * z * (S1 + z * p)
    });
    let c: [f64; K] = core::array::from_fn(|k| {
        let z = z[k];
        let z2 = z * z;
        let p = z2 * ((C1 + z * C2) + z2 * ((C3 + z * C4) + z2 * (C5 + z * C6)));
        let hz = 0.5 * z;
        let w = 1.0 - hz;
        w + (((1.0 - w) - hz) + p)
    });
    // Quadrant q = n mod 4: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s); by bit masks, so
    // that it vectorises.
    core::array::from_fn(|k| {
        let q = shifted[k].to_bits();
        let odd = (q & 1).wrapping_neg();
        let (sb, cb) = (s[k].to_bits(), c[k].to_bits());
        let sin = (cb & odd) | (sb & !odd);
        let cos = (sb & odd) | (cb & !odd);
        (
            f64::from_bits(sin ^ ((q & 2) << 62)),
            f64::from_bits(cos ^ ((q.wrapping_add(1) & 2) << 62)),
        )
    })
}

/// The AVX2 and FMA version of [`sin_cos`].
#[cfg(target_arch = "x86_64")]
pub mod x86 {
    use super::*;
    use core::arch::x86_64::*;

    /// Four angles at once: the reduction and kernels of [`super::sin_cos`], with the products
    /// of the Cody-Waite reduction fused (so exact without splitting), and the quadrant chosen
    /// by blends on the low bits of the shifted quotient.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn kernel(x: __m256d) -> (__m256d, __m256d) {
        let k = _mm256_set1_pd;
        const SHIFT: f64 = 6755399441055744.0;
        let shifted = _mm256_fmadd_pd(x, k(TWO_OVER_PI), k(SHIFT));
        let n = _mm256_sub_pd(shifted, k(SHIFT));
        let r = _mm256_fnmadd_pd(n, k(PIO2_1), x);
        let r = _mm256_fnmadd_pd(n, k(PIO2_2), r);
        let r = _mm256_fnmadd_pd(n, k(PIO2_2T), r);
        let z = _mm256_mul_pd(r, r);
        let z2 = _mm256_mul_pd(z, z);
        // sin: r + r z (S1 + z ((S2 + z S3) + z2 ((S4 + z S5) + z2 S6))).
        let a = _mm256_fmadd_pd(z, k(S3), k(S2));
        let b = _mm256_fmadd_pd(z, k(S5), k(S4));
        let b = _mm256_fmadd_pd(z2, k(S6), b);
        let p = _mm256_fmadd_pd(z2, b, a);
        let t = _mm256_fmadd_pd(z, p, k(S1));
        let s = _mm256_fmadd_pd(_mm256_mul_pd(r, z), t, r);
        // cos: w + (((1 - w) - z/2) + z2 (C1 + ...)), w = 1 - z/2, as fdlibm.
        let a = _mm256_fmadd_pd(z, k(C2), k(C1));
        let b = _mm256_fmadd_pd(z, k(C4), k(C3));
        let d = _mm256_fmadd_pd(z, k(C6), k(C5));
        let b = _mm256_fmadd_pd(z2, d, b);
        let a = _mm256_fmadd_pd(z2, b, a);
        let p = _mm256_mul_pd(z2, a);
        let hz = _mm256_mul_pd(k(0.5), z);
        let w = _mm256_sub_pd(k(1.0), hz);
        let tail = _mm256_add_pd(_mm256_sub_pd(_mm256_sub_pd(k(1.0), w), hz), p);
        let c = _mm256_add_pd(w, tail);
        // Quadrant n mod 4 from the shifted value's low bits: odd swaps sin and cos, bit 1
        // negates the sine, bit 1 of n + 1 the cosine.
        let q = _mm256_castpd_si256(shifted);
        let one = _mm256_set1_epi64x(1);
        let two = _mm256_set1_epi64x(2);
        let odd = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(q, one), one));
        let sin = _mm256_blendv_pd(s, c, odd);
        let cos = _mm256_blendv_pd(c, s, odd);
        let sin_sign = _mm256_slli_epi64::<62>(_mm256_and_si256(q, two));
        let cos_sign = _mm256_slli_epi64::<62>(_mm256_and_si256(_mm256_add_epi64(q, one), two));
        (
            _mm256_xor_pd(sin, _mm256_castsi256_pd(sin_sign)),
            _mm256_xor_pd(cos, _mm256_castsi256_pd(cos_sign)),
        )
    }

    /// `(sin x_k, cos x_k)` for every `k`, four at a time (the last group padded with zeros).
    /// Same results as [`super::sin_cos`] to an ulp; the same fallback for large arguments.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA (callers without those target features must check,
    /// e.g. with [`crate::arith::fused_available`]).
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub fn sin_cos<const K: usize>(x: [f64; K]) -> [(f64, f64); K] {
        if !x.iter().all(|v| v.abs() <= LIMIT) {
            return x.map(crate::float::sin_cos);
        }
        let mut out = [(0.0, 0.0); K];
        for (xs, os) in x.chunks(4).zip(out.chunks_mut(4)) {
            let mut lanes = [0.0; 4];
            lanes[..xs.len()].copy_from_slice(xs);
            // SAFETY: `lanes` holds four f64 (unaligned loads and stores are allowed).
            let (s, c) = kernel(unsafe { _mm256_loadu_pd(lanes.as_ptr()) });
            let (mut sa, mut ca) = ([0.0; 4], [0.0; 4]);
            unsafe {
                _mm256_storeu_pd(sa.as_mut_ptr(), s);
                _mm256_storeu_pd(ca.as_mut_ptr(), c);
            }
            for (j, o) in os.iter_mut().enumerate() {
                *o = (sa[j], ca[j]);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_libm_to_an_ulp_or_two() {
        let mut worst: f64 = 0.0;
        let mut x = -40.0;
        while x < 40.0 {
            let [(s, c)] = sin_cos([x]);
            let (es, ec) = x.sin_cos();
            worst = worst.max((s - es).abs()).max((c - ec).abs());
            x += 0.000_731;
        }
        assert!(worst <= 4.0 * f64::EPSILON, "worst error {worst:e}");
    }

    #[test]
    fn huge_and_non_finite_arguments_fall_back() {
        let out = sin_cos([1e9, f64::NAN, 0.5]);
        assert_eq!(out[0], 1e9f64.sin_cos());
        assert!(out[1].0.is_nan() && out[1].1.is_nan());
        assert_eq!(out[2], 0.5f64.sin_cos());
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_kernel_agrees_with_libm_and_the_portable_one() {
        if !crate::arith::cpu_has_avx2_fma() {
            return; // nothing to check on this CPU: the portable path is the only one used
        }
        let mut worst: f64 = 0.0;
        let mut x = -40.0;
        while x < 40.0 {
            // Five angles: one full group of four and a padded one.
            let a = [x, -x, 0.37 * x, x + 0.1, 3.0 * x];
            // SAFETY: the CPU has AVX2 and FMA (checked above).
            let fast = unsafe { x86::sin_cos(a) };
            let portable = sin_cos(a);
            for k in 0..5 {
                let (es, ec) = a[k].sin_cos();
                worst = worst
                    .max((fast[k].0 - es).abs())
                    .max((fast[k].1 - ec).abs());
                assert!((fast[k].0 - portable[k].0).abs() <= 4.0 * f64::EPSILON);
                assert!((fast[k].1 - portable[k].1).abs() <= 4.0 * f64::EPSILON);
            }
            x += 0.000_731;
        }
        assert!(worst <= 4.0 * f64::EPSILON, "worst error {worst:e}");
        // SAFETY: as above.
        let out = unsafe { x86::sin_cos([1e9, f64::NAN, 0.5]) };
        assert_eq!(out[0], 1e9f64.sin_cos());
        assert!(out[1].0.is_nan() && out[1].1.is_nan());
    }
}
