//! Forward kinematics (eqs 1-4): joint transforms, world poses of bodies and frames, and the
//! centre of mass of the moving bodies.

use crate::ir::{Body, Joint, JointKind, Tree};
use crate::sym::{Graph, Id, Var, M3, V3};

/// The symbolic pose of every body.
#[derive(Debug)]
pub struct Kinematics {
    /// `parent_R_body` per body (identity for the root).
    pub rel_rot: Vec<M3>,
    /// Body origin in the parent frame.
    pub rel_pos: Vec<V3>,
    /// `root_R_body`.
    pub rot: Vec<M3>,
    /// Body origin in the root frame.
    pub pos: Vec<V3>,
}

/// The joint-motion rotation about unit axis `u` by the angle whose sine and cosine are `s`,
/// `c` (Rodrigues): `R = c (E - u u^T) + s [u]x + u u^T`, with each entry's constants folded so
/// that the zeros of a coordinate axis vanish from the graph.
fn axis_rotation(g: &mut Graph, u: [f64; 3], s: Id, c: Id) -> M3 {
    let cross = [[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]];
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let uu = u[i] * u[j];
            let a = g.constant(if i == j { 1.0 - uu } else { -uu });
            let b = g.constant(cross[i][j]);
            let k = g.constant(uu);
            let ca = g.mul(c, a);
            let sb = g.mul(s, b);
            let t = g.add(ca, sb);
            g.add(t, k)
        })
    })
}

impl Kinematics {
    /// Builds the poses of all bodies as functions of `q`.
    pub fn build(g: &mut Graph, tree: &Tree) -> Kinematics {
        let n = tree.bodies.len();
        let identity = g.m_const(crate::ir::Pose::IDENTITY.rot);
        let zero = g.v_const([0.0; 3]);
        let mut k = Kinematics {
            rel_rot: vec![identity; n],
            rel_pos: vec![zero; n],
            rot: vec![identity; n],
            pos: vec![zero; n],
        };
        for (i, body) in tree.bodies.iter().enumerate().skip(1) {
            let (r, p) = joint_transform(g, body);
            let parent = body.parent.expect("non-root bodies have a parent");
            let rot = g.mat_mul(&k.rot[parent], &r);
            let moved = g.mat_vec(&k.rot[parent], p);
            k.pos[i] = g.v_add(k.pos[parent], moved);
            k.rot[i] = rot;
            k.rel_rot[i] = r;
            k.rel_pos[i] = p;
        }
        k
    }

    /// World position of the point `p` given in the frame of `body`.
    pub fn point(&self, g: &mut Graph, body: usize, p: [f64; 3]) -> V3 {
        let local = g.v_const(p);
        let r = g.mat_vec(&self.rot[body], local);
        g.v_add(self.pos[body], r)
    }

    /// Centre of mass of the moving bodies (the root is the support and is excluded).
    pub fn com(&self, g: &mut Graph, tree: &Tree) -> V3 {
        let mut sum = g.v_const([0.0; 3]);
        for (i, body) in tree.bodies.iter().enumerate().skip(1) {
            if body.inertia.mass == 0.0 {
                continue;
            }
            let c = self.point(g, i, body.inertia.com);
            let m = g.constant(body.inertia.mass);
            let mc = g.v_scale(m, c);
            sum = g.v_add(sum, mc);
        }
        let total = g.constant(tree.moving_mass());
        sum.map(|x| g.div(x, total))
    }
}

/// A joint's position, velocity or acceleration from its coordinate:
/// `multiplier * x[coordinate] (+ offset for positions)`; just the variable for an
/// independent joint.
pub fn joint_input(g: &mut Graph, joint: &Joint, var: fn(u16) -> Var, with_offset: bool) -> Id {
    let x = g.var(var(joint.coordinate as u16));
    let k = g.constant(joint.multiplier);
    let scaled = g.mul(k, x);
    if with_offset {
        let o = g.constant(joint.offset);
        g.add(scaled, o)
    } else {
        scaled
    }
}

/// `parent_R_body` and the body origin in the parent frame for the joint moving `body`.
fn joint_transform(g: &mut Graph, body: &Body) -> (M3, V3) {
    let joint = body.joint.as_ref().expect("non-root bodies have a joint");
    let origin_rot = g.m_const(joint.origin.rot);
    let origin_pos = g.v_const(joint.origin.pos);
    let q = joint_input(g, joint, Var::Q, true);
    match joint.kind {
        JointKind::Revolute => {
            let s = g.sin(q);
            let c = g.cos(q);
            let rj = axis_rotation(g, joint.axis, s, c);
            (g.mat_mul(&origin_rot, &rj), origin_pos)
        }
        JointKind::Prismatic => {
            let axis = g.v_const(joint.origin.rotate(joint.axis));
            let slide = g.v_scale(q, axis);
            (origin_rot, g.v_add(origin_pos, slide))
        }
    }
}
