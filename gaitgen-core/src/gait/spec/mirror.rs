//! The mirror of a periodic walk: each step is the last one with the legs swapped.
//!
//! The step ends in the mirror image of its start, `q_j(T) = s_j q_m(j)(-T)`, where `m` swaps
//! the paired joints and `s_j = -1` for the negated ones: rows that are linear in the
//! coefficients (the SQP eliminates them exactly).
//!
//! On a model that is its own mirror image (legs that are reflections of each other in the
//! sagittal plane, as the bundled human's), the mirror also carries the swing foot's pose: at
//! `T` it is the reflection of the stance foot's pose seen from the swing foot at `-T`,
//! `X(T) = S X(-T)^-1 S`, with `S` the reflection of the lateral axis. With the start's pose
//! fixed (position, width and a flat sole) the end's pose is then implied, and its rows are
//! left out of the problem: as functions of the coefficients they are exact functions of the
//! start's rows, so their linearisations are dependent on the start's, with values that agree
//! only to second order in the violation. The elastic QPs on both could then never meet all of
//! them exactly, and their active sets never repeated (docs/gait-spec.md, section 6). Whether
//! the model is symmetric is checked numerically, on the compiled kinematics.

use super::{invalid, joint_named};
use crate::error::GaitError;
use crate::model::GaitModel;
use crate::problem::{Bound, Constraint, Quantity, When};
use serde::Deserialize;
use std::collections::BTreeMap;

/// A periodic walk's symmetry: each step is the last one with the legs swapped, so the step
/// ends in the mirror image of its start, `q_j(T) = s_j q_m(j)(-T)` for every joint `j` (and the
/// same for the velocities), where `m` swaps the paired joints and `s_j = -1` for the negated
/// ones. Without it a model with a stance knee may sink through the step: nothing else keeps
/// its centre of mass from falling, and a fall takes less torque than a step.
///
/// When the mirror is the model's own symmetry (checked on its kinematics) and the start's pose
/// is fixed (`step_width`, a `flat` swing foot, `initial_height = 0`), the swing foot's pose at
/// `T` follows from its pose at `-T`, and the problem leaves its rows at `T` out: the same set
/// of gaits, without rows whose linearisations contradict the start's to second order.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mirror {
    /// The joints the mirror swaps, each pair named once, either way round.
    pub pairs: BTreeMap<String, String>,
    /// The joints whose sign the mirror reverses: those turning about a forward or vertical
    /// axis that both sides share (a lumbar joint's bending and rotation), and a pair's joints
    /// when the two sides' axes are not mirror images.
    #[serde(default)]
    pub negate: Vec<String>,
    /// Mirror the joint velocities too (default true): a smooth periodic walk.
    #[serde(default = "super::yes")]
    pub velocities: bool,
}

/// The mirror as a map of joint positions: `q_j -> sign[j] q_image[j]`.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct JointMirror<const N: usize> {
    image: [usize; N],
    sign: [f64; N],
}

/// Largest difference (m, or rotation entries) between a pose and its reflection's prediction
/// that still counts as a symmetric model: round-off of the kinematics, far below any
/// asymmetry of a real model (a segment 1 mm longer on one side differs by 1e-3).
const SYMMETRIC: f64 = 1e-9;

impl Mirror {
    /// The joint map, with the pairs and negations resolved on `M`.
    pub(super) fn joints<M: GaitModel<N>, const N: usize>(
        &self,
    ) -> Result<JointMirror<N>, GaitError> {
        let joint = joint_named::<M, N>;
        let mut image: [usize; N] = std::array::from_fn(|j| j);
        for (a, b) in &self.pairs {
            let (ja, jb) = (joint(a, "mirror.pairs")?, joint(b, "mirror.pairs")?);
            if ja == jb || image[ja] != ja || image[jb] != jb {
                return Err(invalid(format!(
                    "mirror.pairs: `{a} = \"{b}\"` pairs a joint with itself or with a second \
                     partner"
                )));
            }
            image[ja] = jb;
            image[jb] = ja;
        }
        let mut sign = [1.0; N];
        for n in &self.negate {
            sign[joint(n, "mirror.negate")?] = -1.0;
        }
        Ok(JointMirror { image, sign })
    }

    /// The periodicity rows: every joint's position (and velocity) at `T` against its image's
    /// at `-T`.
    pub(super) fn constraints<M: GaitModel<N>, const N: usize>(
        &self,
        map: &JointMirror<N>,
    ) -> Vec<Constraint> {
        let orders: &[usize] = if self.velocities { &[0, 1] } else { &[0] };
        let mut out = Vec::new();
        for &derivative in orders {
            let d = ["", "d/dt "][derivative];
            for j in 0..N {
                let s = if map.sign[j] < 0.0 { "-" } else { "" };
                out.push(Constraint {
                    name: format!(
                        "mirror: {d}{}(T) = {s}{d}{}(-T)",
                        M::JOINT_NAMES[j],
                        M::JOINT_NAMES[map.image[j]]
                    ),
                    quantity: Quantity::Mirror {
                        joint: j,
                        image: map.image[j],
                        sign: map.sign[j],
                        derivative,
                    },
                    when: When::End,
                    bound: Bound::Eq(0.0),
                });
            }
        }
        out
    }
}

impl<const N: usize> JointMirror<N> {
    /// The mirror image of a configuration.
    fn apply(&self, q: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|j| self.sign[j] * q[self.image[j]])
    }

    /// Whether the mirror reflects `frame`'s pose in the root frame: `X(mirror(q)) = S X(q)^-1 S`
    /// (`S` the reflection of axis `lateral`), checked at a few configurations with every joint
    /// away from zero and from the others. It holds for all `q` on a model whose root and
    /// `frame` are mirror images and whose legs are, and fails at almost any `q` otherwise.
    pub(super) fn reflects_pose<M: GaitModel<N>>(
        &self,
        model: &M,
        frame: usize,
        lateral: usize,
    ) -> bool {
        let s = |i: usize| if i == lateral { -1.0 } else { 1.0 };
        (1..=4).all(|k| {
            let q: [f64; N] =
                std::array::from_fn(|j| 0.6 * (1.7 * j as f64 + 0.9 * k as f64).sin());
            let (p, r) = (
                model.frame_position(frame, &q),
                model.frame_rotation(frame, &q),
            );
            let qm = self.apply(&q);
            let (pm, rm) = (
                model.frame_position(frame, &qm),
                model.frame_rotation(frame, &qm),
            );
            (0..3).all(|i| {
                // The inverse's translation `-R' p`, and its rotation `R'`, reflected.
                let back: f64 = -(0..3).map(|m| r[m][i] * p[m]).sum::<f64>();
                let position = (s(i) * back - pm[i]).abs() <= SYMMETRIC * (1.0 + back.abs());
                position && (0..3).all(|c| (s(i) * r[c][i] * s(c) - rm[i][c]).abs() <= SYMMETRIC)
            })
        })
    }
}
