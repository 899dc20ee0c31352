//! The raw model: links and joints as a loader read them from the file, names unresolved.

use super::{Coupling, Inertia, Pose};
use crate::error::{ensure, Error, Result};
use serde::{Deserialize, Serialize};

/// `` `a`, `b`, `c` ``, shortened after eight names.
pub(super) fn names_list<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let names: Vec<String> = names.map(|n| format!("`{n}`")).collect();
    match names.len() {
        0..=8 => names.join(", "),
        n => format!("{}, ... ({n} links)", names[..8].join(", ")),
    }
}

/// Joint types as written in the model file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RawJointKind {
    /// Rotation about the axis, limited or not.
    Revolute,
    /// Translation along the axis.
    Prismatic,
    /// No motion.
    Fixed,
}

/// A link as written in the file.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RawLink {
    /// Link name.
    pub name: String,
    /// Inertia in the link frame (massless when the file gives none).
    pub inertia: Inertia,
    /// Whether the link is a named frame of the model (`FRAME_NAMES`); the links a loader adds
    /// between the steps of one joint (an OpenSim joint's transform axes) are not.
    pub frame: bool,
}

/// A joint as written in the file.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RawJoint {
    /// Joint name.
    pub name: String,
    /// Joint type.
    pub kind: RawJointKind,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Pose of the joint frame (the child link frame at zero motion) in the parent link frame.
    pub origin: Pose,
    /// Motion axis in the joint frame (normalised by [`crate::ir::Tree::build`]).
    pub axis: [f64; 3],
    /// How the joint follows a coordinate (a URDF `<mimic>`, an OpenSim transform axis), if
    /// the file says; `None`: it owns its coordinate and its position is that coordinate.
    pub coupling: Option<RawCoupling>,
    /// `<limit>`, as far as the file gives it.
    pub limits: RawLimits,
    /// The coordinate's default position (an OpenSim coordinate's `<default_value>`; 0 for
    /// URDF and DH), rad or m.
    pub default: f64,
}

/// A joint's limits as the file gives them, `None` where it gives none (a continuous joint's
/// position is unbounded whatever it says).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct RawLimits {
    /// Lowest position, rad or m.
    pub lower: Option<f64>,
    /// Highest position, rad or m.
    pub upper: Option<f64>,
    /// Largest torque or force magnitude, N m or N.
    pub effort: Option<f64>,
    /// Largest speed, rad/s or m/s.
    pub velocity: Option<f64>,
}

impl RawLimits {
    /// The limits, unbounded (infinite) where none is given; an error names the joint when a
    /// bound is NaN, the position range is empty, or an effort or velocity is negative.
    pub fn validated(&self, what: &str) -> Result<Limits> {
        let none = Limits::UNBOUNDED;
        let limits = Limits {
            position: [
                self.lower.unwrap_or(none.position[0]),
                self.upper.unwrap_or(none.position[1]),
            ],
            effort: self.effort.unwrap_or(none.effort),
            velocity: self.velocity.unwrap_or(none.velocity),
        };
        let all = [
            limits.position[0],
            limits.position[1],
            limits.effort,
            limits.velocity,
        ];
        ensure!(!all.iter().any(|x| x.is_nan()), "{what}: a <limit> is NaN");
        ensure!(
            limits.position[0] <= limits.position[1],
            "{what}: <limit> lower {} is above upper {}",
            limits.position[0],
            limits.position[1]
        );
        ensure!(
            limits.effort >= 0.0 && limits.velocity >= 0.0,
            "{what}: <limit> effort {} and velocity {} must not be negative",
            limits.effort,
            limits.velocity
        );
        Ok(limits)
    }
}

/// A joint's limits; unbounded ones are infinite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// `[lower, upper]` position, rad or m.
    pub position: [f64; 2],
    /// Largest torque or force magnitude, N m or N.
    pub effort: f64,
    /// Largest speed, rad/s or m/s.
    pub velocity: f64,
}

impl Limits {
    /// No limit at all.
    pub const UNBOUNDED: Limits = Limits {
        position: [f64::NEG_INFINITY, f64::INFINITY],
        effort: f64::INFINITY,
        velocity: f64::INFINITY,
    };
}

/// How a joint's position follows a coordinate: `function(q)`, with `q` its own coordinate or
/// that of the joint it follows.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RawCoupling {
    /// The joint whose coordinate drives this one (`None`: its own).
    pub follows: Option<String>,
    /// The position as a function of that coordinate.
    pub function: Coupling,
    /// Whether it applies only when asked (a URDF `<mimic>`: the macro's `mimic = true`); an
    /// OpenSim coupling is the model and always applies.
    pub optional: bool,
}

/// A model as loaded, before validation.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RawModel {
    /// Robot name.
    pub name: String,
    /// Links, in file order.
    pub links: Vec<RawLink>,
    /// Joints, in file order.
    pub joints: Vec<RawJoint>,
    /// Gravity from the file, if the format carries it (DH tables do).
    pub gravity: Option<[f64; 3]>,
}

impl RawModel {
    /// The index of the link called `name`; an error lists the links when there is none.
    pub fn link_named(&self, name: &str) -> Result<usize> {
        self.links
            .iter()
            .position(|l| l.name == name)
            .ok_or_else(|| {
                Error::new(format!(
                    "root link `{name}` is not a link of the model (its links: {})",
                    names_list(self.links.iter().map(|l| l.name.as_str()))
                ))
            })
    }
}
