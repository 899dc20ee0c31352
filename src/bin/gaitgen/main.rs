//! The `gaitgen` command: reproduces the paper on the bundled biped (no subcommand), optimises
//! one of its gaits (`optimize`), or sweeps an atlas of them (`atlas`). Every path is the one any
//! model takes through [`gaitgen::cli`]: the paper's problem is a gait specification
//! ([`gaitgen::paper::biped4_spec`]) and Table IV's measures a [`gaitgen::measures::MeasureSetup`].

mod reproduce;

use clap::{Parser, Subcommand};
use gaitgen::cli::atlas::Preset;
use gaitgen::cli::{self, Defaults, StepArgs};
use gaitgen::gait_model;
use gaitgen::measures::RmsConvention;
use gaitgen::paper::{self, PaperOptions};
use std::path::PathBuf;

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
    /// Optimises one gait of the bundled biped4 (the paper's problem, or --spec FILE) and
    /// measures it as Table IV does; prints its JSON (or writes --json FILE, --out DIR).
    Optimize(Box<StepArgs>),
    /// Optimises and measures every gait of a grid (ranges start:end:step), on every core;
    /// resumable, shardable; writes atlas.csv and heat maps.
    Atlas(Box<cli::atlas::AtlasCommand>),
    /// The dynamics and gait measures of a recorded walk (an OpenSim, URDF or DH model read at
    /// run time; the motion, ground reactions and external loads): joint moments, ZMP, COP,
    /// GCOM, PGM, DGM, K, margins of stability per single-support window; or of every trial
    /// of a manifest.
    Analyse(Box<cli::analyse::AnalyseArgs>),
}

/// The paper's problem on biped4 with Table IV's measures (integral RMS unless `--rms`), the
/// human-like gait's parameters where no flag or axis sets them.
fn paper_preset() -> Preset {
    Preset {
        label: "the paper's gait problem (eqs 20, 24-28), Table I".into(),
        spec: paper::biped4_spec(&paper::HUMAN_LIKE, &PaperOptions::default()),
        setup: paper::measure_setup::<Biped4>(RmsConvention::default()),
        marks: [
            ("human-like", paper::HUMAN_LIKE),
            ("robotic", paper::ROBOTIC),
        ]
        .map(|(name, g)| (name.to_string(), g.speed, g.step_length))
        .to_vec(),
    }
}

fn main() {
    cli::quiet_broken_pipe();
    let args = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print(); // a closed stdout (`| head`) is no reason to panic
                return;
            }
            eprintln!("gaitgen: {} (try --help)", cli::one_line(&e));
            std::process::exit(2);
        }
    };
    let result = match &args.command {
        Some(Command::Optimize(step)) => {
            let defaults = Defaults {
                preset: Some(paper_preset()),
                ..Defaults::default()
            };
            cli::step::<Biped4, 4>(step, &defaults)
        }
        Some(Command::Atlas(cmd)) => cli::atlas::run::<Biped4, 4>(cmd, Some(paper_preset())),
        Some(Command::Analyse(a)) => cli::analyse::run(a),
        None => reproduce::run(&args.out, args.starts),
    };
    if let Err(msg) = result {
        eprintln!("gaitgen: {msg}");
        std::process::exit(2);
    }
}
