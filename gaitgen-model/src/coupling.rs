//! How a joint follows the coordinate that drives it: its position is `f(q)` for a function
//! `f` of one coordinate. A URDF joint is `f(q) = q`, a `<mimic>` joint `f(q) = k q + c`; an
//! OpenSim `TransformAxis` may be a polynomial or a cubic spline (the knee's translations follow
//! splines of the knee angle in the standard gait models; a `MultiplierFunction` is folded into
//! the coefficients).
//!
//! The generated code evaluates splines with [`Spline::derivative`]; the interpreted oracle uses
//! [`Coupling::derivative`] for every kind.

/// A joint's position as a function of its coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Coupling {
    /// `multiplier * q + offset`.
    Linear {
        /// The slope (1 for a joint that owns its coordinate).
        multiplier: f64,
        /// The value at `q = 0`.
        offset: f64,
    },
    /// `c[0] q^n + c[1] q^(n-1) + ... + c[n]`: coefficients from the highest power, as OpenSim's
    /// `PolynomialFunction` writes them.
    Polynomial(&'static [f64]),
    /// A cubic spline.
    Spline(&'static Spline),
}

impl Coupling {
    /// The joint that owns its coordinate: `f(q) = q`.
    pub const IDENTITY: Coupling = Coupling::Linear {
        multiplier: 1.0,
        offset: 0.0,
    };

    /// The `order`-th derivative of `f` at `x` (`order` 0: the value).
    pub fn derivative(&self, x: f64, order: usize) -> f64 {
        match *self {
            Coupling::Linear { multiplier, offset } => match order {
                0 => multiplier * x + offset,
                1 => multiplier,
                _ => 0.0,
            },
            Coupling::Polynomial(c) => polynomial_derivative(c, x, order),
            Coupling::Spline(s) => s.derivative(x, order),
        }
    }
}

/// The `order`-th derivative of the polynomial `c` (highest power first) at `x`, by Horner's
/// rule on the differentiated coefficients.
fn polynomial_derivative(c: &[f64], x: f64, order: usize) -> f64 {
    let n = c.len();
    if order >= n {
        return 0.0;
    }
    let mut acc = 0.0;
    // The coefficient of x^p is c[n - 1 - p]; differentiated `order` times it is multiplied by
    // p (p - 1) ... (p - order + 1) and lands on x^(p - order).
    for (i, &ci) in c[..n - order].iter().enumerate() {
        let p = n - 1 - i;
        let falling: f64 = (0..order).map(|k| (p - k) as f64).product();
        acc = acc * x + falling * ci;
    }
    acc
}

/// A piecewise cubic through `knots`: on `[x_i, x_(i+1)]`,
/// `f(x) = a_i + b_i h + c_i h^2 + d_i h^3` with `h = x - x_i`, the coefficients `[a, b, c, d]`
/// per knot (the last knot's `a` and `b` are the value and slope there). Outside the knots it
/// continues as the line through the end knot with the end slope (OpenSim's `SimmSpline` and
/// `NaturalCubicSpline` extrapolate so).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spline {
    /// Increasing abscissae, at least two.
    pub knots: &'static [f64],
    /// `[a, b, c, d]` per knot.
    pub coefficients: &'static [[f64; 4]],
}

impl Spline {
    /// The `order`-th derivative at `x` (`order` 0: the value). At a knot the right-hand piece
    /// is used, at the last knot the last piece; beyond the ends the derivatives of order two and
    /// more are zero.
    pub fn derivative(&self, x: f64, order: usize) -> f64 {
        let (k, n) = (self.knots, self.knots.len());
        let end = |i: usize| {
            let [a, b, ..] = self.coefficients[i];
            match order {
                0 => a + b * (x - k[i]),
                1 => b,
                _ => 0.0,
            }
        };
        if x < k[0] {
            return end(0);
        }
        if x > k[n - 1] {
            return end(n - 1);
        }
        // The piece: the last knot at or below x, at most the second to last.
        let (mut lo, mut hi) = (0, n - 1);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if k[mid] <= x {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let [a, b, c, d] = self.coefficients[lo];
        let h = x - k[lo];
        match order {
            0 => a + h * (b + h * (c + h * d)),
            1 => b + h * (2.0 * c + 3.0 * h * d),
            2 => 2.0 * c + 6.0 * h * d,
            3 => 6.0 * d,
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // A cubic as a spline of two pieces: every derivative is the cubic's.
    static KNOTS: [f64; 3] = [-1.0, 0.5, 2.0];
    // f = 1 + 2h - h^2 + 0.5 h^3 from -1; the second piece re-expanded about 0.5.
    static COEFFICIENTS: [[f64; 4]; 3] = [
        [1.0, 2.0, -1.0, 0.5],
        [
            1.0 + 2.0 * 1.5 - 1.5 * 1.5 + 0.5 * 3.375,
            2.0 - 2.0 * 1.5 + 1.5 * 2.25,
            -1.0 + 1.5 * 1.5,
            0.5,
        ],
        // The value and slope at the last knot (h = 3).
        [11.5, 9.5, 0.0, 0.0],
    ];
    static CUBIC: Spline = Spline {
        knots: &KNOTS,
        coefficients: &COEFFICIENTS,
    };

    fn cubic(x: f64, order: usize) -> f64 {
        let h = x + 1.0;
        match order {
            0 => 1.0 + 2.0 * h - h * h + 0.5 * h * h * h,
            1 => 2.0 - 2.0 * h + 1.5 * h * h,
            2 => -2.0 + 3.0 * h,
            3 => 3.0,
            _ => 0.0,
        }
    }

    #[test]
    fn a_spline_inside_its_knots_is_its_pieces() {
        for x in [-1.0, -0.3, 0.5, 1.2, 2.0] {
            for order in 0..5 {
                let (s, c) = (CUBIC.derivative(x, order), cubic(x, order));
                assert!(
                    (s - c).abs() <= 1e-13,
                    "x {x} order {order}: {s} against {c}"
                );
            }
        }
    }

    #[test]
    fn a_spline_continues_as_its_end_lines() {
        let below = CUBIC.derivative(-2.0, 0);
        assert_eq!(below, 1.0 - 2.0);
        assert_eq!(CUBIC.derivative(-2.0, 1), 2.0);
        assert_eq!(CUBIC.derivative(-2.0, 2), 0.0);
        // The last knot's value and slope are its `a` and `b`.
        assert_eq!(CUBIC.derivative(3.0, 0), 11.5 + 9.5);
        assert_eq!(CUBIC.derivative(3.0, 1), 9.5);
        assert_eq!(CUBIC.derivative(3.0, 3), 0.0);
    }

    #[test]
    fn polynomials_and_their_derivatives() {
        // 2 x^3 - x + 4.
        static C: [f64; 4] = [2.0, 0.0, -1.0, 4.0];
        let p = Coupling::Polynomial(&C);
        let x = 1.5;
        assert_eq!(p.derivative(x, 0), 2.0 * x * x * x - x + 4.0);
        assert_eq!(p.derivative(x, 1), 6.0 * x * x - 1.0);
        assert_eq!(p.derivative(x, 2), 12.0 * x);
        assert_eq!(p.derivative(x, 3), 12.0);
        assert_eq!(p.derivative(x, 4), 0.0);
        let mimic = Coupling::Linear {
            multiplier: -0.5,
            offset: 0.1,
        };
        assert_eq!(mimic.derivative(2.0, 0), -0.9);
        assert_eq!(mimic.derivative(2.0, 1), -0.5);
        assert_eq!(mimic.derivative(2.0, 2), 0.0);
    }
}
