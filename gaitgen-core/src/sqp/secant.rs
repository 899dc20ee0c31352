//! A quasi-Newton estimate of the curvature the Gauss-Newton Hessian leaves out, for the global
//! phase: damped BFGS on the secant pairs of the taken steps, kept positive semidefinite.

use super::nlp::{Eval, Nlp};
use crate::model::GaitModel;
use nalgebra::{DMatrix, DVector};

/// `S`, with `2 Jr' Jr + S` the QP's Hessian: the Lagrangian's curvature beyond Gauss-Newton
/// (the constraints' curvature weighted by their multipliers, and the residuals' own), as far
/// as the steps taken have seen it.
///
/// After a step `s` from `y` to `y + s`, `S s` should be `y# = grad L(y + s) - grad L(y) -
/// 2 Jr(y + s)' Jr(y + s) s` (the structured secant condition of nonlinear least squares, with
/// the multipliers of the QP that made the step in both gradients). The update is BFGS's with
/// Powell's damping (Nocedal and Wright, Numerical Optimization, 2nd ed., procedure 18.2): when
/// `s' y#` is below `0.2 s' S s`, `y#` is moved towards `S s` until it is not, so `S` stays
/// positive semidefinite and the QP convex. From `S = 0`, a pair with `s' y# <= 0` (the
/// constraints curving the model's way) is not taken: only curvature the model lacks is added.
/// A rejected step resets `S` to zero, as the FD curvature is dropped: the model failed there.
#[derive(Clone, Debug)]
pub(super) struct Secant {
    s: DMatrix<f64>,
    /// Whether any pair has been taken since the last reset.
    active: bool,
}

impl Secant {
    /// `S = 0` on `ny` variables.
    pub(super) fn new(ny: usize) -> Secant {
        Secant {
            s: DMatrix::zeros(ny, ny),
            active: false,
        }
    }

    /// `S`, or `None` while it is zero.
    pub(super) fn matrix(&self) -> Option<&DMatrix<f64>> {
        self.active.then_some(&self.s)
    }

    /// Forgets every pair.
    pub(super) fn reset(&mut self) {
        self.s.fill(0.0);
        self.active = false;
    }

    /// The damped BFGS update with the pair `(step, y_sharp)`.
    pub(super) fn update(&mut self, step: &DVector<f64>, y_sharp: &DVector<f64>) {
        let bs = &self.s * step;
        let sbs = step.dot(&bs);
        let sy = step.dot(y_sharp);
        let r = if sbs > 0.0 && sy < 0.2 * sbs {
            let theta = 0.8 * sbs / (sbs - sy);
            y_sharp * theta + &bs * (1.0 - theta)
        } else {
            y_sharp.clone()
        };
        let sr = step.dot(&r);
        // A pair of no curvature (or not finite: `sr` is then NaN) is not taken.
        let curved = sr > 1e-12 * step.norm() * r.norm();
        if !curved || !r.iter().all(|v| v.is_finite()) {
            return;
        }
        if sbs > 0.0 {
            self.s -= &bs * bs.transpose() / sbs;
        }
        self.s += &r * r.transpose() / sr;
        self.s = (&self.s + self.s.transpose()) * 0.5;
        self.active = true;
    }
}

impl<M: GaitModel<N>, const N: usize> Nlp<'_, M, N> {
    /// `y#` of the step `step` from `e` to `taken` (see [`Secant`]).
    pub(super) fn secant_pair(
        &self,
        e: &Eval,
        taken: &Eval,
        step: &DVector<f64>,
        duals: &[f64],
    ) -> DVector<f64> {
        let gauss_newton_step = taken.jr.tr_mul(&(&taken.jr * step)) * 2.0;
        self.lagrangian_gradient(taken, duals)
            - self.lagrangian_gradient(e, duals)
            - gauss_newton_step
    }
}

#[cfg(test)]
mod tests {
    use super::Secant;
    use nalgebra::{dvector, DMatrix};

    fn smallest_eigenvalue(s: &DMatrix<f64>) -> f64 {
        s.clone().symmetric_eigen().eigenvalues.min()
    }

    /// From zero, a pair with positive curvature gives `S s = y` and a positive semidefinite
    /// `S`; one with negative curvature is not taken.
    #[test]
    fn the_first_pair_meets_the_secant_condition_or_is_refused() {
        let mut q = Secant::new(2);
        q.update(&dvector![1.0, 0.0], &dvector![-1.0, 0.5]);
        assert!(q.matrix().is_none());
        let (s, y) = (dvector![1.0, 2.0], dvector![3.0, 1.0]);
        q.update(&s, &y);
        let m = q.matrix().expect("taken");
        assert!((m * &s - &y).amax() <= 1e-14, "{}", m * &s);
        assert!(smallest_eigenvalue(m) >= -1e-14);
    }

    /// A later pair whose curvature `s'y` is below a fifth of `s'Ss` is damped: the update meets
    /// `S s = r` with `s'r = 0.2 s'Ss` and stays positive semidefinite; a reset forgets it.
    #[test]
    fn damping_keeps_the_estimate_positive_semidefinite() {
        let mut q = Secant::new(2);
        q.update(&dvector![1.0, 0.0], &dvector![2.0, 0.0]);
        q.update(&dvector![0.0, 1.0], &dvector![0.0, 1.0]);
        let before = q.matrix().unwrap().clone();
        let s = dvector![1.0, 1.0];
        let sbs = s.dot(&(&before * &s));
        q.update(&s, &dvector![-1.0, -1.0]);
        let m = q.matrix().unwrap();
        assert!(
            (s.dot(&(m * &s)) - 0.2 * sbs).abs() <= 1e-13,
            "{}",
            s.dot(&(m * &s))
        );
        assert!(smallest_eigenvalue(m) >= -1e-13);
        q.reset();
        assert!(q.matrix().is_none());
    }
}
