//! The composite-rigid-body algorithm (CRBA): the joint-space mass matrix `M(q)`, the inertia
//! term of the torques of eq 5 (`tau = M qdd + h`), in body coordinates.
//!
//! Backward pass, leaves to root: the composite inertia of the subtree of body `i`, in frame `i`,
//! as its mass `m`, first moment `h = m c` and rotational inertia `J` about the frame origin. A
//! child's moves into its parent's frame (`E = parent_R_child`, `r` the child origin) by
//! `h' = E h + m r` and
//! `J' = E J E^T + 2 (r . g) 1 - g r^T - r g^T + m (|r|^2 1 - r r^T)` with `g = E h`.
//!
//! Then for each joint `j`, the wrench about its frame origin that a unit acceleration of it needs
//! from its subtree: `(n, f) = (J u, u x h)` for a revolute joint, `(h x u, m u)` for a prismatic
//! one. `M_jj` is its axial part; carried towards the root (`f' = E f`, `n' = E n + r x f'`), its
//! axial part at each ancestor `i` is `M_ij`. Coupled joints combine as the torques do (virtual
//! work): `M_ab = sum f_i'(q) f_j'(q) M_ij` over the joints `i` of coordinate `a` and `j` of `b`.
//!
//! The same wrenches carried on into the root frame are the derivatives of the root wrench (the
//! ground reaction the ZMP is made of) with respect to `qdd`: the wrench is linear in `qdd`.
//!
//! Forward-mode differentiation of the RNEA along `qdd` computes the same matrix, but carries each
//! unit acceleration through the whole subtree of its joint; the CRBA does the subtree once.

use super::kinematics::{coupling, Kinematics};
use crate::ir::{JointKind, Tree};
use crate::sym::{Graph, Id, M3, V3, ZERO};

/// The composite inertia of a subtree: mass, first moment, rotational inertia about the frame
/// origin (symmetric; both triangles hold the same nodes).
#[derive(Clone, Copy)]
struct Composite {
    m: Id,
    h: V3,
    j: M3,
}

/// The CRBA's results.
pub struct Crba {
    /// `M(q)`, `[coordinate][coordinate]`, exactly symmetric (the upper triangle is the lower
    /// one's nodes).
    pub mass: Vec<Vec<Id>>,
    /// Per coordinate, the derivative of the root wrench (moment about the root origin, force;
    /// root frame, as [`super::rnea::Rnea`] gives it) with respect to its `qdd`.
    pub root_wrench_dqdd: Vec<(V3, V3)>,
}

/// Builds the mass matrix and the root wrench's `qdd` derivatives.
#[allow(clippy::needless_range_loop)] // indices are body numbers and coordinates, as in the text
pub fn crba(g: &mut Graph, tree: &Tree, kin: &Kinematics) -> Crba {
    let n = tree.bodies.len();
    let comp = composites(g, tree, kin);
    let dof = tree.dof();
    let mut lower = vec![vec![ZERO; dof]; dof];
    let zero = g.v_const([0.0; 3]);
    let mut root = vec![(zero, zero); dof];
    for j in 1..n {
        let joint = tree.bodies[j]
            .joint
            .as_ref()
            .expect("non-root bodies have a joint");
        let u = g.v_const(joint.axis);
        let c = comp[j];
        let (mut nm, mut f) = match joint.kind {
            JointKind::Revolute => (g.mat_vec(&c.j, u), g.cross(u, c.h)),
            JointKind::Prismatic => (g.cross(c.h, u), g.v_scale(c.m, u)),
        };
        let mut i = j;
        loop {
            let ji = tree.bodies[i]
                .joint
                .as_ref()
                .expect("non-root bodies have a joint");
            let ui = g.v_const(ji.axis);
            let axial = match ji.kind {
                JointKind::Revolute => g.dot(ui, nm),
                JointKind::Prismatic => g.dot(ui, f),
            };
            let ki = coupling(g, ji, 1);
            let kj = coupling(g, joint, 1);
            let k = g.mul(ki, kj);
            let x = g.mul(k, axial);
            // (i, j) with i an ancestor of j, or j itself: both orders of the pair belong to the
            // sum, and M_ij = M_ji.
            let (a, b) = (ji.coordinate, joint.coordinate);
            let (hi, lo) = (a.max(b), a.min(b));
            let twice = i != j && a == b;
            lower[hi][lo] = g.add(lower[hi][lo], x);
            if twice {
                lower[hi][lo] = g.add(lower[hi][lo], x);
            }
            let p = tree.bodies[i]
                .parent
                .expect("non-root bodies have a parent");
            let fp = g.mat_vec(&kin.rel_rot[i], f);
            let np = g.mat_vec(&kin.rel_rot[i], nm);
            let lever = g.cross(kin.rel_pos[i], fp);
            nm = g.v_add(np, lever);
            f = fp;
            if p == 0 {
                // The wrench in the root frame: this joint's share of d(root wrench) / d qdd.
                let k = coupling(g, joint, 1);
                let (rn, rf) = root[joint.coordinate];
                let (kn, kf) = (g.v_scale(k, nm), g.v_scale(k, f));
                root[joint.coordinate] = (g.v_add(rn, kn), g.v_add(rf, kf));
                break;
            }
            i = p;
        }
    }
    let mut m = lower;
    for a in 0..dof {
        for b in 0..a {
            m[b][a] = m[a][b];
        }
    }
    Crba {
        mass: m,
        root_wrench_dqdd: root,
    }
}

/// The composite inertia of each body's subtree, in its frame (the support's own alone: it is
/// not needed).
#[allow(clippy::needless_range_loop)] // indices are body numbers, as in the text
fn composites(g: &mut Graph, tree: &Tree, kin: &Kinematics) -> Vec<Composite> {
    let n = tree.bodies.len();
    // Each body's own inertia about its frame origin (constants).
    let mut comp: Vec<Composite> = tree
        .bodies
        .iter()
        .map(|b| {
            let (m, c, ic) = (b.inertia.mass, b.inertia.com, b.inertia.inertia);
            let cc: f64 = c.iter().map(|x| x * x).sum();
            let j = std::array::from_fn(|a| {
                std::array::from_fn(|k| {
                    let delta = if a == k { cc } else { 0.0 };
                    ic[a][k] + m * (delta - c[a] * c[k])
                })
            });
            Composite {
                m: g.constant(m),
                h: g.v_const(c.map(|x| m * x)),
                j: g.m_const(j),
            }
        })
        .collect();
    // Backward pass: children have larger indices than their parents.
    for i in (1..n).rev() {
        let p = tree.bodies[i]
            .parent
            .expect("non-root bodies have a parent");
        if p == 0 {
            continue; // the support's inertia is not needed
        }
        let moved = transform(g, &comp[i], &kin.rel_rot[i], kin.rel_pos[i]);
        let c = &mut comp[p];
        c.m = g.add(c.m, moved.m);
        c.h = g.v_add(c.h, moved.h);
        for a in 0..3 {
            for b in a..3 {
                let s = g.add(c.j[a][b], moved.j[a][b]);
                c.j[a][b] = s;
                c.j[b][a] = s;
            }
        }
    }
    comp
}

/// A child's composite inertia in its parent's frame.
fn transform(g: &mut Graph, c: &Composite, e: &M3, r: V3) -> Composite {
    let eh = g.mat_vec(e, c.h);
    let mr = g.v_scale(c.m, r);
    let h = g.v_add(eh, mr);
    // E J E^T, one triangle.
    let ej = g.mat_mul(e, &c.j);
    let mut j = [[ZERO; 3]; 3];
    for a in 0..3 {
        for b in a..3 {
            j[a][b] = g.dot(ej[a], e[b]);
        }
    }
    // + 2 (r . g) 1 - g r^T - r g^T + m (|r|^2 1 - r r^T), g = E h.
    let rg = g.dot(r, eh);
    let rr = g.dot(r, r);
    let two = g.constant(2.0);
    let rg2 = g.mul(two, rg);
    let mrr = g.mul(c.m, rr);
    for a in 0..3 {
        for b in a..3 {
            let gr = g.mul(eh[a], r[b]);
            let rgt = g.mul(r[a], eh[b]);
            let cross = g.add(gr, rgt);
            let mrab = g.mul(mr[a], r[b]);
            let mut s = g.sub(j[a][b], cross);
            s = g.sub(s, mrab);
            if a == b {
                s = g.add(s, rg2);
                s = g.add(s, mrr);
            }
            j[a][b] = s;
            j[b][a] = s;
        }
    }
    Composite { m: c.m, h, j }
}
