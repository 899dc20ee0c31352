//! The measures of a gait of any model, planar or 3D: PGM over a set of stance-ankle joints, the
//! ZMP-GCOM distance as a distance between two points of the ground plane, the DGM and its bound
//! K on given soles. Each reduces to the paper's definition on the planar biped (tested in
//! `tests/measures.rs` against the planar formulas); the paper's Table IV is these measures on
//! its three feet with Table I's reach (`paper::measure_setup`).
//!
//! The paper defines the measures for a planar biped (sections 3-4) and names 3D as future work.
//! The choices made here:
//! - **PGM** (eq 30): `1 - RMS(tau_A) / RMS(tau)`, where `tau_A` is the vector of the stance
//!   ankle's joint torques (pitch and roll) and `RMS(v) = sqrt(mean |v|^2)`: the share of the
//!   actuation the ankle does not carry. With one ankle joint it is eq 30.
//! - **RMS ZMP-GCOM distance** (eq 12): the RMS of `|ZMP - GCOM|`, both points of the ground
//!   plane (eq 17 speaks of the distance between two points). The sagittal one, of
//!   `ZMP_x - GCOM_x` as eq 12 prints it, is reported beside it.
//! - **DGM** (eq 15): that distance over `d_lim` of eq 13, the RMS distance of the limiting static
//!   gait, whose GCOM crosses the sole from heel to toe along its long axis. A static gait may
//!   also sway sideways, but eq 13's gait does not, so that `d_lim` is the paper's for the sole's
//!   length; the DGM of a gait that sways is then larger, as it is further from static.
//! - **K** (eq 17): `(r + max(a, b)) / d_lim`, with `r` the reach of the centre of mass with every
//!   joint extended: `sum_i m_i (sum of the joint offsets from the root to body i + |c_i|) / M`
//!   (the triangle inequality bounds the centre of mass's horizontal distance by it).

use super::{dbar_lim, Foot, ON_SOLE};
use crate::model::GaitModel;
use crate::quadrature::Quadrature;
use crate::trajectory::Trajectory;
use crate::tree::{JointKind, TreeModel};
use serde::Serialize;

/// A stance sole: the rectangle `x in [-heel, toe]`, `y in [-right, left]` of the root frame (m);
/// a planar model's sole has infinite sides.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sole {
    /// Name in reports.
    pub name: String,
    /// `a`.
    pub heel: f64,
    /// `b`.
    pub toe: f64,
    /// `c`.
    pub right: f64,
    /// `d`.
    pub left: f64,
}

/// The soles a step of `spec` is measured on: its support rectangle, or, without one, the
/// paper's three feet, the human one first.
pub fn soles(spec: &crate::spec::GaitSpec) -> Vec<Sole> {
    match &spec.support {
        Some(s) => vec![Sole {
            name: "stance".into(),
            heel: s.heel,
            toe: s.toe,
            right: s.right.unwrap_or(f64::INFINITY),
            left: s.left.unwrap_or(f64::INFINITY),
        }],
        None => {
            let feet = &super::PAPER_FEET;
            [feet[1], feet[0], feet[2]]
                .iter()
                .map(Sole::from_foot)
                .collect()
        }
    }
}

impl Sole {
    /// The paper's foot (sagittal sides only).
    pub fn from_foot(foot: &Foot) -> Sole {
        Sole {
            name: foot.name.to_string(),
            heel: foot.a,
            toe: foot.b,
            right: f64::INFINITY,
            left: f64::INFINITY,
        }
    }

    /// Whether `(x, y)` is on the sole, to round-off ([`ON_SOLE`]).
    fn contains(&self, x: f64, y: f64) -> bool {
        let e = ON_SOLE;
        x >= -self.heel - e && x <= self.toe + e && y >= -self.right - e && y <= self.left + e
    }
}

/// The measures of one sole.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SoleMeasures {
    /// The sole.
    pub sole: Sole,
    /// `d_lim` (eq 13) for its length.
    pub dbar_lim: f64,
    /// DGM with the ground-plane distance.
    pub dgm: f64,
    /// DGM with the sagittal distance (eq 15 as printed).
    pub dgm_sagittal: f64,
    /// The bound K (eq 17) from the model's reach.
    pub k: f64,
    /// Whether the ZMP stays on the sole throughout (to round-off, 1e-9 m).
    pub zmp_in_support: bool,
    /// Whether the GCOM stays on the sole throughout (static walking).
    pub gcom_in_support: bool,
}

/// The measures of a gait of any model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroundMeasures {
    /// Cost J (eq 20).
    pub cost: f64,
    /// RMS torque of each joint (N m).
    pub rms_torques: Vec<f64>,
    /// RMS of the whole actuation (eq 31).
    pub rms_total: f64,
    /// The stance-ankle joints PGM is taken over.
    pub ankle_joints: Vec<String>,
    /// Passive Gait Measure over them.
    pub pgm: f64,
    /// RMS ZMP-GCOM distance in the ground plane (m).
    pub dbar: f64,
    /// RMS of `ZMP_x - GCOM_x` (eq 12) (m).
    pub dbar_sagittal: f64,
    /// Largest `|ZMP_x|` and `|ZMP_y|` over the step (m).
    pub max_abs_zmp: [f64; 2],
    /// The reach `r` of eq 17 (m).
    pub reach: f64,
    /// Per sole.
    pub soles: Vec<SoleMeasures>,
}

/// Samples for the extrema and support checks.
const DENSE: usize = 401;

/// The reach of the centre of mass with every joint extended (eq 17's numerator before the
/// foot): `sum_i m_i (sum of |joint origin| from the root to body i + |c_i|) / M`, a prismatic
/// joint adding its farthest position limit (nothing when it has none).
pub fn reach<M: GaitModel<N>, const N: usize>() -> f64 {
    let tree: &TreeModel = &M::TREE;
    let norm = |p: [f64; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    let mut path = vec![0.0; tree.bodies.len()];
    let mut moment = 0.0;
    for (i, body) in tree.bodies.iter().enumerate().skip(1) {
        let (Some(j), Some(parent)) = (body.joint, body.parent) else {
            continue;
        };
        let slide = match j.kind {
            JointKind::Prismatic => {
                let [lo, hi] = M::POSITION_LIMITS[j.coordinate];
                let at = |x: f64| j.coupling.derivative(x, 0).abs();
                let far = at(lo).max(at(hi));
                if far.is_finite() {
                    far
                } else {
                    0.0
                }
            }
            JointKind::Revolute => 0.0,
        };
        path[i] = path[parent] + norm(j.origin.pos) + slide;
        moment += body.mass * (path[i] + norm(body.com));
    }
    moment / tree.moving_mass()
}

/// What a gait is measured with: the RMS convention, PGM's joints, the soles of DGM and K, the
/// root frame's horizontal axes and eq 17's reach.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasureSetup {
    /// How the RMS values of eqs 12-13 and 29-31 are taken.
    pub rms: super::RmsConvention,
    /// The stance-ankle joints PGM is taken over (joint indices).
    pub ankle: Vec<usize>,
    /// The soles DGM and K are taken on.
    pub soles: Vec<Sole>,
    /// The root frame's forward and lateral axes (the vertical is gravity's).
    pub axes: (usize, usize),
    /// The reach `r` of eq 17 (m).
    pub reach: f64,
}

impl MeasureSetup {
    /// The measures of model `M` on `soles`: integral RMS, PGM over [`stance_ankle`], the axes
    /// of gravity, the reach of the model's geometry ([`reach`]).
    pub fn of<M: GaitModel<N>, const N: usize>(soles: Vec<Sole>) -> MeasureSetup {
        let (_, lateral, _) = crate::model::ground_axes(M::GRAVITY);
        MeasureSetup {
            rms: super::RmsConvention::default(),
            ankle: stance_ankle::<M, N>(),
            soles,
            axes: (0, lateral),
            reach: reach::<M, N>(),
        }
    }
}

/// Computes the measures of `trajectory`: the cost with `weights` and `cost_rule` (eq 20), and
/// every measure as `setup` says.
pub fn evaluate<M: GaitModel<N>, const N: usize>(
    model: &M,
    trajectory: &Trajectory<N>,
    weights: &[f64; N],
    cost_rule: Quadrature,
    setup: &MeasureSetup,
) -> GroundMeasures {
    let (fwd, lat) = setup.axes;
    let rms = setup.rms;
    let half = trajectory.half_period;
    let cost = super::cost(model, trajectory, weights, cost_rule);
    let (times, mw) = rms.mean_rule(half);
    let mut sq = vec![0.0; N];
    let (mut d2, mut dx2) = (0.0, 0.0);
    for (&t, w) in times.iter().zip(&mw) {
        let (q, qd, qdd) = trajectory.state(t);
        let tau = model.rnea(&q, &qd, &qdd);
        for i in 0..N {
            sq[i] += w * tau[i] * tau[i];
        }
        let (z, g) = (model.zmp(&q, &qd, &qdd), model.gcom(&q));
        let (dx, dy) = (z[fwd] - g[fwd], z[lat] - g[lat]);
        d2 += w * (dx * dx + dy * dy);
        dx2 += w * dx * dx;
    }
    let rms_torques: Vec<f64> = sq.iter().map(|s| s.sqrt()).collect();
    let rms_total = sq.iter().sum::<f64>().sqrt();
    let rms_ankle = setup.ankle.iter().map(|&j| sq[j]).sum::<f64>().sqrt();
    let (dbar, dbar_sagittal) = (d2.sqrt(), dx2.sqrt());
    let dense: Vec<([f64; 3], [f64; 3])> = crate::trajectory::uniform_grid(half, DENSE)
        .iter()
        .map(|&t| {
            let (q, qd, qdd) = trajectory.state(t);
            (model.zmp(&q, &qd, &qdd), model.gcom(&q))
        })
        .collect();
    let max_abs = |axis: usize| dense.iter().fold(0.0f64, |m, s| m.max(s.0[axis].abs()));
    let r = setup.reach;
    let soles = setup
        .soles
        .iter()
        .map(|sole| {
            let lim = super::limit_rms(rms, half, sole.heel, sole.toe);
            SoleMeasures {
                sole: sole.clone(),
                dbar_lim: lim,
                dgm: dbar / lim,
                dgm_sagittal: dbar_sagittal / lim,
                k: (r + sole.heel.max(sole.toe)) / dbar_lim(sole.heel, sole.toe),
                zmp_in_support: dense.iter().all(|s| sole.contains(s.0[fwd], s.0[lat])),
                gcom_in_support: dense.iter().all(|s| sole.contains(s.1[fwd], s.1[lat])),
            }
        })
        .collect();
    GroundMeasures {
        cost,
        rms_torques,
        rms_total,
        ankle_joints: setup
            .ankle
            .iter()
            .map(|&j| M::JOINT_NAMES[j].to_string())
            .collect(),
        pgm: 1.0 - rms_ankle / rms_total,
        dbar,
        dbar_sagittal,
        max_abs_zmp: [max_abs(fwd), max_abs(lat)],
        reach: r,
        soles,
    }
}

/// The stance ankle's joints: those from the root to the first body with mass (the joints
/// that turn the whole moving body about the sole).
pub fn stance_ankle<M: GaitModel<N>, const N: usize>() -> Vec<usize> {
    root_chain(&M::TREE)
        .iter()
        .filter(|j| !j.mimic)
        .map(|j| j.coordinate)
        .collect()
}

/// The joints from the root to the first body with mass, root first.
pub(crate) fn root_chain(tree: &TreeModel) -> Vec<crate::tree::JointModel> {
    let Some(first) = tree
        .bodies
        .iter()
        .position(|b| b.mass > 0.0 && b.parent.is_some())
    else {
        return Vec::new();
    };
    let mut joints = Vec::new();
    let mut b = first;
    while let (Some(parent), Some(j)) = (tree.bodies[b].parent, tree.bodies[b].joint) {
        joints.push(j);
        b = parent;
    }
    joints.reverse();
    joints
}

#[cfg(test)]
mod tests {
    use super::Sole;

    /// A ZMP resting on the toe edge (an active bound of an optimum) lands a few 1e-11 m either
    /// side of it: on the sole. A micrometre past the edge is off it.
    #[test]
    fn the_sole_edge_is_on_the_sole_to_round_off() {
        let sole = Sole {
            name: "stance".into(),
            heel: 0.0649,
            toe: 0.1945,
            right: 0.0481,
            left: 0.0481,
        };
        assert!(sole.contains(0.194_500_000_014_4, 0.0));
        assert!(sole.contains(-0.0649, -0.048_100_000_01));
        assert!(!sole.contains(0.1945 + 1e-6, 0.0));
        assert!(!sole.contains(0.0, 0.0481 + 1e-6));
    }
}
