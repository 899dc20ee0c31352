#![doc = include_str!("../README.md")]
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

extern crate self as gaitgen;

pub use gaitgen_macros::gait_model;
pub use gaitgen_model::*;

#[cfg(feature = "optimize")]
pub use gaitgen_core::*;

#[cfg(feature = "cli")]
pub mod cli;
