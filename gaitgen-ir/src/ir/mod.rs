//! Stage 2: the kinematic-tree IR and its validation.
//!
//! Loaders (URDF, DH) produce a [`RawModel`]: links and joints as written in the file, with
//! names still unresolved. [`Tree::build`] checks it (names, parents, roots, cycles, numbers,
//! inertias) and lowers it to a [`Tree`] of rigid bodies: each movable joint starts a body, fixed
//! joints merge their child link into the parent body (inertias combined) and keep its frame as a
//! named frame. Bodies are numbered depth-first from the root link (the file's, or the one the
//! macro's `root` option names: then the joints towards the file's root are reversed, see
//! `lowering`), each link's joints in file order; body `i` (for `i >= 1`) is moved by joint
//! `i - 1`, which is generalised coordinate `q[i - 1]` (mimic joints aside).

mod coupling;
mod geometry;
mod lowering;
mod raw;
mod tree;

pub use coupling::{Coupling, Spline};
pub use geometry::{Inertia, Pose};
pub use raw::*;
pub use tree::*;
