//! Run time of gaitgen.
//!
//! - [`GaitModel`], the trait `gait_model!` implements, and [`tree`], the static model
//!   description it emits beside the code;
//! - [`oracle`], interpreted loop-based versions of the same algorithms (the independent check
//!   and the benchmark baseline);
//! - [`trajectory`] and [`quadrature`]: polynomial joint trajectories (eq 19) and the rules that
//!   integrate over `[-T, T]`;
//! - [`problem`] and [`sqp`]: the gait optimisation (eqs 18-28) and its SQP on Clarabel;
//! - [`measures`]: cost, PGM, RMS ZMP-GCOM distance, DGM and K (eqs 12-17, 29-31);
//! - [`paper`]: the paper's model, weights and gaits as presets;
//! - [`report`] and [`plot`]: JSON, CSV and SVG output.
#![deny(missing_docs)]

pub mod arith;
pub mod measures;
pub mod model;
pub mod oracle;
pub mod paper;
pub mod plot;
pub mod problem;
pub mod quadrature;
pub mod report;
mod rng;
pub mod spec;
pub mod sqp;
pub mod trajectory;
pub mod tree;
pub mod trig;

pub use model::{GaitModel, RneaDerivatives, ZmpDerivatives};
pub use problem::{Bound, Constraint, GaitProblem, Quantity, When};
pub use quadrature::Quadrature;
pub use sqp::{solve, ConstraintRow, GaitError, GaitNlp, GaitSolution, SqpOptions, StartReport};
pub use trajectory::Trajectory;
pub use tree::TreeModel;
