#![doc = include_str!("../README.md")]

extern crate self as gaitgen;

pub use gaitgen_core::*;
pub use gaitgen_macros::gait_model;
