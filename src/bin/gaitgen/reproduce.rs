//! The main job: both gaits of the paper (Tables II-III) on biped4, Table IV beside the paper's
//! values in both RMS conventions, K, the sensitivity to what the paper leaves unstated, and the
//! figures, trajectories and results in a folder.

use crate::Biped4;
use gaitgen::cli::CliError;
use gaitgen::measures::{self, GroundMeasures, RmsConvention, PAPER_FEET};
use gaitgen::paper::{self, GaitParams, PaperOptions};
use gaitgen::report::{self, StepReport};
use gaitgen::sqp::{self, GaitSolution, SqpOptions};
use gaitgen::{GaitError, GaitModel, GaitProblem, Trajectory};
use std::path::Path;
use std::time::Instant;

/// One gait of Table IV: the paper's values.
struct PaperRow {
    name: &'static str,
    params: GaitParams,
    cost: f64,
    pgm: f64,
    dbar: f64,
    /// On the stilt, human and ski feet.
    dgm: [f64; 3],
}

const TABLE_IV: [PaperRow; 2] = [
    PaperRow {
        name: "human-like",
        params: paper::HUMAN_LIKE,
        cost: 7.162,
        pgm: 0.712,
        dbar: 0.139,
        dgm: [4.388, 1.294, 0.627],
    },
    PaperRow {
        name: "robotic",
        params: paper::ROBOTIC,
        cost: 41.644,
        pgm: 0.2,
        dbar: 0.068,
        dgm: [2.150, 0.634, 0.307],
    },
];

/// Table IV's K on the stilt, human and ski feet.
const TABLE_IV_K: [f64; 3] = [33.08, 11.05, 6.21];

/// What the paper leaves open: eps, and the polynomial degree it calls negligible.
const VARIANTS: [(&str, f64, usize); 5] = [
    ("eps = 0.01 m, cubic", 0.01, 3),
    ("eps = 0.02 m, cubic", 0.02, 3),
    ("eps = 0.05 m, cubic", 0.05, 3),
    ("eps = 0.01 m, quartic", 0.01, 4),
    ("eps = 0.01 m, quintic", 0.01, 5),
];

/// A gait solved, with the problem it solves and the time the optimisation took (ms).
struct Solved {
    problem: GaitProblem<4>,
    solution: GaitSolution<4>,
    ms: f64,
}

fn solve(
    params: &GaitParams,
    options: &PaperOptions,
    sqp: &SqpOptions,
) -> Result<Solved, GaitError> {
    let problem = paper::biped4_problem::<Biped4>(params, options)?;
    let t0 = Instant::now();
    let solution = sqp::solve(&Biped4, &problem, sqp)?;
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(Solved {
        problem,
        solution,
        ms,
    })
}

/// Table IV's measures of a solved gait under `rms`.
fn measure(s: &Solved, rms: RmsConvention) -> GroundMeasures {
    measures::evaluate(
        &Biped4,
        &s.solution.trajectory,
        &s.problem.weights,
        s.problem.quadrature,
        &paper::measure_setup::<Biped4>(rms),
    )
}

fn rel(ours: f64, theirs: f64) -> String {
    format!("{:+.1}%", 100.0 * (ours - theirs) / theirs)
}

fn write(dir: &Path, name: &str, text: &str) -> Result<(), CliError> {
    let path = dir.join(name);
    std::fs::write(&path, text).map_err(|source| CliError::Io {
        action: "write",
        path,
        source,
    })
}

fn json<T: serde::Serialize>(value: T) -> Result<serde_json::Value, CliError> {
    Ok(serde_json::to_value(value)?)
}

/// Runs the main job with `starts` SQP starts per gait, writing into `out`.
pub fn run(out: &Path, starts: usize) -> Result<(), CliError> {
    let sqp = SqpOptions {
        starts: starts.max(1),
        ..SqpOptions::default()
    };
    std::fs::create_dir_all(out).map_err(|source| CliError::Io {
        action: "create",
        path: out.to_path_buf(),
        source,
    })?;
    let options = PaperOptions::default();
    println!(
        "gaitgen: the PGM/DGM paper's biped (Table I), both gaits, {} starts each",
        sqp.starts
    );
    println!(
        "eps (step-height tolerance, not given in the paper) = {} m; cost by {}; grid of {} points\n",
        paper::DEFAULT_STEP_HEIGHT_TOL,
        options.quadrature,
        options.grid
    );
    let mut results = serde_json::Map::new();
    let mut misses = Vec::new();
    let mut gaits = Vec::new();
    for row in &TABLE_IV {
        let solved = solve(&row.params, &options, &sqp)?;
        let entry = table_iv_rows(row, &solved, &sqp, &mut misses)?;
        results.insert(row.name.into(), entry);
        gaits.push((row.name, solved.solution.trajectory));
    }
    print_k();
    print_misses(&misses);
    results.insert("sensitivity".into(), sensitivity(&options, &sqp));
    results.insert("k".into(), json(k_per_foot())?);
    write_files(out, &gaits)?;
    let text = serde_json::to_string_pretty(&serde_json::Value::Object(results))?;
    write(out, "results.json", &(text + "\n"))?;
    println!(
        "\nWrote figures (SVG), trajectories (CSV) and results (JSON) to {}/",
        out.display()
    );
    Ok(())
}

/// Prints one gait's run and its Table IV rows beside the paper's, noting the values off by more
/// than 5% in both conventions; returns its reports in both.
fn table_iv_rows(
    row: &PaperRow,
    solved: &Solved,
    sqp: &SqpOptions,
    misses: &mut Vec<String>,
) -> Result<serde_json::Value, CliError> {
    let sol = &solved.solution;
    let integral = RmsConvention::default();
    let sampled = RmsConvention::GridSamples(solved.problem.grid);
    let (mi, msa) = (measure(solved, integral), measure(solved, sampled));
    println!(
        "{} gait (v = {} m/s, sl = {} m, T = {:.4} s): {} iterations, {} QPs, {:.1} ms, converged: {}, KKT residual {:.1e}",
        row.name,
        row.params.speed,
        row.params.step_length,
        row.params.half_period(),
        sol.iterations,
        sol.qp_solves,
        solved.ms,
        sol.converged,
        sol.kkt_residual
    );
    let between =
        gaitgen::cli::between_grid_line(sol.between_grid.as_ref(), sqp.feasibility_tolerance);
    println!("{}", between.trim_start_matches('\n'));
    println!(
        "  {:<24} {:>10} {:>12} {:>8} {:>12} {:>8}",
        "Table IV", "paper", "integrals", "diff", "11 samples", "diff"
    );
    let mut line = |what: &str, paper: f64, a: f64, b: f64| {
        println!(
            "  {:<24} {:>10.3} {:>12.3} {:>8} {:>12.3} {:>8}",
            what,
            paper,
            a,
            rel(a, paper),
            b,
            rel(b, paper)
        );
        let off = |x: f64| ((x - paper) / paper).abs() > 0.05;
        if off(a) && off(b) {
            misses.push(format!(
                "{} {what}: paper {paper}, ours {a:.3} / {b:.3}",
                row.name
            ));
        }
    };
    line("cost J", row.cost, mi.cost, msa.cost);
    line("PGM", row.pgm, mi.pgm, msa.pgm);
    line("RMS distance dbar (m)", row.dbar, mi.dbar, msa.dbar);
    for (k, foot) in PAPER_FEET.iter().enumerate() {
        line(
            &format!("DGM {} foot", foot.name),
            row.dgm[k],
            mi.soles[k].dgm,
            msa.soles[k].dgm,
        );
    }
    println!(
        "  max |ZMP_x| = {:.4} m; ZMP in support (stilt/human/ski): {:?}; GCOM in support: {:?}\n",
        mi.max_abs_zmp[0],
        mi.soles
            .iter()
            .map(|s| s.zmp_in_support)
            .collect::<Vec<_>>(),
        mi.soles
            .iter()
            .map(|s| s.gcom_in_support)
            .collect::<Vec<_>>()
    );
    let report = |m: &GroundMeasures, rms| StepReport::new::<Biped4, 4>(sol, m, rms, solved.ms);
    Ok(serde_json::json!({
        "integral": json(report(&mi, integral))?,
        "samples": json(report(&msa, sampled))?,
    }))
}

/// K of eq 17 on each paper foot, from Table I.
fn k_per_foot() -> std::collections::BTreeMap<String, f64> {
    let reach = paper::table_i_reach();
    PAPER_FEET
        .iter()
        .map(|f| (f.name.to_string(), measures::k_bound(reach, f)))
        .collect()
}

fn print_k() {
    println!(
        "  {:<24} {:>10} {:>12}",
        "bound K (eq 17)", "paper", "gaitgen"
    );
    let reach = paper::table_i_reach();
    for (k, foot) in PAPER_FEET.iter().enumerate() {
        println!(
            "  {:<24} {:>10.2} {:>12.4}",
            format!("K {} foot", foot.name),
            TABLE_IV_K[k],
            measures::k_bound(reach, foot)
        );
    }
    println!();
}

fn print_misses(misses: &[String]) {
    if misses.is_empty() {
        println!("Every Table IV value is reproduced within 5% under at least one RMS convention.");
        return;
    }
    println!("Not reproduced within 5% under either RMS convention:");
    for m in misses {
        println!("  - {m}");
    }
    println!(
        "Why, as far as we can tell: the paper leaves eps and its quadrature unstated and used\n\
         Mathematica's NMinimize (a global, derivative-free search); gaitgen's multi-start SQP\n\
         returns the best local optimum it finds under eps = {} m. See README, \"Reproducing the paper\".",
        paper::DEFAULT_STEP_HEIGHT_TOL
    );
}

/// Cost J, PGM and DGM on the human foot of both gaits under each of [`VARIANTS`]; printed, and
/// returned for `results.json`.
fn sensitivity(options: &PaperOptions, sqp: &SqpOptions) -> serde_json::Value {
    println!("\nSensitivity (cost J / PGM / DGM human foot, integrals):");
    println!(
        "  {:<26} {:>28} {:>28}",
        "", TABLE_IV[0].name, TABLE_IV[1].name
    );
    let mut rows = Vec::new();
    let mut stopped_short = false;
    for (label, eps, degree) in VARIANTS {
        let mut cells = Vec::new();
        for row in &TABLE_IV {
            let params = GaitParams {
                step_height_tol: eps,
                ..row.params
            };
            let opts = PaperOptions { degree, ..*options };
            let cell = match solve(&params, &opts, sqp) {
                Ok(solved) => {
                    let converged = solved.solution.converged;
                    stopped_short |= !converged;
                    let m = measure(&solved, RmsConvention::default());
                    let human = m.soles[1].dgm;
                    rows.push(serde_json::json!({
                        "gait": row.name, "eps": eps, "degree": degree, "cost": m.cost,
                        "pgm": m.pgm, "dgm_human": human, "converged": converged,
                    }));
                    let mark = if converged { "" } else { " (*)" };
                    format!("{:.3} / {:.3} / {:.3}{mark}", m.cost, m.pgm, human)
                }
                Err(e) => format!("error: {e}"),
            };
            cells.push(cell);
        }
        println!("  {:<26} {:>28} {:>28}", label, cells[0], cells[1]);
    }
    if stopped_short {
        println!("  (*) the SQP stopped before meeting its KKT tolerance");
    }
    serde_json::Value::Array(rows)
}

/// The trajectories (CSV) and the figures of the paper (Figs 7-16, SVG).
fn write_files(out: &Path, gaits: &[(&str, Trajectory<4>)]) -> Result<(), CliError> {
    let up = gaitgen::spec::vertical_axis(Biped4::GRAVITY);
    let frames = [
        (Biped4::FRAME_TORSO, "torso"),
        (Biped4::FRAME_SWING_ANKLE, "swing_ankle"),
    ];
    for (name, traj) in gaits {
        let file = name.replace('-', "_");
        let figure = |suffix: &str, svg: String| write(out, &format!("{file}_{suffix}.svg"), &svg);
        write(
            out,
            &format!("{file}.csv"),
            &report::csv(&Biped4, traj, &frames, 201),
        )?;
        figure(
            "joints",
            report::joints_figure(
                &Biped4,
                traj,
                &format!("Joint angles and velocities, {name} (Figs. 8, 12)"),
            ),
        )?;
        for (frame, suffix, title, mass) in [
            (Biped4::FRAME_TORSO, "torso", "Torso point mass", true),
            (
                Biped4::FRAME_SWING_ANKLE,
                "swing_ankle",
                "Swing ankle",
                false,
            ),
        ] {
            let figs = if mass { "Figs. 9, 13" } else { "Figs. 10, 14" };
            figure(
                suffix,
                report::frame_figure(
                    &Biped4,
                    traj,
                    frame,
                    up,
                    &format!("{title}, {name} ({figs})"),
                    mass,
                ),
            )?;
        }
        figure(
            "stick",
            report::stick_figure(
                &Biped4,
                traj,
                up,
                9,
                &format!("Generated {name} walking motion (Figs. 7, 11)"),
            ),
        )?;
    }
    let gaits: Vec<(&str, &Trajectory<4>)> = gaits.iter().map(|(n, t)| (*n, t)).collect();
    write(
        out,
        "torques.svg",
        &report::torques_figure(&Biped4, &gaits, "Actuator torques (Fig. 15)"),
    )?;
    write(
        out,
        "zmp_gcom.svg",
        &report::zmp_figure(&Biped4, &gaits, &PAPER_FEET),
    )
}
