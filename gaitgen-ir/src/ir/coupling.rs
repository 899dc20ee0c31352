//! A joint's position as a function of the coordinate that drives it, as the compiler holds it
//! (the generated code's is `gaitgen::coupling::Coupling`).

use serde::{Deserialize, Serialize};

/// `f` in `x = f(q)`: a URDF joint's is `q`, a `<mimic>`'s `k q + c`; an OpenSim transform
/// axis may be a polynomial or a cubic spline (a `MultiplierFunction` is folded into the
/// coefficients of the function it scales, [`Coupling::scaled`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Coupling {
    /// `multiplier * q + offset`.
    Linear {
        /// The slope.
        multiplier: f64,
        /// The value at 0.
        offset: f64,
    },
    /// Coefficients from the highest power.
    Polynomial(Vec<f64>),
    /// A cubic spline.
    Spline(Spline),
}

/// A piecewise cubic: on `[x_i, x_(i+1)]`, `a + b h + c h^2 + d h^3` with `h = x - x_i`; beyond
/// the ends, the end knot's line `a + b h` (see `gaitgen::coupling::Spline`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Spline {
    /// Increasing abscissae, at least two.
    pub knots: Vec<f64>,
    /// `[a, b, c, d]` per knot.
    pub coefficients: Vec<[f64; 4]>,
}

impl Coupling {
    /// A joint that owns its coordinate: `f(q) = q`.
    pub const IDENTITY: Coupling = Coupling::Linear {
        multiplier: 1.0,
        offset: 0.0,
    };

    /// `k f`.
    pub fn scaled(self, k: f64) -> Coupling {
        match self {
            Coupling::Linear { multiplier, offset } => Coupling::Linear {
                multiplier: k * multiplier,
                offset: k * offset,
            },
            Coupling::Polynomial(c) => Coupling::Polynomial(c.iter().map(|x| k * x).collect()),
            Coupling::Spline(s) => Coupling::Spline(Spline {
                knots: s.knots,
                coefficients: s.coefficients.iter().map(|c| c.map(|x| k * x)).collect(),
            }),
        }
    }

    /// Whether every number in it is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Coupling::Linear { multiplier, offset } => multiplier.is_finite() && offset.is_finite(),
            Coupling::Polynomial(c) => c.iter().all(|x| x.is_finite()),
            Coupling::Spline(s) => s
                .knots
                .iter()
                .chain(s.coefficients.iter().flatten())
                .all(|x| x.is_finite()),
        }
    }
}

impl Spline {
    /// The cubic spline of Forsythe, Malcolm and Moler (Computer Methods for Mathematical
    /// Computations, 1977, `spline`) through the points `(x, y)`, `x` increasing: OpenSim's
    /// `SimmSpline`. Its end conditions match the third derivatives of the cubics through the
    /// first four and the last four points (with three points, zero third derivatives; with two,
    /// it is the line).
    pub fn simm(x: Vec<f64>, y: &[f64]) -> Spline {
        Spline {
            coefficients: fmm(&x, y),
            knots: x,
        }
    }

    /// The value, slope and second derivative at every knot: equal to [`Spline::derivative`]
    /// there (each knot's piece read at its start, the last knot on the last piece), without a
    /// search.
    pub fn at_knots(&self) -> [Vec<f64>; 3] {
        let n = self.knots.len();
        let mut out = [0, 1, 2].map(|order| {
            let inner = self.coefficients[..n - 1].iter();
            let at: Vec<f64> = match order {
                0 => inner.map(|c| c[0]).collect(),
                1 => inner.map(|c| c[1]).collect(),
                _ => inner.map(|c| 2.0 * c[2]).collect(),
            };
            at
        });
        for (order, v) in out.iter_mut().enumerate() {
            v.push(self.derivative(self.knots[n - 1], order as u8));
        }
        out
    }

    /// The `order`-th derivative at `x`, as `gaitgen::coupling::Spline::derivative` computes it
    /// (the right-hand piece at a knot, the last piece at the last knot, the end lines outside).
    pub fn derivative(&self, x: f64, order: u8) -> f64 {
        let (k, n) = (&self.knots, self.knots.len());
        if x < k[0] || x > k[n - 1] {
            let i = if x < k[0] { 0 } else { n - 1 };
            let [a, b, ..] = self.coefficients[i];
            return match order {
                0 => a + b * (x - k[i]),
                1 => b,
                _ => 0.0,
            };
        }
        let i = k[..n - 1].partition_point(|&xi| xi <= x).saturating_sub(1);
        let [a, b, c, d] = self.coefficients[i];
        let h = x - k[i];
        match order {
            0 => a + h * (b + h * (c + h * d)),
            1 => b + h * (2.0 * c + 3.0 * h * d),
            2 => 2.0 * c + 6.0 * h * d,
            3 => 6.0 * d,
            _ => 0.0,
        }
    }
}

/// `[a, b, c, d]` per knot of the Forsythe-Malcolm-Moler spline through `(x, y)`; the last
/// knot's `a` and `b` are the value and slope there.
fn fmm(x: &[f64], y: &[f64]) -> Vec<[f64; 4]> {
    let n = x.len();
    if n < 3 {
        let slope = (y[1] - y[0]) / (x[1] - x[0]);
        return vec![[y[0], slope, 0.0, 0.0], [y[1], slope, 0.0, 0.0]];
    }
    let last = n - 1;
    // The tridiagonal system for sigma (a third of the second derivative): diagonal `b`,
    // off-diagonal `d` (the intervals), right-hand side `c` (differences of slopes).
    let (mut b, mut c, mut d) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    d[0] = x[1] - x[0];
    c[1] = (y[1] - y[0]) / d[0];
    for i in 1..last {
        d[i] = x[i + 1] - x[i];
        b[i] = 2.0 * (d[i - 1] + d[i]);
        c[i + 1] = (y[i + 1] - y[i]) / d[i];
        c[i] = c[i + 1] - c[i];
    }
    // End conditions: the third derivative of the cubic through the end points, from divided
    // differences (zero with three points).
    b[0] = -d[0];
    b[last] = -d[n - 2];
    c[0] = 0.0;
    c[last] = 0.0;
    if n > 3 {
        c[0] = c[2] / (x[3] - x[1]) - c[1] / (x[2] - x[0]);
        c[last] = c[n - 2] / (x[last] - x[n - 3]) - c[n - 3] / (x[n - 2] - x[n - 4]);
        c[0] = c[0] * d[0] * d[0] / (x[3] - x[0]);
        c[last] = -c[last] * d[n - 2] * d[n - 2] / (x[last] - x[n - 4]);
    }
    for i in 1..n {
        let t = d[i - 1] / b[i - 1];
        b[i] -= t * d[i - 1];
        c[i] -= t * c[i - 1];
    }
    c[last] /= b[last];
    for i in (0..last).rev() {
        c[i] = (c[i] - d[i] * c[i + 1]) / b[i];
    }
    // The polynomial coefficients.
    b[last] = (y[last] - y[n - 2]) / d[n - 2] + d[n - 2] * (c[n - 2] + 2.0 * c[last]);
    for i in 0..last {
        b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i]);
        d[i] = (c[i + 1] - c[i]) / d[i];
        c[i] *= 3.0;
    }
    c[last] *= 3.0;
    d[last] = d[n - 2];
    (0..n).map(|i| [y[i], b[i], c[i], d[i]]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_knots_derivatives_are_the_splines_there() {
        for n in [2, 3, 7] {
            let x: Vec<f64> = (0..n)
                .map(|i| 0.1 * i as f64 + 0.01 * (i * i) as f64)
                .collect();
            let y: Vec<f64> = x.iter().map(|t| (3.0 * t).sin() + t * t).collect();
            let s = Spline::simm(x.clone(), &y);
            let at = s.at_knots();
            for (order, values) in at.iter().enumerate() {
                let expected: Vec<f64> = x.iter().map(|&t| s.derivative(t, order as u8)).collect();
                assert_eq!(values, &expected, "n {n}, order {order}");
            }
            assert_eq!(at[0], y);
        }
    }
}
