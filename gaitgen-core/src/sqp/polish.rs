//! Polishing an interior-point solution of the elastic QP: the exact minimiser on the active
//! set the interior point identifies.
//!
//! An interior-point method approaches the solution from inside the cones and stops at a
//! tolerance; on the SQP's QPs (a penalty of up to 1e6 against a cost of 1, rows whose
//! gradients differ by orders of magnitude) Clarabel often stops short of it, with residuals of
//! 1e-6 or more. The rows it holds at their bounds are clear well before that: a row whose
//! multiplier exceeds its slack is active. On those rows the QP is an equality-constrained one,
//! solved here by one dense KKT system; the result is the QP's exact solution whenever it
//! passes the first-order conditions of the whole QP (every row satisfied, every multiplier of
//! the right sign), and is discarded otherwise. This is the polishing step of OSQP (Stellato
//! et al., "OSQP: an operator splitting solver for quadratic programs", Math. Prog. Comp.
//! 2020, section 5.2), for an interior point, with the elastic variable and the trust region's
//! ball.

use super::ELASTIC_ZERO;
use nalgebra::{DMatrix, DVector};

/// The elastic QP `min p'Hp/2 + g'p + rho t  s.t.  A (p, t) <= b,  |p|_2 <= radius` as the
/// polish reads it: variables `(p, t)`, `t` last; the inequality rows of `a`, `b` first (any
/// rows after them, the ball's cone, are ignored), the last of them `t >= 0`.
pub(super) struct ElasticQp<'a> {
    pub(super) p: &'a DMatrix<f64>,
    pub(super) q: &'a DVector<f64>,
    pub(super) a: &'a DMatrix<f64>,
    pub(super) b: &'a DVector<f64>,
    /// How many of `a`'s rows are inequalities (`t >= 0` the last).
    pub(super) rows: usize,
    /// Per row, for an equality's two oriented rows, the other one.
    pub(super) partner: &'a [Option<usize>],
    pub(super) radius: f64,
}

/// Relative tolerance of the multipliers' signs and of the ball's radius.
const TOLERANCE: f64 = 1e-9;

/// Relative tolerance of the polished point's rows: round-off, as the working set's test. A
/// looser one lets the polished step violate a row by more than the SQP's iterates do near a
/// solution, and the step's predicted reduction of the merit function turns negative.
const FEASIBLE: f64 = 1e-12;

/// A row is active when its multiplier exceeds its slack this many times (at an interior
/// point near a solution the ratio is large for active rows, small for inactive ones, and near
/// one for degenerate ones, which join if the polished point violates them).
const ACTIVE: f64 = 1e3;

/// Rounds of repairing a guess (rows the minimiser violates join it, rows with multipliers of
/// the wrong sign leave it).
const ROUNDS: usize = 10;

/// Newton iterations on the ball's multiplier before the active set is given up.
const BALL_NEWTON: usize = 8;

/// A held row whose gradient keeps less than this share of its norm once the rows before it
/// are projected out depends on them and leaves the system.
const DEPENDENT: f64 = 1e-6;

/// One row of the KKT system: an inequality of `a`, or an equality (both oriented rows of one,
/// with the elastic variable at zero: one row, a multiplier of either sign).
#[derive(Clone, Copy)]
enum Held {
    Inequality(usize),
    Equality(usize),
}

impl Held {
    /// The row (of an equality, the first of its two).
    fn row(&self) -> usize {
        match *self {
            Held::Inequality(r) | Held::Equality(r) => r,
        }
    }
}

impl ElasticQp<'_> {
    /// The polished primal point and multipliers from the interior point's `x` and `z`
    /// (`z` in Clarabel's layout: one per inequality row, then the ball's cone `(z_0, z_v)`),
    /// or `None` when the active set it gives does not solve the QP.
    pub(super) fn polish(
        &self,
        x: &DVector<f64>,
        z: &DVector<f64>,
    ) -> Option<(DVector<f64>, DVector<f64>)> {
        let ny = x.len() - 1;
        let ax = self.a.rows(0, self.rows) * x;
        let mut active: Vec<bool> = (0..self.rows)
            .map(|r| z[r] > 0.0 && z[r] > ACTIVE * (self.b[r] - ax[r]))
            .collect();
        // An elastic variable at round-off is zero (the SQP's own test): its bound is held, and
        // an equality's two rows are then one.
        let t_row = self.rows - 1;
        active[t_row] |= x[ny] <= ELASTIC_ZERO;
        // The ball binds when its multiplier exceeds its slack; its term in the Lagrangian's
        // gradient is then `mu p` with `mu = z_0 / radius` (complementarity puts `z_v` along
        // `-p`), refined below until `|p| = radius`.
        let z0 = z[self.rows];
        let mu0 = if z0 > self.radius - x.rows(0, ny).norm() {
            z0 / self.radius
        } else {
            0.0
        };
        self.solve_on(active, x, mu0, z.len())
    }

    /// The QP's solution and multipliers (in Clarabel's layout, `len` entries) from a guess of
    /// its active rows (`t >= 0` among them for `t = 0`) and of the ball's multiplier over the
    /// radius, `mu0`; `x` orders dependent rows by their slack there. The guess is repaired for
    /// up to [`ROUNDS`] rounds, a primal-dual active-set step: the rows the minimiser violates
    /// join it, or, when it violates none, the rows whose multipliers have the wrong sign leave
    /// it (the ball joins through its multiplier, from zero, when the minimiser leaves it).
    /// `None` if no round gives the QP's solution, or a dependent row left out of the system is
    /// violated.
    pub(super) fn solve_on(
        &self,
        mut active: Vec<bool>,
        x: &DVector<f64>,
        mu0: f64,
        len: usize,
    ) -> Option<(DVector<f64>, DVector<f64>)> {
        let ny = x.len() - 1;
        let slack = self.b.rows(0, self.rows) - self.a.rows(0, self.rows) * x;
        let mut mu = mu0;
        for _ in 0..ROUNDS {
            let (xp, held, lambda, mu_p) = self.solve_active(&active, &slack, ny, mu)?;
            mu = mu_p;
            let axp = self.a.rows(0, self.rows) * &xp;
            // Every row (those left out of the system as dependent too), to the round-off of
            // evaluating it.
            let violated: Vec<usize> = (0..self.rows)
                .filter(|&r| {
                    axp[r] > self.b[r] && {
                        let size: f64 = (0..xp.len()).map(|c| (self.a[(r, c)] * xp[c]).abs()).sum();
                        axp[r] > self.b[r] + FEASIBLE * (1.0 + self.b[r].abs() + size)
                    }
                })
                .collect();
            if violated.iter().any(|&r| active[r]) {
                return None;
            }
            if !violated.is_empty() {
                for r in violated {
                    active[r] = true;
                }
                continue;
            }
            match self.multipliers(&xp, &held, &lambda, mu, len) {
                Ok(solution) => return Some(solution),
                Err(wrong) => {
                    for r in wrong {
                        active[r] = false;
                    }
                }
            }
        }
        None
    }

    /// The minimiser on the rows `active` hold at their bounds, with the ball's multiplier
    /// (from `mu0`, made exact); the rows of the system and their multipliers. `slack` (per
    /// row, at the guess's point) orders dependent rows. By the null-space method, or where
    /// it declines, by the LU of the whole KKT system.
    #[allow(clippy::type_complexity)]
    fn solve_active(
        &self,
        active: &[bool],
        slack: &DVector<f64>,
        ny: usize,
        mu0: f64,
    ) -> Option<(DVector<f64>, Vec<Held>, DVector<f64>, f64)> {
        // With `t >= 0` held, `t = 0` and leaves the system.
        let n = if active[self.rows - 1] { ny } else { ny + 1 };
        let held = self.held(active, slack, n);
        let (xp, lambda, mu) = self
            .solve_null_space(&held, n, ny, mu0)
            .or_else(|| self.solve_kkt(&held, n, ny, mu0))?;
        Some((xp, held, lambda, mu))
    }

    /// The minimiser on the `held` rows (on the first `n` columns) by the LU of the whole KKT
    /// system, with the ball's multiplier (from `mu0`, made exact), and the held rows'
    /// multipliers: what decides where the null-space method declines.
    fn solve_kkt(
        &self,
        held: &[Held],
        n: usize,
        ny: usize,
        mu0: f64,
    ) -> Option<(DVector<f64>, DVector<f64>, f64)> {
        let (kkt, rhs) = self.system(held, n);
        let m = held.len();
        // One solve when the ball does not bind; when it does (or the minimiser leaves it),
        // Newton on its multiplier until `|p| = radius`.
        let mut mu = mu0;
        for _ in 0..BALL_NEWTON {
            let mut k = kkt.clone();
            for j in 0..ny {
                k[(j, j)] += mu;
            }
            let (sol, lu) = solve_refined(&k, &rhs)?;
            let p = sol.rows(0, ny);
            if self.on_ball(mu, p.norm()) {
                let mut xp = DVector::zeros(ny + 1);
                xp.rows_mut(0, n).copy_from(&sol.rows(0, n));
                return Some((xp, sol.rows(n, m).into_owned(), mu));
            }
            // `d p / d mu` from the same factorisation: `K (dp, dlambda) = (-p, 0)`.
            let mut dr = DVector::zeros(n + m);
            dr.rows_mut(0, ny).copy_from(&(-p));
            let dp = lu.solve(&dr)?;
            mu = self.ball_newton(mu, &p.into_owned(), &dp.rows(0, ny).into_owned())?;
        }
        None
    }

    /// The minimiser on the `held` rows by the null-space method, with the ball's multiplier
    /// (from `mu0`, made exact), and the held rows' multipliers; `None` where the reduced
    /// Hessian is not positive definite or the result does not solve the KKT system to
    /// round-off (the LU of the whole system then decides).
    ///
    /// With `A' = [Y Z] [R; 0]` (QR), `x = Y R'^-1 b + Z w` meets the held rows `A x = b`,
    /// and `w` minimises the model on their null space: `(Z'PZ + mu Z'EZ) w = -Z'(P x0 + q +
    /// mu E x0)`, `E` keeping the step's coordinates (not `t`). The QR and `Z'PZ` are computed
    /// once; each Newton step on the ball's multiplier factors only the reduced Hessian (14-19
    /// unknowns on the human step, against the whole system's 42-46, whose LU at every Newton
    /// step took most of the polish). The multipliers are `R^-1 Y'` of the Lagrangian's
    /// remaining gradient.
    fn solve_null_space(
        &self,
        held: &[Held],
        n: usize,
        ny: usize,
        mu0: f64,
    ) -> Option<(DVector<f64>, DVector<f64>, f64)> {
        let m = held.len();
        if m >= n {
            return None;
        }
        // `[A' 0]` (n x n): its QR's Q holds `Y` (m columns) and `Z` (the rest).
        let mut at = DMatrix::zeros(n, n);
        for (i, h) in held.iter().enumerate() {
            for c in 0..n {
                at[(c, i)] = self.a[(h.row(), c)];
            }
        }
        let a_t = at.columns(0, m).into_owned();
        let qr = at.qr();
        let (q, r) = (qr.q(), qr.r());
        let r1 = r.view((0, 0), (m, m)).into_owned();
        let (y, z) = (q.columns(0, m), q.columns(m, n - m));
        let b = DVector::from_fn(m, |i, _| self.b[held[i].row()]);
        let u = r1.tr_solve_upper_triangular(&b)?;
        let x0 = y * u;
        let p = self.p.view((0, 0), (n, n));
        let q_n = self.q.rows(0, n);
        let hr = z.tr_mul(&(p * z));
        let gr = z.tr_mul(&(p * &x0 + q_n));
        // `E x` keeps the step's `ny` coordinates.
        let e = |v: &DVector<f64>| {
            let mut v = v.clone();
            v.rows_mut(ny, n - ny).fill(0.0);
            v
        };
        let zez = z.tr_mul(&z.rows(0, ny).into_owned().insert_rows(ny, n - ny, 0.0));
        let zex0 = z.tr_mul(&e(&x0));
        let largest = p.amax().max(1.0);
        let mut mu = mu0;
        for _ in 0..BALL_NEWTON {
            let g = &hr + &zez * mu;
            let chol = g.cholesky()?;
            let w = chol.solve(&-(&gr + &zex0 * mu));
            let x = &x0 + z * w;
            let step = x.rows(0, ny).into_owned();
            if self.on_ball(mu, step.norm()) {
                // `A' lambda = -(P x + q + mu E x)`, checked with the rows, to round-off.
                let gradient = p * &x + q_n + e(&x) * mu;
                let lambda = r1.solve_upper_triangular(&(-y.tr_mul(&gradient)))?;
                let residual = &gradient + &a_t * &lambda;
                let feasible = (a_t.tr_mul(&x) - &b).amax();
                let size = largest * x.amax() + q_n.amax() + b.amax();
                let exact = residual.amax() <= 1e-9 * (size + largest * lambda.amax())
                    && feasible <= 1e-9 * (size + 1.0);
                if !(exact && lambda.iter().chain(x.iter()).all(|v| v.is_finite())) {
                    return None;
                }
                let mut xp = DVector::zeros(ny + 1);
                xp.rows_mut(0, n).copy_from(&x);
                return Some((xp, lambda, mu));
            }
            // `d w / d mu = -G^-1 Z'E x`.
            let dw = chol.solve(&-z.tr_mul(&e(&x)));
            mu = self.ball_newton(mu, &step, &(z * dw).rows(0, ny).into_owned())?;
        }
        None
    }

    /// Whether a minimiser whose step has length `length` at the ball's multiplier `mu` is
    /// the QP's: inside the ball with `mu = 0`, or on it.
    fn on_ball(&self, mu: f64, length: f64) -> bool {
        (mu == 0.0 && length <= self.radius)
            || (mu > 0.0 && (length - self.radius).abs() <= TOLERANCE * self.radius)
    }

    /// The ball's next multiplier from `mu`, its step `p` and `dp = d p / d mu`: Newton on
    /// `1/radius - 1/|p(mu)|` (Moré and Sorensen's secular equation); `None` where its slope
    /// is not negative.
    fn ball_newton(&self, mu: f64, p: &DVector<f64>, dp: &DVector<f64>) -> Option<f64> {
        let length = p.norm();
        let slope = p.dot(dp) / length.powi(3);
        if slope >= 0.0 || !slope.is_finite() {
            return None;
        }
        Some((mu - (1.0 / self.radius - 1.0 / length) / slope).max(0.0))
    }

    /// The rows `active` holds at their bounds that enter the system on the first `n` columns:
    /// those whose gradients are independent of the ones before them, ordered so that what
    /// gives way is an inequality, of two the one of larger `slack` (per row, at the guess's
    /// point).
    fn held(&self, active: &[bool], slack: &DVector<f64>, n: usize) -> Vec<Held> {
        let t_row = self.rows - 1;
        // With `t >= 0` held, `t = 0` and leaves the system; an equality's two rows are then
        // one (they are each other's negatives), with a multiplier of either sign.
        let t_zero = active[t_row];
        let mut held = Vec::new();
        for r in 0..t_row {
            match self.partner[r] {
                // At `t = 0` both rows of an equality are at their bounds when either is: the
                // first of the two stands for both.
                Some(o) if t_zero => {
                    if r < o && (active[r] || active[o]) {
                        held.push(Held::Equality(r));
                    }
                }
                _ => {
                    if active[r] {
                        held.push(Held::Inequality(r));
                    }
                }
            }
        }
        // Rows whose gradients depend on those before them are left out with a zero
        // multiplier: the same frame's height held by an equality at the step's end and by an
        // inequality on the grid, the mirror's twelve end-pose equalities of rank six. Their
        // bounds must then follow from the others' (`polish` checks every row). Equalities go
        // first, so that an inequality is what gives way; among inequalities the smallest
        // slack at the interior point first, so that of two rows with one gradient the tighter
        // stays (an end-pose row and its mirror image, whose linearisations agree only to
        // second order).
        let order = |h: &Held| match *h {
            Held::Equality(_) => f64::NEG_INFINITY,
            Held::Inequality(r) => slack[r],
        };
        held.sort_by(|a, b| order(a).total_cmp(&order(b)));
        let mut basis: Vec<DVector<f64>> = Vec::new();
        held.retain(|h| {
            let row = self.a.row(h.row()).columns(0, n).transpose();
            let mut v = row.clone();
            for u in &basis {
                let c = u.dot(&v);
                v.axpy(-c, u, 1.0);
            }
            let independent = v.norm() > DEPENDENT * row.norm();
            if independent {
                basis.push(v.normalize());
            }
            independent
        });
        held
    }

    /// The KKT system `[P A'; A 0] (x, lambda) = (-q, b)` on the first `n` columns with the
    /// `held` rows.
    fn system(&self, held: &[Held], n: usize) -> (DMatrix<f64>, DVector<f64>) {
        let m = held.len();
        let mut kkt = DMatrix::zeros(n + m, n + m);
        kkt.view_mut((0, 0), (n, n))
            .copy_from(&self.p.view((0, 0), (n, n)));
        for (i, h) in held.iter().enumerate() {
            let r = h.row();
            for c in 0..n {
                kkt[(n + i, c)] = self.a[(r, c)];
                kkt[(c, n + i)] = self.a[(r, c)];
            }
        }
        let mut rhs = DVector::zeros(n + m);
        rhs.rows_mut(0, n).copy_from(&(-self.q.rows(0, n)));
        for (i, h) in held.iter().enumerate() {
            rhs[n + i] = self.b[h.row()];
        }
        (kkt, rhs)
    }

    /// The multipliers in Clarabel's layout, if they satisfy the QP's sign conditions
    /// (inequalities and `t >= 0` non-negative); otherwise the rows whose sign is wrong.
    fn multipliers(
        &self,
        xp: &DVector<f64>,
        held: &[Held],
        lambda: &DVector<f64>,
        mu: f64,
        len: usize,
    ) -> Result<(DVector<f64>, DVector<f64>), Vec<usize>> {
        let ny = xp.len() - 1;
        let t_row = self.rows - 1;
        let mut wrong = Vec::new();
        let largest = lambda.amax().max(mu * self.radius).max(1.0);
        let mut zp = DVector::zeros(len);
        for (h, &l) in held.iter().zip(lambda.iter()) {
            match *h {
                Held::Inequality(r) => {
                    if l < -TOLERANCE * largest {
                        wrong.push(r);
                    }
                    zp[r] = l.max(0.0);
                }
                Held::Equality(r) => {
                    let o = self.partner[r].expect("an equality has two rows");
                    zp[r] = l.max(0.0);
                    zp[o] = (-l).max(0.0);
                }
            }
        }
        // `t`'s own condition: `rho + sum_r z_r a_(r,t) - z_t = 0` (the `t >= 0` row's
        // coefficient is -1), so `z_t = rho + sum_r z_r a_(r,t)` must be non-negative; with
        // `t > 0` it is the held rows' condition and comes out zero.
        let zt = self.q[ny] + (0..t_row).map(|r| zp[r] * self.a[(r, ny)]).sum::<f64>();
        if xp[ny] == 0.0 {
            if zt < -TOLERANCE * largest {
                wrong.push(t_row);
            }
            zp[t_row] = zt.max(0.0);
        }
        zp[self.rows] = mu * self.radius;
        for j in 0..ny {
            zp[self.rows + 1 + j] = -mu * xp[j];
        }
        if !wrong.is_empty() {
            return Err(wrong);
        }
        Ok((xp.clone(), zp))
    }
}

/// `k x = rhs` by LU, regularised by `1e-14` of `k`'s largest entry (active rows can be
/// dependent) and refined three times against `k` itself; with the factorisation. `None`
/// unless the refined solution solves `k` itself to round-off.
fn solve_refined(
    k: &DMatrix<f64>,
    rhs: &DVector<f64>,
) -> Option<(
    DVector<f64>,
    nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
)> {
    let largest = k.amax();
    let scale = largest.max(1.0);
    let mut regularised = k.clone();
    for i in 0..k.nrows() {
        regularised[(i, i)] += 1e-14 * scale;
    }
    let lu = regularised.lu();
    let mut sol = lu.solve(rhs)?;
    for _ in 0..3 {
        let residual = rhs - k * &sol;
        sol += lu.solve(&residual)?;
    }
    // A singular `k` (a guess's rows leaving `P` singular on their null space) has no exact
    // solution: the regularised one is not a KKT point.
    let size = largest * sol.amax() + rhs.amax();
    let exact = (rhs - k * &sol).amax() <= 1e-9 * size;
    (exact && sol.iter().all(|v| v.is_finite())).then_some((sol, lu))
}

#[cfg(test)]
mod tests {
    use super::{ElasticQp, Held};
    use nalgebra::{dmatrix, dvector, DMatrix, DVector};

    /// `min |p|^2/2 - p_0 - p_1 + rho t` on the rows of `a`, `b` (the last `-t <= 0`), with the
    /// ball `|p| <= radius`; `p` has two coordinates.
    fn polished(
        q: [f64; 2],
        rows: DMatrix<f64>,
        b: DVector<f64>,
        partner: &[Option<usize>],
        radius: f64,
        x: DVector<f64>,
        z: DVector<f64>,
    ) -> Option<(DVector<f64>, DVector<f64>)> {
        let p = dmatrix![1.0, 0.0, 0.0; 0.0, 1.0, 0.0; 0.0, 0.0, 0.0];
        let q = dvector![q[0], q[1], 10.0];
        let qp = ElasticQp {
            p: &p,
            q: &q,
            a: &rows,
            b: &b,
            rows: rows.nrows(),
            partner,
            radius,
        };
        qp.polish(&x, &z)
    }

    /// `f` of a QP of five step coordinates and `t`, with a dense positive definite `P`, three
    /// rows (the last two with `t`'s coefficient) and `t >= 0`, the ball of radius `radius`.
    fn on_five<R>(radius: f64, f: impl FnOnce(&ElasticQp<'_>) -> R) -> R {
        let l = DMatrix::from_fn(5, 5, |i, j| {
            if j <= i {
                1.0 + ((3 * i + 7 * j) % 5) as f64 / 4.0
            } else {
                0.0
            }
        });
        let mut p = DMatrix::zeros(6, 6);
        p.view_mut((0, 0), (5, 5)).copy_from(&(&l * l.transpose()));
        let q = dvector![-3.0, 1.0, -2.0, 0.5, 4.0, 10.0];
        let a = dmatrix![
            1.0, 2.0, 0.0, -1.0, 0.5, 0.0;
            0.0, 1.0, 1.0, 3.0, -2.0, -1.0;
            1.0, 0.0, 0.0, 0.0, 1.0, -1.0;
            0.0, 0.0, 0.0, 0.0, 0.0, -1.0
        ];
        let b = dvector![0.3, -0.2, 0.1, 0.0];
        f(&ElasticQp {
            p: &p,
            q: &q,
            a: &a,
            b: &b,
            rows: 4,
            partner: &[None; 4],
            radius,
        })
    }

    /// The null-space method's minimiser and multipliers equal those of the LU of the whole
    /// KKT system (the one it stands in for) to round-off: with the ball binding (Newton on
    /// its multiplier from zero and from a guess) and not, with `t` held at zero and with `t`
    /// in the system (fixed by a row with the step, so the ball's term leaves it out).
    #[test]
    fn the_null_space_method_agrees_with_the_whole_kkt_system() {
        let cases = [(0.2, 0.0), (0.2, 3.0), (1e3, 0.0)];
        let systems = [(vec![0, 1], 5), (vec![0, 1, 2], 6)];
        for ((radius, mu0), (rows, n)) in cases
            .iter()
            .flat_map(|c| systems.iter().map(move |s| (c, s)))
        {
            let held: Vec<Held> = rows.iter().map(|&r| Held::Inequality(r)).collect();
            let ((xn, ln, mun), (xk, lk, muk)) = on_five(*radius, |qp| {
                (
                    qp.solve_null_space(&held, *n, 5, *mu0).expect("null space"),
                    qp.solve_kkt(&held, *n, 5, *mu0).expect("whole system"),
                )
            });
            assert!((&xn - &xk).amax() <= 1e-12 * xk.amax(), "{xn} {xk}");
            assert!((&ln - &lk).amax() <= 1e-12 * lk.amax(), "{ln} {lk}");
            assert!((mun - muk).abs() <= 1e-10 * muk.max(1.0), "{mun} {muk}");
            if *radius < 1.0 {
                assert!(mun > 0.0 && (xn.rows(0, 5).norm() - radius).abs() <= 1e-9 * radius);
            } else {
                assert_eq!(mun, 0.0);
            }
        }
    }

    /// Where `t` is free and no held row fixes it, the reduced Hessian is singular along it:
    /// the null-space method declines and leaves the QP to the whole system.
    #[test]
    fn a_singular_reduced_hessian_is_declined() {
        let declined = on_five(10.0, |qp| {
            qp.solve_null_space(&[Held::Inequality(0)], 6, 5, 0.0)
                .is_none()
        });
        assert!(declined);
    }

    /// `p_0 <= 0.5` binds: the solution is `p = (0.5, 1)`, `t = 0`, with multiplier 0.5 on the
    /// row and `rho - 0.5` on `t >= 0`. From a point 1e-5 off (where an interior point stops),
    /// the polish lands on it to round-off.
    #[test]
    fn an_interior_point_is_polished_onto_its_active_set() {
        let a = dmatrix![1.0, 0.0, -1.0; 0.0, 0.0, -1.0];
        let (x, z) = (
            dvector![0.5 - 1e-5, 1.0 + 1e-5, 1e-10],
            dvector![0.5 + 1e-5, 9.5, 1e-6, 0.0, 0.0],
        );
        let (xp, zp) = polished(
            [-1.0, -1.0],
            a,
            dvector![0.5, 0.0],
            &[None, None],
            10.0,
            x,
            z,
        )
        .expect("a polished point");
        assert_eq!(xp, dvector![0.5, 1.0, 0.0]);
        assert!(
            (zp[0] - 0.5).abs() <= 1e-15 && (zp[1] - 9.5).abs() <= 1e-14,
            "{zp}"
        );
        assert_eq!(zp[2], 0.0);
    }

    /// The last QP's active set (the row and `t >= 0`) as a guess, with no interior point:
    /// the minimiser on it is the QP's solution; a guess that leaves a row out which the
    /// solution needs is completed from the rows the minimiser violates.
    #[test]
    fn a_guessed_active_set_solves_the_qp() {
        let a = dmatrix![1.0, 0.0, -1.0; 0.0, 1.0, -1.0; 0.0, 0.0, -1.0];
        let b = dvector![0.5, 2.0, 0.0];
        let (p, q) = (
            dmatrix![1.0, 0.0, 0.0; 0.0, 1.0, 0.0; 0.0, 0.0, 0.0],
            dvector![-1.0, -1.0, 10.0],
        );
        let qp = ElasticQp {
            p: &p,
            q: &q,
            a: &a,
            b: &b,
            rows: 3,
            partner: &[None, None, None],
            radius: 10.0,
        };
        let zero = DVector::zeros(3);
        for guess in [vec![true, false, true], vec![false, false, true]] {
            let (xp, zp) = qp
                .solve_on(guess, &zero, 0.0, 6)
                .expect("the QP's solution");
            assert_eq!(xp, dvector![0.5, 1.0, 0.0]);
            assert!((zp[0] - 0.5).abs() <= 1e-15 && zp[1] == 0.0, "{zp}");
        }
    }

    /// The equality `p_0 = 0.3` as its two oriented rows: the interior point spreads the
    /// multiplier over both (0.8 and 0.1); the polish gives the one multiplier, 0.7, to the
    /// row it binds.
    #[test]
    fn an_equality_gets_one_multiplier() {
        let a = dmatrix![1.0, 0.0, -1.0; -1.0, 0.0, -1.0; 0.0, 0.0, -1.0];
        let b = dvector![0.3, -0.3, 0.0];
        let (x, z) = (
            dvector![0.3 + 1e-6, 1.0, 1e-10],
            dvector![0.8, 0.1, 9.1, 0.0, 0.0, 0.0],
        );
        let partner = [Some(1), Some(0), None];
        let (xp, zp) =
            polished([-1.0, -1.0], a, b, &partner, 10.0, x, z).expect("a polished point");
        assert!((&xp - dvector![0.3, 1.0, 0.0]).amax() <= 1e-15, "{xp}");
        assert!((zp[0] - 0.7).abs() <= 1e-15 && zp[1] == 0.0, "{zp}");
        assert!((zp[2] - 9.3).abs() <= 1e-14, "{zp}");
    }

    /// A frame bounded twice at one instant (`p_0 <= 0.5` and `p_0 <= 0.6`, one gradient), both
    /// active by the interior point's multipliers: the tighter row stays, the other's
    /// multiplier is zero.
    #[test]
    fn of_two_rows_with_one_gradient_the_tighter_stays() {
        let a = dmatrix![1.0, 0.0, -1.0; 1.0, 0.0, -1.0; 0.0, 0.0, -1.0];
        let b = dvector![0.6, 0.5, 0.0];
        let (x, z) = (
            dvector![0.5 - 1e-7, 1.0, 1e-10],
            dvector![200.0, 0.5, 9.5, 0.0, 0.0, 0.0],
        );
        let (xp, zp) = polished([-1.0, -1.0], a, b, &[None, None, None], 10.0, x, z)
            .expect("a polished point");
        assert!((&xp - dvector![0.5, 1.0, 0.0]).amax() <= 1e-15, "{xp}");
        assert!(zp[0] == 0.0 && (zp[1] - 0.5).abs() <= 1e-15, "{zp}");
    }

    /// The ball binding, `min |p|^2/2 - 2 p_0 - 2 p_1` in `|p| <= 1`: the minimiser is
    /// `(1, 1) / sqrt 2` with the ball's multiplier `mu = 2 sqrt 2 - 1`; from the interior
    /// point's estimate 2.0 Newton on the secular equation finds it.
    #[test]
    fn the_ball_multiplier_is_made_exact() {
        let a = dmatrix![0.0, 0.0, -1.0];
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let (x, z) = (
            dvector![h - 1e-6, h - 1e-6, 0.0],
            dvector![10.0, 2.0, -1.4, -1.4],
        );
        let (xp, zp) =
            polished([-2.0, -2.0], a, dvector![0.0], &[None], 1.0, x, z).expect("a polished point");
        assert!((&xp - dvector![h, h, 0.0]).amax() <= 1e-15, "{xp}");
        let mu = 2.0 * std::f64::consts::SQRT_2 - 1.0;
        assert!((zp[1] - mu).abs() <= 1e-12, "{zp}");
    }

    /// An active set that is wrong: the interior point's multiplier on `p_0 >= 0.5`, which the
    /// minimiser `p_0 = 1` leaves inactive (held, its multiplier comes out -0.5). The row is
    /// let go and the minimiser on the rest, `p = (1, 1)`, is the solution. Without the row, in a
    /// ball of radius 0.5 that the interior point found inactive, the ball joins:
    /// `p = (1, 1) / (2 sqrt 2)`.
    #[test]
    fn a_wrong_active_set_is_corrected() {
        let a = dmatrix![-1.0, 0.0, -1.0; 0.0, 0.0, -1.0];
        let (x, z) = (dvector![0.5, 1.0, 0.0], dvector![1.0, 9.0, 0.0, 0.0, 0.0]);
        let b = dvector![-0.5, 0.0];
        let (xp, zp) =
            polished([-1.0, -1.0], a, b, &[None, None], 10.0, x, z).expect("the QP's solution");
        assert!((&xp - dvector![1.0, 1.0, 0.0]).amax() <= 1e-15, "{xp}");
        assert!(zp[0] == 0.0 && (zp[1] - 10.0).abs() <= 1e-14, "{zp}");
        let (x, z) = (dvector![0.1, 0.1, 0.0], dvector![10.0, 0.0, 0.0, 0.0]);
        let (xp, zp) = polished(
            [-1.0, -1.0],
            dmatrix![0.0, 0.0, -1.0],
            dvector![0.0],
            &[None],
            0.5,
            x,
            z,
        )
        .expect("the QP's solution");
        // On the ball to Newton's tolerance (1e-9 of the radius).
        let h = 0.25 * std::f64::consts::SQRT_2;
        assert!((&xp - dvector![h, h, 0.0]).amax() <= 1e-9 * 0.5, "{xp}");
        // Stationarity: `p - (1, 1) + mu p = 0`, so `mu = 1 / h - 1`.
        assert!((zp[1] / 0.5 - (1.0 / h - 1.0)).abs() <= 1e-8, "{zp}");
    }

    /// A guess whose system is singular (no curvature, `min -p_0 - p_1 + rho t` with only
    /// `t >= 0` held and no estimate of the ball's multiplier) has no minimiser on it: the
    /// regularised solve's answer is refused, not returned.
    #[test]
    fn a_singular_guess_is_refused() {
        let (p, q) = (DMatrix::zeros(3, 3), dvector![-1.0, -1.0, 10.0]);
        let (a, b) = (dmatrix![0.0, 0.0, -1.0], dvector![0.0]);
        let qp = ElasticQp {
            p: &p,
            q: &q,
            a: &a,
            b: &b,
            rows: 1,
            partner: &[None],
            radius: 1.0,
        };
        assert!(qp
            .solve_on(vec![true], &DVector::zeros(3), 0.0, 5)
            .is_none());
    }
}
