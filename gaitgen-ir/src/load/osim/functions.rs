//! The functions of an OpenSim `TransformAxis`, as couplings: `LinearFunction`, `Constant`,
//! `PolynomialFunction`, `SimmSpline`, `NaturalCubicSpline` and `MultiplierFunction` of any of
//! them (folded into the coefficients of the function it scales).
//!
//! The splines' coefficients are computed here, once, as OpenSim computes them: the cubic
//! spline of Forsythe, Malcolm and Moler (Computer Methods for Mathematical Computations, 1977,
//! `spline`), whose end conditions match the third derivatives of the cubics through the first
//! four and the last four points (with three points, zero third derivatives; with two, the
//! line), continued beyond the end points as the line with the end slope. That is `SimmSpline`;
//! OpenSim 4 reads a `NaturalCubicSpline` as the same function (its old name; measured: OpenSim
//! 4.6 evaluates both alike, not as a spline of zero end curvature).

use super::xml::{numbers, Element};
use crate::error::{ensure, Result};
use crate::ir::{Coupling, Spline};

/// What a transform axis's function is.
pub enum Function {
    /// A constant: the axis is a fixed rotation or translation.
    Constant(f64),
    /// A function of the axis's coordinate.
    Of(Coupling),
}

/// Reads the function element `e` (a child of a `TransformAxis`, or of a `MultiplierFunction`).
pub fn function(e: &Element) -> Result<Function> {
    let what = || *e;
    Ok(match e.tag() {
        "Constant" => Function::Constant(numbers(e, "value", Some(1))?[0]),
        "LinearFunction" => {
            let c = numbers(e, "coefficients", Some(2))?;
            Function::Of(Coupling::Linear {
                multiplier: c[0],
                offset: c[1],
            })
        }
        "PolynomialFunction" => {
            let c = numbers(e, "coefficients", None)?;
            ensure!(!c.is_empty(), "{}: no <coefficients>", what());
            Function::Of(Coupling::Polynomial(c))
        }
        "SimmSpline" | "NaturalCubicSpline" => {
            let x = numbers(e, "x", None)?;
            let y = numbers(e, "y", None)?;
            ensure!(
                x.len() == y.len() && x.len() >= 2,
                "{}: <x> and <y> must hold the same number of points, at least two ({} and {})",
                what(),
                x.len(),
                y.len()
            );
            ensure!(
                x.windows(2).all(|w| w[0] < w[1]),
                "{}: the abscissae <x> must increase",
                what()
            );
            Function::Of(Coupling::Spline(Spline::simm(x, &y)))
        }
        "MultiplierFunction" => {
            let scale = numbers(e, "scale", Some(1))?[0];
            let inner = e.child("function").and_then(|f| f.elements().next());
            let inner = inner.ok_or_else(|| {
                crate::error::Error::new(format!("{}: no <function> to scale", what()))
            })?;
            match function(&inner)? {
                Function::Constant(c) => Function::Constant(scale * c),
                Function::Of(f) => Function::Of(f.scaled(scale)),
            }
        }
        other => {
            return Err(crate::error::Error::new(format!(
                "{}: the function `{other}` is not supported (supported: Constant, \
                 LinearFunction, PolynomialFunction, SimmSpline, NaturalCubicSpline, \
                 MultiplierFunction)",
                what()
            )))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// OpenSim 4.6's `SimmSpline` on the knee's `translation1` spline of Gait2392 (x, y as in
    /// subject01.osim), evaluated through its Python bindings: value, first and second
    /// derivatives at points inside, at the ends and beyond them.
    #[test]
    #[allow(clippy::approx_constant)] // the file's knots, as written
    fn simm_spline_is_opensims() {
        let x = [
            -2.0944, -1.74533, -1.39626, -1.0472, -0.698132, -0.349066, -0.174533, 0.197344,
            0.337395, 0.490178, 1.52146, 2.0944,
        ];
        let y = [
            -0.0032, 0.00179, 0.00411, 0.0041, 0.00212, -0.001, -0.0031, -0.005227, -0.005435,
            -0.005574, -0.005435, -0.00525,
        ];
        let s = Spline::simm(x.to_vec(), &y);
        // (x, value, first, second), printed by OpenSim 4.6 to 17 digits.
        let opensim = [
            (-3.0, -0.019922496143608196, 0.0184656538688253, 0.0),
            (-2.0944, -0.0032, 0.0184656538688253, -0.02482509758618043),
            (
                -2.0,
                -0.0015663343227582031,
                0.01615777830618619,
                -0.024070571113800773,
            ),
            (
                0.0,
                -0.004499856517536013,
                -0.005646884209557036,
                0.02376783442245496,
            ),
            (
                0.3,
                -0.005391866809056791,
                -0.0012295196969390777,
                0.0049407301143910825,
            ),
            (2.5, -0.0052554862030172, -1.3526141561142778e-05, 0.0),
        ];
        for (t, v, d1, d2) in opensim {
            for (order, want) in [(0, v), (1, d1), (2, d2)] {
                let got = s.derivative(t, order);
                assert!(
                    (got - want).abs() <= 1e-15 * (1.0 + want.abs()),
                    "x {t} order {order}: {got} against OpenSim's {want}"
                );
            }
        }
    }

    #[test]
    fn simm_spline_of_two_and_three_points_is_opensims() {
        // OpenSim 4.6: two points (the line), three points, value and slope at -1.9.
        let x = [-2.0944, -1.74533, -1.39626];
        let two = Spline::simm(x[..2].to_vec(), &[0.0, 1.0]);
        let three = Spline::simm(x.to_vec(), &[0.0, 1.0, 3.0]);
        for (s, v, d1) in [
            (two, 0.5569083564901023, 2.864754920216577),
            (three, 0.43352763700930474, 3.0277834144730367),
        ] {
            assert!((s.derivative(-1.9, 0) - v).abs() <= 1e-15);
            assert!((s.derivative(-1.9, 1) - d1).abs() <= 1e-14);
        }
    }
}
