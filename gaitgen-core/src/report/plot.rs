//! The figures' charts: panels of curves, shaded bands and stick-figure segments, laid out in a
//! grid and drawn by plotters' SVG backend. Each panel's legend sits in a strip below its axes,
//! so that it never covers a curve.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A line style.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dash {
    /// Solid.
    Solid,
    /// Dashed.
    Dashed,
    /// Dotted.
    Dotted,
}

impl Dash {
    /// Dash and gap lengths (px), `None` when solid.
    fn pattern(self) -> Option<(u32, u32)> {
        match self {
            Dash::Solid => None,
            Dash::Dashed => Some((7 * S, 4 * S)),
            Dash::Dotted => Some((2 * S, 3 * S)),
        }
    }
}

/// One curve.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Colour (CSS).
    pub color: &'static str,
    /// Stroke width (px).
    pub width: f64,
    /// Dash pattern.
    pub dash: Dash,
}

/// A horizontal band `y in [lo, hi]`, shaded.
#[derive(Clone, Debug)]
pub struct Band {
    /// Label.
    pub label: String,
    /// Lower edge.
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Fill colour (CSS).
    pub color: &'static str,
}

/// A vertical band `x in [lo, hi]`, shaded (a stance phase over time). Spans of one label
/// share one legend entry.
#[derive(Clone, Debug)]
pub struct Span {
    /// Label.
    pub label: String,
    /// Left edge.
    pub lo: f64,
    /// Right edge.
    pub hi: f64,
    /// Fill colour (CSS).
    pub color: &'static str,
}

/// One chart.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// x-axis label.
    pub xlabel: String,
    /// y-axis label.
    pub ylabel: String,
    /// Curves.
    pub series: Vec<Series>,
    /// Shaded bands.
    pub bands: Vec<Band>,
    /// Same scale on both axes (stick figures).
    pub equal_aspect: bool,
    /// Segments drawn without legend.
    pub segments: Vec<Segment>,
    /// Shaded vertical bands.
    pub spans: Vec<Span>,
}

/// A line segment `(from, to, colour, opacity)` of a stick figure.
pub type Segment = ((f64, f64), (f64, f64), &'static str, f64);

/// A palette for up to six curves.
pub const COLORS: [&str; 6] = [
    "#1f4e79", "#c0392b", "#27ae60", "#8e44ad", "#d35400", "#7f8c8d",
];

/// A CSS colour `#rgb` or `#rrggbb` (black when unreadable).
fn rgb(css: &str) -> RGBColor {
    let hex = css.trim_start_matches('#');
    let digit = |i: usize, n: usize| u8::from_str_radix(hex.get(i..i + n)?, 16).ok();
    let parsed = match hex.len() {
        3 => (|| Some((digit(0, 1)? * 17, digit(1, 1)? * 17, digit(2, 1)? * 17)))(),
        6 => (|| Some((digit(0, 2)?, digit(2, 2)?, digit(4, 2)?)))(),
        _ => None,
    };
    parsed.map_or(BLACK, |(r, g, b)| RGBColor(r, g, b))
}

/// Figures are drawn at `S` times their size and shown at their size: plotters places points
/// on whole pixels, and a slowly varying curve would otherwise show the steps.
const S: u32 = 2;
/// Margin around a chart, and its label areas (drawing px).
const MARGIN: u32 = 8 * S;
const X_LABELS: u32 = 38 * S;
const Y_LABELS: u32 = 58 * S;
const CAPTION: u32 = 24 * S;
/// One legend entry's width and height (drawing px).
const ENTRY: (u32, u32) = (175 * S, 16 * S);

/// A font of `size` px as shown.
fn font(size: u32) -> FontDesc<'static> {
    ("sans-serif", (size * S) as f64).into_font()
}

/// A stroke of `width` px as shown.
fn stroke(color: RGBColor, width: f64) -> ShapeStyle {
    color.stroke_width((width * S as f64).round().max(1.0) as u32)
}

/// Tick labels: as many decimals as the axis's span needs, and no `-0`.
fn tick(v: f64, span: f64) -> String {
    // Plotters puts about ten labels on an axis, at steps of 1, 2 or 5 times a power of ten.
    let decimals = (-(span / 10.0).log10().floor()).clamp(0.0, 6.0) as usize;
    let text = format!("{v:.decimals$}");
    match text.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => text,
    }
}

impl Panel {
    fn bounds(&self) -> (f64, f64, f64, f64) {
        let mut xs: Vec<f64> = Vec::new();
        let mut ys: Vec<f64> = Vec::new();
        for s in &self.series {
            for &(x, y) in &s.points {
                xs.push(x);
                ys.push(y);
            }
        }
        for &((x0, y0), (x1, y1), _, _) in &self.segments {
            xs.extend([x0, x1]);
            ys.extend([y0, y1]);
        }
        for b in &self.bands {
            ys.extend([b.lo, b.hi]);
        }
        let fin = |v: &Vec<f64>| {
            v.iter()
                .copied()
                .filter(|x| x.is_finite())
                .collect::<Vec<_>>()
        };
        let (xs, ys) = (fin(&xs), fin(&ys));
        let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (mut x0, mut x1, mut y0, mut y1) = (lo(&xs), hi(&xs), lo(&ys), hi(&ys));
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        if x1 - x0 < 1e-12 {
            x0 -= 0.5;
            x1 += 0.5;
        }
        if y1 - y0 < 1e-12 {
            y0 -= 0.5;
            y1 += 0.5;
        }
        let pad = 0.05 * (y1 - y0);
        (x0, x1, y0 - pad, y1 + pad)
    }

    /// The legend's entries: curves with a label, then bands, then spans (one per label).
    fn entries(&self) -> usize {
        self.series.iter().filter(|s| !s.label.is_empty()).count()
            + self.bands.len()
            + self.span_legend().len()
    }

    /// The spans' legend entries: the first span of each label.
    fn span_legend(&self) -> Vec<&Span> {
        let mut seen: Vec<&Span> = Vec::new();
        for s in &self.spans {
            if !seen.iter().any(|t| t.label == s.label) {
                seen.push(s);
            }
        }
        seen
    }

    /// Draws the panel on `area`: the chart, then its legend in a strip below.
    fn render<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let (w, h) = area.dim_in_pixel();
        let per_row = (w.saturating_sub(2 * MARGIN) / ENTRY.0).max(1) as usize;
        let rows = self.entries().div_ceil(per_row) as u32;
        let strip = if rows == 0 { 0 } else { 6 * S + rows * ENTRY.1 };
        let (top, legend) = area.split_vertically(h.saturating_sub(strip));
        top.draw(&Text::new(
            self.title.clone(),
            ((MARGIN + Y_LABELS) as i32, (6 * S) as i32),
            font(14).style(FontStyle::Bold),
        ))?;
        let (mut x0, mut x1, mut y0, mut y1) = self.bounds();
        let (tw, th) = top.dim_in_pixel();
        let pw = tw.saturating_sub(2 * MARGIN + Y_LABELS).max(1) as f64;
        let ph = th.saturating_sub(2 * MARGIN + X_LABELS + CAPTION).max(1) as f64;
        if self.equal_aspect {
            let (sx, sy) = ((x1 - x0) / pw, (y1 - y0) / ph);
            if sx > sy {
                let c = 0.5 * (y0 + y1);
                (y0, y1) = (c - 0.5 * sx * ph, c + 0.5 * sx * ph);
            } else {
                let c = 0.5 * (x0 + x1);
                (x0, x1) = (c - 0.5 * sy * pw, c + 0.5 * sy * pw);
            }
        }
        let body = top.margin(CAPTION, 0, 0, 0);
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .x_label_area_size(X_LABELS)
            .y_label_area_size(Y_LABELS)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .bold_line_style(RGBColor(221, 221, 221))
            .light_line_style(TRANSPARENT)
            .x_desc(self.xlabel.clone())
            .y_desc(self.ylabel.clone())
            .x_label_formatter(&|v| tick(*v, x1 - x0))
            .y_label_formatter(&|v| tick(*v, y1 - y0))
            .label_style(font(11))
            .axis_desc_style(font(12))
            .draw()?;
        for b in &self.bands {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x0, b.lo.max(y0)), (x1, b.hi.min(y1))],
                rgb(b.color).mix(0.18).filled(),
            )))?;
        }
        for s in &self.spans {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(s.lo.max(x0), y0), (s.hi.min(x1), y1)],
                rgb(s.color).mix(0.14).filled(),
            )))?;
        }
        chart.draw_series(self.segments.iter().map(|&(a, b, color, opacity)| {
            PathElement::new(vec![a, b], rgb(color).mix(opacity).stroke_width(2 * S))
        }))?;
        for s in &self.series {
            let style = stroke(rgb(s.color), s.width);
            // A curve breaks where it is not finite.
            for run in s
                .points
                .split(|(x, y)| !(x.is_finite() && y.is_finite()))
                .filter(|r| r.len() > 1)
            {
                match s.dash.pattern() {
                    None => {
                        chart.draw_series(LineSeries::new(run.iter().copied(), style))?;
                    }
                    Some((dash, gap)) => {
                        chart.draw_series(DashedLineSeries::new(
                            run.iter().copied(),
                            dash,
                            gap,
                            style,
                        ))?;
                    }
                }
            }
        }
        chart.plotting_area().draw(&Rectangle::new(
            [(x0, y0), (x1, y1)],
            stroke(RGBColor(51, 51, 51), 1.0),
        ))?;
        self.legend(&legend, per_row)
    }

    /// Draws the legend strip: an entry per labelled curve, band and span label, `per_row` a row.
    fn legend<DB: DrawingBackend>(
        &self,
        legend: &DrawingArea<DB, Shift>,
        per_row: usize,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let label = font(11);
        let place = |k: usize| {
            let (col, row) = ((k % per_row) as u32, (k / per_row) as u32);
            (
                (MARGIN + Y_LABELS / 2 + col * ENTRY.0) as i32,
                (4 * S + row * ENTRY.1) as i32,
            )
        };
        let (len, mid, gap) = ((24 * S) as i32, (7 * S) as i32, (30 * S) as i32);
        let mut k = 0;
        for s in self.series.iter().filter(|s| !s.label.is_empty()) {
            let (x, y) = place(k);
            let style = stroke(rgb(s.color), s.width);
            match s.dash.pattern() {
                None => legend.draw(&PathElement::new(
                    vec![(x, y + mid), (x + len, y + mid)],
                    style,
                ))?,
                Some((dash, space)) => {
                    let mut a = x;
                    while a < x + len {
                        let b = (a + dash as i32).min(x + len);
                        legend.draw(&PathElement::new(vec![(a, y + mid), (b, y + mid)], style))?;
                        a = b + space as i32;
                    }
                }
            }
            legend.draw(&Text::new(
                s.label.clone(),
                (x + gap, y + S as i32),
                label.clone(),
            ))?;
            k += 1;
        }
        let bands = self.bands.iter().map(|b| (&b.label, b.color, 0.3));
        let spans = self
            .span_legend()
            .into_iter()
            .map(|s| (&s.label, s.color, 0.25));
        for (text, color, opacity) in bands.chain(spans) {
            let (x, y) = place(k);
            legend.draw(&Rectangle::new(
                [(x, y + 2 * S as i32), (x + len, y + 12 * S as i32)],
                rgb(color).mix(opacity).filled(),
            ))?;
            legend.draw(&Text::new(
                text.clone(),
                (x + gap, y + S as i32),
                label.clone(),
            ))?;
            k += 1;
        }
        Ok(())
    }
}

/// Renders panels in a grid of `cols` columns as an SVG document.
pub fn figure(title: &str, panels: &[Panel], cols: usize, panel_w: f64, panel_h: f64) -> String {
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let (w, h) = (
        (cols as f64 * panel_w) as u32,
        (rows as f64 * panel_h) as u32 + 30,
    );
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w * S, h * S)).into_drawing_area();
        let drawn = (|| {
            root.fill(&WHITE)?;
            let (head, body) = root.split_vertically(30 * S);
            head.draw(&Text::new(
                title.to_string(),
                ((w * S / 2) as i32, (8 * S) as i32),
                TextStyle::from(font(16)).pos(Pos::new(HPos::Center, VPos::Top)),
            ))?;
            for (p, area) in panels.iter().zip(body.split_evenly((rows, cols))) {
                p.render(&area)?;
            }
            root.present()
        })();
        // Drawing into a string cannot fail but for a bug; say so in the figure.
        if let Err(e) = drawn {
            drop(root);
            return format!("<svg xmlns=\"http://www.w3.org/2000/svg\"><text>{e:?}</text></svg>\n");
        }
    }
    // Shown at its size: the drawing's coordinates stay in the view box.
    svg.replacen(
        &format!(r#"<svg width="{}" height="{}""#, w * S, h * S),
        &format!(r#"<svg width="{w}" height="{h}""#),
        1,
    )
}
