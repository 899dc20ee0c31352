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
use crate::sym::{Graph, Id, V3};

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

/// A Jacobian of the ZMP, `[axis][coordinate]`, from the root wrench's `(n, f)` along the same
/// inputs (along `qdd` from the CRBA, along `q` and `qd` from the analytical derivatives):
/// differentiating `p = (e x n) / (e . f)`, `dp = (e x dn - p (e . df)) / (e . f)`, with one
/// division for all of them.
pub fn zmp_jacobian(
    g: &mut Graph,
    tree: &Tree,
    dynamics: &Rnea,
    zmp: V3,
    wrench: &[(V3, V3)],
) -> Vec<Vec<Id>> {
    let e = g.v_const(up(tree));
    let den = g.dot(e, dynamics.root_force);
    let inv = g.div(crate::sym::graph::ONE, den);
    let mut jac: Vec<Vec<Id>> = (0..3).map(|_| Vec::with_capacity(wrench.len())).collect();
    for &(dn, df) in wrench {
        let num = g.cross(e, dn);
        let edf = g.dot(e, df);
        for (k, row) in jac.iter_mut().enumerate() {
            let pe = g.mul(zmp[k], edf);
            let d = g.sub(num[k], pe);
            row.push(g.mul(d, inv));
        }
    }
    jac
}

/// A Jacobian of the support force `f`, `[axis][coordinate]`: the force parts of the root
/// wrench's along the same inputs.
pub fn force_jacobian(wrench: &[(V3, V3)]) -> Vec<Vec<Id>> {
    (0..3)
        .map(|k| wrench.iter().map(|(_, df)| df[k]).collect())
        .collect()
}

/// The GCOM: the centre of mass projected along gravity onto the ground plane (eq 11).
pub fn ground_projection(g: &mut Graph, tree: &Tree, com: V3) -> V3 {
    let e = g.v_const(up(tree));
    let h = g.dot(e, com);
    let drop = g.v_scale(h, e);
    g.v_sub(com, drop)
}
