//! The joint moments of a state with external loads applied: `tau = rnea(q, qd, qdd) - J^T w`,
//! each external wrench `w` (a force at a point and a free moment) mapped to the generalised
//! forces through the Jacobians of the body it pushes on.
//!
//! A force `f` at the point `p` on a body whose origin is `o`, with a free moment `m`, all in the
//! root frame (the ground of an OpenSim model), does the virtual work `f . dp + m . dtheta`:
//! with `dp = J_o dq + J_w dq x (p - o)` its generalised force is
//! `J_o^T f + J_w^T ((p - o) x f + m)`, `J_o` and `J_w` the body origin's linear and angular
//! Jacobians. OpenSim's inverse dynamics subtracts it from the torques of the free motion, as
//! here.

use super::loads::ForceSamples;
use crate::model::GaitModel;
use crate::oracle::scalar::{cross, mat_vec};
use crate::runtime::RuntimeModel;
use crate::tree::{JointKind, TreeModel};

/// What the dynamics of a trial need of a model: a compiled one ([`Compiled`]) or one read at run
/// time ([`RuntimeModel`], run by the oracle).
pub trait Multibody {
    /// The coordinates' names.
    fn coordinate_names(&self) -> Vec<&'static str>;
    /// The named frames.
    fn frame_names(&self) -> Vec<&'static str>;
    /// Whether each coordinate is an angle (its joint revolute), else a length.
    fn rotational(&self) -> Vec<bool>;
    /// Gravity in the root frame (m/s^2).
    fn gravity(&self) -> [f64; 3];
    /// Generalised forces of the free motion.
    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64>;
    /// A frame's origin, root frame.
    fn frame_position(&self, frame: usize, q: &[f64]) -> [f64; 3];
    /// A frame's rotation `root_R_frame`.
    fn frame_rotation(&self, frame: usize, q: &[f64]) -> [[f64; 3]; 3];
    /// A frame's rotation and origin together, `(root_R_frame, origin)`: one pass of the poses
    /// where the model computes them together.
    fn frame_pose(&self, frame: usize, q: &[f64]) -> ([[f64; 3]; 3], [f64; 3]) {
        (self.frame_rotation(frame, q), self.frame_position(frame, q))
    }
    /// `d origin / d q`, `[axis][coordinate]`.
    fn frame_jacobian(&self, frame: usize, q: &[f64]) -> Vec<Vec<f64>>;
    /// `omega = J qd` in root axes, `[axis][coordinate]`.
    fn frame_angular_jacobian(&self, frame: usize, q: &[f64]) -> Vec<Vec<f64>>;
    /// The zero-moment point of the free motion (no external loads) on the ground plane: where
    /// the ground would have to push for the motion to need no other external wrench.
    fn zmp(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> [f64; 3];
    /// Centre of mass of the moving bodies, root frame.
    fn com(&self, q: &[f64]) -> [f64; 3];
    /// The tree: bodies, joints, masses, frames.
    fn tree(&self) -> &TreeModel;
    /// Each coordinate's `[lower, upper]` position, infinite where the model gives none.
    fn position_limits(&self) -> Vec<[f64; 2]>;

    /// The generalised forces of the wrench `w` at `q`, `J^T w`: `J_o^T f + J_w^T ((p - o) x f
    /// + m)` by the Jacobians of the body's origin `o`.
    fn generalised_forces(&self, q: &[f64], w: &AppliedForce) -> Vec<f64> {
        let o = self.frame_position(w.frame, q);
        let jo = self.frame_jacobian(w.frame, q);
        let jw = self.frame_angular_jacobian(w.frame, q);
        let lever: [f64; 3] = std::array::from_fn(|i| w.point[i] - o[i]);
        let moment = cross(lever, w.force);
        let moment: [f64; 3] = std::array::from_fn(|i| moment[i] + w.torque[i]);
        (0..q.len())
            .map(|j| {
                (0..3)
                    .map(|a| jo[a][j] * w.force[a] + jw[a][j] * moment[a])
                    .sum()
            })
            .collect()
    }

    /// What a trial's frame needs at one state: the generalised forces with `loads` applied,
    /// the free motion's ZMP, the centre of mass and its velocity; on one pass of the poses
    /// where the model shares them.
    fn frame_state(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        loads: &[AppliedForce],
    ) -> FrameState {
        let mut tau = self.rnea(q, qd, qdd);
        self.subtract_loads(q, &mut tau, loads);
        let zmp = self.zmp(q, qd, qdd);
        let (com, com_velocity) = self.com_state(q, qd);
        FrameState {
            tau,
            zmp,
            com,
            com_velocity,
        }
    }

    /// `tau -= J^T w` for every wrench `w` of `loads` at `q`.
    fn subtract_loads(&self, q: &[f64], tau: &mut [f64], loads: &[AppliedForce]) {
        for w in loads {
            for (t, g) in tau.iter_mut().zip(self.generalised_forces(q, w)) {
                *t -= g;
            }
        }
    }

    /// Velocity of the centre of mass, `d com / dt` at `(q, qd)`: exact, by the oracle on dual
    /// numbers seeded with `qd`.
    fn com_velocity(&self, q: &[f64], qd: &[f64]) -> [f64; 3] {
        self.com_state(q, qd).1
    }

    /// The centre of mass and its velocity at `(q, qd)`, one pass of the oracle on dual numbers
    /// seeded with `qd` (the values are the centre, the tangents its velocity).
    fn com_state(&self, q: &[f64], qd: &[f64]) -> ([f64; 3], [f64; 3]) {
        use crate::oracle::scalar::Dual;
        let x: Vec<Dual> = q.iter().zip(qd).map(|(&v, &d)| Dual::new(v, d)).collect();
        let c = crate::oracle::kinematics::com(self.tree(), &x);
        (c.map(|c| c.v), c.map(|c| c.d))
    }
}

/// Whether each coordinate of `tree` is an angle: the joint that owns it is revolute.
pub fn rotational(tree: &TreeModel) -> Vec<bool> {
    let mut out = vec![false; tree.dof()];
    for j in tree
        .bodies
        .iter()
        .filter_map(|b| b.joint)
        .filter(|j| !j.mimic)
    {
        out[j.coordinate] = j.kind == JointKind::Revolute;
    }
    out
}

/// A compiled model as a [`Multibody`]: `Compiled::<_, 23>(Gait2392)`, or [`compiled`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Compiled<M, const N: usize>(pub M);

/// A compiled model as a [`Multibody`].
pub fn compiled<M: GaitModel<N>, const N: usize>(model: M) -> Compiled<M, N> {
    Compiled(model)
}

fn array<const N: usize>(x: &[f64]) -> [f64; N] {
    std::array::from_fn(|i| x[i])
}

impl<M: GaitModel<N>, const N: usize> Multibody for Compiled<M, N> {
    fn coordinate_names(&self) -> Vec<&'static str> {
        M::JOINT_NAMES.to_vec()
    }
    fn frame_names(&self) -> Vec<&'static str> {
        M::FRAME_NAMES.to_vec()
    }
    fn rotational(&self) -> Vec<bool> {
        rotational(&M::TREE)
    }
    fn gravity(&self) -> [f64; 3] {
        M::GRAVITY
    }
    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        self.0.rnea(&array(q), &array(qd), &array(qdd)).to_vec()
    }
    fn frame_position(&self, frame: usize, q: &[f64]) -> [f64; 3] {
        self.0.frame_position(frame, &array(q))
    }
    fn frame_rotation(&self, frame: usize, q: &[f64]) -> [[f64; 3]; 3] {
        self.0.frame_rotation(frame, &array(q))
    }
    fn frame_jacobian(&self, frame: usize, q: &[f64]) -> Vec<Vec<f64>> {
        self.0
            .frame_jacobian(frame, &array(q))
            .map(|r| r.to_vec())
            .to_vec()
    }
    fn frame_angular_jacobian(&self, frame: usize, q: &[f64]) -> Vec<Vec<f64>> {
        let w = self.0.frame_angular_jacobian(frame, &array(q));
        w.map(|r| r.to_vec()).to_vec()
    }
    fn zmp(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> [f64; 3] {
        self.0.zmp(&array(q), &array(qd), &array(qdd))
    }
    fn com(&self, q: &[f64]) -> [f64; 3] {
        self.0.com(&array(q))
    }
    fn tree(&self) -> &TreeModel {
        &M::TREE
    }
    fn position_limits(&self) -> Vec<[f64; 2]> {
        M::POSITION_LIMITS.to_vec()
    }
}

impl Multibody for RuntimeModel {
    fn coordinate_names(&self) -> Vec<&'static str> {
        self.joint_names.clone()
    }
    fn frame_names(&self) -> Vec<&'static str> {
        self.frame_names.clone()
    }
    fn rotational(&self) -> Vec<bool> {
        rotational(&self.tree)
    }
    fn gravity(&self) -> [f64; 3] {
        self.tree.gravity
    }
    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        crate::oracle::rnea(&self.tree, q, qd, qdd)
    }
    fn frame_position(&self, frame: usize, q: &[f64]) -> [f64; 3] {
        crate::oracle::frame_position(&self.tree, frame, q)
    }
    fn frame_rotation(&self, frame: usize, q: &[f64]) -> [[f64; 3]; 3] {
        crate::oracle::frame_rotation(&self.tree, frame, q)
    }
    /// A frame on the root (the ground) without a pass; any other by one pass of the poses.
    fn frame_pose(&self, frame: usize, q: &[f64]) -> ([[f64; 3]; 3], [f64; 3]) {
        let f = &self.tree.frames[frame];
        if f.body == 0 {
            return (f.offset.rot, f.offset.pos);
        }
        let poses = crate::oracle::kinematics::poses::<f64>(&self.tree, q);
        let rot = crate::oracle::scalar::mat_mul(&poses.rot[f.body], &f.offset.rot);
        (
            rot,
            crate::oracle::kinematics::point(&poses, f.body, f.offset.pos),
        )
    }
    fn frame_jacobian(&self, frame: usize, q: &[f64]) -> Vec<Vec<f64>> {
        crate::oracle::frame_jacobian(&self.tree, frame, q)
    }
    fn frame_angular_jacobian(&self, frame: usize, q: &[f64]) -> Vec<Vec<f64>> {
        crate::oracle::frame_angular_jacobian(&self.tree, frame, q)
    }
    fn zmp(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> [f64; 3] {
        crate::oracle::zmp(&self.tree, q, qd, qdd)
    }
    fn com(&self, q: &[f64]) -> [f64; 3] {
        crate::oracle::com(&self.tree, q)
    }
    fn com_state(&self, q: &[f64], qd: &[f64]) -> ([f64; 3], [f64; 3]) {
        crate::oracle::kinematics::com_state(&self.tree, q, qd)
    }
    fn tree(&self) -> &TreeModel {
        &self.tree
    }
    fn position_limits(&self) -> Vec<[f64; 2]> {
        self.position_limits.clone()
    }
    /// By the joints from the body to the root (`subtract_loads_on`).
    fn generalised_forces(&self, q: &[f64], w: &AppliedForce) -> Vec<f64> {
        let mut tau = vec![0.0; q.len()];
        self.subtract_loads(q, &mut tau, std::slice::from_ref(w));
        tau.iter_mut().for_each(|t| *t = -*t);
        tau
    }
    /// By the joints from each body to the root (`subtract_loads_on`), on one pass of the
    /// poses for all the loads.
    fn subtract_loads(&self, q: &[f64], tau: &mut [f64], loads: &[AppliedForce]) {
        if !loads.is_empty() {
            let poses = crate::oracle::kinematics::poses::<f64>(&self.tree, q);
            subtract_loads_on(&self.tree, &poses, q, tau, loads);
        }
    }
    /// One pass of the poses for the recursions, the loads and the centre of mass.
    fn frame_state(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        loads: &[AppliedForce],
    ) -> FrameState {
        use crate::oracle::{kinematics, rnea};
        let tree = &self.tree;
        let poses = kinematics::poses::<f64>(tree, q);
        let w = rnea::rnea_on(tree, &poses, q, qd, qdd);
        let zmp = rnea::zmp_of(tree, &w);
        let mut tau = w.tau;
        subtract_loads_on(tree, &poses, q, &mut tau, loads);
        let (com, com_velocity) = kinematics::com_state_on(tree, &poses, q, qd);
        FrameState {
            tau,
            zmp,
            com,
            com_velocity,
        }
    }
}

/// `tau -= J^T w` for the `loads` on `tree` at `q` with poses `poses`, by the joints from each
/// body to the root: a revolute joint of world axis `a` through its child's origin `c` takes
/// `a . ((p - c) x f + m)`, a prismatic one `a . f`, each times its coupling's slope in the
/// coordinate it follows (virtual work, the Jacobians' columns without forming them).
fn subtract_loads_on(
    tree: &TreeModel,
    poses: &crate::oracle::kinematics::Poses<f64>,
    q: &[f64],
    tau: &mut [f64],
    loads: &[AppliedForce],
) {
    for w in loads {
        let mut b = tree.frames[w.frame].body;
        while let (Some(parent), Some(j)) = (tree.bodies[b].parent, &tree.bodies[b].joint) {
            let axis = mat_vec(&poses.rot[b], j.axis);
            let along = match j.kind {
                JointKind::Prismatic => w.force,
                JointKind::Revolute => {
                    let lever: [f64; 3] = std::array::from_fn(|i| w.point[i] - poses.pos[b][i]);
                    let m = cross(lever, w.force);
                    std::array::from_fn(|i| m[i] + w.torque[i])
                }
            };
            let slope = j.coupling.derivative(q[j.coordinate], 1);
            tau[j.coordinate] -= slope * (0..3).map(|i| axis[i] * along[i]).sum::<f64>();
            b = parent;
        }
    }
}

/// What a trial's frame needs at one state ([`Multibody::frame_state`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FrameState {
    /// Generalised forces with the loads applied.
    pub tau: Vec<f64>,
    /// The free motion's ZMP.
    pub zmp: [f64; 3],
    /// Centre of mass.
    pub com: [f64; 3],
    /// Its velocity.
    pub com_velocity: [f64; 3],
}

/// A wrench on a body, root frame: a force at a point, and a free moment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AppliedForce {
    /// The frame (index into the model's frames) of the body pushed on.
    pub frame: usize,
    /// Force (N).
    pub force: [f64; 3],
    /// Point of application (m).
    pub point: [f64; 3],
    /// Free moment (N m).
    pub torque: [f64; 3],
}

/// The frames of a load: the body pushed on, the force's frame, the point's frame (indices into
/// the model's frames); `None` for a frame the model does not have.
pub fn frames_of<M: Multibody + ?Sized>(model: &M, samples: &ForceSamples) -> Option<[usize; 3]> {
    let names = model.frame_names();
    let index = |name: &str| names.iter().position(|n| *n == name);
    let f = &samples.force;
    Some([
        index(&f.body)?,
        index(&f.force_frame)?,
        index(&f.point_frame)?,
    ])
}

/// The wrench `[force, point, torque]` given in the frames `[body, force frame, point frame]`
/// ([`frames_of`]), at `q` in the root frame: force and torque rotated from their frame, the
/// point placed from its (`ground` is the root).
pub fn applied_at<M: Multibody + ?Sized>(
    model: &M,
    [body, force_frame, point_frame]: [usize; 3],
    [f, p, m]: [[f64; 3]; 3],
    q: &[f64],
) -> AppliedForce {
    let in_force = model.frame_pose(force_frame, q);
    let in_point = if point_frame == force_frame {
        in_force
    } else {
        model.frame_pose(point_frame, q)
    };
    let placed = mat_vec(&in_point.0, p);
    AppliedForce {
        frame: body,
        force: mat_vec(&in_force.0, f),
        point: std::array::from_fn(|i| in_point.1[i] + placed[i]),
        torque: mat_vec(&in_force.0, m),
    }
}

/// The generalised forces of `(q, qd, qdd)` with `loads` applied: `rnea - J^T w`.
pub fn inverse_dynamics<M: Multibody + ?Sized>(
    model: &M,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    loads: &[AppliedForce],
) -> Vec<f64> {
    let mut tau = model.rnea(q, qd, qdd);
    model.subtract_loads(q, &mut tau, loads);
    tau
}
