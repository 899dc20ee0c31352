//! Model loading and the kinematic-tree IR: the stages of the `gait_model!` compiler that the
//! run-time model reader shares with it.
//!
//! [`load`] reads a model file (URDF through urdf-rs, Denavit-Hartenberg tables in TOML, OpenSim
//! models) into a raw model; [`ir::Tree::build`] validates it and lowers it to a tree of rigid
//! bodies. Every error is a message naming the element at fault ([`error::Error`]).

#![warn(missing_docs)]

pub mod error;
pub mod ir;
pub mod load;

use std::path::Path;

/// The default gravity of a file that gives none (a URDF's), in its root frame: REP-103's z up.
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// Loads and validates the model at `path` as the macro does without options: gravity from the
/// file (a DH table's, an OpenSim model's) or [`DEFAULT_GRAVITY`], `<mimic>` not honoured,
/// rooted at the file's root.
pub fn tree(path: &Path) -> error::Result<ir::Tree> {
    let raw = load::load(path)?;
    ir::Tree::build(&raw, raw.gravity.unwrap_or(DEFAULT_GRAVITY), false, None)
}

/// [`tree`], the model read through the cache folder `cache` ([`load::cache`]).
pub fn tree_cached(path: &Path, cache: &Path) -> error::Result<ir::Tree> {
    let raw = load::load_cached(path, cache)?;
    ir::Tree::build(&raw, raw.gravity.unwrap_or(DEFAULT_GRAVITY), false, None)
}
