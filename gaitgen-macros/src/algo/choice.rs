//! The choice between the forward-mode sweeps and the analytical derivatives, per function:
//! by the operations each way needs, and for the fused code against the lanes.

use super::{operations, Jacobians, LaneJacobians};
use crate::sym::{Graph, Id, LId, LaneGraph};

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
pub fn keep_lanes(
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
pub fn choose(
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
