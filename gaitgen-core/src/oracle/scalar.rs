//! The number types the interpreted algorithms run on: `f64`, and [`Dual`] for one directional
//! derivative by forward-mode automatic differentiation.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real number the oracle can compute with.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A constant.
    fn from_f64(x: f64) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// The value, without any derivative.
    fn value(self) -> f64;
    /// `f(self)` for a function of value `value` and slope `slope` at `self.value()`.
    fn chain(self, value: f64, slope: f64) -> Self;
}

impl Scalar for f64 {
    fn from_f64(x: f64) -> Self {
        x
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn value(self) -> f64 {
        self
    }
    fn chain(self, value: f64, _slope: f64) -> Self {
        value
    }
}

/// A dual number `v + d eps` with `eps^2 = 0`: carries one directional derivative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual {
    /// Value.
    pub v: f64,
    /// Derivative along the seeded direction.
    pub d: f64,
}

impl Dual {
    /// A value with derivative `d`.
    pub fn new(v: f64, d: f64) -> Self {
        Dual { v, d }
    }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        Dual::new(self.v + o.v, self.d + o.d)
    }
}

impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        Dual::new(self.v - o.v, self.d - o.d)
    }
}

impl Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        Dual::new(self.v * o.v, self.d * o.v + self.v * o.d)
    }
}

impl Div for Dual {
    type Output = Dual;
    fn div(self, o: Dual) -> Dual {
        let q = self.v / o.v;
        Dual::new(q, (self.d - q * o.d) / o.v)
    }
}

impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        Dual::new(-self.v, -self.d)
    }
}

impl Scalar for Dual {
    fn from_f64(x: f64) -> Self {
        Dual::new(x, 0.0)
    }
    fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        Dual::new(s, c * self.d)
    }
    fn cos(self) -> Self {
        let (s, c) = self.v.sin_cos();
        Dual::new(c, -s * self.d)
    }
    fn value(self) -> f64 {
        self.v
    }
    fn chain(self, value: f64, slope: f64) -> Self {
        Dual::new(value, slope * self.d)
    }
}

/// The `order`-th derivative of the coupling `c` at `x` (the joint's position for order 0, its
/// rate per unit coordinate rate for order 1), carried through `S`'s derivative.
pub fn coupled<S: Scalar>(c: &crate::coupling::Coupling, x: S, order: usize) -> S {
    let v = x.value();
    x.chain(c.derivative(v, order), c.derivative(v, order + 1))
}

/// 3-vector.
pub type V3<S> = [S; 3];
/// 3x3 matrix, row-major.
pub type M3<S> = [[S; 3]; 3];

/// Lifts a constant vector.
pub fn v_const<S: Scalar>(v: [f64; 3]) -> V3<S> {
    v.map(S::from_f64)
}

/// Lifts a constant matrix.
pub fn m_const<S: Scalar>(m: [[f64; 3]; 3]) -> M3<S> {
    m.map(|r| r.map(S::from_f64))
}

/// `a + b`.
pub fn add<S: Scalar>(a: V3<S>, b: V3<S>) -> V3<S> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a - b`.
pub fn sub<S: Scalar>(a: V3<S>, b: V3<S>) -> V3<S> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `s a`.
pub fn scale<S: Scalar>(s: S, a: V3<S>) -> V3<S> {
    [s * a[0], s * a[1], s * a[2]]
}

/// `a . b`.
pub fn dot<S: Scalar>(a: V3<S>, b: V3<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a x b`.
pub fn cross<S: Scalar>(a: V3<S>, b: V3<S>) -> V3<S> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `m v`.
pub fn mat_vec<S: Scalar>(m: &M3<S>, v: V3<S>) -> V3<S> {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

/// `m^T v`.
pub fn mat_t_vec<S: Scalar>(m: &M3<S>, v: V3<S>) -> V3<S> {
    let col = |j: usize| [m[0][j], m[1][j], m[2][j]];
    [dot(col(0), v), dot(col(1), v), dot(col(2), v)]
}

/// `a b`.
pub fn mat_mul<S: Scalar>(a: &M3<S>, b: &M3<S>) -> M3<S> {
    let col = |j: usize| [b[0][j], b[1][j], b[2][j]];
    std::array::from_fn(|i| std::array::from_fn(|j| dot(a[i], col(j))))
}
