//! Measured gaits: recorded trials in OpenSim's formats, and their dynamics.
//!
//! - [`storage`]: OpenSim Storage files (`.mot`, `.sto`): the coordinates of an inverse-kinematics
//!   solution, the ground reactions of the force plates;
//! - [`recording`]: a trial's files as read (a Storage motion or a CSV joint log with its
//!   wrench columns; the ExternalLoads and its ground reactions), before they meet a model;
//! - [`loads`]: the ExternalLoads file saying which plate pushes on which body, and the wrench
//!   each applies at a frame;
//! - [`dynamics`]: the joint moments of a state with those loads applied, `tau = rnea - J^T f`,
//!   for a compiled model or one read at run time;
//! - [`filter`]: the coordinates smoothed (zero-phase low-pass) and differentiated;
//! - [`motion`]: a whole trial on a model, and its joint moments frame by frame;
//! - [`stance`]: stance and single support from the ground reactions;
//! - [`foot`]: the stance foot read off the model: its ankle, sole and reach;
//! - [`analysis`]: a trial's frames (moments, centre of mass, ZMP, COP, XCoM) and the measures of
//!   its single-support windows.
//!
//! A file that cannot be used is a [`TrialError`] naming the file, the line where it has one, and
//! the column or element at fault.

pub mod analysis;
pub mod dynamics;
pub mod filter;
pub mod foot;
pub mod loads;
pub mod motion;
pub mod recording;
pub mod stance;
pub mod storage;

use std::fmt;
use std::path::PathBuf;

/// A trial file that cannot be used, with where and why.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialError {
    /// The file.
    pub path: PathBuf,
    /// The line at fault, where there is one.
    pub line: Option<usize>,
    /// Why (naming the column or element).
    pub message: String,
}

impl fmt::Display for TrialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(n) => write!(f, "{}:{n}: {}", self.path.display(), self.message),
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

impl std::error::Error for TrialError {}
