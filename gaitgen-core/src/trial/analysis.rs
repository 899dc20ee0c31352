//! A recorded walk analysed on a model: per frame the joint moments, the centre of mass and its
//! ground projection, the ZMP from the kinematics, the measured COP and Hof's extrapolated
//! centre of mass; stance and the single-support windows; per window the stance foot and the
//! measures of [`crate::measures::recorded`].
//!
//! The windows are the runs of single support ([`super::stance::single_support`]) that lie
//! between two frames of double support (a run touching the trial's first or last frame may be
//! a partial one and is left out), or the time spans the user gives, each on the load that
//! carries the most over it.

use super::dynamics::{AppliedForce, FrameState, Multibody};
use super::foot::{floating_base, SoleSize, StanceFoot};
use super::motion::Trial;
use super::stance::{self, Window};
use crate::measures::recorded::{self, horizontal, WindowFrames, WindowMeasures, WindowSetup};
use crate::oracle::scalar::{cross, dot};
use serde::Serialize;

/// How a trial is analysed.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalysisOptions {
    /// The vertical force (N) over which a foot is in stance.
    pub threshold: f64,
    /// Single-support windows given as `[start, end]` times (s), instead of those found.
    pub windows: Option<Vec<[f64; 2]>>,
    /// The stance sole, instead of the model's ([`StanceFoot::sole`]).
    pub sole: Option<SoleSize>,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            threshold: stance::DEFAULT_THRESHOLD,
            windows: None,
            sole: None,
        }
    }
}

/// A window given by the user that cannot be measured.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowError {
    /// The window, `[start, end]` (s).
    pub window: [f64; 2],
    /// Why.
    pub reason: String,
}

impl std::fmt::Display for WindowError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [a, b] = self.window;
        write!(f, "window {a}-{b} s: {}", self.reason)
    }
}

impl std::error::Error for WindowError {}

/// Per frame (ground frame; m, N, N m).
#[derive(Clone, Debug, Default)]
pub struct Frames {
    /// Time (s).
    pub time: Vec<f64>,
    /// Generalised forces with the measured loads applied, model order.
    pub tau: Vec<Vec<f64>>,
    /// Centre of mass.
    pub com: Vec<[f64; 3]>,
    /// Its velocity.
    pub com_velocity: Vec<[f64; 3]>,
    /// Its ground projection (eq 11).
    pub gcom: Vec<[f64; 3]>,
    /// The ZMP from the kinematics: the model's free motion, its root wrench.
    pub zmp: Vec<[f64; 3]>,
    /// The measured centre of pressure of all the loads, on the ground plane; `None` while they
    /// carry at most the stance threshold.
    pub cop: Vec<Option<[f64; 3]>>,
    /// Hof's extrapolated centre of mass.
    pub xcom: Vec<[f64; 3]>,
    /// Per load, its vertical force.
    pub vertical: Vec<Vec<f64>>,
    /// Per load, whether its foot is in stance.
    pub stance: Vec<Vec<bool>>,
}

/// One single-support window and its measures.
#[derive(Clone, Debug, Serialize)]
pub struct WindowReport {
    /// Its place among the trial's windows, from 0.
    pub index: usize,
    /// First and one-past-last frame.
    pub frames: [usize; 2],
    /// Its first frame's time (s).
    pub start_time: f64,
    /// Its last frame's time (s).
    pub end_time: f64,
    /// The body the stance load pushes on (the stance foot).
    pub stance: String,
    /// The stance load's name.
    pub load: String,
    /// The stance ankle's coordinates.
    pub ankle_joints: Vec<String>,
    /// The sole DGM, K and the margins take.
    pub sole: SoleSize,
    /// Whether the sole is the model's (else given).
    pub sole_from_model: bool,
    /// The reach of eq 17 from the stance ankle (m).
    pub reach: f64,
    /// The measures.
    pub measures: WindowMeasures,
    /// Per frame of the window: the antero-posterior margin of stability (m).
    #[serde(skip)]
    pub mos_ap: Vec<f64>,
    /// Per frame of the window: the medio-lateral margin of stability (m).
    #[serde(skip)]
    pub mos_ml: Vec<f64>,
    /// Per frame of the window: the stance ankle centre's ground projection.
    #[serde(skip)]
    pub ankle: Vec<[f64; 3]>,
    /// Per frame of the window: the stance foot's heading.
    #[serde(skip)]
    pub heading: Vec<[f64; 3]>,
}

/// A trial analysed.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// The coordinates' names.
    pub coordinates: Vec<&'static str>,
    /// The loads' names.
    pub loads: Vec<String>,
    /// The floating base's coordinates (residuals, not actuated).
    pub residuals: Vec<usize>,
    /// Every frame.
    pub frames: Frames,
    /// The single-support windows.
    pub windows: Vec<WindowReport>,
}

/// Where the wrench `(force, moment about the origin)` has no moment about the ground plane's
/// horizontal axes: `(up x moment) / (up . force)`, on the plane through the origin.
fn centre_of_pressure(up: [f64; 3], force: [f64; 3], moment: [f64; 3]) -> [f64; 3] {
    let n = dot(up, force);
    cross(up, moment).map(|x| x / n)
}

/// What one frame gives: moments, COM and its velocity, ZMP, COP.
struct FrameValues {
    state: FrameState,
    cop: Option<[f64; 3]>,
}

/// Frame `k` of `trial` with its loads' wrenches `applied`.
fn frame<M: Multibody + ?Sized>(
    model: &M,
    trial: &Trial,
    k: usize,
    applied: &[Option<AppliedForce>],
    threshold: f64,
) -> FrameValues {
    let e = model.tree().up();
    let (q, qd, qdd) = (&trial.q[k], &trial.qd[k], &trial.qdd[k]);
    let applied: Vec<_> = applied.iter().flatten().copied().collect();
    let state = model.frame_state(q, qd, qdd, &applied);
    let (mut force, mut moment) = ([0.0; 3], [0.0; 3]);
    for w in &applied {
        let m = cross(w.point, w.force);
        for i in 0..3 {
            force[i] += w.force[i];
            moment[i] += m[i] + w.torque[i];
        }
    }
    let cop = (dot(e, force) > threshold).then(|| centre_of_pressure(e, force, moment));
    FrameValues { state, cop }
}

/// Every frame of `trial` on `model`.
pub fn frames<M: Multibody + ?Sized>(model: &M, trial: &Trial, threshold: f64) -> Frames {
    let g = model.gravity();
    let e = model.tree().up();
    let wrenches = trial.wrenches(model);
    let values: Vec<FrameValues> = wrenches
        .iter()
        .enumerate()
        .map(|(k, w)| frame(model, trial, k, w, threshold))
        .collect();
    let vertical = stance::vertical_forces(model, trial, &wrenches);
    let mut f = Frames {
        time: trial.time.clone(),
        stance: stance::stance(&vertical, threshold),
        vertical,
        ..Frames::default()
    };
    for FrameValues { state: s, cop } in values {
        f.gcom.push(horizontal(s.com, e));
        f.xcom.push(recorded::xcom(s.com, s.com_velocity, g));
        f.com.push(s.com);
        f.com_velocity.push(s.com_velocity);
        f.zmp.push(s.zmp);
        f.cop.push(cop);
        f.tau.push(s.tau);
    }
    f
}

/// The windows: given by time, else found (single support between double supports).
fn windows(frames: &Frames, given: Option<&[[f64; 2]]>) -> Result<Vec<Window>, WindowError> {
    let n = frames.time.len();
    let Some(given) = given else {
        return Ok(stance::single_support(&frames.stance)
            .into_iter()
            .filter(|w| w.start > 0 && w.end < n)
            .collect());
    };
    given
        .iter()
        .map(|&[a, b]| {
            let err = |reason: &str| WindowError {
                window: [a, b],
                reason: reason.into(),
            };
            let start = frames.time.partition_point(|&t| t < a - 1e-9);
            let end = frames.time.partition_point(|&t| t <= b + 1e-9);
            if a.partial_cmp(&b) != Some(std::cmp::Ordering::Less) || start >= end {
                return Err(err("holds no frame of the trial"));
            }
            let carried = |l: usize| frames.vertical[l][start..end].iter().sum::<f64>();
            let load = (0..frames.vertical.len())
                .max_by(|&x, &y| carried(x).total_cmp(&carried(y)))
                .ok_or_else(|| err("the trial has no loads: no stance foot"))?;
            Ok(Window { start, end, load })
        })
        .collect()
}

/// The body a load pushes on, by the model's frame of that name.
fn pushed_body<M: Multibody + ?Sized>(model: &M, body: &str) -> Option<usize> {
    let f = model.frame_names().iter().position(|n| *n == body)?;
    Some(model.tree().frames[f].body)
}

/// Analyses `trial` on `model`.
pub fn analyse<M: Multibody + ?Sized>(
    model: &M,
    trial: &Trial,
    options: &AnalysisOptions,
) -> Result<Analysis, WindowError> {
    let frames = frames(model, trial, options.threshold);
    let tree = model.tree();
    let residuals = floating_base(tree);
    let actuated: Vec<usize> = (0..tree.dof()).filter(|j| !residuals.contains(j)).collect();
    let names = model.coordinate_names();
    let e = tree.up();
    let mut reports = Vec::new();
    for (index, w) in windows(&frames, options.windows.as_deref())?
        .into_iter()
        .enumerate()
    {
        let force = &trial.loads[w.load].force;
        let Some(body) = pushed_body(model, &force.body) else {
            continue;
        };
        let foot = StanceFoot::of(model, body);
        let range = w.start..w.end;
        let mut ankle = Vec::new();
        let mut heading = Vec::new();
        for k in range.clone() {
            let poses = crate::oracle::kinematics::poses::<f64>(tree, &trial.q[k]);
            ankle.push(horizontal(poses.pos[foot.ankle_body], e));
            let r = poses.rot[body];
            let h = horizontal([r[0][0], r[1][0], r[2][0]], e);
            let n = dot(h, h).sqrt();
            heading.push(h.map(|x| x / n));
        }
        let middle = (w.start + w.end) / 2;
        let sole = options
            .sole
            .unwrap_or_else(|| foot.sole(model, &trial.q[middle], heading[middle - w.start]));
        let window_frames = WindowFrames {
            time: &frames.time[range.clone()],
            tau: &frames.tau[range.clone()],
            zmp: &frames.zmp[range.clone()],
            cop: &frames.cop[range.clone()],
            gcom: &frames.gcom[range.clone()],
            xcom: &frames.xcom[range.clone()],
            ankle: &ankle,
            heading: &heading,
            up: e,
        };
        let setup = WindowSetup {
            actuated: actuated.clone(),
            ankle: foot.ankle.clone(),
            sole,
            reach: foot.reach,
        };
        let measures = recorded::measure(&window_frames, &setup);
        let (mos_ap, mos_ml) = recorded::margins(&window_frames, &sole);
        reports.push(WindowReport {
            index,
            frames: [w.start, w.end],
            start_time: frames.time[w.start],
            end_time: frames.time[w.end - 1],
            stance: force.body.clone(),
            load: force.name.clone(),
            ankle_joints: foot.ankle.iter().map(|&j| names[j].to_string()).collect(),
            sole,
            sole_from_model: options.sole.is_none(),
            reach: foot.reach,
            measures,
            mos_ap,
            mos_ml,
            ankle,
            heading,
        });
    }
    Ok(Analysis {
        coordinates: names,
        loads: trial.loads.iter().map(|l| l.force.name.clone()).collect(),
        residuals,
        frames,
        windows: reports,
    })
}
