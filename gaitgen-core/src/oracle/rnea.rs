//! Interpreted recursive Newton-Euler algorithm (eqs 5-7): loops over the bodies.

use super::kinematics::{poses, Poses};
use super::scalar::*;
use crate::tree::{JointKind, TreeModel};

/// Torques and the wrench the root transmits to the moving bodies (root frame, moment about the
/// root origin).
#[derive(Clone, Debug)]
pub struct Wrenches<S> {
    /// Joint torques / forces.
    pub tau: Vec<S>,
    /// Force on the moving bodies from the root.
    pub root_force: V3<S>,
    /// Moment of that wrench about the root origin.
    pub root_moment: V3<S>,
}

/// Runs the forward and backward passes.
pub fn rnea<S: Scalar>(tree: &TreeModel, q: &[S], qd: &[S], qdd: &[S]) -> Wrenches<S> {
    rnea_on(tree, &poses(tree, q), q, qd, qdd)
}

/// [`rnea`] on the poses `p` of `q` ([`poses`]), for callers that need them too.
pub fn rnea_on<S: Scalar>(
    tree: &TreeModel,
    p: &Poses<S>,
    q: &[S],
    qd: &[S],
    qdd: &[S],
) -> Wrenches<S> {
    let n = tree.bodies.len();
    let zero = v_const::<S>([0.0; 3]);
    let mut w = vec![zero; n];
    let mut wd = vec![zero; n];
    let mut a = vec![zero; n];
    a[0] = v_const(tree.gravity.map(|g| -g));
    let mut f = vec![zero; n];
    let mut m = vec![zero; n];
    for (i, body) in tree.bodies.iter().enumerate().skip(1) {
        let (Some(joint), Some(par)) = (&body.joint, body.parent) else {
            continue;
        };
        let e = &p.rel_rot[i];
        let r = p.rel_pos[i];
        let u = v_const::<S>(joint.axis);
        let acc_parent = add(
            add(a[par], cross(wd[par], r)),
            cross(w[par], cross(w[par], r)),
        );
        let w_in = mat_t_vec(e, w[par]);
        let wd_in = mat_t_vec(e, wd[par]);
        let acc = mat_t_vec(e, acc_parent);
        // The joint's rates through its coupling `x = f(q)`: `xd = f' qd`,
        // `xdd = f' qdd + f'' qd^2`.
        let (qc, qdc) = (q[joint.coordinate], qd[joint.coordinate]);
        let k = coupled(&joint.coupling, qc, 1);
        let xd = k * qdc;
        let xdd = k * qdd[joint.coordinate] + coupled(&joint.coupling, qc, 2) * qdc * qdc;
        match joint.kind {
            JointKind::Revolute => {
                w[i] = add(w_in, scale(xd, u));
                wd[i] = add(add(wd_in, cross(w_in, scale(xd, u))), scale(xdd, u));
                a[i] = acc;
            }
            JointKind::Prismatic => {
                w[i] = w_in;
                wd[i] = wd_in;
                let coriolis = scale(S::from_f64(2.0), cross(w_in, scale(xd, u)));
                a[i] = add(add(acc, coriolis), scale(xdd, u));
            }
        }
        let c = v_const::<S>(body.com);
        let ac = add(add(a[i], cross(wd[i], c)), cross(w[i], cross(w[i], c)));
        let force = scale(S::from_f64(body.mass), ac);
        let ic = m_const::<S>(body.inertia);
        let torque = add(mat_vec(&ic, wd[i]), cross(w[i], mat_vec(&ic, w[i])));
        f[i] = force;
        m[i] = add(torque, cross(c, force));
    }
    let mut root_force = zero;
    let mut root_moment = zero;
    for i in (1..n).rev() {
        let Some(par) = tree.bodies[i].parent else {
            continue;
        };
        let fp = mat_vec(&p.rel_rot[i], f[i]);
        let np = add(mat_vec(&p.rel_rot[i], m[i]), cross(p.rel_pos[i], fp));
        if par == 0 {
            root_force = add(root_force, fp);
            root_moment = add(root_moment, np);
        } else {
            f[par] = add(f[par], fp);
            m[par] = add(m[par], np);
        }
    }
    // Generalised forces by virtual work: each joint's axial component, times its rate per unit
    // rate of the coordinate that drives it (`f'(q)`), goes to that coordinate.
    let mut tau = vec![S::from_f64(0.0); tree.dof()];
    for (i, b) in tree.bodies.iter().enumerate().skip(1) {
        let Some(j) = &b.joint else { continue };
        let axial = match j.kind {
            JointKind::Prismatic => dot(v_const(j.axis), f[i]),
            JointKind::Revolute => dot(v_const(j.axis), m[i]),
        };
        let k = coupled(&j.coupling, q[j.coordinate], 1);
        tau[j.coordinate] = tau[j.coordinate] + k * axial;
    }
    Wrenches {
        tau,
        root_force,
        root_moment,
    }
}

/// The ZMP from the root wrench: `p = (e x n) / (e . f)`.
pub fn zmp<S: Scalar>(tree: &TreeModel, q: &[S], qd: &[S], qdd: &[S]) -> V3<S> {
    zmp_of(tree, &rnea(tree, q, qd, qdd))
}

/// The ZMP of the root wrench of `w` ([`rnea`]): `p = (e x n) / (e . f)`, `e` the upward
/// vertical.
pub fn zmp_of<S: Scalar>(tree: &TreeModel, w: &Wrenches<S>) -> V3<S> {
    let e = v_const::<S>(tree.up());
    let den = dot(e, w.root_force);
    cross(e, w.root_moment).map(|x| x / den)
}
