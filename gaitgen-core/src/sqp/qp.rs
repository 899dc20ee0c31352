//! A Clarabel QP with a fixed sparsity pattern, set up once and updated in place.
//!
//! Clarabel has no warm start, but it can update `P`, `q`, `A`, `b` of a problem whose sparsity
//! does not change, which skips the symbolic analysis. The SQP's QPs all share one pattern: the
//! matrices are assembled dense and read through a fixed list of positions (zeros included, so
//! the pattern never depends on the values; `CscMatrix::from(dense)` would drop them).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};

/// Whether `GAITGEN_TRACE` is set (read once).
static TRACE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();

/// Whether `GAITGEN_TRACE` asks for each QP's outcome on stderr.
pub(super) fn tracing() -> bool {
    *TRACE.get_or_init(|| std::env::var_os("GAITGEN_TRACE").is_some())
}

/// A fixed sparsity pattern over a dense matrix.
#[derive(Clone, Debug)]
struct Pattern {
    rows: usize,
    cols: usize,
    colptr: Vec<usize>,
    rowval: Vec<usize>,
}

impl Pattern {
    fn new(rows: usize, cols: usize, keep: impl Fn(usize, usize) -> bool) -> Pattern {
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        for c in 0..cols {
            for r in 0..rows {
                if keep(r, c) {
                    rowval.push(r);
                }
            }
            colptr.push(rowval.len());
        }
        Pattern {
            rows,
            cols,
            colptr,
            rowval,
        }
    }

    fn values(&self, m: &DMatrix<f64>) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.rowval.len());
        for c in 0..self.cols {
            for &r in &self.rowval[self.colptr[c]..self.colptr[c + 1]] {
                v.push(m[(r, c)]);
            }
        }
        v
    }

    fn csc(&self, m: &DMatrix<f64>) -> CscMatrix<f64> {
        CscMatrix::new(
            self.rows,
            self.cols,
            self.colptr.clone(),
            self.rowval.clone(),
            self.values(m),
        )
    }
}

/// The outcome of one QP solve.
#[derive(Clone, Debug)]
pub struct QpSolution {
    /// Primal solution.
    pub x: DVector<f64>,
    /// Dual solution (one per constraint row).
    pub z: DVector<f64>,
    /// Clarabel's status.
    pub status: SolverStatus,
}

impl QpSolution {
    /// Whether the status gives a usable primal-dual point.
    pub fn usable(&self) -> bool {
        matches!(
            self.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved | SolverStatus::InsufficientProgress
        ) && self.x.iter().all(|v| v.is_finite())
            && self.z.iter().all(|v| v.is_finite())
    }
}

/// `min x'Px/2 + q'x  s.t.  A x + s = b,  s in {0}^eq x R+^(rest) x SOC^ball`, re-solved with new
/// values.
pub struct Qp {
    p_pattern: Pattern,
    a_pattern: Pattern,
    cones: Vec<SupportedConeT<f64>>,
    solver: Option<DefaultSolver<f64>>,
}

impl std::fmt::Debug for Qp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Qp")
            .field("vars", &self.p_pattern.cols)
            .field("rows", &self.a_pattern.rows)
            .finish()
    }
}

fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .equilibrate_enable(false)
        .max_iter(100)
        .iterative_refinement_enable(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .build()
        .expect("valid Clarabel settings")
}

impl Qp {
    /// A QP whose `P` is non-zero where `p_keep` (upper triangle only is used) and whose `A` is
    /// non-zero where `a_keep`; the first `eq_rows` rows of `A` are equalities.
    pub fn new(
        vars: usize,
        rows: usize,
        eq_rows: usize,
        p_keep: impl Fn(usize, usize) -> bool,
        a_keep: impl Fn(usize, usize) -> bool,
    ) -> Qp {
        Qp::with_ball(vars, rows, eq_rows, 0, p_keep, a_keep)
    }

    /// The same, with the last `ball` rows in a second-order cone `s_0 >= |(s_1, s_2, ...)|`
    /// (a Euclidean ball on the variables).
    pub fn with_ball(
        vars: usize,
        rows: usize,
        eq_rows: usize,
        ball: usize,
        p_keep: impl Fn(usize, usize) -> bool,
        a_keep: impl Fn(usize, usize) -> bool,
    ) -> Qp {
        let mut cones = Vec::new();
        if eq_rows > 0 {
            cones.push(SupportedConeT::ZeroConeT(eq_rows));
        }
        if rows > eq_rows + ball {
            cones.push(SupportedConeT::NonnegativeConeT(rows - eq_rows - ball));
        }
        if ball > 0 {
            cones.push(SupportedConeT::SecondOrderConeT(ball));
        }
        Qp {
            p_pattern: Pattern::new(vars, vars, |r, c| r <= c && p_keep(r, c)),
            a_pattern: Pattern::new(rows, vars, a_keep),
            cones,
            solver: None,
        }
    }

    /// Solves with the given data (`p` symmetric; its upper triangle is read).
    pub fn solve(
        &mut self,
        p: &DMatrix<f64>,
        q: &DVector<f64>,
        a: &DMatrix<f64>,
        b: &DVector<f64>,
    ) -> Result<QpSolution, String> {
        let qv: Vec<f64> = q.iter().copied().collect();
        let bv: Vec<f64> = b.iter().copied().collect();
        match &mut self.solver {
            None => {
                let solver = DefaultSolver::new(
                    &self.p_pattern.csc(p),
                    &qv,
                    &self.a_pattern.csc(a),
                    &bv,
                    &self.cones,
                    settings(),
                )
                .map_err(|e| format!("Clarabel setup failed: {e}"))?;
                self.solver = Some(solver);
            }
            Some(s) => {
                let err =
                    |e: clarabel::solver::DataUpdateError| format!("Clarabel update failed: {e}");
                s.update_P(&self.p_pattern.values(p)).map_err(err)?;
                s.update_q(&qv).map_err(err)?;
                s.update_A(&self.a_pattern.values(a)).map_err(err)?;
                s.update_b(&bv).map_err(err)?;
            }
        }
        let solver = self.solver.as_mut().expect("set up above");
        solver.solve();
        let mut sol = &solver.solution;
        // An infeasibility claim or a numerical failure is checked once more on the data
        // equilibrated (Clarabel's Ruiz scaling, set up afresh), and the second answer stands.
        // The SQP's elastic QPs are feasible and bounded by construction: such claims on them
        // come from their scaling (a penalty of 1e6 against a cost of 1), which the equilibrated
        // solve handles. A genuinely infeasible QP (a start's projection onto contradictory
        // linear rows) is claimed infeasible twice.
        let retry;
        if matches!(
            sol.status,
            SolverStatus::DualInfeasible
                | SolverStatus::AlmostDualInfeasible
                | SolverStatus::PrimalInfeasible
                | SolverStatus::AlmostPrimalInfeasible
                | SolverStatus::NumericalError
        ) {
            let mut equilibrated = DefaultSolver::new(
                &self.p_pattern.csc(p),
                &qv,
                &self.a_pattern.csc(a),
                &bv,
                &self.cones,
                DefaultSettings {
                    equilibrate_enable: true,
                    ..settings()
                },
            )
            .map_err(|e| format!("Clarabel setup failed: {e}"))?;
            equilibrated.solve();
            retry = equilibrated.solution;
            sol = &retry;
        }
        if tracing() {
            eprintln!(
                "clarabel: {:?} in {} iterations, {:.1} us ({} rows)",
                sol.status,
                sol.iterations,
                sol.solve_time * 1e6,
                a.nrows()
            );
        }
        Ok(QpSolution {
            x: DVector::from_column_slice(&sol.x),
            z: DVector::from_column_slice(&sol.z),
            status: sol.status,
        })
    }
}
