//! Repair: continuation follows a branch of local optima, so where two branches cross in cost it
//! can stay on the costlier one for a stretch of its line, and a line never sees a branch that
//! its neighbours found. After the sweep, each cell whose gait stands far from a neighbour's (a
//! branch boundary: farther than [`JUMP`] times the atlas's median distance between neighbouring
//! gaits) is warm-started from that neighbour's gait when the neighbour's branch may be the
//! cheaper one there, and the lowest cost wins. The neighbours of a cell that changes are tried
//! from its new gait, round after round until no cell improves. A trial stops as soon as its
//! iterate comes within the median distance of the cell's own gait: it has entered the cell's own
//! basin, and would end at the optimum the cell already holds. A trial depends only on the gait
//! it starts from (and a stopped one was bound for the cell's gait, which a later change only
//! lowers), so no other is repeated. Each round starts from the gaits the previous one left, in
//! cell order, so the repaired atlas does not depend on the schedule.

use super::grid::Grid;
use super::sweep::{rescale, Finished, SweepOptions};
use super::{CellResult, GaitFamily};
use crate::problem::GaitProblem;
use crate::sqp::{self, GaitSolution, SqpOptions};
use crate::trajectory::Trajectory;
use rayon::prelude::*;
use std::collections::{BTreeMap, HashSet};
use std::time::Instant;

/// A neighbour's gait is tried where it stands this many times the median distance between
/// neighbouring gaits from the cell's own. Along a branch neighbours differ by one grid step
/// (0.012-0.014 rad at the median on biped4's default grid); across a branch boundary by
/// 0.1-0.3 rad.
pub(super) const JUMP: f64 = 5.0;

/// The SQP iterations a trial may take. On biped4's default grids the trials that lowered a
/// cost took 4 iterations at the median and 73 at most; the few that never converged ran to the
/// sweep's limit of 200 and took up to a third of the repair's QPs.
const TRIAL_ITERATIONS: usize = 80;

/// A trial replaces a cell's gait when its cost is lower than the cell's by more than this,
/// relative: closer, the two are one optimum reached twice.
const BETTER: f64 = 1e-9;

/// What the repair did.
#[derive(Debug)]
pub(super) struct Repair<const N: usize> {
    /// The cells whose gait it replaced, in cell order, with the QPs of every trial at them.
    pub(super) cells: Vec<CellResult<N>>,
    /// Warm starts tried.
    pub(super) trials: usize,
    /// Their QPs.
    pub(super) qp_solves: usize,
}

/// The largest angle (rad) between gait `a`, carried to `b`'s half period `T`, and `b` over the
/// step `t` in `[-T, T]`, bounded by the sum over the powers of normalised time `s = t / T` of
/// the coefficients' differences (reached at `s = 1` when their signs agree). In normalised time
/// a gait's coefficient of `s^k` is `c_k T^k`, so `a` needs no carrying: only its powers beyond
/// `b`'s are dropped, as a warm start drops them.
pub(super) fn distance<const N: usize>(a: &Trajectory<N>, b: &Trajectory<N>) -> f64 {
    (0..N)
        .map(|i| {
            let (mut ta, mut tb, mut sum) = (1.0, 1.0, 0.0);
            for (k, &y) in b.coefficients[i].iter().enumerate() {
                let x = a.coefficients[i].get(k).copied().unwrap_or(0.0);
                sum += (y * tb - x * ta).abs();
                ta *= a.half_period;
                tb *= b.half_period;
            }
            sum
        })
        .fold(0.0, f64::max)
}

/// The median distance between the converged gaits of neighbouring cells.
fn median_step<const N: usize>(grid: &Grid, cells: &BTreeMap<usize, Finished<N>>) -> f64 {
    let mut d: Vec<f64> = Vec::new();
    for (&cell, f) in cells {
        let Some(a) = f.seed() else { continue };
        for n in grid.neighbours(cell).into_iter().filter(|&n| n > cell) {
            if let Some(b) = cells.get(&n).and_then(Finished::seed) {
                d.push(distance(b, a));
            }
        }
    }
    d.sort_by(f64::total_cmp);
    d.get(d.len() / 2).copied().unwrap_or(0.0)
}

/// Whether neighbour `n`'s branch may be the cheaper one at `cell`: its cost carried on to the
/// cell along the grid line through `n` (linearly, from the cell beyond `n` when that one is on
/// `n`'s branch) is below the cell's. Where the branch's cost is convex along the line the
/// extrapolation is below it, so a cheaper branch is not passed over; where it is concave, it can
/// be (docs/atlas.md counts how often).
fn promising<const N: usize>(
    grid: &Grid,
    cells: &BTreeMap<usize, Finished<N>>,
    cell: usize,
    n: usize,
    jump: f64,
) -> bool {
    let Some(current) = cells.get(&cell).filter(|f| f.converged) else {
        return true;
    };
    let source = &cells[&n];
    // The cell beyond `n`, on the line from `cell` through `n`.
    let beyond = (2 * n)
        .checked_sub(cell)
        .filter(|b| grid.neighbours(n).contains(b));
    let slope = beyond
        .and_then(|b| cells.get(&b))
        .filter(|b| {
            let (Some(g), Some(h)) = (b.seed(), source.seed()) else {
                return false;
            };
            distance(g, h) <= jump
        })
        .map_or(0.0, |b| source.cost - b.cost);
    source.cost + slope < current.cost
}

/// Whether `trial` is a better gait for a cell that holds `current`.
fn improves<const N: usize>(trial: &GaitSolution<N>, current: &Finished<N>) -> bool {
    trial.converged && (!current.converged || trial.cost < current.cost * (1.0 - BETTER))
}

/// Repairs `cells` (every finished cell of the grid) in place; returns the cells it changed.
pub(super) fn repair<F: GaitFamily<N>, const N: usize>(
    family: &F,
    grid: &Grid,
    opts: &SweepOptions,
    cells: &mut BTreeMap<usize, Finished<N>>,
) -> Repair<N> {
    let median = median_step(grid, cells);
    let jump = JUMP * median;
    let warm = SqpOptions {
        starts: 1,
        max_iterations: opts.warm.max_iterations.min(TRIAL_ITERATIONS),
        ..opts.warm.clone()
    };
    let mut out = Repair {
        cells: Vec::new(),
        trials: 0,
        qp_solves: 0,
    };
    let mut changed: BTreeMap<usize, CellResult<N>> = BTreeMap::new();
    // Per cell, the QPs of the trials at it.
    let mut spent: BTreeMap<usize, usize> = BTreeMap::new();
    // (cell, neighbour) pairs tried since the neighbour last changed.
    let mut tried: HashSet<(usize, usize)> = HashSet::new();
    // Each round lowers a cost or certifies a cell; the bound only guards against a cycle.
    for _round in 0..grid.cells() {
        let trials: Vec<(usize, usize)> = cells
            .iter()
            .flat_map(|(&cell, f)| {
                let tried = &tried;
                let cells = &*cells;
                grid.neighbours(cell).into_iter().filter_map(move |n| {
                    let source = cells.get(&n)?.seed()?;
                    let far = || f.seed().is_none_or(|g| distance(source, g) > jump);
                    let new = !tried.contains(&(cell, n));
                    (new && far() && promising(grid, cells, cell, n, jump)).then_some((cell, n))
                })
            })
            .collect();
        if trials.is_empty() {
            break;
        }
        let results: Vec<_> = trials
            .par_iter()
            .map(|&(cell, n)| {
                let t0 = Instant::now();
                let problem = family.problem_without_start(&grid.values(cell)).ok()?;
                let mut start = problem.clone();
                let source = cells[&n].seed().expect("a trial's source has a gait");
                start.initial = rescale(source, problem.half_period, problem.degree);
                // Within a grid step of the cell's gait the trial is on the cell's branch and
                // bound for its optimum. Run to the end, 91 trials on biped4's default grid (at
                // `--step-height-tol 0.05`) ended within 1e-7 of the cell's cost, and took 1212
                // of the repair's 2523 QPs.
                let own = cells[&cell].seed();
                let home = |g: &Trajectory<N>| own.is_some_and(|own| distance(g, own) <= median);
                let (r, qps) = sqp::solve_counting_until(family.model(), &start, &warm, &home);
                Some((problem, r.ok(), qps, t0.elapsed().as_secs_f64() * 1e3))
            })
            .collect();
        tried.extend(trials.iter().copied());
        // Per cell, the lowest-cost trial that improves it (the first neighbour on a tie).
        let mut best: BTreeMap<usize, (GaitProblem<N>, GaitSolution<N>, f64)> = BTreeMap::new();
        for (&(cell, _), result) in trials.iter().zip(results) {
            let Some((problem, solution, qps, ms)) = result else {
                continue;
            };
            out.trials += 1;
            out.qp_solves += qps;
            *spent.entry(cell).or_default() += qps;
            let Some(s) = solution.filter(|s| improves(s, &cells[&cell])) else {
                continue;
            };
            if best.get(&cell).is_none_or(|b| s.cost < b.1.cost) {
                best.insert(cell, (problem, s, ms));
            }
        }
        if best.is_empty() {
            break;
        }
        for (cell, (problem, s, ms)) in best {
            let (t0, qps) = (Instant::now(), spent[&cell]);
            let mut result =
                CellResult::solved(family, &problem, cell, grid.values(cell), s, qps, t0, true);
            result.solve_ms = ms;
            cells.insert(cell, result.finished());
            changed.insert(cell, result);
            // A trial depends only on its source's gait: those from this cell are new.
            tried.retain(|&(_, source)| source != cell);
        }
    }
    out.cells = changed.into_values().collect();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gait_is_at_no_distance_from_itself_carried_to_another_period() {
        let a = Trajectory::<2> {
            half_period: 0.4,
            coefficients: [vec![0.1, -0.5, 2.0], vec![-0.3, 1.0, 0.25]],
        };
        // The same shape in normalised time over a period 1.5 times as long.
        let b = Trajectory::<2> {
            half_period: 0.6,
            coefficients: std::array::from_fn(|i| rescale(&a, 0.6, 2)[i].clone()),
        };
        assert!(distance(&a, &b) < 1e-15, "{}", distance(&a, &b));
        // Shifting one joint by 0.2 rad and tilting it by 0.1 rad over the step: 0.3 at s = 1.
        let mut c = b.clone();
        c.coefficients[1][0] += 0.2;
        c.coefficients[1][1] += 0.1 / 0.6;
        assert!(
            (distance(&a, &c) - 0.3).abs() < 1e-15,
            "{}",
            distance(&a, &c)
        );
        assert!(
            (distance(&c, &a) - 0.3).abs() < 1e-15,
            "{}",
            distance(&c, &a)
        );
    }
}
