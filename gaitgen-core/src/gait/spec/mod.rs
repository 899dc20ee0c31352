//! Gait specifications: the gait problem of eqs 18-28 for any compiled model, from a TOML file
//! that names frames and joints.
//!
//! One step of single support on `[-T, T]`, `T = step_length / (2 speed)` (eq 8), standing on the
//! model's root (the stance foot; compile a pelvis-rooted URDF with `root = "sole"`). Axes are
//! the root frame's: x forward, the vertical the axis gravity is along, and the remaining one
//! lateral. `models/biped4.gait.toml` is the paper's problem; `models/human.gait.toml` a 3D
//! step of the bundled human. Every key:
//!
//! ```toml
//! speed = 1.53              # v (m/s)
//! step_length = 0.5         # sl (m): the swing foot goes from x = -sl to x = sl
//! step_height = 0.1         # sh (m): swing-foot height at t = 0, within +- step_height_tol
//! step_height_tol = 0.01    # eps (m), default 0.01
//! initial_height = 0.07     # swing-foot height at -T (m), default 0 (mhi in the paper)
//! step_width = -0.18        # lateral position of the swing foot at both ends (m), optional
//! degree = 3                # polynomial degree of each joint (eq 19), default 3
//! grid = 11                 # points of the constraint grid t_i, default 11
//! quadrature = "gauss:24"   # rule of the cost integral, default gauss:24
//! joint_limits = false      # the model's position limits on the grid, default true
//! torque_limits = false     # |tau_i| <= the model's effort limit on the grid, default true
//!
//! [swing_foot]
//! frame = "swing_ankle"     # the frame placed at the ends of the step
//! flat = false              # sole level and pointing forward at -T and T, default false
//!
//! [support]                 # the stance sole's rectangle, root frame: x in [-a, b], y in [-c, d]
//! heel = 0.10               # a
//! toe = 0.20                # b
//! right = 0.05              # c, optional (3D)
//! left = 0.05               # d, optional (3D)
//! zmp = true                # the ZMP inside it on the grid, default true
//! min_normal_force = 0.2    # the normal force >= 0.2 of the weight on the grid, optional
//!
//! [[equal]]                 # sum_j c_j q_j = value on the grid (eq 28: theta1 = -theta2)
//! joints = { stance_ankle = 1.0, stance_hip = 1.0 }
//! value = 0.0               # default 0
//!
//! [[joint]]                 # a bound on one joint: when = start | mid | end | grid | a time (s)
//! name = "swing_knee"
//! when = "grid"
//! max = 0.0                 # and/or min = ..., or equal = ...
//!
//! [upright]                 # a frame's z axis leaning at most max_tilt (rad) forward or sideways
//! frame = "trunk"
//! max_tilt = 0.2
//!
//! [mirror]                  # a periodic walk: the step ends in its start's mirror image
//! pairs = { left_knee = "right_knee" }   # q_j(T) = s_j q_m(j)(-T), m swapping the pairs
//! negate = ["lumbar_bending"]            # s_j = -1 (default: none)
//! velocities = true                      # the same for the joint velocities, default true
//!
//! [posture]                 # the standing pose the start is sought near (default q = 0)
//! stance_ankle = 1.5708
//!
//! [weights]                 # cost weights w_i of eq 20; exactly one of:
//! passivity = true          # eq 21 with tau_max from the model's effort limits (the default)
//! # tau_max = { stance_ankle = 1.0, ... }  eq 21 with these tau_max (every joint)
//! # values = { stance_ankle = 0.5, ... }   the w_i themselves (joints not named: 0)
//! ```
//!
//! The start is [`start::initial_guess`]: inverse kinematics at `-T`, `0` and `T`.

mod mirror;
mod rows;
pub mod start;

pub use mirror::Mirror;

use crate::error::GaitError;
use crate::model::GaitModel;
use crate::problem::{GaitProblem, Quantity, When};
use crate::quadrature::Quadrature;
use serde::Deserialize;
use std::collections::BTreeMap;

/// A gait specification, as read from TOML (see the module documentation for the format).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitSpec {
    /// Walking speed `v` (m/s).
    pub speed: f64,
    /// Step length `sl` (m).
    pub step_length: f64,
    /// Swing-foot height at mid-stance `sh` (m).
    pub step_height: f64,
    /// Its tolerance `eps` (m).
    #[serde(default = "default_tol")]
    pub step_height_tol: f64,
    /// Swing-foot height at `-T` (m).
    #[serde(default)]
    pub initial_height: f64,
    /// Lateral position of the swing foot at both ends (m); unconstrained when absent.
    #[serde(default)]
    pub step_width: Option<f64>,
    /// Polynomial degree.
    #[serde(default = "default_degree")]
    pub degree: usize,
    /// Points of the constraint grid.
    #[serde(default = "default_grid")]
    pub grid: usize,
    /// Cost quadrature, as `gauss:N`, `simpson:N`... (see [`Quadrature`]).
    #[serde(default)]
    pub quadrature: Option<String>,
    /// The model's joint position limits on the grid.
    #[serde(default = "yes")]
    pub joint_limits: bool,
    /// `|tau_i| <= EFFORT_LIMITS[i]` on the grid (the paper's actuation capacities).
    #[serde(default = "yes")]
    pub torque_limits: bool,
    /// The swing foot.
    pub swing_foot: SwingFoot,
    /// The stance foot's support rectangle.
    #[serde(default)]
    pub support: Option<Support>,
    /// Linear joint equalities on the grid.
    #[serde(default)]
    pub equal: Vec<JointSum>,
    /// Bounds on single joints.
    #[serde(default)]
    pub joint: Vec<JointBound>,
    /// An upright frame (the torso).
    #[serde(default)]
    pub upright: Option<Upright>,
    /// One step of a periodic walk: the step ends in its start's mirror image.
    #[serde(default)]
    pub mirror: Option<Mirror>,
    /// Cost weights.
    #[serde(default)]
    pub weights: Weights,
    /// The standing posture the start is sought near, by joint name (rad or m); joints not
    /// named stand at 0 (a URDF humanoid stands at `q = 0`).
    #[serde(default)]
    pub posture: BTreeMap<String, f64>,
}

/// The default `eps`: 1 cm. The paper leaves it unstated; see the README for its effect.
pub const DEFAULT_STEP_HEIGHT_TOL: f64 = 0.01;

/// Passivity weights (eq 21): `w_i` proportional to `1 / tau_max,i^2`, normalised to sum 1.
pub fn passivity_weights<const N: usize>(tau_max: [f64; N]) -> [f64; N] {
    let inv = tau_max.map(|t| 1.0 / (t * t));
    let s: f64 = inv.iter().sum();
    inv.map(|w| w / s)
}

pub use crate::model::vertical_axis;

fn default_tol() -> f64 {
    DEFAULT_STEP_HEIGHT_TOL
}
fn default_degree() -> usize {
    3
}
fn default_grid() -> usize {
    11
}
fn yes() -> bool {
    true
}

/// The swing foot.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwingFoot {
    /// The frame placed at the ends of the step.
    pub frame: String,
    /// Level and pointing forward at both ends.
    #[serde(default)]
    pub flat: bool,
}

/// The stance sole's rectangle, `x in [-heel, toe]`, `y in [-right, left]` (m).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Support {
    /// `a`: behind the root origin.
    pub heel: f64,
    /// `b`: ahead of it.
    pub toe: f64,
    /// `c`: to its right (3D models).
    #[serde(default)]
    pub right: Option<f64>,
    /// `d`: to its left (3D models).
    #[serde(default)]
    pub left: Option<f64>,
    /// Keep the ZMP inside on the grid.
    #[serde(default = "yes")]
    pub zmp: bool,
    /// The normal force at least this fraction of the weight on the grid. A foot can only push
    /// on the ground, and the ZMP (the moment divided by the normal force) means nothing where
    /// the normal force is not positive.
    #[serde(default)]
    pub min_normal_force: Option<f64>,
}

impl Support {
    /// The paper's foot `foot` as a support, its `x in [-a, b]` about the root, the ZMP kept on
    /// it (section 6.3.2), the sides open.
    pub fn paper_foot(foot: &crate::gait::feet::Foot) -> Support {
        Support {
            heel: foot.a,
            toe: foot.b,
            right: None,
            left: None,
            zmp: true,
            min_normal_force: None,
        }
    }
}

impl GaitSpec {
    /// The specification with the ZMP kept on the paper foot called `name` (`stilt`, `human`,
    /// `ski`): an error when there is no such foot, or the specification has a `[support]` of
    /// its own.
    pub fn on_paper_foot(mut self, name: &str) -> Result<GaitSpec, GaitError> {
        let foot = crate::gait::feet::PAPER_FEET
            .iter()
            .find(|f| f.name == name)
            .ok_or_else(|| invalid(format!("no paper foot `{name}` (stilt, human or ski)")))?;
        if self.support.is_some() {
            return Err(invalid(format!(
                "ZMP on the {name} foot: the specification has a [support] of its own"
            )));
        }
        self.support = Some(Support::paper_foot(foot));
        Ok(self)
    }
}

/// `sum_j c_j q_j = value` on the grid.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSum {
    /// Coefficients by joint name.
    pub joints: BTreeMap<String, f64>,
    /// The sum.
    #[serde(default)]
    pub value: f64,
}

/// When a joint bound applies.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum WhenSpec {
    /// `start`, `mid`, `end` or `grid`.
    Named(String),
    /// A time (s).
    Time(f64),
}

/// A bound on one joint.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointBound {
    /// Joint name.
    pub name: String,
    /// When.
    pub when: WhenSpec,
    /// Lower bound.
    #[serde(default)]
    pub min: Option<f64>,
    /// Upper bound.
    #[serde(default)]
    pub max: Option<f64>,
    /// Value.
    #[serde(default)]
    pub equal: Option<f64>,
}

/// A frame kept upright.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Upright {
    /// Frame name.
    pub frame: String,
    /// Largest lean of its z axis from the vertical, forward and sideways (rad).
    pub max_tilt: f64,
}

/// The cost weights `w_i` of eq 20.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weights {
    /// Eq 21 with `tau_max` from the model's effort limits.
    #[serde(default)]
    pub passivity: Option<bool>,
    /// Eq 21 with these `tau_max`, by joint name.
    #[serde(default)]
    pub tau_max: Option<BTreeMap<String, f64>>,
    /// The weights themselves, by joint name.
    #[serde(default)]
    pub values: Option<BTreeMap<String, f64>>,
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            passivity: Some(true),
            tau_max: None,
            values: None,
        }
    }
}

fn invalid(msg: impl Into<String>) -> GaitError {
    GaitError::InvalidProblem(msg.into())
}

/// The index of frame `name` of `M`; the error, for key `what`, lists the frames.
fn frame_named<M: GaitModel<N>, const N: usize>(
    name: &str,
    what: &str,
) -> Result<usize, GaitError> {
    M::frame_index(name).ok_or_else(|| {
        invalid(format!(
            "{what}: the model `{}` has no frame `{name}` (its frames: {})",
            M::NAME,
            M::FRAME_NAMES.join(", ")
        ))
    })
}

/// The index of joint `name` of `M`; the error, for key `what`, lists the joints.
fn joint_named<M: GaitModel<N>, const N: usize>(
    name: &str,
    what: &str,
) -> Result<usize, GaitError> {
    M::joint_index(name).ok_or_else(|| {
        invalid(format!(
            "{what}: the model `{}` has no joint `{name}` (its joints: {})",
            M::NAME,
            M::JOINT_NAMES.join(", ")
        ))
    })
}

impl GaitSpec {
    /// Reads a specification from TOML text.
    pub fn from_toml(text: &str) -> Result<GaitSpec, GaitError> {
        toml::from_str(text).map_err(|e| invalid(format!("gait specification: {e}")))
    }

    /// Reads a specification file.
    pub fn read(path: &std::path::Path) -> Result<GaitSpec, GaitError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| invalid(format!("cannot read {}: {e}", path.display())))?;
        GaitSpec::from_toml(&text).map_err(|e| match e {
            GaitError::InvalidProblem(m) => invalid(format!("{}: {m}", path.display())),
            e => e,
        })
    }

    /// `T = sl / (2 v)` (eq 8).
    pub fn half_period(&self) -> f64 {
        self.step_length / (2.0 * self.speed)
    }

    fn validate(&self) -> Result<(), GaitError> {
        let checks = [
            ("speed", self.speed, true),
            ("step_length", self.step_length, true),
            ("step_height", self.step_height, false),
            ("step_height_tol", self.step_height_tol, false),
            ("initial_height", self.initial_height, false),
        ];
        crate::gait::check_amounts(&checks)?;
        if let Some(s) = &self.support {
            let sides = [Some(s.heel), Some(s.toe), s.right, s.left];
            if sides.iter().flatten().any(|x| !x.is_finite() || *x < 0.0) {
                return Err(invalid(format!(
                    "support: every side must be a non-negative number, got {s:?}"
                )));
            }
        }
        Ok(())
    }

    /// The gait problem for model `M`, its frames and joints resolved by name, with the
    /// inverse-kinematics start of [`start::initial_guess`].
    pub fn problem<M: GaitModel<N>, const N: usize>(
        &self,
        model: &M,
    ) -> Result<GaitProblem<N>, GaitError> {
        let mut problem = self.problem_without_start(model)?;
        problem.initial = start::initial_guess(model, self, &problem)?;
        Ok(problem)
    }

    /// The gait problem without its start (`initial` zero), for a caller that brings its own
    /// (a warm start): the inverse kinematics of [`start::initial_guess`] is most of the cost of
    /// building a problem.
    pub fn problem_without_start<M: GaitModel<N>, const N: usize>(
        &self,
        model: &M,
    ) -> Result<GaitProblem<N>, GaitError> {
        self.validate()?;
        self.constraints(model)
    }

    /// The standing posture, every joint (0 where not named).
    pub fn posture<M: GaitModel<N>, const N: usize>(&self) -> Result<[f64; N], GaitError> {
        let mut q = [0.0; N];
        for (name, &v) in &self.posture {
            let j = joint_named::<M, N>(name, "posture")?;
            if !v.is_finite() {
                return Err(invalid(format!("posture: `{name}` = {v} is not finite")));
            }
            q[j] = v;
        }
        Ok(q)
    }

    /// The axes of the root frame: (forward, lateral, vertical).
    pub fn axes<M: GaitModel<N>, const N: usize>() -> (usize, usize, usize) {
        crate::model::ground_axes(M::GRAVITY)
    }

    /// The problem without its start (`initial` zero): the rows of [`rows`], in its order, and
    /// the mirror's.
    fn constraints<M: GaitModel<N>, const N: usize>(
        &self,
        model: &M,
    ) -> Result<GaitProblem<N>, GaitError> {
        let axes = Self::axes::<M, N>();
        let swing = frame_named::<M, N>(&self.swing_foot.frame, "swing_foot.frame")?;
        let mirror = match &self.mirror {
            Some(m) => Some((m, m.joints::<M, N>()?)),
            None => None,
        };
        let mut rows = rows::Rows::default();
        rows::swing_foot(self, swing, axes, &mut rows);
        rows::support::<M, N>(self, axes, &mut rows)?;
        rows::limits::<M, N>(self, &mut rows);
        rows::sums::<M, N>(self, &mut rows)?;
        rows::joint_bounds::<M, N>(self, &mut rows)?;
        if let Some((m, map)) = &mirror {
            rows.0.extend(m.constraints::<M, N>(map));
        }
        rows::upright::<M, N>(self, axes, &mut rows)?;
        let mut out = rows.0;
        // The swing foot's pose at `T` follows from its pose at `-T` when the mirror reflects
        // it and that pose is fixed: its position, width and flat sole, on the ground (the
        // reflection of a raised foot is sunk below it). Its rows at `T` are then left out (see
        // `mirror`).
        let end_implied = self.step_width.is_some()
            && self.swing_foot.flat
            && self.initial_height == 0.0
            && mirror
                .as_ref()
                .is_some_and(|(_, map)| map.reflects_pose(model, swing, axes.1));
        if end_implied {
            out.retain(|c| {
                let on_swing_foot = matches!(
                    c.quantity,
                    Quantity::Frame { frame, .. } | Quantity::FrameRotation { frame, .. }
                        if frame == swing
                );
                !(on_swing_foot && c.when == When::End)
            });
        }
        let weights = self.weights::<M, N>()?;
        let quadrature = match &self.quadrature {
            None => Quadrature::default(),
            Some(q) => q.parse()?,
        };
        Ok(GaitProblem {
            half_period: self.half_period(),
            degree: self.degree,
            weights,
            quadrature,
            grid: self.grid,
            constraints: out,
            initial: std::array::from_fn(|_| Vec::new()),
        })
    }

    /// The weights `w_i` of eq 20.
    fn weights<M: GaitModel<N>, const N: usize>(&self) -> Result<[f64; N], GaitError> {
        let joint = joint_named::<M, N>;
        let w = &self.weights;
        let given = [
            w.passivity == Some(true),
            w.tau_max.is_some(),
            w.values.is_some(),
        ];
        if given.iter().filter(|&&g| g).count() != 1 {
            return Err(invalid(
                "weights: give exactly one of passivity = true, tau_max or values",
            ));
        }
        if let Some(values) = &w.values {
            let mut out = [0.0; N];
            for (name, &v) in values {
                out[joint(name, "weights.values")?] = v;
            }
            return Ok(out);
        }
        let tau_max: [f64; N] = match &w.tau_max {
            Some(map) => {
                let mut t = [f64::NAN; N];
                for (name, &v) in map {
                    t[joint(name, "weights.tau_max")?] = v;
                }
                t
            }
            None => M::EFFORT_LIMITS,
        };
        for (j, t) in tau_max.iter().enumerate() {
            if !(t.is_finite() && *t > 0.0) {
                let source = if w.tau_max.is_some() {
                    "weights.tau_max"
                } else {
                    "the model's effort limit (<limit effort>)"
                };
                return Err(invalid(format!(
                    "passivity weights (eq 21) need tau_max of every joint: {source} of `{}` \
                     is {t}",
                    M::JOINT_NAMES[j]
                )));
            }
        }
        Ok(passivity_weights(tau_max))
    }
}
