//! Forward kinematics (eqs 1-4): joint transforms, world poses of bodies and frames, and the
//! centre of mass of the moving bodies.

use crate::ir::{Body, Coupling, Joint, JointKind, Tree};
use crate::sym::{Graph, Id, Var, M3, V3, ZERO};

/// `root_R_body = C Rot(u, theta)`: a constant rotation `C` and one rotation about a constant
/// unit axis `u` (body frame) by a symbolic angle `theta`. Joints about parallel axes compose
/// into one such rotation by the sum of their angles (`Rot(u, a) Rot(u, b) = Rot(u, a + b)`),
/// so a planar chain needs the sine and cosine of the partial angle sums instead of a product
/// of rotation matrices per joint.
#[derive(Clone, Copy, Debug)]
pub struct AxisAngle {
    /// The constant factor `C`.
    pub c: [[f64; 3]; 3],
    /// The axis; `None` while no joint has turned (the angle is zero).
    pub u: Option<[f64; 3]>,
    /// The angle (`ZERO` while `u` is `None`).
    pub theta: Id,
}

/// Axes within this (unit vectors) count as parallel.
const PARALLEL: f64 = 1e-12;

fn mat_mul_const(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

fn mat_t_vec_const(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|j| (0..3).map(|k| m[k][j] * v[k]).sum())
}

impl AxisAngle {
    /// The root: no rotation.
    fn identity() -> AxisAngle {
        AxisAngle {
            c: crate::ir::Pose::IDENTITY.rot,
            u: None,
            theta: crate::sym::ZERO,
        }
    }

    /// The form of `self * O * Rot(a, q)` (`q = None` for a joint that does not rotate), if
    /// it has one: when `O^T u` is parallel to `a`, `Rot(u, theta) O = O Rot(O^T u, theta)`.
    fn then(&self, g: &mut Graph, o: &[[f64; 3]; 3], turn: Option<([f64; 3], Id)>) -> Option<Self> {
        let c = mat_mul_const(&self.c, o);
        let u = self.u.map(|u| mat_t_vec_const(o, u));
        match (u, turn) {
            (u, None) => Some(AxisAngle {
                c,
                u,
                theta: self.theta,
            }),
            (None, Some((a, q))) => Some(AxisAngle {
                c,
                u: Some(a),
                theta: q,
            }),
            (Some(v), Some((a, q))) => {
                let along = |sign: f64| (0..3).all(|k| (v[k] - sign * a[k]).abs() <= PARALLEL);
                let theta = if along(1.0) {
                    g.add(self.theta, q)
                } else if along(-1.0) {
                    g.sub(q, self.theta)
                } else {
                    return None;
                };
                Some(AxisAngle {
                    c,
                    u: Some(a),
                    theta,
                })
            }
        }
    }

    /// The rotation matrix `C Rot(u, theta)`.
    fn matrix(&self, g: &mut Graph) -> M3 {
        let Some(u) = self.u else {
            return g.m_const(self.c);
        };
        let s = g.sin(self.theta);
        let co = g.cos(self.theta);
        rotation(g, &self.c, u, s, co)
    }
}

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
    /// `root_R_body` as one rotation by an angle sum, where the joints up to the body allow.
    pub axis_angle: Vec<Option<AxisAngle>>,
}

/// `left` times the rotation about unit axis `u` by the angle whose sine and cosine are `s`,
/// `c` (Rodrigues): `left (c (E - u u^T) + s [u]x + u u^T)`, each entry `c A + s B + K` with the
/// constant matrices `A`, `B`, `K` folded, so that the zeros of a coordinate axis vanish from the
/// graph. (`left` is exact to multiply by when it is the identity.)
fn rotation(g: &mut Graph, left: &[[f64; 3]; 3], u: [f64; 3], s: Id, c: Id) -> M3 {
    let cross = [[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]];
    let uu: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| u[i] * u[j]));
    let e = crate::ir::Pose::IDENTITY.rot;
    let a = mat_mul_const(
        left,
        &std::array::from_fn(|i| std::array::from_fn(|j| e[i][j] - uu[i][j])),
    );
    let b = mat_mul_const(left, &cross);
    let k = mat_mul_const(left, &uu);
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let (ai, bi, ki) = (
                g.constant(a[i][j]),
                g.constant(b[i][j]),
                g.constant(k[i][j]),
            );
            let ca = g.mul(c, ai);
            let sb = g.mul(s, bi);
            let t = g.add(ca, sb);
            g.add(t, ki)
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
            axis_angle: vec![Some(AxisAngle::identity()); n],
        };
        for (i, body) in tree.bodies.iter().enumerate().skip(1) {
            let (r, p) = joint_transform(g, body);
            let parent = body.parent.expect("non-root bodies have a parent");
            let joint = body.joint.as_ref().expect("non-root bodies have a joint");
            let turn = match joint.kind {
                JointKind::Revolute => Some((joint.axis, coupling(g, joint, 0))),
                JointKind::Prismatic => None,
            };
            k.axis_angle[i] = k.axis_angle[parent].and_then(|f| f.then(g, &joint.origin.rot, turn));
            let rot = match &k.axis_angle[i] {
                Some(f) => f.matrix(g),
                None => g.mat_mul(&k.rot[parent], &r),
            };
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

    /// `root_R_frame` of a frame at rotation `offset` in `body`.
    pub fn rotation(&self, g: &mut Graph, body: usize, offset: &[[f64; 3]; 3]) -> M3 {
        let o = g.m_const(*offset);
        g.mat_mul(&self.rot[body], &o)
    }

    /// The angular Jacobian of `body` (`omega = J qd`, root axes), `[axis][coordinate]`: each
    /// revolute joint between the root and the body turns it about its axis in root axes, times
    /// its coupling's rate `f'(q)` (`qd` of the coordinate that drives it); prismatic joints do not
    /// turn it.
    pub fn angular_jacobian(&self, g: &mut Graph, tree: &Tree, body: usize) -> Vec<Vec<Id>> {
        let mut jac = vec![vec![crate::sym::ZERO; tree.dof()]; 3];
        let mut b = body;
        while let Some(parent) = tree.bodies[b].parent {
            let joint = tree.bodies[b]
                .joint
                .as_ref()
                .expect("non-root bodies have a joint");
            if joint.kind == JointKind::Revolute {
                // The axis in root axes: the joint's own turn leaves it fixed
                // (Rot(u, q) u = u), so the parent's rotation and the origin's carry it.
                let axis = g.v_const(joint.origin.rotate(joint.axis));
                let world = g.mat_vec(&self.rot[parent], axis);
                let k = coupling(g, joint, 1);
                for (row, w) in jac.iter_mut().zip(world) {
                    let term = g.mul(k, w);
                    row[joint.coordinate] = g.add(row[joint.coordinate], term);
                }
            }
            b = parent;
        }
        jac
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

/// The `order`-th derivative of the joint's coupling at its coordinate, `f^(order)(q)`:
/// order 0 is the joint's position, order 1 its rate per unit rate of the coordinate (the
/// constant multiplier of a linear coupling: 1 for a joint of its own).
pub fn coupling(g: &mut Graph, joint: &Joint, order: u8) -> Id {
    let q = g.var(Var::Q(joint.coordinate as u16));
    match &joint.coupling {
        Coupling::Linear { multiplier, offset } => match order {
            0 => {
                let k = g.constant(*multiplier);
                let scaled = g.mul(k, q);
                let o = g.constant(*offset);
                g.add(scaled, o)
            }
            1 => g.constant(*multiplier),
            _ => ZERO,
        },
        Coupling::Polynomial(c) => {
            // Horner's rule on the coefficients differentiated `order` times.
            let n = c.len();
            let mut acc = ZERO;
            for (i, &ci) in c.iter().enumerate().take(n.saturating_sub(order as usize)) {
                let p = n - 1 - i;
                let falling: f64 = (0..order as usize).map(|k| (p - k) as f64).product();
                let term = g.constant(falling * ci);
                let shifted = g.mul(acc, q);
                acc = g.add(shifted, term);
            }
            acc
        }
        Coupling::Spline(s) => g.spline(s, order, q),
    }
}

/// The joint's velocity, `f'(q) qd`.
pub fn joint_velocity(g: &mut Graph, joint: &Joint) -> Id {
    let qd = g.var(Var::Qd(joint.coordinate as u16));
    let k = coupling(g, joint, 1);
    g.mul(k, qd)
}

/// The joint's acceleration, `f'(q) qdd + f''(q) qd^2` (the second term zero for a linear
/// coupling).
pub fn joint_acceleration(g: &mut Graph, joint: &Joint) -> Id {
    let qdd = g.var(Var::Qdd(joint.coordinate as u16));
    let k = coupling(g, joint, 1);
    let linear = g.mul(k, qdd);
    let curvature = coupling(g, joint, 2);
    if curvature == ZERO {
        return linear;
    }
    let qd = g.var(Var::Qd(joint.coordinate as u16));
    let qd2 = g.mul(qd, qd);
    let centripetal = g.mul(curvature, qd2);
    g.add(linear, centripetal)
}

/// `parent_R_body` and the body origin in the parent frame for the joint moving `body`.
fn joint_transform(g: &mut Graph, body: &Body) -> (M3, V3) {
    let joint = body.joint.as_ref().expect("non-root bodies have a joint");
    let origin_rot = g.m_const(joint.origin.rot);
    let origin_pos = g.v_const(joint.origin.pos);
    let q = coupling(g, joint, 0);
    match joint.kind {
        JointKind::Revolute => {
            let s = g.sin(q);
            let c = g.cos(q);
            let rj = rotation(g, &crate::ir::Pose::IDENTITY.rot, joint.axis, s, c);
            (g.mat_mul(&origin_rot, &rj), origin_pos)
        }
        JointKind::Prismatic => {
            let axis = g.v_const(joint.origin.rotate(joint.axis));
            let slide = g.v_scale(q, axis);
            (origin_rot, g.v_add(origin_pos, slide))
        }
    }
}
