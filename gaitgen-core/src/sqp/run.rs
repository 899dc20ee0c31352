//! One start of the SQP: the trust-region, penalty and merit rules that take or reject each
//! QP's step, and the stopping test on the KKT residual.

use super::elastic::{Elastic, Step};
use super::nlp::{Eval, Nlp, Values};
use super::penalty::Penalty;
use super::qp::tracing;
use super::secant::Secant;
use super::trust_region::TrustRegion;
use super::{GaitError, SqpOptions, StartReport, ELASTIC_ZERO};
use crate::model::GaitModel;
use nalgebra::{DMatrix, DVector};

/// A step whose ratio of actual to predicted merit reduction is below this is rejected (or
/// corrected first).
const ACCEPT: f64 = 0.1;

/// The outcome of one start.
pub(super) struct Run {
    pub(super) y: DVector<f64>,
    pub(super) eval: Eval,
    pub(super) report: StartReport,
    pub(super) kkt: f64,
    pub(super) qp_solves: usize,
}

impl<M: GaitModel<N>, const N: usize> Nlp<'_, M, N> {
    /// One SQP run from `y0`.
    pub(super) fn run(&self, y0: DVector<f64>, opts: &SqpOptions) -> Result<Run, GaitError> {
        let trace = tracing();
        let started = std::time::Instant::now();
        let ny = self.ny();
        let mut y = self.project(&y0)?;
        let mut e = self.eval(&y).ok_or_else(|| {
            GaitError::InvalidProblem(
                "the initial guess gives non-finite torques or constraints".into(),
            )
        })?;
        let mut qp = Elastic::new(self, ny, opts.working_set_rows);
        let mut pen = Penalty::new(e.cost, opts.initial_penalty);
        let mut region = TrustRegion {
            radius: opts.initial_radius,
        };
        let mut kkt = f64::INFINITY;
        let mut iterations = 0;
        let mut qp_solves = 0;
        let mut converged = false;
        let mut failures = 0;
        // The Lagrangian's curvature beyond Gauss-Newton, computed close to a solution and
        // kept while steps succeed and, from the second on, contract or fill the trust region;
        // with the number of steps taken on it.
        let mut curvature: Option<DMatrix<f64>> = None;
        let mut curvature_steps = 0;
        // Until then, and whenever it is dropped, the quasi-Newton estimate of the same.
        let mut secant = Secant::new(ny);
        // The last QP's step, and whether it was taken: accepted steps that shrink tenfold at
        // a time are converging, not stalled.
        let mut last_step = f64::INFINITY;
        let mut last_taken = false;
        // Close to a solution: a short step from a feasible point.
        let near = |step: f64, e: &Eval| step <= 1e-2 && e.max_viol <= opts.feasibility_tolerance;
        while iterations < opts.max_iterations {
            iterations += 1;
            let model_curvature = curvature.as_ref().or(secant.matrix());
            let (sigma, rho, radius) = (pen.sigma, pen.rho, region.radius);
            let sol = qp.solve(self, &e, &y, sigma, rho, radius, model_curvature, None)?;
            qp_solves += 1;
            let Some(Step { x: sol, duals }) = sol else {
                pen.forget();
                failures += 1;
                if failures > 8 {
                    break;
                }
                region.after_failed_qp();
                continue;
            };
            failures = 0;
            let p = sol.rows(0, ny).into_owned();
            // The step's largest coordinate (for the stopping tests) and its length (against
            // the trust region, a ball).
            let step = p.amax();
            let length = p.norm();
            if trace {
                eprintln!(
                    "{:7.2} ms: it {iterations:3} J {:.10} viol {:.2e} radius {:.2e} rho {:.1e} |p| {:.2e}",
                    started.elapsed().as_secs_f64() * 1e3,
                    e.cost,
                    e.max_viol,
                    radius,
                    rho,
                    step
                );
            }
            // Near a solution, check the first-order conditions themselves, with the QP's
            // multipliers as the certificate (an upper bound on the residual, so a pass is a
            // pass); the full search runs only when stalled, and at the end.
            if near(step, &e) {
                let active = opts.feasibility_tolerance.sqrt();
                kkt = self.kkt_certificate(&e, &y, active, &duals);
                if trace {
                    eprintln!("    certificate {kkt:.2e}");
                }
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
            // Newton steps on the curvature contract. Short steps that do not (inside the trust
            // region, no shorter than half the last) are taken on a stale one, computed at a
            // point and with multipliers left behind: its wrong curvature keeps them short and
            // the run crawls (seen: 130 steps of 1e-4, none contracting).
            let contracted = last_taken && step <= 0.5 * last_step;
            let previous = last_step; // for the trace
            last_step = step;
            last_taken = false;
            // The elastic variable: positive when the QP violates the linearised constraints.
            let t = sol[ny];
            let met = t <= ELASTIC_ZERO;
            if pen.raise_for(t, met) {
                continue;
            }
            if met {
                pen.lower_to_multipliers(duals[..self.rows.len()].iter().map(|d| d.abs()).sum());
            }
            let (sigma, rho) = (pen.sigma, pen.rho);
            let phi = pen.merit(e.cost, e.max_viol);
            // The model's reduction, evaluated exactly at the step (not from the QP objective,
            // which carries the interior-point tolerance).
            let curved = model_curvature.map_or(0.0, |c| 0.5 * p.dot(&(c * &p)));
            let pred = rho * (e.max_viol - self.linearised_violation(&e, &y, &p))
                - (sigma * (2.0 * e.r.dot(&(&e.jr * &p)) + (&e.jr * &p).norm_squared() + curved));
            // Round-off of the merit function: the cost to ~1e-13 relative, the constraints to
            // ~1e-12 m (amplified by the penalty). Reductions below it are noise, not failure.
            let noise = 1e-13 * sigma * e.cost + rho * 1e-12;
            // A step the model does not favour was solved loosely by the QP. Far from a
            // solution a smaller trust region gives a better-conditioned QP. Close to one (a
            // feasible point, a step below 1e-6) the model's reduction is itself round-off:
            // the step is judged by the merit function alone, taken if that does not rise
            // above its round-off (shrinking the region there only made the QPs worse, and a
            // degenerate optimum went uncertified).
            let unjudged = pred <= 1e-15 * phi;
            if unjudged && !(near(step, &e) && step <= 1e-6) {
                if step <= 1e-10 {
                    break; // the model predicts no progress: stationary up to round-off
                }
                if !region.after_unjudged(length) {
                    break;
                }
                continue;
            }
            let merit = |t: &Option<Values>| match t {
                Some(t) => pen.merit(t.cost, t.max_viol),
                None => f64::INFINITY,
            };
            let ratio_of = |t: &Option<Values>| {
                if unjudged {
                    if merit(t) <= phi + noise {
                        1.0
                    } else {
                        -1.0
                    }
                } else {
                    (phi - merit(t) + noise) / pred
                }
            };
            let mut y_new = &y + &p;
            // The trial point's values alone: its derivatives only if it is taken.
            let mut trial = self.values(&y_new);
            let mut ratio = ratio_of(&trial);
            if ratio < ACCEPT {
                if let Some(t) = &trial {
                    let at = Point {
                        e: &e,
                        y: &y,
                        p: &p,
                        duals: &duals,
                    };
                    let qp_model = (sigma, rho, region.radius, model_curvature);
                    let (corrected, qps) =
                        self.second_order(&mut qp, at, &t.g, qp_model, &ratio_of, trace)?;
                    qp_solves += qps;
                    if let Some((r_c, y_c, t_c)) = corrected.filter(|c| c.0 >= ACCEPT) {
                        y_new = y_c;
                        trial = t_c;
                        ratio = r_c;
                    }
                }
            }
            if trace {
                if let Some(t) = &trial {
                    eprintln!(
                        "    ratio {ratio:.3}: predicted {pred:.3e}, cost {:.3e}, violation {:.3e}, \
                         worst `{}`",
                        sigma * (e.cost - t.cost),
                        e.max_viol - t.max_viol,
                        self.worst_name(t.worst)
                    );
                }
            }
            let taken = match &trial {
                Some(values) if ratio >= ACCEPT => self.eval(&y_new).inspect(|t| {
                    debug_assert!(values.agree(t), "the values and their derivatives' paths");
                }),
                _ => None,
            };
            if let Some(t) = taken {
                let taken_step = &y_new - &y;
                // Only a step whose QP met its linearised rows gives a secant pair: an elastic
                // QP's multipliers are the penalty's (up to 1e6 against a cost of 1), and a pair
                // built with them made `S` 8,000 times the Gauss-Newton Hessian, after which
                // Clarabel failed on every QP (seen at 1.4 m/s, step length 0.42 m).
                if met {
                    secant.update(&taken_step, &self.secant_pair(&e, &t, &taken_step, &duals));
                }
                y = y_new;
                e = t;
                last_taken = true;
                if curvature.is_some() {
                    curvature_steps += 1;
                    let inside = !region.filled_by(length);
                    if curvature_steps >= 2 && inside && !contracted {
                        if trace {
                            eprintln!(
                                "    curvature dropped: step {step:.2e} after {previous:.2e}"
                            );
                        }
                        curvature = None;
                    }
                }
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
                        curvature_steps = 0;
                        if trace {
                            eprintln!("    curvature: {}", curvature.is_some());
                        }
                    }
                }
                pen.rescale(e.cost);
                region.after_taken(ratio, length);
            } else {
                curvature = None;
                secant.reset();
                if !region.after_rejected(length) {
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

    /// Second-order correction of a step whose trial point at `y + p` has constraint values
    /// `g` and a poor ratio (against the Maratos effect): the least-norm step back onto the QP's
    /// active rows, then, if that does not do, the QP re-solved with the constraints' values
    /// seen at the trial point. Returns the better correction tried (ratio, point, values), and
    /// the QPs it solved.
    #[allow(clippy::type_complexity)]
    fn second_order(
        &self,
        qp: &mut Elastic,
        at: Point<'_>,
        g: &[f64],
        (sigma, rho, radius, curvature): (f64, f64, f64, Option<&DMatrix<f64>>),
        ratio_of: &dyn Fn(&Option<Values>) -> f64,
        trace: bool,
    ) -> Result<(Option<(f64, DVector<f64>, Option<Values>)>, usize), GaitError> {
        let Point { e, y, p, duals } = at;
        let y_new = y + p;
        let mut corrected = self.correction(e, y, p, g, duals).map(|d| {
            let y_c = &y_new + d;
            let t_c = self.values(&y_c);
            (ratio_of(&t_c), y_c, t_c)
        });
        if trace {
            if let Some((r_c, ..)) = &corrected {
                eprintln!("    least-norm correction: ratio {r_c:.3}");
            }
        }
        let mut qps = 0;
        if corrected.as_ref().is_none_or(|c| c.0 < ACCEPT) {
            let soc = Some((g, p));
            if let Some(s) = qp.solve(self, e, y, sigma, rho, radius, curvature, soc)? {
                qps += 1;
                let y_c = y + s.x.rows(0, self.ny());
                let t_c = self.values(&y_c);
                let r_c = ratio_of(&t_c);
                if trace {
                    eprintln!("    second-order QP: ratio {r_c:.3}");
                }
                corrected = Some((r_c, y_c, t_c));
            }
        }
        Ok((corrected, qps))
    }
}

/// A point, the step from it and the QP's multipliers: what a correction is built from.
#[derive(Clone, Copy)]
struct Point<'a> {
    e: &'a Eval,
    y: &'a DVector<f64>,
    p: &'a DVector<f64>,
    duals: &'a [f64],
}
