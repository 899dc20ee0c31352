//! The paper's three stance feet (section 6.3, Table IV): the support regions its ZMP
//! constraint and its DGM are taken on.

use serde::Serialize;

/// A stance foot: the support region is `x in [-a, b]` about the stance ankle (m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Foot {
    /// Name (`stilt`, `human`, `ski`).
    pub name: &'static str,
    /// Rear dimension `a` (m).
    pub a: f64,
    /// Front dimension `b` (m).
    pub b: f64,
}

/// The stilt foot of the paper, `(a, b) = (5, 5)` cm.
pub const STILT: Foot = Foot {
    name: "stilt",
    a: 0.05,
    b: 0.05,
};
/// The human foot, `(a, b) = (10, 20)` cm.
pub const HUMAN: Foot = Foot {
    name: "human",
    a: 0.10,
    b: 0.20,
};
/// The skiboard, `(a, b) = (35, 35)` cm.
pub const SKI: Foot = Foot {
    name: "ski",
    a: 0.35,
    b: 0.35,
};
/// The three feet of Table IV.
pub const PAPER_FEET: [Foot; 3] = [STILT, HUMAN, SKI];
