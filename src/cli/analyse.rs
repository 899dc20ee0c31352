//! `gaitgen analyse`: the dynamics and gait measures of a recorded walk, from a model file
//! (OpenSim, URDF or DH, read at run time) and the trial's files; or of every trial of a
//! manifest ([`super::manifest`]).
//!
//! Writes, in `--out`: `summary.json` (every single-support window's measures and their
//! statistics, the residuals), `windows.csv` (a row per window), `frames.csv` (a row per frame)
//! and, unless `--no-figures`, `moments.svg`, `footprints.svg` and `measures.svg`.

use super::{write, CliError};
use crate::report::walk::{self, Inputs, WalkReport};
use crate::runtime::{self, RuntimeModel};
use crate::trial::analysis::{analyse, Analysis, AnalysisOptions};
use crate::trial::dynamics::Multibody;
use crate::trial::foot::SoleSize;
use crate::trial::motion::{Trial, DEFAULT_CUTOFF};
use crate::trial::recording::Recording;
use crate::trial::stance::DEFAULT_THRESHOLD;
use std::path::{Path, PathBuf};

/// The dynamics and gait measures of a recorded walk.
#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct AnalyseArgs {
    /// The model (`.osim`, `.urdf`, `.dh.toml`), read at run time.
    #[arg(long, value_name = "FILE", required_unless_present = "manifest")]
    pub model: Option<PathBuf>,
    /// The coordinates over time (an OpenSim Storage file: `.mot`, `.sto`).
    #[arg(long, value_name = "FILE", required_unless_present = "manifest")]
    pub motion: Option<PathBuf>,
    /// The ExternalLoads file: which plate pushes on which body.
    #[arg(long, value_name = "FILE")]
    pub loads: Option<PathBuf>,
    /// The ground reactions (a Storage file), instead of the loads file's `<datafile>`.
    #[arg(long, value_name = "FILE")]
    pub grf: Option<PathBuf>,
    /// A manifest of trials (CSV: subject, model, motion, grf, loads, foot) to analyse instead.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["model", "motion", "loads", "grf"])]
    pub manifest: Option<PathBuf>,
    /// Low-pass cutoff of the coordinates (Hz), or `none` [default: 6, OpenSim's setups'].
    #[arg(long, value_name = "HZ", value_parser = parse_cutoff)]
    pub cutoff: Option<Cutoff>,
    /// Analyse the frames from START to END s only (OpenSim's `time_range`); the whole motion
    /// is filtered first.
    #[arg(long, value_name = "START:END", value_parser = parse_window)]
    pub time: Option<[f64; 2]>,
    /// Vertical force over which a foot is in stance (N).
    #[arg(long, default_value_t = DEFAULT_THRESHOLD, value_name = "N", value_parser = super::finite)]
    pub threshold: f64,
    /// A single-support window START:END (s), instead of those found; repeatable.
    #[arg(long = "window", value_name = "START:END", value_parser = parse_window)]
    pub windows: Vec<[f64; 2]>,
    /// The stance sole HEEL,TOE,WIDTH (m; heel and toe from the ankle centre) [default: the
    /// model's foot].
    #[arg(long, value_name = "HEEL,TOE,WIDTH", value_parser = parse_foot)]
    pub foot: Option<SoleSize>,
    /// Output folder.
    #[arg(long, default_value = "gaitgen-analyse", value_name = "DIR")]
    pub out: PathBuf,
    /// Leave the figures out.
    #[arg(long)]
    pub no_figures: bool,
    /// With --manifest: threads [default: every core].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// With --manifest: analyse the share I/N of the trials (I from 0), for a job array.
    #[arg(long, default_value = "0/1", value_name = "I/N")]
    pub shard: crate::atlas::Shard,
}

/// The coordinates' filter: a cutoff, or none.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cutoff(pub Option<f64>);

fn parse_cutoff(v: &str) -> Result<Cutoff, String> {
    if v == "none" {
        return Ok(Cutoff(None));
    }
    match super::finite(v)? {
        hz if hz > 0.0 => Ok(Cutoff(Some(hz))),
        _ => Err(format!("`{v}` is not a positive frequency or `none`")),
    }
}

fn parse_window(v: &str) -> Result<[f64; 2], String> {
    let (a, b) = v
        .split_once(':')
        .ok_or_else(|| format!("`{v}` is not START:END"))?;
    let (a, b) = (super::finite(a)?, super::finite(b)?);
    if a < b {
        Ok([a, b])
    } else {
        Err(format!("`{v}`: the window ends before it starts"))
    }
}

/// `HEEL,TOE,WIDTH`, each a length (m), heel and toe not both zero, width positive.
pub(super) fn parse_foot(v: &str) -> Result<SoleSize, String> {
    let parts: Vec<&str> = v.split(',').collect();
    let [h, t, w] = parts[..] else {
        return Err(format!("`{v}` is not HEEL,TOE,WIDTH"));
    };
    let (heel, toe, width) = (super::finite(h)?, super::finite(t)?, super::finite(w)?);
    if heel < 0.0 || toe < 0.0 || heel + toe <= 0.0 || width <= 0.0 {
        return Err(format!(
            "`{v}`: heel and toe must be lengths (not both zero) and the width positive"
        ));
    }
    Ok(SoleSize { heel, toe, width })
}

/// One trial's files and settings.
#[derive(Clone, Debug)]
pub struct TrialFiles {
    /// The motion.
    pub motion: PathBuf,
    /// The ExternalLoads file.
    pub loads: Option<PathBuf>,
    /// The ground reactions, instead of the loads file's.
    pub grf: Option<PathBuf>,
    /// The analysis's options.
    pub options: AnalysisOptions,
    /// The cutoff (Hz) or none.
    pub cutoff: Option<f64>,
    /// The time range analysed.
    pub span: Option<[f64; 2]>,
}

impl TrialFiles {
    /// The files read, before they meet a model.
    pub fn recording(&self) -> Result<Recording, CliError> {
        Recording::read(&self.motion, self.loads.as_deref(), self.grf.as_deref())
            .map_err(|e| CliError::Usage(e.to_string()))
    }
}

impl AnalyseArgs {
    /// The options of the analysis.
    pub fn options(&self) -> AnalysisOptions {
        AnalysisOptions {
            threshold: self.threshold,
            windows: (!self.windows.is_empty()).then(|| self.windows.clone()),
            sole: self.foot,
        }
    }

    /// The cutoff: given, else OpenSim's default.
    pub fn cutoff(&self) -> Option<f64> {
        self.cutoff.map_or(Some(DEFAULT_CUTOFF), |c| c.0)
    }
}

/// Reads a model file at run time (an OpenSim model through the cache, [`runtime::read_cached`]),
/// its error one line naming the file.
pub fn model(path: &Path) -> Result<RuntimeModel, CliError> {
    runtime::read_cached(path).map_err(|e| CliError::Usage(e.to_string()))
}

/// Reads and analyses one trial on `model`.
pub fn one<M: Multibody + ?Sized>(
    model: &M,
    files: &TrialFiles,
) -> Result<(Trial, Analysis), CliError> {
    analysed(model, &files.recording()?, files)
}

/// Analyses the trial of `recording` on `model`.
pub fn analysed<M: Multibody + ?Sized>(
    model: &M,
    recording: &Recording,
    files: &TrialFiles,
) -> Result<(Trial, Analysis), CliError> {
    let usage = |e: &dyn std::fmt::Display| CliError::Usage(e.to_string());
    let trial = Trial::on(model, recording, files.cutoff, files.span).map_err(|e| usage(&e))?;
    let analysis = analyse(model, &trial, &files.options).map_err(|e| usage(&e))?;
    Ok((trial, analysis))
}

fn shown(p: &Path) -> String {
    p.display().to_string()
}

/// Writes one trial's summary, tables and (with `figures`) figures into `out`.
pub fn write_trial<M: Multibody + ?Sized>(
    model: &M,
    model_path: &Path,
    files: &TrialFiles,
    (trial, analysis): (&Trial, &Analysis),
    out: &Path,
    figures: bool,
) -> Result<WalkReport, CliError> {
    std::fs::create_dir_all(out).map_err(CliError::io("create", out))?;
    let inputs = Inputs {
        model: shown(model_path),
        motion: shown(&files.motion),
        loads: files.loads.as_deref().map(shown),
        grf: files.grf.as_deref().map(shown),
        cutoff_hz: files.cutoff,
        threshold_n: files.options.threshold,
    };
    let report = WalkReport::new(analysis, inputs);
    let rotational = model.rotational();
    write(
        &out.join("summary.json"),
        &(serde_json::to_string_pretty(&report)? + "\n"),
    )?;
    write(&out.join("windows.csv"), &walk::windows_csv(analysis))?;
    write(
        &out.join("frames.csv"),
        &walk::frames_csv(analysis, &trial.q, &rotational),
    )?;
    if figures {
        use crate::report::walk_figures as fig;
        let name = model.tree().name;
        let axes = crate::model::ground_axes(model.gravity());
        write(
            &out.join("moments.svg"),
            &fig::moments_figure(analysis, &rotational, &format!("{name}: joint moments")),
        )?;
        write(
            &out.join("footprints.svg"),
            &fig::footprints_figure(
                analysis,
                (axes.0, axes.1),
                &format!("{name}: seen from above"),
            ),
        )?;
        write(
            &out.join("measures.svg"),
            &fig::measures_figure(analysis, &format!("{name}: the measures per step")),
        )?;
    }
    Ok(report)
}

/// The windows as a table on standard output.
pub fn print_windows(report: &WalkReport) {
    println!(
        "{:>3}  {:<10} {:>13}  {:>6} {:>8} {:>8} {:>9} {:>9} {:>9} {:>9}",
        "#",
        "stance",
        "time (s)",
        "PGM",
        "DGM zmp",
        "DGM cop",
        "dbar (cm)",
        "MoS AP",
        "MoS ML",
        "ZMP-COP"
    );
    let cm = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{:.2}", 100.0 * x));
    let plain = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.3}"));
    for w in &report.windows {
        let m = &w.measures;
        println!(
            "{:>3}  {:<10} {:>6.3}-{:<6.3}  {:>6.3} {:>8.3} {:>8} {:>9} {:>9} {:>9} {:>9}",
            w.index,
            w.stance,
            w.start_time,
            w.end_time,
            m.pgm,
            m.dgm_zmp,
            plain(m.dgm_cop),
            cm(Some(m.dbar_zmp)),
            cm(Some(m.mos_ap_min)),
            cm(Some(m.mos_ml_min)),
            cm(m.zmp_cop_rms),
        );
    }
    if report.windows.is_empty() {
        println!("(no single-support window between two double supports)");
    }
}

/// `gaitgen analyse`.
pub fn run(args: &AnalyseArgs) -> Result<(), CliError> {
    if let Some(manifest) = &args.manifest {
        return super::manifest::run(manifest, args);
    }
    let (Some(model_path), Some(motion)) = (&args.model, &args.motion) else {
        return Err(CliError::Usage(
            "give --model and --motion, or --manifest".into(),
        ));
    };
    let files = TrialFiles {
        motion: motion.clone(),
        loads: args.loads.clone(),
        grf: args.grf.clone(),
        options: args.options(),
        cutoff: args.cutoff(),
        span: args.time,
    };
    let (model, recording) = (model(model_path), files.recording());
    let (model, recording) = (model?, recording?);
    let (trial, analysis) = analysed(&model, &recording, &files)?;
    let report = write_trial(
        &model,
        model_path,
        &files,
        (&trial, &analysis),
        &args.out,
        !args.no_figures,
    )?;
    print_windows(&report);
    println!("wrote {}", args.out.display());
    Ok(())
}
