//! The measures of a recorded walk's single-support window, from its frames: the paper's PGM,
//! d-bar, DGM and K, and what gait labs compute beside them (Hof's extrapolated centre of mass
//! and margins of stability, the ZMP-COP distance). Model-free: the frames' torques, points and
//! the stance foot's pose come in, numbers go out (the frames of a trial on a model are
//! [`crate::trial::analysis`]'s).
//!
//! Every RMS is over the window's time, `sqrt(int f^2 dt / (t_end - t_start))`, by the
//! trapezoid rule on the frames (the paper's eq 12 over `[-T, T]` by the same rule).
//! - **PGM** (eq 30): `1 - RMS(tau_A) / RMS(tau)`, `tau_A` the stance ankle's joint moments and
//!   `tau` every actuated coordinate's (the floating base's residuals are not actuators), with
//!   `RMS(v) = sqrt(mean |v|^2)`, as for a generated gait ([`super::ground`]).
//! - **d-bar** (eq 12): the RMS of `|P - GCOM|` in the ground plane, `P` the ZMP from the
//!   kinematics or the measured COP; the sagittal one takes `(P - GCOM) . h`, `h` the stance
//!   foot's heading (its x axis in the ground plane) at each frame, as eq 12 takes `x`.
//! - **DGM** (eq 15): d-bar over `d_lim` of eq 13 for the sole's heel `a` and toe `b`.
//! - **K** (eq 17): `(r + max(a, b)) / d_lim`, `r` the reach from the stance ankle.
//! - **Extrapolated centre of mass** (Hof, Gazendam and Sinke 2005): `XCoM = GCOM + v / w0`,
//!   `v` the centre of mass's velocity in the ground plane and `w0 = sqrt(|g| / l)`, `l` its
//!   height above the ground at the frame (the inverted pendulum's length).
//! - **Margins of stability**: from the XCoM to the sole's edges, the sole a rectangle under the
//!   ankle centre along the heading. Antero-posterior: `b - (XCoM - ankle) . h`, negative when
//!   the XCoM is past the toe. Medio-lateral: from the XCoM to the sole's outer edge (the side of
//!   the foot away from the centre of mass), positive while the XCoM is inside it. A window
//!   reports each margin's minimum.
//! - **ZMP-COP distance**: `|ZMP - COP|` in the ground plane, RMS and largest. The ZMP from the
//!   kinematics is where the measured ground reaction would have to act for the model's motion:
//!   its distance from the COP is the model's and the data's disagreement (the pelvis residual
//!   moments over the vertical force), not a property of the gait.

use super::dbar_lim;
use crate::oracle::scalar::{cross, dot, sub};
use crate::trial::foot::SoleSize;
use serde::Serialize;

/// The frames of one window, each slice one entry per frame (ground frame, m).
#[derive(Clone, Copy, Debug)]
pub struct WindowFrames<'a> {
    /// Times (s), increasing.
    pub time: &'a [f64],
    /// Generalised forces, every coordinate.
    pub tau: &'a [Vec<f64>],
    /// ZMP from the kinematics.
    pub zmp: &'a [[f64; 3]],
    /// Measured COP (`None` where the plates carry nothing).
    pub cop: &'a [Option<[f64; 3]>],
    /// Ground projection of the centre of mass.
    pub gcom: &'a [[f64; 3]],
    /// Extrapolated centre of mass ([`xcom`]).
    pub xcom: &'a [[f64; 3]],
    /// The stance ankle centre's ground projection.
    pub ankle: &'a [[f64; 3]],
    /// The stance foot's heading, a unit vector of the ground plane.
    pub heading: &'a [[f64; 3]],
    /// The upward unit normal of the ground plane.
    pub up: [f64; 3],
}

/// What a window is measured with.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowSetup {
    /// The actuated coordinates (PGM's `tau`).
    pub actuated: Vec<usize>,
    /// The stance ankle's coordinates (PGM's `tau_A`).
    pub ankle: Vec<usize>,
    /// The stance sole.
    pub sole: SoleSize,
    /// The reach of eq 17 from the stance ankle (m).
    pub reach: f64,
}

/// The measures of one window.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WindowMeasures {
    /// Passive Gait Measure (eq 30).
    pub pgm: f64,
    /// RMS of the stance ankle's moments (N m).
    pub rms_ankle: f64,
    /// RMS of every actuated coordinate's moments (N m, eq 31).
    pub rms_actuated: f64,
    /// RMS ZMP-GCOM distance in the ground plane (eq 12, m).
    pub dbar_zmp: f64,
    /// RMS of the ZMP-GCOM distance along the heading (m).
    pub dbar_zmp_sagittal: f64,
    /// RMS COP-GCOM distance in the ground plane (m); `None` without a COP at every frame.
    pub dbar_cop: Option<f64>,
    /// RMS of the COP-GCOM distance along the heading (m).
    pub dbar_cop_sagittal: Option<f64>,
    /// `d_lim` (eq 13) of the sole (m).
    pub dbar_lim: f64,
    /// DGM (eq 15) with the ZMP.
    pub dgm_zmp: f64,
    /// DGM with the ZMP, sagittal.
    pub dgm_zmp_sagittal: f64,
    /// DGM with the COP.
    pub dgm_cop: Option<f64>,
    /// DGM with the COP, sagittal.
    pub dgm_cop_sagittal: Option<f64>,
    /// The bound K (eq 17).
    pub k: f64,
    /// Smallest antero-posterior margin of stability (m).
    pub mos_ap_min: f64,
    /// Smallest medio-lateral margin of stability (m).
    pub mos_ml_min: f64,
    /// RMS ZMP-COP distance (m).
    pub zmp_cop_rms: Option<f64>,
    /// Largest ZMP-COP distance (m).
    pub zmp_cop_max: Option<f64>,
}

/// A window measure by name, as the tables, summaries and statistics list them.
pub type Column = (&'static str, fn(&WindowMeasures) -> Option<f64>);

/// Every window measure, by name, in the tables' order.
pub const COLUMNS: [Column; 17] = [
    ("pgm", |m| Some(m.pgm)),
    ("dgm_zmp", |m| Some(m.dgm_zmp)),
    ("dgm_cop", |m| m.dgm_cop),
    ("dbar_zmp", |m| Some(m.dbar_zmp)),
    ("dbar_cop", |m| m.dbar_cop),
    ("dbar_lim", |m| Some(m.dbar_lim)),
    ("k", |m| Some(m.k)),
    ("mos_ap_min", |m| Some(m.mos_ap_min)),
    ("mos_ml_min", |m| Some(m.mos_ml_min)),
    ("zmp_cop_rms", |m| m.zmp_cop_rms),
    ("zmp_cop_max", |m| m.zmp_cop_max),
    ("dgm_zmp_sagittal", |m| Some(m.dgm_zmp_sagittal)),
    ("dgm_cop_sagittal", |m| m.dgm_cop_sagittal),
    ("dbar_zmp_sagittal", |m| Some(m.dbar_zmp_sagittal)),
    ("dbar_cop_sagittal", |m| m.dbar_cop_sagittal),
    ("rms_ankle", |m| Some(m.rms_ankle)),
    ("rms_actuated", |m| Some(m.rms_actuated)),
];

/// `v` less its part along the unit vector `up`.
pub fn horizontal(v: [f64; 3], up: [f64; 3]) -> [f64; 3] {
    let s = dot(v, up);
    [v[0] - s * up[0], v[1] - s * up[1], v[2] - s * up[2]]
}

/// Hof's extrapolated centre of mass: `GCOM + v_h / w0`, `w0 = sqrt(|g| / l)`, `l` the centre of
/// mass's height above the ground plane through the origin, `v_h` its velocity in that plane.
pub fn xcom(com: [f64; 3], velocity: [f64; 3], gravity: [f64; 3]) -> [f64; 3] {
    let g = dot(gravity, gravity).sqrt();
    let up = gravity.map(|x| -x / g);
    let l = dot(com, up);
    let w0 = (g / l).sqrt();
    let (p, v) = (horizontal(com, up), horizontal(velocity, up));
    std::array::from_fn(|i| p[i] + v[i] / w0)
}

/// The trapezoid rule's weights over `time`, summing to one: `sum w_k f_k` is the mean of `f`
/// over the span (a single frame weighs one).
pub fn mean_weights(time: &[f64]) -> Vec<f64> {
    let n = time.len();
    if n < 2 {
        return vec![1.0; n];
    }
    let span = time[n - 1] - time[0];
    (0..n)
        .map(|k| {
            let left = if k > 0 { time[k] - time[k - 1] } else { 0.0 };
            let right = if k + 1 < n {
                time[k + 1] - time[k]
            } else {
                0.0
            };
            0.5 * (left + right) / span
        })
        .collect()
}

/// `sqrt(sum w_k f_k^2)`.
fn rms(w: &[f64], f: impl Iterator<Item = f64>) -> f64 {
    w.iter().zip(f).map(|(w, f)| w * f * f).sum::<f64>().sqrt()
}

/// Per frame, the antero-posterior and medio-lateral margins of stability on `sole` (m).
pub fn margins(frames: &WindowFrames, sole: &SoleSize) -> (Vec<f64>, Vec<f64>) {
    let n = frames.time.len();
    let lateral = |k: usize| cross(frames.up, frames.heading[k]);
    // The foot's outer side: away from the centre of mass, over the window.
    let side: f64 = (0..n)
        .map(|k| dot(sub(frames.ankle[k], frames.gcom[k]), lateral(k)))
        .sum();
    let outward = if side >= 0.0 { 1.0 } else { -1.0 };
    let mut ap = Vec::with_capacity(n);
    let mut ml = Vec::with_capacity(n);
    for k in 0..n {
        let r = sub(frames.xcom[k], frames.ankle[k]);
        ap.push(sole.toe - dot(r, frames.heading[k]));
        ml.push(0.5 * sole.width - outward * dot(r, lateral(k)));
    }
    (ap, ml)
}

/// The RMS distance of `points` from `gcom` in the ground plane and along the heading.
fn dbar(frames: &WindowFrames, w: &[f64], points: &[[f64; 3]]) -> (f64, f64) {
    let d = |k: usize| horizontal(sub(points[k], frames.gcom[k]), frames.up);
    let n = points.len();
    let plane = rms(w, (0..n).map(|k| dot(d(k), d(k)).sqrt()));
    let sagittal = rms(w, (0..n).map(|k| dot(d(k), frames.heading[k])));
    (plane, sagittal)
}

/// The measures of one window.
pub fn measure(frames: &WindowFrames, setup: &WindowSetup) -> WindowMeasures {
    let w = mean_weights(frames.time);
    let n = frames.time.len();
    let square = |k: usize, joints: &[usize]| -> f64 {
        joints.iter().map(|&j| frames.tau[k][j].powi(2)).sum()
    };
    let rms_of = |joints: &[usize]| rms(&w, (0..n).map(|k| square(k, joints).sqrt()));
    let (rms_ankle, rms_actuated) = (rms_of(&setup.ankle), rms_of(&setup.actuated));
    let (dbar_zmp, dbar_zmp_sagittal) = dbar(frames, &w, frames.zmp);
    let cop: Option<Vec<[f64; 3]>> = frames.cop.iter().copied().collect();
    let with_cop = cop.as_ref().map(|c| dbar(frames, &w, c));
    let zmp_cop: Option<Vec<f64>> = cop.as_ref().map(|c| {
        (0..n)
            .map(|k| {
                let d = horizontal(sub(frames.zmp[k], c[k]), frames.up);
                dot(d, d).sqrt()
            })
            .collect()
    });
    let (a, b) = (setup.sole.heel, setup.sole.toe);
    let lim = dbar_lim(a, b);
    let (ap, ml) = margins(frames, &setup.sole);
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    WindowMeasures {
        pgm: 1.0 - rms_ankle / rms_actuated,
        rms_ankle,
        rms_actuated,
        dbar_zmp,
        dbar_zmp_sagittal,
        dbar_cop: with_cop.map(|d| d.0),
        dbar_cop_sagittal: with_cop.map(|d| d.1),
        dbar_lim: lim,
        dgm_zmp: dbar_zmp / lim,
        dgm_zmp_sagittal: dbar_zmp_sagittal / lim,
        dgm_cop: with_cop.map(|d| d.0 / lim),
        dgm_cop_sagittal: with_cop.map(|d| d.1 / lim),
        k: (setup.reach + a.max(b)) / lim,
        mos_ap_min: min(&ap),
        mos_ml_min: min(&ml),
        zmp_cop_rms: zmp_cop.as_ref().map(|d| rms(&w, d.iter().copied())),
        zmp_cop_max: zmp_cop.map(|d| d.iter().copied().fold(0.0, f64::max)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The trapezoid weights integrate a line exactly and sum to one.
    #[test]
    fn mean_weights_are_the_trapezoid_rule() {
        let t = [0.0, 0.1, 0.3, 0.6];
        let w = mean_weights(&t);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        let mean: f64 = w.iter().zip(&t).map(|(w, t)| w * (2.0 * t + 1.0)).sum();
        assert!((mean - 1.6).abs() < 1e-15, "{mean}");
    }

    /// At rest over the ankle the XCoM is the GCOM; moving at `v` it leads by `v / w0`.
    #[test]
    fn the_xcom_leads_by_the_velocity_over_w0() {
        let g = [0.0, -9.81, 0.0];
        let com = [0.2, 0.981, -0.1];
        assert_eq!(xcom(com, [0.0; 3], g), [0.2, 0.0, -0.1]);
        let x = xcom(com, [1.0, 0.5, 0.0], g);
        // w0 = sqrt(9.81 / 0.981) = sqrt(10).
        assert!((x[0] - (0.2 + 1.0 / 10f64.sqrt())).abs() < 1e-15);
        assert_eq!(x[1], 0.0);
    }

    /// A hand-computed window: a right foot heading +x (OpenSim's ground, y up, z right), the
    /// centre of mass to its left, the XCoM 5 cm ahead of the ankle and 2 cm medial.
    #[test]
    fn margins_measure_from_the_xcom_to_the_outer_and_front_edges() {
        let up = [0.0, 1.0, 0.0];
        let ankle = [[1.0, 0.0, 0.1]];
        let gcom = [[1.0, 0.0, 0.0]];
        let xcom = [[1.05, 0.0, 0.08]];
        let frames = WindowFrames {
            time: &[0.0],
            tau: &[vec![0.0]],
            zmp: &[[0.0; 3]],
            cop: &[None],
            gcom: &gcom,
            xcom: &xcom,
            ankle: &ankle,
            heading: &[[1.0, 0.0, 0.0]],
            up,
        };
        let sole = SoleSize {
            heel: 0.05,
            toe: 0.15,
            width: 0.08,
        };
        let (ap, ml) = margins(&frames, &sole);
        // 15 cm of toe less 5 cm; the outer edge is 4 cm right of the ankle, 6 cm from the XCoM.
        assert!((ap[0] - 0.10).abs() < 1e-15, "{ap:?}");
        assert!((ml[0] - 0.06).abs() < 1e-15, "{ml:?}");
    }
}
