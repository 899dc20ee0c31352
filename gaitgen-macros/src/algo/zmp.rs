//! The zero-moment point and the ground projection of the centre of mass.
//!
//! The ground plane passes through the root origin, normal to gravity: `e = -g / |g|` is its
//! upward unit normal. With `(f, n)` the wrench the stance foot transmits to the moving bodies
//! (force, and moment about the root origin, both from the RNEA backward pass: the rate of change
//! of linear and angular momentum less gravity), the ZMP is the point `p` of the plane where the
//! moment has no tangential part, `n = p x f + lambda e`, that is `p = (e x n) / (e . f)`.
//! For point masses in the x-z plane with z up this is exactly eq 10 of the paper; rotational
//! inertia adds the `dL/dt` terms that eq 10 drops.

use super::rnea::Rnea;
use crate::ir::Tree;
use crate::sym::{Graph, V3};

/// The upward unit normal of the ground plane.
pub fn up(tree: &Tree) -> [f64; 3] {
    let n = tree.gravity.iter().map(|x| x * x).sum::<f64>().sqrt();
    tree.gravity.map(|x| -x / n)
}

/// The ZMP, root frame (eq 10 generalised to rigid bodies).
pub fn zmp(g: &mut Graph, tree: &Tree, dynamics: &Rnea) -> V3 {
    let e = g.v_const(up(tree));
    let num = g.cross(e, dynamics.root_moment);
    let den = g.dot(e, dynamics.root_force);
    num.map(|x| g.div(x, den))
}

/// The GCOM: the centre of mass projected along gravity onto the ground plane (eq 11).
pub fn ground_projection(g: &mut Graph, tree: &Tree, com: V3) -> V3 {
    let e = g.v_const(up(tree));
    let h = g.dot(e, com);
    let drop = g.v_scale(h, e);
    g.v_sub(com, drop)
}
