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
