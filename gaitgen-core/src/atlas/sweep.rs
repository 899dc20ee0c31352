//! Solving the cells: continuation along the spine and the lines, cold multi-starts where it
//! fails, the shard's lines on all cores.

use super::grid::{Grid, Shard};
use super::AtlasError;
use super::{CellResult, GaitFamily, Status};
use crate::sqp::{self, GaitError, GaitSolution, SqpOptions};
use crate::trajectory::Trajectory;
use std::collections::HashMap;
use std::time::Instant;

/// How the cells are solved.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepOptions {
    /// The SQP of a cold cell (the first of the spine, and wherever a warm start fails): its
    /// `starts` are the multi-start.
    pub cold: SqpOptions,
    /// The SQP of a warm start (one start: `starts` is ignored). Its default starts with the
    /// penalty at 100 instead of 10: near a neighbour's solution the first QP at 10 is mostly
    /// re-solved at 100 (8663 QPs instead of 9497 on the biped4 atlas of `gaitgen atlas`). It
    /// guesses its first QP's active set from the rows at their bounds at the start
    /// (`guess_active_set`).
    pub warm: SqpOptions,
    /// Solve every cell cold (no continuation): the baseline warm starts are measured against.
    pub cold_only: bool,
    /// After the sweep, repair the branch boundaries (module `repair`): on a run of the whole
    /// grid that is not `cold_only`.
    pub repair: bool,
    /// This run's share of the lines.
    pub shard: Shard,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            cold: SqpOptions {
                starts: 16,
                ..SqpOptions::default()
            },
            warm: SqpOptions {
                initial_penalty: 100.0,
                guess_active_set: true,
                ..SqpOptions::default()
            },
            cold_only: false,
            repair: true,
            shard: Shard::WHOLE,
        }
    }
}

/// What continuation needs of a finished cell: whether it converged, and its gait.
#[derive(Clone, Debug, PartialEq)]
pub struct Finished<const N: usize> {
    /// Status `converged`.
    pub converged: bool,
    /// The gait's cost (NaN without one).
    pub cost: f64,
    /// The QPs the cell took.
    pub qp_solves: usize,
    /// The gait, when one was found.
    pub gait: Option<Trajectory<N>>,
}

impl<const N: usize> Finished<N> {
    /// The gait a neighbour may start from: a converged one.
    pub(super) fn seed(&self) -> Option<&Trajectory<N>> {
        self.gait.as_ref().filter(|_| self.converged)
    }
}

/// `trajectory`'s shape in normalised time `s = t / T` carried to a cell of half period
/// `half_period` and degree `degree` (higher powers dropped, missing ones zero): the warm start.
pub fn rescale<const N: usize>(
    trajectory: &Trajectory<N>,
    half_period: f64,
    degree: usize,
) -> [Vec<f64>; N] {
    let ratio = trajectory.half_period / half_period;
    std::array::from_fn(|i| {
        (0..=degree)
            .map(|k| {
                trajectory.coefficients[i]
                    .get(k)
                    .map_or(0.0, |c| c * ratio.powi(k as i32))
            })
            .collect()
    })
}

/// The last two converged gaits of a path through the grid (a line, or the spine), with their
/// cells' values: the predictor of the next cell's start.
#[derive(Clone, Debug, Default)]
struct Continuation<const N: usize> {
    /// Oldest first.
    gaits: Vec<(Vec<f64>, Trajectory<N>)>,
}

impl<const N: usize> Continuation<N> {
    fn push(&mut self, values: Vec<f64>, gait: &Trajectory<N>) {
        if self.gaits.len() == 2 {
            self.gaits.remove(0);
        }
        self.gaits.push((values, gait.clone()));
    }

    /// The starts of the cell at `values`, best first: when the last two gaits and the cell lie
    /// on one line of the grid, the secant through the two (first order in the step); then the
    /// last gait carried to the cell's `T` (zeroth order, for where the path bends).
    fn starts(&self, values: &[f64], half_period: f64, degree: usize) -> Vec<[Vec<f64>; N]> {
        let Some((v1, g1)) = self.gaits.last() else {
            return Vec::new();
        };
        let c1 = rescale(g1, half_period, degree);
        let secant = self
            .gaits
            .len()
            .checked_sub(2)
            .map(|i| &self.gaits[i])
            .and_then(|(v0, g0)| Some((collinear(v0, v1, values)?, g0)))
            .map(|(s, g0)| {
                let c0 = rescale(g0, half_period, degree);
                std::array::from_fn(|i| {
                    c1[i]
                        .iter()
                        .zip(&c0[i])
                        .map(|(a, b)| a + s * (a - b))
                        .collect()
                })
            });
        secant.into_iter().chain([c1]).collect()
    }
}

/// `s` with `v = v1 + s (v1 - v0)`, when there is one.
fn collinear(v0: &[f64], v1: &[f64], v: &[f64]) -> Option<f64> {
    let d: Vec<f64> = v1.iter().zip(v0).map(|(a, b)| a - b).collect();
    let k = (0..d.len()).max_by(|&a, &b| d[a].abs().total_cmp(&d[b].abs()))?;
    if d[k] == 0.0 {
        return None;
    }
    let s = (v[k] - v1[k]) / d[k];
    let on_line =
        (0..d.len()).all(|i| (v[i] - v1[i] - s * d[i]).abs() <= 1e-9 * (1.0 + v[i].abs()));
    (on_line && s > 0.0).then_some(s)
}

/// Solves the cells of `opts.shard`: the spine (every line's first cell, each warm-started from
/// the converged ones before it) in order on the calling thread, and each of the shard's lines,
/// as soon as its first cell is solved, as a task of rayon's current pool, each cell warm-started
/// from the converged cells before it on its line. Cells in `done` (a resumed run's) are not
/// solved again; their gaits seed their neighbours as a fresh solve would, so a resumed atlas
/// equals an uninterrupted one. `finished` sees each newly solved cell of the shard as soon as it
/// is solved. Returns the newly solved cells, in cell order.
pub fn sweep<F: GaitFamily<N>, const N: usize>(
    family: &F,
    grid: &Grid,
    opts: &SweepOptions,
    done: &HashMap<usize, Finished<N>>,
    finished: &(dyn Fn(&CellResult<N>) -> Result<(), AtlasError> + Sync),
) -> Result<Vec<CellResult<N>>, AtlasError> {
    let len = grid.line_len();
    let shard = opts.shard;
    let new = std::sync::Mutex::new(Vec::new());
    let error = std::sync::Mutex::new(None::<AtlasError>);
    let keep = |cell: CellResult<N>| match finished(&cell) {
        Ok(()) => new.lock().expect("not poisoned").push(cell),
        Err(e) => {
            error.lock().expect("not poisoned").get_or_insert(e);
        }
    };
    // The spine runs on this thread, in order; each of the shard's lines is handed to the pool
    // as soon as its first cell is solved, so the lines overlap the rest of the spine.
    rayon::scope(|scope| {
        let mut spine = Continuation::default();
        for line in 0..grid.lines() {
            let index = line * len;
            let state = match done.get(&index) {
                Some(d) => d.clone(),
                None => {
                    let cell = solve_cell(family, grid, index, &spine, opts);
                    let state = cell.finished();
                    if shard.owns(line) {
                        keep(cell);
                    }
                    state
                }
            };
            if let Some(g) = state.seed() {
                spine.push(grid.values(index), g);
            }
            if !shard.owns(line) {
                continue;
            }
            let seed = spine.gaits.last().cloned();
            let keep = &keep;
            scope.spawn(move |_| {
                let mut path = Continuation::default();
                if let Some((values, gait)) = seed {
                    path.push(values, &gait);
                }
                for k in 1..len {
                    let index = line * len + k;
                    let state = match done.get(&index) {
                        Some(d) => d.clone(),
                        None => {
                            let cell = solve_cell(family, grid, index, &path, opts);
                            let state = cell.finished();
                            keep(cell);
                            state
                        }
                    };
                    if let Some(g) = state.seed() {
                        path.push(grid.values(index), g);
                    }
                }
            });
        }
    });
    if let Some(e) = error.into_inner().expect("not poisoned") {
        return Err(e);
    }
    let mut new = new.into_inner().expect("not poisoned");
    new.sort_by_key(|c| c.index);
    Ok(new)
}

/// One cell: the warm starts of its path, the cold multi-start when there are none or none
/// converges.
fn solve_cell<F: GaitFamily<N>, const N: usize>(
    family: &F,
    grid: &Grid,
    index: usize,
    path: &Continuation<N>,
    opts: &SweepOptions,
) -> CellResult<N> {
    let t0 = Instant::now();
    let values = grid.values(index);
    // Without a warm start the cell needs the problem's own start; with one, not yet.
    let cold_start = opts.cold_only || path.gaits.is_empty();
    let problem = if cold_start {
        family.problem(&values)
    } else {
        family.problem_without_start(&values)
    };
    let problem = match problem {
        Ok(p) => p,
        Err(e) => return CellResult::failed(index, values, &e, 0, t0),
    };
    let model = family.model();
    let mut qp_solves = 0;
    let mut warm_result: Option<GaitSolution<N>> = None;
    let starts = if cold_start {
        Vec::new()
    } else {
        path.starts(&values, problem.half_period, problem.degree)
    };
    for initial in starts {
        let mut warm = problem.clone();
        warm.initial = initial;
        let options = SqpOptions {
            starts: 1,
            ..opts.warm.clone()
        };
        let (r, qps) = sqp::solve_counting(model, &warm, &options);
        qp_solves += qps;
        if let Ok(s) = r {
            if s.converged {
                return CellResult::solved(family, &problem, index, values, s, qp_solves, t0, true);
            }
            if warm_result.as_ref().is_none_or(|w| s.cost < w.cost) {
                warm_result = Some(s);
            }
        }
    }
    let problem = if cold_start {
        problem
    } else {
        match family.problem(&values) {
            Ok(p) => p,
            Err(e) => return CellResult::failed(index, values, &e, qp_solves, t0),
        }
    };
    let (cold, qps) = sqp::solve_counting(model, &problem, &opts.cold);
    qp_solves += qps;
    match (cold, warm_result) {
        // Neither converged: the lower cost.
        (Ok(c), Some(w)) if !c.converged && w.cost < c.cost => {
            CellResult::solved(family, &problem, index, values, w, qp_solves, t0, true)
        }
        (Ok(c), _) => CellResult::solved(family, &problem, index, values, c, qp_solves, t0, false),
        (Err(_), Some(w)) => {
            CellResult::solved(family, &problem, index, values, w, qp_solves, t0, true)
        }
        (Err(e), None) => CellResult::failed(index, values, &e, qp_solves, t0),
    }
}

impl<const N: usize> CellResult<N> {
    pub(super) fn finished(&self) -> Finished<N> {
        Finished {
            converged: self.status == Status::Converged,
            cost: self.cost,
            qp_solves: self.qp_solves,
            gait: self.gait.clone(),
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn solved<F: GaitFamily<N>>(
        family: &F,
        problem: &crate::problem::GaitProblem<N>,
        index: usize,
        values: Vec<f64>,
        s: GaitSolution<N>,
        qp_solves: usize,
        t0: Instant,
        warm: bool,
    ) -> CellResult<N> {
        let measures = family.measure(problem, &s);
        let (status, reason) = if s.converged {
            (Status::Converged, String::new())
        } else {
            (
                Status::NotConverged,
                format!(
                    "KKT residual {:.1e} above the tolerance after {} iterations",
                    s.kkt_residual, s.iterations
                ),
            )
        };
        CellResult {
            index,
            values,
            status,
            reason,
            measures,
            cost: s.cost,
            iterations: s.iterations,
            qp_solves,
            solve_ms: t0.elapsed().as_secs_f64() * 1e3,
            warm,
            kkt_residual: s.kkt_residual,
            max_violation: s.max_violation,
            between_grid: s.between_grid,
            gait: Some(s.trajectory),
        }
    }

    fn failed(
        index: usize,
        values: Vec<f64>,
        e: &GaitError,
        qp_solves: usize,
        t0: Instant,
    ) -> CellResult<N> {
        let (status, reason, violation) = match e {
            GaitError::Infeasible {
                constraint,
                violation,
            } => (Status::Infeasible, constraint.clone(), *violation),
            other => (Status::NotConverged, other.to_string(), f64::NAN),
        };
        CellResult {
            index,
            values,
            status,
            reason,
            measures: Vec::new(),
            cost: f64::NAN,
            iterations: 0,
            qp_solves,
            solve_ms: t0.elapsed().as_secs_f64() * 1e3,
            warm: false,
            kkt_residual: f64::NAN,
            max_violation: violation,
            between_grid: None,
            gait: None,
        }
    }
}
