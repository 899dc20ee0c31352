//! The tree with a free root and one of its bodies held at rest: the independent check of a
//! model compiled with `gait_model!(.., root = "link")`.
//!
//! A model re-rooted at a stance link must describe the same mechanism as the file's tree
//! (rooted at, say, the pelvis) when that tree floats and the stance link is held still. This
//! module computes the latter from the *original* [`TreeModel`], without the re-rooting: the
//! root's velocity and acceleration are those that keep the held body at rest (its velocity
//! and acceleration are affine in the root's), the Newton-Euler passes then run on the whole
//! tree, root included, and the floating generalised forces `[wrench on the root; tau]` are
//! reduced to the joints by virtual work, `tau_held = Z^T tau_floating` with
//! `Z = d(v_root, omega_root, qd) / d qd`. The held body's own wrench drops out of that sum
//! (its velocity is zero for every `qd`), as the support is excluded in the re-rooted model.
//!
//! Everything is expressed in the held frame, which stands still: gravity is given in it, and
//! the ZMP is the point of the plane through its origin, normal to gravity.

use super::kinematics::{poses, Poses};
use super::scalar::*;
use crate::tree::{JointKind, TreeModel};

type V = V3<f64>;

/// The held frame: where it is fixed on which body, and gravity in its axes.
#[derive(Clone, Copy, Debug)]
pub struct Held<'a> {
    /// The tree as the file gives it, its root free.
    pub tree: &'a TreeModel,
    /// Index of the held frame in `tree.frames`.
    pub frame: usize,
    /// Gravity in the held frame (m/s^2).
    pub gravity: [f64; 3],
}

/// What [`Held::dynamics`] computes.
#[derive(Clone, Debug, PartialEq)]
pub struct HeldDynamics {
    /// Generalised forces of the joints, in `tree`'s coordinate order.
    pub tau: Vec<f64>,
    /// Force the held body exerts on the rest of the tree, held frame (N).
    pub support_force: [f64; 3],
    /// Moment of that wrench about the held frame's origin (N m).
    pub support_moment: [f64; 3],
    /// The zero-moment point on the ground plane through the held origin (m).
    pub zmp: [f64; 3],
}

/// Velocities and accelerations of every body, in body axes: angular velocity and
/// acceleration, linear velocity and acceleration of the origin.
struct Motion {
    w: Vec<V>,
    wd: Vec<V>,
    v: Vec<V>,
    a: Vec<V>,
}

/// The root's motion, in root axes.
#[derive(Clone, Copy)]
struct RootMotion {
    w: V,
    wd: V,
    v: V,
    a: V,
}

const ZERO: V = [0.0; 3];

impl Held<'_> {
    fn body(&self) -> usize {
        self.tree.frames[self.frame].body
    }

    /// The forward pass from a given root motion.
    fn pass(
        &self,
        p: &Poses<f64>,
        root: RootMotion,
        (q, qd, qdd): (&[f64], &[f64], &[f64]),
    ) -> Motion {
        let n = self.tree.bodies.len();
        let mut m = Motion {
            w: vec![root.w; n],
            wd: vec![root.wd; n],
            v: vec![root.v; n],
            a: vec![root.a; n],
        };
        for (i, body) in self.tree.bodies.iter().enumerate().skip(1) {
            let (Some(joint), Some(par)) = (&body.joint, body.parent) else {
                continue;
            };
            let (e, r, u) = (&p.rel_rot[i], p.rel_pos[i], joint.axis);
            let (w, wd) = (m.w[par], m.wd[par]);
            let v_in = mat_t_vec(e, add(m.v[par], cross(w, r)));
            let a_in = mat_t_vec(e, add(add(m.a[par], cross(wd, r)), cross(w, cross(w, r))));
            let (w_in, wd_in) = (mat_t_vec(e, w), mat_t_vec(e, wd));
            let (c, x, xr) = (&joint.coupling, q[joint.coordinate], qd[joint.coordinate]);
            let k = c.derivative(x, 1);
            let (xd, xdd) = (
                k * xr,
                k * qdd[joint.coordinate] + c.derivative(x, 2) * xr * xr,
            );
            match joint.kind {
                JointKind::Revolute => {
                    m.w[i] = add(w_in, scale(xd, u));
                    m.wd[i] = add(add(wd_in, cross(w_in, scale(xd, u))), scale(xdd, u));
                    m.v[i] = v_in;
                    m.a[i] = a_in;
                }
                JointKind::Prismatic => {
                    m.w[i] = w_in;
                    m.wd[i] = wd_in;
                    m.v[i] = add(v_in, scale(xd, u));
                    let coriolis = scale(2.0, cross(w_in, scale(xd, u)));
                    m.a[i] = add(add(a_in, coriolis), scale(xdd, u));
                }
            }
        }
        m
    }

    /// The root's velocity that holds the held body still at joint velocities `qd`.
    fn root_velocity(&self, p: &Poses<f64>, q: &[f64], qd: &[f64]) -> (V, V) {
        let (h, zero) = (self.body(), vec![0.0; qd.len()]);
        let r = &p.rot[h];
        let still = RootMotion {
            w: ZERO,
            wd: ZERO,
            v: ZERO,
            a: ZERO,
        };
        // omega_h = R^T omega_root + (its value with the root still).
        let w = scale(-1.0, mat_vec(r, self.pass(p, still, (q, qd, &zero)).w[h]));
        // v_h = R^T v_root + (its value with the root turning at w but not sliding).
        let turning = RootMotion { w, ..still };
        let v = scale(-1.0, mat_vec(r, self.pass(p, turning, (q, qd, &zero)).v[h]));
        (w, v)
    }

    /// Torques, the support wrench and the ZMP at `(q, qd, qdd)` (the tree's coordinates).
    pub fn dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> HeldDynamics {
        let tree = self.tree;
        let p = poses(tree, q);
        let h = self.body();
        let (w, v) = self.root_velocity(&p, q, qd);
        // wd_h = R^T wd_root + wd_h0 and a_h = R^T (a_root + wd_root x p_h) + a_h0, where
        // wd_h0 and a_h0 are the held body's accelerations with the root's set to zero.
        let free = RootMotion {
            w,
            wd: ZERO,
            v,
            a: ZERO,
        };
        let m0 = self.pass(&p, free, (q, qd, qdd));
        let wd = scale(-1.0, mat_vec(&p.rot[h], m0.wd[h]));
        let a = sub(
            scale(-1.0, mat_vec(&p.rot[h], m0.a[h])),
            cross(wd, p.pos[h]),
        );
        let m = self.pass(&p, RootMotion { w, wd, v, a }, (q, qd, qdd));

        // Gravity in root axes, from the held frame's.
        let held_rot = mat_mul(&p.rot[h], &tree.frames[self.frame].offset.rot);
        let g_root = mat_vec(&held_rot, self.gravity);
        // Each body's inertial wrench minus gravity's, about its origin, body axes.
        let n = tree.bodies.len();
        let mut f = vec![ZERO; n];
        let mut nm = vec![ZERO; n];
        for (i, b) in tree.bodies.iter().enumerate() {
            let g = mat_t_vec(&p.rot[i], g_root);
            let c = b.com;
            let ac = add(
                add(m.a[i], cross(m.wd[i], c)),
                cross(m.w[i], cross(m.w[i], c)),
            );
            f[i] = scale(b.mass, sub(ac, g));
            let iw = mat_vec(&b.inertia, m.w[i]);
            nm[i] = add(
                add(mat_vec(&b.inertia, m.wd[i]), cross(m.w[i], iw)),
                cross(c, f[i]),
            );
        }
        let support = self.support_wrench(&p, &f, &nm);
        // Backward pass: each body's subtree wrench, then the joints' axial components.
        let (mut fs, mut ns) = (f, nm);
        for i in (1..n).rev() {
            let par = tree.bodies[i]
                .parent
                .expect("non-root bodies have a parent");
            let fp = mat_vec(&p.rel_rot[i], fs[i]);
            let np = add(mat_vec(&p.rel_rot[i], ns[i]), cross(p.rel_pos[i], fp));
            fs[par] = add(fs[par], fp);
            ns[par] = add(ns[par], np);
        }
        let mut tau = vec![0.0; tree.dof()];
        for (i, b) in tree.bodies.iter().enumerate().skip(1) {
            let Some(j) = &b.joint else { continue };
            let axial = match j.kind {
                JointKind::Prismatic => dot(j.axis, fs[i]),
                JointKind::Revolute => dot(j.axis, ns[i]),
            };
            tau[j.coordinate] += j.coupling.derivative(q[j.coordinate], 1) * axial;
        }
        // Virtual work: the root's wrench times the root velocity each joint rate implies.
        for (k, t) in tau.iter_mut().enumerate() {
            let mut e = vec![0.0; qd.len()];
            e[k] = 1.0;
            let (zw, zv) = self.root_velocity(&p, q, &e);
            *t += dot(fs[0], zv) + dot(ns[0], zw);
        }
        let up = self
            .gravity
            .map(|x| -x / dot(self.gravity, self.gravity).sqrt());
        let den = dot(up, support.0);
        HeldDynamics {
            tau,
            support_force: support.0,
            support_moment: support.1,
            zmp: cross(up, support.1).map(|x| x / den),
        }
    }

    /// The wrench the held body transmits to every other body, held frame: the sum of their
    /// inertial-minus-gravity wrenches, moment about the held origin.
    fn support_wrench(&self, p: &Poses<f64>, f: &[V], n: &[V]) -> (V, V) {
        let (held_rot, held_pos) = self.held_pose(p);
        let (mut force, mut moment) = (ZERO, ZERO);
        for i in 0..self.tree.bodies.len() {
            if i == self.body() {
                continue;
            }
            let r = mat_mul(&transpose(&held_rot), &p.rot[i]);
            let o = mat_t_vec(&held_rot, sub(p.pos[i], held_pos));
            let fi = mat_vec(&r, f[i]);
            force = add(force, fi);
            moment = add(moment, add(mat_vec(&r, n[i]), cross(o, fi)));
        }
        (force, moment)
    }

    /// The held frame's rotation and origin in the root's axes.
    fn held_pose(&self, p: &Poses<f64>) -> (M3<f64>, V) {
        self.pose_in_root(p, self.frame)
    }

    /// A frame's rotation and origin in the root's axes.
    fn pose_in_root(&self, p: &Poses<f64>, frame: usize) -> (M3<f64>, V) {
        let fr = &self.tree.frames[frame];
        let rot = mat_mul(&p.rot[fr.body], &fr.offset.rot);
        let pos = add(p.pos[fr.body], mat_vec(&p.rot[fr.body], fr.offset.pos));
        (rot, pos)
    }

    /// Mass matrix by columns, `M e_j = tau(q, 0, e_j) - tau(q, 0, 0)`.
    pub fn mass_matrix(&self, q: &[f64]) -> Vec<Vec<f64>> {
        let n = q.len();
        let zero = vec![0.0; n];
        let bias = self.dynamics(q, &zero, &zero).tau;
        let mut m = vec![vec![0.0; n]; n];
        for j in 0..n {
            let mut e = zero.clone();
            e[j] = 1.0;
            let col = self.dynamics(q, &zero, &e).tau;
            for i in 0..n {
                m[i][j] = col[i] - bias[i];
            }
        }
        m
    }

    /// The centre of mass of every body but the held one, in the held frame.
    pub fn com(&self, q: &[f64]) -> [f64; 3] {
        let p = poses(self.tree, q);
        let (held_rot, held_pos) = self.held_pose(&p);
        let (mut sum, mut mass) = (ZERO, 0.0);
        for (i, b) in self.tree.bodies.iter().enumerate() {
            if i != self.body() {
                let c = add(p.pos[i], mat_vec(&p.rot[i], b.com));
                sum = add(sum, scale(b.mass, c));
                mass += b.mass;
            }
        }
        mat_t_vec(&held_rot, sub(scale(1.0 / mass, sum), held_pos))
    }

    /// Rotation and position of `frame` (an index into `tree.frames`) in the held frame.
    pub fn frame_pose(&self, frame: usize, q: &[f64]) -> ([[f64; 3]; 3], [f64; 3]) {
        let p = poses(self.tree, q);
        let (held_rot, held_pos) = self.held_pose(&p);
        let (rot, pos) = self.pose_in_root(&p, frame);
        (
            mat_mul(&transpose(&held_rot), &rot),
            mat_t_vec(&held_rot, sub(pos, held_pos)),
        )
    }
}

fn transpose(m: &M3<f64>) -> M3<f64> {
    std::array::from_fn(|i| std::array::from_fn(|j| m[j][i]))
}
