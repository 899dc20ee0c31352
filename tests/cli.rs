//! The `gaitgen` command line: the optimize subcommand's JSON, and one clear line for bad input.

use std::process::Command;

fn gaitgen(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gaitgen"))
        .args(args)
        .output()
        .expect("the gaitgen binary runs")
}

#[test]
fn optimize_writes_the_documented_json() {
    let dir = std::env::temp_dir().join(format!("gaitgen-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("out.json");
    let out = gaitgen(&[
        "optimize",
        "--speed",
        "1.53",
        "--step-length",
        "0.5",
        "--malleolus-height",
        "0.07",
        "--step-height",
        "0.1",
        "--step-height-tol",
        "0.05",
        "--grid",
        "11",
        "--degree",
        "3",
        "--quadrature",
        "gauss:32",
        "--starts",
        "2",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in [
        "cost",
        "pgm",
        "dbar",
        "dgm",
        "k",
        "max_abs_zmp",
        "zmp_in_support",
        "between_grid",
        "coefficients",
        "iterations",
        "solve_ms",
        "converged",
        "kkt_residual",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}` in {v}");
    }
    for foot in ["stilt", "human", "ski"] {
        assert!(v["dgm"][foot].as_f64().unwrap() > 0.0);
        assert!(v["k"][foot].as_f64().unwrap() > v["dgm"][foot].as_f64().unwrap());
        assert!(v["zmp_in_support"][foot].is_boolean());
    }
    let coeffs = v["coefficients"].as_array().unwrap();
    assert_eq!(coeffs.len(), 4);
    assert!(coeffs.iter().all(|c| c.as_array().unwrap().len() == 4));
    assert_eq!(v["converged"], serde_json::Value::Bool(true));
    // A looser eps than the default can only lower the cost of the same problem.
    assert!(v["cost"].as_f64().unwrap() < 11.2);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_exits_non_zero_with_one_line() {
    for args in [
        vec![
            "optimize",
            "--speed",
            "1.5",
            "--step-length",
            "0.5",
            "--colour",
            "red",
        ],
        vec!["optimize", "--speed", "-1.5", "--step-length", "0.5"],
        vec!["optimize", "--speed", "NaN", "--step-length", "0.5"],
        vec!["optimize", "--step-length", "0.5", "--rms", "samples:1"],
        vec!["optimize", "--spec", "models/human.gait.toml"],
        vec![
            "optimize",
            "--speed",
            "1.5",
            "--step-length",
            "0.5",
            "--quadrature",
            "simpson:4",
        ],
        vec!["optimize", "--speed", "1.5", "--step-length", "3.0"],
        vec!["frobnicate"],
    ] {
        let out = gaitgen(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("gaitgen: "), "{args:?}: {err}");
    }
}

mod any_model {
    //! `gaitgen::cli` on a compiled model, as a user's `main` runs it.
    use gaitgen::cli::{run_from, Defaults};
    use gaitgen::gait_model;

    gait_model!("models/biped4.urdf", name = MyRobot);

    #[test]
    fn a_spec_gives_the_json_keys_and_every_figure() {
        let dir = std::env::temp_dir().join(format!("gaitgen-cli-any-{}", std::process::id()));
        let out = dir.to_str().unwrap();
        let args = [
            "own_robot",
            "--spec",
            "models/biped4.gait.toml",
            "--out",
            out,
        ];
        run_from::<MyRobot, 4, _, _>(args, &Defaults::default()).expect("runs");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("step.json")).unwrap()).unwrap();
        for key in [
            "converged",
            "cost",
            "pgm",
            "dgm",
            "k",
            "solve_ms",
            "max_violation",
        ] {
            assert!(v.get(key).is_some(), "missing `{key}`");
        }
        assert_eq!(v["converged"], serde_json::Value::Bool(true));
        assert!((v["cost"].as_f64().unwrap() - 11.1345).abs() < 1e-3);
        for f in [
            "stick_sagittal.svg",
            "stick_frontal.svg",
            "footprint.svg",
            "joints.svg",
            "torques.svg",
            "trajectory.csv",
        ] {
            let text = std::fs::read_to_string(dir.join(f)).unwrap();
            assert!(text.len() > 500, "{f} is nearly empty");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    /// `atlas` on the user's model sweeps the specification, with the ground-plane measures.
    #[test]
    fn a_spec_atlas_sweeps_the_specification() {
        let dir = std::env::temp_dir().join(format!("gaitgen-cli-atlas-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let args = [
            "own_robot",
            "atlas",
            "--spec",
            "models/biped4.gait.toml",
            "--speed",
            "1.43:1.53:0.05",
            "--step-length",
            "0.48:0.5:0.02",
            "--starts",
            "2",
            "--quiet",
            "--out",
            dir.to_str().unwrap(),
        ];
        run_from::<MyRobot, 4, _, _>(args, &Defaults::default()).expect("runs");
        let table = gaitgen::atlas::read_table(&dir).unwrap();
        assert_eq!(table.rows.len(), 6);
        // No support rectangle in the file: the paper's three feet.
        assert!(table.manifest.measures.contains(&"dgm_human".to_string()));
        let cost = table.measure("cost").unwrap();
        // The last cell is the paper's human-like gait: the specification's optimum.
        let last = table.rows.last().unwrap();
        assert_eq!(last.values, vec![1.53, 0.5]);
        assert!(
            (last.measures[cost].unwrap() - 11.1345).abs() < 1e-3,
            "{last:?}"
        );
        assert!(dir.join("dgm_human.svg").exists());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bad_flags_and_specs_are_one_line_errors() {
        let d = Defaults::default();
        for (args, expected) in [
            (
                vec!["x", "--colour", "red"],
                "unexpected argument '--colour'",
            ),
            (vec!["x", "--speed", "fast"], "invalid value 'fast'"),
            (vec!["x"], "give a gait specification"),
            (
                vec!["x", "--spec", "no/such.toml"],
                "cannot read no/such.toml",
            ),
            (
                vec!["x", "--spec", "models/biped4.gait.toml", "--ankle", "knee"],
                "--ankle: no joint `knee`",
            ),
        ] {
            let err = run_from::<MyRobot, 4, _, _>(args.clone(), &d).unwrap_err();
            // The kind of error: a flag or file name is a usage error, a file is the gait's.
            let usage = matches!(err, gaitgen::cli::CliError::Usage(_));
            assert_eq!(
                usage,
                !expected.starts_with("cannot read"),
                "{args:?}: {err:?}"
            );
            let err = err.to_string();
            assert!(err.contains(expected), "{args:?}: {err}");
            assert!(!err.contains('\n'), "{args:?}: more than one line: {err}");
        }
    }
}

/// A bundled example (built by `cargo test` beside the tests) run from a folder that is not the
/// repository's finds its model and specification all the same.
#[test]
fn examples_find_their_bundled_files_from_any_folder() {
    let exe = std::env::current_exe().unwrap();
    let examples = exe.parent().unwrap().parent().unwrap().join("examples");
    let dir = std::env::temp_dir().join(format!("gaitgen-examples-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("step.json");
    for example in ["human_walk", "own_robot"] {
        let out = Command::new(examples.join(example))
            .args(["--starts", "1", "--json"])
            .arg(&json)
            .current_dir(&dir)
            .output()
            .unwrap_or_else(|e| panic!("{example} in {}: {e}", examples.display()));
        assert!(
            out.status.success(),
            "{example}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(v["converged"], serde_json::Value::Bool(true), "{example}");
        // What the grid leaves out is reported, with the constraint and the time.
        assert!(v["between_grid"]["violation"].as_f64().unwrap() >= 0.0);
        assert!(v["between_grid"]["constraint"].is_string());
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn help_and_version_succeed() {
    let out = gaitgen(&["--version"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("gaitgen "));
    let out = gaitgen(&["optimize", "--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    for flag in [
        "--speed",
        "--step-length",
        "--quadrature",
        "--zmp-foot",
        "--json",
    ] {
        assert!(help.contains(flag), "{flag} missing from the help");
    }
}
