//! The main job, as a newcomer runs it: `gaitgen` without arguments (here only `--out`, to write
//! into a temporary folder). Every Table IV number it writes, in both RMS conventions, and the
//! bound K are checked against the values this release computes, the printed table against the
//! paper's values, and the files against the README's list.
//!
//! The tolerances: the optimum is located to the SQP's KKT tolerance, and two runs that reach it
//! by different iterates (another start, the fused or the portable arithmetic) stand about 1e-9
//! apart in the joint angles. The cost is stationary there, so it agrees to 1e-9 relative (runs
//! measure 2e-13); PGM, dbar and DGM move linearly with the angles and agree to 1e-8 (1.5e-9
//! measured between the paper's former start and the specification's). K depends on Table I
//! alone.

use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

/// Cost J, PGM, dbar (m), DGM on the stilt, human and ski feet: gaitgen's optimum of each gait
/// under each RMS convention (`results.json`).
const TABLE_IV_OURS: [(&str, &str, [f64; 6]); 4] = [
    (
        "human-like",
        "integral",
        [
            11.134529293058824,
            0.6230287572716658,
            0.13149137770640082,
            4.554994938894316,
            1.314913777064008,
            0.6507135626991881,
        ],
    ),
    (
        "human-like",
        "samples",
        [
            11.134529293058824,
            0.5754592191974088,
            0.14126933549560866,
            4.467328637045951,
            1.3173433460656907,
            0.6381898052922788,
        ],
    ),
    (
        "robotic",
        "integral",
        [
            72.81798084244092,
            0.34994144983819886,
            0.06707102069613934,
            2.32340831122434,
            0.6707102069613933,
            0.33191547303204866,
        ],
    ),
    (
        "robotic",
        "samples",
        [
            72.81798084244092,
            0.2865507142823501,
            0.07264772824207855,
            2.297322880819084,
            0.6774435589347387,
            0.3281889829741549,
        ],
    ),
];

/// K (eq 17) per foot, from Table I alone.
const K_OURS: [(&str, f64); 3] = [
    ("stilt", 33.080879469363644),
    ("human", 11.049627333333332),
    ("ski", 6.210454902110986),
];

fn close_to(tolerance: f64, ours: f64, expected: f64, what: &str) {
    assert!(
        (ours - expected).abs() <= tolerance * expected.abs(),
        "{what}: {ours} where {expected} was computed (relative tolerance {tolerance:e})"
    );
}

fn close(ours: f64, expected: f64, what: &str) {
    close_to(1e-9, ours, expected, what);
}

fn near(ours: f64, expected: f64, what: &str) {
    close_to(1e-8, ours, expected, what);
}

#[test]
fn gaitgen_without_arguments_reproduces_table_iv() {
    let dir = std::env::temp_dir().join(format!("gaitgen-main-job-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_gaitgen"))
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("the gaitgen binary runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let results: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    for (gait, convention, [cost, pgm, dbar, stilt, human, ski]) in TABLE_IV_OURS {
        let r = &results[gait][convention];
        let what = |m: &str| format!("{gait} {convention} {m}");
        assert_eq!(r["converged"], Value::Bool(true), "{}", what("converged"));
        close(r["cost"].as_f64().unwrap(), cost, &what("cost J"));
        near(r["pgm"].as_f64().unwrap(), pgm, &what("PGM"));
        near(r["dbar"].as_f64().unwrap(), dbar, &what("dbar"));
        for (foot, dgm) in [("stilt", stilt), ("human", human), ("ski", ski)] {
            near(
                r["dgm"][foot].as_f64().unwrap(),
                dgm,
                &what(&format!("DGM {foot}")),
            );
        }
        // The grid's constraints hold between its points too, to within 1e-3 (m or rad).
        let gap = r["between_grid"]["violation"].as_f64().unwrap();
        assert!(
            (0.0..1e-3).contains(&gap),
            "{}: {gap}",
            what("between grid")
        );
    }
    for (foot, k) in K_OURS {
        close(
            results["k"][foot].as_f64().unwrap(),
            k,
            &format!("K {foot}"),
        );
    }
    // The printed table: the paper's values beside ours, rounded as printed.
    for line in [
        "cost J                        7.162       11.135",
        "PGM                           0.712        0.623",
        "DGM human foot                1.294        1.315    +1.6%        1.317    +1.8%",
        "cost J                       41.644       72.818",
        "DGM ski foot                  0.307        0.332",
        "K stilt foot                  33.08      33.0809",
    ] {
        assert!(stdout.contains(line), "missing `{line}` in:\n{stdout}");
    }
    let mut missing: Vec<PathBuf> = [
        "human_like.csv",
        "robotic.csv",
        "human_like_joints.svg",
        "human_like_torso.svg",
        "human_like_swing_ankle.svg",
        "human_like_stick.svg",
        "robotic_stick.svg",
        "torques.svg",
        "zmp_gcom.svg",
    ]
    .iter()
    .map(|f| dir.join(f))
    .filter(|p| !p.is_file())
    .collect();
    missing.sort();
    assert!(missing.is_empty(), "not written: {missing:?}");
    std::fs::remove_dir_all(&dir).ok();
}
