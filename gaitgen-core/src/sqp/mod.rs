//! Sequential quadratic programming on Clarabel: Fletcher's S-l1-QP with a trust region.
//!
//! Variables are the polynomial coefficients in normalised time `s = t / T` (so that every
//! variable is an angle, well scaled). Linear equalities (joint constraints such as
//! `theta_1 = -theta_2`, eq 28) are eliminated once through a null-space basis `x = x_p + Z y`,
//! which also removes their redundancy (eleven grid samples of a cubic identity have rank four);
//! linear inequalities stay hard rows of every QP and hold exactly from the (projected) start on.
//!
//! Each iteration linearises the frame, ZMP and torque constraints and solves one convex
//! subproblem: the Gauss-Newton model of the cost (eq 20 is a weighted sum of squared torques,
//! so `H = 2 J_r' J_r` is positive semidefinite by construction), the linearised constraints
//! made elastic with one l-infinity slack (so the subproblem is always feasible, even when the
//! linearisation is not), and a Euclidean trust region (a second-order cone: the subproblem is
//! a convex cone program, which Clarabel solves as it does a QP). Steps are accepted on the
//! merit function `phi = J + rho * max(violation)` by the ratio of actual to predicted
//! reduction; the penalty `rho` grows while the subproblem's slack stays positive and follows
//! its multipliers once it is zero. Iterations stop on the KKT residual, not on a count.
//!
//! One module per piece: `nlp` (the problem in reduced variables: values, Jacobians, the
//! null space of the linear equalities, the projection of a start), `elastic` (the QP of an
//! iteration), `polish` (its interior-point solution made exact on the active set it
//! identifies), `run` (one start: the step, its ratio and the stopping tests), `penalty` (the
//! merit function's weights and when they move), `trust_region` (the radius and its rules),
//! `correction` (the least-norm second-order correction of a rejected step), `secant` (the
//! quasi-Newton curvature of the global phase), `certificate` (the Lagrangian's curvature near
//! a solution and the KKT residual that stops the iteration), and `qp` (Clarabel with a fixed
//! sparsity pattern).

mod certificate;
mod correction;
mod curvature;
mod elastic;
mod nlp;
mod penalty;
mod polish;
mod qp;
mod rng;
mod run;
mod secant;
mod trust_region;

use crate::model::GaitModel;
use crate::problem::{Bound, GaitProblem};
use crate::trajectory::Trajectory;
use nalgebra::DVector;
use nlp::{Nlp, Sense};
use rng::SplitMix64;
use run::Run;

/// A multiplier counts as binding above this fraction of the largest one.
const BINDING: f64 = 1e-9;

/// Per constraint (nonlinear rows, then linear rows): whether its multiplier in `duals` binds.
fn binding(duals: &[f64]) -> Vec<bool> {
    let largest = duals.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    duals.iter().map(|d| d.abs() > BINDING * largest).collect()
}

/// The elastic variable at or below this is zero: the QP met its linearised rows (the penalty
/// follows its multipliers, the step gives a secant pair, the polish holds `t >= 0`).
const ELASTIC_ZERO: f64 = 1e-9;

/// Largest penalty on the constraint violation, against the cost scaled to O(1).
const RHO_MAX: f64 = 1e6;

/// Two starts whose costs agree to this (relative) reached the same optimum.
const SAME_OPTIMUM: f64 = 1e-6;

/// Settings of the SQP.
#[derive(Clone, Debug, PartialEq)]
pub struct SqpOptions {
    /// Iteration limit per start (a safeguard: convergence is judged by the KKT residual).
    pub max_iterations: usize,
    /// Tolerance on the relative KKT residual (stationarity and complementarity).
    pub kkt_tolerance: f64,
    /// Tolerance on the constraint violation (m or rad).
    pub feasibility_tolerance: f64,
    /// Initial trust-region radius: the largest Euclidean length of the first step (rad, on
    /// the normalised coefficients).
    pub initial_radius: f64,
    /// Number of starts: the first is the problem's initial guess, the others are seeded
    /// perturbations of it.
    pub starts: usize,
    /// Seed of the perturbations.
    pub seed: u64,
    /// Size of the perturbations (rad, on each normalised coefficient).
    pub perturbation: f64,
    /// QPs with more linearised and linear rows than this are solved on a working set (the
    /// rows near their bounds, grown until the solution satisfies every row: the same solution,
    /// in less time); `usize::MAX` solves every QP whole. The default, 0, uses the working set
    /// on every QP: on biped4's 67-row QPs it is about 25% faster (the biped4 atlas: same optima,
    /// 8624 QPs instead of 8651), on the human's 800-row QPs 25 times.
    pub working_set_rows: usize,
    /// The penalty `rho` on the violation at the start, against the cost scaled to 1. It grows
    /// while the QPs' elastic variable stays positive; a start next to a solution (an atlas's
    /// warm start), whose multipliers the penalty must exceed, saves the re-solves that raise it
    /// from a higher value.
    pub initial_penalty: f64,
    /// Whether the first QP of a start (and any other without the last QP's active set)
    /// first tries, as its active set, the rows at their bounds at the start. A start next to a
    /// solution (an atlas's warm start) mostly holds that solution's active set, and its first
    /// QP then needs no interior point: on biped4's atlas 995 of about 1540 first QPs, a fifth of
    /// the atlas's instructions. From a cold start the guess fails, at the cost of trying it:
    /// off by default, on in `SweepOptions::default().warm`.
    pub guess_active_set: bool,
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
            working_set_rows: 0,
            initial_penalty: 10.0,
            guess_active_set: false,
        }
    }
}

pub use crate::error::GaitError;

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
    /// The worst violation of the grid constraints between the grid's points, sampled at
    /// [`BETWEEN_GRID_STEPS`](crate::problem::BETWEEN_GRID_STEPS) steps of each interval: what
    /// the grid leaves unchecked (`None` without grid constraints).
    pub between_grid: Option<crate::problem::SampledViolation>,
    /// Every start, in order.
    pub starts: Vec<StartReport>,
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
        assert_eq!(
            c.len(),
            self.variables(),
            "GaitNlp: {} coefficients given, the NLP has N * (degree + 1) = {}",
            c.len(),
            self.variables()
        );
        DVector::from_fn(self.variables(), |r, _| c[r] * self.chain_factor(r))
    }

    /// `T^k` for variable `r` (coefficient of `t^k`): `d a_k / d c_k` of `a_k = c_k T^k`.
    fn chain_factor(&self, r: usize) -> f64 {
        self.0.problem.half_period.powi((r % self.0.d1) as i32)
    }

    /// The cost J (eq 20) and its gradient.
    ///
    /// # Panics
    /// If `c` does not hold [`GaitNlp::variables`] coefficients.
    pub fn cost(&self, c: &[f64]) -> (f64, Vec<f64>) {
        let e = self.0.eval_x(&self.to_internal(c));
        let g = e.jx.tr_mul(&e.r) * 2.0;
        (
            e.r.norm_squared(),
            (0..self.variables())
                .map(|r| g[r] * self.chain_factor(r))
                .collect(),
        )
    }

    /// Every scalar constraint row with its value and gradient: linear joint rows first, then
    /// frame and ZMP rows.
    ///
    /// # Panics
    /// If `c` does not hold [`GaitNlp::variables`] coefficients.
    pub fn constraints(&self, c: &[f64]) -> Vec<ConstraintRow> {
        let x = self.to_internal(c);
        let e = self.0.eval_x(&x);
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
                name: name.text(self.0.problem),
                value: a.dot(&x),
                bound: bound(*sense, *t),
                gradient: scale(a.iter().copied().collect()),
            });
        }
        for (k, rw) in self.0.rows.iter().enumerate() {
            let u = rw.unit;
            out.push(ConstraintRow {
                name: rw.name.text(self.0.problem),
                value: u * e.g[k],
                bound: bound(rw.sense, u * rw.target),
                gradient: scale(e.gx.row(k).iter().map(|g| u * g).collect()),
            });
        }
        out
    }
}

/// Optimises the gait: one SQP run per start, the best feasible result returned. The starts
/// run on all cores (rayon's global pool: `RAYON_NUM_THREADS` sets its size); each is
/// deterministic and the best is chosen in start order, so the result does not depend on the
/// number of threads.
pub fn solve<M: GaitModel<N> + Sync, const N: usize>(
    model: &M,
    problem: &GaitProblem<N>,
    opts: &SqpOptions,
) -> Result<GaitSolution<N>, GaitError> {
    solve_counting(model, problem, opts).0
}

/// [`solve`], with the QPs it solved over all starts, also when it fails (an atlas counts the
/// work spent on infeasible cells).
pub fn solve_counting<M: GaitModel<N> + Sync, const N: usize>(
    model: &M,
    problem: &GaitProblem<N>,
    opts: &SqpOptions,
) -> (Result<GaitSolution<N>, GaitError>, usize) {
    solve_runs(model, problem, opts, None)
}

/// Whether a run may end where it stands, asked of its iterate's gait after every iteration.
pub type Stop<'a, const N: usize> = dyn Fn(&Trajectory<N>) -> bool + Sync + 'a;

/// [`solve_counting`], each start ending as soon as `stop` holds of its iterate. A start that
/// ends so is reported as it stands, not converged and not certified. A caller that knows where a
/// start is bound (a continuation that has solved the same problem from elsewhere) saves the
/// rest of its iterations.
pub fn solve_counting_until<M: GaitModel<N> + Sync, const N: usize>(
    model: &M,
    problem: &GaitProblem<N>,
    opts: &SqpOptions,
    stop: &Stop<'_, N>,
) -> (Result<GaitSolution<N>, GaitError>, usize) {
    solve_runs(model, problem, opts, Some(stop))
}

/// The starts, each run to convergence, to its limit or until `stop` holds; the best of them.
fn solve_runs<M: GaitModel<N> + Sync, const N: usize>(
    model: &M,
    problem: &GaitProblem<N>,
    opts: &SqpOptions,
    stop: Option<&Stop<'_, N>>,
) -> (Result<GaitSolution<N>, GaitError>, usize) {
    use rayon::prelude::*;
    let nlp = match Nlp::new(model, problem) {
        Ok(n) => n,
        Err(e) => return (Err(e), 0),
    };
    let y_init = nlp.initial_y();
    let mut rng = SplitMix64::new(opts.seed);
    let starts_y: Vec<DVector<f64>> = (0..opts.starts.max(1))
        .map(|s| {
            if s == 0 {
                y_init.clone()
            } else {
                y_init.map(|v| v + rng.uniform(-opts.perturbation, opts.perturbation))
            }
        })
        .collect();
    let runs: Vec<Result<Run, GaitError>> = starts_y
        .into_par_iter()
        .map(|y0| nlp.run(y0, opts, stop))
        .collect();
    let mut best: Option<Run> = None;
    let mut least_infeasible: Option<Run> = None;
    let mut starts = Vec::new();
    let mut qp_solves = 0;
    for (s, run) in runs.into_iter().enumerate() {
        let run = match run {
            Ok(r) => r,
            // A perturbed start whose torques are not finite is skipped; the first is an error.
            Err(GaitError::InvalidProblem(_)) if s > 0 => continue,
            Err(e) => return (Err(e), qp_solves),
        };
        qp_solves += run.qp_solves;
        starts.push(run.report.clone());
        let feasible = run.eval.max_viol <= opts.feasibility_tolerance;
        if feasible {
            // The lowest cost wins; between costs equal to 1e-6 (the same optimum reached
            // twice), a converged run wins over one that stalled, whichever is lower. Within
            // the feasibility tolerance a stalled run can undercut the optimum: one at a
            // violation of 4e-9 sat 1.0e-7 below it (the multipliers weigh a violation by about
            // 300), another, at KKT 1.8e-6, 1.9e-9. Distinct optima differ by far more (0.03% at
            // least among an atlas's branches).
            let better = |b: &Run| {
                let tie = (run.eval.cost - b.eval.cost).abs() <= SAME_OPTIMUM * b.eval.cost;
                if tie && run.report.converged != b.report.converged {
                    run.report.converged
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
    let result = match best {
        Some(run) => {
            let trajectory = nlp.trajectory(&run.y);
            let between_grid =
                problem.worst_between_grid(model, &trajectory, crate::problem::BETWEEN_GRID_STEPS);
            Ok(GaitSolution {
                trajectory,
                between_grid,
                cost: run.eval.cost,
                iterations: run.report.iterations,
                qp_solves,
                converged: run.report.converged,
                kkt_residual: run.kkt,
                max_violation: run.eval.max_viol,
                starts,
            })
        }
        None => match least_infeasible {
            None => Err(GaitError::InvalidProblem(
                "no start gave finite torques and constraints".into(),
            )),
            Some(run) => Err(GaitError::Infeasible {
                constraint: nlp.worst_name(run.eval.worst),
                violation: run.eval.max_viol * nlp.worst_unit(run.eval.worst),
            }),
        },
    };
    (result, qp_solves)
}
