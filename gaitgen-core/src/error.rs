//! The errors of the gait layer: a problem that is invalid, a gait that cannot be generated, a
//! solver that fails. Every function of `gait`, `sqp` and the presets returns them.

use std::fmt;

/// Why a gait could not be generated.
#[derive(Clone, Debug, PartialEq)]
pub enum GaitError {
    /// The problem's data are invalid (a negative duration, a NaN, an unknown frame...).
    InvalidProblem(String),
    /// No start reached a point satisfying the constraints: the worst-violated one, by how much.
    Infeasible {
        /// Name of the constraint (with its time for grid constraints).
        constraint: String,
        /// Its violation at the best point found (m or rad).
        violation: f64,
    },
    /// The QP solver failed in a way the SQP cannot recover from.
    Solver(String),
}

impl fmt::Display for GaitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GaitError::InvalidProblem(m) => write!(f, "invalid gait problem: {m}"),
            GaitError::Infeasible {
                constraint,
                violation,
            } if *violation < 1e-6 => write!(
                // Barely above the tolerance: the run stopped short of feasibility, which does
                // not show the gait impossible.
                f,
                "no feasible gait found: the SQP stopped with constraint `{constraint}` \
                 violated by {violation:.1e}, above the feasibility tolerance (try more starts \
                 or iterations)"
            ),
            GaitError::Infeasible {
                constraint,
                violation,
            } => write!(
                f,
                "no feasible gait: constraint `{constraint}` is violated by {violation:.6}"
            ),
            GaitError::Solver(m) => write!(f, "QP solver failure: {m}"),
        }
    }
}

impl std::error::Error for GaitError {}
