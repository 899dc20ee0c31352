//! Stage 4: the recursions, built symbolically on the expression graph.
//!
//! One module per algorithm, as in Pinocchio: [`kinematics`] (forward kinematics, frames, centre
//! of mass, GCOM), [`rnea`] (inverse dynamics, eqs 5-7), [`crba`] (the mass matrix), [`zmp`]
//! (eq 10 generalised) and their exact Jacobians: [`derivatives`] (forward-mode sweeps, by
//! symbolic differentiation of the graph) and [`rnea_derivatives`] (the analytical derivatives
//! of Carpentier and Mansard), whichever needs fewer operations.

pub mod crba;
pub mod derivatives;
pub mod kinematics;
pub mod rnea;
pub mod rnea_derivatives;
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
    /// How d out / d q and d out / d qd were chosen, where both ways were built.
    pub analytical: Option<Choice>,
}

/// The choice between the forward-mode sweeps and the analytical derivatives for a function's
/// Jacobians along q and qd, by the operations the whole function needs each way.
#[derive(Debug, Clone, Copy)]
pub struct Choice {
    /// The function's operations with the analytical derivatives.
    pub analytical: usize,
    /// With the sweeps.
    pub sweeps: usize,
    /// With the sweeps in four-lane vectors, a lane operation counted once (the fused code's
    /// alternative), where lanes are built.
    pub lanes: Option<usize>,
    /// What the macro's options asked for.
    pub how: Derivatives,
}

/// The share of the lane sweeps' operations below which the analytical derivatives, in
/// scalars, replace them in the fused code. Measured on the peer benchmark's robots
/// (docs/performance.md): at equal counts the lane code runs faster (panda's ZMP, 0.99 of the
/// lanes' count: 1.6 us against 1.0 us); at 0.7 the scalar code does (talos's ZMP: 9.4 us
/// against about 15 us).
const SCALAR_OVER_LANES: f64 = 0.9;

impl Choice {
    /// Whether the analytical derivatives are taken (in the portable code, and in the fused
    /// code unless it runs the lanes).
    pub fn taken(&self) -> bool {
        match self.how {
            Derivatives::Auto => self.analytical < self.sweeps,
            Derivatives::Analytical => true,
            Derivatives::Sweeps => false,
        }
    }

    /// Whether the fused code runs the sweeps in lanes.
    pub fn fused_in_lanes(&self) -> bool {
        let Some(lanes) = self.lanes else {
            return false;
        };
        match self.how {
            Derivatives::Auto => {
                !(self.taken() && (self.analytical as f64) < SCALAR_OVER_LANES * lanes as f64)
            }
            Derivatives::Analytical => false,
            Derivatives::Sweeps => true,
        }
    }

    /// The sentences of the generated doc comment.
    pub fn doc(&self) -> String {
        const AN: &str = "the analytical derivatives (Carpentier and Mansard, RSS 2018)";
        const SW: &str = "forward-mode sweeps";
        let (taken, other, n, m) = if self.taken() {
            (AN, SW, self.analytical, self.sweeps)
        } else {
            (SW, AN, self.sweeps, self.analytical)
        };
        let asked = if self.how == Derivatives::Auto {
            ""
        } else {
            " (as the macro's `derivatives` option asks)"
        };
        let mut doc = format!(
            "The Jacobians along q and qd are {taken}{asked}: {n} operations for the whole \
             function, against {m} with {other}."
        );
        if let Some(lanes) = self.lanes {
            let code = if self.fused_in_lanes() {
                format!("run the sweeps in four-lane vectors instead ({lanes} operations)")
            } else {
                format!("run {taken} too (the sweeps in four-lane vectors: {lanes} operations)")
            };
            if self.taken() || !self.fused_in_lanes() {
                doc += &format!(" CPUs with AVX2 and FMA {code}.");
            }
        }
        doc
    }
}

/// `lanes`, if the fused code is to run them; their operations go into `jac`'s choice.
fn keep_lanes(
    g: &Graph,
    lg: &LaneGraph,
    value: &[Id],
    jac: &mut Jacobians,
    lanes: LaneJacobians,
) -> Option<LaneJacobians> {
    let ops = lane_operations(g, lg, value, jac, &lanes);
    match &mut jac.analytical {
        Some(c) => {
            c.lanes = Some(ops);
            c.fused_in_lanes().then_some(lanes)
        }
        None => Some(lanes),
    }
}

/// The operations of a function computed with its Jacobians along q and qd in `lanes` (a lane
/// operation counted once): the lane nodes, and the scalars they and `value` need (`jac.dqdd`
/// too unless it is in lanes).
fn lane_operations(
    g: &Graph,
    lg: &LaneGraph,
    value: &[Id],
    jac: &Jacobians,
    lanes: &LaneJacobians,
) -> usize {
    let out: Vec<LId> = [&lanes.dq, &lanes.dqd]
        .into_iter()
        .chain(lanes.dqdd.as_ref())
        .flatten()
        .flatten()
        .copied()
        .collect();
    let order = lg.reachable(&out);
    let lane_ops = order
        .iter()
        .filter(|&&n| !matches!(lg.node(n), crate::sym::LNode::Const(_)))
        .count();
    let mut scalars = vec![value.to_vec(), lg.scalars(&order)];
    if lanes.dqdd.is_none() {
        scalars.push(jac.dqdd.concat());
    }
    lane_ops + operations(g, &scalars)
}

/// How the Jacobians along q and qd are built (`gait_model!(.., derivatives = "..")`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Derivatives {
    /// Per function, the way that needs fewer operations (the default).
    Auto,
    /// The analytical derivatives wherever they apply (an error where they do not).
    Analytical,
    /// The forward-mode sweeps.
    Sweeps,
}

/// The error of `derivatives = "analytical"` on a model with a curved coupling at `joint`.
pub fn analytical_not_covered(joint: &str) -> crate::error::Error {
    crate::error::Error::new(format!(
        "`derivatives = \"analytical\"`: joint `{joint}` follows its coordinate along a curve \
         (a spline or a polynomial), which the analytical derivatives do not cover; use \
         \"auto\" or \"sweeps\""
    ))
}

/// Takes the analytical `dq` and `dqd` into `jac` when the function (`value` and the three
/// Jacobians) needs fewer operations with them, or when `how` says so.
fn choose(
    g: &Graph,
    how: Derivatives,
    value: &[Id],
    jac: &mut Jacobians,
    dq: Vec<Vec<Id>>,
    dqd: Vec<Vec<Id>>,
) {
    let count = |dq: &[Vec<Id>], dqd: &[Vec<Id>]| {
        let outputs: Vec<Vec<Id>> =
            [value.to_vec(), dq.concat(), dqd.concat(), jac.dqdd.concat()].into();
        operations(g, &outputs)
    };
    let choice = Choice {
        analytical: count(&dq, &dqd),
        sweeps: count(&jac.dq, &jac.dqd),
        lanes: None,
        how,
    };
    if choice.taken() {
        jac.dq = dq;
        jac.dqd = dqd;
    }
    jac.analytical = Some(choice);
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
        if let Some(an) = &analytical {
            choose(
                &g,
                how,
                &dynamics.tau,
                &mut tau_jac,
                an.tau_dq.clone(),
                an.tau_dqd.clone(),
            );
        }
        let mut zmp_jac = derivatives::jacobians(&mut g, &zmp, tree.dof());
        // d zmp / d qdd in closed form from the root wrench's qdd derivatives, when smaller than
        // the sweep (the ZMP's lanes then sweep q and qd only, as the torques' do).
        let zmp_dqdd = zmp::zmp_jacobian(&mut g, &tree, &dynamics, zmp, &crba.root_wrench_dqdd);
        let closed_zmp_dqdd = operations(&g, &zmp_dqdd) < operations(&g, &zmp_jac.dqdd);
        if closed_zmp_dqdd {
            zmp_jac.dqdd = zmp_dqdd;
        }
        // Along q and qd, from the analytical derivatives of the root wrench, the same way.
        if let Some(an) = &analytical {
            let dq = zmp::zmp_jacobian(&mut g, &tree, &dynamics, zmp, &an.wrench_dq);
            let dqd = zmp::zmp_jacobian(&mut g, &tree, &dynamics, zmp, &an.wrench_dqd);
            choose(&g, how, &zmp, &mut zmp_jac, dq, dqd);
        }
        let support_force = dynamics.root_force;
        let mut support_force_jac = derivatives::jacobians(&mut g, &support_force, tree.dof());
        // d f / d qdd is the CRBA's (the total mass times the centre of mass's Jacobian), when
        // that is smaller than the sweep.
        let force_dqdd = zmp::force_jacobian(&crba.root_wrench_dqdd);
        if operations(&g, &force_dqdd) < operations(&g, &support_force_jac.dqdd) {
            support_force_jac.dqdd = force_dqdd;
        }
        if let Some(an) = &analytical {
            let (dq, dqd) = (
                zmp::force_jacobian(&an.wrench_dq),
                zmp::force_jacobian(&an.wrench_dqd),
            );
            choose(&g, how, &support_force, &mut support_force_jac, dq, dqd);
        }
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
                keep_lanes(&g, &lg, &dynamics.tau, &mut tau_jac, tau),
                keep_lanes(&g, &lg, &zmp, &mut zmp_jac, zmp_l),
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
