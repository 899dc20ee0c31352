//! The command line's error: each is one line on stderr and exit status 2.

use crate::atlas::AtlasError;
use crate::report::ReportError;
use crate::GaitError;
use std::fmt;
use std::path::{Path, PathBuf};

/// Why a command stopped.
#[derive(Debug)]
pub enum CliError {
    /// A flag, value or file name the command does not take (with clap's reason).
    Usage(String),
    /// A gait that cannot be specified or generated.
    Gait(GaitError),
    /// An atlas that cannot be swept, read or merged.
    Atlas(AtlasError),
    /// A figure that cannot be drawn or written.
    Report(ReportError),
    /// A file or folder that cannot be written or created.
    Io {
        /// What was being done: `write`, `create`.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A report that cannot be written as JSON.
    Json(serde_json::Error),
}

impl CliError {
    /// The error of `action` on `path`, for `map_err`.
    pub(crate) fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.to_path_buf();
        move |source| CliError::Io {
            action,
            path,
            source,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Usage(m) => f.write_str(m),
            CliError::Gait(e) => e.fmt(f),
            CliError::Atlas(e) => e.fmt(f),
            CliError::Report(e) => e.fmt(f),
            CliError::Io {
                action,
                path,
                source,
            } => write!(f, "cannot {action} {}: {source}", path.display()),
            CliError::Json(e) => write!(f, "cannot write the JSON report: {e}"),
        }
    }
}

impl std::error::Error for CliError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CliError::Gait(e) => Some(e),
            CliError::Atlas(e) => Some(e),
            CliError::Report(e) => Some(e),
            CliError::Io { source, .. } => Some(source),
            CliError::Json(e) => Some(e),
            CliError::Usage(_) => None,
        }
    }
}

impl From<GaitError> for CliError {
    fn from(e: GaitError) -> Self {
        CliError::Gait(e)
    }
}

impl From<AtlasError> for CliError {
    fn from(e: AtlasError) -> Self {
        CliError::Atlas(e)
    }
}

impl From<ReportError> for CliError {
    fn from(e: ReportError) -> Self {
        CliError::Report(e)
    }
}

impl From<serde_json::Error> for CliError {
    fn from(e: serde_json::Error) -> Self {
        CliError::Json(e)
    }
}
