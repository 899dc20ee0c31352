//! 3-vectors and 3x3 matrices whose entries are graph nodes.

use super::graph::{Graph, Id};

/// A 3-vector of graph nodes.
pub type V3 = [Id; 3];
/// A 3x3 matrix of graph nodes, row-major.
pub type M3 = [[Id; 3]; 3];

impl Graph {
    /// A constant vector.
    pub fn v_const(&mut self, v: [f64; 3]) -> V3 {
        v.map(|x| self.constant(x))
    }

    /// A constant matrix.
    pub fn m_const(&mut self, m: [[f64; 3]; 3]) -> M3 {
        m.map(|row| row.map(|x| self.constant(x)))
    }

    /// `a + b`.
    pub fn v_add(&mut self, a: V3, b: V3) -> V3 {
        [0, 1, 2].map(|i| self.add(a[i], b[i]))
    }

    /// `a - b`.
    pub fn v_sub(&mut self, a: V3, b: V3) -> V3 {
        [0, 1, 2].map(|i| self.sub(a[i], b[i]))
    }

    /// `s * v`.
    pub fn v_scale(&mut self, s: Id, v: V3) -> V3 {
        v.map(|x| self.mul(s, x))
    }

    /// `a . b`.
    pub fn dot(&mut self, a: V3, b: V3) -> Id {
        let p = [0, 1, 2].map(|i| self.mul(a[i], b[i]));
        let s = self.add(p[0], p[1]);
        self.add(s, p[2])
    }

    /// `a x b`.
    pub fn cross(&mut self, a: V3, b: V3) -> V3 {
        [(1, 2), (2, 0), (0, 1)].map(|(i, j)| {
            let l = self.mul(a[i], b[j]);
            let r = self.mul(a[j], b[i]);
            self.sub(l, r)
        })
    }

    /// `m v`.
    pub fn mat_vec(&mut self, m: &M3, v: V3) -> V3 {
        [0, 1, 2].map(|i| self.dot(m[i], v))
    }

    /// `m^T v`.
    pub fn mat_t_vec(&mut self, m: &M3, v: V3) -> V3 {
        [0, 1, 2].map(|j| self.dot([m[0][j], m[1][j], m[2][j]], v))
    }

    /// `a b`.
    pub fn mat_mul(&mut self, a: &M3, b: &M3) -> M3 {
        [0, 1, 2].map(|i| [0, 1, 2].map(|j| self.dot(a[i], [b[0][j], b[1][j], b[2][j]])))
    }
}
