//! Quadrature rules on `[-T, T]` for the time integrals of eqs 12, 20, 29-31.

use crate::error::GaitError;

use std::fmt;
use std::str::FromStr;

/// A quadrature rule with its number of points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quadrature {
    /// Gauss-Legendre with `n` nodes: exact for polynomials of degree `2n - 1` (the default).
    Gauss(usize),
    /// The composite trapezoid rule on `n` equally spaced points (ends included).
    Trapezoid(usize),
    /// Composite Simpson on `n` equally spaced points (`n` odd, ends included).
    Simpson(usize),
}

impl Default for Quadrature {
    fn default() -> Self {
        Quadrature::Gauss(24)
    }
}

/// Nodes and weights of a rule on an interval.
#[derive(Clone, Debug, PartialEq)]
pub struct Rule {
    /// Abscissae.
    pub nodes: Vec<f64>,
    /// Weights; they sum to the interval length.
    pub weights: Vec<f64>,
}

thread_local! {
    /// Gauss-Legendre rules on [-1, 1] by number of points, computed once per thread (an atlas
    /// asks for the same rule for every cell).
    static GAUSS: std::cell::RefCell<std::collections::HashMap<usize, Rule>> =
        std::cell::RefCell::new(std::collections::HashMap::new());
}

/// Gauss-Legendre nodes and weights on [-1, 1] by Newton's method on `P_n`.
fn gauss_legendre(n: usize) -> Rule {
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        // Tricomi's initial guess, then Newton on P_n.
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 1 { x } else { p1 };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pm) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        nodes[i] = -x;
        nodes[n - 1 - i] = x;
        weights[i] = w;
        weights[n - 1 - i] = w;
    }
    if n % 2 == 1 {
        nodes[n / 2] = 0.0;
    }
    Rule { nodes, weights }
}

impl Quadrature {
    /// Number of points.
    pub fn points(&self) -> usize {
        match *self {
            Quadrature::Gauss(n) | Quadrature::Trapezoid(n) | Quadrature::Simpson(n) => n,
        }
    }

    /// Checks the number of points.
    pub fn validate(&self) -> Result<(), GaitError> {
        let why = match *self {
            Quadrature::Gauss(n) if n >= 1 => return Ok(()),
            Quadrature::Trapezoid(n) if n >= 2 => return Ok(()),
            Quadrature::Simpson(n) if n >= 3 && n % 2 == 1 => return Ok(()),
            Quadrature::Gauss(_) => "Gauss-Legendre needs at least 1 point",
            Quadrature::Trapezoid(_) => "the trapezoid rule needs at least 2 points",
            Quadrature::Simpson(_) => "Simpson's rule needs an odd number of points >= 3",
        };
        Err(GaitError::InvalidProblem(format!(
            "quadrature {self}: {why}"
        )))
    }

    /// The rule on `[lo, hi]`.
    pub fn rule(&self, lo: f64, hi: f64) -> Rule {
        let half = 0.5 * (hi - lo);
        let mid = 0.5 * (hi + lo);
        match *self {
            Quadrature::Gauss(n) => GAUSS.with(|cache| {
                let mut cache = cache.borrow_mut();
                let r = cache.entry(n).or_insert_with(|| gauss_legendre(n));
                Rule {
                    nodes: r.nodes.iter().map(|x| mid + half * x).collect(),
                    weights: r.weights.iter().map(|w| half * w).collect(),
                }
            }),
            Quadrature::Trapezoid(n) => {
                let h = (hi - lo) / (n - 1) as f64;
                Rule {
                    nodes: (0..n).map(|i| lo + h * i as f64).collect(),
                    weights: (0..n)
                        .map(|i| if i == 0 || i == n - 1 { 0.5 * h } else { h })
                        .collect(),
                }
            }
            Quadrature::Simpson(n) => {
                let h = (hi - lo) / (n - 1) as f64;
                Rule {
                    nodes: (0..n).map(|i| lo + h * i as f64).collect(),
                    weights: (0..n)
                        .map(|i| {
                            let k = if i == 0 || i == n - 1 {
                                1.0
                            } else if i % 2 == 1 {
                                4.0
                            } else {
                                2.0
                            };
                            k * h / 3.0
                        })
                        .collect(),
                }
            }
        }
    }
}

impl fmt::Display for Quadrature {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Quadrature::Gauss(n) => write!(f, "gauss:{n}"),
            Quadrature::Trapezoid(n) => write!(f, "trapezoid:{n}"),
            Quadrature::Simpson(n) => write!(f, "simpson:{n}"),
        }
    }
}

impl FromStr for Quadrature {
    type Err = GaitError;

    /// `gauss:N`, `trapezoid:N` or `simpson:N`.
    fn from_str(s: &str) -> Result<Self, GaitError> {
        let bad = |why: String| GaitError::InvalidProblem(format!("quadrature `{s}`: {why}"));
        let (kind, n) = s
            .split_once(':')
            .ok_or_else(|| bad("expected RULE:POINTS, e.g. gauss:24".into()))?;
        let n: usize = n
            .parse()
            .map_err(|_| bad(format!("`{n}` is not a number of points")))?;
        let q = match kind {
            "gauss" => Quadrature::Gauss(n),
            "trapezoid" => Quadrature::Trapezoid(n),
            "simpson" => Quadrature::Simpson(n),
            _ => {
                return Err(bad(format!(
                    "unknown rule `{kind}` (gauss, trapezoid, simpson)"
                )))
            }
        };
        q.validate()?;
        Ok(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_is_exact_to_degree_2n_minus_1() {
        for n in 1..12 {
            let r = Quadrature::Gauss(n).rule(-0.3, 0.7);
            for d in 0..(2 * n) {
                let exact =
                    (0.7f64.powi(d as i32 + 1) - (-0.3f64).powi(d as i32 + 1)) / (d + 1) as f64;
                let got: f64 = r
                    .nodes
                    .iter()
                    .zip(&r.weights)
                    .map(|(x, w)| w * x.powi(d as i32))
                    .sum();
                assert!(
                    (got - exact).abs() < 1e-14,
                    "n {n} degree {d}: {got} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn simpson_is_exact_for_cubics_and_trapezoid_for_lines() {
        let s = Quadrature::Simpson(5).rule(-1.0, 2.0);
        let t = Quadrature::Trapezoid(7).rule(-1.0, 2.0);
        let cubic: f64 = s
            .nodes
            .iter()
            .zip(&s.weights)
            .map(|(x, w)| w * x * x * x)
            .sum();
        assert!((cubic - (16.0 - 1.0) / 4.0).abs() < 1e-13);
        let line: f64 = t
            .nodes
            .iter()
            .zip(&t.weights)
            .map(|(x, w)| w * (2.0 * x + 1.0))
            .sum();
        assert!((line - 6.0).abs() < 1e-13);
    }

    #[test]
    fn parses_and_rejects() {
        assert_eq!("gauss:32".parse::<Quadrature>(), Ok(Quadrature::Gauss(32)));
        assert!("simpson:4".parse::<Quadrature>().is_err());
        assert!("midpoint:4".parse::<Quadrature>().is_err());
        assert!("gauss".parse::<Quadrature>().is_err());
    }
}
