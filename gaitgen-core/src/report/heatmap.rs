//! Heat maps of an atlas over its first two axes (speed and step length): a measure per cell,
//! the DGM = 1 contour (the border between static and dynamic walking), the infeasible region
//! hatched and labelled, unconverged cells crossed, and marked gaits (Table IV's). Drawn with
//! plotters' SVG backend; the legend and the colour bar sit beside the map, never on it.

use super::ReportError;
use crate::atlas::{Status, Table};
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::Path;

/// Width and height of a heat map (px).
const SIZE: (u32, u32) = (820, 560);
/// Width of the side panel: colour bar and legend.
const SIDE: u32 = 230;

/// One heat map's data: cell centres and values on a regular grid.
struct Field {
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// `value[i][j]` at `(xs[i], ys[j])`; `None` where the cell is infeasible or absent.
    value: Vec<Vec<Option<f64>>>,
    status: Vec<Vec<Option<Status>>>,
}

fn field(table: &Table, column: usize, slice: &[f64]) -> Field {
    let grid = table.manifest.grid().expect("a manifest's ranges parse");
    let xs = grid.axes[0].range.values.clone();
    let ys = grid.axes[1].range.values.clone();
    let mut value = vec![vec![None; ys.len()]; xs.len()];
    let mut status = vec![vec![None; ys.len()]; xs.len()];
    for row in &table.rows {
        if row.values[2..] != *slice {
            continue;
        }
        let i = xs.iter().position(|&x| x == row.values[0]);
        let j = ys.iter().position(|&y| y == row.values[1]);
        if let (Some(i), Some(j)) = (i, j) {
            value[i][j] = row.measures[column];
            status[i][j] = Some(row.status);
        }
    }
    Field {
        xs,
        ys,
        value,
        status,
    }
}

/// The segments of the level set `value = level`, by marching squares on the cell centres
/// (squares with a missing corner skipped).
fn contour(f: &Field, level: f64) -> Vec<[(f64, f64); 2]> {
    let mut out = Vec::new();
    for i in 0..f.xs.len().saturating_sub(1) {
        for j in 0..f.ys.len().saturating_sub(1) {
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let v: Vec<Option<f64>> = corners.iter().map(|&(a, b)| f.value[a][b]).collect();
            if v.iter().any(Option::is_none) {
                continue;
            }
            let v: Vec<f64> = v.into_iter().flatten().collect();
            let p: Vec<(f64, f64)> = corners.iter().map(|&(a, b)| (f.xs[a], f.ys[b])).collect();
            // The crossing on each edge whose ends straddle the level.
            let mut cuts = Vec::new();
            for e in 0..4 {
                let (a, b) = (e, (e + 1) % 4);
                if (v[a] - level) * (v[b] - level) < 0.0 || (v[a] == level && v[b] != level) {
                    let s = (level - v[a]) / (v[b] - v[a]);
                    cuts.push((
                        p[a].0 + s * (p[b].0 - p[a].0),
                        p[a].1 + s * (p[b].1 - p[a].1),
                    ));
                }
            }
            match cuts.len() {
                2 => out.push([cuts[0], cuts[1]]),
                4 => {
                    // A saddle: pair the crossings by the centre's side.
                    let centre = v.iter().sum::<f64>() / 4.0;
                    if (centre - level) * (v[0] - level) > 0.0 {
                        out.push([cuts[0], cuts[3]]);
                        out.push([cuts[1], cuts[2]]);
                    } else {
                        out.push([cuts[0], cuts[1]]);
                        out.push([cuts[2], cuts[3]]);
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// Where to write "infeasible": the infeasible cell closest to the region's centroid, when the
/// region has at least three cells.
fn infeasible_label(f: &Field) -> Option<(f64, f64)> {
    let cells: Vec<(f64, f64)> =
        f.xs.iter()
            .enumerate()
            .flat_map(|(i, &x)| {
                f.ys.iter()
                    .enumerate()
                    .filter(move |&(j, _)| f.status[i][j] == Some(Status::Infeasible))
                    .map(move |(_, &y)| (x, y))
            })
            .collect();
    if cells.len() < 3 {
        return None;
    }
    let n = cells.len() as f64;
    let c = (
        cells.iter().map(|p| p.0).sum::<f64>() / n,
        cells.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let (sx, sy) = (step(&f.xs), step(&f.ys));
    cells.into_iter().min_by(|a, b| {
        let d = |p: &(f64, f64)| ((p.0 - c.0) / sx).powi(2) + ((p.1 - c.1) / sy).powi(2);
        d(a).total_cmp(&d(b))
    })
}

fn step(v: &[f64]) -> f64 {
    if v.len() > 1 {
        (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64
    } else {
        0.1
    }
}

/// A labelled point on the maps.
#[derive(Clone, Debug, PartialEq)]
pub struct Mark {
    /// Its label.
    pub label: String,
    /// Its position on the first two axes.
    pub at: (f64, f64),
}

/// One heat map.
pub struct HeatMap<'a> {
    /// Title above the map.
    pub title: String,
    /// The measure column drawn.
    pub column: &'a str,
    /// Colour by `log10` of the value (for values spanning decades, such as the cost).
    pub log: bool,
    /// The column whose `= 1` contour is drawn, and its legend label.
    pub contour: Option<(&'a str, String)>,
    /// Marked gaits.
    pub marks: &'a [Mark],
}

fn err<E: std::fmt::Debug>(e: E) -> ReportError {
    ReportError::Plot(format!("{e:?}"))
}

/// Draws `map` of the atlas `table` (its rows whose further axes sit at `slice`) as SVG.
pub fn heat_map(table: &Table, map: &HeatMap, slice: &[f64]) -> Result<String, ReportError> {
    let column = table
        .measure(map.column)
        .ok_or_else(|| ReportError::NoColumn(map.column.to_string()))?;
    let f = field(table, column, slice);
    let names: Vec<&str> = table
        .manifest
        .axes
        .iter()
        .map(|(n, _)| n.as_str())
        .collect();
    let (dx, dy) = (step(&f.xs), step(&f.ys));
    let x_range = (f.xs[0] - dx / 2.0)..(f.xs[f.xs.len() - 1] + dx / 2.0);
    let y_range = (f.ys[0] - dy / 2.0)..(f.ys[f.ys.len() - 1] + dy / 2.0);
    let scale = |v: f64| if map.log { v.max(1e-300).log10() } else { v };
    let (lo, hi) = value_range(&f, &scale);
    let shade = colour_of(lo, hi);
    let colour = |v: f64| shade(scale(v));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (left, side) = root.split_horizontally(SIZE.0 - SIDE);
        let mut chart = ChartBuilder::on(&left)
            .caption(&map.title, ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(58)
            .build_cartesian_2d(x_range.clone(), y_range.clone())
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(axis_label(names[0]))
            .y_desc(axis_label(names[1]))
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        let Cells {
            cells,
            hatch,
            crosses,
        } = cells(&f, (dx, dy), &colour);
        chart.draw_series(cells).map_err(err)?;
        chart.draw_series(hatch).map_err(err)?;
        chart.draw_series(crosses).map_err(err)?;
        if let Some(at) = infeasible_label(&f) {
            let label = EmptyElement::at(at)
                + Rectangle::new([(-35, -10), (35, 10)], WHITE.mix(0.85).filled())
                + Text::new(
                    "infeasible",
                    (-30, -7),
                    ("sans-serif", 14).into_font().color(&BLACK),
                );
            chart.draw_series(std::iter::once(label)).map_err(err)?;
        }
        if let Some((name, _)) = &map.contour {
            if let Some(c) = table.measure(name) {
                let g = field(table, c, slice);
                let segments = contour(&g, 1.0);
                chart
                    .draw_series(
                        segments
                            .iter()
                            .map(|s| PathElement::new(s.to_vec(), WHITE.stroke_width(4))),
                    )
                    .map_err(err)?;
                chart
                    .draw_series(
                        segments
                            .iter()
                            .map(|s| PathElement::new(s.to_vec(), BLACK.stroke_width(2))),
                    )
                    .map_err(err)?;
            }
        }
        for m in map.marks {
            if !(x_range.contains(&m.at.0) && y_range.contains(&m.at.1)) {
                continue;
            }
            let mark = EmptyElement::at(m.at)
                + Circle::new((0, 0), 6, WHITE.filled())
                + Circle::new((0, 0), 6, RED.stroke_width(2))
                + Text::new(m.label.clone(), (10, -18), ("sans-serif", 14).into_font());
            chart.draw_series(std::iter::once(mark)).map_err(err)?;
        }
        side_panel(&side, map, (lo, hi), &shade).map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The range of the scaled values: their least and largest, widened to a unit around a single
/// value, `[0, 1]` without any.
fn value_range(f: &Field, scale: &dyn Fn(f64) -> f64) -> (f64, f64) {
    let values: Vec<f64> = f
        .value
        .iter()
        .flatten()
        .flatten()
        .map(|&v| scale(v))
        .collect();
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 0.5, lo + 0.5)
    } else {
        (0.0, 1.0)
    }
}

/// The shapes of the cells: a coloured rectangle per cell with a gait, a grey hatched one per
/// infeasible cell, and a cross on each cell that did not converge.
struct Cells {
    cells: Vec<Rectangle<(f64, f64)>>,
    hatch: Vec<PathElement<(f64, f64)>>,
    crosses: Vec<Cross<(f64, f64), i32>>,
}

/// The [`Cells`] of field `f`, cells `(dx, dy)` wide, coloured by `colour`.
fn cells(f: &Field, (dx, dy): (f64, f64), colour: &dyn Fn(f64) -> RGBColor) -> Cells {
    let grey = RGBColor(205, 205, 205);
    let mut out = Cells {
        cells: Vec::new(),
        hatch: Vec::new(),
        crosses: Vec::new(),
    };
    for (i, &x) in f.xs.iter().enumerate() {
        for (j, &y) in f.ys.iter().enumerate() {
            let r = [(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)];
            match (f.status[i][j], f.value[i][j]) {
                (Some(Status::Infeasible), _) | (Some(_), None) => {
                    out.cells.push(Rectangle::new(r, grey.filled()));
                    out.hatch.push(PathElement::new(
                        vec![(r[0].0, r[0].1), (r[1].0, r[1].1)],
                        RGBColor(120, 120, 120).stroke_width(1),
                    ));
                }
                (Some(s), Some(v)) => {
                    out.cells.push(Rectangle::new(r, colour(v).filled()));
                    if s == Status::NotConverged {
                        out.crosses.push(Cross::new((x, y), 3, RED.stroke_width(1)));
                    }
                }
                (None, _) => {}
            }
        }
    }
    out
}

/// Viridis over `[lo, hi]` (of the scaled values).
fn colour_of(lo: f64, hi: f64) -> impl Fn(f64) -> RGBColor {
    move |v: f64| ViridisRGB::get_color_normalized(v, lo, hi)
}

/// Four significant digits.
fn significant(v: f64) -> String {
    let digits = if v == 0.0 {
        0
    } else {
        v.abs().log10().floor() as i32
    };
    format!("{v:.*}", (3 - digits).max(0) as usize)
}

fn axis_label(name: &str) -> String {
    match name {
        "speed" => "speed v (m/s)".into(),
        "step_length" => "step length sl (m)".into(),
        "step_height" | "malleolus_height" | "step_height_tol" | "initial_height"
        | "step_width" => format!("{} (m)", name.replace('_', " ")),
        other => other.replace('_', " "),
    }
}

/// The colour bar (of the scaled values) and the legend.
fn side_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    map: &HeatMap,
    (lo, hi): (f64, f64),
    colour: &dyn Fn(f64) -> RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = ("sans-serif", 13).into_font();
    let (x0, top, w, h) = (20, 50, 22, 250);
    let steps = 100;
    for k in 0..steps {
        let v = hi - (hi - lo) * (k as f64 + 0.5) / steps as f64;
        let y = top + h * k / steps;
        area.draw(&Rectangle::new(
            [(x0, y), (x0 + w, top + h * (k + 1) / steps)],
            colour(v).filled(),
        ))?;
    }
    area.draw(&Rectangle::new(
        [(x0, top), (x0 + w, top + h)],
        BLACK.stroke_width(1),
    ))?;
    let label = |v: f64| significant(if map.log { 10f64.powf(v) } else { v });
    for k in 0..=4 {
        let v = hi - (hi - lo) * k as f64 / 4.0;
        let y = top + h * k / 4;
        area.draw(&PathElement::new(
            vec![(x0 + w, y), (x0 + w + 5, y)],
            BLACK.stroke_width(1),
        ))?;
        area.draw(&Text::new(label(v), (x0 + w + 8, y - 7), font.clone()))?;
    }
    let scale = if map.log { " (log scale)" } else { "" };
    area.draw(&Text::new(
        format!("{}{scale}", map.column),
        (x0, top - 22),
        font.clone(),
    ))?;
    // Legend.
    let mut y = top + h + 30;
    if let Some((_, label)) = &map.contour {
        area.draw(&PathElement::new(
            vec![(x0, y + 7), (x0 + 26, y + 7)],
            BLACK.stroke_width(2),
        ))?;
        area.draw(&Text::new(label.clone(), (x0 + 34, y), font.clone()))?;
        y += 24;
    }
    let grey = RGBColor(205, 205, 205);
    area.draw(&Rectangle::new([(x0, y), (x0 + 26, y + 14)], grey.filled()))?;
    area.draw(&PathElement::new(
        vec![(x0, y + 14), (x0 + 26, y)],
        RGBColor(120, 120, 120).stroke_width(1),
    ))?;
    area.draw(&Text::new(
        "infeasible: no gait",
        (x0 + 34, y),
        font.clone(),
    ))?;
    y += 24;
    area.draw(&Cross::new((x0 + 13, y + 7), 4, RED.stroke_width(1)))?;
    area.draw(&Text::new("not converged", (x0 + 34, y), font.clone()))?;
    y += 24;
    if !map.marks.is_empty() {
        area.draw(&Circle::new((x0 + 13, y + 7), 6, RED.stroke_width(2)))?;
        area.draw(&Text::new("Table IV gaits", (x0 + 34, y), font.clone()))?;
    }
    Ok(())
}

/// Most slices drawn when an atlas sweeps more than two axes.
const MAX_SLICES: usize = 12;

/// Writes the atlas's heat maps into `dir`: cost (log scale), PGM and each DGM column, each
/// with the contour DGM = 1 of the human foot's column (or the first DGM column), over the first
/// two axes. With further axes, one set per combination of their values (`cost_step_height_0.08.svg`;
/// beyond 12 combinations, the first only). Marks come from the manifest's
/// `settings.marks` (`[[label, x, y], ...]`). Returns the file names written.
pub fn atlas_figures(table: &Table, dir: &Path) -> Result<Vec<String>, ReportError> {
    let grid = table.manifest.grid()?;
    if grid.axes.len() < 2 {
        return Ok(Vec::new());
    }
    // Every combination of the further axes' values (a slice), up to MAX_SLICES; beyond, the
    // first slice only.
    let further = &grid.axes[2..];
    let count: usize = further.iter().map(|a| a.range.values.len()).product();
    let slices: Vec<Vec<f64>> = (0..if count <= MAX_SLICES { count } else { 1 })
        .map(|mut k| {
            let mut v = vec![0.0; further.len()];
            for (i, a) in further.iter().enumerate().rev() {
                let n = a.range.values.len();
                v[i] = a.range.values[k % n];
                k /= n;
            }
            v
        })
        .collect();
    let marks: Vec<Mark> = table.manifest.settings["marks"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|m| {
                    Some(Mark {
                        label: m.get(0)?.as_str()?.to_string(),
                        at: (m.get(1)?.as_f64()?, m.get(2)?.as_f64()?),
                    })
                })
                .collect()
        })
        .unwrap_or_default();
    let dgms: Vec<&str> = table
        .manifest
        .measures
        .iter()
        .map(String::as_str)
        .filter(|m| m.starts_with("dgm_") && !m.starts_with("dgm_sagittal"))
        .collect();
    let reference = dgms
        .iter()
        .find(|m| **m == "dgm_human")
        .or(dgms.first())
        .copied();
    let foot = |m: &str| m.trim_start_matches("dgm_").to_string();
    let mut maps = vec![
        ("cost", "cost J (eq 20)".to_string(), true),
        ("pgm", "Passive Gait Measure (eq 30)".to_string(), false),
    ];
    for d in &dgms {
        maps.push((
            d,
            format!("Dynamic Gait Measure, {} foot (eq 15)", foot(d)),
            false,
        ));
    }
    let mut written = Vec::new();
    for slice in &slices {
        let at: String = further
            .iter()
            .zip(slice)
            .map(|(a, v)| format!(", {} = {v}", a.name))
            .collect();
        let suffix: String = further
            .iter()
            .zip(slice)
            .map(|(a, v)| format!("_{}_{v}", a.name))
            .collect();
        for (column, what, log) in &maps {
            if table.measure(column).is_none() {
                continue;
            }
            // Each DGM map shows its own border; the others the reference foot's.
            let contour = if column.starts_with("dgm_") {
                Some(*column)
            } else {
                reference
            };
            let map = HeatMap {
                title: format!("{what}{at}"),
                column,
                log: *log,
                contour: contour.map(|c| (c, format!("DGM {} = 1", foot(c)))),
                marks: &marks,
            };
            let svg = heat_map(table, &map, slice)?;
            let name = format!("{column}{suffix}.svg");
            let path = dir.join(&name);
            std::fs::write(&path, svg).map_err(|source| ReportError::Write { path, source })?;
            written.push(name);
        }
    }
    Ok(written)
}
