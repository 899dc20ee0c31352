//! Exact derivatives of the recursions, by symbolic differentiation of the graph: forward-mode
//! sweeps.
//!
//! The graph of the RNEA is differentiated once per input variable; structural zeros (a torque
//! that does not depend on a joint, a Coriolis term without `qdd`) vanish by construction. Since
//! the torques are linear in `qdd`, `d tau / d qdd` is the joint-space mass matrix `M(q)`. Each
//! sweep carries its variable's tangents through the whole subtree it moves; on large trees the
//! analytical derivatives ([`super::rnea_derivatives`]) take fewer operations.

use super::{Jacobians, LaneJacobians};
use crate::sym::{Graph, Id, LId, LaneGraph, Var};

/// Which input a Jacobian is taken with respect to.
#[derive(Clone, Copy, Debug)]
pub enum Wrt {
    /// Joint positions.
    Q,
    /// Joint velocities.
    Qd,
    /// Joint accelerations.
    Qdd,
}

/// `d outputs / d wrt`, as `[output][joint]`.
pub fn jacobian(g: &mut Graph, outputs: &[Id], dof: usize, wrt: Wrt) -> Vec<Vec<Id>> {
    let mut jac = vec![vec![crate::sym::ZERO; dof]; outputs.len()];
    let order = g.reachable(outputs);
    for j in 0..dof {
        let v = match wrt {
            Wrt::Q => Var::Q(j as u16),
            Wrt::Qd => Var::Qd(j as u16),
            Wrt::Qdd => Var::Qdd(j as u16),
        };
        for (row, d) in jac.iter_mut().zip(g.derivative_over(&order, outputs, v)) {
            row[j] = d;
        }
    }
    jac
}

/// `d outputs / d wrt` in lanes, as `[output][chunk]`: chunk `k` carries the derivatives with
/// respect to joints `4k .. 4k + 3` (lanes past the last joint are zero).
pub fn lane_jacobian(
    g: &mut Graph,
    lg: &mut LaneGraph,
    outputs: &[Id],
    dof: usize,
    wrt: Wrt,
) -> Vec<Vec<LId>> {
    let chunks = dof.div_ceil(4);
    let mut jac = vec![Vec::with_capacity(chunks); outputs.len()];
    let order = g.reachable(outputs);
    for k in 0..chunks {
        let lane_of = |v: Var| {
            let j = match (wrt, v) {
                (Wrt::Q, Var::Q(j)) | (Wrt::Qd, Var::Qd(j)) | (Wrt::Qdd, Var::Qdd(j)) => j as usize,
                _ => return None,
            };
            (j / 4 == k).then_some(j % 4)
        };
        for (row, d) in jac
            .iter_mut()
            .zip(g.tangents_over(lg, &order, outputs, lane_of))
        {
            row.push(d);
        }
    }
    jac
}

/// [`lane_jacobian`] with respect to q and qd, and qdd if `with_qdd`.
pub fn lane_jacobians(
    g: &mut Graph,
    lg: &mut LaneGraph,
    outputs: &[Id],
    dof: usize,
    with_qdd: bool,
) -> LaneJacobians {
    LaneJacobians {
        dq: lane_jacobian(g, lg, outputs, dof, Wrt::Q),
        dqd: lane_jacobian(g, lg, outputs, dof, Wrt::Qd),
        dqdd: with_qdd.then(|| lane_jacobian(g, lg, outputs, dof, Wrt::Qdd)),
    }
}

/// The Jacobians of `outputs` with respect to q, qd and qdd.
pub fn jacobians(g: &mut Graph, outputs: &[Id], dof: usize) -> Jacobians {
    Jacobians {
        dq: jacobian(g, outputs, dof, Wrt::Q),
        dqd: jacobian(g, outputs, dof, Wrt::Qd),
        dqdd: jacobian(g, outputs, dof, Wrt::Qdd),
        analytical: None,
    }
}
