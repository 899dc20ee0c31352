//! The static description of a kinematic tree that `gait_model!` emits beside the generated code.
//!
//! It carries the validated model (bodies in generalised-coordinate order, merged inertias,
//! frames) so that the interpreted algorithms of `gaitgen::oracle` can run the same model with
//! loops: the independent check of the generated code, and the baseline of the benchmarks.

use crate::coupling::Coupling;

/// A rigid transform: `x_parent = rot * x_child + pos`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Rotation matrix, row-major.
    pub rot: [[f64; 3]; 3],
    /// Translation (m).
    pub pos: [f64; 3],
}

/// Kind of a movable joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis (q in rad, effort in N m).
    Revolute,
    /// Translation along the axis (q in m, effort in N).
    Prismatic,
}

/// The joint moving a body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointModel {
    /// Joint name from the model file.
    pub name: &'static str,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Pose of the joint frame at q = 0 in the parent body frame.
    pub origin: Pose,
    /// Unit axis in the joint frame.
    pub axis: [f64; 3],
    /// The generalised coordinate driving the joint (its own, or the one it follows).
    pub coordinate: usize,
    /// The joint's position as a function of that coordinate (`q` itself for a URDF joint).
    pub coupling: Coupling,
    /// Whether the joint follows a coordinate it does not own (a URDF `<mimic>`, or an OpenSim
    /// transform axis after the first that its coordinate drives).
    pub mimic: bool,
}

/// One rigid body (a moving link with the links fixed to it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyModel {
    /// Name of the link owning the body frame.
    pub name: &'static str,
    /// Parent body index (`None` for the root, the support).
    pub parent: Option<usize>,
    /// The joint moving it (`None` for the root).
    pub joint: Option<JointModel>,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: [f64; 3],
    /// Inertia about the centre of mass, body axes (kg m^2).
    pub inertia: [[f64; 3]; 3],
}

/// A named frame fixed to a body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameModel {
    /// Frame (link) name.
    pub name: &'static str,
    /// Body index.
    pub body: usize,
    /// Pose of the frame in the body frame.
    pub offset: Pose,
}

/// A validated kinematic tree: bodies depth-first from the root, each non-root body moved by
/// its joint, whose position is `coupling(q[coordinate])`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TreeModel {
    /// Robot name.
    pub name: &'static str,
    /// Bodies; `bodies[0]` is the root.
    pub bodies: &'static [BodyModel],
    /// Named frames.
    pub frames: &'static [FrameModel],
    /// Gravity in the root frame (m/s^2).
    pub gravity: [f64; 3],
}

impl TreeModel {
    /// Number of generalised coordinates (movable joints that are not mimics).
    pub fn dof(&self) -> usize {
        self.bodies
            .iter()
            .filter(|b| b.joint.is_some_and(|j| !j.mimic))
            .count()
    }

    /// Total mass of the moving bodies (the root excluded).
    pub fn moving_mass(&self) -> f64 {
        self.bodies[1..].iter().map(|b| b.mass).sum()
    }

    /// Upward unit normal of the ground plane, `-g / |g|`.
    pub fn up(&self) -> [f64; 3] {
        let n = crate::float::sqrt(self.gravity.iter().map(|x| x * x).sum::<f64>());
        self.gravity.map(|x| -x / n)
    }
}
