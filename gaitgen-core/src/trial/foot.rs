//! The stance foot of a recorded walk, read off the model: which coordinates are its ankle (for
//! PGM), which are the floating base's (not actuated), the sole's size (for DGM, K and the
//! margins of stability) and the reach of eq 17 from the ankle.
//!
//! - **Ankle.** From the body a plate pushes on (OpenSim's `calcn_r`), up the tree while the
//!   next body up is lighter than the foot (that body and what hangs below it): the ankle's
//!   coordinates are those of the joints passed (Gait2392: the subtalar joint, then the talus's
//!   ankle joint; the tibia is heavier than the foot and ends the walk). The ankle centre is the
//!   origin of the last body reached (the talus), the joint's centre.
//! - **Floating base.** The coordinates from the root to the first body with mass (OpenSim's
//!   pelvis: its six coordinates), when the chain translates (has a prismatic joint): what the
//!   ground does to the pelvis is a residual, not an actuator. A model rooted at its stance foot
//!   (the paper's biped) has none.
//! - **Sole** (when not given). OpenSim's bodies carry no sole: the sole runs, along the foot's
//!   heading (its body's x axis in the ground plane), from the farthest point behind the ankle
//!   centre to the farthest point ahead of it among the foot's body origins and mass centres
//!   (Gait2392: the heel, the calcaneus's origin; the toes' mass centre), and is as wide as 0.36
//!   of that length, the ratio of foot breadth to foot length of Winter's anthropometric table
//!   (0.055 H / 0.152 H). A lab that measured the subject's feet gives them instead.
//! - **Reach** (eq 17's numerator, before the foot): `sum_i m_i (d_i + |c_i|) / sum_i m_i` over
//!   the bodies above the ankle, `d_i` the length of the tree path from the ankle centre to
//!   body `i`'s origin (the sum of the joint offsets along it, a prismatic joint adding its
//!   farthest position, a coupled one its largest over its leader's range): the triangle
//!   inequality bounds the centre of mass's distance from the ankle by it. The path does not pass
//!   through the ground.

use super::dynamics::Multibody;
use crate::tree::{JointKind, TreeModel};

/// Foot breadth over foot length, Winter's anthropometric table (0.055 H / 0.152 H).
pub const BREADTH_OVER_LENGTH: f64 = 0.055 / 0.152;

/// A stance foot's sole: a rectangle of the ground plane along the foot's heading, its origin
/// under the ankle centre (m).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SoleSize {
    /// Behind the ankle (the paper's `a`).
    pub heel: f64,
    /// Ahead of the ankle (the paper's `b`).
    pub toe: f64,
    /// Side to side.
    pub width: f64,
}

/// The stance foot on the body one load pushes on.
#[derive(Clone, Debug, PartialEq)]
pub struct StanceFoot {
    /// The body pushed on.
    pub body: usize,
    /// The body whose origin is the ankle centre (its joint's child).
    pub ankle_body: usize,
    /// The ankle's coordinates (PGM's `tau_A`), root to foot.
    pub ankle: Vec<usize>,
    /// The bodies of the foot: `ankle_body` and every body below it.
    pub foot: Vec<bool>,
    /// The reach of eq 17 from the ankle centre (m).
    pub reach: f64,
}

/// Whether `b` is `ancestor` or below it.
fn below(tree: &TreeModel, mut b: usize, ancestor: usize) -> bool {
    loop {
        if b == ancestor {
            return true;
        }
        match tree.bodies[b].parent {
            Some(p) => b = p,
            None => return false,
        }
    }
}

/// The mass of `top` and every body below it.
fn subtree_mass(tree: &TreeModel, top: usize) -> f64 {
    (0..tree.bodies.len())
        .filter(|&b| below(tree, b, top))
        .map(|b| tree.bodies[b].mass)
        .sum()
}

impl StanceFoot {
    /// The stance foot of the body `body` of `model`'s tree.
    pub fn of<M: Multibody + ?Sized>(model: &M, body: usize) -> StanceFoot {
        let tree = model.tree();
        let limits = model.position_limits();
        let foot_mass = subtree_mass(tree, body);
        let mut ankle = Vec::new();
        let mut b = body;
        while let (Some(parent), Some(j)) = (tree.bodies[b].parent, &tree.bodies[b].joint) {
            if !j.mimic && !ankle.contains(&j.coordinate) {
                ankle.push(j.coordinate);
            }
            if parent == 0 || tree.bodies[parent].mass >= foot_mass {
                break;
            }
            b = parent;
        }
        // Over massless links (an OpenSim joint's steps), the ankle centre is the top one's.
        let ankle_body = b;
        ankle.reverse();
        let foot: Vec<bool> = (0..tree.bodies.len())
            .map(|i| below(tree, i, ankle_body))
            .collect();
        let reach = reach(tree, ankle_body, &foot, &limits);
        StanceFoot {
            body,
            ankle_body,
            ankle,
            foot,
            reach,
        }
    }

    /// The sole from the model at `q`: along `heading` (a unit vector of the ground plane), the
    /// farthest of the foot's body origins and mass centres behind and ahead of the ankle
    /// centre; as wide as [`BREADTH_OVER_LENGTH`] of its length.
    pub fn sole<M: Multibody + ?Sized>(&self, model: &M, q: &[f64], heading: [f64; 3]) -> SoleSize {
        let tree = model.tree();
        let poses = crate::oracle::kinematics::poses::<f64>(tree, q);
        let origin = |b: usize| poses.pos[b];
        let ankle = origin(self.ankle_body);
        let (mut behind, mut ahead) = (0.0f64, 0.0f64);
        for (b, body) in tree.bodies.iter().enumerate() {
            if !self.foot[b] {
                continue;
            }
            let r = poses.rot[b];
            let c: [f64; 3] = std::array::from_fn(|i| {
                origin(b)[i] + (0..3).map(|k| r[i][k] * body.com[k]).sum::<f64>()
            });
            for p in [origin(b), c] {
                let along: f64 = (0..3).map(|i| (p[i] - ankle[i]) * heading[i]).sum();
                behind = behind.max(-along);
                ahead = ahead.max(along);
            }
        }
        SoleSize {
            heel: behind,
            toe: ahead,
            width: BREADTH_OVER_LENGTH * (behind + ahead),
        }
    }
}

/// The floating base's coordinates: those of the joints from the root to the first body with
/// mass, when one of them is prismatic (the chain translates); else none.
pub fn floating_base(tree: &TreeModel) -> Vec<usize> {
    let chain = crate::measures::ground::root_chain(tree);
    if !chain.iter().any(|j| j.kind == JointKind::Prismatic) {
        return Vec::new();
    }
    chain
        .iter()
        .filter(|j| !j.mimic)
        .map(|j| j.coordinate)
        .collect()
}

/// The largest distance a joint moves its child's origin from where the joint's offset puts
/// it: a prismatic joint's farthest position over its leader coordinate's range (sampled,
/// ends included), zero for a revolute joint or an unbounded range.
fn slide(j: &crate::tree::JointModel, limits: &[[f64; 2]]) -> f64 {
    if j.kind != JointKind::Prismatic {
        return 0.0;
    }
    let [lo, hi] = limits[j.coordinate];
    if !(lo.is_finite() && hi.is_finite()) {
        return 0.0;
    }
    const SAMPLES: usize = 33;
    (0..SAMPLES)
        .map(|k| lo + (hi - lo) * k as f64 / (SAMPLES - 1) as f64)
        .map(|x| j.coupling.derivative(x, 0).abs())
        .fold(0.0, f64::max)
}

/// The reach of eq 17 from the origin of `ankle_body` over the bodies not in `foot`, by tree
/// paths that do not pass through the root.
fn reach(tree: &TreeModel, ankle_body: usize, foot: &[bool], limits: &[[f64; 2]]) -> f64 {
    let n = tree.bodies.len();
    let norm = |p: [f64; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    // The length of the edge between a body and its parent.
    let edge = |b: usize| {
        tree.bodies[b]
            .joint
            .map_or(0.0, |j| norm(j.origin.pos) + slide(&j, limits))
    };
    let mut distance = vec![f64::NAN; n];
    distance[ankle_body] = 0.0;
    let mut stack = vec![ankle_body];
    while let Some(b) = stack.pop() {
        let d = distance[b];
        let mut next: Vec<(usize, f64)> = Vec::new();
        if let Some(p) = tree.bodies[b].parent {
            next.push((p, d + edge(b)));
        }
        for c in (0..n).filter(|&c| tree.bodies[c].parent == Some(b)) {
            next.push((c, d + edge(c)));
        }
        for (to, length) in next {
            if distance[to].is_nan() && !foot[to] {
                distance[to] = length;
                if to != 0 {
                    stack.push(to);
                }
            }
        }
    }
    let (mut moment, mut mass) = (0.0, 0.0);
    for (b, body) in tree.bodies.iter().enumerate().skip(1) {
        if foot[b] || distance[b].is_nan() || body.mass == 0.0 {
            continue;
        }
        moment += body.mass * (distance[b] + norm(body.com));
        mass += body.mass;
    }
    if mass > 0.0 {
        moment / mass
    } else {
        0.0
    }
}
