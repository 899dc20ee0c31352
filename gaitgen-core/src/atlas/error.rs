//! The atlas layer's error: what can go wrong reading a grid, and reading or writing an atlas's
//! folder.

use std::fmt;
use std::path::{Path, PathBuf};

/// Why an atlas could not be swept, read or merged.
#[derive(Debug)]
pub enum AtlasError {
    /// A range, a shard or a cell status whose text does not parse: the text and why.
    Parse(String),
    /// A file or folder that could not be read, written or created.
    Io {
        /// What was being done: `read`, `write`, `create`, `open`.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A folder whose files are not this atlas's: another atlas, a foreign or torn file, shards
    /// that do not make one atlas.
    Contents(String),
    /// A worker thread panicked while writing.
    Poisoned,
}

impl AtlasError {
    /// The error of `action` on `path`, for `map_err`.
    pub(crate) fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.to_path_buf();
        move |source| AtlasError::Io {
            action,
            path,
            source,
        }
    }
}

impl fmt::Display for AtlasError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AtlasError::Parse(m) | AtlasError::Contents(m) => f.write_str(m),
            AtlasError::Io {
                action,
                path,
                source,
            } => write!(f, "cannot {action} {}: {source}", path.display()),
            AtlasError::Poisoned => f.write_str("a thread panicked while writing the atlas"),
        }
    }
}

impl std::error::Error for AtlasError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            AtlasError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
