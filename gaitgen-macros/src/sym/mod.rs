//! Stage 3: the symbolic expression graph, its differentiation, and 3-vector and spatial (6D)
//! algebra on it.

pub mod diff;
pub mod graph;
pub mod lanes;
pub mod spatial;
pub mod vec3;

pub use graph::{Graph, Id, Node, Var, ZERO};
pub use lanes::{LId, LNode, LaneGraph};
pub use vec3::{M3, V3};
