//! The gait atlas: every gait of a grid of parameters, optimised and measured.
//!
//! The paper measures two gaits and leaves a statistically significant number of parameter sets
//! to future work (section 7); an atlas sweeps them. A [`GaitFamily`] maps the swept values
//! (speed, step length, ...) to a gait problem and measures its solution; a [`Grid`] lists the
//! cells; [`run`] solves the cells of one [`Shard`] on all cores and streams each result to
//! `atlas.csv` (and its gait to `gaits.jsonl`) as it finishes, so that an interrupted run, even
//! by `kill -9`, resumes where it stopped; [`merge`] joins the shards of a batch job.
//!
//! **Continuation.** The grid's lines run along its last axis. The first cell of each line (the
//! spine) is solved in line order; each line, as soon as its first cell is solved, solves its
//! cells in order on rayon's pool. A cell tries, in turn, the secant through the last two
//! converged gaits of its path (when the three cells lie on one line of the grid), the last
//! converged gait alone, and the cold multi-start. A warm start carries each gait's shape in
//! normalised time `t / T` to the cell's own `T` and runs one SQP start. Every cell's start
//! therefore depends only on the grid, never on the thread count, the shard or an interruption:
//! the atlas is the same whatever the schedule (only `solve_ms`, a wall time, varies).
//!
//! Modules: `family` (a gait specification and its measures), `grid` (ranges, cells, lines, shards), `sweep` (the continuation), `store` (the
//! files: streaming, resuming, merging).

mod error;
mod family;
mod grid;
mod repair;
mod store;
mod sweep;

pub use error::AtlasError;
pub use family::{SpecFamily, SPEC_PARAMETERS};
pub use grid::{Axis, Grid, Range, Shard};
pub use store::{merge, read_table, Manifest, Row, Table};
pub use sweep::{rescale, sweep, Finished, SweepOptions};

use crate::model::GaitModel;
use crate::problem::GaitProblem;
use crate::sqp::{GaitError, GaitSolution};
use crate::trajectory::Trajectory;
use std::fmt;
use std::path::Path;
use std::str::FromStr;

/// A family of gait problems indexed by the swept parameters, with the measures of an atlas.
pub trait GaitFamily<const N: usize>: Sync {
    /// The compiled model.
    type Model: GaitModel<N> + Sync;

    /// The model.
    fn model(&self) -> &Self::Model;

    /// The problem of one cell, from the swept values in axis order. An `Err` (say, a step the
    /// legs cannot reach) makes the cell infeasible, with the error's constraint as its reason.
    fn problem(&self, values: &[f64]) -> Result<GaitProblem<N>, GaitError>;

    /// The problem of one cell for a warm start, which replaces its `initial`: a family whose
    /// start is costly to build may leave it out. By default [`GaitFamily::problem`].
    fn problem_without_start(&self, values: &[f64]) -> Result<GaitProblem<N>, GaitError> {
        self.problem(values)
    }

    /// Names of the measure columns, in the order of [`GaitFamily::measure`].
    fn measure_names(&self) -> Vec<String>;

    /// The measures of a cell's gait.
    fn measure(&self, problem: &GaitProblem<N>, solution: &GaitSolution<N>) -> Vec<f64>;
}

/// The outcome of a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// The SQP met its KKT and feasibility tolerances.
    Converged,
    /// A feasible gait that is not certified optimal, or a solver failure.
    NotConverged,
    /// No start reached a feasible gait; the reason names the worst-violated constraint.
    Infeasible,
}

impl Status {
    /// The CSV spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::NotConverged => "not_converged",
            Status::Infeasible => "infeasible",
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Status {
    type Err = AtlasError;

    fn from_str(s: &str) -> Result<Status, AtlasError> {
        match s {
            "converged" => Ok(Status::Converged),
            "not_converged" => Ok(Status::NotConverged),
            "infeasible" => Ok(Status::Infeasible),
            _ => Err(AtlasError::Parse(format!("`{s}` is not a cell status"))),
        }
    }
}

/// One solved cell.
#[derive(Clone, Debug, PartialEq)]
pub struct CellResult<const N: usize> {
    /// Its index in the grid (row-major).
    pub index: usize,
    /// The swept values, in axis order.
    pub values: Vec<f64>,
    /// The outcome.
    pub status: Status,
    /// Why it is not converged: the binding constraint of an infeasible cell, the KKT residual
    /// of an unconverged one; empty when converged.
    pub reason: String,
    /// The family's measures (empty when infeasible).
    pub measures: Vec<f64>,
    /// The returned gait's cost, the objective the SQP minimised (NaN without a gait).
    pub cost: f64,
    /// SQP iterations of the returned start.
    pub iterations: usize,
    /// QPs solved for the cell: the warm start's and, where it failed, the cold multi-start's.
    pub qp_solves: usize,
    /// Wall time of the cell (ms).
    pub solve_ms: f64,
    /// Whether the returned gait came from the warm start.
    pub warm: bool,
    /// Relative KKT residual of the returned gait (NaN without one).
    pub kkt_residual: f64,
    /// Largest constraint violation of the returned gait, or of the best infeasible point.
    pub max_violation: f64,
    /// The returned gait's worst violation between the grid's points
    /// ([`GaitSolution::between_grid`]).
    pub between_grid: Option<crate::problem::SampledViolation>,
    /// The gait.
    pub gait: Option<Trajectory<N>>,
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Cells of the run's shard.
    pub cells: usize,
    /// Of them, found finished on disk (a resumed run).
    pub resumed: usize,
    /// Newly solved cells per status: converged, not converged, infeasible.
    pub statuses: [usize; 3],
    /// QPs of the newly solved cells.
    pub qp_solves: usize,
    /// Newly solved cells whose gait came from a warm start.
    pub warm: usize,
    /// QPs of those cells.
    pub warm_qp_solves: usize,
    /// Newly solved cells with a gait from the cold multi-start, and their QPs (with the warm
    /// starts that failed before it): what a cell costs without continuation.
    pub cold: (usize, usize),
    /// The repair of branch boundaries: cells it improved, warm starts it tried, their QPs
    /// (also in `qp_solves`).
    pub repaired: (usize, usize, usize),
}

/// Solves the atlas's cells of `opts.shard` into `dir` (created if needed): `atlas.json` (what
/// the atlas is), `atlas.csv` (a row per cell, sorted by cell when the run ends) and
/// `gaits.jsonl` (each gait's coefficients). A folder holding part of the same atlas resumes: its
/// finished cells are kept and not solved again; a folder holding another atlas is an error.
/// `progress(done, total)` sees the count of finished cells of the shard.
pub fn run<F: GaitFamily<N>, const N: usize>(
    family: &F,
    grid: &Grid,
    manifest: &Manifest,
    opts: &SweepOptions,
    dir: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Summary, AtlasError> {
    let (store, done) = store::Store::open::<N>(dir, manifest, grid, opts.shard)?;
    let total = (0..grid.lines()).filter(|&l| opts.shard.owns(l)).count() * grid.line_len();
    let count = std::sync::atomic::AtomicUsize::new(done.len());
    progress(done.len(), total);
    let mut new = sweep(family, grid, opts, &done, &|cell| {
        store.append(cell)?;
        let n = count.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        progress(n, total);
        Ok(())
    })?;
    let sweep_qps: usize = new.iter().map(|c| c.qp_solves).sum();
    let mut repaired = (0, 0, 0);
    if opts.repair && !opts.cold_only && opts.shard == Shard::WHOLE {
        let mut cells: std::collections::BTreeMap<_, _> = (done.iter())
            .map(|(&k, f)| (k, f.clone()))
            .chain(new.iter().map(|c| (c.index, c.finished())))
            .collect();
        let r = repair::repair(family, grid, opts, &mut cells);
        repaired = (r.cells.len(), r.trials, r.qp_solves);
        for mut cell in r.cells {
            // The cell's QPs: the sweep's (this run's or a resumed one's) and its trials'.
            let at = new.binary_search_by_key(&cell.index, |c| c.index);
            cell.qp_solves += at.map_or_else(|_| done[&cell.index].qp_solves, |k| new[k].qp_solves);
            store.replace(&cell)?;
            match at {
                Ok(k) => new[k] = cell,
                Err(k) => new.insert(k, cell),
            }
        }
    }
    store.finish()?;
    let mut statuses = [0; 3];
    for c in &new {
        statuses[c.status as usize] += 1;
    }
    Ok(Summary {
        cells: total,
        resumed: done.len(),
        statuses,
        qp_solves: sweep_qps + repaired.2,
        warm: new.iter().filter(|c| c.warm).count(),
        warm_qp_solves: new.iter().filter(|c| c.warm).map(|c| c.qp_solves).sum(),
        cold: new
            .iter()
            .filter(|c| !c.warm && c.gait.is_some())
            .fold((0, 0), |(n, q), c| (n + 1, q + c.qp_solves)),
        repaired,
    })
}
