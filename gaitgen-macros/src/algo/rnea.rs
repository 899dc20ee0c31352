//! The recursive Newton-Euler algorithm (paper eqs 5-7), in body coordinates.
//!
//! Forward pass (eq 7), root to leaves, with the base accelerating at `-g` so that gravity enters
//! as an inertial force:
//! `w_i = E^T w_p + u qd`, `wd_i = E^T wd_p + (E^T w_p) x u qd + u qdd`,
//! `a_i = E^T (a_p + wd_p x p + w_p x (w_p x p))` (plus `2 w_i x u qd + u qdd` for a prismatic
//! joint), where `E` is `parent_R_body` and `p` the body origin in the parent frame.
//! Newton-Euler per body about its centre of mass `c`: `F = m (a + wd x c + w x (w x c))`,
//! `N = I wd + w x (I w)`.
//! Backward pass (eq 6), leaves to root: `f_i = F + sum E_k f_k`,
//! `n_i = N + c x F + sum (E_k n_k + p_k x E_k f_k)`; the joint torque is the axial component
//! `tau_i = u . n_i` (revolute, eq 5) or the axial force `u . f_i` (prismatic).

use super::kinematics::{coupling, joint_acceleration, joint_velocity, Kinematics};
use crate::ir::{JointKind, Tree};
use crate::sym::{Graph, Id, V3};

/// The symbolic result of the RNEA.
#[derive(Debug)]
pub struct Rnea {
    /// Joint torques (revolute) or forces (prismatic), generalised-coordinate order.
    pub tau: Vec<Id>,
    /// Force the root exerts on the moving bodies, root frame (the ground reaction when the root
    /// is the stance foot).
    pub root_force: V3,
    /// Moment of that wrench about the root origin, root frame.
    pub root_moment: V3,
}

impl Rnea {
    /// Builds the forward and backward recursions.
    ///
    /// (Root coordinates with the rotations by angle sums of [`super::kinematics::AxisAngle`]
    /// were tried for planar chains: shorter dependency chains, but 131 operations instead of
    /// 105 on biped4, and slower: 70 ns against 47 ns. Body coordinates it is.)
    pub fn build(g: &mut Graph, tree: &Tree, kin: &Kinematics) -> Rnea {
        let motion = forward(g, tree, kin);
        let (f, m) = body_wrenches(g, tree, &motion);
        let (f, m, root_force, root_moment) = backward(g, tree, kin, f, m);
        Rnea {
            tau: generalised_forces(g, tree, &f, &m),
            root_force,
            root_moment,
        }
    }
}

/// Each body's angular velocity and acceleration and its origin's acceleration (gravity
/// included, as the root's upward acceleration), body frame.
struct Motion {
    w: Vec<V3>,
    wd: Vec<V3>,
    a: Vec<V3>,
}

/// The forward pass, root to leaves.
fn forward(g: &mut Graph, tree: &Tree, kin: &Kinematics) -> Motion {
    let n = tree.bodies.len();
    let zero = g.v_const([0.0; 3]);
    let mut w = vec![zero; n];
    let mut wd = vec![zero; n];
    let mut a = vec![zero; n];
    a[0] = g.v_const(tree.gravity.map(|x| -x));
    for (i, body) in tree.bodies.iter().enumerate().skip(1) {
        let joint = body.joint.as_ref().expect("non-root bodies have a joint");
        let p = body.parent.expect("non-root bodies have a parent");
        let e = &kin.rel_rot[i];
        let r = kin.rel_pos[i];
        let qd = joint_velocity(g, joint);
        let qdd = joint_acceleration(g, joint);
        let u = g.v_const(joint.axis);
        let u_qd = g.v_scale(qd, u);
        let u_qdd = g.v_scale(qdd, u);
        // Acceleration of the body origin, parent frame.
        let t1 = g.cross(wd[p], r);
        let t2 = g.cross(w[p], r);
        let t3 = g.cross(w[p], t2);
        let acc = g.v_add(a[p], t1);
        let acc = g.v_add(acc, t3);
        let w_in = g.mat_t_vec(e, w[p]);
        let wd_in = g.mat_t_vec(e, wd[p]);
        let acc_in = g.mat_t_vec(e, acc);
        match joint.kind {
            JointKind::Revolute => {
                w[i] = g.v_add(w_in, u_qd);
                let coriolis = g.cross(w_in, u_qd);
                let s = g.v_add(wd_in, coriolis);
                wd[i] = g.v_add(s, u_qdd);
                a[i] = acc_in;
            }
            JointKind::Prismatic => {
                w[i] = w_in;
                wd[i] = wd_in;
                let two = g.constant(2.0);
                let c = g.cross(w_in, u_qd);
                let c2 = g.v_scale(two, c);
                let s = g.v_add(acc_in, c2);
                a[i] = g.v_add(s, u_qdd);
            }
        }
    }
    Motion { w, wd, a }
}

/// Each body's inertial wrench (less gravity's), about its origin, body frame: force and moment.
fn body_wrenches(g: &mut Graph, tree: &Tree, motion: &Motion) -> (Vec<V3>, Vec<V3>) {
    let n = tree.bodies.len();
    let zero = g.v_const([0.0; 3]);
    let (w, wd, a) = (&motion.w, &motion.wd, &motion.a);
    let mut f = vec![zero; n];
    let mut m = vec![zero; n];
    for (i, body) in tree.bodies.iter().enumerate().skip(1) {
        let inertia = &body.inertia;
        let c = g.v_const(inertia.com);
        let t1 = g.cross(wd[i], c);
        let t2 = g.cross(w[i], c);
        let t3 = g.cross(w[i], t2);
        let ac = g.v_add(a[i], t1);
        let ac = g.v_add(ac, t3);
        let mass = g.constant(inertia.mass);
        let force = g.v_scale(mass, ac);
        let ic = g.m_const(inertia.inertia);
        let iwd = g.mat_vec(&ic, wd[i]);
        let iw = g.mat_vec(&ic, w[i]);
        let gyro = g.cross(w[i], iw);
        let torque = g.v_add(iwd, gyro);
        let cf = g.cross(c, force);
        f[i] = force;
        m[i] = g.v_add(torque, cf);
    }
    (f, m)
}

/// The backward pass, leaves to root (children have larger indices than their parents): each
/// body's wrench with its subtree's, and the wrench the root transmits (root frame, about its
/// origin).
#[allow(clippy::type_complexity)]
fn backward(
    g: &mut Graph,
    tree: &Tree,
    kin: &Kinematics,
    mut f: Vec<V3>,
    mut m: Vec<V3>,
) -> (Vec<V3>, Vec<V3>, V3, V3) {
    let zero = g.v_const([0.0; 3]);
    let mut root_force = zero;
    let mut root_moment = zero;
    for i in (1..tree.bodies.len()).rev() {
        let p = tree.bodies[i]
            .parent
            .expect("non-root bodies have a parent");
        let e = &kin.rel_rot[i];
        let r = kin.rel_pos[i];
        let fp = g.mat_vec(e, f[i]);
        let np = g.mat_vec(e, m[i]);
        let lever = g.cross(r, fp);
        let np = g.v_add(np, lever);
        if p == 0 {
            root_force = g.v_add(root_force, fp);
            root_moment = g.v_add(root_moment, np);
        } else {
            f[p] = g.v_add(f[p], fp);
            m[p] = g.v_add(m[p], np);
        }
    }
    (f, m, root_force, root_moment)
}

/// The generalised force of each coordinate: the axial component at its joint, plus `f'(q)`
/// times that of every joint that follows it through a coupling `f` (virtual work).
fn generalised_forces(g: &mut Graph, tree: &Tree, f: &[V3], m: &[V3]) -> Vec<Id> {
    let mut tau = vec![crate::sym::ZERO; tree.dof()];
    for (i, body) in tree.bodies.iter().enumerate().skip(1) {
        let joint = body.joint.as_ref().expect("non-root bodies have a joint");
        let u = g.v_const(joint.axis);
        let axial = match joint.kind {
            JointKind::Revolute => g.dot(u, m[i]),
            JointKind::Prismatic => g.dot(u, f[i]),
        };
        let k = coupling(g, joint, 1);
        let share = g.mul(k, axial);
        tau[joint.coordinate] = g.add(tau[joint.coordinate], share);
    }
    tau
}
