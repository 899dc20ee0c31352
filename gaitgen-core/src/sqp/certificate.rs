//! First-order optimality: the Lagrangian's curvature for the last iterations, the active rows
//! at a point, and the relative KKT residual (from the QP's multipliers, or searched over all
//! sign-feasible ones) that certifies a gait optimal.

use super::nlp::{Eval, Nlp, Sense};
use super::qp::Qp;
use super::{binding, GaitError, BINDING};
use crate::model::GaitModel;
use nalgebra::{DMatrix, DVector};

/// An eigenvalue of the binding rows' `A' A` at or below this fraction of the largest is a free
/// direction of the step (singular values below 1e-5 of the largest: dependent rows, such as a
/// frame's height held by an equality and an inequality at one instant, count once).
const FREE: f64 = 1e-10;

/// The forward-difference step of the curvature, relative to the point's largest coordinate
/// (at least 1): about the square root of the gradient's round-off.
const DIFFERENCE_STEP: f64 = 1e-7;

/// The multiples of `H`'s scale over `A' A`'s tried, in order, to convexify `H` along the
/// binding rows' gradients.
const CONVEXIFY: [f64; 4] = [1e-4, 1e-2, 1.0, 1e2];

impl<M: GaitModel<N>, const N: usize> Nlp<'_, M, N> {
    /// The curvature that the Gauss-Newton Hessian `2 Jr' Jr` leaves out at `y`, for the QPs
    /// of the last iterations: the Hessian `H` of the Lagrangian `J + sum lambda_k g_k`
    /// (multipliers `duals` from the last QP), convexified along the binding constraints'
    /// gradients, minus Gauss-Newton. With it the SQP converges quadratically instead of
    /// linearly. `None` when `H` is not positive definite on the binding constraints' null
    /// space (Gauss-Newton alone is used).
    ///
    /// `H` is differenced (forward differences of the Lagrangian's exact gradient) only along
    /// an orthonormal basis `Z` of that null space, the directions the step is free in (18 of 30
    /// on the human step). With `D = H - 2 Jr' Jr`, `D Z` gives every block of `D` but the one
    /// between two directions across the null space, `Y' D Y`, which does not change a step that
    /// holds the binding rows (their linearisation fixes its `Y` part); that block is taken as
    /// zero: `D ~ D Z Z' + Z Z' D - Z Z' D Z Z'`.
    pub(super) fn curvature(
        &self,
        e: &Eval,
        y: &DVector<f64>,
        duals: &[f64],
    ) -> Option<DMatrix<f64>> {
        let ny = y.len();
        let gradient = |y: &DVector<f64>| self.lagrangian_gradient_at(y, duals);
        let g0 = gradient(y)?;
        // The binding constraints' gradients `A`, through `A' A`.
        let mut ata = DMatrix::zeros(ny, ny);
        for (k, _) in binding(duals).iter().enumerate().filter(|(_, &b)| b) {
            let a = self.constraint_gradient(e, k);
            ata += &a * a.transpose();
        }
        let eigen = ata.clone().symmetric_eigen();
        let largest = eigen.eigenvalues.amax();
        let free: Vec<usize> = (0..ny)
            .filter(|&i| eigen.eigenvalues[i] <= FREE * largest)
            .collect();
        let z = DMatrix::from_fn(ny, free.len(), |r, c| eigen.eigenvectors[(r, free[c])]);
        let step = DIFFERENCE_STEP * y.amax().max(1.0);
        let mut hz = DMatrix::zeros(ny, free.len());
        for c in 0..free.len() {
            let gj = gradient(&(y + z.column(c) * step))?;
            hz.set_column(c, &((gj - &g0) / step));
        }
        // Beyond Gauss-Newton along `Z`, and across: zero between two directions across `Z`.
        let gn = e.gauss_newton();
        let dz = hz - &gn * &z;
        let ztd = z.transpose() * &dz;
        let reduced = (&ztd + ztd.transpose()) * 0.5;
        let beyond = &dz * z.transpose() + &z * dz.transpose() - &z * reduced * z.transpose();
        let h = &gn + &beyond;
        // Convexify where the QP does not move: along the gradients `A` of the binding
        // constraints, `H + c A' A` is positive definite for large enough c exactly when H is on
        // their null space (Finsler), and equals H there.
        let scale = h.amax() / ata.amax().max(1e-300);
        let hc = CONVEXIFY.iter().find_map(|&c| {
            let hc = &h + &ata * (c * scale);
            hc.clone().cholesky().map(|_| hc)
        });
        Some(hc? - gn)
    }

    /// The largest violation of the linearised constraints after the step `p` from `y`.
    pub(super) fn linearised_violation(&self, e: &Eval, y: &DVector<f64>, p: &DVector<f64>) -> f64 {
        let nl = self
            .rows
            .iter()
            .enumerate()
            .map(|(k, rw)| rw.violation(e.g[k] + (e.ga.row(k) * p)[0]))
            .fold(0.0, f64::max);
        let yp = y + p;
        self.lin
            .iter()
            .map(|(_, a, b)| (a.dot(&yp) - b).max(0.0))
            .fold(nl, f64::max)
    }

    /// The constraints active at `y` (within `active` of their bound), each as its gradient
    /// oriented so that an inequality reads `a . y <= b` and needs a non-negative multiplier,
    /// whether it is such an inequality, and its index (nonlinear rows, then linear rows).
    pub(super) fn active_rows(&self, e: &Eval, y: &DVector<f64>, active: f64) -> Vec<ActiveRow> {
        let mut rows = Vec::new();
        for (k, rw) in self.rows.iter().enumerate() {
            let a = e.ga.row(k).transpose();
            let row = |orientation: f64, inequality| ActiveRow {
                a: &a * orientation,
                inequality,
                orientation,
                index: k,
            };
            match rw.sense {
                Sense::Eq => rows.push(row(1.0, false)),
                Sense::Le if e.g[k] >= rw.target - active => rows.push(row(1.0, true)),
                Sense::Ge if e.g[k] <= rw.target + active => rows.push(row(-1.0, true)),
                _ => {}
            }
        }
        for (l, (_, a, b)) in self.lin.iter().enumerate() {
            if a.dot(y) >= b - active {
                rows.push(ActiveRow {
                    a: a.clone(),
                    inequality: true,
                    orientation: 1.0,
                    index: self.rows.len() + l,
                });
            }
        }
        rows
    }

    /// `|grad + A_S' lambda|` for the least-squares multipliers on the rows `support`, if the
    /// inequality ones come out non-negative (then it bounds the KKT residual from above).
    pub(super) fn residual_on(
        grad: &DVector<f64>,
        rows: &[ActiveRow],
        support: &[usize],
    ) -> Option<f64> {
        if support.is_empty() {
            return Some(grad.amax());
        }
        let sub = DMatrix::from_fn(grad.len(), support.len(), |r, c| rows[support[c]].a[r]);
        sub.clone()
            .svd(true, true)
            .solve(&(-grad), 1e-13)
            .ok()
            .filter(|l| {
                support
                    .iter()
                    .zip(l.iter())
                    .all(|(&c, &v)| !rows[c].inequality || v >= 0.0)
            })
            .map(|l| (grad + &sub * l).amax())
    }

    /// A cheap upper bound on [`Self::kkt_residual`] from the QP's multipliers `duals` (see
    /// [`Step`]): the residual of those multipliers on the active rows (inequality ones clipped
    /// at zero), or of the least-squares multipliers on the rows they mark as binding when
    /// that is smaller and sign-feasible. Degenerate active sets (dependent gradients) are
    /// fine: any sign-feasible multipliers give an upper bound.
    pub(super) fn kkt_certificate(
        &self,
        e: &Eval,
        y: &DVector<f64>,
        active: f64,
        duals: &[f64],
    ) -> f64 {
        let grad = e.cost_gradient();
        let rows = self.active_rows(e, y, active);
        let lambda = |r: &ActiveRow| {
            let l = r.orientation * duals[r.index];
            if r.inequality {
                l.max(0.0)
            } else {
                l
            }
        };
        let mut resid = grad.clone();
        for r in &rows {
            resid.axpy(lambda(r), &r.a, 1.0);
        }
        let largest = rows.iter().fold(0.0f64, |m, r| m.max(lambda(r).abs()));
        let support: Vec<usize> = (0..rows.len())
            .filter(|&c| !rows[c].inequality || lambda(&rows[c]) > BINDING * largest)
            .collect();
        let best =
            Self::residual_on(&grad, &rows, &support).map_or(resid.amax(), |r| r.min(resid.amax()));
        best / grad.amax().max(1.0)
    }

    /// The relative first-order (KKT) residual at `y`: `min |grad J + sum lambda_r grad g_r|`
    /// over multipliers of the active constraints (those within `active` of their bound), with
    /// the sign conditions of inequalities, divided by `max(1, |grad J|)` (infinity norms).
    pub(super) fn kkt_residual(
        &self,
        e: &Eval,
        y: &DVector<f64>,
        active: f64,
    ) -> Result<f64, GaitError> {
        let ny = self.ny();
        let grad = e.cost_gradient();
        let rows = self.active_rows(e, y, active);
        let scale = grad.amax().max(1.0);
        if rows.is_empty() {
            return Ok(grad.amax() / scale);
        }
        // min |grad + A' lambda|^2  s.t.  lambda_ineq >= 0.
        let m = rows.len();
        let at = DMatrix::from_fn(ny, m, |r, c| rows[c].a[r]);
        let p = at.transpose() * &at * 2.0 + DMatrix::identity(m, m) * 1e-14;
        let q = at.tr_mul(&grad) * 2.0;
        let signed: Vec<usize> = (0..m).filter(|&c| rows[c].inequality).collect();
        let mut cons = DMatrix::zeros(signed.len(), m);
        for (r, &c) in signed.iter().enumerate() {
            cons[(r, c)] = -1.0;
        }
        let mut qp = Qp::new(m, signed.len(), 0, |_, _| true, |r, c| signed[r] == c);
        let sol = qp
            .solve(&p, &q, &cons, &DVector::zeros(signed.len()))
            .map_err(GaitError::Solver)?;
        if !sol.usable() {
            return Ok(f64::INFINITY);
        }
        let resid = (&grad + &at * &sol.x).amax();
        // Polish: the interior point leaves the squared residual accurate to its tolerance only,
        // the residual to its square root. Re-solve the least squares exactly on the sign pattern
        // it found (free multipliers, inequality ones kept only where positive).
        let keep: Vec<usize> = (0..m)
            .filter(|&c| !rows[c].inequality || sol.x[c] > BINDING * sol.x.amax().max(1e-300))
            .collect();
        let best = Self::residual_on(&grad, &rows, &keep).map_or(resid, |p| p.min(resid));
        Ok(best / scale)
    }

    /// The unit of the worst row's violation (1 for the linear constraints).
    pub(super) fn worst_unit(&self, worst: usize) -> f64 {
        self.rows.get(worst).map_or(1.0, |rw| rw.unit)
    }

    /// The name of row `worst` (a nonlinear row, or the linear constraints past them).
    pub(super) fn worst_name(&self, worst: usize) -> String {
        if let Some(rw) = self.rows.get(worst) {
            rw.name.text(self.problem)
        } else {
            "linear constraints".into()
        }
    }
}

/// A constraint active at a point, for the KKT conditions.
pub(super) struct ActiveRow {
    /// Gradient, oriented so that an inequality reads `a . y <= b`.
    pub(super) a: DVector<f64>,
    /// Whether the multiplier is sign-constrained (an inequality).
    pub(super) inequality: bool,
    /// `a` is the constraint's gradient times this (+1 or -1).
    pub(super) orientation: f64,
    /// Nonlinear row `k`, or linear row `l` as `rows.len() + l`.
    pub(super) index: usize,
}
