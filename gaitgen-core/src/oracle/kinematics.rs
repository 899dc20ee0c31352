//! Interpreted forward kinematics: a loop over the bodies of a [`TreeModel`].

use super::scalar::*;
use crate::tree::{JointKind, TreeModel};

/// Relative and world poses of every body.
#[derive(Clone, Debug)]
pub struct Poses<S> {
    /// `parent_R_body`.
    pub rel_rot: Vec<M3<S>>,
    /// Body origin in the parent frame.
    pub rel_pos: Vec<V3<S>>,
    /// `root_R_body`.
    pub rot: Vec<M3<S>>,
    /// Body origin in the root frame.
    pub pos: Vec<V3<S>>,
}

/// Rotation by `angle` about unit axis `u`: `c E + s [u]x + (1 - c) u u^T`.
fn rodrigues<S: Scalar>(u: [f64; 3], angle: S) -> M3<S> {
    let (s, c) = (angle.sin(), angle.cos());
    let one = S::from_f64(1.0);
    let k = [[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]];
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let e = if i == j { c } else { S::from_f64(0.0) };
            e + s * S::from_f64(k[i][j]) + (one - c) * S::from_f64(u[i] * u[j])
        })
    })
}

/// Poses of all bodies at `q`.
pub fn poses<S: Scalar>(tree: &TreeModel, q: &[S]) -> Poses<S> {
    let n = tree.bodies.len();
    let eye = m_const::<S>([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    let zero = v_const::<S>([0.0; 3]);
    let mut p = Poses {
        rel_rot: vec![eye; n],
        rel_pos: vec![zero; n],
        rot: vec![eye; n],
        pos: vec![zero; n],
    };
    for (i, body) in tree.bodies.iter().enumerate().skip(1) {
        let (Some(joint), Some(parent)) = (&body.joint, body.parent) else {
            continue;
        };
        let origin_rot = m_const::<S>(joint.origin.rot);
        let origin_pos = v_const::<S>(joint.origin.pos);
        let x = coupled(&joint.coupling, q[joint.coordinate], 0);
        let (r, t) = match joint.kind {
            JointKind::Revolute => (mat_mul(&origin_rot, &rodrigues(joint.axis, x)), origin_pos),
            JointKind::Prismatic => (
                origin_rot,
                add(
                    origin_pos,
                    scale(x, mat_vec(&origin_rot, v_const(joint.axis))),
                ),
            ),
        };
        p.rot[i] = mat_mul(&p.rot[parent], &r);
        p.pos[i] = add(p.pos[parent], mat_vec(&p.rot[parent], t));
        p.rel_rot[i] = r;
        p.rel_pos[i] = t;
    }
    p
}

/// World position of a point given in a body frame.
pub fn point<S: Scalar>(poses: &Poses<S>, body: usize, local: [f64; 3]) -> V3<S> {
    add(poses.pos[body], mat_vec(&poses.rot[body], v_const(local)))
}

/// World position of frame `frame`.
pub fn frame_position<S: Scalar>(tree: &TreeModel, frame: usize, q: &[S]) -> V3<S> {
    let f = &tree.frames[frame];
    point(&poses(tree, q), f.body, f.offset.pos)
}

/// `root_R_frame` of frame `frame`.
pub fn frame_rotation<S: Scalar>(tree: &TreeModel, frame: usize, q: &[S]) -> M3<S> {
    let f = &tree.frames[frame];
    mat_mul(&poses(tree, q).rot[f.body], &m_const(f.offset.rot))
}

/// Centre of mass of the moving bodies.
pub fn com<S: Scalar>(tree: &TreeModel, q: &[S]) -> V3<S> {
    let p = poses(tree, q);
    let mut sum = v_const::<S>([0.0; 3]);
    for (i, body) in tree.bodies.iter().enumerate().skip(1) {
        sum = add(sum, scale(S::from_f64(body.mass), point(&p, i, body.com)));
    }
    scale(S::from_f64(1.0 / tree.moving_mass()), sum)
}

/// The centre of mass and its velocity at `(q, qd)`, on one forward pass of positions and
/// velocities: each body's angular velocity `w_i = w_p + a_i xd_i` (revolute) and origin
/// velocity `v_i = v_p + w_p x (o_i - o_p) + a_i xd_i` (prismatic), `a_i` the world axis and
/// `xd_i = f'(q) qd` the joint's rate through its coupling; a mass centre moves at
/// `v_i + w_i x (c_i - o_i)`.
pub fn com_state(tree: &TreeModel, q: &[f64], qd: &[f64]) -> ([f64; 3], [f64; 3]) {
    com_state_on(tree, &poses(tree, q), q, qd)
}

/// [`com_state`] on the poses `p` of `q` ([`poses`]).
pub fn com_state_on(
    tree: &TreeModel,
    p: &Poses<f64>,
    q: &[f64],
    qd: &[f64],
) -> ([f64; 3], [f64; 3]) {
    let n = tree.bodies.len();
    let (mut w, mut v) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
    let (mut c, mut cd) = ([0.0; 3], [0.0; 3]);
    for (i, body) in tree.bodies.iter().enumerate().skip(1) {
        let (Some(joint), Some(parent)) = (&body.joint, body.parent) else {
            continue;
        };
        let axis = mat_vec(&p.rot[i], joint.axis);
        let xd = coupled(&joint.coupling, q[joint.coordinate], 1) * qd[joint.coordinate];
        let lever = sub(p.pos[i], p.pos[parent]);
        v[i] = add(v[parent], cross(w[parent], lever));
        w[i] = w[parent];
        match joint.kind {
            JointKind::Revolute => w[i] = add(w[i], scale(xd, axis)),
            JointKind::Prismatic => v[i] = add(v[i], scale(xd, axis)),
        }
        let at = mat_vec(&p.rot[i], body.com);
        c = add(c, scale(body.mass, add(p.pos[i], at)));
        cd = add(cd, scale(body.mass, add(v[i], cross(w[i], at))));
    }
    let m = 1.0 / tree.moving_mass();
    (scale(m, c), scale(m, cd))
}

/// Ground projection of the centre of mass (eq 11).
pub fn gcom<S: Scalar>(tree: &TreeModel, q: &[S]) -> V3<S> {
    let c = com(tree, q);
    let e = v_const::<S>(tree.up());
    sub(c, scale(dot(e, c), e))
}
