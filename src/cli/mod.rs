//! The command line for any compiled model: `gaitgen::cli::run::<MyRobot, N>()` is a whole
//! `main` that optimises one step from a gait specification and writes its measures (JSON),
//! trajectories (CSV) and figures (SVG).
//!
//! ```no_run
//! use gaitgen::gait_model;
//!
//! gait_model!("models/human.urdf", name = Human, root = "left_sole");
//!
//! fn main() {
//!     gaitgen::cli::run::<Human, 15>();
//! }
//! ```
//!
//! `cargo run --release -- --spec robot.gait.toml --out figures/ --json step.json` then prints a
//! summary and writes `step.json`, `trajectory.csv` and the figures. Flags (`--help` lists them):
//! `--spec FILE` (a [`GaitSpec`]), `--speed`, `--step-length` and `--step-height` override the
//! file's values; `--starts N` multi-starts the SQP; `--ankle a,b` names the stance-ankle joints
//! of PGM (default: the joints below the first body with mass); `--out DIR` (figures and CSV),
//! `--json FILE`. A bad flag or an unsolvable gait is one line on stderr and exit status 2.
//!
//! `... -- atlas --spec robot.gait.toml --speed 0.8:1.6:0.1 --step-length 0.4:0.7:0.05` sweeps the
//! specification's parameters (see [`atlas::AtlasArgs`] and [`gaitgen::atlas`]).

pub mod atlas;

use crate::measures::ground::{self, GroundMeasures, Sole};
use crate::measures::RmsConvention;
use crate::report;
use crate::spec::GaitSpec;
use crate::sqp::{self, GaitSolution, SqpOptions};
use crate::GaitModel;
use clap::Parser;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Optimise one step of a compiled biped from a gait specification, and measure it; or, with
/// `atlas`, every step of a grid of parameters.
#[derive(Parser, Debug)]
#[command(
    version,
    about,
    allow_negative_numbers = true,
    args_conflicts_with_subcommands = true
)]
pub struct Args {
    /// `atlas`: every gait of a grid of the specification's parameters.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// The gait specification (TOML; see `gaitgen::spec`).
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
    /// Walking speed v (m/s), instead of the file's.
    #[arg(long, value_name = "V")]
    pub speed: Option<f64>,
    /// Step length sl (m), instead of the file's.
    #[arg(long, value_name = "SL")]
    pub step_length: Option<f64>,
    /// Swing-foot height at mid-stance (m), instead of the file's.
    #[arg(long, value_name = "SH")]
    pub step_height: Option<f64>,
    /// SQP starts: the inverse-kinematics start and seeded perturbations of it.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub starts: usize,
    /// SQP iteration limit per start.
    #[arg(long, default_value_t = 200, value_name = "K")]
    pub max_iterations: usize,
    /// The stance-ankle joints of PGM, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "JOINTS")]
    pub ankle: Option<Vec<String>>,
    /// Folder for the figures (SVG) and the trajectory (CSV).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Where to write the JSON summary (default: DIR/step.json).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// The subcommands of [`run`].
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Optimises and measures every gait of a grid (ranges start:end:step) of the
    /// specification's parameters, on every core; resumable, shardable; atlas.csv and heat maps.
    Atlas(Box<atlas::AtlasCommand>),
}

/// What `run` falls back to when a flag is absent.
#[derive(Clone, Debug, Default)]
pub struct Defaults {
    /// The gait specification.
    pub spec: Option<PathBuf>,
    /// The output folder.
    pub out: Option<PathBuf>,
}

/// The JSON summary of one step.
#[derive(Clone, Debug, Serialize)]
pub struct StepReport {
    /// The model's name.
    pub model: String,
    /// Whether the KKT (1e-6) and feasibility tolerances were met.
    pub converged: bool,
    /// Cost J (eq 20).
    pub cost: f64,
    /// PGM over the stance-ankle joints.
    pub pgm: f64,
    /// The stance-ankle joints.
    pub ankle_joints: Vec<String>,
    /// DGM on the stance sole, with the ground-plane ZMP-GCOM distance.
    pub dgm: f64,
    /// DGM with the sagittal distance (eq 15 as printed).
    pub dgm_sagittal: f64,
    /// RMS ZMP-GCOM distance in the ground plane (m).
    pub dbar: f64,
    /// The bound K (eq 17) on the stance sole.
    pub k: f64,
    /// Whether the ZMP stays on the sole.
    pub zmp_in_support: bool,
    /// Wall time of the optimisation, all starts (ms).
    pub solve_ms: f64,
    /// SQP iterations of the returned start.
    pub iterations: usize,
    /// QP solves over all starts.
    pub qp_solves: usize,
    /// Relative KKT residual at the returned point.
    pub kkt_residual: f64,
    /// Largest constraint violation (m, rad, or fraction of a torque limit).
    pub max_violation: f64,
    /// The worst violation between the grid's points, sampled finely (same units): what the
    /// grid leaves out.
    pub between_grid: Option<crate::problem::SampledViolation>,
    /// T (s).
    pub half_period: f64,
    /// Joint names, the order of `coefficients`.
    pub joints: Vec<String>,
    /// Per joint, coefficients of t^k (t in s) on [-T, T].
    pub coefficients: Vec<Vec<f64>>,
    /// Every measure, per sole.
    pub measures: GroundMeasures,
}

/// The whole command line for model `M`: parses `std::env::args`, exits with the status.
pub fn run<M: GaitModel<N> + Default + Sync, const N: usize>() {
    run_with::<M, N>(Defaults::default())
}

/// Lets a closed stdout end the process quietly, as it does any Unix filter (`gaitgen ... |
/// head`), instead of a panic on the next line printed. Called first by the mains.
pub fn quiet_broken_pipe() {
    #[cfg(unix)]
    // SAFETY: restoring a signal's default disposition, before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// [`run`] with defaults for absent flags (an example's bundled specification, say).
pub fn run_with<M: GaitModel<N> + Default + Sync, const N: usize>(defaults: Defaults) {
    quiet_broken_pipe();
    if let Err(msg) = run_from::<M, N, _, _>(std::env::args_os(), &defaults) {
        eprintln!("{}: {msg}", M::NAME);
        std::process::exit(2);
    }
}

/// [`run_with`] on the given arguments (the program name first), returning the one-line error
/// that `run` prints before exiting with status 2. `--help` and `--version` print and succeed.
pub fn run_from<M, const N: usize, I, T>(args: I, defaults: &Defaults) -> Result<(), String>
where
    M: GaitModel<N> + Default + Sync,
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let args = match Args::try_parse_from(args) {
        Ok(a) => a,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                // A closed stdout (`| head`) is not an error worth a panic.
                let _ = e.print();
                return Ok(());
            }
            return Err(one_line(&e));
        }
    };
    match &args.command {
        Some(Command::Atlas(cmd)) => atlas::run_spec::<M, N>(cmd, defaults.spec.as_deref()),
        None => step::<M, N>(&args, defaults),
    }
}

/// A clap error on one line: its message, with the arguments it lists, without the usage block.
pub fn one_line(e: &clap::Error) -> String {
    let text = e.to_string();
    let message: Vec<&str> = text
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    message.join(" ").trim_start_matches("error: ").to_string()
}

/// Optimises, measures and writes one step.
fn step<M: GaitModel<N> + Default + Sync, const N: usize>(
    args: &Args,
    defaults: &Defaults,
) -> Result<(), String> {
    let path = args
        .spec
        .clone()
        .or_else(|| defaults.spec.clone())
        .ok_or("give a gait specification: --spec FILE")?;
    let mut spec = GaitSpec::read(&path).map_err(|e| e.to_string())?;
    if let Some(v) = args.speed {
        spec.speed = v;
    }
    if let Some(v) = args.step_length {
        spec.step_length = v;
    }
    if let Some(v) = args.step_height {
        spec.step_height = v;
    }
    let model = M::default();
    let problem = spec.problem(&model).map_err(|e| e.to_string())?;
    let opts = SqpOptions {
        starts: args.starts.max(1),
        max_iterations: args.max_iterations,
        ..SqpOptions::default()
    };
    let t0 = Instant::now();
    let sol = sqp::solve(&model, &problem, &opts).map_err(|e| e.to_string())?;
    let solve_ms = t0.elapsed().as_secs_f64() * 1e3;
    let ankle = match &args.ankle {
        Some(names) => names
            .iter()
            .map(|n| {
                M::joint_index(n).ok_or_else(|| format!("--ankle: no joint `{n}` in {}", M::NAME))
            })
            .collect::<Result<Vec<_>, _>>()?,
        None => ground::stance_ankle::<M, N>(),
    };
    let soles = spec.soles();
    let (fwd, lat, up) = GaitSpec::axes::<M, N>();
    let m = ground::evaluate(
        &model,
        &sol.trajectory,
        &problem.weights,
        problem.quadrature,
        RmsConvention::default(),
        &ankle,
        &soles,
        (fwd, lat),
    );
    let report = step_report::<M, N>(&sol, m, solve_ms);
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    let out = args.out.clone().or_else(|| defaults.out.clone());
    if let Some(dir) = &out {
        write_outputs(&model, &sol, &spec, &soles[0], (fwd, lat, up), dir)?;
    }
    let json_path = args
        .json
        .clone()
        .or_else(|| out.as_ref().map(|d| d.join("step.json")));
    match &json_path {
        Some(p) => write(p, &(json + "\n"))?,
        None => println!("{json}"),
    }
    let sole = &report.measures.soles[0];
    println!(
        "{}: one step at {} m/s, step length {} m (T = {:.3} s)\n  cost {:.5}  PGM {:.4}  DGM \
         {:.4} (sagittal {:.4})  K {:.2}  ZMP on the sole: {}\n  {} in {} iterations, {} QPs, \
         {:.1} ms (KKT {:.1e}, violation {:.1e}){}{}",
        M::NAME,
        spec.speed,
        spec.step_length,
        problem.half_period,
        report.cost,
        report.pgm,
        sole.dgm,
        sole.dgm_sagittal,
        sole.k,
        sole.zmp_in_support,
        if report.converged {
            "converged"
        } else {
            "NOT converged"
        },
        report.iterations,
        report.qp_solves,
        solve_ms,
        report.kkt_residual,
        report.max_violation,
        between_grid_line(report.between_grid.as_ref(), opts.feasibility_tolerance),
        match (&out, &json_path) {
            (Some(d), _) => format!(
                "\n  wrote figures, trajectory.csv and step.json to {}",
                d.display()
            ),
            (None, Some(p)) => format!("\n  wrote {}", p.display()),
            _ => String::new(),
        }
    );
    Ok(())
}

/// The summary's line on what the grid leaves out: the worst violation between its points, or
/// that every constraint holds there to `tolerance` (the optimiser's feasibility tolerance).
pub fn between_grid_line(b: Option<&crate::problem::SampledViolation>, tolerance: f64) -> String {
    match b {
        Some(b) if b.violation > tolerance => format!(
            "\n  between the grid's points: `{}` off by {:.1e} at t = {:+.4} s",
            b.constraint, b.violation, b.t
        ),
        Some(_) => {
            format!("\n  between the grid's points: every constraint holds to {tolerance:e}")
        }
        None => String::new(),
    }
}

fn step_report<M: GaitModel<N>, const N: usize>(
    sol: &GaitSolution<N>,
    measures: GroundMeasures,
    solve_ms: f64,
) -> StepReport {
    let sole = &measures.soles[0];
    StepReport {
        model: M::NAME.to_string(),
        converged: sol.converged,
        cost: measures.cost,
        pgm: measures.pgm,
        ankle_joints: measures.ankle_joints.clone(),
        dgm: sole.dgm,
        dgm_sagittal: sole.dgm_sagittal,
        dbar: measures.dbar,
        k: sole.k,
        zmp_in_support: sole.zmp_in_support,
        solve_ms,
        iterations: sol.iterations,
        qp_solves: sol.qp_solves,
        kkt_residual: sol.kkt_residual,
        max_violation: sol.max_violation,
        between_grid: sol.between_grid.clone(),
        half_period: sol.trajectory.half_period,
        joints: M::JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        coefficients: sol.trajectory.coefficients.to_vec(),
        measures,
    }
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The figures and the CSV trajectory.
fn write_outputs<M: GaitModel<N>, const N: usize>(
    model: &M,
    sol: &GaitSolution<N>,
    spec: &GaitSpec,
    sole: &Sole,
    (fwd, lat, up): (usize, usize, usize),
    dir: &Path,
) -> Result<(), String> {
    let traj = &sol.trajectory;
    let swing = M::frame_index(&spec.swing_foot.frame).expect("resolved by the problem");
    let name = M::NAME;
    write(
        &dir.join("trajectory.csv"),
        &report::csv(model, traj, &[(swing, &spec.swing_foot.frame)], 101),
    )?;
    write(
        &dir.join("stick_sagittal.svg"),
        &report::stick_figure_in(
            model,
            traj,
            (fwd, up),
            "x (m)",
            9,
            &format!("{name}: the step seen from the side"),
        ),
    )?;
    write(
        &dir.join("stick_frontal.svg"),
        &report::stick_figure_in(
            model,
            traj,
            (lat, up),
            "y (m)",
            9,
            &format!("{name}: the step seen from the front"),
        ),
    )?;
    write(
        &dir.join("footprint.svg"),
        &report::footprint_figure(
            model,
            traj,
            sole,
            (fwd, lat),
            &format!("{name}: ZMP and GCOM over the stance sole"),
        ),
    )?;
    write(
        &dir.join("joints.svg"),
        &report::joints_figure(model, traj, &format!("{name}: joint angles and velocities")),
    )?;
    write(
        &dir.join("torques.svg"),
        &report::torques_figure(
            model,
            &[("the step", traj)],
            &format!("{name}: actuator torques"),
        ),
    )
}
