//! The `gaitgen` command: reproduces the paper (no arguments) or optimises one gait (`optimize`).

use clap::{Args, Parser, Subcommand};
use gaitgen::measures::{self, Foot, GaitMeasures, RmsConvention, PAPER_FEET};
use gaitgen::paper::{self, GaitParams, PaperOptions};
use gaitgen::report::{self, GaitReport};
use gaitgen::sqp::{self, GaitSolution, SqpOptions};
use gaitgen::{gait_model, GaitModel, Quadrature};
use std::path::{Path, PathBuf};
use std::time::Instant;

gait_model!("models/biped4.urdf");

/// Reproduces the PGM/DGM paper on the bundled biped (no subcommand), or optimises one gait.
///
/// With no subcommand: both gaits of Tables II-III, Table IV side by side with the paper, and
/// the figures (SVG), trajectories (CSV) and results (JSON) in --out.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Output folder of the reproduction.
    #[arg(long, default_value = "gaitgen-out", value_name = "DIR")]
    out: PathBuf,
    /// SQP starts per gait.
    #[arg(long, default_value_t = 16, value_name = "N")]
    starts: usize,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Optimises one gait of the bundled biped4 model; prints its JSON (or writes --json FILE).
    Optimize(OptimizeArgs),
    /// Optimises and measures every gait of a grid (ranges start:end:step), on every core;
    /// resumable, shardable; writes atlas.csv and heat maps.
    Atlas(Box<gaitgen::cli::atlas::AtlasCommand>),
}

/// The gait of `optimize`.
#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
struct OptimizeArgs {
    /// Walking speed v (m/s).
    #[arg(long, value_name = "V", value_parser = finite)]
    speed: f64,
    /// Step length sl (m).
    #[arg(long, value_name = "SL", value_parser = finite)]
    step_length: f64,
    /// Malleolus height of the rear foot at -T, mhi (m).
    #[arg(long, default_value_t = 0.07, value_name = "MHI", value_parser = finite)]
    malleolus_height: f64,
    /// Step height at mid-stance, sh (m).
    #[arg(long, default_value_t = 0.1, value_name = "SH", value_parser = finite)]
    step_height: f64,
    /// Tolerance eps of the step height (m).
    #[arg(long, default_value_t = paper::DEFAULT_STEP_HEIGHT_TOL, value_name = "EPS", value_parser = finite)]
    step_height_tol: f64,
    /// Points of the constraint grid.
    #[arg(long, default_value_t = 11, value_name = "N")]
    grid: usize,
    /// Polynomial degree of every joint.
    #[arg(long, default_value_t = 3, value_name = "D")]
    degree: usize,
    /// Cost quadrature, RULE:POINTS (gauss, trapezoid, simpson).
    #[arg(long, default_value = "gauss:24", value_name = "RULE:N")]
    quadrature: Quadrature,
    /// SQP starts.
    #[arg(long, default_value_t = 16, value_name = "N")]
    starts: usize,
    /// Seed of the perturbed starts.
    #[arg(long, default_value_t = 1, value_name = "S")]
    seed: u64,
    /// Keep the ZMP in this foot's support region on the grid.
    #[arg(long, value_name = "FOOT", value_parser = ["stilt", "human", "ski"])]
    zmp_foot: Option<String>,
    /// RMS convention of pgm, dbar and dgm: integral, or samples:N.
    #[arg(long, default_value = "integral", value_name = "CONVENTION", value_parser = parse_rms)]
    rms: RmsConvention,
    /// Where to write the JSON (default: stdout).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

fn main() {
    gaitgen::cli::quiet_broken_pipe();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print(); // a closed stdout (`| head`) is no reason to panic
                return;
            }
            eprintln!("gaitgen: {} (try --help)", gaitgen::cli::one_line(&e));
            std::process::exit(2);
        }
    };
    let result = match &cli.command {
        Some(Command::Optimize(args)) => optimize(args),
        Some(Command::Atlas(cmd)) => gaitgen::cli::atlas::run_paper::<Biped4>(cmd),
        None => reproduce(&cli),
    };
    if let Err(msg) = result {
        eprintln!("gaitgen: {msg}");
        std::process::exit(2);
    }
}

/// A finite number.
fn finite(v: &str) -> Result<f64, String> {
    match v.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(format!("`{v}` is not a finite number")),
        Err(_) => Err(format!("`{v}` is not a number")),
    }
}

fn parse_rms(v: &str) -> Result<RmsConvention, String> {
    match v {
        "integral" => Ok(RmsConvention::default()),
        s => match s.strip_prefix("samples:").map(str::parse::<usize>) {
            Some(Ok(n)) if n >= 2 => Ok(RmsConvention::GridSamples(n)),
            _ => Err(format!("`{s}` is not `integral` or `samples:N` (N >= 2)")),
        },
    }
}

fn rms_name(r: &RmsConvention) -> String {
    match r {
        RmsConvention::Integral(q) => format!("integral ({q})"),
        RmsConvention::GridSamples(n) => format!("samples:{n}"),
    }
}

/// Solves one gait, timing the optimisation alone.
fn solve(
    params: &GaitParams,
    options: &PaperOptions,
    sqp: &SqpOptions,
) -> Result<(GaitSolution<4>, f64), String> {
    let problem = paper::biped4_problem::<Biped4>(params, options).map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let solution = sqp::solve(&Biped4, &problem, sqp).map_err(|e| e.to_string())?;
    Ok((solution, t0.elapsed().as_secs_f64() * 1e3))
}

fn evaluate(sol: &GaitSolution<4>, options: &PaperOptions, rms: RmsConvention) -> GaitMeasures {
    measures::evaluate(
        &Biped4,
        &sol.trajectory,
        &paper::paper_weights(),
        options.quadrature,
        rms,
        &PAPER_FEET,
        paper::table_i_reach(),
    )
}

fn optimize(args: &OptimizeArgs) -> Result<(), String> {
    let params = GaitParams {
        speed: args.speed,
        step_length: args.step_length,
        malleolus_height: args.malleolus_height,
        step_height: args.step_height,
        step_height_tol: args.step_height_tol,
    };
    let zmp_foot = args
        .zmp_foot
        .as_ref()
        .and_then(|name| PAPER_FEET.iter().find(|f| f.name == name).copied());
    let options = PaperOptions {
        degree: args.degree,
        grid: args.grid,
        quadrature: args.quadrature,
        zmp_foot,
    };
    let sqp = SqpOptions {
        starts: args.starts.max(1),
        seed: args.seed,
        ..SqpOptions::default()
    };
    let rms = args.rms;
    let (sol, ms) = solve(&params, &options, &sqp)?;
    let m = evaluate(&sol, &options, rms);
    let report = GaitReport::new(&Biped4::JOINT_NAMES, &sol, &m, ms, &rms_name(&rms));
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    match &args.json {
        Some(path) => {
            std::fs::write(path, json + "\n")
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            let path = path.display();
            println!(
                "cost {:.4}  PGM {:.4}  dbar {:.4} m  DGM human {:.4}  ({} iterations, {:.2} ms, converged: {}) -> {path}",
                m.cost, m.pgm, m.dbar, m.feet[1].dgm, sol.iterations, ms, sol.converged
            );
        }
        None => println!("{json}"),
    }
    Ok(())
}

/// Table IV of the paper.
struct PaperRow {
    name: &'static str,
    params: GaitParams,
    cost: f64,
    pgm: f64,
    dbar: f64,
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
const TABLE_IV_K: [f64; 3] = [33.08, 11.05, 6.21];

fn rel(ours: f64, theirs: f64) -> String {
    format!("{:+.1}%", 100.0 * (ours - theirs) / theirs)
}

fn write(dir: &Path, name: &str, text: &str) -> Result<(), String> {
    let path = dir.join(name);
    std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn reproduce(cli: &Cli) -> Result<(), String> {
    let out = cli.out.clone();
    let sqp = SqpOptions {
        starts: cli.starts.max(1),
        ..SqpOptions::default()
    };
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let options = PaperOptions::default();
    let sampled = RmsConvention::GridSamples(options.grid);
    let integral = RmsConvention::default();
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
    let mut solutions = Vec::new();
    let mut json = serde_json::Map::new();
    let mut misses = Vec::new();
    for row in &TABLE_IV {
        let (sol, ms) = solve(&row.params, &options, &sqp)?;
        let mi = evaluate(&sol, &options, integral);
        let ms_ = evaluate(&sol, &options, sampled);
        println!(
            "{} gait (v = {} m/s, sl = {} m, T = {:.4} s): {} iterations, {} QPs, {:.1} ms, converged: {}, KKT residual {:.1e}",
            row.name,
            row.params.speed,
            row.params.step_length,
            row.params.half_period(),
            sol.iterations,
            sol.qp_solves,
            ms,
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
        line("cost J", row.cost, mi.cost, ms_.cost);
        line("PGM", row.pgm, mi.pgm, ms_.pgm);
        line("RMS distance dbar (m)", row.dbar, mi.dbar, ms_.dbar);
        for (k, foot) in PAPER_FEET.iter().enumerate() {
            line(
                &format!("DGM {} foot", foot.name),
                row.dgm[k],
                mi.feet[k].dgm,
                ms_.feet[k].dgm,
            );
        }
        println!(
            "  max |ZMP_x| = {:.4} m; ZMP in support (stilt/human/ski): {:?}; GCOM in support: {:?}\n",
            mi.max_abs_zmp_x,
            mi.feet.iter().map(|f| f.zmp_in_support).collect::<Vec<_>>(),
            mi.feet.iter().map(|f| f.gcom_in_support).collect::<Vec<_>>()
        );
        let mut entry = serde_json::Map::new();
        let r_int = GaitReport::new(&Biped4::JOINT_NAMES, &sol, &mi, ms, &rms_name(&integral));
        let r_smp = GaitReport::new(&Biped4::JOINT_NAMES, &sol, &ms_, ms, &rms_name(&sampled));
        entry.insert(
            "integral".into(),
            serde_json::to_value(r_int).map_err(|e| e.to_string())?,
        );
        entry.insert(
            "samples".into(),
            serde_json::to_value(r_smp).map_err(|e| e.to_string())?,
        );
        json.insert(row.name.into(), serde_json::Value::Object(entry));
        solutions.push((row.name, sol));
    }
    println!(
        "  {:<24} {:>10} {:>12}",
        "bound K (eq 17)", "paper", "gaitgen"
    );
    let reach = paper::table_i_reach();
    for (k, foot) in PAPER_FEET.iter().enumerate() {
        let ours = measures::k_bound(reach, foot);
        println!(
            "  {:<24} {:>10.2} {:>12.4}",
            format!("K {} foot", foot.name),
            TABLE_IV_K[k],
            ours
        );
    }
    println!();
    if misses.is_empty() {
        println!("Every Table IV value is reproduced within 5% under at least one RMS convention.");
    } else {
        println!("Not reproduced within 5% under either RMS convention:");
        for m in &misses {
            println!("  - {m}");
        }
        println!(
            "Why, as far as we can tell: the paper leaves eps and its quadrature unstated and used\n\
             Mathematica's NMinimize (a global, derivative-free search); gaitgen's multi-start SQP\n\
             returns the best local optimum it finds under eps = {} m. See README, \"Reproducing the paper\".",
            paper::DEFAULT_STEP_HEIGHT_TOL
        );
    }

    // What the paper leaves open: eps, and the polynomial degree it calls negligible.
    println!("\nSensitivity (cost J / PGM / DGM human foot, integrals):");
    println!(
        "  {:<26} {:>28} {:>28}",
        "", TABLE_IV[0].name, TABLE_IV[1].name
    );
    let variants = [
        ("eps = 0.01 m, cubic", 0.01, 3),
        ("eps = 0.02 m, cubic", 0.02, 3),
        ("eps = 0.05 m, cubic", 0.05, 3),
        ("eps = 0.01 m, quartic", 0.01, 4),
        ("eps = 0.01 m, quintic", 0.01, 5),
    ];
    let mut sensitivity = Vec::new();
    let mut stopped_short = false;
    for (label, eps, degree) in variants {
        let mut cells = Vec::new();
        for row in &TABLE_IV {
            let params = GaitParams {
                step_height_tol: eps,
                ..row.params
            };
            let opts = PaperOptions { degree, ..options };
            let cell = match solve(&params, &opts, &sqp) {
                Ok((sol, _)) => {
                    stopped_short |= !sol.converged;
                    let m = evaluate(&sol, &opts, integral);
                    sensitivity.push(serde_json::json!({
                        "gait": row.name, "eps": eps, "degree": degree, "cost": m.cost,
                        "pgm": m.pgm, "dgm_human": m.feet[1].dgm, "converged": sol.converged,
                    }));
                    format!(
                        "{:.3} / {:.3} / {:.3}{}",
                        m.cost,
                        m.pgm,
                        m.feet[1].dgm,
                        if sol.converged { "" } else { " (*)" }
                    )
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
    json.insert("sensitivity".into(), serde_json::Value::Array(sensitivity));

    // Files.
    let up = gaitgen::spec::vertical_axis(Biped4::GRAVITY);
    let frames = [
        (Biped4::FRAME_TORSO, "torso"),
        (Biped4::FRAME_SWING_ANKLE, "swing_ankle"),
    ];
    let gaits: Vec<(&str, &gaitgen::Trajectory<4>)> =
        solutions.iter().map(|(n, s)| (*n, &s.trajectory)).collect();
    for (name, traj) in &gaits {
        let file = name.replace('-', "_");
        write(
            &out,
            &format!("{file}.csv"),
            &report::csv(&Biped4, traj, &frames, 201),
        )?;
        write(
            &out,
            &format!("{file}_joints.svg"),
            &report::joints_figure(
                &Biped4,
                traj,
                &format!("Joint angles and velocities, {name} (Figs. 8, 12)"),
            ),
        )?;
        write(
            &out,
            &format!("{file}_torso.svg"),
            &report::frame_figure(
                &Biped4,
                traj,
                Biped4::FRAME_TORSO,
                up,
                &format!("Torso point mass, {name} (Figs. 9, 13)"),
                true,
            ),
        )?;
        write(
            &out,
            &format!("{file}_swing_ankle.svg"),
            &report::frame_figure(
                &Biped4,
                traj,
                Biped4::FRAME_SWING_ANKLE,
                up,
                &format!("Swing ankle, {name} (Figs. 10, 14)"),
                false,
            ),
        )?;
        write(
            &out,
            &format!("{file}_stick.svg"),
            &report::stick_figure(
                &Biped4,
                traj,
                up,
                9,
                &format!("Generated {name} walking motion (Figs. 7, 11)"),
            ),
        )?;
    }
    write(
        &out,
        "torques.svg",
        &report::torques_figure(&Biped4, &gaits, "Actuator torques (Fig. 15)"),
    )?;
    write(
        &out,
        "zmp_gcom.svg",
        &report::zmp_figure(&Biped4, &gaits, &PAPER_FEET),
    )?;
    let feet: Vec<&Foot> = PAPER_FEET.iter().collect();
    json.insert(
        "k".into(),
        serde_json::to_value(
            feet.iter()
                .map(|f| (f.name.to_string(), measures::k_bound(reach, f)))
                .collect::<std::collections::BTreeMap<_, _>>(),
        )
        .map_err(|e| e.to_string())?,
    );
    write(
        &out,
        "results.json",
        &(serde_json::to_string_pretty(&serde_json::Value::Object(json))
            .map_err(|e| e.to_string())?
            + "\n"),
    )?;
    println!(
        "\nWrote figures (SVG), trajectories (CSV) and results (JSON) to {}/",
        out.display()
    );
    Ok(())
}
