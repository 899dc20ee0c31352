//! Run time of gaitgen, one folder per concern:
//!
//! - [`model`]: the [`GaitModel`] trait `gait_model!` implements, with what generated code calls
//!   ([`arith`], [`trig`]) and the static [`tree`] it emits beside the code;
//! - [`oracle`]: interpreted loop-based versions of the same algorithms (the independent check
//!   and the benchmark baseline), and the floating-base check of re-rooted trees;
//! - [`gait`]: [`trajectory`], [`quadrature`], the [`problem`] (eqs 18-28), its [`spec`]ification
//!   from a file for any model, and the [`paper`]'s presets;
//! - [`sqp`]: the optimiser on Clarabel (the NLP, the elastic QP, the step and merit rules, the
//!   KKT certificate);
//! - [`measures`]: cost, PGM, RMS ZMP-GCOM distance, DGM and K (eqs 12-17, 29-31), planar and
//!   in the ground plane;
//! - [`atlas`]: the gait atlas, every gait of a parameter grid (continuation, resuming,
//!   shards);
//! - [`report`]: JSON and CSV output; SVG figures with the `figures` feature.
#![deny(missing_docs)]

pub mod atlas;
pub mod gait;
pub mod measures;
pub mod oracle;
pub mod report;
pub mod sqp;

/// The model layer (`gaitgen-model`): the trait, arithmetic, sines and tree of generated code.
pub use gaitgen_model as model;

pub use gait::{paper, problem, quadrature, spec, trajectory};
pub use model::{arith, tree, trig};
#[cfg(feature = "figures")]
pub use report::plot;

pub use model::{ForceDerivatives, GaitModel, RneaDerivatives, ZmpDerivatives};
pub use problem::{Bound, Constraint, GaitProblem, Quantity, When};
pub use quadrature::Quadrature;
pub use sqp::{
    solve, solve_counting, ConstraintRow, GaitError, GaitNlp, GaitSolution, SqpOptions, StartReport,
};
pub use trajectory::Trajectory;
pub use tree::TreeModel;
