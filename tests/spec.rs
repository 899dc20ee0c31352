//! Gait specifications (TOML): the paper's problem written as `models/biped4.gait.toml` gives
//! the optimum of the built-in preset; bad specifications are errors naming the key.

mod common;

use gaitgen::paper::{self, PaperOptions};
use gaitgen::spec::GaitSpec;
use gaitgen::{gait_model, sqp, GaitError, GaitModel, GaitNlp, SqpOptions};

gait_model!("models/biped4.urdf");
gait_model!("models/human.urdf", name = Human, root = "left_sole");

fn spec() -> GaitSpec {
    GaitSpec::read(std::path::Path::new("models/biped4.gait.toml")).expect("spec reads")
}

/// The paper's preset is the bundled file: `paper::biped4_spec` equals `models/biped4.gait.toml`
/// for the human-like gait and, with the file's speed and step length overridden, for the robotic
/// one; a ZMP foot becomes the file's `[support]`. (The optimum itself: `tests/main_job.rs`.)
#[test]
fn the_papers_preset_is_the_bundled_specification() {
    for params in [paper::HUMAN_LIKE, paper::ROBOTIC] {
        let mut file = spec();
        file.speed = params.speed;
        file.step_length = params.step_length;
        assert_eq!(paper::biped4_spec(&params, &PaperOptions::default()), file);
    }
    let on_foot = paper::biped4_spec(
        &paper::HUMAN_LIKE,
        &PaperOptions {
            zmp_foot: Some(gaitgen::measures::HUMAN),
            ..PaperOptions::default()
        },
    );
    let support = on_foot.support.expect("a support");
    assert_eq!((support.heel, support.toe, support.zmp), (0.10, 0.20, true));
    let problem = on_foot.problem(&Biped4).unwrap();
    assert!(problem
        .constraints
        .iter()
        .any(|c| c.quantity == gaitgen::Quantity::Zmp { axis: 0 }
            && c.bound == gaitgen::Bound::Range(-0.10, 0.20)));
}

#[test]
fn bad_specifications_are_errors_naming_the_key() {
    let text = std::fs::read_to_string("models/biped4.gait.toml").unwrap();
    let cases = [
        (
            text.replace("swing_ankle", "left_foot"),
            "no frame `left_foot`",
        ),
        (
            text.replace("name = \"swing_hip\"", "name = \"hip\""),
            "no joint `hip`",
        ),
        (
            text.replace("speed = 1.53", "speed = -1.0"),
            "speed must be a positive",
        ),
        (
            text.replace("when = \"end\"", "when = \"later\""),
            "when = \"later\"",
        ),
        (format!("colour = 3\n{text}"), "unknown field `colour`"),
        (
            text.replace(
                "passivity = true",
                "passivity = true\nvalues = { swing_hip = 1.0 }",
            ),
            "exactly one of",
        ),
    ];
    for (t, expected) in cases {
        let err = GaitSpec::from_toml(&t).and_then(|s| s.problem(&Biped4).map(|_| ()));
        match err {
            Err(GaitError::InvalidProblem(m)) => assert!(m.contains(expected), "{m}"),
            other => panic!("expected an error with `{expected}`, got {other:?}"),
        }
    }
}

/// A step the legs cannot reach is an `Err` naming the constraint, not a wrong gait.
#[test]
fn an_unreachable_step_names_its_constraint() {
    let mut s = spec();
    s.step_length = 2.5;
    let problem = s.problem(&Biped4).expect("problem builds");
    match sqp::solve(&Biped4, &problem, &SqpOptions::default()) {
        Err(GaitError::Infeasible { constraint, .. }) => {
            assert!(constraint.contains("swing_ankle"), "{constraint}")
        }
        other => panic!("expected infeasible, got {other:?}"),
    }
}

/// The human's NLP (torque limits, flat-foot and upright rotation entries, the ZMP in 3D):
/// every gradient the SQP uses against central differences, at the start.
#[test]
fn human_nlp_gradients_match_finite_differences() {
    let s = GaitSpec::read(std::path::Path::new("models/human.gait.toml")).expect("spec");
    let problem = s.problem(&Human).expect("problem");
    let nlp = GaitNlp::new(&Human, &problem).unwrap();
    let d1 = problem.degree + 1;
    // The start's coefficients in the flattened layout, missing powers zero.
    let c: Vec<f64> = (0..15)
        .flat_map(|i| (0..d1).map(move |k| (i, k)))
        .map(|(i, k)| problem.initial[i].get(k).copied().unwrap_or(0.0))
        .collect();
    common::check_nlp_gradients(&nlp, &c, 1e-6);
}

/// The working set leaves the SQP's steps unchanged: the human's first iterations with QPs solved
/// whole and on the working set reach the same point. Their penalties run up to 1e6 against a
/// cost of 1, and Clarabel ends most of them `AlmostSolved` (its reduced tolerances, 5e-5 on the
/// gap); polished onto their active sets, the QPs' solutions are exact where the polish succeeds
/// and the points agree to 2e-10 (measured; 7.7e-6 before the polish), checked to 1e-8. A
/// working set that does not put back the rows a solution violates ends at a violation of 111
/// instead of 0.035.
#[test]
fn the_working_set_gives_the_whole_qps_steps() {
    let s = GaitSpec::read(std::path::Path::new("models/human.gait.toml")).expect("spec");
    let problem = s.problem(&Human).expect("problem");
    let run = |working_set_rows| {
        let opts = SqpOptions {
            max_iterations: 3,
            working_set_rows,
            ..SqpOptions::default()
        };
        match sqp::solve(&Human, &problem, &opts) {
            Ok(sol) => (sol.cost, sol.max_violation),
            Err(GaitError::Infeasible { violation, .. }) => (f64::NAN, violation),
            Err(e) => panic!("{e}"),
        }
    };
    let (whole, working) = (run(usize::MAX), run(300));
    eprintln!("whole QPs {whole:?}, working set {working:?}");
    let same =
        |a: f64, b: f64| (a.is_nan() && b.is_nan()) || (a - b).abs() <= 1e-8 * b.abs().max(1e-3);
    assert!(same(whole.0, working.0) && same(whole.1, working.1));
}

/// `[mirror]`: the periodicity rows are `q_j(T) - s_j q_m(j)(-T)` and the same for the
/// velocities, evaluated here from the polynomials directly; a joint paired twice is an error.
#[test]
fn mirror_rows_are_the_periodicity_defects() {
    // The bundled step with its own mirror table instead of the file's.
    let file = std::fs::read_to_string("models/human.gait.toml").unwrap();
    let text = file.split("\n[mirror]").next().unwrap().to_string()
        + "\n[mirror]\npairs = { left_knee = \"right_knee\", right_hip_flexion = \"left_hip_flexion\" }\n\
           negate = [\"lumbar_rotation\"]\n";
    let s = GaitSpec::from_toml(&text).expect("spec");
    let problem = s.problem(&Human).expect("problem");
    let nlp = GaitNlp::new(&Human, &problem).unwrap();
    let d1 = problem.degree + 1;
    let c: Vec<f64> = (0..15 * d1)
        .map(|r| 0.1 + 0.37 * ((r * 7) % 11) as f64 - 1.3)
        .collect();
    let half = problem.half_period;
    // q_j^(d)(t) of the flattened coefficients (powers of t in seconds).
    let value = |j: usize, d: usize, t: f64| -> f64 {
        (d..d1)
            .map(|k| {
                let falling = (k + 1 - d..=k).product::<usize>() as f64;
                c[j * d1 + k] * falling * t.powi((k - d) as i32)
            })
            .sum()
    };
    let index = |n: &str| Human::JOINT_NAMES.iter().position(|j| *j == n).unwrap();
    let image = |j: usize| match Human::JOINT_NAMES[j] {
        "left_knee" => index("right_knee"),
        "right_knee" => index("left_knee"),
        "left_hip_flexion" => index("right_hip_flexion"),
        "right_hip_flexion" => index("left_hip_flexion"),
        _ => j,
    };
    // This table is not the model's symmetry (the ankles and the other hip joints are not
    // swapped): the swing foot's rows at `T` stay.
    for row in ["right_sole x(T) = sl", "right_sole flat (z_x(T) = 0)"] {
        assert!(
            problem.constraints.iter().any(|c| c.name == row),
            "{row} kept"
        );
    }
    let rows: Vec<_> = nlp
        .constraints(&c)
        .into_iter()
        .filter(|r| r.name.starts_with("mirror: "))
        .collect();
    assert_eq!(rows.len(), 30, "positions and velocities of 15 joints");
    for (r, row) in rows.iter().enumerate() {
        let (d, j) = (r / 15, r % 15);
        let sign = if Human::JOINT_NAMES[j] == "lumbar_rotation" {
            -1.0
        } else {
            1.0
        };
        let expected = value(j, d, half) - sign * value(image(j), d, -half);
        assert!(
            row.name.contains(Human::JOINT_NAMES[image(j)]),
            "{}",
            row.name
        );
        assert!(
            (row.value - expected).abs() <= 1e-12 * expected.abs().max(1.0),
            "{}: {} against {expected}",
            row.name,
            row.value
        );
        assert_eq!(row.bound, gaitgen::Bound::Eq(0.0));
    }
    let twice = text.replace(
        "right_hip_flexion = \"left_hip_flexion\"",
        "right_knee = \"left_hip_flexion\"",
    );
    match GaitSpec::from_toml(&twice).and_then(|s| s.problem(&Human).map(|_| ())) {
        Err(GaitError::InvalidProblem(m)) => assert!(m.contains("mirror.pairs"), "{m}"),
        other => panic!("expected an error naming mirror.pairs, got {other:?}"),
    }
}

/// The bundled human step (`models/human.gait.toml`) converges, to a step of a periodic walk with
/// the foot pressing: checked on the returned trajectory, with the interpreted oracle's support
/// force, not with the SQP's rows.
#[test]
fn the_human_step_converges_to_a_periodic_pressing_step() {
    let s = GaitSpec::read(std::path::Path::new("models/human.gait.toml")).expect("spec");
    let problem = s.problem(&Human).expect("problem");
    let sol = sqp::solve(&Human, &problem, &SqpOptions::default()).expect("a gait");
    assert!(sol.converged, "KKT {:.1e}", sol.kkt_residual);
    assert!(sol.kkt_residual <= 1e-6 && sol.max_violation <= 1e-8);
    let m = s.mirror.as_ref().expect("the human spec has a mirror");
    let index = |n: &str| Human::joint_index(n).unwrap();
    let half = problem.half_period;
    let (q0, qd0, _) = sol.trajectory.state(-half);
    let (q1, qd1, _) = sol.trajectory.state(half);
    for (j, name) in Human::JOINT_NAMES.iter().enumerate() {
        let image = m
            .pairs
            .iter()
            .find_map(|(a, b)| match (a == name, b == name) {
                (true, _) => Some(index(b)),
                (_, true) => Some(index(a)),
                _ => None,
            })
            .unwrap_or(j);
        let sign = if m.negate.iter().any(|n| n == name) {
            -1.0
        } else {
            1.0
        };
        // The mirror rows are eliminated exactly: only round-off remains.
        assert!((q1[j] - sign * q0[image]).abs() <= 1e-12, "{name}(T)");
        assert!(
            (qd1[j] - sign * qd0[image]).abs() <= 1e-12,
            "d/dt {name}(T)"
        );
    }
    // The mirror reflects the human's feet, so the problem leaves out the swing foot's rows at
    // `T` (implied by those at `-T`): the step must land it all the same, flat, `sl` ahead, on
    // the ground, at the step width.
    let ends: Vec<_> = problem
        .constraints
        .iter()
        .filter(|c| c.name.starts_with("right_sole") && c.when == gaitgen::When::End)
        .map(|c| &c.name)
        .collect();
    assert!(ends.is_empty(), "rows at T: {ends:?}");
    let sole = Human::frame_index("right_sole").unwrap();
    let p = gaitgen::oracle::frame_position(&Human::TREE, sole, &q1);
    let r = gaitgen::oracle::frame_rotation(&Human::TREE, sole, &q1);
    let landing = [s.step_length, s.step_width.unwrap(), 0.0];
    for axis in 0..3 {
        let gap = (p[axis] - landing[axis]).abs();
        assert!(gap <= 1e-8, "right_sole at T, axis {axis}: {} m", p[axis]);
        for col in 0..3 {
            let identity = if axis == col { 1.0 } else { 0.0 };
            assert!(
                (r[axis][col] - identity).abs() <= 1e-8,
                "rotation at T: {r:?}"
            );
        }
    }
    let least = s.support.unwrap().min_normal_force.unwrap();
    let weight = -Human::TOTAL_MASS * Human::GRAVITY[2];
    for t in gaitgen::trajectory::uniform_grid(half, problem.grid) {
        let (q, qd, qdd) = sol.trajectory.state(t);
        let f = gaitgen::oracle::support_force(&Human::TREE, &q, &qd, &qdd);
        assert!(
            // Within the SQP's feasibility tolerance (1e-8, the rows in units of the weight).
            f[2] >= least * weight - 1e-8 * weight,
            "normal force {} N at t = {t}",
            f[2]
        );
    }
}

/// The swing foot's rows at `T` are left out only when the mirror implies them: with the bundled
/// (symmetric) mirror and the foot starting on the ground; a raised start (whose reflection would
/// end below the ground) or no mirror keeps them.
#[test]
fn the_end_pose_is_left_out_only_where_the_mirror_implies_it() {
    let file = std::fs::read_to_string("models/human.gait.toml").unwrap();
    let at_end = |text: &str| -> usize {
        let s = GaitSpec::from_toml(text).expect("spec");
        let problem = s.problem(&Human).expect("problem");
        problem
            .constraints
            .iter()
            .filter(|c| c.name.starts_with("right_sole") && c.when == gaitgen::When::End)
            .count()
    };
    assert_eq!(at_end(&file), 0);
    let raised = file.replace("initial_height = 0.0 ", "initial_height = 0.02 ");
    assert_ne!(raised, file);
    // x, height, y and the three flat-sole entries.
    assert_eq!(at_end(&raised), 6);
    let unmirrored = file.split("\n[mirror]").next().unwrap().to_string() + "\n";
    assert_eq!(at_end(&unmirrored), 6);
}

/// A coefficient vector of the wrong length is a panic that says so, not an index error.
#[test]
#[should_panic(expected = "45 coefficients given, the NLP has N * (degree + 1) = 60")]
fn gait_nlp_names_a_wrong_coefficient_count() {
    let s = GaitSpec::read(std::path::Path::new("models/human.gait.toml")).expect("spec");
    let problem = s.problem(&Human).expect("problem");
    let nlp = GaitNlp::new(&Human, &problem).unwrap();
    nlp.cost(&[0.0; 45]);
}
