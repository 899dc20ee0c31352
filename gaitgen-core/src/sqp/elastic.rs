//! The QP of one SQP iteration: the Gauss-Newton model of the cost, the linearised rows made
//! elastic, the linear inequalities hard, a box trust region.

use super::nlp::{Eval, Nlp, Sense};
use super::qp::Qp;
use super::GaitError;
use crate::model::GaitModel;
use nalgebra::{DMatrix, DVector};

/// The QP of one SQP iteration, with an l-infinity elastic variable `t`:
///
/// `min  p' H p / 2 + g' p + rho t`
/// `s.t. lo - g(y) - t <= a_r p <= hi - g(y) + t` (linearised frame/ZMP rows),
/// `     a_l p <= b_l - a_l y` (linear inequalities, hard), `t >= 0`, `|p| <= radius`.
///
/// One elastic variable for all rows keeps the QP small (Clarabel's time grows with its size)
/// and feasible whatever the linearisation; the merit function is `J + rho max(violation)`.
pub(super) struct Elastic {
    pub(super) qp: Qp,
    /// Per A row: the nonlinear row it linearises and the orientation of its gradient.
    pub(super) oriented: Vec<(usize, f64)>,
    pub(super) a: DMatrix<f64>,
    pub(super) p: DMatrix<f64>,
    pub(super) q: DVector<f64>,
    pub(super) b: DVector<f64>,
    pub(super) lin_start: usize,
    pub(super) tr_start: usize,
}

impl Elastic {
    pub(super) fn new<M: GaitModel<N>, const N: usize>(nlp: &Nlp<'_, M, N>, ny: usize) -> Elastic {
        let mut oriented = Vec::new();
        for (k, rw) in nlp.rows.iter().enumerate() {
            match rw.sense {
                Sense::Eq => {
                    oriented.push((k, 1.0));
                    oriented.push((k, -1.0));
                }
                Sense::Le => oriented.push((k, 1.0)),
                Sense::Ge => oriented.push((k, -1.0)),
            }
        }
        let ne = oriented.len();
        let lin_start = ne;
        let tr_start = lin_start + nlp.lin.len() + 1;
        let nrow = tr_start + 2 * ny;
        let nvar = ny + 1;
        let mut a = DMatrix::zeros(nrow, nvar);
        for r in 0..ne {
            a[(r, ny)] = -1.0;
        }
        for (l, (_, al, _)) in nlp.lin.iter().enumerate() {
            a.view_mut((lin_start + l, 0), (1, ny))
                .copy_from(&al.transpose());
        }
        a[(tr_start - 1, ny)] = -1.0;
        for j in 0..ny {
            a[(tr_start + 2 * j, j)] = 1.0;
            a[(tr_start + 2 * j + 1, j)] = -1.0;
        }
        let dense_rows = tr_start - 1;
        let pattern = a.clone();
        let qp = Qp::new(
            nvar,
            nrow,
            0,
            |i, j| i < ny && j < ny,
            |i, j| (i < dense_rows && j < ny) || pattern[(i, j)] != 0.0,
        );
        Elastic {
            qp,
            oriented,
            a,
            p: DMatrix::zeros(nvar, nvar),
            q: DVector::zeros(nvar),
            b: DVector::zeros(nrow),
            lin_start,
            tr_start,
        }
    }

    /// Solves the QP at `y`; with `soc = (trial, p)`, the second-order-correction QP whose
    /// constraint values are `g(y + p) - A p`. Returns the primal point `(p, t)` with the
    /// multipliers, or `None` when Clarabel gives no usable one.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn solve<M: GaitModel<N>, const N: usize>(
        &mut self,
        nlp: &Nlp<'_, M, N>,
        e: &Eval,
        y: &DVector<f64>,
        sigma: f64,
        rho: f64,
        radius: f64,
        curvature: Option<&DMatrix<f64>>,
        soc: Option<(&Eval, &DVector<f64>)>,
    ) -> Result<Option<Step>, GaitError> {
        let ny = y.len();
        let mut h = e.gauss_newton() * sigma;
        if let Some(c) = curvature {
            h += c * sigma;
        }
        self.p.view_mut((0, 0), (ny, ny)).copy_from(&h);
        for j in 0..ny {
            self.p[(j, j)] += 1e-12;
        }
        let grad = e.cost_gradient() * sigma;
        self.q.rows_mut(0, ny).copy_from(&grad);
        self.q[ny] = rho;
        for (r, &(k, sign)) in self.oriented.iter().enumerate() {
            let ga = e.ga.row(k);
            for c in 0..ny {
                self.a[(r, c)] = sign * ga[c];
            }
            let g = match soc {
                Some((t, p)) => t.g[k] - (ga * p)[0],
                None => e.g[k],
            };
            self.b[r] = sign * (nlp.rows[k].target - g);
        }
        for (l, (_, al, bl)) in nlp.lin.iter().enumerate() {
            self.b[self.lin_start + l] = bl - al.dot(y);
        }
        self.b[self.tr_start - 1] = 0.0;
        self.b.rows_mut(self.tr_start, 2 * ny).fill(radius);
        let sol = self
            .qp
            .solve(&self.p, &self.q, &self.a, &self.b)
            .map_err(GaitError::Solver)?;
        if !sol.usable() {
            return Ok(None);
        }
        // Multipliers per constraint, in the cost's units and signed against the constraint's
        // gradient: nonlinear rows first (an equality's two oriented rows can both carry large,
        // nearly cancelling multipliers: their difference counts), then the linear rows. The
        // trust-region rows are left out.
        let mut duals = vec![0.0f64; nlp.rows.len() + nlp.lin.len()];
        for (r, &(k, sign)) in self.oriented.iter().enumerate() {
            duals[k] += sign * sol.z[r] / sigma;
        }
        for l in 0..nlp.lin.len() {
            duals[nlp.rows.len() + l] = sol.z[self.lin_start + l] / sigma;
        }
        Ok(Some(Step { x: sol.x, duals }))
    }
}

/// The primal point `(p, t)` of an elastic QP, and its multipliers per constraint (in the
/// cost's units, signed against the constraint's gradient).
pub(super) struct Step {
    pub(super) x: DVector<f64>,
    pub(super) duals: Vec<f64>,
}
