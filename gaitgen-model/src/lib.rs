//! What generated code is: the [`GaitModel`] trait `gait_model!` implements, with what the
//! generated code calls and carries: [`arith`] (its two arithmetics, portable and fused),
//! [`trig`] (sines and cosines), [`coupling`] (joints that follow a function of their
//! coordinate: mimics, OpenSim's splines) and [`tree`] (the static model description for the
//! oracle).
//!
//! `#![no_std]` and without allocation, so that a compiled model runs on firmware. The default
//! feature `std` adds the run-time choice of the fused (AVX2 and FMA) code on x86-64; without
//! it, the fused code runs only where the target itself has AVX2 and FMA
//! (`-C target-feature=+avx2,+fma`), and the portable code everywhere else.
#![no_std]
#![deny(missing_docs)]

#[cfg(any(feature = "std", test))]
extern crate std;

pub mod arith;
pub mod coupling;
mod float;
pub mod tree;
pub mod trig;

pub use crate::tree::TreeModel;

/// Joint torques with their exact Jacobians. Element `[i][j]` is `d tau_i / d x_j`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RneaDerivatives<const N: usize> {
    /// Joint torques (N m) or forces (N).
    pub tau: [f64; N],
    /// `d tau / d q`.
    pub dtau_dq: [[f64; N]; N],
    /// `d tau / d qd`.
    pub dtau_dqd: [[f64; N]; N],
    /// `d tau / d qdd`, the joint-space mass matrix.
    pub dtau_dqdd: [[f64; N]; N],
}

/// The zero-moment point with its exact Jacobians. Element `[k][j]` is `d zmp_k / d x_j`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZmpDerivatives<const N: usize> {
    /// ZMP on the ground plane, root frame (m).
    pub zmp: [f64; 3],
    /// `d zmp / d q`.
    pub dzmp_dq: [[f64; N]; 3],
    /// `d zmp / d qd`.
    pub dzmp_dqd: [[f64; N]; 3],
    /// `d zmp / d qdd`.
    pub dzmp_dqdd: [[f64; N]; 3],
}

/// The support force with its Jacobians, as returned by
/// [`GaitModel::support_force_derivatives`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceDerivatives<const N: usize> {
    /// The force the stance foot transmits to the moving bodies, root frame (N).
    pub force: [f64; 3],
    /// `d force / d q`.
    pub dforce_dq: [[f64; N]; 3],
    /// `d force / d qd`.
    pub dforce_dqd: [[f64; N]; 3],
    /// `d force / d qdd`.
    pub dforce_dqdd: [[f64; N]; 3],
}

/// The gradient `d R[row][col] / d q` of an entry of a frame's rotation `R` (root axes), from the
/// frame's angular Jacobian `w`: `d R / d q_j = [omega_j]x R`, `omega_j` the column `j` of `w`.
pub fn rotation_entry_gradient<const N: usize>(
    rot: &[[f64; 3]; 3],
    w: &[[f64; N]; 3],
    row: usize,
    col: usize,
) -> [f64; N] {
    let (a, b) = ((row + 1) % 3, (row + 2) % 3);
    core::array::from_fn(|j| w[a][j] * rot[b][col] - w[b][j] * rot[a][col])
}

/// The vertical axis of a root frame: the coordinate gravity is along (2 for REP-103's z up).
pub fn vertical_axis(gravity: [f64; 3]) -> usize {
    (0..3)
        .max_by(|&a, &b| gravity[a].abs().total_cmp(&gravity[b].abs()))
        .unwrap_or(2)
}

/// The axes of a root frame under `gravity`: (forward, lateral, vertical). Forward is x
/// (REP-103), vertical the axis gravity is along, lateral the remaining one.
pub fn ground_axes(gravity: [f64; 3]) -> (usize, usize, usize) {
    let up = vertical_axis(gravity);
    let lateral = (0..3).find(|&a| a != 0 && a != up).unwrap_or(1);
    (0, lateral, up)
}

/// A fixed-base kinematic tree with `N` movable joints, compiled by `gait_model!`.
///
/// All quantities are SI, expressed in the root frame (the stance foot, fixed to the ground).
/// Joint order is the generalised-coordinate order of [`GaitModel::JOINT_NAMES`].
pub trait GaitModel<const N: usize> {
    /// Robot name from the model file.
    const NAME: &'static str;
    /// Joint names in generalised-coordinate order (depth-first from the root link).
    const JOINT_NAMES: [&'static str; N];
    /// Names of the frames, one per link (fixed-joint children included), by frame index.
    const FRAME_NAMES: &'static [&'static str];
    /// Mass of the moving bodies (kg); the root link is the support and is excluded.
    const TOTAL_MASS: f64;
    /// Gravity in the root frame (m/s^2).
    const GRAVITY: [f64; 3];
    /// The static tree description (for the interpreted oracle).
    const TREE: TreeModel;
    /// `[lower, upper]` position of each coordinate (rad or m), from the URDF's `<limit>` (or a
    /// DH table's `lower` and `upper` columns) of the joint that owns the coordinate; infinite where the
    /// model gives none, and for continuous joints.
    const POSITION_LIMITS: [[f64; 2]; N];
    /// Largest torque (N m) or force (N) magnitude of each coordinate, the URDF's
    /// `<limit effort>`; infinite where the model gives none.
    const EFFORT_LIMITS: [f64; N];
    /// Largest speed (rad/s or m/s) of each coordinate, the URDF's `<limit velocity>`; infinite
    /// where the model gives none.
    const VELOCITY_LIMITS: [f64; N];
    /// Each coordinate's default position (rad or m): an OpenSim coordinate's
    /// `<default_value>`; zero for URDF and DH models (emitted only where some is not zero).
    const DEFAULT_POSITIONS: [f64; N] = [0.0; N];

    /// Inverse dynamics: joint torques from positions, velocities and accelerations.
    fn rnea(&self, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]) -> [f64; N];
    /// Torques with their exact Jacobians w.r.t. `q`, `qd` and `qdd`.
    fn rnea_derivatives(&self, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]) -> RneaDerivatives<N>;
    /// Joint-space mass matrix, symmetric positive (semi)definite.
    fn mass_matrix(&self, q: &[f64; N]) -> [[f64; N]; N];
    /// Position of frame `frame` (an index into [`GaitModel::FRAME_NAMES`]).
    ///
    /// # Panics
    /// If `frame` is out of range.
    fn frame_position(&self, frame: usize, q: &[f64; N]) -> [f64; 3];
    /// Jacobian `d position / d q` of frame `frame`, `[axis][joint]`.
    ///
    /// # Panics
    /// If `frame` is out of range.
    fn frame_jacobian(&self, frame: usize, q: &[f64; N]) -> [[f64; N]; 3];
    /// Rotation `root_R_frame` of frame `frame`: its columns are the frame's axes in root axes.
    ///
    /// # Panics
    /// If `frame` is out of range.
    fn frame_rotation(&self, frame: usize, q: &[f64; N]) -> [[f64; 3]; 3];
    /// Angular Jacobian of frame `frame`: its angular velocity is `omega = J qd`, root axes,
    /// `[axis][joint]`.
    ///
    /// # Panics
    /// If `frame` is out of range.
    fn frame_angular_jacobian(&self, frame: usize, q: &[f64; N]) -> [[f64; N]; 3];
    /// Centre of mass of the moving bodies.
    fn com(&self, q: &[f64; N]) -> [f64; 3];
    /// Ground projection of the centre of mass (GCOM, eq 11).
    fn gcom(&self, q: &[f64; N]) -> [f64; 3];
    /// Zero-moment point on the ground plane through the root origin, normal to gravity.
    fn zmp(&self, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]) -> [f64; 3];
    /// ZMP with its exact Jacobians.
    fn zmp_derivatives(&self, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]) -> ZmpDerivatives<N>;
    /// The support force: what the stance foot transmits to the moving bodies (N, root
    /// frame), the rate of change of their momentum less gravity, `f = m (a_com - g)`. Its part
    /// along the upward normal is the normal force the ZMP divides by; a foot on the ground can
    /// only push, so a gait needs it positive.
    fn support_force(&self, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]) -> [f64; 3];
    /// The support force with its exact Jacobians.
    fn support_force_derivatives(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
    ) -> ForceDerivatives<N>;

    /// Weight of the moving bodies (N), `TOTAL_MASS |GRAVITY|`: the normal force a foot
    /// carries at rest.
    fn weight() -> f64 {
        Self::TOTAL_MASS * float::sqrt(Self::GRAVITY.iter().map(|g| g * g).sum::<f64>())
    }

    /// Index of the frame called `name`.
    fn frame_index(name: &str) -> Option<usize> {
        Self::FRAME_NAMES.iter().position(|&f| f == name)
    }

    /// Index of the joint called `name`.
    fn joint_index(name: &str) -> Option<usize> {
        Self::JOINT_NAMES.iter().position(|&j| j == name)
    }
}
