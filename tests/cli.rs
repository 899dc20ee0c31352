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
        "max_abs_zmp_x",
        "zmp_in_support",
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
        vec!["optimize", "--step-length", "0.5"],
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
