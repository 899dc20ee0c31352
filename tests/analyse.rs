//! `gaitgen analyse`: the shipped walk through the command line (summary, tables, figures), its
//! errors, and a manifest of trials (every subject's statistics, resumed, sharded).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gaitgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gaitgen"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env(
            "GAITGEN_CACHE",
            Path::new(env!("CARGO_TARGET_TMPDIR")).join("model-cache"),
        )
        .output()
        .expect("the gaitgen binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("analyse-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const MODEL: &str = "models/opensim/gait2392_subject01.osim";
const MOTION: &str = "models/opensim/walk/walk_ik.mot";
const LOADS: &str = "models/opensim/walk/external_loads.xml";

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The README's command: four windows in the table, the summary, the tables and the figures,
/// the tables agreeing with the summary.
#[test]
fn analyse_writes_the_summary_tables_and_figures() {
    let dir = scratch("one");
    let out = dir.to_str().unwrap();
    let stdout = ok(&gaitgen(&[
        "analyse", "--model", MODEL, "--motion", MOTION, "--loads", LOADS, "--out", out,
    ]));
    assert_eq!(
        stdout.lines().filter(|l| l.contains("calcn_")).count(),
        4,
        "{stdout}"
    );
    let summary = json(&dir.join("summary.json"));
    let windows = summary["windows"].as_array().unwrap();
    assert_eq!(windows.len(), 4);
    assert_eq!(summary["residuals"].as_array().unwrap().len(), 6);
    assert_eq!(summary["summary"]["pgm"]["n"], 4);
    let mut table = csv::Reader::from_path(dir.join("windows.csv")).unwrap();
    let header = table.headers().unwrap().clone();
    let pgm = header.iter().position(|h| h == "pgm").unwrap();
    for (row, w) in table.records().zip(windows) {
        let row = row.unwrap();
        let ours: f64 = row[pgm].parse().unwrap();
        assert_eq!(ours, w["measures"]["pgm"].as_f64().unwrap());
    }
    let frames = std::fs::read_to_string(dir.join("frames.csv")).unwrap();
    assert_eq!(
        frames.lines().count(),
        summary["frames"].as_u64().unwrap() as usize + 1
    );
    assert!(frames
        .lines()
        .next()
        .unwrap()
        .contains("knee_angle_r_moment"));
    for figure in ["moments.svg", "footprints.svg", "measures.svg"] {
        let svg = std::fs::read_to_string(dir.join(figure)).unwrap();
        assert!(svg.starts_with("<svg") && svg.len() > 10_000, "{figure}");
    }
}

/// A bad flag or file is one line on stderr and exit status 2, naming what is wrong.
#[test]
fn bad_input_is_one_line_and_status_2() {
    let dir = scratch("bad");
    let motion = dir.join("bad.mot");
    let text = std::fs::read_to_string(MOTION).unwrap();
    std::fs::write(&motion, text.replacen("knee_angle_r", "knee_r", 1)).unwrap();
    let motion = motion.to_str().unwrap();
    let out = dir.to_str().unwrap();
    for (args, says) in [
        (vec!["analyse", "--motion", MOTION], "--model"),
        (
            vec![
                "analyse", "--model", MODEL, "--motion", MOTION, "--foot", "0.1,0.2",
            ],
            "HEEL,TOE,WIDTH",
        ),
        (
            vec![
                "analyse", "--model", MODEL, "--motion", MOTION, "--window", "2:1",
            ],
            "ends before",
        ),
        (
            vec!["analyse", "--model", "nowhere.osim", "--motion", MOTION],
            "nowhere.osim",
        ),
        (
            vec![
                "analyse", "--model", MODEL, "--motion", motion, "--out", out,
            ],
            "knee_r",
        ),
        (
            vec![
                "analyse", "--model", MODEL, "--motion", MOTION, "--window", "9:10", "--out", out,
            ],
            "holds no frame",
        ),
    ] {
        let o = gaitgen(&args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
    }
}

/// A manifest of two subjects: each trial's results, then every window in one table and each
/// measure's statistics per subject and over all; a second run analyses nothing again; two
/// shards give the same study as one run.
#[test]
fn a_manifest_gives_every_subjects_ranges_resumed_and_sharded() {
    let dir = scratch("manifest");
    let root = env!("CARGO_MANIFEST_DIR");
    let manifest = dir.join("trials.csv");
    std::fs::write(
        &manifest,
        format!(
            "subject,trial,model,motion,loads,heel,toe,width\n\
             s01,walk1,{root}/{MODEL},{root}/{MOTION},{root}/{LOADS},,,\n\
             s02,walk1,{root}/{MODEL},{root}/{MOTION},{root}/{LOADS},0.06,0.19,0.09\n"
        ),
    )
    .unwrap();
    let m = manifest.to_str().unwrap();
    let whole = dir.join("whole");
    let w = whole.to_str().unwrap();
    let first = ok(&gaitgen(&[
        "analyse",
        "--manifest",
        m,
        "--out",
        w,
        "--no-figures",
    ]));
    assert!(first.contains("2 trials analysed"), "{first}");
    let study = json(&whole.join("summary.json"));
    assert_eq!(study["windows"], 8);
    assert_eq!(study["all"]["pgm"]["n"], 8);
    let (a, b) = (&study["subjects"]["s01"], &study["subjects"]["s02"]);
    assert_eq!(
        a["pgm"]["mean"], b["pgm"]["mean"],
        "PGM does not depend on the sole"
    );
    assert_ne!(
        a["dgm_zmp"]["mean"], b["dgm_zmp"]["mean"],
        "the given sole changes DGM"
    );
    let table = std::fs::read_to_string(whole.join("windows.csv")).unwrap();
    assert_eq!(table.lines().count(), 9);
    let again = ok(&gaitgen(&[
        "analyse",
        "--manifest",
        m,
        "--out",
        w,
        "--no-figures",
    ]));
    assert!(
        again.contains("0 trials analysed, 2 already done"),
        "{again}"
    );
    let sharded = dir.join("sharded");
    let s = sharded.to_str().unwrap();
    let one = ok(&gaitgen(&[
        "analyse",
        "--manifest",
        m,
        "--out",
        s,
        "--shard",
        "0/2",
    ]));
    assert!(one.contains("not all done"), "{one}");
    ok(&gaitgen(&[
        "analyse",
        "--manifest",
        m,
        "--out",
        s,
        "--shard",
        "1/2",
    ]));
    assert_eq!(json(&sharded.join("summary.json"))["all"], study["all"]);
    assert!(sharded.join("ranges.svg").is_file());
}

/// A robot's joint log (CSV, a floating base) with the wrench of a foot's force-torque sensor:
/// the wrench the motion needs from outside (the free motion's root wrench, carried to the
/// sole's frame and axes) zeroes the six base residuals, and the COP it gives is the ZMP from
/// the kinematics, frame by frame.
#[test]
fn a_robots_joint_log_with_a_foot_wrench() {
    use gaitgen::oracle::rnea::rnea;
    use gaitgen::trial::dynamics::Multibody;
    use gaitgen::trial::motion::Trial;
    let urdf = "tests/models/floating_walker.urdf";
    let model = gaitgen::runtime::read(Path::new(urdf)).unwrap();
    let names = model.joint_names.clone();
    let dir = scratch("joint-log");
    let header = |extra: &str| format!("time,{}{extra}\n", names.join(","));
    let mut plain = header("");
    for k in 0..=200 {
        let t = 0.005 * k as f64;
        let q: Vec<String> = (0..names.len())
            .map(|i| {
                let i = i as f64;
                let swing = 0.05 * ((1.0 + 0.3 * i) * 6.0 * t).sin();
                (0.1 * (i + 1.0).sin() + swing).to_string()
            })
            .collect();
        plain += &format!("{t},{}\n", q.join(","));
    }
    let plain_path = dir.join("plain.csv");
    std::fs::write(&plain_path, &plain).unwrap();
    let trial = Trial::read(&model, &plain_path, None, None, None, None).unwrap();
    let sole = model
        .frame_names
        .iter()
        .position(|f| *f == "left_sole")
        .unwrap();
    let mut log =
        header(",left_sole_fx,left_sole_fy,left_sole_fz,left_sole_tx,left_sole_ty,left_sole_tz");
    for (k, row) in plain.lines().skip(1).enumerate() {
        let (q, qd, qdd) = (&trial.q[k], &trial.qd[k], &trial.qdd[k]);
        let w = rnea(&model.tree, q, qd, qdd);
        let (r, p) = model.frame_pose(sole, q);
        let (f, m) = (w.root_force, w.root_moment);
        let about_sole = [
            m[0] - (p[1] * f[2] - p[2] * f[1]),
            m[1] - (p[2] * f[0] - p[0] * f[2]),
            m[2] - (p[0] * f[1] - p[1] * f[0]),
        ];
        let local = |v: [f64; 3]| -> Vec<String> {
            (0..3)
                .map(|j| (0..3).map(|i| r[i][j] * v[i]).sum::<f64>().to_string())
                .collect()
        };
        log += &format!(
            "{row},{},{}\n",
            local(f).join(","),
            local(about_sole).join(",")
        );
    }
    let log_path = dir.join("log.csv");
    std::fs::write(&log_path, log).unwrap();
    let out = dir.join("out");
    ok(&gaitgen(&[
        "analyse",
        "--model",
        urdf,
        "--motion",
        log_path.to_str().unwrap(),
        "--cutoff",
        "none",
        "--no-figures",
        "--out",
        out.to_str().unwrap(),
    ]));
    let mut table = csv::Reader::from_path(out.join("frames.csv")).unwrap();
    let header = table.headers().unwrap().clone();
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let weight = model.tree.bodies.iter().map(|b| b.mass).sum::<f64>() * 9.81;
    let base: Vec<usize> = [
        "x_force",
        "y_force",
        "z_force",
        "yaw_moment",
        "pitch_moment",
        "roll_moment",
    ]
    .iter()
    .map(|c| column(&format!("base_{c}")))
    .collect();
    let mut rows = 0;
    for row in table.records() {
        let row = row.unwrap();
        let value = |k: usize| row[k].parse::<f64>().unwrap();
        for &k in &base {
            assert!(
                value(k).abs() < 1e-9 * weight,
                "{}: {}",
                &header[k],
                value(k)
            );
        }
        for axis in ["x", "y"] {
            let (zmp, cop) = (
                value(column(&format!("zmp_{axis}"))),
                value(column(&format!("cop_{axis}"))),
            );
            assert!((zmp - cop).abs() < 1e-9, "zmp {zmp} cop {cop}");
        }
        assert_eq!(&row[column("left_sole_stance")], "1");
        rows += 1;
    }
    assert_eq!(rows, 201);
}
