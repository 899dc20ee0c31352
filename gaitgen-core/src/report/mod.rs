//! Reports of an optimised gait: JSON summary and CSV trajectories; with the `figures`
//! feature, the SVG figures (the paper's Figs 7-16, [`figures`]) and atlas heat maps
//! ([`heatmap`]), for any [`GaitModel`].

use crate::measures::GaitMeasures;
use crate::model::GaitModel;
#[cfg(feature = "figures")]
pub mod figures;
#[cfg(feature = "figures")]
pub mod heatmap;
#[cfg(feature = "figures")]
pub mod plot;

#[cfg(feature = "figures")]
pub use figures::*;

use crate::sqp::GaitSolution;
use crate::trajectory::Trajectory;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The JSON summary of one gait (the `optimize` subcommand's output).
#[derive(Clone, Debug, Serialize)]
pub struct GaitReport {
    /// Cost J (eq 20).
    pub cost: f64,
    /// Passive Gait Measure (eq 30).
    pub pgm: f64,
    /// RMS ZMP-GCOM distance (eq 12), m.
    pub dbar: f64,
    /// DGM per foot (eq 15).
    pub dgm: BTreeMap<String, f64>,
    /// Bound K per foot (eq 17).
    pub k: BTreeMap<String, f64>,
    /// Largest |ZMP_x| (m).
    pub max_abs_zmp_x: f64,
    /// Whether the ZMP stays in each foot's support region.
    pub zmp_in_support: BTreeMap<String, bool>,
    /// Whether the GCOM stays in each foot's support region (static walking).
    pub gcom_in_support: BTreeMap<String, bool>,
    /// RMS torque of each joint (N m).
    pub rms_torques: Vec<f64>,
    /// Joint names, the order of `coefficients`.
    pub joints: Vec<String>,
    /// Per joint, polynomial coefficients in ascending powers of t (s), t in [-T, T].
    pub coefficients: Vec<Vec<f64>>,
    /// T (s).
    pub half_period: f64,
    /// SQP iterations of the returned start.
    pub iterations: usize,
    /// QP solves over all starts.
    pub qp_solves: usize,
    /// Wall time of the optimisation, all starts (ms).
    pub solve_ms: f64,
    /// Whether the KKT and feasibility tolerances were met.
    pub converged: bool,
    /// Relative KKT residual.
    pub kkt_residual: f64,
    /// Largest constraint violation.
    pub max_violation: f64,
    /// The worst violation between the grid's points, sampled finely: what the grid leaves out.
    pub between_grid: Option<crate::problem::SampledViolation>,
    /// The RMS convention of pgm, dbar, dgm.
    pub rms_convention: String,
}

impl GaitReport {
    /// Assembles the summary.
    pub fn new<const N: usize>(
        joint_names: &[&str; N],
        solution: &GaitSolution<N>,
        measures: &GaitMeasures,
        solve_ms: f64,
        rms_convention: &str,
    ) -> GaitReport {
        let per_foot = |f: &dyn Fn(&crate::measures::FootMeasures) -> f64| {
            measures
                .feet
                .iter()
                .map(|m| (m.foot.name.to_string(), f(m)))
                .collect::<BTreeMap<_, _>>()
        };
        GaitReport {
            cost: measures.cost,
            pgm: measures.pgm,
            dbar: measures.dbar,
            dgm: per_foot(&|m| m.dgm),
            k: per_foot(&|m| m.k),
            max_abs_zmp_x: measures.max_abs_zmp_x,
            zmp_in_support: measures
                .feet
                .iter()
                .map(|m| (m.foot.name.to_string(), m.zmp_in_support))
                .collect(),
            gcom_in_support: measures
                .feet
                .iter()
                .map(|m| (m.foot.name.to_string(), m.gcom_in_support))
                .collect(),
            rms_torques: measures.rms_torques.clone(),
            joints: joint_names.iter().map(|s| s.to_string()).collect(),
            coefficients: solution.trajectory.coefficients.to_vec(),
            half_period: solution.trajectory.half_period,
            iterations: solution.iterations,
            qp_solves: solution.qp_solves,
            solve_ms,
            converged: solution.converged,
            kkt_residual: solution.kkt_residual,
            max_violation: solution.max_violation,
            between_grid: solution.between_grid.clone(),
            rms_convention: rms_convention.to_string(),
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
