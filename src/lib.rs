#![doc = include_str!("../README.md")]
#![deny(missing_docs)]

extern crate self as gaitgen;

pub use gaitgen_core::*;
pub use gaitgen_macros::gait_model;

pub mod cli;
