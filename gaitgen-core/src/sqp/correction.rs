//! The second-order correction against the Maratos effect: when the QP's step `p` is rejected
//! because the constraints curve away from their linearisations, a short step `d` back onto the
//! rows the QP held at their bounds, taken at the trial point before the step is given up.

use super::binding;
use super::nlp::{Eval, Nlp, Sense};
use crate::model::GaitModel;
use nalgebra::{DMatrix, DVector};

/// A singular value below this share of the largest is zero: the rows are dependent.
const RANK: f64 = 1e-10;

impl<M: GaitModel<N>, const N: usize> Nlp<'_, M, N> {
    /// The least-norm `d` with `A_W d = -(g_W(y + p) - g_W(y) - A_W p)` (`g_trial` is
    /// `g(y + p)`): on the rows `W` the
    /// QP held at their bounds (the equalities, the rows with non-zero multipliers `duals`),
    /// the part of the constraint values at `y + p` that the linearisation did not predict is
    /// taken back; binding linear rows keep `a_l d = 0` (see [`least_norm`] for dependent
    /// rows, or more rows than variables).
    ///
    /// This is the classical least-norm correction (Nocedal and Wright, Numerical
    /// Optimization, 2nd ed., chapter 15, on the Maratos effect), on the QP's active set
    /// rather than a second QP: the QP's own correction costs a
    /// Clarabel solve, this one a factorisation of at most `ny x ny`. `None` if `d` violates a
    /// linear inequality (those hold exactly at every iterate) or is no shorter than `p` (then
    /// the curvature is not second order in the step).
    pub(super) fn correction(
        &self,
        e: &Eval,
        y: &DVector<f64>,
        p: &DVector<f64>,
        g_trial: &[f64],
        duals: &[f64],
    ) -> Option<DVector<f64>> {
        let ny = y.len();
        let nonlinear = self.rows.len();
        let binding = binding(duals);
        let held: Vec<usize> = (0..binding.len())
            .filter(|&k| binding[k] || (k < nonlinear && self.rows[k].sense == Sense::Eq))
            .collect();
        if held.is_empty() {
            return None;
        }
        let mut a = DMatrix::zeros(held.len(), ny);
        let mut rhs = DVector::zeros(held.len());
        for (i, &k) in held.iter().enumerate() {
            let gradient = self.constraint_gradient(e, k);
            if k < nonlinear {
                rhs[i] = -(g_trial[k] - e.g[k] - (e.ga.row(k) * p)[0]);
            }
            a.row_mut(i).copy_from(&gradient.transpose());
        }
        let d = least_norm(a, &rhs)?;
        if d.norm() >= p.norm() {
            return None;
        }
        let at = y + p + &d;
        let holds = self
            .lin
            .iter()
            .all(|(_, al, bl)| al.dot(&at) <= bl + 1e-12 * (1.0 + bl.abs()));
        holds.then_some(d)
    }
}

/// The least-norm least-squares solution of `a d = rhs`: `d = a^+ rhs` by the singular-value
/// decomposition, singular values below [`RANK`] of the largest taken as zero, so that dependent
/// rows (an equality and an inequality on one frame) and more rows than variables are handled.
/// `None` if `a` is zero or the result is not finite.
pub(super) fn least_norm(a: DMatrix<f64>, rhs: &DVector<f64>) -> Option<DVector<f64>> {
    let svd = a.svd(true, true);
    let largest = svd.singular_values.max();
    if largest <= 0.0 || !largest.is_finite() {
        return None;
    }
    let d = svd.solve(rhs, RANK * largest).ok()?;
    d.iter().all(|v| v.is_finite()).then_some(d)
}

#[cfg(test)]
mod tests {
    use super::least_norm;
    use nalgebra::{dmatrix, dvector, DVector};

    /// On the unit circle `g(y) = |y|^2 = 1`, a tangent step of 0.1 from (1, 0) leaves the
    /// circle by 1e-2; the correction brings it back to within 2.5e-5 (the remainder is fourth
    /// order in the step), along the constraint's normal.
    #[test]
    fn the_correction_takes_back_the_second_order_part() {
        let g = |y: &DVector<f64>| y.norm_squared();
        let (y, p) = (dvector![1.0, 0.0], dvector![0.0, 0.1]);
        let grad = dmatrix![2.0, 0.0];
        let linearised = g(&y) + (&grad * &p)[0];
        let rhs = dvector![-(g(&(&y + &p)) - linearised)];
        let d = least_norm(grad, &rhs).expect("a correction");
        assert!((d[0] + 0.005).abs() <= 1e-15 && d[1] == 0.0, "{d}");
        let after = (g(&(&y + &p + &d)) - 1.0).abs();
        assert!((after - 2.5e-5).abs() <= 1e-15, "{after}");
    }

    /// Two copies of one row and a third independent one (three rows, two variables): the
    /// pseudo-inverse gives the least-squares point, the mean of the copies' targets.
    #[test]
    fn dependent_rows_give_the_least_squares_correction() {
        let a = dmatrix![1.0, 1.0; 1.0, 1.0; 1.0, -1.0];
        let d = least_norm(a, &dvector![1.0, 3.0, 0.0]).expect("a correction");
        assert!(
            (d[0] - 1.0).abs() <= 1e-14 && (d[1] - 1.0).abs() <= 1e-14,
            "{d}"
        );
        assert!(least_norm(dmatrix![0.0, 0.0], &dvector![1.0]).is_none());
    }
}
