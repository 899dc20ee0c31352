//! The report layer's error: a figure that cannot be drawn or written.

use crate::atlas::AtlasError;
use std::fmt;
use std::path::PathBuf;

/// Why a figure or report could not be made.
#[derive(Debug)]
pub enum ReportError {
    /// The plotting backend failed (its message).
    Plot(String),
    /// The atlas has no column of that name.
    NoColumn(String),
    /// A file could not be written.
    Write {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The atlas the figure is drawn from is not readable.
    Atlas(AtlasError),
}

impl fmt::Display for ReportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReportError::Plot(m) => write!(f, "cannot draw the figure: {m}"),
            ReportError::NoColumn(c) => write!(f, "the atlas has no column `{c}`"),
            ReportError::Write { path, source } => {
                write!(f, "cannot write {}: {source}", path.display())
            }
            ReportError::Atlas(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for ReportError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReportError::Write { source, .. } => Some(source),
            ReportError::Atlas(e) => Some(e),
            _ => None,
        }
    }
}

impl From<AtlasError> for ReportError {
    fn from(e: AtlasError) -> Self {
        ReportError::Atlas(e)
    }
}
