//! One start of the SQP: each iteration proposes a step (the QP), certifies the point when it
//! is close to a solution, judges the step by the merit function's actual against predicted
//! reduction, and takes or rejects it; the penalty, the trust region and the curvature follow.

use super::curvature::Curvature;
use super::elastic::{Elastic, Step};
use super::nlp::{Eval, Nlp, Values};
use super::penalty::Penalty;
use super::qp::tracing;
use super::trust_region::TrustRegion;
use super::Stop;
use super::{GaitError, SqpOptions, StartReport, ELASTIC_ZERO};
use crate::model::GaitModel;
use nalgebra::{DMatrix, DVector};

/// A step whose ratio of actual to predicted merit reduction is below this is rejected (or
/// corrected first).
const ACCEPT: f64 = 0.1;
/// Close to a solution: a step of at most this (its largest coordinate) from a feasible point.
const NEAR: f64 = 1e-2;
/// A step of at most this, close to a solution, has stalled unless it is converging; there the
/// step is judged by the merit function alone (the model's reduction is round-off).
const STALLED: f64 = 1e-6;
/// A step of at most this that the model does not favour ends the run: stationary up to
/// round-off.
const STATIONARY: f64 = 1e-10;
/// Accepted steps shrinking at least this much (tenfold) each time are converging, not stalled.
const CONVERGING: f64 = 0.1;
/// A taken step at most this share of the last contracted: a Newton step on a good curvature.
const CONTRACTING: f64 = 0.5;
/// The run stops after more QPs in a row that Clarabel could not solve.
const MAX_FAILED_QPS: usize = 8;
/// A predicted reduction at or below this share of the merit function does not judge a step.
const UNJUDGED: f64 = 1e-15;
/// The round-off of the merit function: the cost's relative, and the constraints' absolute (m,
/// amplified by the penalty). Reductions below it are noise, not failure.
const COST_ROUNDOFF: f64 = 1e-13;
const VIOLATION_ROUNDOFF: f64 = 1e-12;

/// The outcome of one start.
pub(super) struct Run {
    pub(super) y: DVector<f64>,
    pub(super) eval: Eval,
    pub(super) report: StartReport,
    pub(super) kkt: f64,
    pub(super) qp_solves: usize,
}

/// Everything one start carries from iteration to iteration.
struct State {
    /// The point and its values and derivatives.
    y: DVector<f64>,
    e: Eval,
    qp: Elastic,
    penalty: Penalty,
    region: TrustRegion,
    curvature: Curvature,
    steps: Steps,
    /// The last KKT residual computed (infinite until then).
    kkt: f64,
    iterations: usize,
    qp_solves: usize,
    /// QPs in a row that Clarabel could not solve.
    failures: usize,
}

/// The last QP's step and whether it was taken.
struct Steps {
    last: f64,
    taken: bool,
}

impl Steps {
    /// Whether `step` shrinks tenfold from a taken last one: converging, not stalled.
    fn converging(&self, step: f64) -> bool {
        self.taken && step <= CONVERGING * self.last
    }

    /// Whether `step` contracts from a taken last one.
    fn contracting(&self, step: f64) -> bool {
        self.taken && step <= CONTRACTING * self.last
    }

    /// A new QP's step, not (yet) taken.
    fn proposed(&mut self, step: f64) {
        self.last = step;
        self.taken = false;
    }
}

/// A QP's step from the point.
struct Proposal {
    p: DVector<f64>,
    /// The QP's elastic variable: positive when it violates the linearised rows.
    elastic: f64,
    duals: Vec<f64>,
    /// The step's largest coordinate (for the stopping tests) and its length (against the trust
    /// region, a ball).
    step: f64,
    length: f64,
}

impl Proposal {
    /// Whether the QP met its linearised rows.
    fn met(&self) -> bool {
        self.elastic <= ELASTIC_ZERO
    }
}

/// The merit function at the point and the reduction the QP's model predicts for a step.
struct Prediction {
    phi: f64,
    pred: f64,
    noise: f64,
    /// The model does not favour the step: its prediction is round-off.
    unjudged: bool,
}

impl Prediction {
    /// The ratio of the merit function's actual reduction to `pred` at a trial point of values
    /// `t` (`None`: not finite). An unjudged step's ratio is 1 if the merit function does not
    /// rise above its round-off, -1 otherwise.
    fn ratio(&self, penalty: &Penalty, t: &Option<Values>) -> f64 {
        let merit = match t {
            Some(t) => penalty.merit(t.cost, t.max_viol),
            None => f64::INFINITY,
        };
        if !self.unjudged {
            (self.phi - merit + self.noise) / self.pred
        } else if merit <= self.phi + self.noise {
            1.0
        } else {
            -1.0
        }
    }
}

/// What an iteration decided.
enum Flow {
    Next,
    Stop,
    Converged,
}

/// The trace on standard error (`GAITGEN_TRACE` set), timed from the start.
struct Trace {
    on: bool,
    started: std::time::Instant,
}

impl Trace {
    fn say(&self, line: impl FnOnce() -> String) {
        if self.on {
            eprintln!("{}", line());
        }
    }

    fn ms(&self) -> f64 {
        self.started.elapsed().as_secs_f64() * 1e3
    }
}

impl<M: GaitModel<N>, const N: usize> Nlp<'_, M, N> {
    /// One SQP run from `y0`.
    pub(super) fn run(
        &self,
        y0: DVector<f64>,
        opts: &SqpOptions,
        stop: Option<&Stop<'_, N>>,
    ) -> Result<Run, GaitError> {
        let trace = Trace {
            on: tracing(),
            started: std::time::Instant::now(),
        };
        let y = self.project(&y0)?;
        let e = self.eval(&y).ok_or_else(|| {
            GaitError::InvalidProblem(
                "the initial guess gives non-finite torques or constraints".into(),
            )
        })?;
        let ny = self.ny();
        let mut s = State {
            qp: Elastic::new(self, ny, opts),
            penalty: Penalty::new(e.cost, opts.initial_penalty),
            region: TrustRegion {
                radius: opts.initial_radius,
            },
            curvature: Curvature::new(ny),
            steps: Steps {
                last: f64::INFINITY,
                taken: false,
            },
            kkt: f64::INFINITY,
            iterations: 0,
            qp_solves: 0,
            failures: 0,
            y,
            e,
        };
        let mut converged = false;
        let mut stopped = false;
        while s.iterations < opts.max_iterations {
            s.iterations += 1;
            match self.iteration(&mut s, opts, &trace)? {
                Flow::Next => {}
                Flow::Stop => break,
                Flow::Converged => {
                    converged = true;
                    break;
                }
            }
            if stop.is_some_and(|stop| stop(&self.trajectory(&s.y))) {
                trace.say(|| "    stopped where the caller asked".into());
                stopped = true;
                break;
            }
        }
        if !converged && !stopped && s.e.max_viol <= opts.feasibility_tolerance {
            s.kkt = self.kkt_residual(&s.e, &s.y, opts.feasibility_tolerance.sqrt())?;
            converged = s.kkt <= opts.kkt_tolerance;
        }
        let report = StartReport {
            cost: s.e.cost,
            max_violation: s.e.max_viol,
            converged,
            iterations: s.iterations,
        };
        Ok(Run {
            y: s.y,
            eval: s.e,
            report,
            kkt: s.kkt,
            qp_solves: s.qp_solves,
        })
    }

    /// One iteration: the QP's step, the certificate close to a solution, the penalty, the
    /// step judged, then taken or rejected.
    fn iteration(
        &self,
        s: &mut State,
        opts: &SqpOptions,
        trace: &Trace,
    ) -> Result<Flow, GaitError> {
        let Some(prop) = self.propose(s)? else {
            s.penalty.forget();
            s.failures += 1;
            if s.failures > MAX_FAILED_QPS {
                return Ok(Flow::Stop);
            }
            s.region.after_failed_qp();
            return Ok(Flow::Next);
        };
        s.failures = 0;
        trace.say(|| {
            format!(
                "{:7.2} ms: it {:3} J {:.10} viol {:.2e} radius {:.2e} rho {:.1e} |p| {:.2e}",
                trace.ms(),
                s.iterations,
                s.e.cost,
                s.e.max_viol,
                s.region.radius,
                s.penalty.rho,
                prop.step
            )
        });
        if self.near(prop.step, &s.e, opts) && self.certify_before(s, &prop, opts, trace)? {
            return Ok(Flow::Converged);
        }
        let contracted = s.steps.contracting(prop.step);
        let previous = s.steps.last; // for the trace
        s.steps.proposed(prop.step);
        if s.penalty.raise_for(prop.elastic, prop.met()) {
            return Ok(Flow::Next);
        }
        if prop.met() {
            let l1 = prop.duals[..self.rows.len()].iter().map(|d| d.abs()).sum();
            s.penalty.lower_to_multipliers(l1);
        }
        let prediction = self.predict(s, &prop);
        // Close to a solution (a feasible point, a step below `STALLED`) the model's reduction
        // is itself round-off: the step is judged by the merit function alone, taken if that
        // does not rise above its round-off (shrinking the region there only made the QPs
        // worse, and a degenerate optimum went uncertified). Far from one, a step the model
        // does not favour was solved loosely by the QP, and a smaller region gives a
        // better-conditioned QP.
        let judged_alone = self.near(prop.step, &s.e, opts) && prop.step <= STALLED;
        if prediction.unjudged && !judged_alone {
            let stationary = prop.step <= STATIONARY;
            if stationary || !s.region.after_unjudged(prop.length) {
                return Ok(Flow::Stop);
            }
            return Ok(Flow::Next);
        }
        let (y_new, trial, ratio) = self.trial(s, &prop, &prediction, trace)?;
        self.trace_trial(s, &prediction, &trial, ratio, trace);
        let taken = match &trial {
            Some(values) if ratio >= ACCEPT => self.eval(&y_new).inspect(|t| {
                debug_assert!(values.agree(t), "the values and their derivatives' paths");
            }),
            _ => None,
        };
        let Some(t) = taken else {
            s.curvature.after_rejected();
            if !s.region.after_rejected(prop.length) {
                return Ok(Flow::Stop);
            }
            return Ok(Flow::Next);
        };
        let fills = s.region.filled_by(prop.length);
        self.take(s, &prop, y_new, t);
        if s.curvature.after_taken(fills, contracted) {
            trace.say(|| {
                format!(
                    "    curvature dropped: step {:.2e} after {previous:.2e}",
                    prop.step
                )
            });
        }
        if self.near(prop.step, &s.e, opts) && self.certify_after(s, &prop, opts, trace) {
            return Ok(Flow::Converged);
        }
        s.penalty.rescale(s.e.cost);
        s.region.after_taken(ratio, prop.length);
        Ok(Flow::Next)
    }

    /// Close to a solution: a short step from a feasible point.
    fn near(&self, step: f64, e: &Eval, opts: &SqpOptions) -> bool {
        step <= NEAR && e.max_viol <= opts.feasibility_tolerance
    }

    /// The QP's step at the point, with the penalty, trust region and curvature of the state;
    /// `None` when Clarabel gives no usable one.
    fn propose(&self, s: &mut State) -> Result<Option<Proposal>, GaitError> {
        let (sigma, rho, radius) = (s.penalty.sigma, s.penalty.rho, s.region.radius);
        let curvature = s.curvature.matrix();
        let sol =
            s.qp.solve(self, &s.e, &s.y, sigma, rho, radius, curvature, None)?;
        s.qp_solves += 1;
        Ok(sol.map(|Step { x, duals }| {
            let ny = self.ny();
            let p = x.rows(0, ny).into_owned();
            Proposal {
                step: p.amax(),
                length: p.norm(),
                elastic: x[ny],
                p,
                duals,
            }
        }))
    }

    /// Close to a solution, before the step: the first-order conditions checked with the QP's
    /// multipliers as the certificate (an upper bound on the residual, so a pass is a pass).
    /// Stalled without one (small steps, rejected or no longer contracting), where on a
    /// degenerate active set the QP's multipliers can be a poor certificate, every
    /// sign-feasible multiplier is searched. Whether the point is optimal.
    fn certify_before(
        &self,
        s: &mut State,
        prop: &Proposal,
        opts: &SqpOptions,
        trace: &Trace,
    ) -> Result<bool, GaitError> {
        let active = opts.feasibility_tolerance.sqrt();
        s.kkt = self.kkt_certificate(&s.e, &s.y, active, &prop.duals);
        trace.say(|| format!("    certificate {:.2e}", s.kkt));
        let stalled = prop.step <= STALLED && !s.steps.converging(prop.step);
        if s.kkt > opts.kkt_tolerance && stalled {
            s.kkt = s.kkt.min(self.kkt_residual(&s.e, &s.y, active)?);
        }
        Ok(s.kkt <= opts.kkt_tolerance)
    }

    /// Close to a solution, after a step taken: the QP's multipliers estimate those at the
    /// point it stepped to (with the curvature, to second order in the step), so they certify
    /// the new point before another QP is paid for there. Not certified, the curvature is
    /// differenced there unless one is in use. Whether the point is optimal.
    fn certify_after(
        &self,
        s: &mut State,
        prop: &Proposal,
        opts: &SqpOptions,
        trace: &Trace,
    ) -> bool {
        let active = opts.feasibility_tolerance.sqrt();
        s.kkt = self.kkt_certificate(&s.e, &s.y, active, &prop.duals);
        if s.kkt <= opts.kkt_tolerance {
            return true;
        }
        if !s.curvature.is_differenced() {
            s.curvature
                .differenced(self.curvature(&s.e, &s.y, &prop.duals));
            trace.say(|| format!("    curvature: {}", s.curvature.is_differenced()));
        }
        false
    }

    /// The merit function at the point and the model's reduction for the step, evaluated
    /// exactly at the step (not from the QP objective, which carries the interior-point
    /// tolerance).
    fn predict(&self, s: &State, prop: &Proposal) -> Prediction {
        let (e, p, pen) = (&s.e, &prop.p, &s.penalty);
        let phi = pen.merit(e.cost, e.max_viol);
        let curved = s.curvature.matrix().map_or(0.0, |c| 0.5 * p.dot(&(c * p)));
        let jp = &e.jr * p;
        let pred = pen.rho * (e.max_viol - self.linearised_violation(e, &s.y, p))
            - (pen.sigma * (2.0 * e.r.dot(&jp) + jp.norm_squared() + curved));
        Prediction {
            phi,
            pred,
            noise: COST_ROUNDOFF * pen.sigma * e.cost + pen.rho * VIOLATION_ROUNDOFF,
            unjudged: pred <= UNJUDGED * phi,
        }
    }

    /// The trial point of the step, its values (without derivatives: those only if it is taken)
    /// and its ratio; a poor ratio is corrected to second order when that gives an acceptable
    /// one.
    fn trial(
        &self,
        s: &mut State,
        prop: &Proposal,
        prediction: &Prediction,
        trace: &Trace,
    ) -> Result<(DVector<f64>, Option<Values>, f64), GaitError> {
        let y_new = &s.y + &prop.p;
        let trial = self.values(&y_new);
        let ratio = prediction.ratio(&s.penalty, &trial);
        let Some(t) = trial.as_ref().filter(|_| ratio < ACCEPT) else {
            return Ok((y_new, trial, ratio));
        };
        let at = Point {
            e: &s.e,
            y: &s.y,
            p: &prop.p,
            duals: &prop.duals,
        };
        let penalty = &s.penalty;
        let qp_model = (
            penalty.sigma,
            penalty.rho,
            s.region.radius,
            s.curvature.matrix(),
        );
        let ratio_of = |t: &Option<Values>| prediction.ratio(penalty, t);
        let (corrected, qps) =
            self.second_order(&mut s.qp, at, &t.g, qp_model, &ratio_of, trace.on)?;
        s.qp_solves += qps;
        Ok(match corrected.filter(|c| c.0 >= ACCEPT) {
            Some((r_c, y_c, t_c)) => (y_c, t_c, r_c),
            None => (y_new, trial, ratio),
        })
    }

    /// The trace's line on a trial point of values `t` and ratio `ratio`.
    fn trace_trial(
        &self,
        s: &State,
        prediction: &Prediction,
        trial: &Option<Values>,
        ratio: f64,
        trace: &Trace,
    ) {
        if let Some(t) = &trial {
            trace.say(|| {
                format!(
                    "    ratio {ratio:.3}: predicted {:.3e}, cost {:.3e}, violation {:.3e}, \
                     worst `{}`",
                    prediction.pred,
                    s.penalty.sigma * (s.e.cost - t.cost),
                    s.e.max_viol - t.max_viol,
                    self.worst_name(t.worst)
                )
            });
        }
    }

    /// Takes the step to `y_new`, of values and derivatives `t`. Only a step whose QP met its
    /// linearised rows gives a secant pair: an elastic QP's multipliers are the penalty's (up
    /// to 1e6 against a cost of 1), and a pair built with them made `S` 8,000 times the
    /// Gauss-Newton Hessian, after which Clarabel failed on every QP (seen at 1.4 m/s, step
    /// length 0.42 m).
    fn take(&self, s: &mut State, prop: &Proposal, y_new: DVector<f64>, t: Eval) {
        if prop.met() {
            let taken_step = &y_new - &s.y;
            let pair = self.secant_pair(&s.e, &t, &taken_step, &prop.duals);
            s.curvature.secant_update(&taken_step, &pair);
        }
        s.y = y_new;
        s.e = t;
        s.steps.taken = true;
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
