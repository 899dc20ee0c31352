//! The SVG figures of a gait (the paper's Figs 7-16), drawn with [`super::plot`].

use super::plot::{figure, Band, Dash, Panel, Series, COLORS};
use super::sample;
use crate::measures::Foot;
use crate::model::GaitModel;
use crate::trajectory::Trajectory;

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
                    series("ZMP", &s.t, s.zmp.iter().map(|z| z[0]), 0, Dash::Solid),
                    series("GCOM", &s.t, s.gcom.iter().map(|g| g[0]), 1, Dash::Dashed),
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
