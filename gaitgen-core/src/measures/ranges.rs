//! Normal ranges: the statistics of a measure over many windows (one trial's, a subject's, a
//! whole study's), as a gait lab tabulates them.

use serde::Serialize;

/// The distribution of one measure over a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Statistics {
    /// How many values.
    pub n: usize,
    /// Their mean.
    pub mean: f64,
    /// Their sample standard deviation (`n - 1` in the denominator; 0 for one value).
    pub sd: f64,
    /// Smallest.
    pub min: f64,
    /// 5th percentile.
    pub p5: f64,
    /// 25th percentile.
    pub p25: f64,
    /// Median.
    pub median: f64,
    /// 75th percentile.
    pub p75: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

/// The `p`-th percentile of sorted values, linearly interpolated between order statistics
/// (the "type 7" rule of R and NumPy's default: rank `p / 100 (n - 1)` from 0).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 1 {
        return sorted[0];
    }
    let rank = p / 100.0 * (n - 1) as f64;
    let (lo, frac) = (rank.floor() as usize, rank - rank.floor());
    if lo + 1 >= n {
        return sorted[n - 1];
    }
    sorted[lo] + frac * (sorted[lo + 1] - sorted[lo])
}

impl Statistics {
    /// The statistics of the finite values of `values`; `None` when there are none.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Statistics> {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let sd = if n > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Some(Statistics {
            n,
            mean,
            sd,
            min: v[0],
            p5: percentile(&v, 5.0),
            p25: percentile(&v, 25.0),
            median: percentile(&v, 50.0),
            p75: percentile(&v, 75.0),
            p95: percentile(&v, 95.0),
            max: v[n - 1],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against NumPy: `np.percentile([1, 2, 4, 8, 16], [5, 25, 50, 75, 95])` is
    /// `[1.2, 2, 4, 8, 14.4]`; `np.std(..., ddof=1)` is 6.0991802728.
    #[test]
    fn statistics_match_numpys_defaults() {
        let s = Statistics::of([16.0, 1.0, 8.0, 2.0, 4.0, f64::NAN]).expect("values");
        assert_eq!(s.n, 5);
        assert!((s.mean - 6.2).abs() < 1e-14);
        assert!((s.sd - 6.099_180_272_790_763).abs() < 1e-12, "{}", s.sd);
        for (got, want) in [
            (s.p5, 1.2),
            (s.p25, 2.0),
            (s.median, 4.0),
            (s.p75, 8.0),
            (s.p95, 14.4),
        ] {
            assert!((got - want).abs() < 1e-12, "{got} != {want}");
        }
        assert_eq!((s.min, s.max), (1.0, 16.0));
        assert_eq!(Statistics::of([f64::NAN]), None);
        assert_eq!(
            Statistics::of([3.0]).map(|s| (s.sd, s.p95)),
            Some((0.0, 3.0))
        );
    }
}
