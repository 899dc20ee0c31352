//! Exact derivatives of the recursions, by symbolic differentiation of the graph.
//!
//! The graph of the RNEA is differentiated once per input variable; structural zeros (a torque
//! that does not depend on a joint, a Coriolis term without `qdd`) vanish by construction. Since
//! the torques are linear in `qdd`, `d tau / d qdd` is the joint-space mass matrix `M(q)`.

use super::Jacobians;
use crate::sym::{Graph, Id, Var};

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
    for j in 0..dof {
        let v = match wrt {
            Wrt::Q => Var::Q(j as u16),
            Wrt::Qd => Var::Qd(j as u16),
            Wrt::Qdd => Var::Qdd(j as u16),
        };
        for (row, d) in jac.iter_mut().zip(g.derivative(outputs, v)) {
            row[j] = d;
        }
    }
    jac
}

/// The Jacobians of `outputs` with respect to q, qd and qdd.
pub fn jacobians(g: &mut Graph, outputs: &[Id], dof: usize) -> Jacobians {
    Jacobians {
        dq: jacobian(g, outputs, dof, Wrt::Q),
        dqd: jacobian(g, outputs, dof, Wrt::Qd),
        dqdd: jacobian(g, outputs, dof, Wrt::Qdd),
    }
}
