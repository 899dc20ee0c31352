//! OpenSim models compiled by `gait_model!`: the generated code against OpenSim 4.6 itself (at
//! random states, every force off and every coordinate unlocked: generalised forces, mass
//! matrix, centre of mass and every body's pose, matched by name), against the interpreted
//! oracle, and its derivatives against finite differences.
//!
//! The published models are OpenSim's own (models/opensim, CC BY 3.0); `full_body` is Gait2392
//! with arms that add every other joint type and transform function
//! (tests/models/make_full_body.py).
#![deny(warnings, clippy::all)]

mod common;
#[path = "opensim/walk.rs"]
mod walk;

use common::opensim::check_against_opensim;
use common::{check_against_oracle, check_by_finite_differences};
use gaitgen::trial::dynamics::{compiled, inverse_dynamics, AppliedForce};
use gaitgen::{gait_model, GaitModel};

gait_model!("models/opensim/gait2392_subject01.osim", name = Gait2392);
gait_model!("models/opensim/gait2354_subject01.osim", name = Gait2354);
gait_model!(
    "models/opensim/gait10dof18musc_subject01.osim",
    name = Gait10dof
);
gait_model!("models/opensim/arm26.osim", name = Arm26);
gait_model!("models/opensim/tug_of_war.osim", name = TugOfWar);
gait_model!("tests/models/full_body.osim", name = FullBody);

/// OpenSim agrees to round-off (seen: 5e-16 of the largest generalised force); this is the
/// bound, far below any modelling difference (a knee spline's millimetres give 1e-4).
const TOL: f64 = 1e-12;

#[test]
fn gait2392_matches_opensim() {
    assert_eq!(Gait2392::JOINT_NAMES.len(), 23);
    check_against_opensim(
        &Gait2392,
        "models/opensim/gait2392_subject01.osim",
        1,
        5,
        TOL,
    );
}

#[test]
fn gait2354_matches_opensim() {
    check_against_opensim(
        &Gait2354,
        "models/opensim/gait2354_subject01.osim",
        2,
        5,
        TOL,
    );
}

#[test]
fn gait10dof18musc_matches_opensim() {
    check_against_opensim(
        &Gait10dof,
        "models/opensim/gait10dof18musc_subject01.osim",
        3,
        5,
        TOL,
    );
}

#[test]
fn arm26_and_tug_of_war_match_opensim() {
    check_against_opensim(&Arm26, "models/opensim/arm26.osim", 4, 5, TOL);
    check_against_opensim(&TugOfWar, "models/opensim/tug_of_war.osim", 5, 5, TOL);
}

#[test]
fn full_body_matches_opensim() {
    assert_eq!(FullBody::JOINT_NAMES.len(), 41);
    check_against_opensim(&FullBody, "tests/models/full_body.osim", 6, 5, TOL);
}

#[test]
fn opensim_models_match_the_oracle() {
    check_against_oracle(Gait2392, 11);
    check_against_oracle(Gait10dof, 12);
    check_against_oracle(FullBody, 13);
}

#[test]
fn opensim_derivatives_match_finite_differences() {
    check_by_finite_differences(Gait2392, 21);
    check_by_finite_differences(FullBody, 22);
}

/// A model read at run time and run by the oracle equals the compiled one, with an external load
/// applied: what `gaitgen`'s commands use on a model file they have not compiled.
#[test]
fn a_model_read_at_run_time_equals_the_compiled_one() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models/opensim/gait2392_subject01.osim");
    let m = gaitgen::runtime::read(&path).expect("the model reads");
    assert_eq!(m.joint_names, Gait2392::JOINT_NAMES);
    assert_eq!(m.frame_names, Gait2392::FRAME_NAMES);
    assert_eq!(m.tree, Gait2392::TREE);
    let calcn = Gait2392::FRAME_NAMES
        .iter()
        .position(|n| *n == "calcn_r")
        .expect("a foot");
    let mut rng = common::Rng::new(31);
    for _ in 0..5 {
        let q: [f64; 23] = rng.array(-1.0, 1.0);
        let qd: [f64; 23] = rng.array(-2.0, 2.0);
        let qdd: [f64; 23] = rng.array(-5.0, 5.0);
        let load = AppliedForce {
            frame: calcn,
            force: rng.array(-500.0, 500.0),
            point: rng.array(-1.0, 1.0),
            torque: rng.array(-10.0, 10.0),
        };
        let ours = inverse_dynamics(&compiled(Gait2392), &q, &qd, &qdd, &[load]);
        let interpreted = inverse_dynamics(&m, &q, &qd, &qdd, &[load]);
        common::assert_close(&interpreted, &ours, 1e-12, "read at run time");
    }
}

/// A whole trial (its motion filtered at 6 Hz and differentiated, two force plates applied)
/// against OpenSim 4.6's InverseDynamicsTool run on the same files: per coordinate, the RMS
/// difference over the trial within 0.5% of the coordinate's peak moment (measured: at most
/// 0.17%, the pelvis list; a gait lab's bar is 2%). The two differ in how
/// they smooth the coordinates' derivatives (OpenSim fits a fifth-order GCV spline, gaitgen the
/// cubic spline through the filtered samples), not in the dynamics, which agree to 1e-12 on the
/// same state (above).
#[test]
fn a_trial_matches_opensims_inverse_dynamics_tool() {
    use gaitgen::trial::{motion::Trial, storage::Storage};
    let dir = common::opensim::tool_on_trial("models/opensim/gait2392_subject01.osim", "gait2392");
    let tool = Storage::read(&dir.join("id.sto")).expect("the tool's output");
    let model = compiled(Gait2392);
    let trial = Trial::read(
        &model,
        &dir.join("walk_ik.mot"),
        Some(&dir.join("external_loads.xml")),
        None,
        Some(6.0),
        None,
    )
    .expect("the trial reads");
    let ours = trial.inverse_dynamics(&model);
    // The frames of the tool's output, by time (it may add rows around the motion's).
    let rows: Vec<usize> = trial
        .time
        .iter()
        .map(|&t| {
            tool.time
                .iter()
                .position(|&s| (s - t).abs() < 1e-4)
                .unwrap_or_else(|| panic!("no row at {t} s in the tool's output"))
        })
        .collect();
    let mut worst = (0.0, "");
    for (i, name) in Gait2392::JOINT_NAMES.iter().enumerate() {
        let column = tool
            .column(&format!("{name}_moment"))
            .or_else(|| tool.column(&format!("{name}_force")))
            .unwrap_or_else(|| panic!("no column for `{name}`"));
        let peak = rows.iter().fold(0.0f64, |m, &r| m.max(column[r].abs()));
        let rms = (rows
            .iter()
            .enumerate()
            .map(|(k, &r)| (ours[k][i] - column[r]).powi(2))
            .sum::<f64>()
            / rows.len() as f64)
            .sqrt();
        let share = rms / peak.max(1.0);
        println!(
            "{name}: RMS difference {rms:.4} of peak {peak:.2} ({:.3}%)",
            100.0 * share
        );
        if share > worst.0 {
            worst = (share, name);
        }
        assert!(
            share <= 0.005,
            "{name}: RMS difference {rms} is more than 0.5% of its peak {peak}"
        );
    }
    println!("worst: {} at {:.3}% of its peak", worst.1, 100.0 * worst.0);
    // The plates push 400 +- 300 N up (y in OpenSim's ground), in antiphase: both feet are down
    // at every frame, and there is no single support.
    use gaitgen::trial::stance::{single_support, stance, vertical_forces, DEFAULT_THRESHOLD};
    let vertical = vertical_forces(&model, &trial, &trial.wrenches(&model));
    assert_eq!(vertical.len(), 2);
    for f in &vertical {
        assert!(f.iter().all(|&v| (99.9..=700.1).contains(&v)), "{f:?}");
    }
    assert!(single_support(&stance(&vertical, DEFAULT_THRESHOLD)).is_empty());
    // The model read at run time gives the same moments.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models/opensim/gait2392_subject01.osim");
    let runtime = gaitgen::runtime::read(&path).expect("the model reads");
    let again = trial.inverse_dynamics(&runtime);
    for (a, b) in again.iter().zip(&ours) {
        common::assert_close(a, b, 1e-12, "the trial read at run time");
    }
}

/// Each coordinate's `<default_value>`, found in the file's text by its `<Coordinate name>`.
fn defaults_in(file: &str, names: &[&str]) -> Vec<f64> {
    let text = std::fs::read_to_string(file).unwrap();
    names
        .iter()
        .map(|name| {
            let at = text.find(&format!("<Coordinate name=\"{name}\">")).unwrap();
            let end = at + text[at..].find("</Coordinate>").unwrap();
            let element = &text[at..end];
            element.find("<default_value>").map_or(0.0, |v| {
                let v = &element[v + "<default_value>".len()..];
                v[..v.find('<').unwrap()].trim().parse().unwrap()
            })
        })
        .collect()
}

/// `DEFAULT_POSITIONS` are the coordinates' `<default_value>`s, in the compiled and the run-time
/// model; a URDF model's are zero.
#[test]
fn default_positions_are_the_files() {
    let file = "models/opensim/gait2392_subject01.osim";
    let expected = defaults_in(file, &Gait2392::JOINT_NAMES);
    assert_eq!(Gait2392::DEFAULT_POSITIONS.to_vec(), expected);
    assert!(expected.iter().any(|&d| d != 0.0), "{expected:?}");
    let runtime = gaitgen::runtime::read(std::path::Path::new(file)).unwrap();
    assert_eq!(runtime.default_positions, expected);
    let gait10 = "models/opensim/gait10dof18musc_subject01.osim";
    assert_eq!(
        Gait10dof::DEFAULT_POSITIONS.to_vec(),
        defaults_in(gait10, &Gait10dof::JOINT_NAMES)
    );
    gait_model!("models/biped4.urdf");
    assert_eq!(Biped4::DEFAULT_POSITIONS, [0.0; 4]);
}
