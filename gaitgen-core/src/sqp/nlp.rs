//! The gait problem as the SQP sees it: reduced variables `y` (`x = x_p + Z y`, the null space
//! of the linear equalities), the residuals of the cost and the nonlinear rows with their
//! Jacobians, and the projection of a start onto the linear inequalities.

use super::qp::Qp;
use super::GaitError;
use crate::model::{
    rotation_entry_gradient, ForceDerivatives, GaitModel, RneaDerivatives, ZmpDerivatives,
};
use crate::problem::{Bound, GaitProblem, Quantity};
use crate::trajectory::Trajectory;
use clarabel::solver::SolverStatus;
use nalgebra::{DMatrix, DVector};

/// An eigenvalue of the linear equalities' `E' E` at or below this share of the largest spans
/// their null space.
const NULL: f64 = 1e-12;

/// The linear equalities are inconsistent when the least-squares point misses one by more than
/// this (m or rad).
const CONSISTENT: f64 = 1e-9;

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Sense {
    Eq,
    Le,
    Ge,
}

/// A row's name, written out only for a message or a report (building a problem's hundreds of
/// names was a sixth of the cost of setting up its NLP): its constraint's, with the time when the
/// constraint holds at several.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct RowName {
    constraint: usize,
    t: Option<f64>,
}

impl RowName {
    /// The name, as messages and reports print it.
    pub(super) fn text<const N: usize>(&self, problem: &GaitProblem<N>) -> String {
        let name = &problem.constraints[self.constraint].name;
        match self.t {
            Some(t) => format!("{name} at t = {t:+.4} s"),
            None => name.clone(),
        }
    }
}

/// One scalar constraint at one time.
#[derive(Clone, Debug)]
pub(super) struct Row {
    pub(super) name: RowName,
    pub(super) quantity: Quantity,
    pub(super) t: f64,
    pub(super) sense: Sense,
    /// The bound, in `unit`s.
    pub(super) target: f64,
    /// The row's value is the quantity over this: 1 for lengths and angles, the bound for
    /// torques (N m), so that every row's violation is on one scale in the merit function and
    /// the tolerances (an l-infinity penalty adds metres to newton-metres otherwise).
    pub(super) unit: f64,
}

impl Row {
    pub(super) fn violation(&self, v: f64) -> f64 {
        match self.sense {
            Sense::Eq => (v - self.target).abs(),
            Sense::Le => (v - self.target).max(0.0),
            Sense::Ge => (self.target - v).max(0.0),
        }
    }
}

/// The problem in reduced variables.
pub(super) struct Nlp<'a, M, const N: usize> {
    pub(super) model: &'a M,
    pub(super) problem: &'a GaitProblem<N>,
    /// Coefficients per joint.
    pub(super) d1: usize,
    /// `x = xp + Z y`.
    pub(super) xp: DVector<f64>,
    pub(super) z: DMatrix<f64>,
    /// Linear inequalities `a y <= b` (reduced), with names.
    pub(super) lin: Vec<(RowName, DVector<f64>, f64)>,
    /// Nonlinear rows.
    pub(super) rows: Vec<Row>,
    /// Every linear row in full coefficient space: name, gradient, sense, target.
    pub(super) lin_full: Vec<(RowName, DVector<f64>, Sense, f64)>,
    /// Quadrature weights.
    pub(super) weights: Vec<f64>,
    /// The basis at each quadrature node, and at each instant of the nonlinear rows (the
    /// distinct times, in order of first use), with each row's instant.
    pub(super) node_basis: Vec<Vec<[f64; 3]>>,
    instant_basis: Vec<Vec<[f64; 3]>>,
    row_instant: Vec<usize>,
}

/// A joint state `(q, qd, qdd)`.
type State<const N: usize> = ([f64; N], [f64; N], [f64; N]);

/// What the rows at one instant share (each joint's torque, each bound's ZMP): the state, and
/// the dynamics once a row there needs them.
struct Shared<const N: usize> {
    states: Vec<State<N>>,
    torques: Vec<Option<RneaDerivatives<N>>>,
    zmps: Vec<Option<ZmpDerivatives<N>>>,
    forces: Vec<Option<ForceDerivatives<N>>>,
}

impl<const N: usize> Shared<N> {
    fn new(states: Vec<State<N>>) -> Self {
        let n = states.len();
        Shared {
            states,
            torques: (0..n).map(|_| None).collect(),
            zmps: (0..n).map(|_| None).collect(),
            forces: (0..n).map(|_| None).collect(),
        }
    }
}

/// A quadrature node, or the time of a nonlinear row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum At {
    Node(usize),
    Row(usize),
}

/// Values and Jacobians at one point.
pub(super) struct EvalX {
    pub(super) r: DVector<f64>,
    pub(super) jx: DMatrix<f64>,
    pub(super) g: Vec<f64>,
    pub(super) gx: DMatrix<f64>,
}

/// Values (and derivatives) at one point.
#[derive(Clone, Debug)]
pub(super) struct Eval {
    pub(super) cost: f64,
    /// Residuals `sqrt(W_m w_i) tau_i(t_m)` and their Jacobian (reduced).
    pub(super) r: DVector<f64>,
    pub(super) jr: DMatrix<f64>,
    /// Nonlinear row values and gradients (reduced).
    pub(super) g: Vec<f64>,
    pub(super) ga: DMatrix<f64>,
    /// Largest violation, and the worst row.
    pub(super) max_viol: f64,
    pub(super) worst: usize,
}

/// Values alone at one point.
#[derive(Clone, Debug)]
pub(super) struct Values {
    pub(super) cost: f64,
    /// Nonlinear row values.
    pub(super) g: Vec<f64>,
    /// Largest violation, and the worst row.
    pub(super) max_viol: f64,
    pub(super) worst: usize,
}

impl Values {
    /// Whether these values equal `e`'s to round-off (1e-10 relative): the generated functions
    /// without derivatives against those with them.
    pub(super) fn agree(&self, e: &Eval) -> bool {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-10 * (1.0 + a.abs().max(b.abs()));
        close(self.cost, e.cost) && self.g.iter().zip(&e.g).all(|(&a, &b)| close(a, b))
    }
}

impl Eval {
    /// The cost's gradient `2 Jr' r`.
    pub(super) fn cost_gradient(&self) -> DVector<f64> {
        self.jr.tr_mul(&self.r) * 2.0
    }

    /// The cost's Gauss-Newton Hessian `2 Jr' Jr`.
    pub(super) fn gauss_newton(&self) -> DMatrix<f64> {
        self.jr.transpose() * &self.jr * 2.0
    }
}

impl<'a, M: GaitModel<N>, const N: usize> Nlp<'a, M, N> {
    /// The gradient (reduced) of constraint `k` at `e`: nonlinear row `k`, or linear row
    /// `k - rows` past them.
    pub(super) fn constraint_gradient(&self, e: &Eval, k: usize) -> DVector<f64> {
        match k.checked_sub(self.rows.len()) {
            None => e.ga.row(k).transpose(),
            Some(l) => self.lin[l].1.clone(),
        }
    }

    /// The gradient of the Lagrangian `J + sum lambda_k g_k` at `e`, multipliers `duals` (the
    /// nonlinear rows'; the linear rows' gradients are constant and cancel wherever it is
    /// differenced).
    pub(super) fn lagrangian_gradient(&self, e: &Eval, duals: &[f64]) -> DVector<f64> {
        let mut g = e.cost_gradient();
        for (k, &l) in duals.iter().enumerate().take(self.rows.len()) {
            g.axpy(l, &e.ga.row(k).transpose(), 1.0);
        }
        g
    }

    pub(super) fn new(model: &'a M, problem: &'a GaitProblem<N>) -> Result<Self, GaitError> {
        problem.validate(M::FRAME_NAMES.len())?;
        let d1 = problem.degree + 1;
        let nx = N * d1;
        let mut rows = Vec::new();
        let mut lin_full = Vec::new();
        let mut lin_eq: Vec<(RowName, DVector<f64>, f64)> = Vec::new();
        let mut lin_le: Vec<(RowName, DVector<f64>, f64)> = Vec::new();
        for (constraint, c) in problem.constraints.iter().enumerate() {
            let times = problem.times(c.when);
            let many = times.len() > 1;
            for &t in &times {
                let name = RowName {
                    constraint,
                    t: many.then_some(t),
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
                        lin_full.push((name, a.clone(), sense, target));
                        match sense {
                            Sense::Eq => lin_eq.push((name, a, target)),
                            Sense::Le => lin_le.push((name, a, target)),
                            Sense::Ge => lin_le.push((name, -a, -target)),
                        }
                    } else {
                        let unit = match c.quantity {
                            Quantity::Torque(_) => target.abs().max(1.0),
                            // In units of the weight.
                            Quantity::SupportForce { .. } => M::weight(),
                            _ => 1.0,
                        };
                        rows.push(Row {
                            name,
                            quantity: c.quantity.clone(),
                            t,
                            sense,
                            target: target / unit,
                            unit,
                        });
                    }
                }
            }
        }
        let (xp, z) = null_space(&lin_eq, nx, problem)?;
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
        let mut times: Vec<f64> = Vec::new();
        let row_instant = rows
            .iter()
            .map(|rw| {
                times.iter().position(|&t| t == rw.t).unwrap_or_else(|| {
                    times.push(rw.t);
                    times.len() - 1
                })
            })
            .collect();
        let instant_basis = times.iter().map(|&t| basis(t, half, d1)).collect();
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
            instant_basis,
            row_instant,
        })
    }

    pub(super) fn ny(&self) -> usize {
        self.z.ncols()
    }

    pub(super) fn x_of(&self, y: &DVector<f64>) -> DVector<f64> {
        &self.xp + &self.z * y
    }

    pub(super) fn state(&self, x: &DVector<f64>, b: &[[f64; 3]]) -> State<N> {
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

    /// The state at each instant of the nonlinear rows.
    fn instant_states(&self, x: &DVector<f64>) -> Vec<State<N>> {
        self.instant_basis
            .iter()
            .map(|b| self.state(x, b))
            .collect()
    }

    /// Chains `[d/dq, d/dqd, d/dqdd]` rows (per joint) at quadrature node `at` (or nonlinear
    /// row `at`) through the basis into the full coefficients.
    pub(super) fn chain(&self, at: At, d: [&[f64; N]; 3], out: &mut [f64]) {
        let b = match at {
            At::Node(m) => &self.node_basis[m],
            At::Row(k) => &self.instant_basis[self.row_instant[k]],
        };
        for j in 0..N {
            for (k, bk) in b.iter().enumerate() {
                out[j * self.d1 + k] = d[0][j] * bk[0] + d[1][j] * bk[1] + d[2][j] * bk[2];
            }
        }
    }

    /// Values and Jacobians at `y`; `None` where they are not finite.
    pub(super) fn eval(&self, y: &DVector<f64>) -> Option<Eval> {
        let x = self.x_of(y);
        let EvalX { r, jx, g, gx } = self.eval_x(&x);
        // Into the reduced variables: one product each (a row at a time, chained through the
        // basis and `Z` together, took a sixth of a human step's solve).
        let (jr, ga) = (jx * &self.z, gx * &self.z);
        let (max_viol, worst) = self.violation(y, &g);
        let cost = r.norm_squared();
        if !(cost.is_finite() && g.iter().all(|v| v.is_finite())) {
            return None;
        }
        Some(Eval {
            cost,
            r,
            jr,
            g,
            ga,
            max_viol,
            worst,
        })
    }

    /// The values alone at `y` (the cost, the nonlinear rows, the violation), for the
    /// acceptance test of a trial step: the torques, ZMP and support force without their
    /// derivatives, a fraction of [`Nlp::eval`]'s work. `None` where they are not finite.
    pub(super) fn values(&self, y: &DVector<f64>) -> Option<Values> {
        let x = self.x_of(y);
        let mut cost = 0.0;
        for (m, &w) in self.weights.iter().enumerate() {
            let (q, qd, qdd) = self.state(&x, &self.node_basis[m]);
            let tau = self.model.rnea(&q, &qd, &qdd);
            for (t, wi) in tau.iter().zip(&self.problem.weights) {
                cost += w * wi * t * t;
            }
        }
        let states = self.instant_states(&x);
        let n = states.len();
        let mut torques: Vec<Option<[f64; N]>> = vec![None; n];
        let mut zmps: Vec<Option<[f64; 3]>> = vec![None; n];
        let mut forces: Vec<Option<[f64; 3]>> = vec![None; n];
        let mut g = Vec::with_capacity(self.rows.len());
        for (k, rw) in self.rows.iter().enumerate() {
            let at = self.row_instant[k];
            let (q, qd, qdd) = &states[at];
            let v = match rw.quantity {
                Quantity::Frame { frame, axis } => self.model.frame_position(frame, q)[axis],
                Quantity::Zmp { axis } => {
                    zmps[at].get_or_insert_with(|| self.model.zmp(q, qd, qdd))[axis]
                }
                Quantity::SupportForce { axis } => {
                    forces[at].get_or_insert_with(|| self.model.support_force(q, qd, qdd))[axis]
                }
                Quantity::Torque(j) => {
                    torques[at].get_or_insert_with(|| self.model.rnea(q, qd, qdd))[j]
                }
                Quantity::FrameRotation { frame, row: r, col } => {
                    self.model.frame_rotation(frame, q)[r][col]
                }
                Quantity::Joint(_) | Quantity::JointCombination(_) | Quantity::Mirror { .. } => {
                    unreachable!("linear rows are eliminated")
                }
            };
            g.push(v / rw.unit);
        }
        if !(cost.is_finite() && g.iter().all(|v| v.is_finite())) {
            return None;
        }
        let (max_viol, worst) = self.violation(y, &g);
        Some(Values {
            cost,
            g,
            max_viol,
            worst,
        })
    }

    /// The largest violation at `y` with nonlinear row values `g`, and the worst row (the
    /// linear inequalities hold by construction; their round-off counts all the same).
    fn violation(&self, y: &DVector<f64>, g: &[f64]) -> (f64, usize) {
        let (mut max_viol, mut worst) = (0.0, 0);
        for (k, (rw, &v)) in self.rows.iter().zip(g).enumerate() {
            let vi = rw.violation(v);
            if vi > max_viol {
                max_viol = vi;
                worst = k;
            }
        }
        for (_, a, b) in &self.lin {
            max_viol = f64::max(max_viol, (a.dot(y) - b).max(0.0));
        }
        (max_viol, worst)
    }

    /// Residuals, nonlinear constraint values and their Jacobians (in the full coefficients)
    /// at `x`.
    pub(super) fn eval_x(&self, x: &DVector<f64>) -> EvalX {
        let cols = x.len();
        let nres = self.weights.len() * N;
        let mut r = DVector::zeros(nres);
        let mut jx = DMatrix::zeros(nres, cols);
        let mut row = vec![0.0; cols];
        for (m, &w) in self.weights.iter().enumerate() {
            let (q, qd, qdd) = self.state(x, &self.node_basis[m]);
            let d = self.model.rnea_derivatives(&q, &qd, &qdd);
            for i in 0..N {
                let s = (w * self.problem.weights[i]).sqrt();
                r[m * N + i] = s * d.tau[i];
                let di = [&d.dtau_dq[i], &d.dtau_dqd[i], &d.dtau_dqdd[i]];
                self.chain(At::Node(m), di, &mut row);
                for (c, v) in row.iter().enumerate() {
                    jx[(m * N + i, c)] = s * v;
                }
            }
        }
        // Torque and ZMP rows at one instant (each joint's, each bound's) share one evaluation.
        let mut shared = Shared::new(self.instant_states(x));
        let mut g = Vec::with_capacity(self.rows.len());
        let mut gx = DMatrix::zeros(self.rows.len(), cols);
        for (k, rw) in self.rows.iter().enumerate() {
            let v = self.row_with_gradient(k, &mut shared, &mut row);
            for (c, v) in row.iter().enumerate() {
                gx[(k, c)] = *v / rw.unit;
            }
            g.push(v / rw.unit);
        }
        EvalX { r, jx, g, gx }
    }

    /// Nonlinear row `k`'s value (in the quantity's own units) at the states of `shared`, with
    /// its gradient in the full coefficients written to `row`; rows at one instant share the
    /// dynamics there.
    fn row_with_gradient(&self, k: usize, shared: &mut Shared<N>, row: &mut [f64]) -> f64 {
        let rw = &self.rows[k];
        let at = self.row_instant[k];
        let (q, qd, qdd) = shared.states[at];
        let zero = [0.0; N];
        match rw.quantity {
            Quantity::Frame { frame, axis } => {
                let jac = self.model.frame_jacobian(frame, &q);
                self.chain(At::Row(k), [&jac[axis], &zero, &zero], row);
                self.model.frame_position(frame, &q)[axis]
            }
            Quantity::Zmp { axis } => {
                let d = shared.zmps[at]
                    .get_or_insert_with(|| self.model.zmp_derivatives(&q, &qd, &qdd));
                let da = [&d.dzmp_dq[axis], &d.dzmp_dqd[axis], &d.dzmp_dqdd[axis]];
                self.chain(At::Row(k), da, row);
                d.zmp[axis]
            }
            Quantity::SupportForce { axis } => {
                let d = shared.forces[at]
                    .get_or_insert_with(|| self.model.support_force_derivatives(&q, &qd, &qdd));
                let da = [
                    &d.dforce_dq[axis],
                    &d.dforce_dqd[axis],
                    &d.dforce_dqdd[axis],
                ];
                self.chain(At::Row(k), da, row);
                d.force[axis]
            }
            Quantity::Torque(j) => {
                let d = shared.torques[at]
                    .get_or_insert_with(|| self.model.rnea_derivatives(&q, &qd, &qdd));
                let dj = [&d.dtau_dq[j], &d.dtau_dqd[j], &d.dtau_dqdd[j]];
                self.chain(At::Row(k), dj, row);
                d.tau[j]
            }
            Quantity::FrameRotation { frame, row: r, col } => {
                let rot = self.model.frame_rotation(frame, &q);
                let w = self.model.frame_angular_jacobian(frame, &q);
                let d = rotation_entry_gradient(&rot, &w, r, col);
                self.chain(At::Row(k), [&d, &zero, &zero], row);
                rot[r][col]
            }
            Quantity::Joint(_) | Quantity::JointCombination(_) | Quantity::Mirror { .. } => {
                unreachable!("linear rows are eliminated")
            }
        }
    }

    /// The gradient (reduced) of the Lagrangian `J + sum lambda_k g_k` at `y` for the nonlinear
    /// rows' multipliers `duals`, evaluating only the rows whose multiplier is not zero: what
    /// the curvature's differences need, a fraction of [`Nlp::eval`]'s work. `None` where it is
    /// not finite.
    pub(super) fn lagrangian_gradient_at(
        &self,
        y: &DVector<f64>,
        duals: &[f64],
    ) -> Option<DVector<f64>> {
        let x = self.x_of(y);
        let mut grad = DVector::zeros(x.len());
        let mut row = vec![0.0; x.len()];
        for (m, &w) in self.weights.iter().enumerate() {
            let (q, qd, qdd) = self.state(&x, &self.node_basis[m]);
            let d = self.model.rnea_derivatives(&q, &qd, &qdd);
            // `d sum_i (s_i tau_i)^2 = sum_i 2 s_i^2 tau_i d tau_i`, the joints' rows combined
            // before the one chain through the basis (it is linear): N times less work than
            // chaining each (the chains were most of the curvature's differences).
            let mut combined = [[0.0; N]; 3];
            for i in 0..N {
                let c = 2.0 * w * self.problem.weights[i] * d.tau[i];
                let di = [&d.dtau_dq[i], &d.dtau_dqd[i], &d.dtau_dqdd[i]];
                for (sum, di) in combined.iter_mut().zip(di) {
                    sum.iter_mut().zip(di).for_each(|(s, v)| *s += c * v);
                }
            }
            let [dq, dqd, dqdd] = &combined;
            self.chain(At::Node(m), [dq, dqd, dqdd], &mut row);
            grad.iter_mut().zip(&row).for_each(|(g, r)| *g += r);
        }
        let mut shared = Shared::new(self.instant_states(&x));
        for (k, &l) in duals.iter().enumerate().take(self.rows.len()) {
            if l != 0.0 {
                self.row_with_gradient(k, &mut shared, &mut row);
                let c = l / self.rows[k].unit;
                grad.iter_mut().zip(&row).for_each(|(g, r)| *g += c * r);
            }
        }
        let reduced = self.z.tr_mul(&grad);
        reduced.iter().all(|v| v.is_finite()).then_some(reduced)
    }

    /// The problem's initial guess, in reduced variables.
    pub(super) fn initial_y(&self) -> DVector<f64> {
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
    pub(super) fn project(&self, y: &DVector<f64>) -> Result<DVector<f64>, GaitError> {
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
            constraint: self.lin[worst].0.text(self.problem),
            violation: v,
        })
    }
}

/// The projection of `y` onto the linear inequalities `a' x <= b` in closed form, for the usual case
/// of a few violated rows: rows are added to a working set `W`, most violated first, and
/// `x = y - A_W' lambda` solves `A_W x = b_W`. Accepted only when `lambda >= 0` and `x`
/// satisfies every row (the projection QP's KKT conditions, so `x` is exactly its
/// solution); `None` otherwise, and the QP decides.
pub(super) fn project_on_violated(
    lin: &[(RowName, DVector<f64>, f64)],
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
pub(super) fn basis(t: f64, half: f64, d1: usize) -> Vec<[f64; 3]> {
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
pub(super) fn linear_row(q: &Quantity, t: f64, half: f64, d1: usize, nx: usize) -> DVector<f64> {
    let mut a = DVector::zeros(nx);
    // Terms `c * q_j^(d)(t_j)`: (joint, coefficient, time, derivative).
    let terms: Vec<(usize, f64, f64, usize)> = match q {
        Quantity::Joint(j) => vec![(*j, 1.0, t, 0)],
        Quantity::JointCombination(v) => v.iter().map(|&(j, c)| (j, c, t, 0)).collect(),
        Quantity::Mirror {
            joint,
            image,
            sign,
            derivative,
        } => vec![
            (*joint, 1.0, t, *derivative),
            (*image, -sign, -t, *derivative),
        ],
        _ => Vec::new(),
    };
    for (j, c, t, d) in terms {
        for (k, bk) in basis(t, half, d1).iter().enumerate() {
            a[j * d1 + k] += c * bk[d];
        }
    }
    a
}

/// `x = xp + Z y` spans `{x : E x = e}`; redundant rows are dropped by the rank test.
pub(super) fn null_space<const N: usize>(
    eq: &[(RowName, DVector<f64>, f64)],
    nx: usize,
    problem: &GaitProblem<N>,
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
        .filter(|&i| eig.eigenvalues[i] <= NULL * top)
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
        if v > CONSISTENT {
            return Err(GaitError::Infeasible {
                constraint: eq[r].0.text(problem),
                violation: v,
            });
        }
    }
    Ok((xp, z))
}

impl<M: GaitModel<N>, const N: usize> Nlp<'_, M, N> {
    pub(super) fn trajectory(&self, y: &DVector<f64>) -> Trajectory<N> {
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

#[cfg(test)]
mod tests {
    use super::*;

    pub(super) fn row(a: &[f64], b: f64) -> (RowName, DVector<f64>, f64) {
        let name = RowName {
            constraint: 0,
            t: None,
        };
        (name, DVector::from_column_slice(a), b)
    }

    #[test]
    pub(super) fn closed_form_projection_is_the_nearest_feasible_point() {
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
    pub(super) fn closed_form_projection_finds_a_corner_and_declines_a_wrong_active_set() {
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
