//! `gaitgen analyse --manifest trials.csv`: every trial of a study, on every core; resumable
//! (a trial whose results are written is not analysed again) and shardable (`--shard i/n`
//! analyses every n-th trial from the i-th, for a cluster's job array); each model read once
//! however many trials use it.
//!
//! The manifest is a CSV file with a header naming its columns: `subject`, `trial`, `model`,
//! `motion` (required), `loads`, `grf`, and the sole `heel`, `toe`, `width` (m; all three or
//! none). Paths are relative to the manifest's folder; an empty cell is an absent value. The
//! command-line flags (`--cutoff`, `--threshold`, `--foot`, `--no-figures`) apply to every
//! trial, a row's sole over `--foot`.
//!
//! In `--out`: `trials/SUBJECT/TRIAL/` holds each trial's results (as `gaitgen analyse` writes
//! them for one trial); once every trial of the manifest has its results, `windows.csv` (every
//! window of every trial), `summary.json` (each measure's statistics per subject and over all)
//! and `ranges.svg` (their distributions).

use super::analyse::{self, AnalyseArgs, TrialFiles};
use super::{write, CliError};
use crate::measures::ranges::Statistics;
use crate::measures::recorded::COLUMNS;
use crate::runtime::RuntimeModel;
use crate::trial::foot::SoleSize;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One row of a manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The subject.
    pub subject: String,
    /// The trial's name.
    pub trial: String,
    /// The model file.
    pub model: PathBuf,
    /// The motion.
    pub motion: PathBuf,
    /// The ExternalLoads file.
    pub loads: Option<PathBuf>,
    /// The ground reactions.
    pub grf: Option<PathBuf>,
    /// The subject's sole.
    pub sole: Option<SoleSize>,
}

/// Reads a manifest; an error names the file, the line and the column.
pub fn read(path: &Path) -> Result<Vec<Entry>, CliError> {
    let at = |line: u64, m: String| CliError::Usage(format!("{}:{line}: {m}", path.display()));
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| at(1, format!("cannot read it: {e}")))?;
    let header = reader.headers().map_err(|e| at(1, e.to_string()))?.clone();
    let column = |name: &str| header.iter().position(|h| h == name);
    for required in ["subject", "trial", "model", "motion"] {
        if column(required).is_none() {
            return Err(at(1, format!("no `{required}` column")));
        }
    }
    if let Some(other) = header.iter().find(|h| {
        ![
            "subject", "trial", "model", "motion", "loads", "grf", "heel", "toe", "width",
        ]
        .contains(h)
    }) {
        return Err(at(1, format!("unknown column `{other}`")));
    }
    let folder = path.parent().unwrap_or(Path::new("."));
    let mut entries: Vec<Entry> = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| at(e.position().map_or(0, |p| p.line()), e.to_string()))?;
        let line = record.position().map_or(0, |p| p.line());
        let cell = |name: &str| {
            column(name)
                .and_then(|i| record.get(i))
                .filter(|v| !v.is_empty())
        };
        let file = |name: &str| cell(name).map(|v| folder.join(v));
        let required = |name: &str| {
            cell(name)
                .map(str::to_string)
                .ok_or_else(|| at(line, format!("`{name}` is empty")))
        };
        let sole = match (cell("heel"), cell("toe"), cell("width")) {
            (None, None, None) => None,
            (Some(h), Some(t), Some(w)) => {
                Some(analyse::parse_foot(&format!("{h},{t},{w}")).map_err(|m| at(line, m))?)
            }
            _ => {
                return Err(at(
                    line,
                    "give the sole's heel, toe and width, or none".into(),
                ))
            }
        };
        let entry = Entry {
            subject: required("subject")?,
            trial: required("trial")?,
            model: folder.join(required("model")?),
            motion: folder.join(required("motion")?),
            loads: file("loads"),
            grf: file("grf"),
            sole,
        };
        if entries
            .iter()
            .any(|e| e.subject == entry.subject && e.trial == entry.trial)
        {
            return Err(at(
                line,
                format!(
                    "subject `{}` has two trials `{}`",
                    entry.subject, entry.trial
                ),
            ));
        }
        entries.push(entry);
    }
    Ok(entries)
}

/// The folder of a trial's results.
fn folder(out: &Path, e: &Entry) -> PathBuf {
    out.join("trials").join(&e.subject).join(&e.trial)
}

/// Whether a trial's results are all written (its summary is written last).
fn done(out: &Path, e: &Entry) -> bool {
    folder(out, e).join("summary.json").is_file()
}

/// Analyses one trial and writes its results; the summary goes last, by a rename, so that a
/// trial interrupted is analysed again.
fn analyse_entry(
    model: &RuntimeModel,
    e: &Entry,
    args: &AnalyseArgs,
    out: &Path,
) -> Result<(), CliError> {
    let mut options = args.options();
    options.sole = e.sole.or(options.sole);
    let files = TrialFiles {
        motion: e.motion.clone(),
        loads: e.loads.clone(),
        grf: e.grf.clone(),
        options,
        cutoff: args.cutoff(),
        span: args.time,
    };
    let (trial, analysis) = analyse::one(model, &files)?;
    let dir = folder(out, e);
    let partial = dir.join("partial");
    analyse::write_trial(
        model,
        &e.model,
        &files,
        (&trial, &analysis),
        &partial,
        !args.no_figures,
    )?;
    for entry in std::fs::read_dir(&partial).map_err(CliError::io("read", &partial))? {
        let entry = entry.map_err(CliError::io("read", &partial))?;
        let to = dir.join(entry.file_name());
        if to.file_name() != Some("summary.json".as_ref()) {
            std::fs::rename(entry.path(), &to).map_err(CliError::io("write", &to))?;
        }
    }
    let summary = dir.join("summary.json");
    std::fs::rename(partial.join("summary.json"), &summary)
        .map_err(CliError::io("write", &summary))?;
    std::fs::remove_dir(&partial).map_err(CliError::io("write", &partial))
}

/// The statistics of a study.
#[derive(Clone, Debug, Serialize)]
pub struct StudySummary {
    /// Trials in the manifest.
    pub trials: usize,
    /// Windows over all trials.
    pub windows: usize,
    /// Per subject, per measure.
    pub subjects: BTreeMap<String, BTreeMap<String, Statistics>>,
    /// Over every window, per measure.
    pub all: BTreeMap<String, Statistics>,
}

/// Per measure column of a windows table, its values.
type Columns = BTreeMap<String, Vec<f64>>;

/// Reads a trial's windows table back: its header and rows.
fn windows_of(out: &Path, e: &Entry) -> Result<(Vec<String>, Vec<Vec<String>>), CliError> {
    let path = folder(out, e).join("windows.csv");
    let bad = |m: String| CliError::Usage(format!("{}: {m}", path.display()));
    let mut reader = csv::Reader::from_path(&path).map_err(|e| bad(e.to_string()))?;
    let header = reader
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let rows = reader
        .records()
        .map(|r| {
            r.map(|r| r.iter().map(str::to_string).collect())
                .map_err(|e| bad(e.to_string()))
        })
        .collect::<Result<_, _>>()?;
    Ok((header, rows))
}

/// Joins every trial's windows into one table and the statistics per subject and over all.
fn combine(entries: &[Entry], out: &Path, figures: bool) -> Result<StudySummary, CliError> {
    let mut table = format!("subject,trial,{}\n", crate::report::walk::windows_header());
    let mut per_subject: BTreeMap<String, Columns> = BTreeMap::new();
    let mut all = Columns::new();
    let mut windows = 0;
    for e in entries {
        let (header, rows) = windows_of(out, e)?;
        for row in rows {
            windows += 1;
            table.push_str(&format!("{},{},{}\n", e.subject, e.trial, row.join(",")));
            for (name, _) in COLUMNS {
                let Some(i) = header.iter().position(|h| h == name) else {
                    continue;
                };
                let Ok(v) = row[i].parse::<f64>() else {
                    continue;
                };
                let subject = per_subject.entry(e.subject.clone()).or_default();
                subject.entry(name.to_string()).or_default().push(v);
                all.entry(name.to_string()).or_default().push(v);
            }
        }
    }
    let stats = |c: &Columns| -> BTreeMap<String, Statistics> {
        c.iter()
            .filter_map(|(k, v)| Statistics::of(v.iter().copied()).map(|s| (k.clone(), s)))
            .collect()
    };
    let summary = StudySummary {
        trials: entries.len(),
        windows,
        subjects: per_subject
            .iter()
            .map(|(s, c)| (s.clone(), stats(c)))
            .collect(),
        all: stats(&all),
    };
    write(&out.join("windows.csv"), &table)?;
    write(
        &out.join("summary.json"),
        &(serde_json::to_string_pretty(&summary)? + "\n"),
    )?;
    if figures {
        write(
            &out.join("ranges.svg"),
            &crate::report::walk_figures::ranges_figure(&summary.subjects, &summary.all),
        )?;
    }
    Ok(summary)
}

/// `gaitgen analyse --manifest FILE`.
pub fn run(manifest: &Path, args: &AnalyseArgs) -> Result<(), CliError> {
    let entries = read(manifest)?;
    let out = &args.out;
    let mine: Vec<&Entry> = entries
        .iter()
        .enumerate()
        .filter(|(i, e)| args.shard.owns(*i) && !done(out, e))
        .map(|(_, e)| e)
        .collect();
    // Each model once, however many trials use it.
    let mut models: BTreeMap<&Path, RuntimeModel> = BTreeMap::new();
    for e in &mine {
        if !models.contains_key(e.model.as_path()) {
            models.insert(&e.model, analyse::model(&e.model)?);
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.map_or(0, usize::from))
        .build()
        .map_err(|e| CliError::Usage(format!("--threads: {e}")))?;
    let failed: Vec<String> = pool.install(|| {
        mine.par_iter()
            .filter_map(|e| {
                analyse_entry(&models[e.model.as_path()], e, args, out)
                    .err()
                    .map(|err| format!("{}/{}: {err}", e.subject, e.trial))
            })
            .collect()
    });
    let skipped = entries.len() - mine.len();
    println!(
        "{} trials analysed, {} already done or in other shards, {} failed",
        mine.len() - failed.len(),
        skipped,
        failed.len()
    );
    for f in &failed {
        eprintln!("  {f}");
    }
    if !failed.is_empty() {
        return Err(CliError::Usage(format!(
            "{} of the manifest's trials failed (listed above)",
            failed.len()
        )));
    }
    if entries.iter().all(|e| done(out, e)) {
        let s = combine(&entries, out, !args.no_figures)?;
        println!(
            "{} windows of {} trials: {}",
            s.windows,
            s.trials,
            out.join("summary.json").display()
        );
        for name in ["pgm", "dgm_zmp", "mos_ap_min", "mos_ml_min", "zmp_cop_rms"] {
            if let Some(st) = s.all.get(name) {
                println!(
                    "  {name:<12} mean {:>9.4}  sd {:>8.4}  p5 {:>9.4}  p95 {:>9.4}",
                    st.mean, st.sd, st.p5, st.p95
                );
            }
        }
    } else {
        println!("the other shards' trials are not all done: run again without --shard to combine");
    }
    Ok(())
}
