//! Compile errors of the model compiler.
//!
//! Every stage reports a plain message naming the element at fault; the macro attaches it to the
//! span of its path argument together with the file name.

use std::fmt;

/// A model that cannot be compiled, with the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct Error(pub String);

impl Error {
    /// An error with the given message.
    pub fn new(msg: impl Into<String>) -> Self {
        Error(msg.into())
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// Result of a compiler stage.
pub type Result<T> = std::result::Result<T, Error>;

/// Returns an error unless `cond` holds.
#[doc(hidden)]
#[macro_export]
macro_rules! ensure {
    ($cond:expr, $($fmt:tt)+) => {
        if $cond {
        } else {
            return Err($crate::error::Error::new(format!($($fmt)+)));
        }
    };
}
pub use crate::ensure;
