//! Reports of a recorded walk ([`crate::trial::analysis::Analysis`]): the JSON summary (every
//! window's measures and their statistics over the trial), the table of windows (CSV, one row
//! per window) and the frames (CSV, one row per frame).

use crate::measures::ranges::Statistics;
use crate::measures::recorded::COLUMNS;
use crate::trial::analysis::{Analysis, WindowReport};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write;

/// A floating-base coordinate's residual over the trial.
#[derive(Clone, Debug, Serialize)]
pub struct Residual {
    /// The coordinate.
    pub coordinate: String,
    /// RMS over the trial (N or N m).
    pub rms: f64,
    /// Largest magnitude (N or N m).
    pub peak: f64,
}

/// Where a trial came from and how it was read.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Inputs {
    /// The model file.
    pub model: String,
    /// The motion file.
    pub motion: String,
    /// The external loads file, if any.
    pub loads: Option<String>,
    /// The ground reactions file, if any.
    pub grf: Option<String>,
    /// The coordinates' low-pass cutoff (Hz), `None` unfiltered.
    pub cutoff_hz: Option<f64>,
    /// The stance threshold (N).
    pub threshold_n: f64,
}

/// The JSON summary of a recorded walk.
#[derive(Clone, Debug, Serialize)]
pub struct WalkReport {
    /// Its inputs.
    pub inputs: Inputs,
    /// Frames in the trial.
    pub frames: usize,
    /// First and last frame time (s).
    pub time: [f64; 2],
    /// The loads, by name.
    pub loads: Vec<String>,
    /// The floating base's residual forces and moments (what OpenSim reports on the pelvis).
    pub residuals: Vec<Residual>,
    /// Every single-support window.
    pub windows: Vec<WindowReport>,
    /// Per measure, its statistics over the windows.
    pub summary: BTreeMap<String, Statistics>,
}

/// The statistics of every measure over `windows` (those with a value).
pub fn summary<'a>(
    windows: impl IntoIterator<Item = &'a WindowReport> + Clone,
) -> BTreeMap<String, Statistics> {
    COLUMNS
        .iter()
        .filter_map(|(name, get)| {
            let values = windows.clone().into_iter().filter_map(|w| get(&w.measures));
            Statistics::of(values).map(|s| (name.to_string(), s))
        })
        .collect()
}

impl WalkReport {
    /// The report of `analysis`, read from `inputs`.
    pub fn new(analysis: &Analysis, inputs: Inputs) -> WalkReport {
        let f = &analysis.frames;
        let residuals = analysis
            .residuals
            .iter()
            .map(|&j| {
                let v: Vec<f64> = f.tau.iter().map(|t| t[j]).collect();
                let rms = crate::measures::recorded::mean_weights(&f.time)
                    .iter()
                    .zip(&v)
                    .map(|(w, x)| w * x * x)
                    .sum::<f64>()
                    .sqrt();
                Residual {
                    coordinate: analysis.coordinates[j].to_string(),
                    rms,
                    peak: v.iter().fold(0.0, |m, x| m.max(x.abs())),
                }
            })
            .collect();
        WalkReport {
            inputs,
            frames: f.time.len(),
            time: [
                f.time.first().copied().unwrap_or(0.0),
                f.time.last().copied().unwrap_or(0.0),
            ],
            loads: analysis.loads.clone(),
            residuals,
            summary: summary(&analysis.windows),
            windows: analysis.windows.clone(),
        }
    }
}

/// A comma, then a number as the CSVs write it: the shortest decimal that reads back as the same
/// `f64` (zmij: a frames table is some ten thousand of them), nothing when absent or not finite.
fn cell(s: &mut String, v: Option<f64>) {
    s.push(',');
    if let Some(x) = v.filter(|x| x.is_finite()) {
        s.push_str(zmij::Buffer::new().format_finite(x));
    }
}

/// The header of the windows' table: who, when, where, then every measure.
pub fn windows_header() -> String {
    let mut h = String::from("window,stance,load,start_s,end_s,heel_m,toe_m,width_m,reach_m");
    for (name, _) in COLUMNS {
        let _ = write!(h, ",{name}");
    }
    h
}

/// One window's row of the windows' table.
pub fn windows_row(w: &WindowReport) -> String {
    let mut r = format!("{},{},{}", w.index, w.stance, w.load);
    let place = [
        w.start_time,
        w.end_time,
        w.sole.heel,
        w.sole.toe,
        w.sole.width,
        w.reach,
    ];
    for x in place {
        cell(&mut r, Some(x));
    }
    for (_, get) in COLUMNS {
        cell(&mut r, get(&w.measures));
    }
    r
}

/// The windows' table.
pub fn windows_csv(analysis: &Analysis) -> String {
    let mut s = windows_header();
    s.push('\n');
    for w in &analysis.windows {
        s.push_str(&windows_row(w));
        s.push('\n');
    }
    s
}

/// The frames' table: time; every coordinate (rad or m) and its generalised force (`_moment`
/// for an angle, N m; `_force` for a length, N); the centre of mass, its velocity, GCOM, ZMP,
/// COP and XCoM (x, y, z, ground frame); per load its vertical force and stance; the window a
/// frame is in and its margins of stability.
pub fn frames_csv(analysis: &Analysis, q: &[Vec<f64>], rotational: &[bool]) -> String {
    let f = &analysis.frames;
    let mut s = String::from("time");
    for name in &analysis.coordinates {
        let _ = write!(s, ",{name}");
    }
    for (name, rot) in analysis.coordinates.iter().zip(rotational) {
        let _ = write!(s, ",{name}_{}", if *rot { "moment" } else { "force" });
    }
    for point in ["com", "com_v", "gcom", "zmp", "cop", "xcom"] {
        for axis in ["x", "y", "z"] {
            let _ = write!(s, ",{point}_{axis}");
        }
    }
    for load in &analysis.loads {
        let _ = write!(s, ",{load}_vertical,{load}_stance");
    }
    s.push_str(",window,mos_ap,mos_ml\n");
    // Room for the rows: some 20 bytes a number.
    let cells = 2 * analysis.coordinates.len() + 18 + 2 * analysis.loads.len() + 3;
    s.reserve(f.time.len() * (20 * cells + 1));
    let mut window = vec![None; f.time.len()];
    for w in &analysis.windows {
        for (i, k) in (w.frames[0]..w.frames[1]).enumerate() {
            window[k] = Some((w.index, w.mos_ap[i], w.mos_ml[i]));
        }
    }
    for k in 0..f.time.len() {
        let _ = write!(s, "{}", f.time[k]);
        for &x in q[k].iter().chain(&f.tau[k]) {
            cell(&mut s, Some(x));
        }
        let cop = f.cop[k].map_or([None; 3], |c| c.map(Some));
        let points = [f.com[k], f.com_velocity[k], f.gcom[k], f.zmp[k]]
            .into_iter()
            .flat_map(|p| p.map(Some))
            .chain(cop)
            .chain(f.xcom[k].map(Some));
        for x in points {
            cell(&mut s, x);
        }
        for l in 0..analysis.loads.len() {
            cell(&mut s, Some(f.vertical[l][k]));
            s.push_str(if f.stance[l][k] { ",1" } else { ",0" });
        }
        match window[k] {
            Some((i, ap, ml)) => {
                let _ = write!(s, ",{i}");
                cell(&mut s, Some(ap));
                cell(&mut s, Some(ml));
                s.push('\n');
            }
            None => s.push_str(",,,\n"),
        }
    }
    s
}
