//! Run time of gaitgen.
//!
//! - [`GaitModel`], the trait `gait_model!` implements, and [`tree`], the static model
//!   description it emits beside the code;
//! - [`oracle`], interpreted loop-based versions of the same algorithms (the independent check);

pub mod model;
pub mod oracle;
pub mod tree;

pub use model::{GaitModel, RneaDerivatives, ZmpDerivatives};
pub use tree::TreeModel;
pub mod problem;
mod qp;
pub mod quadrature;
mod rng;
pub mod sqp;
pub mod trajectory;

pub use problem::{Bound, Constraint, GaitProblem, Quantity, When};
pub use quadrature::Quadrature;
pub use sqp::{solve, GaitError, GaitNlp, GaitSolution, SqpOptions, StartReport};
pub use trajectory::Trajectory;
pub mod measures;
pub mod paper;
pub mod plot;
pub mod report;
