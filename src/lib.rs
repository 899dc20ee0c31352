//! gaitgen: a compiler for biped models.
//!
//! See the README for the generated API and the gait optimisation.

extern crate self as gaitgen;

pub use gaitgen_core::*;
pub use gaitgen_macros::gait_model;
