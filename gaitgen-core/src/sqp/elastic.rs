//! The QP of one SQP iteration: the Gauss-Newton model of the cost, the linearised rows made
//! elastic, the linear inequalities hard, a Euclidean trust region.

use super::nlp::{Eval, Nlp, Sense};
use super::polish::ElasticQp;
use super::qp::{tracing, Qp, QpSolution};
use super::{binding, GaitError, SqpOptions};
use crate::model::GaitModel;
use clarabel::solver::SolverStatus;
use nalgebra::{DMatrix, DVector};

/// The QP of one SQP iteration, with an l-infinity elastic variable `t`:
///
/// `min  p' H p / 2 + g' p + rho t`
/// `s.t. lo - g(y) - t <= a_r p <= hi - g(y) + t` (linearised frame/ZMP rows),
/// `     a_l p <= b_l - a_l y` (linear inequalities, hard), `t >= 0`, `|p|_2 <= radius`.
///
/// One elastic variable for all rows keeps the QP small (Clarabel's time grows with its size)
/// and feasible whatever the linearisation; the merit function is `J + rho max(violation)`.
///
/// The trust region is a ball, one second-order cone (Clarabel solves cone programs, so the
/// subproblem need not be a QP). A box `|p|_inf <= radius`, the classical choice that keeps
/// it one, puts the step on a corner whenever the region binds: most coordinates at `±radius`,
/// the sign of the model's gradient rather than its minimiser's direction, and most of the
/// active rows trust-region bounds. On the human step the ball takes 44 iterations where the
/// box took 78 (and reaches a lower optimum, 39.33 against 40.43).
///
/// Rows far from their bounds are left out of the QP Clarabel solves, and put back when its
/// solution violates them (then it is solved again): a working set of the rows near their
/// bounds and those the last QP found binding, grown until the solution satisfies every row.
/// Each interior-point iteration factors a matrix whose cost grows with the rows times the
/// variables squared, and a gait with torque limits on every joint has hundreds of rows that
/// never bind. Leaving out rows the solution satisfies does not change it (the QP is convex:
/// a solution of the relaxed QP that is feasible for the full one solves the full one), so the
/// step and the multipliers are those of the full QP, the left-out rows' multipliers zero.
pub(super) struct Elastic {
    /// The Clarabel QP of the current working set, and the rows (of `a`) it holds.
    qp: Option<(Vec<usize>, Qp)>,
    /// Per A row: the nonlinear row it linearises and the orientation of its gradient.
    oriented: Vec<(usize, f64)>,
    /// Per inequality row (up to `t >= 0`): for an equality's two oriented rows, the other.
    partner: Vec<Option<usize>>,
    /// Every row: linearised nonlinear rows, linear rows, `t >= 0`, the trust region's cone
    /// `(radius, p)`.
    a: DMatrix<f64>,
    /// Where `a` is structurally non-zero.
    pattern: DMatrix<bool>,
    p: DMatrix<f64>,
    q: DVector<f64>,
    b: DVector<f64>,
    lin_start: usize,
    tr_start: usize,
    /// Whether each linearised or linear row is in the working set.
    working: Vec<bool>,
    /// Whether each had a positive multiplier in the last QP.
    binding: Vec<bool>,
    /// Whether the QP is large enough for the working set.
    use_working_set: bool,
    /// Whether a QP without a kept active set guesses one from the rows at their bounds
    /// (`SqpOptions::guess_active_set`).
    guess_active_set: bool,
    /// The last QP's active rows (of those up to `t >= 0`) and its ball's multiplier over the
    /// radius, when its solution was exact.
    guess: Option<(Vec<bool>, f64)>,
}

/// A row is in the working set when a step this long (on the normalised coefficients, along its
/// gradient) would reach its bound; others join when a solution violates them. With exact
/// (polished) QP solutions the working set changes the cost of a QP, not its solution; over 67
/// human steps (docs/gait-spec.md, section 6) 3e-4 held about 40 rows where 1e-2 held 80, and
/// converged in all of them.
const SCREEN: f64 = 3e-4;

/// A QP without a kept active set guesses it: the rows a step this long (on the normalised
/// coefficients, along its gradient) takes to their bounds. On biped4's atlas (`gaitgen atlas
/// --step-height-tol 0.05`, warm starts guessing) 1e-2 let 995 of about 1540 such QPs go without
/// the interior point, 3e-3 and 3e-2 977 and 941, 3e-4 655, 1e-1 461; the whole atlas took
/// 7.75G instructions at 1e-2 (7.81G and 7.78G at 3e-3 and 3e-2) against 9.79G without a guess.
const GUESS_REACH: f64 = 1e-2;

/// A left-out row within this (relative) of its bound at the solution joins the working set:
/// the round-off of evaluating it.
const ROUNDOFF: f64 = 1e-12;

/// Added to the Hessian's diagonal, so that Clarabel's factorisation stays definite along
/// directions of no curvature.
const REGULARISATION: f64 = 1e-12;

impl Elastic {
    /// The QP of `nlp` in `ny` reduced variables; with more than `working_set_rows` linearised
    /// and linear rows it is solved on a working set.
    pub(super) fn new<M: GaitModel<N>, const N: usize>(
        nlp: &Nlp<'_, M, N>,
        ny: usize,
        opts: &SqpOptions,
    ) -> Elastic {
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
        let mut partner = vec![None; tr_start];
        for r in 1..ne {
            if oriented[r].0 == oriented[r - 1].0 {
                partner[r] = Some(r - 1);
                partner[r - 1] = Some(r);
            }
        }
        let nrow = tr_start + 1 + ny;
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
        // The cone's rows: `radius - 0`, then `0 - (-p_j)`.
        for j in 0..ny {
            a[(tr_start + 1 + j, j)] = -1.0;
        }
        let dense_rows = tr_start - 1;
        let pattern = DMatrix::from_fn(nrow, nvar, |i, j| {
            (i < dense_rows && j < ny) || a[(i, j)] != 0.0
        });
        Elastic {
            qp: None,
            oriented,
            partner,
            a,
            pattern,
            p: DMatrix::zeros(nvar, nvar),
            q: DVector::zeros(nvar),
            b: DVector::zeros(nrow),
            lin_start,
            tr_start,
            working: vec![false; dense_rows],
            binding: vec![false; dense_rows],
            use_working_set: dense_rows > opts.working_set_rows,
            guess_active_set: opts.guess_active_set,
            guess: None,
        }
    }

    /// The QP as the polish reads it, with this trust region.
    fn exact(&self, radius: f64) -> ElasticQp<'_> {
        ElasticQp {
            p: &self.p,
            q: &self.q,
            a: &self.a,
            b: &self.b,
            rows: self.tr_start,
            partner: &self.partner,
            radius,
        }
    }

    /// The rows (up to `t >= 0`, which is held) a step of [`GUESS_REACH`] along their gradient
    /// takes to their bounds: a guess of the active set.
    fn rows_at_bounds(&self, ny: usize) -> Vec<bool> {
        let t_row = self.tr_start - 1;
        (0..self.tr_start)
            .map(|r| r == t_row || self.b[r] <= GUESS_REACH * self.a.row(r).columns(0, ny).norm())
            .collect()
    }

    /// Solves the QP: on the last QP's active set if that gives its solution, by Clarabel on
    /// the working set otherwise, growing it until the solution satisfies every row.
    fn solve_working(&mut self, ny: usize, radius: f64) -> Result<Option<QpSolution>, GaitError> {
        let nrow = self.a.nrows();
        let nvar = self.a.ncols();
        // The last QP's active set, when its solution was exact: successive QPs of a run often
        // share it, and the minimiser on it, checked against every row and sign, is this QP's
        // solution without an interior point. Without one, on a start next to a solution
        // (`guess_active_set`), the rows at their bounds at the current point are most often
        // that solution's active set.
        let guessed =
            (self.guess.is_none() && self.guess_active_set).then(|| (self.rows_at_bounds(ny), 0.0));
        if let Some((active, mu)) = self.guess.as_ref().or(guessed.as_ref()) {
            let predicted =
                self.exact(radius)
                    .solve_on(active.clone(), &DVector::zeros(nvar), *mu, nrow);
            if tracing() {
                let what = if guessed.is_some() { "guessed" } else { "kept" };
                eprintln!("    active set {what}: {}", predicted.is_some());
            }
            if let Some((x, z)) = predicted {
                return Ok(Some(self.finish(x, z, SolverStatus::Solved, radius, true)));
            }
        }
        let candidates = self.working.len();
        // Rows near their bounds, and those the last QP found binding (every row when the
        // working set is off for this QP's size).
        let reach = radius.min(SCREEN);
        for r in 0..candidates {
            self.working[r] = !self.use_working_set
                || self.binding[r]
                || self.b[r] <= self.a.row(r).columns(0, ny).norm() * reach;
        }
        loop {
            let rows: Vec<usize> = (0..candidates)
                .filter(|&r| self.working[r])
                .chain(candidates..nrow)
                .collect();
            if self.qp.as_ref().is_none_or(|(held, _)| *held != rows) {
                let pattern = &self.pattern;
                let qp = Qp::with_ball(
                    nvar,
                    rows.len(),
                    0,
                    ny + 1,
                    |i, j| i < ny && j < ny,
                    |i, j| pattern[(rows[i], j)],
                );
                self.qp = Some((rows.clone(), qp));
            }
            let (_, qp) = self.qp.as_mut().expect("set up above");
            let sol = if rows.len() == nrow {
                qp.solve(&self.p, &self.q, &self.a, &self.b)
            } else {
                let a = DMatrix::from_fn(rows.len(), nvar, |i, j| self.a[(rows[i], j)]);
                let b = DVector::from_fn(rows.len(), |i, _| self.b[rows[i]]);
                qp.solve(&self.p, &self.q, &a, &b)
            }
            .map_err(GaitError::Solver)?;
            if !sol.usable() {
                self.guess = None;
                return Ok(None);
            }
            // The multipliers of every row of `a`, zero off the working set.
            let mut z = DVector::zeros(nrow);
            for (i, &r) in rows.iter().enumerate() {
                z[r] = sol.z[i];
            }
            // The exact minimiser on the rows the interior point holds, checked against every
            // row (those off the working set too): when it passes, it is the whole QP's
            // solution and the working set need not grow.
            let polished = self.exact(radius).polish(&sol.x, &z);
            if tracing() {
                eprintln!("    polished: {}", polished.is_some());
            }
            if let Some((x, z)) = polished {
                return Ok(Some(self.finish(x, z, sol.status, radius, true)));
            }
            let mut grown = false;
            for r in 0..candidates {
                if !self.working[r] {
                    let v = (0..nvar).map(|c| self.a[(r, c)] * sol.x[c]).sum::<f64>();
                    if v > self.b[r] - ROUNDOFF * (1.0 + self.b[r].abs()) {
                        self.working[r] = true;
                        grown = true;
                    }
                }
            }
            if !grown {
                return Ok(Some(self.finish(sol.x, z, sol.status, radius, false)));
            }
        }
    }

    /// Records a QP's solution: the rows it binds (for the next working set and the
    /// correction), and its active set for the next QP when the solution is exact.
    fn finish(
        &mut self,
        x: DVector<f64>,
        z: DVector<f64>,
        status: SolverStatus,
        radius: f64,
        exact: bool,
    ) -> QpSolution {
        let rows = self.binding.len();
        self.binding.copy_from_slice(&binding(z.as_slice())[..rows]);
        let ny = x.len() - 1;
        self.guess = exact.then(|| {
            let mut active: Vec<bool> = (0..self.tr_start).map(|r| z[r] > 0.0).collect();
            active[self.tr_start - 1] |= x[ny] == 0.0;
            (active, z[self.tr_start] / radius)
        });
        QpSolution { x, z, status }
    }

    /// Solves the QP at `y`; with `soc = (g(y + p), p)`, the second-order-correction QP whose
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
        soc: Option<(&[f64], &DVector<f64>)>,
    ) -> Result<Option<Step>, GaitError> {
        let ny = y.len();
        let mut h = e.gauss_newton() * sigma;
        if let Some(c) = curvature {
            h += c * sigma;
        }
        self.p.view_mut((0, 0), (ny, ny)).copy_from(&h);
        for j in 0..ny {
            self.p[(j, j)] += REGULARISATION;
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
                Some((g_trial, p)) => g_trial[k] - (ga * p)[0],
                None => e.g[k],
            };
            self.b[r] = sign * (nlp.rows[k].target - g);
        }
        for (l, (_, al, bl)) in nlp.lin.iter().enumerate() {
            self.b[self.lin_start + l] = bl - al.dot(y);
        }
        self.b[self.tr_start - 1] = 0.0;
        self.b[self.tr_start] = radius;
        let Some(sol) = self.solve_working(ny, radius)? else {
            return Ok(None);
        };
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
