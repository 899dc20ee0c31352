//! The analytical derivatives of the RNEA (Carpentier and Mansard, "Analytical Derivatives of
//! Rigid Body Dynamics Algorithms", RSS 2018): `d tau / d q` and `d tau / d qd` by one forward
//! and one backward pass over spatial quantities in the root frame, and the derivatives of the
//! root wrench (what the ZMP and the support force are made of) on the way.
//!
//! Everything is a spatial vector in the root frame about its origin ([`crate::sym::spatial`]);
//! `x` is the motion cross product, `x*` the force one. For body `i` with joint axis `S_i`, parent
//! `p`, and its joint's position `t_i`:
//!
//! - forward: `v_i = v_p + S_i t_i'`, `a_i = a_p + S_i t_i'' + (v_p x S_i) t_i'` (`a_0 = -g`),
//!   `f_i = I_i a_i + v_i x* I_i v_i`, and per joint `w_i = v_p x S_i` (the joint's axis moving
//!   with the parent), `A_i = a_p x S_i + v_p x w_i`;
//! - backward, summed over the subtree of `i`: the composite inertia `Y_i`, its rate of change
//!   `Y'_i = sum (v_k x* I_k - I_k v_k x)` (an inertia with no mass), the momentum `H_i` and the
//!   wrench `F_i`; `tau_i = S_i . F_i`.
//!
//! Turning joint `j` turns its whole subtree about `S_j`, which leaves `S_i . F_i` unchanged for
//! the bodies it carries but for the motion of their parent chain: with
//! `B_i x = Y'_i x + x x* H_i`, for `j` an ancestor of `i` or `i` itself,
//!
//! `d tau_i / d t_j = (Y_i S_i) . A_j + (B_i^T S_i) . w_j`,
//! `d tau_i / d t_j' = 2 (Y_i S_i) . w_j + (B_i^T S_i) . S_j`,
//!
//! with `B_i^T S_i = Y'_i S_i - S_i x* H_i`; for `j` below `i`, `d tau_i / d t_j = S_i . dF_j`
//! and `d tau_i / d t_j' = S_i . dF'_j`, where the subtree's wrench varies by
//! `dF_j = S_j x* F_j + Y_j A_j + B_j w_j` and `dF'_j = 2 Y_j w_j + B_j S_j`. These are also the
//! derivatives of the root wrench `F_0 = sum f_k`. Per body the cost is a fixed number of
//! spatial products; per pair of joints on one branch, two pairings.
//!
//! Coordinates combine as the torques do: a joint that follows a coordinate by a linear coupling
//! `t = k q + c` contributes `k_i k_j` times its entries (virtual work). A coupling with
//! curvature (a spline, a polynomial of degree two or more) would add terms in `k'`; such models
//! keep the forward-mode sweeps ([`super::derivatives`]).

use super::kinematics::{coupling, joint_acceleration, joint_velocity, Kinematics};
use crate::ir::{JointKind, Tree};
use crate::sym::spatial::{Force, Inertia, Motion};
use crate::sym::{Graph, Id, M3, V3, ZERO};

/// The analytical Jacobians.
pub struct Analytical {
    /// `d tau / d q`, `[coordinate][coordinate]`.
    pub tau_dq: Vec<Vec<Id>>,
    /// `d tau / d qd`.
    pub tau_dqd: Vec<Vec<Id>>,
    /// Per coordinate, `d (root wrench) / d q`: (moment about the root origin, force), root
    /// frame, as [`super::rnea::Rnea`] gives the wrench.
    pub wrench_dq: Vec<(V3, V3)>,
    /// Per coordinate, `d (root wrench) / d qd`.
    pub wrench_dqd: Vec<(V3, V3)>,
}

/// Whether every joint follows its coordinate at a constant rate (its own coordinate, a mimic
/// joint, a linear coupling), which the derivation assumes.
pub fn applies(g: &mut Graph, tree: &Tree) -> bool {
    curved(g, tree).is_none()
}

/// The first joint that follows its coordinate along a curve (a spline, a polynomial of degree
/// two or more), if any.
pub fn curved(g: &mut Graph, tree: &Tree) -> Option<String> {
    tree.bodies
        .iter()
        .filter_map(|b| b.joint.as_ref())
        .find(|j| {
            let rate = coupling(g, j, 1);
            coupling(g, j, 2) != ZERO || g.as_const(rate).is_none()
        })
        .map(|j| j.name.clone())
}

/// Per body, what the forward pass gives.
struct Forward {
    /// The joint's motion axis `S_i`.
    s: Vec<Motion>,
    /// `w_i = v_p x S_i`.
    w: Vec<Motion>,
    /// `A_i = a_p x S_i + v_p x w_i`.
    da: Vec<Motion>,
    /// The body's inertia `I_i`.
    inertia: Vec<Inertia>,
    /// Its rate of change.
    rate: Vec<Inertia>,
    /// Its momentum `I_i v_i`.
    momentum: Vec<Force>,
    /// Its wrench `f_i`.
    wrench: Vec<Force>,
}

/// Builds the Jacobians; `None` when [`applies`] does not hold.
#[allow(clippy::needless_range_loop)] // indices are body numbers and coordinates, as in the text
pub fn build(g: &mut Graph, tree: &Tree, kin: &Kinematics) -> Option<Analytical> {
    if !applies(g, tree) {
        return None;
    }
    let fw = forward(g, tree, kin);
    let v = variations(g, tree, &fw);
    let n = tree.bodies.len();
    let two = g.constant(2.0);
    let dof = tree.dof();
    let mut tau_dq = vec![vec![ZERO; dof]; dof];
    let mut tau_dqd = vec![vec![ZERO; dof]; dof];
    let mut wrench_dq = vec![([ZERO; 3], [ZERO; 3]); dof];
    let mut wrench_dqd = vec![([ZERO; 3], [ZERO; 3]); dof];
    let joint = |b: usize| {
        tree.bodies[b]
            .joint
            .as_ref()
            .expect("non-root bodies have a joint")
    };
    for i in 1..n {
        let ci = joint(i).coordinate;
        let ki = coupling(g, joint(i), 1);
        let mut j = i;
        while j != 0 {
            let cj = joint(j).coordinate;
            let kj = coupling(g, joint(j), 1);
            let k = g.mul(ki, kj);
            // Row i, column j (j an ancestor of i or i itself).
            let a = g.pair(fw.da[j], v.ys[i]);
            let b = g.pair(fw.w[j], v.bs[i]);
            let dq = g.add(a, b);
            let a = g.pair(fw.w[j], v.ys[i]);
            let a = g.mul(two, a);
            let b = g.pair(fw.s[j], v.bs[i]);
            let dqd = g.add(a, b);
            accumulate(g, &mut tau_dq[ci][cj], k, dq);
            accumulate(g, &mut tau_dqd[ci][cj], k, dqd);
            if j != i {
                // Row j, column i.
                let dq = g.pair(fw.s[j], v.df[i]);
                let dqd = g.pair(fw.s[j], v.dfd[i]);
                accumulate(g, &mut tau_dq[cj][ci], k, dq);
                accumulate(g, &mut tau_dqd[cj][ci], k, dqd);
            }
            j = tree.bodies[j]
                .parent
                .expect("non-root bodies have a parent");
        }
        for (out, d) in [
            (&mut wrench_dq[ci], v.df[i]),
            (&mut wrench_dqd[ci], v.dfd[i]),
        ] {
            let d = g.f_scale(ki, d);
            out.0 = g.v_add(out.0, d.n);
            out.1 = g.v_add(out.1, d.f);
        }
    }
    Some(Analytical {
        tau_dq,
        tau_dqd,
        wrench_dq,
        wrench_dqd,
    })
}

/// Per body, what the pairings read: the variations of its subtree's wrench `dF_i` and
/// `dF'_i`, and `Y_i S_i` and `B_i^T S_i`.
struct Variations {
    df: Vec<Force>,
    dfd: Vec<Force>,
    ys: Vec<Force>,
    bs: Vec<Force>,
}

/// The backward pass (subtree sums: children have larger indices than their parents), then
/// each body's [`Variations`].
fn variations(g: &mut Graph, tree: &Tree, fw: &Forward) -> Variations {
    let n = tree.bodies.len();
    let mut y = fw.inertia.clone();
    let mut yd = fw.rate.clone();
    let mut h = fw.momentum.clone();
    let mut f = fw.wrench.clone();
    for i in (2..n).rev() {
        let p = tree.bodies[i]
            .parent
            .expect("non-root bodies have a parent");
        if p == 0 {
            continue;
        }
        y[p] = g.inertia_add(&y[p], &y[i]);
        yd[p] = g.inertia_add(&yd[p], &yd[i]);
        h[p] = g.f_add(h[p], h[i]);
        f[p] = g.f_add(f[p], f[i]);
    }
    let two = g.constant(2.0);
    let mut v = Variations {
        df: vec![Force::ZERO; n],
        dfd: vec![Force::ZERO; n],
        ys: vec![Force::ZERO; n],
        bs: vec![Force::ZERO; n],
    };
    for i in 1..n {
        let (s, w) = (fw.s[i], fw.w[i]);
        // B_i x = Y'_i x + x x* H_i.
        let b = |g: &mut Graph, x: Motion| {
            let r = g.inertia_mul(&yd[i], x);
            let c = g.f_cross(x, h[i]);
            g.f_add(r, c)
        };
        let turn = g.f_cross(s, f[i]);
        let ya = g.inertia_mul(&y[i], fw.da[i]);
        let bw = b(g, w);
        let sum = g.f_add(turn, ya);
        v.df[i] = g.f_add(sum, bw);
        let w2 = g.m_scale(two, w);
        let yw = g.inertia_mul(&y[i], w2);
        let bsj = b(g, s);
        v.dfd[i] = g.f_add(yw, bsj);
        v.ys[i] = g.inertia_mul(&y[i], s);
        let yds = g.inertia_mul(&yd[i], s);
        let sh = g.f_cross(s, h[i]);
        v.bs[i] = g.f_sub(yds, sh);
    }
    v
}

/// `*acc += k x`.
fn accumulate(g: &mut Graph, acc: &mut Id, k: Id, x: Id) {
    let kx = g.mul(k, x);
    *acc = g.add(*acc, kx);
}

/// The forward pass, root to leaves.
fn forward(g: &mut Graph, tree: &Tree, kin: &Kinematics) -> Forward {
    let n = tree.bodies.len();
    let zero_inertia = Inertia {
        m: ZERO,
        h: [ZERO; 3],
        j: [[ZERO; 3]; 3],
    };
    let mut fw = Forward {
        s: vec![Motion::ZERO; n],
        w: vec![Motion::ZERO; n],
        da: vec![Motion::ZERO; n],
        inertia: vec![zero_inertia; n],
        rate: vec![zero_inertia; n],
        momentum: vec![Force::ZERO; n],
        wrench: vec![Force::ZERO; n],
    };
    let mut v = vec![Motion::ZERO; n];
    let mut a = vec![Motion::ZERO; n];
    a[0].v = g.v_const(tree.gravity.map(|x| -x));
    for (i, body) in tree.bodies.iter().enumerate().skip(1) {
        let joint = body.joint.as_ref().expect("non-root bodies have a joint");
        let p = body.parent.expect("non-root bodies have a parent");
        // The axis in root axes: the joint's own motion leaves it fixed.
        let axis = g.v_const(joint.origin.rotate(joint.axis));
        let z = g.mat_vec(&kin.rot[p], axis);
        let s = match joint.kind {
            JointKind::Revolute => Motion {
                w: z,
                v: g.cross(kin.pos[i], z),
            },
            JointKind::Prismatic => Motion { w: [ZERO; 3], v: z },
        };
        let rate = joint_velocity(g, joint);
        let acc = joint_acceleration(g, joint);
        let w = g.m_cross(v[p], s);
        let srate = g.m_scale(rate, s);
        v[i] = g.m_add(v[p], srate);
        let sacc = g.m_scale(acc, s);
        let wrate = g.m_scale(rate, w);
        let ai = g.m_add(a[p], sacc);
        a[i] = g.m_add(ai, wrate);
        let as_ = g.m_cross(a[p], s);
        let vw = g.m_cross(v[p], w);
        fw.da[i] = g.m_add(as_, vw);
        fw.s[i] = s;
        fw.w[i] = w;
        let (inertia, central, com) = world_inertia(g, tree, kin, i);
        let momentum = g.inertia_mul(&inertia, v[i]);
        let ia = g.inertia_mul(&inertia, a[i]);
        let gyro = g.f_cross(v[i], momentum);
        fw.wrench[i] = g.f_add(ia, gyro);
        fw.rate[i] = inertia_rate(g, &inertia, &central, com, v[i]);
        fw.momentum[i] = momentum;
        fw.inertia[i] = inertia;
    }
    fw
}

/// Body `i`'s inertia about the root origin, its rotational inertia about its centre of mass in
/// root axes (`R I_c R^T`), and its centre of mass.
fn world_inertia(g: &mut Graph, tree: &Tree, kin: &Kinematics, i: usize) -> (Inertia, M3, V3) {
    let body = &tree.bodies[i].inertia;
    let m = g.constant(body.mass);
    let c = kin.point(g, i, body.com);
    let r = &kin.rot[i];
    let ic = g.m_const(body.inertia);
    let ric = g.mat_mul(r, &ic);
    let mut central = [[ZERO; 3]; 3];
    let mut j = [[ZERO; 3]; 3];
    let mc = g.v_scale(m, c);
    let cc = g.dot(c, c);
    let mcc = g.mul(m, cc);
    for a in 0..3 {
        for b in a..3 {
            central[a][b] = g.dot(ric[a], r[b]);
            central[b][a] = central[a][b];
            // + m (|c|^2 1 - c c^T).
            let cab = g.mul(mc[a], c[b]);
            let mut s = g.sub(central[a][b], cab);
            if a == b {
                s = g.add(s, mcc);
            }
            j[a][b] = s;
            j[b][a] = s;
        }
    }
    (Inertia { m, h: mc, j }, central, c)
}

/// The rate of change of a body's inertia `(m, h, J)` with centre of mass `c`, moving with `v`
/// (`central` its rotational inertia about `c`): `h' = m c'` with `c' = v.v + v.w x c`, and
/// `J' = [w]x R I_c R^T - R I_c R^T [w]x + m (2 (c . c') 1 - c' c^T - c c'^T)`.
fn inertia_rate(g: &mut Graph, inertia: &Inertia, central: &M3, c: V3, v: Motion) -> Inertia {
    let m = inertia.m;
    let wc = g.cross(v.w, c);
    let cdot = g.v_add(v.v, wc);
    let hdot = g.v_scale(m, cdot);
    let mut j = rotational_rate(g, central, v.w);
    let ccd = g.dot(c, cdot);
    let two = g.constant(2.0);
    let ccd2 = g.mul(two, ccd);
    let mccd2 = g.mul(m, ccd2);
    for a in 0..3 {
        for b in a..3 {
            let x = g.mul(hdot[a], c[b]);
            let y = g.mul(inertia.h[a], cdot[b]);
            let xy = g.add(x, y);
            let mut s = g.sub(j[a][b], xy);
            if a == b {
                s = g.add(s, mccd2);
            }
            j[a][b] = s;
            j[b][a] = s;
        }
    }
    Inertia {
        m: ZERO,
        h: hdot,
        j,
    }
}

/// `[w]x A - A [w]x` for symmetric `A`: `M + M^T` with `M = [w]x A`, whose column `b` is
/// `w x A e_b`.
fn rotational_rate(g: &mut Graph, a: &M3, w: V3) -> M3 {
    let cols: [V3; 3] = std::array::from_fn(|b| g.cross(w, [a[0][b], a[1][b], a[2][b]]));
    let mut j = [[ZERO; 3]; 3];
    for r in 0..3 {
        for c in r..3 {
            j[r][c] = g.add(cols[c][r], cols[r][c]);
            j[c][r] = j[r][c];
        }
    }
    j
}

#[cfg(test)]
mod tests {
    //! The analytical Jacobians against the forward-mode sweeps of the same graph, evaluated at
    //! random states, on models with every kind of joint the derivation covers.

    use super::*;
    use crate::algo::{derivatives, rnea::Rnea};
    use crate::sym::Var;
    use std::path::Path;

    fn tree(rel: &str, mimic: bool, root: Option<&str>) -> Tree {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
        let raw = crate::load::load(&path).expect("model loads");
        let root = root.map(|r| raw.link_named(r).expect("root link"));
        Tree::build(&raw, gaitgen_ir::DEFAULT_GRAVITY, mimic, root).expect("model builds")
    }

    /// A small deterministic generator (xorshift).
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            lo + (hi - lo) * (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The largest difference between the analytical and the swept Jacobians of the torques
    /// and of the root wrench, relative to the largest entry, over `states` random states.
    fn worst(tree: &Tree, states: usize) -> f64 {
        let mut g = Graph::new();
        let kin = Kinematics::build(&mut g, tree);
        let rnea = Rnea::build(&mut g, tree, &kin);
        let an = build(&mut g, tree, &kin).expect("the analytical derivatives apply");
        let dof = tree.dof();
        let sweep = derivatives::jacobians(&mut g, &rnea.tau, dof);
        let wrench: Vec<Id> = rnea
            .root_moment
            .into_iter()
            .chain(rnea.root_force)
            .collect();
        let wsweep = derivatives::jacobians(&mut g, &wrench, dof);
        // [output][coordinate] of the analytical root wrench Jacobians.
        let wjac = |w: &[(V3, V3)]| -> Vec<Vec<Id>> {
            (0..6)
                .map(|k| {
                    w.iter()
                        .map(|(n, f)| if k < 3 { n[k] } else { f[k - 3] })
                        .collect()
                })
                .collect()
        };
        let pairs = [
            (an.tau_dq.clone(), sweep.dq),
            (an.tau_dqd.clone(), sweep.dqd),
            (wjac(&an.wrench_dq), wsweep.dq),
            (wjac(&an.wrench_dqd), wsweep.dqd),
        ];
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut worst = 0.0f64;
        for _ in 0..states {
            let x: Vec<[f64; 3]> = (0..dof)
                .map(|_| {
                    [
                        rng.uniform(-1.5, 1.5),
                        rng.uniform(-3.0, 3.0),
                        rng.uniform(-10.0, 10.0),
                    ]
                })
                .collect();
            let value = |v: Var| match v {
                Var::Q(i) => x[i as usize][0],
                Var::Qd(i) => x[i as usize][1],
                Var::Qdd(i) => x[i as usize][2],
            };
            for (a, b) in &pairs {
                let ev = |m: &Vec<Vec<Id>>| -> Vec<f64> {
                    let ids: Vec<Id> = m.iter().flatten().copied().collect();
                    g.eval_many(&ids, &value)
                };
                let (a, b) = (ev(a), ev(b));
                let scale = b.iter().fold(1.0f64, |s, x| s.max(x.abs()));
                for (x, y) in a.iter().zip(&b) {
                    worst = worst.max((x - y).abs() / scale);
                }
            }
        }
        worst
    }

    #[test]
    fn equal_the_sweeps_on_every_kind_of_joint() {
        for (rel, mimic, root) in [
            ("models/biped4.urdf", false, None),
            ("models/biped4.dh.toml", false, None),
            ("tests/models/biped5.dh.toml", false, None),
            // Prismatic and continuous joints, a branching tree.
            ("tests/models/tree3d.urdf", false, None),
            // Mimic joints, with and without the coupling honoured.
            ("tests/models/mimic.urdf", true, None),
            ("tests/models/mimic.urdf", false, None),
            ("tests/models/mimic.urdf", true, Some("d")),
            // Re-rooted at a foot.
            ("models/human.urdf", false, Some("left_sole")),
            ("tests/models/floating_walker_expanded.urdf", false, None),
            ("tests/models/humanoid36.urdf", false, None),
        ] {
            let t = tree(rel, mimic, root);
            let w = worst(&t, 5);
            assert!(w < 1e-12, "{rel} (mimic {mimic}, root {root:?}): {w:e}");
        }
    }

    /// The OpenSim models whose joints all follow their coordinates at constant rates (custom
    /// joints of several axes, a linear coupling).
    #[test]
    fn equal_the_sweeps_on_opensim_models() {
        let mut covered = Vec::new();
        for rel in [
            "models/opensim/gait10dof18musc_subject01.osim",
            "models/opensim/arm26.osim",
            "models/opensim/tug_of_war.osim",
            "models/opensim/gait2354_subject01.osim",
            "tests/models/full_body.osim",
        ] {
            let t = tree(rel, false, None);
            if !applies(&mut Graph::new(), &t) {
                continue;
            }
            let w = worst(&t, 3);
            assert!(w < 1e-12, "{rel}: {w:e}");
            covered.push(rel);
        }
        assert!(covered.len() >= 2, "covered only {covered:?}");
    }

    #[test]
    fn models_with_curved_couplings_keep_the_sweeps() {
        let t = tree("models/opensim/gait2392_subject01.osim", false, None);
        let mut g = Graph::new();
        assert!(!applies(&mut g, &t));
        let kin = Kinematics::build(&mut g, &t);
        assert!(build(&mut g, &t, &kin).is_none());
    }
}
