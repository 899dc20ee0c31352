//! Minimal SVG figures: line charts with axes, ticks, legends and shaded bands, and stick figures.
//! Written by hand to keep the run-time crate light; enough for the paper's figures.

use std::fmt::Write;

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
    /// The SVG stroke attribute of the pattern.
    fn attribute(self) -> &'static str {
        match self {
            Dash::Solid => "",
            Dash::Dashed => r#" stroke-dasharray="7,4""#,
            Dash::Dotted => r#" stroke-dasharray="2,3""#,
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
}

/// A line segment `(from, to, colour, opacity)` of a stick figure.
pub type Segment = ((f64, f64), (f64, f64), &'static str, f64);

/// A palette for up to six curves.
pub const COLORS: [&str; 6] = [
    "#1f4e79", "#c0392b", "#27ae60", "#8e44ad", "#d35400", "#7f8c8d",
];

fn nice_step(range: f64) -> f64 {
    let raw = range / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let n = raw / mag;
    let k = if n < 1.5 {
        1.0
    } else if n < 3.5 {
        2.0
    } else if n < 7.5 {
        5.0
    } else {
        10.0
    };
    k * mag
}

fn fmt_tick(v: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let v = if v.abs() < 1e-9 * step { 0.0 } else { v };
    format!("{:.*}", decimals, v)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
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

    /// Renders the panel into a `w` x `h` box at `(ox, oy)`.
    fn render(&self, out: &mut String, ox: f64, oy: f64, w: f64, h: f64) {
        let (ml, mr, mt, mb) = (62.0, 14.0, 28.0, 44.0);
        let (pw, ph) = (w - ml - mr, h - mt - mb);
        let (mut x0, mut x1, mut y0, mut y1) = self.bounds();
        if self.equal_aspect {
            let sx = (x1 - x0) / pw;
            let sy = (y1 - y0) / ph;
            if sx > sy {
                let c = 0.5 * (y0 + y1);
                y0 = c - 0.5 * sx * ph;
                y1 = c + 0.5 * sx * ph;
            } else {
                let c = 0.5 * (x0 + x1);
                x0 = c - 0.5 * sy * pw;
                x1 = c + 0.5 * sy * pw;
            }
        }
        let px = |x: f64| ox + ml + (x - x0) / (x1 - x0) * pw;
        let py = |y: f64| oy + mt + (y1 - y) / (y1 - y0) * ph;
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" font-size="14" font-weight="bold">{}</text>"#,
            ox + ml,
            oy + 18.0,
            escape(&self.title)
        );
        for b in &self.bands {
            let (top, bot) = (py(b.hi.min(y1)), py(b.lo.max(y0)));
            let _ = writeln!(
                out,
                r#"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{}" fill-opacity="0.18"/>"#,
                px(x0),
                top,
                pw,
                (bot - top).max(0.0),
                b.color
            );
        }
        let _ = writeln!(
            out,
            r##"<rect x="{:.1}" y="{:.1}" width="{pw:.1}" height="{ph:.1}" fill="none" stroke="#333"/>"##,
            ox + ml,
            oy + mt
        );
        for (lo, hi, vertical) in [(x0, x1, true), (y0, y1, false)] {
            let step = nice_step(hi - lo);
            let mut v = (lo / step).ceil() * step;
            while v <= hi + 1e-9 * step {
                let label = fmt_tick(v, step);
                if vertical {
                    let x = px(v);
                    let _ = writeln!(
                        out,
                        r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" font-size="11" text-anchor="middle">{label}</text>"##,
                        oy + mt,
                        oy + mt + ph,
                        oy + mt + ph + 15.0
                    );
                } else {
                    let y = py(v);
                    let _ = writeln!(
                        out,
                        r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end">{label}</text>"##,
                        ox + ml,
                        ox + ml + pw,
                        ox + ml - 5.0,
                        y + 4.0
                    );
                }
                v += step;
            }
        }
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">{}</text>"#,
            ox + ml + pw / 2.0,
            oy + h - 8.0,
            escape(&self.xlabel)
        );
        let _ = writeln!(
            out,
            r#"<text transform="translate({:.1},{:.1}) rotate(-90)" font-size="12" text-anchor="middle">{}</text>"#,
            ox + 14.0,
            oy + mt + ph / 2.0,
            escape(&self.ylabel)
        );
        for &((a, b), (c, d), color, opacity) in &self.segments {
            let _ = writeln!(
                out,
                r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{color}" stroke-opacity="{opacity:.2}" stroke-width="2"/>"#,
                px(a),
                py(b),
                px(c),
                py(d)
            );
        }
        for s in &self.series {
            let pts: Vec<String> = s
                .points
                .iter()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|&(x, y)| format!("{:.2},{:.2}", px(x), py(y)))
                .collect();
            let dash = s.dash.attribute();
            let _ = writeln!(
                out,
                r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="{}"{dash}/>"#,
                pts.join(" "),
                s.color,
                s.width
            );
        }
        let mut ly = oy + mt + 14.0;
        let lx = ox + ml + pw - 150.0;
        for s in &self.series {
            if s.label.is_empty() {
                continue;
            }
            let dash = s.dash.attribute();
            let _ = writeln!(
                out,
                r#"<line x1="{lx:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{}" stroke-width="{}"{dash}/><text x="{:.1}" y="{:.1}" font-size="11">{}</text>"#,
                ly - 4.0,
                lx + 22.0,
                ly - 4.0,
                s.color,
                s.width,
                lx + 27.0,
                ly,
                escape(&s.label)
            );
            ly += 15.0;
        }
        for b in &self.bands {
            let _ = writeln!(
                out,
                r#"<rect x="{lx:.1}" y="{:.1}" width="22" height="9" fill="{}" fill-opacity="0.3"/><text x="{:.1}" y="{:.1}" font-size="11">{}</text>"#,
                ly - 9.0,
                b.color,
                lx + 27.0,
                ly,
                escape(&b.label)
            );
            ly += 15.0;
        }
    }
}

/// Renders panels in a grid of `cols` columns as an SVG document.
pub fn figure(title: &str, panels: &[Panel], cols: usize, panel_w: f64, panel_h: f64) -> String {
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols);
    let (w, h) = (cols as f64 * panel_w, rows as f64 * panel_h + 30.0);
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}" font-family="Helvetica, Arial, sans-serif">"#
    );
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="21" font-size="16" text-anchor="middle">{}</text>"#,
        w / 2.0,
        escape(title)
    );
    for (i, p) in panels.iter().enumerate() {
        let (c, r) = (i % cols, i / cols);
        p.render(
            &mut out,
            c as f64 * panel_w,
            30.0 + r as f64 * panel_h,
            panel_w,
            panel_h,
        );
    }
    out.push_str("</svg>\n");
    out
}
