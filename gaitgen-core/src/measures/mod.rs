//! The gait measures of the paper: cost (eq 20), RMS torques (eqs 29, 31), PGM (eq 30), RMS
//! ZMP-GCOM distance (eq 12), its static limit (eqs 13-14), DGM (eq 15) and its bound K (eq 17):
//! their definitions here, and their evaluation on a gait of any model in [`ground`]
//! ([`evaluate`] with a [`MeasureSetup`]), and on a recorded walk's single-support windows in
//! [`recorded`].

pub mod ground;
pub mod ranges;
pub mod recorded;

pub use crate::gait::feet::{Foot, HUMAN, PAPER_FEET, SKI, STILT};
pub use ground::{evaluate, soles, GroundMeasures, MeasureSetup, Sole, SoleMeasures};

use crate::model::GaitModel;
use crate::quadrature::Quadrature;
use crate::trajectory::Trajectory;

/// How the RMS values of eqs 12, 13, 29 and 31 are taken over `[-T, T]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RmsConvention {
    /// The integrals as printed, `sqrt(int f^2 dt / 2T)`, by a quadrature rule (the default).
    Integral(Quadrature),
    /// The root of the mean of the squares over `n` equally spaced samples, ends included.
    /// Table IV's DGM columns agree with each other under this convention with n = 11 (and not
    /// under eq 15 as printed): `d_lim` is then the sampled RMS of `GCOM_lim` (eq 14).
    GridSamples(usize),
}

impl Default for RmsConvention {
    fn default() -> Self {
        RmsConvention::Integral(Quadrature::Gauss(48))
    }
}

impl std::fmt::Display for RmsConvention {
    /// `integral (gauss:48)` or `samples:11`, as reports name the convention.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RmsConvention::Integral(q) => write!(f, "integral ({q})"),
            RmsConvention::GridSamples(n) => write!(f, "samples:{n}"),
        }
    }
}

impl RmsConvention {
    /// Times and weights (summing to 1) of the mean over `[-T, T]`.
    pub(crate) fn mean_rule(&self, half: f64) -> (Vec<f64>, Vec<f64>) {
        match *self {
            RmsConvention::Integral(q) => {
                let r = q.rule(-half, half);
                let w = r.weights.iter().map(|w| w / (2.0 * half)).collect();
                (r.nodes, w)
            }
            RmsConvention::GridSamples(n) => {
                let t = crate::trajectory::uniform_grid(half, n);
                let w = vec![1.0 / n as f64; n];
                (t, w)
            }
        }
    }
}

/// `sqrt((a^2 - a b + b^2) / 3)`: the RMS of the limiting static GCOM (eq 13).
pub fn dbar_lim(a: f64, b: f64) -> f64 {
    ((a * a - a * b + b * b) / 3.0).sqrt()
}

/// `GCOM_lim,x(t) = (a + b) / 2T (t + T) - a` (eq 14).
pub fn gcom_lim(a: f64, b: f64, half: f64, t: f64) -> f64 {
    (a + b) / (2.0 * half) * (t + half) - a
}

/// The RMS of the limiting static GCOM under an RMS convention: eq 13 for the integral, the
/// sampled RMS of eq 14's `GCOM_lim` for grid samples.
pub(crate) fn limit_rms(rms: RmsConvention, half: f64, a: f64, b: f64) -> f64 {
    match rms {
        RmsConvention::Integral(_) => dbar_lim(a, b),
        RmsConvention::GridSamples(_) => {
            let (times, mw) = rms.mean_rule(half);
            times
                .iter()
                .zip(&mw)
                .map(|(&t, w)| w * gcom_lim(a, b, half, t).powi(2))
                .sum::<f64>()
                .sqrt()
        }
    }
}

/// The numerator of eq 17 before the foot term: the horizontal reach of the centre of mass
/// with every joint fully extended, `sum_i m_i (sum_{j<i} l_j + c_i l_i) / sum_i m_i`.
pub fn extended_com_reach(lengths: &[f64], masses: &[f64], ratios: &[f64]) -> f64 {
    let mut along = 0.0;
    let mut moment = 0.0;
    for ((l, m), c) in lengths.iter().zip(masses).zip(ratios) {
        moment += m * (along + c * l);
        along += l;
    }
    moment / masses.iter().sum::<f64>()
}

/// The least upper bound of the DGM (eq 17): `(reach + max(a, b)) / d_lim`.
pub fn k_bound(reach: f64, foot: &Foot) -> f64 {
    (reach + foot.a.max(foot.b)) / dbar_lim(foot.a, foot.b)
}

/// How far past a sole's edge (m) a point still counts as on it: round-off. An optimum's ZMP
/// often rests on an edge (an active bound), and its samples land a few 1e-11 m either side.
pub(crate) const ON_SOLE: f64 = 1e-9;

/// The cost J of eq 20, `int sum_i w_i tau_i^2 dt`, by the rule `cost_rule`.
pub fn cost<M: GaitModel<N>, const N: usize>(
    model: &M,
    trajectory: &Trajectory<N>,
    weights: &[f64; N],
    cost_rule: Quadrature,
) -> f64 {
    let half = trajectory.half_period;
    let rule = cost_rule.rule(-half, half);
    rule.nodes
        .iter()
        .zip(&rule.weights)
        .map(|(&t, w)| {
            let (q, qd, qdd) = trajectory.state(t);
            let tau = model.rnea(&q, &qd, &qdd);
            w * (0..N).map(|i| weights[i] * tau[i] * tau[i]).sum::<f64>()
        })
        .sum()
}
