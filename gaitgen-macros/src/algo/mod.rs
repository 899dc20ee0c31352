//! Stage 4: the recursions, built symbolically on the expression graph.
//!
//! One module per algorithm, as in Pinocchio: [`kinematics`] (forward kinematics, frames, centre
//! of mass, GCOM), [`rnea`] (inverse dynamics, eqs 5-7), [`crba`] (the mass matrix), [`zmp`]
//! (eq 10 generalised) and [`derivatives`] (their exact Jacobians, by symbolic differentiation of
//! the graph).

pub mod crba;
pub mod derivatives;
pub mod kinematics;
pub mod rnea;
pub mod zmp;

use crate::error::{ensure, Result};
use crate::ir::Tree;
use crate::sym::{Graph, Id, LId, LaneGraph, Node, M3, V3};

/// The number of operations (not inputs, constants or sines) that `outputs` need.
fn operations(g: &Graph, outputs: &[Vec<Id>]) -> usize {
    let roots: Vec<Id> = outputs.iter().flatten().copied().collect();
    g.reachable(&roots)
        .into_iter()
        .filter(|&n| {
            !matches!(
                g.node(n),
                Node::Const(_) | Node::Var(_) | Node::Sin(_) | Node::Cos(_)
            )
        })
        .count()
}

/// Jacobians of a vector of outputs with respect to q, qd and qdd: `[output][joint]`.
#[derive(Debug, Clone)]
pub struct Jacobians {
    /// d out / d q.
    pub dq: Vec<Vec<Id>>,
    /// d out / d qd.
    pub dqd: Vec<Vec<Id>>,
    /// d out / d qdd.
    pub dqdd: Vec<Vec<Id>>,
}

/// Jacobians in four-lane form: `[output][chunk]`, chunk `k` holding the derivatives with
/// respect to joints `4k .. 4k + 3` (see [`derivatives::lane_jacobian`]).
#[derive(Debug, Clone)]
pub struct LaneJacobians {
    /// d out / d q.
    pub dq: Vec<Vec<LId>>,
    /// d out / d qd.
    pub dqd: Vec<Vec<LId>>,
    /// d out / d qdd, if computed in lanes.
    pub dqdd: Option<Vec<Vec<LId>>>,
}

/// Every generated quantity, as graph nodes.
#[derive(Debug)]
pub struct Program {
    /// The validated model.
    pub tree: Tree,
    /// The shared expression graph.
    pub graph: Graph,
    /// Joint torques / forces (eq 5).
    pub tau: Vec<Id>,
    /// Their Jacobians; `tau_jac.dqdd` is the joint-space mass matrix.
    pub tau_jac: Jacobians,
    /// World position of every named frame.
    pub frame_pos: Vec<V3>,
    /// d frame position / d q, per frame: `[axis][joint]`.
    pub frame_jac: Vec<Vec<Vec<Id>>>,
    /// `root_R_frame` of every named frame.
    pub frame_rot: Vec<M3>,
    /// Angular Jacobian of every named frame (`omega = J qd`, root axes): `[axis][joint]`.
    pub frame_ang_jac: Vec<Vec<Vec<Id>>>,
    /// Centre of mass of the moving bodies.
    pub com: V3,
    /// Its ground projection (eq 11).
    pub gcom: V3,
    /// The zero-moment point on the ground plane.
    pub zmp: V3,
    /// Its Jacobians.
    pub zmp_jac: Jacobians,
    /// The support force: what the stance foot transmits to the moving bodies (the rate of
    /// change of their momentum less gravity), root frame; the ZMP divides by its normal part.
    pub support_force: V3,
    /// Its Jacobians.
    pub support_force_jac: Jacobians,
    /// The lane graph of the four-lane Jacobians below, over `graph`'s scalars.
    pub lanes: LaneGraph,
    /// `tau_jac` along q and qd in lanes, which the fused code computes (built when asked
    /// for: `gait_model!(.., fused = false)` has no fused code).
    pub tau_lanes: Option<LaneJacobians>,
    /// `zmp_jac` in lanes, likewise.
    pub zmp_lanes: Option<LaneJacobians>,
}

impl Program {
    /// Builds every recursion of the model, and the lane Jacobians if `lanes`.
    pub fn build(tree: Tree, lanes: bool) -> Result<Program> {
        ensure!(
            tree.dof() > 0,
            "the model has no movable joint (revolute, continuous or prismatic)"
        );
        ensure!(
            tree.moving_mass() > 0.0,
            "the moving links have no mass: the centre of mass and the ZMP are undefined"
        );
        let mut g = Graph::new();
        let kin = kinematics::Kinematics::build(&mut g, &tree);
        let frame_pos: Vec<V3> = tree
            .frames
            .iter()
            .map(|f| kin.point(&mut g, f.body, f.offset.pos))
            .collect();
        let frame_jac = frame_pos
            .iter()
            .map(|p| derivatives::jacobian(&mut g, p, tree.dof(), derivatives::Wrt::Q))
            .collect();
        let frame_rot = tree
            .frames
            .iter()
            .map(|f| kin.rotation(&mut g, f.body, &f.offset.rot))
            .collect();
        let frame_ang_jac = tree
            .frames
            .iter()
            .map(|f| kin.angular_jacobian(&mut g, &tree, f.body))
            .collect();
        let com = kin.com(&mut g, &tree);
        let gcom = zmp::ground_projection(&mut g, &tree, com);
        let dynamics = rnea::Rnea::build(&mut g, &tree, &kin);
        let zmp = zmp::zmp(&mut g, &tree, &dynamics);
        let mut tau_jac = derivatives::jacobians(&mut g, &dynamics.tau, tree.dof());
        // The mass matrix d tau / d qdd is symmetric (M = sum J' I J, also with mimic joints,
        // J' M J): the lower triangle is computed and mirrored, which makes it exactly
        // symmetric and saves the upper one. (The lower one, d tau_i / d qdd_j for j <= i,
        // measured as the cheaper half: on biped4 `mass_matrix` goes from 149 to 106
        // operations, `rnea_derivatives` from 599 to 555; the upper one would save 1.)
        for i in 0..tree.dof() {
            for j in 0..i {
                tau_jac.dqdd[j][i] = tau_jac.dqdd[i][j];
            }
        }
        // The CRBA builds the same matrix with the composite inertia of each subtree once, where
        // the sweep carries each joint's unit acceleration through its whole subtree: fewer
        // operations on deep trees, not on short chains (biped4: 106 for the sweep). The one
        // with fewer operations is the mass matrix, in `mass_matrix` and in d tau / d qdd.
        let crba = crba::crba(&mut g, &tree, &kin);
        if operations(&g, &crba.mass) < operations(&g, &tau_jac.dqdd) {
            tau_jac.dqdd = crba.mass;
        }
        let mut zmp_jac = derivatives::jacobians(&mut g, &zmp, tree.dof());
        // d zmp / d qdd in closed form from the root wrench's qdd derivatives, when smaller than
        // the sweep (the ZMP's lanes then sweep q and qd only, as the torques' do).
        let zmp_dqdd = zmp::zmp_dqdd(&mut g, &tree, &dynamics, zmp, &crba.root_wrench_dqdd);
        let closed_zmp_dqdd = operations(&g, &zmp_dqdd) < operations(&g, &zmp_jac.dqdd);
        if closed_zmp_dqdd {
            zmp_jac.dqdd = zmp_dqdd;
        }
        let support_force = dynamics.root_force;
        let mut support_force_jac = derivatives::jacobians(&mut g, &support_force, tree.dof());
        // d f / d qdd is the CRBA's (the total mass times the centre of mass's Jacobian), when
        // that is smaller than the sweep.
        let force_dqdd = zmp::force_dqdd(&crba.root_wrench_dqdd);
        if operations(&g, &force_dqdd) < operations(&g, &support_force_jac.dqdd) {
            support_force_jac.dqdd = force_dqdd;
        }
        // The same Jacobians with four inputs to a lane node, for the AVX2 code (d tau / d qdd
        // stays the scalar mass matrix there, bit-identical to it).
        let mut lg = LaneGraph::new();
        let (tau_lanes, zmp_lanes) = if lanes {
            let tau =
                derivatives::lane_jacobians(&mut g, &mut lg, &dynamics.tau, tree.dof(), false);
            let zmp =
                derivatives::lane_jacobians(&mut g, &mut lg, &zmp, tree.dof(), !closed_zmp_dqdd);
            (Some(tau), Some(zmp))
        } else {
            (None, None)
        };
        Ok(Program {
            lanes: lg,
            tau_lanes,
            zmp_lanes,
            tau: dynamics.tau,
            tau_jac,
            frame_pos,
            frame_jac,
            frame_rot,
            frame_ang_jac,
            com,
            gcom,
            zmp,
            zmp_jac,
            support_force,
            support_force_jac,
            graph: g,
            tree,
        })
    }
}
