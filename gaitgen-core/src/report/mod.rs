//! Reports of an optimised gait: JSON summary, CSV trajectories and SVG figures (the paper's
//! Figs 7-16), for any [`GaitModel`] in the sagittal plane of its root frame.

use crate::measures::{Foot, GaitMeasures};
use crate::model::GaitModel;
pub mod heatmap;
pub mod plot;

use crate::sqp::GaitSolution;
use crate::trajectory::Trajectory;
use plot::{figure, Band, Dash, Panel, Series, COLORS};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The JSON summary of one gait (the `optimize` subcommand's output).
#[derive(Clone, Debug, Serialize)]
pub struct GaitReport {
    /// Cost J (eq 20).
    pub cost: f64,
    /// Passive Gait Measure (eq 30).
    pub pgm: f64,
    /// RMS ZMP-GCOM distance (eq 12), m.
    pub dbar: f64,
    /// DGM per foot (eq 15).
    pub dgm: BTreeMap<String, f64>,
    /// Bound K per foot (eq 17).
    pub k: BTreeMap<String, f64>,
    /// Largest |ZMP_x| (m).
    pub max_abs_zmp_x: f64,
    /// Whether the ZMP stays in each foot's support region.
    pub zmp_in_support: BTreeMap<String, bool>,
    /// Whether the GCOM stays in each foot's support region (static walking).
    pub gcom_in_support: BTreeMap<String, bool>,
    /// RMS torque of each joint (N m).
    pub rms_torques: Vec<f64>,
    /// Joint names, the order of `coefficients`.
    pub joints: Vec<String>,
    /// Per joint, polynomial coefficients in ascending powers of t (s), t in [-T, T].
    pub coefficients: Vec<Vec<f64>>,
    /// T (s).
    pub half_period: f64,
    /// SQP iterations of the returned start.
    pub iterations: usize,
    /// QP solves over all starts.
    pub qp_solves: usize,
    /// Wall time of the optimisation, all starts (ms).
    pub solve_ms: f64,
    /// Whether the KKT and feasibility tolerances were met.
    pub converged: bool,
    /// Relative KKT residual.
    pub kkt_residual: f64,
    /// Largest constraint violation.
    pub max_violation: f64,
    /// The RMS convention of pgm, dbar, dgm.
    pub rms_convention: String,
}

impl GaitReport {
    /// Assembles the summary.
    pub fn new<const N: usize>(
        joint_names: &[&str; N],
        solution: &GaitSolution<N>,
        measures: &GaitMeasures,
        solve_ms: f64,
        rms_convention: &str,
    ) -> GaitReport {
        let per_foot = |f: &dyn Fn(&crate::measures::FootMeasures) -> f64| {
            measures
                .feet
                .iter()
                .map(|m| (m.foot.name.to_string(), f(m)))
                .collect::<BTreeMap<_, _>>()
        };
        GaitReport {
            cost: measures.cost,
            pgm: measures.pgm,
            dbar: measures.dbar,
            dgm: per_foot(&|m| m.dgm),
            k: per_foot(&|m| m.k),
            max_abs_zmp_x: measures.max_abs_zmp_x,
            zmp_in_support: measures
                .feet
                .iter()
                .map(|m| (m.foot.name.to_string(), m.zmp_in_support))
                .collect(),
            gcom_in_support: measures
                .feet
                .iter()
                .map(|m| (m.foot.name.to_string(), m.gcom_in_support))
                .collect(),
            rms_torques: measures.rms_torques.clone(),
            joints: joint_names.iter().map(|s| s.to_string()).collect(),
            coefficients: solution.trajectory.coefficients.to_vec(),
            half_period: solution.trajectory.half_period,
            iterations: solution.iterations,
            qp_solves: solution.qp_solves,
            solve_ms,
            converged: solution.converged,
            kkt_residual: solution.kkt_residual,
            max_violation: solution.max_violation,
            rms_convention: rms_convention.to_string(),
        }
    }
}

/// Samples of a gait for tables and figures.
#[derive(Clone, Debug)]
pub struct Samples<const N: usize> {
    /// Times (s).
    pub t: Vec<f64>,
    /// Joint positions, velocities, accelerations.
    pub q: Vec<[f64; N]>,
    /// Joint velocities.
    pub qd: Vec<[f64; N]>,
    /// Joint accelerations.
    pub qdd: Vec<[f64; N]>,
    /// Joint torques.
    pub tau: Vec<[f64; N]>,
    /// ZMP and GCOM, forward coordinate (m).
    pub zmp_x: Vec<f64>,
    /// GCOM forward coordinate.
    pub gcom_x: Vec<f64>,
}

/// Samples `n` equally spaced instants of `[-T, T]`.
pub fn sample<M: GaitModel<N>, const N: usize>(
    model: &M,
    traj: &Trajectory<N>,
    n: usize,
) -> Samples<N> {
    let t = traj.grid(n);
    let mut s = Samples {
        t: t.clone(),
        q: Vec::new(),
        qd: Vec::new(),
        qdd: Vec::new(),
        tau: Vec::new(),
        zmp_x: Vec::new(),
        gcom_x: Vec::new(),
    };
    for &ti in &t {
        let (q, qd, qdd) = traj.state(ti);
        s.tau.push(model.rnea(&q, &qd, &qdd));
        s.zmp_x.push(model.zmp(&q, &qd, &qdd)[0]);
        s.gcom_x.push(model.gcom(&q)[0]);
        s.q.push(q);
        s.qd.push(qd);
        s.qdd.push(qdd);
    }
    s
}

/// Position, velocity and acceleration of a frame along `axis`, by central differences in time
/// of the exact position (for plotting).
fn frame_motion<M: GaitModel<N>, const N: usize>(
    model: &M,
    traj: &Trajectory<N>,
    frame: usize,
    axis: usize,
    t: f64,
) -> [f64; 3] {
    let h = 1e-4 * traj.half_period;
    let p = |t: f64| model.frame_position(frame, &traj.state(t).0)[axis];
    let (a, b, c) = (p(t - h), p(t), p(t + h));
    [b, (c - a) / (2.0 * h), (c - 2.0 * b + a) / (h * h)]
}

/// The trajectories as CSV: time, joints, torques, ZMP/GCOM and the given frames.
pub fn csv<M: GaitModel<N>, const N: usize>(
    model: &M,
    traj: &Trajectory<N>,
    frames: &[(usize, &str)],
    up: usize,
    n: usize,
) -> String {
    let s = sample(model, traj, n);
    let mut out = String::from("t");
    for kind in ["q", "qd", "qdd", "tau"] {
        for j in M::JOINT_NAMES {
            let _ = write!(out, ",{kind}_{j}");
        }
    }
    out.push_str(",zmp_x,gcom_x");
    for (_, name) in frames {
        let _ = write!(out, ",{name}_x,{name}_up");
    }
    out.push('\n');
    for k in 0..s.t.len() {
        let _ = write!(out, "{:.6}", s.t[k]);
        for v in [&s.q[k], &s.qd[k], &s.qdd[k], &s.tau[k]] {
            for x in v {
                let _ = write!(out, ",{x:.9}");
            }
        }
        let _ = write!(out, ",{:.9},{:.9}", s.zmp_x[k], s.gcom_x[k]);
        for (f, _) in frames {
            let p = model.frame_position(*f, &s.q[k]);
            let _ = write!(out, ",{:.9},{:.9}", p[0], p[up]);
        }
        out.push('\n');
    }
    out
}

fn series(label: &str, t: &[f64], y: impl Iterator<Item = f64>, i: usize, dash: Dash) -> Series {
    Series {
        label: label.to_string(),
        points: t.iter().copied().zip(y).collect(),
        color: COLORS[i % COLORS.len()],
        width: if i == 0 { 2.6 } else { 1.6 },
        dash,
    }
}

const DASHES: [Dash; 4] = [Dash::Solid, Dash::Solid, Dash::Dotted, Dash::Dashed];

/// Joint angles and velocities (Figs 8, 12).
pub fn joints_figure<M: GaitModel<N>, const N: usize>(
    model: &M,
    traj: &Trajectory<N>,
    title: &str,
) -> String {
    let s = sample(model, traj, 201);
    let deg = 180.0 / std::f64::consts::PI;
    let mut angles = Panel {
        title: "Joint angles".into(),
        xlabel: "t (s)".into(),
        ylabel: "angle (deg)".into(),
        ..Default::default()
    };
    let mut rates = Panel {
        title: "Joint velocities".into(),
        xlabel: "t (s)".into(),
        ylabel: "velocity (deg/s)".into(),
        ..Default::default()
    };
    for (j, name) in M::JOINT_NAMES.iter().enumerate() {
        angles.series.push(series(
            name,
            &s.t,
            s.q.iter().map(|q| q[j] * deg),
            j,
            DASHES[j % 4],
        ));
        rates.series.push(series(
            name,
            &s.t,
            s.qd.iter().map(|q| q[j] * deg),
            j,
            DASHES[j % 4],
        ));
    }
    figure(title, &[angles, rates], 2, 520.0, 360.0)
}

/// Actuator torques of several gaits, a panel each (the paper's Fig 15).
pub fn torques_figure<M: GaitModel<N>, const N: usize>(
    model: &M,
    gaits: &[(&str, &Trajectory<N>)],
    title: &str,
) -> String {
    let panels: Vec<Panel> = gaits
        .iter()
        .map(|(name, traj)| {
            let s = sample(model, traj, 201);
            let mut p = Panel {
                title: format!("Actuator torques, {name}"),
                xlabel: "t (s)".into(),
                ylabel: "torque (N m)".into(),
                ..Default::default()
            };
            for (j, jn) in M::JOINT_NAMES.iter().enumerate() {
                p.series.push(series(
                    jn,
                    &s.t,
                    s.tau.iter().map(|v| v[j]),
                    j,
                    DASHES[j % 4],
                ));
            }
            p
        })
        .collect();
    figure(title, &panels, panels.len(), 520.0, 360.0)
}

/// ZMP against GCOM with the feet's support regions shaded (Fig 16).
pub fn zmp_figure<M: GaitModel<N>, const N: usize>(
    model: &M,
    gaits: &[(&str, &Trajectory<N>)],
    feet: &[Foot],
) -> String {
    let band_colors = ["#e74c3c", "#2980b9", "#27ae60"];
    let panels: Vec<Panel> = gaits
        .iter()
        .map(|(name, traj)| {
            let s = sample(model, traj, 201);
            Panel {
                title: format!("ZMP vs GCOM, {name}"),
                xlabel: "t (s)".into(),
                ylabel: "x (m)".into(),
                series: vec![
                    series("ZMP", &s.t, s.zmp_x.iter().copied(), 0, Dash::Solid),
                    series("GCOM", &s.t, s.gcom_x.iter().copied(), 1, Dash::Dashed),
                ],
                bands: feet
                    .iter()
                    .enumerate()
                    .map(|(i, f)| Band {
                        label: format!("{} foot [-{}, {}]", f.name, f.a, f.b),
                        lo: -f.a,
                        hi: f.b,
                        color: band_colors[i % 3],
                    })
                    .collect(),
                ..Default::default()
            }
        })
        .collect();
    figure(
        "ZMP and GCOM with the foot support regions (Fig. 16)",
        &panels,
        panels.len(),
        520.0,
        380.0,
    )
}

/// Displacement, velocity (and acceleration) of a frame, forward and vertical (Figs 9, 10,
/// 13, 14).
pub fn frame_figure<M: GaitModel<N>, const N: usize>(
    model: &M,
    traj: &Trajectory<N>,
    frame: usize,
    up: usize,
    title: &str,
    with_acceleration: bool,
) -> String {
    let t = traj.grid(201);
    let panels: Vec<Panel> = [(0usize, "forward x"), (up, "vertical")]
        .iter()
        .map(|&(axis, dir)| {
            let m: Vec<[f64; 3]> = t
                .iter()
                .map(|&ti| frame_motion(model, traj, frame, axis, ti))
                .collect();
            let mut p = Panel {
                title: dir.to_string(),
                xlabel: "t (s)".into(),
                ylabel: "m, m/s, m/s^2".into(),
                ..Default::default()
            };
            p.series.push(series(
                "displacement (m)",
                &t,
                m.iter().map(|v| v[0]),
                0,
                Dash::Solid,
            ));
            p.series.push(series(
                "velocity (m/s)",
                &t,
                m.iter().map(|v| v[1]),
                1,
                Dash::Solid,
            ));
            if with_acceleration {
                p.series.push(series(
                    "acceleration (m/s^2)",
                    &t,
                    m.iter().map(|v| v[2]),
                    2,
                    Dash::Dashed,
                ));
            }
            p
        })
        .collect();
    figure(title, &panels, 2, 520.0, 360.0)
}

/// A stick-figure strip of the step (Figs 7, 11): every body drawn at `n` instants in the
/// sagittal plane, later instants darker.
pub fn stick_figure<M: GaitModel<N>, const N: usize>(
    model: &M,
    traj: &Trajectory<N>,
    up: usize,
    n: usize,
    title: &str,
) -> String {
    stick_figure_in(model, traj, (0, up), "x (m)", n, title)
}

/// A stick-figure strip in the plane of root axes `(across, up)`: the sagittal view with
/// `across = 0` (x), the frontal view with the lateral axis.
pub fn stick_figure_in<M: GaitModel<N>, const N: usize>(
    model: &M,
    traj: &Trajectory<N>,
    (across, up): (usize, usize),
    xlabel: &str,
    n: usize,
    title: &str,
) -> String {
    let tree = &M::TREE;
    let t = traj.grid(n);
    let mut p = Panel {
        title: format!("{n} instants from -T (light) to T (dark)"),
        xlabel: xlabel.into(),
        ylabel: "height (m)".into(),
        equal_aspect: true,
        ..Default::default()
    };
    // A frame on each body, to place the body's origin from (a re-rooted tree's bodies need
    // not have a frame at their origin).
    let frame_on: Vec<Option<usize>> = (0..tree.bodies.len())
        .map(|b| tree.frames.iter().position(|f| f.body == b))
        .collect();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (k, &ti) in t.iter().enumerate() {
        let q = traj.state(ti).0;
        let opacity = 0.25 + 0.75 * k as f64 / (n.max(2) - 1) as f64;
        let plane = |p: [f64; 3]| (p[across], p[up]);
        // Body origin = frame position - R_body * offset, with R_body = R_frame * offset_rot^T.
        let origin = |b: usize| -> Option<[f64; 3]> {
            let f = frame_on[b]?;
            let off = &tree.frames[f].offset;
            let (p, r) = (model.frame_position(f, &q), model.frame_rotation(f, &q));
            let local: [f64; 3] =
                std::array::from_fn(|a| (0..3).map(|c| off.rot[c][a] * off.pos[c]).sum());
            Some(std::array::from_fn(|i| {
                p[i] - (0..3).map(|a| r[i][a] * local[a]).sum::<f64>()
            }))
        };
        let origins: Vec<Option<[f64; 3]>> = (0..tree.bodies.len()).map(origin).collect();
        for (f, frame) in tree.frames.iter().enumerate() {
            let at = model.frame_position(f, &q);
            lo = lo.min(at[across]);
            hi = hi.max(at[across]);
            // Links fixed to a body away from its origin (a sole, a hand).
            if let Some(o) = origins[frame.body].filter(|_| frame.offset.pos != [0.0; 3]) {
                p.segments.push((plane(o), plane(at), COLORS[0], opacity));
            }
        }
        for (b, body) in tree.bodies.iter().enumerate().skip(1) {
            if let (Some(parent), Some(o)) = (body.parent, origins[b]) {
                if let Some(po) = origins[parent] {
                    p.segments.push((plane(po), plane(o), COLORS[0], opacity));
                }
            }
        }
    }
    let margin = 0.1 * (hi - lo).max(0.5);
    p.series.push(Series {
        label: "ground".into(),
        points: vec![(lo - margin, 0.0), (hi + margin, 0.0)],
        color: "#555",
        width: 1.0,
        dash: Dash::Solid,
    });
    figure(title, &[p], 1, 760.0, 520.0)
}

/// The ZMP and GCOM paths seen from above, over the stance sole's rectangle
/// `x in [-heel, toe]`, `y in [-right, left]` (root axes `(fwd, lat)`).
pub fn footprint_figure<M: GaitModel<N>, const N: usize>(
    model: &M,
    traj: &Trajectory<N>,
    sole: &crate::measures::ground::Sole,
    (fwd, lat): (usize, usize),
    title: &str,
) -> String {
    let t = traj.grid(201);
    let mut zmp = Vec::new();
    let mut gcom = Vec::new();
    for &ti in &t {
        let (q, qd, qdd) = traj.state(ti);
        let z = model.zmp(&q, &qd, &qdd);
        let g = model.gcom(&q);
        zmp.push((z[fwd], z[lat]));
        gcom.push((g[fwd], g[lat]));
    }
    let mut p = Panel {
        title: format!("Seen from above: the {} sole, ZMP and GCOM", sole.name),
        xlabel: "x (m)".into(),
        ylabel: "y (m)".into(),
        equal_aspect: true,
        ..Default::default()
    };
    let finite = |v: f64, fallback: f64| if v.is_finite() { v } else { fallback };
    let (a, b) = (sole.heel, sole.toe);
    let (c, d) = (finite(sole.right, 0.05), finite(sole.left, 0.05));
    let corners = [(-a, -c), (b, -c), (b, d), (-a, d), (-a, -c)];
    for w in corners.windows(2) {
        p.segments.push((w[0], w[1], "#555", 1.0));
    }
    p.series.push(Series {
        label: "ZMP".into(),
        points: zmp,
        color: COLORS[1],
        width: 2.0,
        dash: Dash::Solid,
    });
    p.series.push(Series {
        label: "GCOM".into(),
        points: gcom,
        color: COLORS[0],
        width: 2.0,
        dash: Dash::Dashed,
    });
    figure(title, &[p], 1, 640.0, 520.0)
}
