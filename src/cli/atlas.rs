//! `atlas`: every gait of a parameter grid, optimised and measured (see [`gaitgen::atlas`]), on
//! the command line: ranges, threads, progress, shards and their merge, heat maps.

use crate::atlas::{
    self, Axis, GaitFamily, Manifest, Range, Shard, SpecFamily, Summary, SweepOptions,
};
use crate::cli::CliError;
use crate::measures::MeasureSetup;
use crate::report::heatmap;
use crate::spec::GaitSpec;
use crate::sqp::SqpOptions;
use crate::{GaitError, GaitModel};
use clap::{Args, Subcommand};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `atlas`: sweep a grid of gaits, or `atlas merge` the shards of one.
#[derive(Args, Debug, Clone)]
#[command(args_conflicts_with_subcommands = true, allow_negative_numbers = true)]
pub struct AtlasCommand {
    /// `merge`: join the shards of an atlas.
    #[command(subcommand)]
    pub merge: Option<MergeCommand>,
    /// The grid and how to solve it.
    #[command(flatten)]
    pub args: AtlasArgs,
}

/// The subcommands of `atlas`.
#[derive(Subcommand, Debug, Clone)]
pub enum MergeCommand {
    /// Joins the shards of an atlas (`--shard i/n` runs) into one, and draws its heat maps.
    Merge {
        /// The shards' folders.
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// Where the whole atlas goes.
        #[arg(long, default_value = "atlas", value_name = "DIR")]
        out: PathBuf,
    },
}

/// The grid (each parameter a value or a range `start:end:step`, ends included) and how to
/// solve it.
#[derive(Args, Debug, Clone)]
pub struct AtlasArgs {
    /// Walking speeds v (m/s).
    #[arg(long, default_value = "0.3:2.0:0.05", value_name = "RANGE")]
    pub speed: Range,
    /// Step lengths sl (m).
    #[arg(long, default_value = "0.2:0.8:0.02", value_name = "RANGE")]
    pub step_length: Range,
    /// Step heights at mid-stance sh (m) [default: 0.1, or the specification's].
    #[arg(long, value_name = "RANGE")]
    pub step_height: Option<Range>,
    /// Tolerances eps of the step height (m) [default: 0.01, or the specification's].
    #[arg(long, value_name = "RANGE")]
    pub step_height_tol: Option<Range>,
    /// Swing-foot heights at -T, the paper's malleolus height mhi (m) [default: the
    /// specification's].
    #[arg(long, alias = "malleolus-height", value_name = "RANGE")]
    pub initial_height: Option<Range>,
    /// Step widths (m) [default: the specification's].
    #[arg(long, value_name = "RANGE")]
    pub step_width: Option<Range>,
    /// Polynomial degrees [default: 3, or the specification's].
    #[arg(long, value_name = "RANGE")]
    pub degree: Option<Range>,
    /// Points of the constraint grid [default: 11, or the specification's].
    #[arg(long, value_name = "RANGE")]
    pub grid: Option<Range>,
    /// A gait specification (TOML) [default: the program's: the paper's problem for `gaitgen`].
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
    /// SQP starts of a cold cell (where no warm start converges).
    #[arg(long, default_value_t = 16, value_name = "N")]
    pub starts: usize,
    /// Seed of the cold cells' perturbed starts.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// SQP iteration limit per start.
    #[arg(long, default_value_t = 200, value_name = "K")]
    pub max_iterations: usize,
    /// Keep the ZMP in this paper foot's support region on the grid [a specification without a
    /// `[support]` of its own].
    #[arg(long, value_name = "FOOT", value_parser = ["stilt", "human", "ski"])]
    pub zmp_foot: Option<String>,
    /// Solve every cell cold, without continuation (the baseline of warm starts).
    #[arg(long)]
    pub cold: bool,
    /// Keep continuation's gaits: no repair of the branch boundaries after the sweep.
    #[arg(long)]
    pub no_repair: bool,
    /// Threads [default: every core].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// Compute the share i/n of the cells (i from 0), for a batch job array.
    #[arg(long, default_value = "0/1", value_name = "I/N")]
    pub shard: Shard,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// The atlas's folder (an unfinished atlas there resumes).
    #[arg(long, default_value = "atlas", value_name = "DIR")]
    pub out: PathBuf,
}

/// The problem an atlas sweeps when no `--spec` is given, and how its gaits are measured.
#[derive(Clone, Debug)]
pub struct Preset {
    /// What the manifest calls the problem.
    pub label: String,
    /// The specification the axes start from.
    pub spec: GaitSpec,
    /// How each gait is measured.
    pub setup: MeasureSetup,
    /// Cells marked on the heat maps: label, speed, step length.
    pub marks: Vec<(String, f64, f64)>,
}

impl Preset {
    /// A specification file, measured on its soles ([`gaitgen_core::measures::ground::soles`]) as
    /// [`MeasureSetup::of`] says.
    pub fn read<M: GaitModel<N>, const N: usize>(path: &Path) -> Result<Preset, GaitError> {
        let spec = GaitSpec::read(path)?;
        Ok(Preset {
            label: format!("the gait specification {}", path.display()),
            setup: MeasureSetup::of::<M, N>(crate::measures::soles(&spec)),
            spec,
            marks: Vec::new(),
        })
    }
}

/// Runs `atlas` on model `M`: the specification of `--spec`, or else `preset`.
pub fn run<M: GaitModel<N> + Default + Sync, const N: usize>(
    cmd: &AtlasCommand,
    preset: Option<Preset>,
) -> Result<(), CliError> {
    if let Some(MergeCommand::Merge { dirs, out }) = &cmd.merge {
        return merge(dirs, out);
    }
    let a = &cmd.args;
    let mut preset = match (&a.spec, preset) {
        (Some(path), _) => Preset::read::<M, N>(path)?,
        (None, Some(p)) => p,
        (None, None) => {
            return Err(CliError::Usage(
                "give a gait specification: --spec FILE".into(),
            ))
        }
    };
    if let Some(name) = &a.zmp_foot {
        preset.spec = preset
            .spec
            .clone()
            .on_paper_foot(name)
            .map_err(|e| CliError::Usage(format!("--zmp-foot: {e}")))?;
    }
    let spec = &preset.spec;
    let keep = |r: &Option<Range>, v: f64| r.clone().unwrap_or_else(|| Range::value(v));
    let mut ranges = vec![
        ("speed", a.speed.clone()),
        ("step_length", a.step_length.clone()),
        ("step_height", keep(&a.step_height, spec.step_height)),
        (
            "step_height_tol",
            keep(&a.step_height_tol, spec.step_height_tol),
        ),
        (
            "initial_height",
            keep(&a.initial_height, spec.initial_height),
        ),
    ];
    if let Some(w) = a
        .step_width
        .clone()
        .or(spec.step_width.map(|w| keep(&None, w)))
    {
        ranges.push(("step_width", w));
    }
    ranges.push(("degree", keep(&a.degree, spec.degree as f64)));
    ranges.push(("grid", keep(&a.grid, spec.grid as f64)));
    let (axes, fixed) = split(&ranges);
    let family = SpecFamily {
        model: M::default(),
        spec: preset.spec.clone(),
        axes: axes.iter().map(|x| x.name.clone()).collect(),
        setup: preset.setup.clone(),
    }
    .fixing(&fixed)?;
    let settings = serde_json::json!({
        "problem": preset.label,
        "fixed": fixed.iter().map(|(n, v)| (n.to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
        "zmp_foot": a.zmp_foot,
        "rms": preset.setup.rms.to_string(),
        "specification": format!("{:?}", family.spec),
        "marks": preset.marks.iter().map(|(l, v, sl)| serde_json::json!([l, v, sl])).collect::<Vec<_>>(),
    });
    let manifest = manifest::<N>(
        format!("{}: {}", M::NAME, preset.label),
        &axes,
        settings,
        family.measure_names(),
        &M::JOINT_NAMES,
        a,
    );
    execute(&family, axes, &manifest, a)
}

/// The swept axes (speed and step length always, any other parameter with several values) and
/// the fixed parameters.
fn split(ranges: &[(&'static str, Range)]) -> (Vec<Axis>, Vec<(&'static str, f64)>) {
    let mut axes = Vec::new();
    let mut fixed = Vec::new();
    for (name, r) in ranges {
        if matches!(*name, "speed" | "step_length") || r.values.len() > 1 {
            axes.push(Axis {
                name: name.to_string(),
                range: r.clone(),
            });
        } else {
            fixed.push((*name, r.values[0]));
        }
    }
    (axes, fixed)
}

fn manifest<const N: usize>(
    family: String,
    axes: &[Axis],
    mut settings: serde_json::Value,
    measures: Vec<String>,
    joints: &[&str],
    a: &AtlasArgs,
) -> Manifest {
    settings["sqp"] = serde_json::json!({
        "cold_starts": a.starts.max(1),
        "seed": a.seed,
        "max_iterations": a.max_iterations,
        "continuation": !a.cold,
        "repair": !a.cold && !a.no_repair,
    });
    Manifest {
        family,
        axes: axes
            .iter()
            .map(|x| (x.name.clone(), x.range.text.clone()))
            .collect(),
        settings,
        measures,
        joints: joints.iter().map(|s| s.to_string()).collect(),
        shard: a.shard.to_string(),
    }
}

fn execute<F: GaitFamily<N>, const N: usize>(
    family: &F,
    axes: Vec<Axis>,
    manifest: &Manifest,
    a: &AtlasArgs,
) -> Result<(), CliError> {
    let grid = atlas::Grid { axes };
    // A cell the problem rejects outright (a zero speed, a fractional degree) is a bad flag,
    // not an infeasible gait.
    for cell in [0, grid.cells() - 1] {
        if let Err(e @ GaitError::InvalidProblem(_)) = family.problem(&grid.values(cell)) {
            return Err(e.into());
        }
    }
    let opts = SweepOptions {
        cold: SqpOptions {
            starts: a.starts.max(1),
            max_iterations: a.max_iterations,
            seed: a.seed,
            ..SqpOptions::default()
        },
        warm: SqpOptions {
            max_iterations: a.max_iterations,
            seed: a.seed,
            ..SweepOptions::default().warm
        },
        cold_only: a.cold,
        repair: !a.no_repair,
        shard: a.shard,
    };
    let threads = a.threads.map_or(0, usize::from);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::Usage(format!("--threads: {e}")))?;
    let progress = Progress::new(a.quiet);
    let t0 = Instant::now();
    let summary = pool.install(|| {
        atlas::run(family, &grid, manifest, &opts, &a.out, &|done, total| {
            progress.update(done, total)
        })
    })?;
    progress.finish();
    let seconds = t0.elapsed().as_secs_f64();
    report(
        &summary,
        seconds,
        pool.current_num_threads(),
        &a.out,
        a.shard,
    );
    if a.shard == Shard::WHOLE {
        draw(&a.out)?;
    } else if !a.quiet {
        println!(
            "  shard {}: merge the shards with `atlas merge DIR...` for the heat maps",
            a.shard
        );
    }
    Ok(())
}

fn report(s: &Summary, seconds: f64, threads: usize, out: &Path, shard: Shard) {
    let new = s.cells - s.resumed;
    let rate = if seconds > 0.0 {
        new as f64 / seconds * 60.0
    } else {
        0.0
    };
    let [c, n, i] = s.statuses;
    println!(
        "atlas: {} cells{} in {} ({} resumed, {new} solved in {seconds:.2} s on {threads} threads: \
         {rate:.0} gaits/min)",
        s.cells,
        if shard == Shard::WHOLE { String::new() } else { format!(" of shard {shard}") },
        out.display(),
        s.resumed,
    );
    println!(
        "  solved: {c} converged, {n} not converged, {i} infeasible; {} QPs ({:.1} per cell)",
        s.qp_solves,
        s.qp_solves as f64 / new.max(1) as f64,
    );
    let (cold, cold_qps) = s.cold;
    if s.warm > 0 && cold > 0 {
        let (w, k) = (
            s.warm_qp_solves as f64 / s.warm as f64,
            cold_qps as f64 / cold as f64,
        );
        println!(
            "  warm starts: {} cells at {w:.1} QPs each; cold multi-starts: {cold} {} with a gait \
             at {k:.1}: warm starts saved about {:.0} QPs ({:.0}x fewer per cell)",
            s.warm,
            if cold == 1 { "cell" } else { "cells" },
            s.warm as f64 * (k - w),
            k / w
        );
    }
    let (repaired, trials, qps) = s.repaired;
    if trials > 0 {
        println!(
            "  repair of branch boundaries: {trials} warm starts from neighbours ({qps} QPs) \
             lowered the cost of {repaired} {}",
            if repaired == 1 { "cell" } else { "cells" }
        );
    }
}

fn merge(dirs: &[PathBuf], out: &Path) -> Result<(), CliError> {
    let cells = atlas::merge(dirs, out)?;
    println!(
        "atlas: merged {} {}, {cells} cells, into {}",
        dirs.len(),
        if dirs.len() == 1 { "folder" } else { "folders" },
        out.display()
    );
    draw(out)
}

/// The heat maps of the atlas in `dir`.
fn draw(dir: &Path) -> Result<(), CliError> {
    let table = atlas::read_table(dir)?;
    let written = heatmap::atlas_figures(&table, dir)?;
    if !written.is_empty() {
        println!("  heat maps: {}", written.join(", "));
    }
    Ok(())
}

/// A progress bar on a terminal, plain lines otherwise, nothing with `--quiet`.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    plain: bool,
    last: std::sync::Mutex<Instant>,
    start: Instant,
    resumed: std::sync::OnceLock<usize>,
}

impl Progress {
    fn new(quiet: bool) -> Progress {
        let terminal = std::io::stderr().is_terminal();
        let bar = (!quiet && terminal).then(|| {
            let bar = indicatif::ProgressBar::new(0);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} cells  {msg}  ETA {eta}",
                )
                .expect("a valid template"),
            );
            bar
        });
        Progress {
            bar,
            plain: !quiet && !terminal,
            last: std::sync::Mutex::new(Instant::now()),
            start: Instant::now(),
            resumed: std::sync::OnceLock::new(),
        }
    }

    fn update(&self, done: usize, total: usize) {
        if let Some(bar) = &self.bar {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
            // The rate of this run: cells found finished on disk (the first count) aside.
            let resumed = *self.resumed.get_or_init(|| done);
            let s = self.start.elapsed().as_secs_f64();
            if s > 0.0 {
                let rate = (done - resumed) as f64 / s * 60.0;
                bar.set_message(format!("{rate:.0} gaits/min"));
            }
        } else if self.plain {
            let mut last = self.last.lock().expect("not poisoned");
            if done == total || last.elapsed().as_secs_f64() >= 2.0 {
                *last = Instant::now();
                let s = self.start.elapsed().as_secs_f64();
                eprintln!("atlas: {done}/{total} cells, {s:.1} s");
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
