//! `gaitgen atlas`: resuming after `kill -9`, shards and their merge, thread counts, infeasible
//! cells, the warm starts' guessed active sets and the command line's errors. Atlases are
//! compared on every column but `solve_ms` (a wall time) and on every gait, bit for bit.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn gaitgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gaitgen"))
        .args(args)
        .output()
        .expect("the gaitgen binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitgen-atlas-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A small grid: 4 speeds x 6 step lengths, 2 cold starts.
const GRID: [&str; 6] = [
    "--speed",
    "0.5:1.25:0.25",
    "--step-length",
    "0.3:0.55:0.05",
    "--starts",
    "2",
];

/// `gaitgen atlas --quiet --out DIR` with `grid`, which must succeed.
fn atlas_of(dir: &Path, grid: &[&str]) -> Output {
    let mut args = vec!["atlas", "--quiet", "--out", dir.to_str().unwrap()];
    args.extend(grid);
    let out = gaitgen(&args);
    assert!(
        out.status.success(),
        "gaitgen {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The small grid, with `extra` flags.
fn atlas(dir: &Path, extra: &[&str]) -> Output {
    atlas_of(dir, &[&GRID[..], extra].concat())
}

/// The CSV without its `solve_ms` column, and the gaits.
fn contents(dir: &Path) -> (Vec<Vec<String>>, String) {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(dir.join("atlas.csv"))
        .unwrap();
    let mut rows: Vec<Vec<String>> = reader
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    let col = rows[0].iter().position(|h| h == "solve_ms").unwrap();
    for r in &mut rows {
        r.remove(col);
    }
    (
        rows,
        std::fs::read_to_string(dir.join("gaits.jsonl")).unwrap(),
    )
}

#[test]
fn a_killed_atlas_resumes_to_the_same_atlas() {
    let whole = scratch("whole");
    atlas(&whole, &[]);
    let (rows, gaits) = contents(&whole);
    assert_eq!(rows.len(), 1 + 24, "a header and a row per cell");
    assert!(rows[1..].iter().all(|r| r[3] == "converged"), "{rows:?}");

    // A real `kill -9` part-way through, then the same command again.
    let killed = scratch("killed");
    let mut args = vec!["atlas", "--quiet", "--out", killed.to_str().unwrap()];
    args.extend(GRID);
    let mut child = Command::new(env!("CARGO_BIN_EXE_gaitgen"))
        .args(&args)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let csv = killed.join("atlas.csv");
    loop {
        let n = std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count());
        if n >= 6 || t0.elapsed() > Duration::from_secs(120) {
            break;
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let partial = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert!(
        partial < 1 + 24,
        "the kill came before the end ({partial} lines)"
    );
    atlas(&killed, &[]);
    assert_eq!(contents(&killed), (rows.clone(), gaits.clone()));

    // A torn last row and an orphan gait (a kill between the two writes), by hand.
    let torn = scratch("torn");
    std::fs::create_dir_all(&torn).unwrap();
    std::fs::copy(whole.join("atlas.json"), torn.join("atlas.json")).unwrap();
    let csv_text = std::fs::read_to_string(whole.join("atlas.csv")).unwrap();
    let keep: String = csv_text
        .lines()
        .take(11)
        .map(|l| format!("{l}\n"))
        .collect();
    let next = csv_text.lines().nth(11).unwrap();
    std::fs::write(torn.join("atlas.csv"), keep + &next[..next.len() / 2]).unwrap();
    let gait_lines: String = gaits.lines().take(12).map(|l| format!("{l}\n")).collect();
    std::fs::write(torn.join("gaits.jsonl"), gait_lines).unwrap();
    let out = atlas(&torn, &[]);
    assert_eq!(contents(&torn), (rows, gaits));
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("10 resumed"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    for d in [whole, killed, torn] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn shards_merge_into_the_whole_atlas_on_any_thread_count() {
    let whole = scratch("one-thread");
    atlas(&whole, &["--threads", "1"]);
    let two = scratch("two-threads");
    atlas(&two, &["--threads", "2"]);
    assert_eq!(contents(&whole), contents(&two));

    let shards: Vec<PathBuf> = (0..3).map(|i| scratch(&format!("shard{i}"))).collect();
    for (i, dir) in shards.iter().enumerate() {
        atlas(dir, &["--shard", &format!("{i}/3")]);
        let (rows, _) = contents(dir);
        // Four lines (one per speed) dealt round-robin: lines 0 and 3, 1, 2.
        assert_eq!(rows.len(), 1 + [12, 6, 6][i], "shard {i}");
    }
    let merged = scratch("merged");
    let mut args = vec!["atlas", "merge"];
    args.extend(shards.iter().map(|d| d.to_str().unwrap()));
    args.extend(["--out", merged.to_str().unwrap()]);
    let out = gaitgen(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["cost.svg", "pgm.svg", "dgm_human.svg"] {
        assert!(merged.join(f).exists(), "{f} drawn after the merge");
    }
    // A shard does not repair branch boundaries (its neighbours are in other shards): the whole
    // command run on the merged folder resumes every cell and repairs them as the whole run did.
    let out = atlas(&merged, &[]);
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("24 resumed"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(contents(&merged), contents(&whole));

    // Missing a shard: an error naming how many cells are missing.
    let out = gaitgen(&[
        "atlas",
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        err.contains("6 of the atlas's 24 cells are in none"),
        "{err}"
    );
    for d in shards.iter().chain([&whole, &two, &merged]) {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Each cell's cost on `grid` at `--step-height-tol 0.05`, with `extra` flags.
fn costs(name: &str, grid: &[&str], extra: &[&str]) -> Vec<f64> {
    let dir = scratch(name);
    atlas_of(
        &dir,
        &[grid, &["--step-height-tol", "0.05"], extra].concat(),
    );
    let (rows, _) = contents(&dir);
    let col = rows[0].iter().position(|h| h == "cost").unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    rows[1..].iter().map(|r| r[col].parse().unwrap()).collect()
}

#[test]
fn the_repaired_atlas_holds_the_multi_starts_optimum_or_a_lower_one() {
    // Where two branches of optima cross (here at step lengths near 0.34 m), continuation
    // stays on the costlier one along its line; the repair carries the cheaper one across.
    let grid = ["--speed", "1.0:1.2:0.1", "--step-length", "0.28:0.40:0.02"];
    let repaired = costs("repaired", &grid, &[]);
    let continued = costs("continued", &grid, &["--no-repair"]);
    let cold = costs("cold", &grid, &["--cold"]);
    let above = |atlas: &[f64]| -> Vec<usize> {
        (0..cold.len())
            .filter(|&k| atlas[k] > cold[k] * (1.0 + 1e-6))
            .collect()
    };
    assert!(
        !above(&continued).is_empty(),
        "continuation alone found every optimum: the test no longer tests the repair"
    );
    assert_eq!(
        above(&repaired),
        Vec::<usize>::new(),
        "{repaired:?} vs {cold:?}"
    );
}

#[test]
fn every_infeasible_cell_names_its_constraint() {
    let dir = scratch("infeasible");
    // Steps of 1.8 m are beyond the legs' reach at any speed; 1.7 m is not.
    atlas_of(
        &dir,
        &[
            "--speed",
            "0.3:0.5:0.1",
            "--step-length",
            "1.7:1.8:0.1",
            "--starts",
            "1",
        ],
    );
    let (rows, _) = contents(&dir);
    let col = |name: &str| rows[0].iter().position(|h| h == name).unwrap();
    let (status, reason) = (col("status"), col("reason"));
    let measures = col("cost")..col("iterations");
    let infeasible: Vec<&Vec<String>> = rows[1..]
        .iter()
        .filter(|r| r[status] == "infeasible")
        .collect();
    assert_eq!(infeasible.len(), 3, "{rows:?}");
    for row in &infeasible {
        // The swing ankle's position at -T (eq 24) cannot be reached: its x (-sl) or its height,
        // whichever the last iterate violates most (which one depends on the solver's path,
        // down to the rounding of the generated code).
        let r = &row[reason];
        assert!(
            r.starts_with("swing_ankle ")
                && (r.contains("x(-T) = -sl") || r.contains("height(-T)")),
            "{row:?}"
        );
        // Measures are empty, not zero, where there is no gait.
        assert!(
            row[measures.clone()].iter().all(String::is_empty),
            "{row:?}"
        );
    }
    // The region's label, apart from the legend's "infeasible: no gait".
    let svg = std::fs::read_to_string(dir.join("dgm_human.svg")).unwrap();
    assert!(
        svg.lines().any(|l| l.trim() == "infeasible"),
        "the heat map labels the region"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// A third swept parameter: continuation runs along it, and every slice gets its heat maps.
#[test]
fn a_third_axis_gets_a_heat_map_per_value() {
    let dir = scratch("third-axis");
    atlas_of(
        &dir,
        &[
            "--speed",
            "1.0:1.1:0.1",
            "--step-length",
            "0.45:0.5:0.05",
            "--step-height",
            "0.08:0.1:0.02",
            "--starts",
            "2",
        ],
    );
    let (rows, _) = contents(&dir);
    assert_eq!(rows[0][1..4], ["speed", "step_length", "step_height"]);
    assert_eq!(rows.len(), 1 + 8);
    let maps: Vec<String> = ["0.08", "0.1"]
        .iter()
        .map(|h| std::fs::read_to_string(dir.join(format!("pgm_step_height_{h}.svg"))).unwrap())
        .collect();
    assert_ne!(maps[0], maps[1], "each slice draws its own cells");
    assert!(
        maps[0].contains("step_height = 0.08"),
        "the title names the slice"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_atlas_flags_are_one_line_with_status_2() {
    let dir = scratch("errors");
    let out_dir = dir.to_str().unwrap();
    let cases: [(&[&str], &str); 7] = [
        (&["--speed", "1:0:0.1"], "the end is below the start"),
        (&["--step-length", "0.2:0.8:0"], "the step must be positive"),
        (&["--shard", "3/2"], "is not a shard i/n"),
        (&["--degree", "3.5"], "degree = 3.5 is not a whole number"),
        (&["--speed", "0:1:0.5"], "speed"),
        (&["--threads", "0"], "--threads"),
        (
            &["--spec", "models/human.gait.toml", "--zmp-foot", "human"],
            "has a [support] of its own",
        ),
    ];
    for (args, expect) in cases {
        let mut all = vec!["atlas", "--quiet", "--out", out_dir];
        all.extend(args);
        let out = gaitgen(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
    }
    // A folder holding another atlas is not resumed.
    atlas(&dir, &[]);
    let mut args = vec!["atlas", "--quiet", "--out", out_dir];
    args.extend(GRID);
    args.extend(["--step-height", "0.12"]);
    let out = gaitgen(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("holds another atlas"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

/// The warm starts guess their first QP's active set from the rows at their bounds, and next to
/// a neighbour's solution the guess holds (`GAITGEN_TRACE` names each QP's active set); the
/// cold start of the first cell does not guess.
#[test]
fn warm_starts_guess_their_first_qps_active_set() {
    let dir = scratch("guess");
    let out = Command::new(env!("CARGO_BIN_EXE_gaitgen"))
        .args([
            "atlas",
            "--quiet",
            "--no-repair",
            "--out",
            dir.to_str().unwrap(),
        ])
        .args([
            "--speed",
            "1.0",
            "--step-length",
            "0.5:0.56:0.02",
            "--starts",
            "1",
        ])
        .env("GAITGEN_TRACE", "1")
        .output()
        .expect("the gaitgen binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let trace = String::from_utf8_lossy(&out.stderr);
    let held = trace.matches("active set guessed: true").count();
    let first_guess = trace.find("active set guessed").expect("a guess was tried");
    // The first cell's cold start runs before any warm start: its QPs come first.
    let first_qp = trace.find("active set").unwrap();
    assert!(held >= 2, "{held} guesses held over three warm cells");
    assert!(
        first_qp < first_guess,
        "the cold start guessed its active set"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
