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

pub mod analyse;
pub mod atlas;
mod error;
pub mod manifest;

pub use error::CliError;

use crate::measures::{self, RmsConvention, Sole};
use crate::report::{self, StepReport};
use crate::spec::GaitSpec;
use crate::sqp::{self, GaitSolution, SqpOptions};
use crate::GaitModel;
use clap::Parser;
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
    /// The step.
    #[command(flatten)]
    pub step: StepArgs,
}

/// One step: the specification, what overrides its values, how it is solved and where it goes.
#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct StepArgs {
    /// The gait specification (TOML; see `gaitgen::spec`) [default: the program's].
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
    /// Walking speed v (m/s), instead of the specification's.
    #[arg(long, value_name = "V", value_parser = finite)]
    pub speed: Option<f64>,
    /// Step length sl (m), instead of the specification's.
    #[arg(long, value_name = "SL", value_parser = finite)]
    pub step_length: Option<f64>,
    /// Swing-foot height at mid-stance sh (m), instead of the specification's.
    #[arg(long, value_name = "SH", value_parser = finite)]
    pub step_height: Option<f64>,
    /// Tolerance eps of the step height (m), instead of the specification's.
    #[arg(long, value_name = "EPS", value_parser = finite)]
    pub step_height_tol: Option<f64>,
    /// Swing-foot height at -T, the paper's malleolus height mhi (m), instead of the
    /// specification's.
    #[arg(long, alias = "malleolus-height", value_name = "H", value_parser = finite)]
    pub initial_height: Option<f64>,
    /// Points of the constraint grid, instead of the specification's.
    #[arg(long, value_name = "N")]
    pub grid: Option<usize>,
    /// Polynomial degree of every joint, instead of the specification's.
    #[arg(long, value_name = "D")]
    pub degree: Option<usize>,
    /// Cost quadrature RULE:POINTS (gauss, trapezoid, simpson), instead of the specification's.
    #[arg(long, value_name = "RULE:N")]
    pub quadrature: Option<crate::Quadrature>,
    /// Keep the ZMP in this paper foot's support region on the grid (a specification without
    /// a `[support]` of its own).
    #[arg(long, value_name = "FOOT", value_parser = ["stilt", "human", "ski"])]
    pub zmp_foot: Option<String>,
    /// SQP starts: the inverse-kinematics start and seeded perturbations of it.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub starts: usize,
    /// Seed of the perturbed starts.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// SQP iteration limit per start.
    #[arg(long, default_value_t = 200, value_name = "K")]
    pub max_iterations: usize,
    /// The stance-ankle joints of PGM, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "JOINTS")]
    pub ankle: Option<Vec<String>>,
    /// RMS convention of pgm, dbar and dgm: integral, or samples:N.
    #[arg(long, value_name = "CONVENTION", value_parser = parse_rms)]
    pub rms: Option<RmsConvention>,
    /// Folder for the figures (SVG) and the trajectory (CSV).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Where to write the JSON summary (default: DIR/step.json, or standard output).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// A finite number.
fn finite(v: &str) -> Result<f64, String> {
    match v.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(format!("`{v}` is not a finite number")),
        Err(_) => Err(format!("`{v}` is not a number")),
    }
}

/// `integral` or `samples:N`.
fn parse_rms(v: &str) -> Result<RmsConvention, String> {
    match v {
        "integral" => Ok(RmsConvention::default()),
        s => match s.strip_prefix("samples:").map(str::parse::<usize>) {
            Some(Ok(n)) if n >= 2 => Ok(RmsConvention::GridSamples(n)),
            _ => Err(format!("`{s}` is not `integral` or `samples:N` (N >= 2)")),
        },
    }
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
    /// The gait specification file.
    pub spec: Option<PathBuf>,
    /// A problem given in code, used where neither `--spec` nor `spec` is given.
    pub preset: Option<atlas::Preset>,
    /// The output folder.
    pub out: Option<PathBuf>,
}

impl Defaults {
    /// The problem to solve: `--spec`, else the default file, else the preset.
    pub fn preset<M: GaitModel<N>, const N: usize>(
        &self,
        spec: Option<&Path>,
    ) -> Result<atlas::Preset, CliError> {
        match (spec.or(self.spec.as_deref()), &self.preset) {
            (Some(path), _) => Ok(atlas::Preset::read::<M, N>(path)?),
            (None, Some(p)) => Ok(p.clone()),
            (None, None) => Err(CliError::Usage(
                "give a gait specification: --spec FILE".into(),
            )),
        }
    }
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
pub fn run_from<M, const N: usize, I, T>(args: I, defaults: &Defaults) -> Result<(), CliError>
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
            return Err(CliError::Usage(one_line(&e)));
        }
    };
    match &args.command {
        Some(Command::Atlas(cmd)) => {
            // `--spec` is read by the atlas itself; otherwise the program's default, whose
            // error (an unreadable file, or none given) is the command's.
            let preset = match &cmd.args.spec {
                Some(_) => None,
                None => Some(defaults.preset::<M, N>(None)?),
            };
            atlas::run::<M, N>(cmd, preset)
        }
        None => step::<M, N>(&args.step, defaults),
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

/// Applies the flags that override a specification's values.
fn overridden(mut spec: GaitSpec, args: &StepArgs) -> Result<GaitSpec, CliError> {
    let set = |field: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *field = v;
        }
    };
    set(&mut spec.speed, args.speed);
    set(&mut spec.step_length, args.step_length);
    set(&mut spec.step_height, args.step_height);
    set(&mut spec.step_height_tol, args.step_height_tol);
    set(&mut spec.initial_height, args.initial_height);
    spec.grid = args.grid.unwrap_or(spec.grid);
    spec.degree = args.degree.unwrap_or(spec.degree);
    if let Some(q) = args.quadrature {
        spec.quadrature = Some(q.to_string());
    }
    if let Some(name) = &args.zmp_foot {
        spec = spec
            .on_paper_foot(name)
            .map_err(|e| CliError::Usage(format!("--zmp-foot: {e}")))?;
    }
    Ok(spec)
}

/// Optimises, measures and writes one step of model `M`: the specification of `--spec`, else
/// of `defaults`, with the flags' overrides.
pub fn step<M: GaitModel<N> + Default + Sync, const N: usize>(
    args: &StepArgs,
    defaults: &Defaults,
) -> Result<(), CliError> {
    let preset = defaults.preset::<M, N>(args.spec.as_deref())?;
    let spec = overridden(preset.spec, args)?;
    let model = M::default();
    let problem = spec.problem(&model)?;
    let opts = SqpOptions {
        starts: args.starts.max(1),
        seed: args.seed,
        max_iterations: args.max_iterations,
        ..SqpOptions::default()
    };
    let t0 = Instant::now();
    let sol = sqp::solve(&model, &problem, &opts)?;
    let solve_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut setup = preset.setup;
    if let Some(names) = &args.ankle {
        setup.ankle = names
            .iter()
            .map(|n| {
                M::joint_index(n).ok_or_else(|| {
                    CliError::Usage(format!("--ankle: no joint `{n}` in {}", M::NAME))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
    }
    if let Some(rms) = args.rms {
        setup.rms = rms;
    }
    let m = measures::evaluate(
        &model,
        &sol.trajectory,
        &problem.weights,
        problem.quadrature,
        &setup,
    );
    let report = StepReport::new::<M, N>(&sol, &m, setup.rms, solve_ms);
    let json = serde_json::to_string_pretty(&report)?;
    let out = args.out.clone().or_else(|| defaults.out.clone());
    if let Some(dir) = &out {
        let (_, _, up) = GaitSpec::axes::<M, N>();
        let (fwd, lat) = setup.axes;
        write_outputs(&model, &sol, &spec, &m.soles[0].sole, (fwd, lat, up), dir)?;
    }
    let json_path = args
        .json
        .clone()
        .or_else(|| out.as_ref().map(|d| d.join("step.json")));
    match &json_path {
        Some(p) => write(p, &(json + "\n"))?,
        None => println!("{json}"),
    }
    let sole = &m.soles[0];
    println!(
        "{}: one step at {} m/s, step length {} m (T = {:.3} s)\n  cost {:.5}  PGM {:.4}  DGM \
         {:.4} (sagittal {:.4})  K {:.2} on the {} sole  ZMP on it: {}\n  {} in {} iterations, \
         {} QPs, {:.1} ms (KKT {:.1e}, violation {:.1e}){}{}",
        M::NAME,
        spec.speed,
        spec.step_length,
        problem.half_period,
        report.cost,
        report.pgm,
        sole.dgm,
        sole.dgm_sagittal,
        sole.k,
        sole.sole.name,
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

fn write(path: &Path, text: &str) -> Result<(), CliError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(CliError::io("create", dir))?;
    }
    // A file written again is overwritten in place and then cut to its new length, not
    // truncated to nothing first: emptying a file that has data makes ext4 write the old blocks
    // out on close (a millisecond a file), and removing it first costs the inode's eviction.
    let write = || -> std::io::Result<()> {
        use std::io::Write;
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)?;
        file.write_all(text.as_bytes())?;
        file.set_len(text.len() as u64)
    };
    write().map_err(CliError::io("write", path))
}

/// The figures and the CSV trajectory.
fn write_outputs<M: GaitModel<N>, const N: usize>(
    model: &M,
    sol: &GaitSolution<N>,
    spec: &GaitSpec,
    sole: &Sole,
    (fwd, lat, up): (usize, usize, usize),
    dir: &Path,
) -> Result<(), CliError> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_written_again_holds_only_the_new_text() {
        let dir = std::env::temp_dir().join(format!("gaitgen-write-{}", std::process::id()));
        let path = dir.join("out").join("table.csv");
        write(&path, "a long first text\n").unwrap();
        write(&path, "short\n").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "short\n");
        write(&path, "a longer third text than both\n").unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "a longer third text than both\n"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
