//! The gait optimisation: NLP derivatives, optimality of the returned gait, the measures'
//! closed forms and bounds, and the errors of infeasible or invalid problems.

mod common;

use gaitgen::measures::{self, RmsConvention, PAPER_FEET};
use gaitgen::paper::{self, GaitParams, PaperOptions};
use gaitgen::sqp::{self, GaitError, GaitNlp, SqpOptions};
use gaitgen::{gait_model, Bound, Constraint, GaitModel, Quantity, When};

gait_model!("models/biped4.urdf");

fn flatten(c: &[Vec<f64>; 4]) -> Vec<f64> {
    c.iter().flatten().copied().collect()
}

fn options() -> SqpOptions {
    SqpOptions {
        starts: 4,
        ..SqpOptions::default()
    }
}

#[test]
fn nlp_gradients_match_finite_differences() {
    let problem = paper::biped4_problem::<Biped4>(
        &paper::HUMAN_LIKE,
        &PaperOptions {
            zmp_foot: Some(measures::HUMAN),
            ..PaperOptions::default()
        },
    )
    .unwrap();
    let nlp = GaitNlp::new(&Biped4, &problem).unwrap();
    // Away from the initial guess's special structure: a perturbed point.
    let mut c = flatten(&problem.initial);
    c.resize(nlp.variables(), 0.0);
    for (i, v) in c.iter_mut().enumerate() {
        *v += 0.01 * ((i * 7 % 5) as f64 - 2.0);
    }
    common::check_nlp_gradients(&nlp, &c, 1e-6);
}

/// The first-order optimality test by LP duality (Farkas): at a KKT point no direction `d` in
/// the linearised feasible cone of the active constraints decreases the cost, so
/// `min grad J . d  s.t.  A_eq d = 0, A_act d <= 0, |d| <= 1` is zero. Returns that minimum
/// relative to `|grad J|`, in normalised-time coordinates (`d c_k = d a_k / T^k`).
fn steepest_feasible_descent(nlp: &GaitNlp<'_, Biped4, 4>, c: &[f64], half: f64, d1: usize) -> f64 {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
    let n = c.len();
    let unscale =
        |g: &[f64]| -> Vec<f64> { (0..n).map(|r| g[r] / half.powi((r % d1) as i32)).collect() };
    let grad = unscale(&nlp.cost(c).1);
    let mut eq = Vec::new();
    let mut le = Vec::new();
    for row in nlp.constraints(c) {
        let (v, g) = (row.value, unscale(&row.gradient));
        match row.bound {
            Bound::Eq(_) => eq.push(g),
            Bound::Le(t) if v >= t - 1e-7 => le.push(g),
            Bound::Ge(t) if v <= t + 1e-7 => le.push(g.iter().map(|x| -x).collect()),
            _ => {}
        }
    }
    let mut rows: Vec<Vec<f64>> = eq.clone();
    rows.extend(le.iter().cloned());
    for i in 0..n {
        let mut e = vec![0.0; n];
        e[i] = 1.0;
        rows.push(e.clone());
        rows.push(e.iter().map(|x| -x).collect());
    }
    let mut b = vec![0.0; eq.len() + le.len()];
    b.extend(vec![1.0; 2 * n]);
    let a = CscMatrix::from(&rows);
    let p = CscMatrix::zeros((n, n));
    let cones = [
        SupportedConeT::ZeroConeT(eq.len()),
        SupportedConeT::NonnegativeConeT(le.len() + 2 * n),
    ];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&p, &grad, &a, &b, &cones, settings).unwrap();
    solver.solve();
    let scale = grad.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    solver.solution.obj_val / scale
}

fn check_optimum(params: &GaitParams) {
    let problem = paper::biped4_problem::<Biped4>(params, &PaperOptions::default()).unwrap();
    let opts = options();
    let sol = sqp::solve(&Biped4, &problem, &opts).unwrap();
    assert!(sol.converged, "not converged: KKT {}", sol.kkt_residual);
    assert!(sol.kkt_residual <= opts.kkt_tolerance);
    let nlp = GaitNlp::new(&Biped4, &problem).unwrap();
    let c = flatten(&sol.trajectory.coefficients);
    // Every constraint holds, evaluated afresh.
    for row in nlp.constraints(&c) {
        let (name, v) = (&row.name, row.value);
        let viol = match row.bound {
            Bound::Eq(t) => (v - t).abs(),
            Bound::Le(t) => v - t,
            Bound::Ge(t) => t - v,
            Bound::Range(l, h) => (l - v).max(v - h),
        };
        assert!(viol <= 1e-8, "{name} violated by {viol}");
    }
    // First-order conditions, checked independently of the solver's own estimate: no feasible
    // descent direction. With |stationarity| <= 1e-6 per coordinate, a unit box of 16
    // coordinates can descend by at most 1.6e-5.
    let descent = steepest_feasible_descent(&nlp, &c, problem.half_period, problem.degree + 1);
    assert!(
        descent >= -2e-5,
        "a feasible descent direction exists: {descent}"
    );
    // The cost the solver reports is the NLP's.
    assert!((nlp.cost(&c).0 - sol.cost).abs() <= 1e-12 * sol.cost);
    // No start of the multi-start found a lower feasible cost: no converged start at all (the
    // lower of two converged runs wins), and no stalled one beyond the 1e-6 within which the
    // solver prefers a converged run (a stalled run can undercut the optimum within the
    // feasibility tolerance).
    for s in &sol.starts {
        if s.max_violation <= opts.feasibility_tolerance {
            let slack = if s.converged { 0.0 } else { 1e-6 };
            assert!(
                s.cost >= sol.cost - slack * sol.cost,
                "a start found {} < {} (converged: {})",
                s.cost,
                sol.cost,
                s.converged
            );
        }
    }
    // The measures' bounds (eqs 16 and 32).
    for rms in [RmsConvention::default(), RmsConvention::GridSamples(11)] {
        let m = measures::evaluate(
            &Biped4,
            &sol.trajectory,
            &problem.weights,
            problem.quadrature,
            &paper::measure_setup::<Biped4>(rms),
        );
        assert!((0.0..=1.0).contains(&m.pgm), "PGM {}", m.pgm);
        for f in &m.soles {
            assert!(
                f.dgm >= 0.0 && f.dgm <= f.k,
                "DGM {} outside [0, K = {}]",
                f.dgm,
                f.k
            );
        }
        assert!((m.cost - sol.cost).abs() <= 1e-9 * sol.cost);
    }
}

#[test]
fn human_like_optimum_is_a_kkt_point() {
    check_optimum(&paper::HUMAN_LIKE);
}

#[test]
fn robotic_optimum_is_a_kkt_point() {
    check_optimum(&paper::ROBOTIC);
}

/// A regression case for the SQP's stall rule: with eps = 0.05 m the best of four robotic starts
/// ends on steps that keep being rejected while they shrink (round-off in the merit), without
/// a multiplier certificate; the full multiplier search must still run there and certify it.
#[test]
fn robotic_optimum_with_a_loose_step_height_is_a_kkt_point() {
    check_optimum(&GaitParams {
        step_height_tol: 0.05,
        ..paper::ROBOTIC
    });
}

#[test]
fn higher_degree_never_costs_more() {
    // Cubics are quartics with a zero leading coefficient: the quartic optimum is no worse.
    let cubic =
        paper::biped4_problem::<Biped4>(&paper::HUMAN_LIKE, &PaperOptions::default()).unwrap();
    let quartic = paper::biped4_problem::<Biped4>(
        &paper::HUMAN_LIKE,
        &PaperOptions {
            degree: 4,
            ..PaperOptions::default()
        },
    )
    .unwrap();
    let a = sqp::solve(&Biped4, &cubic, &options()).unwrap();
    let b = sqp::solve(&Biped4, &quartic, &options()).unwrap();
    assert!(b.converged);
    assert!(
        b.cost <= a.cost * (1.0 + 1e-9),
        "quartic {} > cubic {}",
        b.cost,
        a.cost
    );
}

#[test]
fn k_matches_table_iv_to_its_printed_digits() {
    let reach = paper::table_i_reach();
    let k: Vec<f64> = PAPER_FEET
        .iter()
        .map(|f| measures::k_bound(reach, f))
        .collect();
    let printed: Vec<f64> = k.iter().map(|v| (v * 100.0).round() / 100.0).collect();
    assert_eq!(printed, vec![33.08, 11.05, 6.21]);
}

#[test]
fn dbar_lim_is_the_rms_of_the_limiting_gcom() {
    for (a, b, half) in [
        (0.05, 0.05, 0.16),
        (0.1, 0.2, 0.58),
        (0.35, 0.35, 1.0),
        (0.02, 0.3, 0.3),
    ] {
        // Composite Simpson on 2001 points: the integrand is a quadratic, so this is exact.
        let n = 2001;
        let h = 2.0 * half / (n - 1) as f64;
        let integral: f64 = (0..n)
            .map(|i| {
                let t = -half + h * i as f64;
                let w = if i == 0 || i == n - 1 {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * measures::gcom_lim(a, b, half, t).powi(2)
            })
            .sum::<f64>()
            * h
            / 3.0;
        let rms = (integral / (2.0 * half)).sqrt();
        assert!(
            (rms - measures::dbar_lim(a, b)).abs() < 1e-14,
            "a {a} b {b}: {rms}"
        );
    }
}

#[test]
fn the_sampled_convention_explains_table_iv() {
    // With d_lim sampled on 11 points, Table IV's three DGMs give one d-bar (0.139 m): the
    // columns agree with each other, which eq 15 with the integral d_lim does not give.
    let half = paper::HUMAN_LIKE.half_period();
    let table = [4.388, 1.294, 0.627];
    let dbar: Vec<f64> = PAPER_FEET
        .iter()
        .zip(table)
        .map(|(f, dgm)| {
            let t = gaitgen::trajectory::uniform_grid(half, 11);
            let lim = (t
                .iter()
                .map(|&t| measures::gcom_lim(f.a, f.b, half, t).powi(2))
                .sum::<f64>()
                / 11.0)
                .sqrt();
            dgm * lim
        })
        .collect();
    for d in &dbar {
        assert!((d - 0.1388).abs() < 0.0005, "{dbar:?}");
    }
    let integral: Vec<f64> = PAPER_FEET
        .iter()
        .zip(table)
        .map(|(f, dgm)| dgm * measures::dbar_lim(f.a, f.b))
        .collect();
    assert!((integral[0] - integral[1]).abs() > 0.002, "{integral:?}");
}

#[test]
fn a_step_longer_than_the_legs_is_an_error_naming_the_constraint() {
    let params = GaitParams {
        step_length: 2.5,
        ..paper::HUMAN_LIKE
    };
    let problem = paper::biped4_problem::<Biped4>(&params, &PaperOptions::default()).unwrap();
    match sqp::solve(&Biped4, &problem, &options()) {
        Err(GaitError::Infeasible {
            constraint,
            violation,
        }) => {
            // Eq 24: the swing ankle cannot reach x = -sl at -T.
            assert!(constraint.contains("swing_ankle x(-T)"), "{constraint}");
            assert!(violation > 0.0);
        }
        other => panic!("expected Infeasible, got {other:?}"),
    }
}

#[test]
fn contradictory_constraints_are_an_error_naming_the_constraint() {
    let mut problem =
        paper::biped4_problem::<Biped4>(&paper::HUMAN_LIKE, &PaperOptions::default()).unwrap();
    problem.constraints.push(Constraint {
        name: "theta4(T) >= 0.3".into(),
        quantity: Quantity::Joint(Biped4::JOINT_SWING_KNEE),
        when: When::End,
        bound: Bound::Ge(0.3),
    });
    let err = sqp::solve(&Biped4, &problem, &options()).unwrap_err();
    match &err {
        GaitError::Infeasible {
            constraint,
            violation,
        } => {
            assert!(constraint.starts_with("theta4"), "{constraint}");
            assert!((violation - 0.3).abs() < 1e-6, "{violation}");
        }
        other => panic!("expected Infeasible, got {other:?}"),
    }
    assert!(err.to_string().contains("violated by"));

    // A nonlinear contradiction: the swing ankle cannot reach 2 m high at mid-stance.
    let mut problem =
        paper::biped4_problem::<Biped4>(&paper::HUMAN_LIKE, &PaperOptions::default()).unwrap();
    problem.constraints.push(Constraint {
        name: "y4(0) >= 2".into(),
        quantity: Quantity::Frame {
            frame: Biped4::FRAME_SWING_ANKLE,
            axis: 2,
        },
        when: When::Mid,
        bound: Bound::Ge(2.0),
    });
    match sqp::solve(&Biped4, &problem, &options()) {
        Err(GaitError::Infeasible { violation, .. }) => assert!(violation > 0.1),
        other => panic!("expected Infeasible, got {other:?}"),
    }
}

#[test]
fn invalid_parameters_are_errors_not_nans() {
    for params in [
        GaitParams {
            speed: -1.0,
            ..paper::HUMAN_LIKE
        },
        GaitParams {
            speed: f64::NAN,
            ..paper::HUMAN_LIKE
        },
        GaitParams {
            step_length: 0.0,
            ..paper::HUMAN_LIKE
        },
        GaitParams {
            step_height_tol: f64::INFINITY,
            ..paper::HUMAN_LIKE
        },
    ] {
        assert!(matches!(
            paper::biped4_problem::<Biped4>(&params, &PaperOptions::default()),
            Err(GaitError::InvalidProblem(_))
        ));
    }
    let mut problem =
        paper::biped4_problem::<Biped4>(&paper::HUMAN_LIKE, &PaperOptions::default()).unwrap();
    problem.degree = 2;
    assert!(matches!(
        sqp::solve(&Biped4, &problem, &options()),
        Err(GaitError::InvalidProblem(_))
    ));
}

#[test]
fn the_zmp_constraint_keeps_the_zmp_in_a_small_foot() {
    // +-1.5 cm: tighter than where the unconstrained human-like gait puts its ZMP (2.2 cm), so the
    // constraint of section 6.3.2 is active.
    let tiny = measures::Foot {
        name: "tiny",
        a: 0.015,
        b: 0.015,
    };
    let free =
        paper::biped4_problem::<Biped4>(&paper::HUMAN_LIKE, &PaperOptions::default()).unwrap();
    let problem = paper::biped4_problem::<Biped4>(
        &paper::HUMAN_LIKE,
        &PaperOptions {
            zmp_foot: Some(tiny),
            ..PaperOptions::default()
        },
    )
    .unwrap();
    let a = sqp::solve(&Biped4, &free, &options()).unwrap();
    let b = sqp::solve(&Biped4, &problem, &options()).unwrap();
    assert!(b.converged, "KKT {}", b.kkt_residual);
    assert!(b.max_violation <= 1e-8, "violation {}", b.max_violation);
    for t in b.trajectory.grid(11) {
        let (q, qd, qdd) = b.trajectory.state(t);
        let x = Biped4.zmp(&q, &qd, &qdd)[0];
        assert!(x.abs() <= 0.015 + 1e-8, "ZMP_x({t}) = {x}");
    }
    assert!(
        b.cost > a.cost,
        "an active constraint must cost something: {} vs {}",
        b.cost,
        a.cost
    );
}

/// The starts run on all cores; the result is the same bit for bit on one thread or several.
#[test]
fn the_thread_count_does_not_change_the_gait() {
    let problem =
        paper::biped4_problem::<Biped4>(&paper::ROBOTIC, &PaperOptions::default()).unwrap();
    let solve_on = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| sqp::solve(&Biped4, &problem, &options()).unwrap())
    };
    let (one, three) = (solve_on(1), solve_on(3));
    assert_eq!(one, three);
    assert_eq!(one.starts.len(), options().starts);
}

/// A joint that meets `q <= 0` at every point of a 3-point grid and rises between them:
/// `q(t) = t^2 (T^2 - t^2)`, whose largest value `T^4 / 4` lies at `t = +-T / sqrt 2`. The
/// sampling finds it (to the sampling's resolution), an `Interior` bound leaves the ends out,
/// and the swing ankle's height (a frame quantity) is evaluated from the kinematics.
#[test]
fn the_worst_violation_between_grid_points_is_found() {
    let half = 0.5;
    let mut coefficients: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; 5]);
    coefficients[3] = vec![0.0, 0.0, half * half, 0.0, -1.0];
    let traj = gaitgen::Trajectory {
        half_period: half,
        coefficients,
    };
    let knee = Biped4::JOINT_SWING_KNEE;
    let mut problem = gaitgen::GaitProblem {
        half_period: half,
        degree: 4,
        weights: [1.0; 4],
        quadrature: gaitgen::Quadrature::default(),
        grid: 3,
        constraints: vec![Constraint {
            name: "knee <= 0".into(),
            quantity: Quantity::Joint(knee),
            when: When::Grid,
            bound: Bound::Le(0.0),
        }],
        initial: std::array::from_fn(|_| Vec::new()),
    };
    for t in [-half, 0.0, half] {
        let q = traj.state(t).0;
        assert!(q[knee].abs() < 1e-15, "on the grid the bound holds");
    }
    let worst = problem
        .worst_between_grid(&Biped4, &traj, 10)
        .expect("a grid constraint");
    let peak = half.powi(4) / 4.0;
    assert_eq!(worst.constraint, "knee <= 0");
    assert!((worst.violation - peak).abs() < 1e-3 * peak, "{worst:?}");
    assert!((worst.t.abs() - 0.7 * half).abs() < 1e-12, "{worst:?}");
    // Finer sampling comes closer to the peak, never above it.
    let fine = problem.worst_between_grid(&Biped4, &traj, 1000).unwrap();
    assert!(fine.violation >= worst.violation && fine.violation <= peak * (1.0 + 1e-12));
    // `q >= 0` in the interior only: the ends' value (0) and the interior's (positive) hold.
    problem.constraints[0].when = When::Interior;
    problem.constraints[0].bound = Bound::Ge(0.0);
    let none = problem.worst_between_grid(&Biped4, &traj, 10).unwrap();
    assert_eq!(none.violation, 0.0, "{none:?}");
    // A frame quantity: the swing ankle held at or above 10 m is violated everywhere, worst
    // where it is lowest.
    problem.constraints[0] = Constraint {
        name: "ankle high".into(),
        quantity: Quantity::Frame {
            frame: Biped4::FRAME_SWING_ANKLE,
            axis: 2,
        },
        when: When::Grid,
        bound: Bound::Ge(10.0),
    };
    let high = problem.worst_between_grid(&Biped4, &traj, 10).unwrap();
    let z = Biped4.frame_position(Biped4::FRAME_SWING_ANKLE, &traj.state(high.t).0)[2];
    assert!((high.violation - (10.0 - z)).abs() < 1e-12, "{high:?}");
    // No grid constraint: nothing to report.
    problem.constraints[0].when = When::Start;
    assert!(problem.worst_between_grid(&Biped4, &traj, 10).is_none());
}

/// `solve_counting_until` ends a start where its test holds of the iterate, and otherwise is
/// `solve_counting` to the bit.
#[test]
fn a_start_ends_where_the_callers_test_holds() {
    let problem =
        paper::biped4_problem::<Biped4>(&paper::ROBOTIC, &PaperOptions::default()).unwrap();
    let one = SqpOptions {
        starts: 1,
        ..SqpOptions::default()
    };
    let (full, full_qps) = sqp::solve_counting(&Biped4, &problem, &one);
    let full = full.unwrap();
    assert!(full.converged);
    let never = |_: &gaitgen::Trajectory<4>| false;
    let (same, same_qps) = sqp::solve_counting_until(&Biped4, &problem, &one, &never);
    assert_eq!((same.unwrap(), same_qps), (full.clone(), full_qps));
    // The largest angle between a gait and the optimum over the step (both of one half period).
    let half = full.trajectory.half_period;
    let apart = |g: &gaitgen::Trajectory<4>| {
        (0..4)
            .map(|i| {
                let d = g.coefficients[i]
                    .iter()
                    .zip(&full.trajectory.coefficients[i]);
                d.enumerate()
                    .map(|(k, (a, b))| (a - b).abs() * half.powi(k as i32))
                    .sum::<f64>()
            })
            .fold(0.0, f64::max)
    };
    let near = |g: &gaitgen::Trajectory<4>| apart(g) <= 0.01;
    let (stopped, stopped_qps) = sqp::solve_counting_until(&Biped4, &problem, &one, &near);
    let stopped = stopped.unwrap();
    assert!(!stopped.converged);
    assert!(apart(&stopped.trajectory) <= 0.01);
    assert!(
        stopped.iterations < full.iterations && stopped_qps < full_qps,
        "{} iterations and {stopped_qps} QPs against {} and {full_qps}",
        stopped.iterations,
        full.iterations
    );
}
