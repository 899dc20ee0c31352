//! Sines and cosines of several angles at once, for the generated code.
//!
//! A 4-joint chain spends more time in `sin_cos` than in all its arithmetic. This computes the
//! sines and cosines of `K` angles together, in straight-line code over arrays that the compiler
//! vectorises: Cody-Waite reduction by `pi/2` in three parts, then the fdlibm minimax kernels on
//! `[-pi/4, pi/4]` (errors below 1 ulp there). Arguments beyond `2^19 pi/2` in magnitude, or not
//! finite, take `f64::sin_cos` (one predictable branch for the whole array).

/// `pi/2` in three parts (fdlibm's `pio2_1`, `pio2_2`, `pio2_2t`); the first two have 33 bits
/// so that `n * part` is exact for `|n| < 2^20`.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
const TWO_OVER_PI: f64 = 6.366_197_723_675_813_824_33e-01;
/// Largest argument reduced here.
const LIMIT: f64 = 823_549.664_582_717_3; // 2^19 * pi / 2

const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `(sin x_k, cos x_k)` for every `k`.
#[inline]
pub fn sin_cos<const K: usize>(x: [f64; K]) -> [(f64, f64); K] {
    if !x.iter().all(|v| v.abs() <= LIMIT) {
        return x.map(f64::sin_cos);
    }
    // Round to nearest by the 1.5 * 2^52 shift: exact below 2^51, and no libm call.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let n = x.map(|v| (v * TWO_OVER_PI + SHIFT) - SHIFT);
    let r: [f64; K] =
        std::array::from_fn(|k| ((x[k] - n[k] * PIO2_1) - n[k] * PIO2_2) - n[k] * PIO2_2T);
    let z = r.map(|r| r * r);
    let s: [f64; K] = std::array::from_fn(|k| {
        let (r, z) = (r[k], z[k]);
        let p = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
        r + r * z * (S1 + z * p)
    });
    let c: [f64; K] = std::array::from_fn(|k| {
        let z = z[k];
        let p = z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
        let hz = 0.5 * z;
        let w = 1.0 - hz;
        w + (((1.0 - w) - hz) + p)
    });
    // Quadrant q = n mod 4: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s).
    std::array::from_fn(|k| {
        let q = n[k] as i64;
        let odd = q & 1 == 1;
        let (sv, cv) = if odd { (c[k], s[k]) } else { (s[k], c[k]) };
        let sin = if q & 2 == 2 { -sv } else { sv };
        let cos = if (q + 1) & 2 == 2 { -cv } else { cv };
        (sin, cos)
    })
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
}
