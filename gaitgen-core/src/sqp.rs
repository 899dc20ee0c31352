//! Sequential quadratic programming on Clarabel: Fletcher's S-l1-QP with a trust region.
//!
//! Variables are the polynomial coefficients in normalised time `s = t / T` (so that every
//! variable is an angle, well scaled). Linear equalities (joint constraints such as
//! `theta_1 = -theta_2`, eq 28) are eliminated once through a null-space basis `x = x_p + Z y`,
//! which also removes their redundancy (eleven grid samples of a cubic identity have rank four);
//! linear inequalities stay hard rows of every QP and hold exactly from the (projected) start on.
//!
//! Each iteration linearises the frame, ZMP and torque constraints and solves one convex QP:
//! the Gauss-Newton model of the cost (eq 20 is a weighted sum of squared torques, so
//! `H = 2 J_r' J_r` is positive semidefinite by construction), the linearised constraints made
//! elastic with l1 penalty slacks (so the QP is always feasible, even when the linearisation is
//! not), and a box trust region. Steps are accepted on the l1 merit function
//! `phi = J + rho * sum(violations)` by the ratio of actual to predicted reduction; the penalty
//! `rho` grows while the QP keeps it binding. Iterations stop on the KKT residual, not on a count.

use crate::model::GaitModel;
use crate::problem::{Bound, GaitProblem, Quantity};
use crate::qp::Qp;
use crate::rng::SplitMix64;
use crate::trajectory::Trajectory;
use clarabel::solver::SolverStatus;
use nalgebra::{DMatrix, DVector};
use std::fmt;

/// A multiplier counts as binding above this fraction of the largest one.
const BINDING: f64 = 1e-9;

/// Largest penalty on the constraint violation, against the cost scaled to O(1).
const RHO_MAX: f64 = 1e6;

/// Settings of the SQP.
#[derive(Clone, Debug, PartialEq)]
pub struct SqpOptions {
    /// Iteration limit per start (a safeguard: convergence is judged by the KKT residual).
    pub max_iterations: usize,
    /// Tolerance on the relative KKT residual (stationarity and complementarity).
    pub kkt_tolerance: f64,
    /// Tolerance on the constraint violation (m or rad).
    pub feasibility_tolerance: f64,
    /// Initial trust-region radius (rad, on the normalised coefficients).
    pub initial_radius: f64,
    /// Number of starts: the first is the problem's initial guess, the others are seeded
    /// perturbations of it.
    pub starts: usize,
    /// Seed of the perturbations.
    pub seed: u64,
    /// Size of the perturbations (rad, on each normalised coefficient).
    pub perturbation: f64,
}

impl Default for SqpOptions {
    fn default() -> Self {
        SqpOptions {
            max_iterations: 200,
            kkt_tolerance: 1e-6,
            feasibility_tolerance: 1e-8,
            initial_radius: 0.5,
            starts: 1,
            seed: 1,
            perturbation: 0.15,
        }
    }
}

/// Why a gait could not be generated.
#[derive(Clone, Debug, PartialEq)]
pub enum GaitError {
    /// The problem's data are invalid (a negative duration, a NaN, an unknown frame...).
    InvalidProblem(String),
    /// No start reached a point satisfying the constraints: the worst-violated one, by how much.
    Infeasible {
        /// Name of the constraint (with its time for grid constraints).
        constraint: String,
        /// Its violation at the best point found (m or rad).
        violation: f64,
    },
    /// The QP solver failed in a way the SQP cannot recover from.
    Solver(String),
}

impl fmt::Display for GaitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GaitError::InvalidProblem(m) => write!(f, "invalid gait problem: {m}"),
            GaitError::Infeasible {
                constraint,
                violation,
            } => write!(
                f,
                "no feasible gait: constraint `{constraint}` is violated by {violation:.6}"
            ),
            GaitError::Solver(m) => write!(f, "QP solver failure: {m}"),
        }
    }
}

impl std::error::Error for GaitError {}

/// What one start of the multi-start reached.
#[derive(Clone, Debug, PartialEq)]
pub struct StartReport {
    /// Cost J at its final point.
    pub cost: f64,
    /// Largest constraint violation there.
    pub max_violation: f64,
    /// Whether it met the KKT and feasibility tolerances.
    pub converged: bool,
    /// SQP iterations (QP solves).
    pub iterations: usize,
}

/// An optimal gait.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitSolution<const N: usize> {
    /// The joint trajectories (coefficients in powers of t in seconds).
    pub trajectory: Trajectory<N>,
    /// The cost J (eq 20) with the problem's quadrature.
    pub cost: f64,
    /// SQP iterations of the returned start.
    pub iterations: usize,
    /// QP solves over all starts.
    pub qp_solves: usize,
    /// Whether the returned start met the tolerances.
    pub converged: bool,
    /// Relative KKT residual at the returned point: the residual of multipliers that certify
    /// it (the QP's, or the least-squares ones on the active set), an upper bound on the least
    /// residual over all sign-feasible multipliers.
    pub kkt_residual: f64,
    /// Largest constraint violation at the returned point.
    pub max_violation: f64,
    /// Every start, in order.
    pub starts: Vec<StartReport>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Sense {
    Eq,
    Le,
    Ge,
}

/// One scalar constraint at one time.
#[derive(Clone, Debug)]
struct Row {
    name: String,
    quantity: Quantity,
    t: f64,
    sense: Sense,
    target: f64,
}

impl Row {
    fn violation(&self, v: f64) -> f64 {
        match self.sense {
            Sense::Eq => (v - self.target).abs(),
            Sense::Le => (v - self.target).max(0.0),
            Sense::Ge => (self.target - v).max(0.0),
        }
    }
}

/// The problem in reduced variables.
struct Nlp<'a, M, const N: usize> {
    model: &'a M,
    problem: &'a GaitProblem<N>,
    /// Coefficients per joint.
    d1: usize,
    /// `x = xp + Z y`.
    xp: DVector<f64>,
    z: DMatrix<f64>,
    /// Linear inequalities `a y <= b` (reduced), with names.
    lin: Vec<(String, DVector<f64>, f64)>,
    /// Nonlinear rows.
    rows: Vec<Row>,
    /// Every linear row in full coefficient space: name, gradient, sense, target.
    lin_full: Vec<(String, DVector<f64>, Sense, f64)>,
    /// Quadrature weights.
    weights: Vec<f64>,
    /// The basis at each node and at each nonlinear row's time.
    node_basis: Vec<Vec<[f64; 3]>>,
    row_basis: Vec<Vec<[f64; 3]>>,
    /// The same, chained through `Z`: `d (q, qd, qdd) / dy` (3N x ny) at each node and row.
    node_dy: Vec<DMatrix<f64>>,
    row_dy: Vec<DMatrix<f64>>,
}

/// Which coordinates a Jacobian is taken in: the full coefficients `x`, or the reduced `y`
/// of `x = xp + Z y`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Space {
    Full,
    Reduced,
}

/// A quadrature node, or the time of a nonlinear row.
#[derive(Clone, Copy, Debug, PartialEq)]
enum At {
    Node(usize),
    Row(usize),
}

/// Values and Jacobians at one point.
struct EvalX {
    r: DVector<f64>,
    jx: DMatrix<f64>,
    g: Vec<f64>,
    gx: DMatrix<f64>,
}

/// Values (and derivatives) at one point.
#[derive(Clone, Debug)]
struct Eval {
    cost: f64,
    /// Residuals `sqrt(W_m w_i) tau_i(t_m)` and their Jacobian (reduced).
    r: DVector<f64>,
    jr: DMatrix<f64>,
    /// Nonlinear row values and gradients (reduced).
    g: Vec<f64>,
    ga: DMatrix<f64>,
    /// Largest violation, and the worst row.
    max_viol: f64,
    worst: usize,
}

impl Eval {
    /// The cost's gradient `2 Jr' r`.
    fn cost_gradient(&self) -> DVector<f64> {
        self.jr.transpose() * &self.r * 2.0
    }

    /// The cost's Gauss-Newton Hessian `2 Jr' Jr`.
    fn gauss_newton(&self) -> DMatrix<f64> {
        self.jr.transpose() * &self.jr * 2.0
    }
}

impl<'a, M: GaitModel<N>, const N: usize> Nlp<'a, M, N> {
    fn new(model: &'a M, problem: &'a GaitProblem<N>) -> Result<Self, GaitError> {
        problem
            .validate(M::FRAME_NAMES.len())
            .map_err(GaitError::InvalidProblem)?;
        let d1 = problem.degree + 1;
        let nx = N * d1;
        let mut rows = Vec::new();
        let mut lin_full = Vec::new();
        let mut lin_eq: Vec<(String, DVector<f64>, f64)> = Vec::new();
        let mut lin_le: Vec<(String, DVector<f64>, f64)> = Vec::new();
        for c in &problem.constraints {
            let times = problem.times(c.when);
            let many = times.len() > 1;
            for &t in &times {
                let name = if many {
                    format!("{} at t = {:+.4} s", c.name, t)
                } else {
                    c.name.clone()
                };
                let senses: Vec<(Sense, f64)> = match c.bound {
                    Bound::Eq(v) => vec![(Sense::Eq, v)],
                    Bound::Le(v) => vec![(Sense::Le, v)],
                    Bound::Ge(v) => vec![(Sense::Ge, v)],
                    Bound::Range(l, h) => vec![(Sense::Ge, l), (Sense::Le, h)],
                };
                for (sense, target) in senses {
                    if c.quantity.is_linear() {
                        let a = linear_row(&c.quantity, t, problem.half_period, d1, nx);
                        lin_full.push((name.clone(), a.clone(), sense, target));
                        match sense {
                            Sense::Eq => lin_eq.push((name.clone(), a, target)),
                            Sense::Le => lin_le.push((name.clone(), a, target)),
                            Sense::Ge => lin_le.push((name.clone(), -a, -target)),
                        }
                    } else {
                        rows.push(Row {
                            name: name.clone(),
                            quantity: c.quantity.clone(),
                            t,
                            sense,
                            target,
                        });
                    }
                }
            }
        }
        let (xp, z) = null_space(&lin_eq, nx)?;
        let lin = lin_le
            .into_iter()
            .map(|(name, a, b)| {
                let b = b - a.dot(&xp);
                (name, z.transpose() * a, b)
            })
            .collect();
        let rule = problem
            .quadrature
            .rule(-problem.half_period, problem.half_period);
        let half = problem.half_period;
        let node_basis: Vec<_> = rule.nodes.iter().map(|&t| basis(t, half, d1)).collect();
        let row_basis: Vec<_> = rows.iter().map(|rw| basis(rw.t, half, d1)).collect();
        let dy = |b: &Vec<[f64; 3]>| {
            DMatrix::from_fn(3 * N, z.ncols(), |r, c| {
                let (d, j) = (r / N, r % N);
                (0..d1).map(|k| b[k][d] * z[(j * d1 + k, c)]).sum()
            })
        };
        let node_dy = node_basis.iter().map(dy).collect();
        let row_dy = row_basis.iter().map(dy).collect();
        Ok(Nlp {
            model,
            problem,
            d1,
            xp,
            z,
            lin,
            rows,
            lin_full,
            weights: rule.weights,
            node_basis,
            row_basis,
            node_dy,
            row_dy,
        })
    }

    fn ny(&self) -> usize {
        self.z.ncols()
    }

    fn x_of(&self, y: &DVector<f64>) -> DVector<f64> {
        &self.xp + &self.z * y
    }

    fn state(&self, x: &DVector<f64>, b: &[[f64; 3]]) -> ([f64; N], [f64; N], [f64; N]) {
        let mut s = ([0.0; N], [0.0; N], [0.0; N]);
        for i in 0..N {
            for (k, bk) in b.iter().enumerate() {
                let c = x[i * self.d1 + k];
                s.0[i] += c * bk[0];
                s.1[i] += c * bk[1];
                s.2[i] += c * bk[2];
            }
        }
        s
    }

    /// Chains `[d/dq, d/dqd, d/dqdd]` rows (per joint) at quadrature node `at` (or nonlinear
    /// row `at`) through the basis into `space`.
    fn chain(&self, space: Space, at: At, d: [&[f64; N]; 3], out: &mut [f64]) {
        match space {
            Space::Full => {
                let b = match at {
                    At::Node(m) => &self.node_basis[m],
                    At::Row(k) => &self.row_basis[k],
                };
                for j in 0..N {
                    for (k, bk) in b.iter().enumerate() {
                        out[j * self.d1 + k] = d[0][j] * bk[0] + d[1][j] * bk[1] + d[2][j] * bk[2];
                    }
                }
            }
            Space::Reduced => {
                let dy = match at {
                    At::Node(m) => &self.node_dy[m],
                    At::Row(k) => &self.row_dy[k],
                };
                for (c, col) in dy.column_iter().enumerate() {
                    let mut acc = 0.0;
                    for (w, dw) in d.iter().enumerate() {
                        for j in 0..N {
                            acc += dw[j] * col[w * N + j];
                        }
                    }
                    out[c] = acc;
                }
            }
        }
    }

    fn eval(&self, y: &DVector<f64>, derivs: bool) -> Option<Eval> {
        let x = self.x_of(y);
        let EvalX { r, jx, g, gx } = self.eval_x(&x, derivs, Space::Reduced);
        let (mut max_viol, mut worst) = (0.0, 0);
        for (k, (rw, &v)) in self.rows.iter().zip(&g).enumerate() {
            let vi = rw.violation(v);
            if vi > max_viol {
                max_viol = vi;
                worst = k;
            }
        }
        // Linear inequalities hold by construction; count round-off all the same.
        for (_, a, b) in &self.lin {
            max_viol = f64::max(max_viol, (a.dot(y) - b).max(0.0));
        }
        let cost = r.norm_squared();
        if !(cost.is_finite() && g.iter().all(|v| v.is_finite())) {
            return None;
        }
        Some(Eval {
            cost,
            r,
            jr: jx,
            g,
            ga: gx,
            max_viol,
            worst,
        })
    }

    /// Residuals, nonlinear constraint values and their Jacobians (in `space`) at `x`.
    fn eval_x(&self, x: &DVector<f64>, derivs: bool, space: Space) -> EvalX {
        let cols = match space {
            Space::Full => x.len(),
            Space::Reduced => self.ny(),
        };
        let nres = self.weights.len() * N;
        let mut r = DVector::zeros(nres);
        let mut jx = DMatrix::zeros(if derivs { nres } else { 0 }, cols);
        let mut row = vec![0.0; cols];
        for (m, &w) in self.weights.iter().enumerate() {
            let (q, qd, qdd) = self.state(x, &self.node_basis[m]);
            if derivs {
                let d = self.model.rnea_derivatives(&q, &qd, &qdd);
                for i in 0..N {
                    let s = (w * self.problem.weights[i]).sqrt();
                    r[m * N + i] = s * d.tau[i];
                    let di = [&d.dtau_dq[i], &d.dtau_dqd[i], &d.dtau_dqdd[i]];
                    self.chain(space, At::Node(m), di, &mut row);
                    for (c, v) in row.iter().enumerate() {
                        jx[(m * N + i, c)] = s * v;
                    }
                }
            } else {
                let tau = self.model.rnea(&q, &qd, &qdd);
                for i in 0..N {
                    r[m * N + i] = (w * self.problem.weights[i]).sqrt() * tau[i];
                }
            }
        }
        let mut g = Vec::with_capacity(self.rows.len());
        let mut gx = DMatrix::zeros(if derivs { self.rows.len() } else { 0 }, cols);
        for (k, rw) in self.rows.iter().enumerate() {
            let (q, qd, qdd) = self.state(x, &self.row_basis[k]);
            let zero = [0.0; N];
            let v = match rw.quantity {
                Quantity::Frame { frame, axis } => {
                    if derivs {
                        let jac = self.model.frame_jacobian(frame, &q);
                        self.chain(space, At::Row(k), [&jac[axis], &zero, &zero], &mut row);
                    }
                    self.model.frame_position(frame, &q)[axis]
                }
                Quantity::Zmp { axis } => {
                    if derivs {
                        let d = self.model.zmp_derivatives(&q, &qd, &qdd);
                        let da = [&d.dzmp_dq[axis], &d.dzmp_dqd[axis], &d.dzmp_dqdd[axis]];
                        self.chain(space, At::Row(k), da, &mut row);
                        d.zmp[axis]
                    } else {
                        self.model.zmp(&q, &qd, &qdd)[axis]
                    }
                }
                Quantity::Torque(j) => {
                    if derivs {
                        let d = self.model.rnea_derivatives(&q, &qd, &qdd);
                        let dj = [&d.dtau_dq[j], &d.dtau_dqd[j], &d.dtau_dqdd[j]];
                        self.chain(space, At::Row(k), dj, &mut row);
                        d.tau[j]
                    } else {
                        self.model.rnea(&q, &qd, &qdd)[j]
                    }
                }
                Quantity::FrameRotation { frame, row: r, col } => {
                    let rot = self.model.frame_rotation(frame, &q);
                    if derivs {
                        // d R / d q_j = [omega_j]x R, omega_j the angular Jacobian's column j.
                        let w = self.model.frame_angular_jacobian(frame, &q);
                        let (a, b) = ((r + 1) % 3, (r + 2) % 3);
                        let d: [f64; N] =
                            std::array::from_fn(|j| w[a][j] * rot[b][col] - w[b][j] * rot[a][col]);
                        self.chain(space, At::Row(k), [&d, &zero, &zero], &mut row);
                    }
                    rot[r][col]
                }
                Quantity::Joint(_) | Quantity::JointCombination(_) => {
                    unreachable!("linear rows are eliminated")
                }
            };
            if derivs {
                for (c, v) in row.iter().enumerate() {
                    gx[(k, c)] = *v;
                }
            }
            g.push(v);
        }
        EvalX { r, jx, g, gx }
    }

    /// The problem's initial guess, in reduced variables.
    fn initial_y(&self) -> DVector<f64> {
        let t = self.problem.half_period;
        let mut x = DVector::zeros(N * self.d1);
        for i in 0..N {
            for (k, c) in self.problem.initial[i].iter().enumerate().take(self.d1) {
                x[i * self.d1 + k] = c * t.powi(k as i32);
            }
        }
        self.z.transpose() * (x - &self.xp)
    }

    /// The point of the linear inequalities nearest to `y` (a QP), or which of them conflict.
    fn project(&self, y: &DVector<f64>) -> Result<DVector<f64>, GaitError> {
        if self.lin.iter().all(|(_, a, b)| a.dot(y) <= *b) {
            return Ok(y.clone());
        }
        if let Some(x) = project_on_violated(&self.lin, y) {
            return Ok(x);
        }
        let ny = self.ny();
        let m = self.lin.len();
        let a = DMatrix::from_fn(m, ny, |r, c| self.lin[r].1[c]);
        let b = DVector::from_fn(m, |r, _| self.lin[r].2);
        let mut qp = Qp::new(ny, m, 0, |r, c| r == c, |_, _| true);
        let sol = qp
            .solve(&DMatrix::identity(ny, ny), &(-y), &a, &b)
            .map_err(GaitError::Solver)?;
        if matches!(
            sol.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            return Ok(sol.x);
        }
        // Phase 1: minimise the total violation to name the conflicting constraints.
        let mut lp = Qp::new(
            ny + m,
            2 * m,
            0,
            |_, _| false,
            |r, c| {
                if r < m {
                    c < ny || c == ny + r
                } else {
                    c == ny + (r - m)
                }
            },
        );
        let mut a1 = DMatrix::zeros(2 * m, ny + m);
        for r in 0..m {
            for c in 0..ny {
                a1[(r, c)] = a[(r, c)];
            }
            a1[(r, ny + r)] = -1.0;
            a1[(m + r, ny + r)] = -1.0;
        }
        let mut b1 = DVector::zeros(2 * m);
        b1.rows_mut(0, m).copy_from(&b);
        let mut q1 = DVector::zeros(ny + m);
        q1.rows_mut(ny, m).fill(1.0);
        let sol = lp
            .solve(&DMatrix::zeros(ny + m, ny + m), &q1, &a1, &b1)
            .map_err(GaitError::Solver)?;
        let (worst, v) = (0..m)
            .map(|r| (r, sol.x[ny + r]))
            .fold((0, 0.0), |acc, (r, v)| if v > acc.1 { (r, v) } else { acc });
        Err(GaitError::Infeasible {
            constraint: self.lin[worst].0.clone(),
            violation: v,
        })
    }
}

/// The projection of `y` onto the linear inequalities `a' x <= b` in closed form, for the usual case
/// of a few violated rows: rows are added to a working set `W`, most violated first, and
/// `x = y - A_W' lambda` solves `A_W x = b_W`. Accepted only when `lambda >= 0` and `x`
/// satisfies every row (the projection QP's KKT conditions, so `x` is exactly its
/// solution); `None` otherwise, and the QP decides.
fn project_on_violated(
    lin: &[(String, DVector<f64>, f64)],
    y: &DVector<f64>,
) -> Option<DVector<f64>> {
    let slack = 1e-12 * (1.0 + y.amax());
    let mut working: Vec<usize> = Vec::new();
    let mut x = y.clone();
    loop {
        let worst = lin
            .iter()
            .enumerate()
            .map(|(k, (_, a, b))| (k, a.dot(&x) - b))
            .filter(|(k, v)| *v > slack && !working.contains(k))
            .max_by(|p, q| p.1.total_cmp(&q.1));
        let Some((k, _)) = worst else {
            return Some(x);
        };
        if working.len() == y.len() {
            return None;
        }
        working.push(k);
        let a = DMatrix::from_fn(working.len(), y.len(), |r, c| lin[working[r]].1[c]);
        let excess = DVector::from_fn(working.len(), |r, _| {
            let (_, ar, br) = &lin[working[r]];
            ar.dot(y) - br
        });
        let lambda = (&a * a.transpose()).cholesky()?.solve(&excess);
        // Negative or NaN multipliers: not this active set.
        if !lambda.iter().all(|l| *l >= 0.0) {
            return None;
        }
        x = y - a.transpose() * lambda;
        // Dependent working rows would give a meaningless lambda: insist that they hold.
        if (&a * &x - DVector::from_fn(working.len(), |r, _| lin[working[r]].2)).amax() > slack {
            return None;
        }
    }
}

/// `[s^k, d/dt s^k, d2/dt2 s^k]` with `s = t / T`, for `k < d1`.
fn basis(t: f64, half: f64, d1: usize) -> Vec<[f64; 3]> {
    let s = t / half;
    (0..d1)
        .map(|k| {
            let kf = k as f64;
            let p = |e: i32| if e < 0 { 0.0 } else { s.powi(e) };
            [
                p(k as i32),
                kf * p(k as i32 - 1) / half,
                kf * (kf - 1.0) * p(k as i32 - 2) / (half * half),
            ]
        })
        .collect()
}

/// The coefficient row of a linear quantity at time `t`.
fn linear_row(q: &Quantity, t: f64, half: f64, d1: usize, nx: usize) -> DVector<f64> {
    let b = basis(t, half, d1);
    let mut a = DVector::zeros(nx);
    let terms: Vec<(usize, f64)> = match q {
        Quantity::Joint(j) => vec![(*j, 1.0)],
        Quantity::JointCombination(v) => v.clone(),
        _ => Vec::new(),
    };
    for (j, c) in terms {
        for (k, bk) in b.iter().enumerate() {
            a[j * d1 + k] += c * bk[0];
        }
    }
    a
}

/// `x = xp + Z y` spans `{x : E x = e}`; redundant rows are dropped by the rank test.
fn null_space(
    eq: &[(String, DVector<f64>, f64)],
    nx: usize,
) -> Result<(DVector<f64>, DMatrix<f64>), GaitError> {
    if eq.is_empty() {
        return Ok((DVector::zeros(nx), DMatrix::identity(nx, nx)));
    }
    let e = DMatrix::from_fn(eq.len(), nx, |r, c| eq[r].1[c]);
    let rhs = DVector::from_fn(eq.len(), |r, _| eq[r].2);
    let gram = e.transpose() * &e;
    let eig = gram.symmetric_eigen();
    let top = eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let null: Vec<usize> = (0..nx)
        .filter(|&i| eig.eigenvalues[i] <= 1e-12 * top)
        .collect();
    let z = DMatrix::from_fn(nx, null.len(), |r, c| eig.eigenvectors[(r, null[c])]);
    let xp = e
        .clone()
        .svd(true, true)
        .solve(&rhs, 1e-12)
        .map_err(|m| GaitError::Solver(m.to_string()))?;
    let resid = &e * &xp - &rhs;
    if let Some((r, v)) = resid
        .iter()
        .enumerate()
        .map(|(r, v)| (r, v.abs()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
    {
        if v > 1e-9 {
            return Err(GaitError::Infeasible {
                constraint: eq[r].0.clone(),
                violation: v,
            });
        }
    }
    Ok((xp, z))
}

/// The QP of one SQP iteration, with an l-infinity elastic variable `t`:
///
/// `min  p' H p / 2 + g' p + rho t`
/// `s.t. lo - g(y) - t <= a_r p <= hi - g(y) + t` (linearised frame/ZMP rows),
/// `     a_l p <= b_l - a_l y` (linear inequalities, hard), `t >= 0`, `|p| <= radius`.
///
/// One elastic variable for all rows keeps the QP small (Clarabel's time grows with its size)
/// and feasible whatever the linearisation; the merit function is `J + rho max(violation)`.
struct Elastic {
    qp: Qp,
    /// Per A row: the nonlinear row it linearises and the orientation of its gradient.
    oriented: Vec<(usize, f64)>,
    a: DMatrix<f64>,
    p: DMatrix<f64>,
    q: DVector<f64>,
    b: DVector<f64>,
    lin_start: usize,
    tr_start: usize,
}

impl Elastic {
    fn new<M: GaitModel<N>, const N: usize>(nlp: &Nlp<'_, M, N>, ny: usize) -> Elastic {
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
    fn solve<M: GaitModel<N>, const N: usize>(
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
struct Step {
    x: DVector<f64>,
    duals: Vec<f64>,
}

/// The outcome of one start.
struct Run {
    y: DVector<f64>,
    eval: Eval,
    report: StartReport,
    kkt: f64,
    qp_solves: usize,
}

impl<M: GaitModel<N>, const N: usize> Nlp<'_, M, N> {
    /// One SQP run from `y0`.
    fn run(&self, y0: DVector<f64>, opts: &SqpOptions) -> Result<Run, GaitError> {
        let trace = std::env::var_os("GAITGEN_TRACE").is_some();
        let ny = self.ny();
        let mut y = self.project(&y0)?;
        let mut e = self.eval(&y, true).ok_or_else(|| {
            GaitError::InvalidProblem(
                "the initial guess gives non-finite torques or constraints".into(),
            )
        })?;
        let mut qp = Elastic::new(self, ny);
        // The cost is scaled to O(1) so that the penalty and the QP tolerances are relative.
        let mut sigma = 1.0 / e.cost.max(1e-12);
        let mut rho = 10.0;
        let mut radius = opts.initial_radius;
        let mut kkt = f64::INFINITY;
        let mut iterations = 0;
        let mut qp_solves = 0;
        let mut converged = false;
        let mut failures = 0;
        // The elastic variable of the last QP at this same point, while the penalty is raised.
        let mut elastic_before: Option<f64> = None;
        // The Lagrangian's curvature beyond Gauss-Newton, computed once close to a solution
        // and kept while steps succeed.
        let mut curvature: Option<DMatrix<f64>> = None;
        // The last QP's step, and whether it was taken: accepted steps that shrink tenfold at
        // a time are converging, not stalled.
        let mut last_step = f64::INFINITY;
        let mut last_taken = false;
        // Close to a solution: a short step from a feasible point.
        let near = |step: f64, e: &Eval| step <= 1e-2 && e.max_viol <= opts.feasibility_tolerance;
        while iterations < opts.max_iterations {
            iterations += 1;
            let sol = qp.solve(self, &e, &y, sigma, rho, radius, curvature.as_ref(), None)?;
            qp_solves += 1;
            let Some(Step { x: sol, duals }) = sol else {
                elastic_before = None;
                failures += 1;
                if failures > 8 {
                    break;
                }
                radius *= 0.25;
                continue;
            };
            failures = 0;
            let p = sol.rows(0, ny).into_owned();
            let step = p.amax();
            if trace {
                eprintln!(
                    "it {iterations:3} J {:.10} viol {:.2e} radius {:.2e} rho {:.1e} |p| {:.2e}",
                    e.cost, e.max_viol, radius, rho, step
                );
            }
            // Near a solution, check the first-order conditions themselves, with the QP's
            // multipliers as the certificate (an upper bound on the residual, so a pass is a
            // pass); the full search runs only when stalled, and at the end.
            if near(step, &e) {
                let active = opts.feasibility_tolerance.sqrt();
                kkt = self.kkt_certificate(&e, &y, active, &duals);
                let converging = last_taken && step <= 0.1 * last_step;
                if kkt > opts.kkt_tolerance && step <= 1e-6 && !converging {
                    // Stalled without a certificate (small steps, rejected or no longer
                    // contracting): on a degenerate active set the QP's multipliers can be a
                    // poor one. Search all sign-feasible multipliers.
                    kkt = kkt.min(self.kkt_residual(&e, &y, active)?);
                }
                if kkt <= opts.kkt_tolerance {
                    converged = true;
                    break;
                }
            }
            last_step = step;
            last_taken = false;
            let t = sol[ny];
            if t > 1e-9 && rho < RHO_MAX && elastic_before.is_none_or(|prev| t < 0.9 * prev) {
                // The elastic variable is positive: the QP violates the linearised constraints.
                // Raise the penalty and re-solve while that still reduces the violation; when it
                // no longer does, the trust region (not the penalty) limits the step: take it.
                elastic_before = Some(t);
                rho *= 10.0;
                continue;
            }
            elastic_before = None;
            let phi = sigma * e.cost + rho * e.max_viol;
            // The model's reduction, evaluated exactly at the step (not from the QP objective,
            // which carries the interior-point tolerance).
            let curved = curvature.as_ref().map_or(0.0, |c| 0.5 * p.dot(&(c * &p)));
            let pred = rho * (e.max_viol - self.linearised_violation(&e, &y, &p))
                - (sigma * (2.0 * e.r.dot(&(&e.jr * &p)) + (&e.jr * &p).norm_squared() + curved));
            if pred <= 1e-15 * phi {
                if step <= 1e-10 {
                    break; // the model predicts no progress: stationary up to round-off
                }
                // A step the model itself does not favour: the QP was solved loosely. A smaller
                // trust region gives a better-conditioned QP.
                radius = 0.5 * step;
                continue;
            }
            let merit = |t: &Option<Eval>| match t {
                Some(t) => sigma * t.cost + rho * t.max_viol,
                None => f64::INFINITY,
            };
            // Round-off of the merit function: the cost to ~1e-13 relative, the constraints to
            // ~1e-12 m (amplified by the penalty). Reductions below it are noise, not failure.
            let noise = 1e-13 * sigma * e.cost + rho * 1e-12;
            let ratio_of = |t: &Option<Eval>| (phi - merit(t) + noise) / pred;
            let mut y_new = &y + &p;
            let mut trial = self.eval(&y_new, true);
            let mut ratio = ratio_of(&trial);
            if ratio < 0.1 {
                if let Some(t) = &trial {
                    // Second-order correction (against the Maratos effect): re-solve with the
                    // constraints' curvature seen at the trial point.
                    if let Some(soc) = qp.solve(
                        self,
                        &e,
                        &y,
                        sigma,
                        rho,
                        radius,
                        curvature.as_ref(),
                        Some((t, &p)),
                    )? {
                        qp_solves += 1;
                        let y_soc = &y + soc.x.rows(0, ny);
                        let t_soc = self.eval(&y_soc, true);
                        let r_soc = ratio_of(&t_soc);
                        if r_soc >= 0.1 {
                            y_new = y_soc;
                            trial = t_soc;
                            ratio = r_soc;
                        }
                    }
                }
            }
            if ratio >= 0.1 {
                let t = trial.expect("a finite trial point");
                y = y_new;
                e = t;
                last_taken = true;
                if near(step, &e) {
                    // The QP's multipliers estimate those at the point it steps to (with the
                    // curvature, to second order in the step): certify the new point with them
                    // before paying for another QP there.
                    let active = opts.feasibility_tolerance.sqrt();
                    kkt = self.kkt_certificate(&e, &y, active, &duals);
                    if kkt <= opts.kkt_tolerance {
                        converged = true;
                        break;
                    }
                    if curvature.is_none() {
                        curvature = self.curvature(&e, &y, &duals);
                    }
                }
                if sigma * e.cost < 1e-2 {
                    // Rescale the cost, and the penalty with it: the merit function's balance
                    // between cost and violation (rho / sigma, in the cost's own units) is
                    // what the multipliers have been measured against.
                    let rescaled = 1.0 / e.cost.max(1e-12);
                    rho = (rho * rescaled / sigma).min(RHO_MAX);
                    sigma = rescaled;
                }
                if ratio >= 0.75 && step >= 0.99 * radius {
                    radius = (2.0 * radius).min(10.0);
                }
            } else {
                curvature = None;
                radius = 0.25 * step.min(radius);
                if radius < 1e-12 {
                    break;
                }
            }
        }
        if !converged && e.max_viol <= opts.feasibility_tolerance {
            kkt = self.kkt_residual(&e, &y, opts.feasibility_tolerance.sqrt())?;
            converged = kkt <= opts.kkt_tolerance;
        }
        let report = StartReport {
            cost: e.cost,
            max_violation: e.max_viol,
            converged,
            iterations,
        };
        Ok(Run {
            y,
            eval: e,
            report,
            kkt,
            qp_solves,
        })
    }

    /// The curvature that the Gauss-Newton Hessian `2 Jr' Jr` leaves out at `y`, for the QPs
    /// of the last iterations: the Hessian of the Lagrangian `J + sum lambda_k g_k`
    /// (multipliers `duals` from the last QP) by forward differences of its exact gradient,
    /// convexified along the binding constraints' gradients, minus Gauss-Newton. With it the
    /// SQP converges quadratically instead of linearly. `None` when the Hessian is not
    /// positive definite on the binding constraints' null space (Gauss-Newton alone is used).
    fn curvature(&self, e: &Eval, y: &DVector<f64>, duals: &[f64]) -> Option<DMatrix<f64>> {
        let ny = y.len();
        let gradient = |e: &Eval| {
            let mut g = e.cost_gradient();
            for (k, &l) in duals.iter().enumerate().take(self.rows.len()) {
                g.axpy(l, &e.ga.row(k).transpose(), 1.0);
            }
            g
        };
        let g0 = gradient(e);
        let mut h = DMatrix::zeros(ny, ny);
        for j in 0..ny {
            let dy = 1e-7 * y[j].abs().max(1.0);
            let mut yj = y.clone();
            yj[j] += dy;
            let ej = self.eval(&yj, true)?;
            h.set_column(j, &((gradient(&ej) - &g0) / dy));
        }
        let h = (&h + h.transpose()) * 0.5;
        // Convexify where the QP does not move: along the gradients `A` of the binding
        // constraints (those with multipliers), `H + c A' A` is positive definite for large
        // enough c exactly when H is on their null space (Finsler), and equals H there.
        let largest = duals.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        let binding: Vec<DVector<f64>> = duals
            .iter()
            .enumerate()
            .filter(|(_, d)| d.abs() > BINDING * largest)
            .map(|(k, _)| {
                if k < self.rows.len() {
                    e.ga.row(k).transpose()
                } else {
                    self.lin[k - self.rows.len()].1.clone()
                }
            })
            .collect();
        let mut ata = DMatrix::zeros(ny, ny);
        for a in &binding {
            ata += a * a.transpose();
        }
        let scale = h.amax() / ata.amax().max(1e-300);
        let hc = [1e-4, 1e-2, 1.0, 1e2].iter().find_map(|&c| {
            let hc = &h + &ata * (c * scale);
            hc.clone().cholesky().map(|_| hc)
        })?;
        Some(hc - e.gauss_newton())
    }

    /// The largest violation of the linearised constraints after the step `p` from `y`.
    fn linearised_violation(&self, e: &Eval, y: &DVector<f64>, p: &DVector<f64>) -> f64 {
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
    fn active_rows(&self, e: &Eval, y: &DVector<f64>, active: f64) -> Vec<ActiveRow> {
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
    fn residual_on(grad: &DVector<f64>, rows: &[ActiveRow], support: &[usize]) -> Option<f64> {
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
    fn kkt_certificate(&self, e: &Eval, y: &DVector<f64>, active: f64, duals: &[f64]) -> f64 {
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
    fn kkt_residual(&self, e: &Eval, y: &DVector<f64>, active: f64) -> Result<f64, GaitError> {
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
        let q = at.transpose() * &grad * 2.0;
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

    fn worst_name(&self, e: &Eval) -> String {
        if let Some(rw) = self.rows.get(e.worst) {
            rw.name.clone()
        } else {
            "linear constraints".into()
        }
    }

    fn trajectory(&self, y: &DVector<f64>) -> Trajectory<N> {
        let x = self.x_of(y);
        let t = self.problem.half_period;
        Trajectory {
            half_period: t,
            coefficients: std::array::from_fn(|i| {
                (0..self.d1)
                    .map(|k| x[i * self.d1 + k] / t.powi(k as i32))
                    .collect()
            }),
        }
    }
}

/// A constraint active at a point, for the KKT conditions.
struct ActiveRow {
    /// Gradient, oriented so that an inequality reads `a . y <= b`.
    a: DVector<f64>,
    /// Whether the multiplier is sign-constrained (an inequality).
    inequality: bool,
    /// `a` is the constraint's gradient times this (+1 or -1).
    orientation: f64,
    /// Nonlinear row `k`, or linear row `l` as `rows.len() + l`.
    index: usize,
}

/// One scalar constraint of the NLP at a point.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintRow {
    /// Name, with its time for grid constraints.
    pub name: String,
    /// Value at the point.
    pub value: f64,
    /// Its bound (one-sided or an equality).
    pub bound: Bound,
    /// Gradient w.r.t. the coefficients.
    pub gradient: Vec<f64>,
}

/// The gait NLP in the problem's own variables: coefficients `c[i][k]` of `t^k` (t in s),
/// flattened as `i * (degree + 1) + k`. For checking the derivatives the SQP uses, and for users
/// who bring their own optimiser.
pub struct GaitNlp<'a, M, const N: usize>(Nlp<'a, M, N>);

impl<'a, M: GaitModel<N>, const N: usize> GaitNlp<'a, M, N> {
    /// Builds the NLP (validating the problem).
    pub fn new(model: &'a M, problem: &'a GaitProblem<N>) -> Result<Self, GaitError> {
        Nlp::new(model, problem).map(GaitNlp)
    }

    /// Number of variables, `N * (degree + 1)`.
    pub fn variables(&self) -> usize {
        N * self.0.d1
    }

    /// Seconds-basis coefficients to the internal normalised-time ones.
    fn to_internal(&self, c: &[f64]) -> DVector<f64> {
        DVector::from_fn(self.variables(), |r, _| c[r] * self.chain_factor(r))
    }

    /// `T^k` for variable `r` (coefficient of `t^k`): `d a_k / d c_k` of `a_k = c_k T^k`.
    fn chain_factor(&self, r: usize) -> f64 {
        self.0.problem.half_period.powi((r % self.0.d1) as i32)
    }

    /// The cost J (eq 20) and its gradient.
    pub fn cost(&self, c: &[f64]) -> (f64, Vec<f64>) {
        let e = self.0.eval_x(&self.to_internal(c), true, Space::Full);
        let g = e.jx.transpose() * &e.r * 2.0;
        (
            e.r.norm_squared(),
            (0..self.variables())
                .map(|r| g[r] * self.chain_factor(r))
                .collect(),
        )
    }

    /// Every scalar constraint row with its value and gradient: linear joint rows first, then
    /// frame and ZMP rows.
    pub fn constraints(&self, c: &[f64]) -> Vec<ConstraintRow> {
        let x = self.to_internal(c);
        let e = self.0.eval_x(&x, true, Space::Full);
        let bound = |sense: Sense, t: f64| match sense {
            Sense::Eq => Bound::Eq(t),
            Sense::Le => Bound::Le(t),
            Sense::Ge => Bound::Ge(t),
        };
        let scale = |v: Vec<f64>| -> Vec<f64> {
            v.into_iter()
                .enumerate()
                .map(|(r, g)| g * self.chain_factor(r))
                .collect()
        };
        let mut out = Vec::new();
        for (name, a, sense, t) in &self.0.lin_full {
            out.push(ConstraintRow {
                name: name.clone(),
                value: a.dot(&x),
                bound: bound(*sense, *t),
                gradient: scale(a.iter().copied().collect()),
            });
        }
        for (k, rw) in self.0.rows.iter().enumerate() {
            out.push(ConstraintRow {
                name: rw.name.clone(),
                value: e.g[k],
                bound: bound(rw.sense, rw.target),
                gradient: scale(e.gx.row(k).iter().copied().collect()),
            });
        }
        out
    }
}

/// Optimises the gait: one SQP run per start, the best feasible result returned.
pub fn solve<M: GaitModel<N>, const N: usize>(
    model: &M,
    problem: &GaitProblem<N>,
    opts: &SqpOptions,
) -> Result<GaitSolution<N>, GaitError> {
    let nlp = Nlp::new(model, problem)?;
    let y_init = nlp.initial_y();
    let mut rng = SplitMix64::new(opts.seed);
    let mut best: Option<Run> = None;
    let mut least_infeasible: Option<Run> = None;
    let mut starts = Vec::new();
    let mut qp_solves = 0;
    for s in 0..opts.starts.max(1) {
        let y0 = if s == 0 {
            y_init.clone()
        } else {
            y_init.map(|v| v + rng.uniform(-opts.perturbation, opts.perturbation))
        };
        let run = match nlp.run(y0, opts) {
            Ok(r) => r,
            // A perturbed start whose torques are not finite is skipped; the first is an error.
            Err(GaitError::InvalidProblem(_)) if s > 0 => continue,
            Err(e) => return Err(e),
        };
        qp_solves += run.qp_solves;
        starts.push(run.report.clone());
        let feasible = run.eval.max_viol <= opts.feasibility_tolerance;
        if feasible {
            // The lowest cost wins; between costs equal to 1e-9 (the same optimum reached
            // twice), a converged run wins over one that stalled.
            let better = |b: &Run| {
                let tie = (run.eval.cost - b.eval.cost).abs() <= 1e-9 * b.eval.cost;
                if tie {
                    run.report.converged && !b.report.converged
                } else {
                    run.eval.cost < b.eval.cost
                }
            };
            if best.as_ref().is_none_or(better) {
                best = Some(run);
            }
        } else if least_infeasible
            .as_ref()
            .is_none_or(|b| run.eval.max_viol < b.eval.max_viol)
        {
            least_infeasible = Some(run);
        }
    }
    match best {
        Some(run) => Ok(GaitSolution {
            trajectory: nlp.trajectory(&run.y),
            cost: run.eval.cost,
            iterations: run.report.iterations,
            qp_solves,
            converged: run.report.converged,
            kkt_residual: run.kkt,
            max_violation: run.eval.max_viol,
            starts,
        }),
        None => {
            let run = least_infeasible.ok_or_else(|| {
                GaitError::InvalidProblem("no start gave finite torques and constraints".into())
            })?;
            Err(GaitError::Infeasible {
                constraint: nlp.worst_name(&run.eval),
                violation: run.eval.max_viol,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(a: &[f64], b: f64) -> (String, DVector<f64>, f64) {
        ("row".into(), DVector::from_column_slice(a), b)
    }

    #[test]
    fn closed_form_projection_is_the_nearest_feasible_point() {
        // Two violated bounds: the corner.
        let lin = [row(&[1.0, 0.0], 1.0), row(&[0.0, 1.0], 1.0)];
        let x = project_on_violated(&lin, &DVector::from_column_slice(&[2.0, 3.0])).unwrap();
        assert_eq!(x.as_slice(), &[1.0, 1.0]);
        // One violated half-plane x + y <= 1 from (1, 1): the foot of the perpendicular.
        let lin = [row(&[1.0, 1.0], 1.0), row(&[-1.0, 0.0], 0.0)];
        let x = project_on_violated(&lin, &DVector::from_column_slice(&[1.0, 1.0])).unwrap();
        assert!((x - DVector::from_column_slice(&[0.5, 0.5])).amax() < 1e-15);
        // A feasible point is its own projection.
        let y = DVector::from_column_slice(&[0.25, 0.5]);
        assert_eq!(project_on_violated(&lin, &y), Some(y));
    }

    #[test]
    fn closed_form_projection_finds_a_corner_and_declines_a_wrong_active_set() {
        let lin = [row(&[1.0, 0.0], 1.0), row(&[1.0, 1.0], -1.0)];
        // From (5, 0.5) both rows are violated. The most violated, x + y <= -1, projects to
        // (1.75, -2.75), beyond x <= 1; on both rows the point is (1, -2), with multipliers
        // (A A')^-1 (A y - b) = (2.5, 1.5), both positive: the corner is the projection.
        let x = project_on_violated(&lin, &DVector::from_column_slice(&[5.0, 0.5])).unwrap();
        assert!((x - DVector::from_column_slice(&[1.0, -2.0])).amax() < 1e-14);
        // {x <= 0, 2x - y <= 0} from (1, 0.5): the second row is the more violated (1.5 against
        // 1) and projects to (0.4, 0.8), beyond x <= 0; on both rows its multiplier is -0.5.
        // The true projection, (0, 0.5), lies on the first row alone: declined, the QP decides.
        let lin = [row(&[1.0, 0.0], 0.0), row(&[2.0, -1.0], 0.0)];
        assert_eq!(
            project_on_violated(&lin, &DVector::from_column_slice(&[1.0, 0.5])),
            None
        );
    }
}
