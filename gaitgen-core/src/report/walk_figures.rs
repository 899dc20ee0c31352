//! The SVG figures of a recorded walk: the joint moments over time with each foot's stance
//! shaded, the ZMP, COP and GCOM over the footprints seen from above, and the measures per
//! single-support window.

use super::plot::{figure, Dash, Panel, Segment, Series, Span, COLORS};
use crate::measures::ranges::Statistics;
use crate::trial::analysis::Analysis;

/// Per load, its stance phases as spans of time, coloured by load.
fn stance_spans(analysis: &Analysis) -> Vec<Span> {
    let f = &analysis.frames;
    let mut spans = Vec::new();
    for (l, name) in analysis.loads.iter().enumerate() {
        let mut k = 0;
        while k < f.time.len() {
            if !f.stance[l][k] {
                k += 1;
                continue;
            }
            let start = k;
            while k < f.time.len() && f.stance[l][k] {
                k += 1;
            }
            spans.push(Span {
                label: format!("stance: {name}"),
                lo: f.time[start],
                hi: f.time[k - 1],
                color: COLORS[(l + 1) % COLORS.len()],
            });
        }
    }
    spans
}

/// Every coordinate's generalised force over time (a panel each, the floating base's residuals
/// last), each foot's stance shaded.
pub fn moments_figure(analysis: &Analysis, rotational: &[bool], title: &str) -> String {
    let f = &analysis.frames;
    let spans = stance_spans(analysis);
    let order = (0..analysis.coordinates.len())
        .filter(|j| !analysis.residuals.contains(j))
        .chain(analysis.residuals.iter().copied());
    let panels: Vec<Panel> = order
        .map(|j| {
            let residual = analysis.residuals.contains(&j);
            let unit = if rotational[j] { "N m" } else { "N" };
            Panel {
                title: format!(
                    "{}{}",
                    analysis.coordinates[j],
                    if residual { " (residual)" } else { "" }
                ),
                xlabel: "t (s)".into(),
                ylabel: unit.into(),
                series: vec![Series {
                    label: String::new(),
                    points: f.time.iter().zip(&f.tau).map(|(&t, v)| (t, v[j])).collect(),
                    color: COLORS[0],
                    width: 1.8,
                    dash: Dash::Solid,
                }],
                spans: spans.clone(),
                ..Default::default()
            }
        })
        .collect();
    figure(title, &panels, 3, 420.0, 250.0)
}

/// A point's ground-plane coordinates along the axes `(forward, lateral)`, NaN when absent.
fn plane(p: Option<[f64; 3]>, (fwd, lat): (usize, usize)) -> (f64, f64) {
    p.map_or((f64::NAN, f64::NAN), |p| (p[fwd], p[lat]))
}

/// Seen from above: each window's sole (at its middle frame) and the ZMP, COP and GCOM over the
/// whole trial, on the ground axes `axes` (forward, lateral).
pub fn footprints_figure(analysis: &Analysis, axes: (usize, usize), title: &str) -> String {
    let f = &analysis.frames;
    let mut segments: Vec<Segment> = Vec::new();
    for w in &analysis.windows {
        let i = w.ankle.len() / 2;
        let (o, h) = (w.ankle[i], w.heading[i]);
        let lateral = |s: f64| -> [f64; 3] {
            // The heading turned a quarter in the ground plane, scaled: the sole's side.
            let (a, b) = axes;
            let mut v = [0.0; 3];
            v[a] = -h[b] * s;
            v[b] = h[a] * s;
            v
        };
        let corner = |along: f64, side: f64| {
            let l = lateral(side);
            plane(
                Some(std::array::from_fn(|k| o[k] + along * h[k] + l[k])),
                axes,
            )
        };
        let (a, b, c) = (w.sole.heel, w.sole.toe, 0.5 * w.sole.width);
        let corners = [
            corner(-a, -c),
            corner(b, -c),
            corner(b, c),
            corner(-a, c),
            corner(-a, -c),
        ];
        for e in corners.windows(2) {
            segments.push((e[0], e[1], "#555", 1.0));
        }
    }
    let path = |label: &str, points: Vec<(f64, f64)>, i: usize, dash: Dash| Series {
        label: label.into(),
        points,
        color: COLORS[i],
        width: 1.8,
        dash,
    };
    let series = vec![
        path(
            "ZMP (kinematics)",
            f.zmp.iter().map(|&p| plane(Some(p), axes)).collect(),
            1,
            Dash::Solid,
        ),
        path(
            "COP (measured)",
            f.cop.iter().map(|&p| plane(p, axes)).collect(),
            2,
            Dash::Solid,
        ),
        path(
            "GCOM",
            f.gcom.iter().map(|&p| plane(Some(p), axes)).collect(),
            0,
            Dash::Dashed,
        ),
    ];
    let names = ["x", "y", "z"];
    let panel = Panel {
        title: "Seen from above: the stance soles, ZMP, COP and GCOM".into(),
        xlabel: format!("{} (m)", names[axes.0]),
        ylabel: format!("{} (m)", names[axes.1]),
        series,
        segments,
        equal_aspect: true,
        ..Default::default()
    };
    figure(title, &[panel], 1, 1100.0, 460.0)
}

/// The measures per single-support window, each drawn over its window's time span.
pub fn measures_figure(analysis: &Analysis, title: &str) -> String {
    type Get = fn(&crate::measures::recorded::WindowMeasures) -> Option<f64>;
    let steps = |get: Get, scale: f64| -> Vec<(f64, f64)> {
        let mut points = Vec::new();
        for w in &analysis.windows {
            let v = get(&w.measures).map_or(f64::NAN, |v| v * scale);
            points.extend([(w.start_time, v), (w.end_time, v), (f64::NAN, f64::NAN)]);
        }
        points
    };
    let panel = |name: &str, unit: &str, curves: Vec<(&str, Get, f64)>| Panel {
        title: name.into(),
        xlabel: "t (s)".into(),
        ylabel: unit.into(),
        series: curves
            .into_iter()
            .enumerate()
            .map(|(i, (label, get, scale))| Series {
                label: label.into(),
                points: steps(get, scale),
                color: COLORS[i % COLORS.len()],
                width: 3.0,
                dash: if i == 0 { Dash::Solid } else { Dash::Dashed },
            })
            .collect(),
        spans: stance_spans(analysis),
        ..Default::default()
    };
    let panels = vec![
        panel("PGM (eq 30)", "", vec![("PGM", |m| Some(m.pgm), 1.0)]),
        panel(
            "DGM (eq 15)",
            "",
            vec![
                ("with the ZMP", |m| Some(m.dgm_zmp), 1.0),
                ("with the COP", |m| m.dgm_cop, 1.0),
            ],
        ),
        panel(
            "RMS distance from the GCOM (eq 12)",
            "cm",
            vec![
                ("ZMP", |m| Some(m.dbar_zmp), 100.0),
                ("COP", |m| m.dbar_cop, 100.0),
            ],
        ),
        panel(
            "Smallest margin of stability (Hof)",
            "cm",
            vec![
                ("antero-posterior", |m| Some(m.mos_ap_min), 100.0),
                ("medio-lateral", |m| Some(m.mos_ml_min), 100.0),
            ],
        ),
        panel(
            "ZMP-COP distance",
            "cm",
            vec![
                ("RMS", |m| m.zmp_cop_rms, 100.0),
                ("largest", |m| m.zmp_cop_max, 100.0),
            ],
        ),
        panel("K (eq 17)", "", vec![("K", |m| Some(m.k), 1.0)]),
    ];
    figure(title, &panels, 2, 520.0, 280.0)
}

/// The distributions of the measures of a study: per measure a panel, per subject (in order)
/// a box from the 25th to the 75th percentile with its median, whiskers from the 5th to the
/// 95th; the last box, apart, is every window's.
pub fn ranges_figure(
    subjects: &std::collections::BTreeMap<String, std::collections::BTreeMap<String, Statistics>>,
    all: &std::collections::BTreeMap<String, Statistics>,
) -> String {
    let names: Vec<&String> = subjects.keys().collect();
    let measures = [
        ("pgm", "PGM (eq 30)", 1.0, ""),
        ("dgm_zmp", "DGM with the ZMP (eq 15)", 1.0, ""),
        ("dgm_cop", "DGM with the COP", 1.0, ""),
        ("mos_ap_min", "Smallest AP margin of stability", 100.0, "cm"),
        ("mos_ml_min", "Smallest ML margin of stability", 100.0, "cm"),
        ("zmp_cop_rms", "RMS ZMP-COP distance", 100.0, "cm"),
    ];
    let panels: Vec<Panel> = measures
        .iter()
        .map(|&(key, title, scale, unit)| {
            let mut segments: Vec<Segment> = Vec::new();
            let boxes = names
                .iter()
                .map(|s| subjects[*s].get(key))
                .chain(std::iter::once(all.get(key)));
            let count = names.len() + 1;
            for (i, st) in boxes.enumerate() {
                let Some(st) = st else { continue };
                let x = if i + 1 == count {
                    i as f64 + 0.5
                } else {
                    i as f64
                };
                let color = if i + 1 == count { COLORS[1] } else { COLORS[0] };
                let y = |v: f64| v * scale;
                let (l, r) = (x - 0.3, x + 0.3);
                let (lo, hi) = (y(st.p25), y(st.p75));
                segments.extend([
                    ((x, y(st.p5)), (x, lo), color, 0.8),
                    ((x, hi), (x, y(st.p95)), color, 0.8),
                    ((l, lo), (r, lo), color, 1.0),
                    ((l, hi), (r, hi), color, 1.0),
                    ((l, lo), (l, hi), color, 1.0),
                    ((r, lo), (r, hi), color, 1.0),
                    ((l, y(st.median)), (r, y(st.median)), color, 1.0),
                ]);
            }
            Panel {
                title: title.into(),
                xlabel: "subject (manifest order; the last box: every window)".into(),
                ylabel: unit.into(),
                segments,
                ..Default::default()
            }
        })
        .collect();
    let title = format!(
        "Normal ranges over {} subjects: 5th, 25th, 50th, 75th and 95th percentiles",
        names.len()
    );
    figure(&title, &panels, 2, 560.0, 300.0)
}
