//! Stage 1b: model loading. Reads a model file into the raw IR ([`crate::ir::RawModel`]).
//!
//! The format is chosen by the file name: `*.urdf` (or `*.xml`) is URDF, `*.osim` an OpenSim
//! model, `*.toml` a Denavit-Hartenberg table.

pub mod cache;
pub mod dh;
pub mod osim;
pub mod urdf;

use crate::error::{Error, Result};
use crate::ir::RawModel;
use std::path::Path;

/// Reads and parses a model file.
pub fn load(path: &Path) -> Result<RawModel> {
    let text = read(path)?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if name.ends_with(".urdf") || name.ends_with(".xml") {
        urdf::parse(&text)
    } else if name.ends_with(".toml") {
        dh::parse(&text)
    } else if name.ends_with(".osim") {
        osim::parse(&text)
    } else {
        Err(Error::new(
            "unknown model format: the file name must end in `.urdf` (URDF), `.osim` (OpenSim) \
             or `.toml` (Denavit-Hartenberg table)",
        ))
    }
}

/// The model file's text.
fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path)
        .map_err(|e| Error::new(format!("cannot read the model file: {e}")))
}

/// Reads and parses a model file as [`load`] does, through the cache folder `cache`
/// ([`cache`]).
pub fn load_cached(path: &Path, cache: &Path) -> Result<RawModel> {
    cache::load(path, cache)
}
