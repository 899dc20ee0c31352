//! Spatial (6D) vectors and inertias whose entries are graph nodes, in one fixed frame (the root
//! frame, about its origin), as in Featherstone's spatial algebra.
//!
//! A motion is `(w, v)`: angular velocity and the velocity of the body point at the origin. A
//! force is `(n, f)`: moment about the origin and force. A rigid body's inertia about the origin
//! is `(m, h, J)`: mass, first moment `h = m c` and rotational inertia `J` about the origin; it
//! maps a motion to the momentum `(J w + h x v, m v + w x h)`, linearly in `(m, h, J)`.

use super::graph::{Graph, Id, ZERO};
use super::vec3::{M3, V3};

/// A spatial motion vector: angular part, linear part at the origin.
#[derive(Clone, Copy, Debug)]
pub struct Motion {
    /// Angular part.
    pub w: V3,
    /// Linear part: the velocity (or acceleration) of the body point at the origin.
    pub v: V3,
}

/// A spatial force vector: moment about the origin, force.
#[derive(Clone, Copy, Debug)]
pub struct Force {
    /// Moment about the origin.
    pub n: V3,
    /// Force.
    pub f: V3,
}

/// A spatial inertia about the origin (or its rate of change: any `(m, h, J)` with `J`
/// symmetric).
#[derive(Clone, Copy, Debug)]
pub struct Inertia {
    /// Mass.
    pub m: Id,
    /// First moment, mass times the centre of mass.
    pub h: V3,
    /// Rotational inertia about the origin, symmetric (both triangles hold the same nodes).
    pub j: M3,
}

impl Motion {
    /// The zero motion.
    pub const ZERO: Motion = Motion {
        w: [ZERO; 3],
        v: [ZERO; 3],
    };
}

impl Force {
    /// The zero force.
    pub const ZERO: Force = Force {
        n: [ZERO; 3],
        f: [ZERO; 3],
    };
}

impl Graph {
    /// `a + b`.
    pub fn m_add(&mut self, a: Motion, b: Motion) -> Motion {
        Motion {
            w: self.v_add(a.w, b.w),
            v: self.v_add(a.v, b.v),
        }
    }

    /// `s a`.
    pub fn m_scale(&mut self, s: Id, a: Motion) -> Motion {
        Motion {
            w: self.v_scale(s, a.w),
            v: self.v_scale(s, a.v),
        }
    }

    /// `a + b`.
    pub fn f_add(&mut self, a: Force, b: Force) -> Force {
        Force {
            n: self.v_add(a.n, b.n),
            f: self.v_add(a.f, b.f),
        }
    }

    /// `a - b`.
    pub fn f_sub(&mut self, a: Force, b: Force) -> Force {
        Force {
            n: self.v_sub(a.n, b.n),
            f: self.v_sub(a.f, b.f),
        }
    }

    /// `s a`.
    pub fn f_scale(&mut self, s: Id, a: Force) -> Force {
        Force {
            n: self.v_scale(s, a.n),
            f: self.v_scale(s, a.f),
        }
    }

    /// The motion cross product `a x b = (a.w x b.w, a.w x b.v + a.v x b.w)`: the rate of
    /// change of `b`, fixed in a body moving with `a`.
    pub fn m_cross(&mut self, a: Motion, b: Motion) -> Motion {
        let w = self.cross(a.w, b.w);
        let wv = self.cross(a.w, b.v);
        let vw = self.cross(a.v, b.w);
        Motion {
            w,
            v: self.v_add(wv, vw),
        }
    }

    /// The force cross product `a x* f = (a.w x f.n + a.v x f.f, a.w x f.f)`.
    pub fn f_cross(&mut self, a: Motion, f: Force) -> Force {
        let wn = self.cross(a.w, f.n);
        let vf = self.cross(a.v, f.f);
        Force {
            n: self.v_add(wn, vf),
            f: self.cross(a.w, f.f),
        }
    }

    /// The pairing `a . f = a.w . f.n + a.v . f.f` (power).
    pub fn pair(&mut self, a: Motion, f: Force) -> Id {
        let w = self.dot(a.w, f.n);
        let v = self.dot(a.v, f.f);
        self.add(w, v)
    }

    /// `I a`: the momentum `(J w + h x v, m v + w x h)`.
    pub fn inertia_mul(&mut self, i: &Inertia, a: Motion) -> Force {
        let jw = self.mat_vec(&i.j, a.w);
        let hv = self.cross(i.h, a.v);
        let mv = self.v_scale(i.m, a.v);
        let wh = self.cross(a.w, i.h);
        Force {
            n: self.v_add(jw, hv),
            f: self.v_add(mv, wh),
        }
    }

    /// `a + b`, parameter by parameter (one triangle of `J` added, mirrored).
    #[allow(clippy::needless_range_loop)] // row and column indices of the triangle
    pub fn inertia_add(&mut self, a: &Inertia, b: &Inertia) -> Inertia {
        let mut j = [[ZERO; 3]; 3];
        for r in 0..3 {
            for c in r..3 {
                j[r][c] = self.add(a.j[r][c], b.j[r][c]);
                j[c][r] = j[r][c];
            }
        }
        Inertia {
            m: self.add(a.m, b.m),
            h: self.v_add(a.h, b.h),
            j,
        }
    }
}
