//! Stage 4: the recursions, built symbolically on the expression graph.
//!
//! One module per algorithm, as in Pinocchio: [`kinematics`] (forward kinematics, frames, centre
//! of mass, GCOM), [`rnea`] (inverse dynamics, eqs 5-7), [`crba`] (the mass matrix), [`zmp`]
//! (eq 10 generalised) and their exact Jacobians: [`derivatives`] (forward-mode sweeps, by
//! symbolic differentiation of the graph) and [`rnea_derivatives`] (the analytical derivatives
//! of Carpentier and Mansard), whichever needs fewer operations ([`choice`]).

pub mod choice;
pub mod crba;
pub mod derivatives;
pub mod kinematics;
pub mod rnea;
pub mod rnea_derivatives;
pub mod zmp;

use crate::error::{ensure, Result};
use crate::ir::Tree;
pub use choice::{analytical_not_covered, Choice, Derivatives};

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
    /// How d out / d q and d out / d qd were chosen, where both ways were built.
    pub analytical: Option<Choice>,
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
    /// Builds every recursion of the model, and the lane Jacobians if `lanes`, with the
    /// Jacobians along q and qd built as `how` says.
    pub fn build(tree: Tree, lanes: bool, how: Derivatives) -> Result<Program> {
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
        let frames = Frames::build(&mut g, &tree, &kin);
        let com = kin.com(&mut g, &tree);
        let gcom = zmp::ground_projection(&mut g, &tree, com);
        let dynamics = rnea::Rnea::build(&mut g, &tree, &kin);
        let analytical = match how {
            Derivatives::Sweeps => None,
            _ => rnea_derivatives::build(&mut g, &tree, &kin),
        };
        if how == Derivatives::Analytical {
            if let Some(joint) = rnea_derivatives::curved(&mut g, &tree) {
                return Err(analytical_not_covered(&joint));
            }
        }
        let zmp = zmp::zmp(&mut g, &tree, &dynamics);
        let wanted = (how, analytical.as_ref());
        let (mut tau_jac, crba) = torque_jacobians(&mut g, &tree, &kin, &dynamics, wanted);
        let (mut zmp_jac, closed_zmp_dqdd) =
            zmp_jacobians(&mut g, &tree, &dynamics, zmp, &crba, wanted);
        let support_force = dynamics.root_force;
        let support_force_jac = force_jacobians(&mut g, &tree, support_force, &crba, wanted);
        // The same Jacobians with four inputs to a lane node, for the AVX2 code (d tau / d qdd
        // stays the scalar mass matrix there, bit-identical to it).
        let mut lg = LaneGraph::new();
        // The fused code runs the lanes unless the analytical derivatives need clearly fewer
        // operations ([`Choice::fused_in_lanes`]).
        let (tau_lanes, zmp_lanes) = if lanes && how != Derivatives::Analytical {
            let tau =
                derivatives::lane_jacobians(&mut g, &mut lg, &dynamics.tau, tree.dof(), false);
            let zmp_l =
                derivatives::lane_jacobians(&mut g, &mut lg, &zmp, tree.dof(), !closed_zmp_dqdd);
            (
                choice::keep_lanes(&g, &lg, &dynamics.tau, &mut tau_jac, tau),
                choice::keep_lanes(&g, &lg, &zmp, &mut zmp_jac, zmp_l),
            )
        } else {
            (None, None)
        };
        Ok(Program {
            lanes: lg,
            tau_lanes,
            zmp_lanes,
            tau: dynamics.tau,
            tau_jac,
            frame_pos: frames.pos,
            frame_jac: frames.jac,
            frame_rot: frames.rot,
            frame_ang_jac: frames.ang_jac,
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

/// The named frames' poses and Jacobians.
struct Frames {
    pos: Vec<V3>,
    jac: Vec<Vec<Vec<Id>>>,
    rot: Vec<M3>,
    ang_jac: Vec<Vec<Vec<Id>>>,
}

impl Frames {
    fn build(g: &mut Graph, tree: &Tree, kin: &kinematics::Kinematics) -> Frames {
        let pos: Vec<V3> = tree
            .frames
            .iter()
            .map(|f| kin.point(g, f.body, f.offset.pos))
            .collect();
        let jac = pos
            .iter()
            .map(|p| derivatives::jacobian(g, p, tree.dof(), derivatives::Wrt::Q))
            .collect();
        let rot = tree
            .frames
            .iter()
            .map(|f| kin.rotation(g, f.body, &f.offset.rot))
            .collect();
        let ang_jac = tree
            .frames
            .iter()
            .map(|f| kin.angular_jacobian(g, tree, f.body))
            .collect();
        Frames {
            pos,
            jac,
            rot,
            ang_jac,
        }
    }
}

/// What the macro asked for, and the analytical derivatives where they apply.
type Wanted<'a> = (Derivatives, Option<&'a rnea_derivatives::Analytical>);

/// The torques' Jacobians (the mass matrix by the sweep or the CRBA, whichever is smaller; along
/// q and qd by the sweeps or the analytical derivatives), and the CRBA.
fn torque_jacobians(
    g: &mut Graph,
    tree: &Tree,
    kin: &kinematics::Kinematics,
    dynamics: &rnea::Rnea,
    (how, analytical): Wanted,
) -> (Jacobians, crba::Crba) {
    let mut tau_jac = derivatives::jacobians(g, &dynamics.tau, tree.dof());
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
    let crba = crba::crba(g, tree, kin);
    if operations(g, &crba.mass) < operations(g, &tau_jac.dqdd) {
        tau_jac.dqdd = crba.mass.clone();
    }
    if let Some(an) = analytical {
        let (dq, dqd) = (an.tau_dq.clone(), an.tau_dqd.clone());
        choice::choose(g, how, &dynamics.tau, &mut tau_jac, dq, dqd);
    }
    (tau_jac, crba)
}

/// The ZMP's Jacobians, and whether d zmp / d qdd is in closed form.
fn zmp_jacobians(
    g: &mut Graph,
    tree: &Tree,
    dynamics: &rnea::Rnea,
    zmp: V3,
    crba: &crba::Crba,
    (how, analytical): Wanted,
) -> (Jacobians, bool) {
    let mut zmp_jac = derivatives::jacobians(g, &zmp, tree.dof());
    // d zmp / d qdd in closed form from the root wrench's qdd derivatives, when smaller than
    // the sweep (the ZMP's lanes then sweep q and qd only, as the torques' do).
    let zmp_dqdd = zmp::zmp_jacobian(g, tree, dynamics, zmp, &crba.root_wrench_dqdd);
    let closed_zmp_dqdd = operations(g, &zmp_dqdd) < operations(g, &zmp_jac.dqdd);
    if closed_zmp_dqdd {
        zmp_jac.dqdd = zmp_dqdd;
    }
    // Along q and qd, from the analytical derivatives of the root wrench, the same way.
    if let Some(an) = analytical {
        let dq = zmp::zmp_jacobian(g, tree, dynamics, zmp, &an.wrench_dq);
        let dqd = zmp::zmp_jacobian(g, tree, dynamics, zmp, &an.wrench_dqd);
        choice::choose(g, how, &zmp, &mut zmp_jac, dq, dqd);
    }
    (zmp_jac, closed_zmp_dqdd)
}

/// The support force's Jacobians.
fn force_jacobians(
    g: &mut Graph,
    tree: &Tree,
    support_force: V3,
    crba: &crba::Crba,
    (how, analytical): Wanted,
) -> Jacobians {
    let mut jac = derivatives::jacobians(g, &support_force, tree.dof());
    // d f / d qdd is the CRBA's (the total mass times the centre of mass's Jacobian), when
    // that is smaller than the sweep.
    let force_dqdd = zmp::force_jacobian(&crba.root_wrench_dqdd);
    if operations(g, &force_dqdd) < operations(g, &jac.dqdd) {
        jac.dqdd = force_dqdd;
    }
    if let Some(an) = analytical {
        let (dq, dqd) = (
            zmp::force_jacobian(&an.wrench_dq),
            zmp::force_jacobian(&an.wrench_dqd),
        );
        choice::choose(g, how, &support_force, &mut jac, dq, dqd);
    }
    jac
}
