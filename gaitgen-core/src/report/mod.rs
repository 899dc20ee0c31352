//! Reports of an optimised gait: JSON summary and CSV trajectories; with the `figures`
//! feature, the SVG figures (the paper's Figs 7-16, [`figures`]) and atlas heat maps
//! ([`heatmap`]), for any [`GaitModel`].

use crate::measures::{GroundMeasures, RmsConvention, SoleMeasures};
use crate::model::GaitModel;
mod error;
#[cfg(feature = "figures")]
pub mod figures;
#[cfg(feature = "figures")]
pub mod heatmap;
#[cfg(feature = "figures")]
pub mod plot;
pub mod walk;
#[cfg(feature = "figures")]
pub mod walk_figures;

pub use error::ReportError;
#[cfg(feature = "figures")]
pub use figures::*;

use crate::sqp::GaitSolution;
use crate::trajectory::Trajectory;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The JSON summary of one optimised gait: its measures per sole, the run that found it, and
/// the trajectory's coefficients. What `gaitgen optimize`, the main job's `results.json` and
/// the facade's `gaitgen::cli` steps write.
#[derive(Clone, Debug, Serialize)]
pub struct StepReport {
    /// The model's name.
    pub model: String,
    /// Whether the KKT and feasibility tolerances were met.
    pub converged: bool,
    /// Cost J (eq 20).
    pub cost: f64,
    /// Passive Gait Measure (eq 30) over `ankle_joints`.
    pub pgm: f64,
    /// The stance-ankle joints of PGM.
    pub ankle_joints: Vec<String>,
    /// RMS ZMP-GCOM distance in the ground plane (eq 12), m.
    pub dbar: f64,
    /// RMS of `ZMP_x - GCOM_x`, eq 12 as printed (the same as `dbar` for a planar model), m.
    pub dbar_sagittal: f64,
    /// DGM (eq 15) per sole, with the ground-plane distance.
    pub dgm: BTreeMap<String, f64>,
    /// DGM per sole with the sagittal distance.
    pub dgm_sagittal: BTreeMap<String, f64>,
    /// The bound K (eq 17) per sole.
    pub k: BTreeMap<String, f64>,
    /// Whether the ZMP stays on each sole.
    pub zmp_in_support: BTreeMap<String, bool>,
    /// Whether the GCOM stays on each sole (static walking).
    pub gcom_in_support: BTreeMap<String, bool>,
    /// Largest `|ZMP_x|` and `|ZMP_y|` (m).
    pub max_abs_zmp: [f64; 2],
    /// RMS torque of each joint (N m or N).
    pub rms_torques: Vec<f64>,
    /// The RMS convention of pgm, dbar and dgm.
    pub rms_convention: String,
    /// Wall time of the optimisation, all starts (ms).
    pub solve_ms: f64,
    /// SQP iterations of the returned start.
    pub iterations: usize,
    /// QP solves over all starts.
    pub qp_solves: usize,
    /// Relative KKT residual at the returned point.
    pub kkt_residual: f64,
    /// Largest constraint violation (m, rad, or fraction of a torque limit).
    pub max_violation: f64,
    /// The worst violation between the grid's points, sampled finely: what the grid leaves out.
    pub between_grid: Option<crate::problem::SampledViolation>,
    /// T (s).
    pub half_period: f64,
    /// Joint names, the order of `coefficients`.
    pub joints: Vec<String>,
    /// Per joint, coefficients of `t^k` (t in s) on `[-T, T]`.
    pub coefficients: Vec<Vec<f64>>,
}

/// `f` of each sole's measures, by sole name.
fn per_sole<T>(measures: &GroundMeasures, f: impl Fn(&SoleMeasures) -> T) -> BTreeMap<String, T> {
    measures
        .soles
        .iter()
        .map(|m| (m.sole.name.clone(), f(m)))
        .collect()
}

impl StepReport {
    /// Assembles the summary of model `M`'s gait `solution` with its `measures`, found in
    /// `solve_ms`.
    pub fn new<M: GaitModel<N>, const N: usize>(
        solution: &GaitSolution<N>,
        measures: &GroundMeasures,
        rms: RmsConvention,
        solve_ms: f64,
    ) -> StepReport {
        StepReport {
            model: M::NAME.to_string(),
            converged: solution.converged,
            cost: measures.cost,
            pgm: measures.pgm,
            ankle_joints: measures.ankle_joints.clone(),
            dbar: measures.dbar,
            dbar_sagittal: measures.dbar_sagittal,
            dgm: per_sole(measures, |m| m.dgm),
            dgm_sagittal: per_sole(measures, |m| m.dgm_sagittal),
            k: per_sole(measures, |m| m.k),
            zmp_in_support: per_sole(measures, |m| m.zmp_in_support),
            gcom_in_support: per_sole(measures, |m| m.gcom_in_support),
            max_abs_zmp: measures.max_abs_zmp,
            rms_torques: measures.rms_torques.clone(),
            rms_convention: rms.to_string(),
            solve_ms,
            iterations: solution.iterations,
            qp_solves: solution.qp_solves,
            kkt_residual: solution.kkt_residual,
            max_violation: solution.max_violation,
            between_grid: solution.between_grid.clone(),
            half_period: solution.trajectory.half_period,
            joints: M::JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            coefficients: solution.trajectory.coefficients.to_vec(),
        }
    }
}

/// Samples of a gait for tables and figures.
#[derive(Clone, Debug)]
pub struct Samples<const N: usize> {
    /// Times (s).
    pub t: Vec<f64>,
    /// Joint positions, velocities, accelerations.
    pub q: Vec<[f64; N]>,
    /// Joint velocities.
    pub qd: Vec<[f64; N]>,
    /// Joint accelerations.
    pub qdd: Vec<[f64; N]>,
    /// Joint torques.
    pub tau: Vec<[f64; N]>,
    /// ZMP on the ground plane, root frame (m).
    pub zmp: Vec<[f64; 3]>,
    /// GCOM, root frame (m).
    pub gcom: Vec<[f64; 3]>,
}

/// Samples `n` equally spaced instants of `[-T, T]`.
pub fn sample<M: GaitModel<N>, const N: usize>(
    model: &M,
    traj: &Trajectory<N>,
    n: usize,
) -> Samples<N> {
    let t = traj.grid(n);
    let mut s = Samples {
        t: t.clone(),
        q: Vec::new(),
        qd: Vec::new(),
        qdd: Vec::new(),
        tau: Vec::new(),
        zmp: Vec::new(),
        gcom: Vec::new(),
    };
    for &ti in &t {
        let (q, qd, qdd) = traj.state(ti);
        s.tau.push(model.rnea(&q, &qd, &qdd));
        s.zmp.push(model.zmp(&q, &qd, &qdd));
        s.gcom.push(model.gcom(&q));
        s.q.push(q);
        s.qd.push(qd);
        s.qdd.push(qdd);
    }
    s
}

/// The trajectories as CSV at `n` instants: time, joint positions, velocities, accelerations
/// and torques, every component of the ZMP and the GCOM (root frame), and every component of
/// the positions of the given frames.
pub fn csv<M: GaitModel<N>, const N: usize>(
    model: &M,
    traj: &Trajectory<N>,
    frames: &[(usize, &str)],
    n: usize,
) -> String {
    let s = sample(model, traj, n);
    let mut out = String::from("t");
    for kind in ["q", "qd", "qdd", "tau"] {
        for j in M::JOINT_NAMES {
            let _ = write!(out, ",{kind}_{j}");
        }
    }
    out.push_str(",zmp_x,zmp_y,zmp_z,gcom_x,gcom_y,gcom_z");
    for (_, name) in frames {
        let _ = write!(out, ",{name}_x,{name}_y,{name}_z");
    }
    out.push('\n');
    for k in 0..s.t.len() {
        let _ = write!(out, "{:.6}", s.t[k]);
        for v in [&s.q[k], &s.qd[k], &s.qdd[k], &s.tau[k]] {
            for x in v {
                let _ = write!(out, ",{x:.9}");
            }
        }
        for x in s.zmp[k].iter().chain(&s.gcom[k]) {
            let _ = write!(out, ",{x:.9}");
        }
        for (f, _) in frames {
            for x in model.frame_position(*f, &s.q[k]) {
                let _ = write!(out, ",{x:.9}");
            }
        }
        out.push('\n');
    }
    out
}
