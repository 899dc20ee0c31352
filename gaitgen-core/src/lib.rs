//! Run time of gaitgen, one folder per concern:
//!
//! - [`model`]: the [`GaitModel`] trait `gait_model!` implements, with what generated code calls
//!   ([`arith`], [`trig`]) and the static [`tree`] it emits beside the code;
//! - [`error`]: [`GaitError`], the gait layer's error;
//! - [`oracle`]: interpreted loop-based versions of the same algorithms (the independent check
//!   and the benchmark baseline), and the floating-base check of re-rooted trees;
//! - [`runtime`]: a model file read at run time (the compiler's loader), for the oracle;
//! - [`gait`]: [`trajectory`], [`quadrature`], the [`problem`] (eqs 18-28), its [`spec`]ification
//!   from a file for any model, and the paper's feet;
//! - [`sqp`]: the optimiser on Clarabel (the NLP, the elastic QP, the step and merit rules, the
//!   KKT certificate);
//! - [`measures`]: cost, PGM, RMS ZMP-GCOM distance, DGM and K (eqs 12-17, 29-31), planar and
//!   in the ground plane;
//! - [`atlas`]: the gait atlas, every gait of a parameter grid (continuation, resuming,
//!   shards);
//! - [`report`]: JSON and CSV output; SVG figures with the `figures` feature;
//! - [`paper`]: the paper's model, weights, gaits and Table IV's measures as presets of the
//!   above;
//! - [`trial`]: measured gaits: OpenSim's trial files, and a state's joint moments with the
//!   measured external loads applied.
//!
//! Each module uses only those listed before it (`measures` uses `gait`, `report` uses
//! `atlas`, `paper` the gait and measures layers); none imports one listed after it.
#![deny(missing_docs)]

pub mod atlas;
pub mod error;
pub mod gait;
pub mod measures;
pub mod oracle;
pub mod paper;
pub mod report;
pub mod runtime;
pub mod sqp;
pub mod trial;

/// The model layer (`gaitgen-model`): the trait, arithmetic, sines and tree of generated code.
pub use gaitgen_model as model;

pub use gait::{problem, quadrature, spec, trajectory};
pub use model::{arith, coupling, tree, trig};
#[cfg(feature = "figures")]
pub use report::plot;

pub use error::GaitError;
pub use model::{ForceDerivatives, GaitModel, RneaDerivatives, ZmpDerivatives};
pub use problem::{Bound, Constraint, GaitProblem, Quantity, When};
pub use quadrature::Quadrature;
pub use sqp::{
    solve, solve_counting, ConstraintRow, GaitNlp, GaitSolution, SqpOptions, StartReport,
};
pub use trajectory::Trajectory;
pub use tree::TreeModel;
