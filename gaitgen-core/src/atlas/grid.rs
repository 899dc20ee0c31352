//! The grid of an atlas: swept parameters (`start:end:step` ranges), its cells in row-major
//! order, the lines that continuation follows, and the shards of a batch job.

use super::AtlasError;
use std::fmt;
use std::str::FromStr;

/// Values `start, start + step, ..., end` (ends included), written `start:end:step`; a single
/// number is a range of one value.
#[derive(Clone, Debug, PartialEq)]
pub struct Range {
    /// The text it was read from, kept for the atlas's manifest and messages.
    pub text: String,
    /// The values, each rounded to the decimals the text gives (so `0.3:2.0:0.05` holds
    /// `0.45`, not `0.45000000000000007`).
    pub values: Vec<f64>,
}

/// Most values one range may hold (a typo such as `0:1:0.00001` is an error, not a hang).
const MAX_VALUES: usize = 1_000_000;

fn decimals(s: &str) -> usize {
    let mantissa = s.split(['e', 'E']).next().unwrap_or(s);
    mantissa.split_once('.').map_or(0, |(_, d)| d.len())
}

fn number(s: &str, what: &str, text: &str) -> Result<f64, AtlasError> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(AtlasError::Parse(format!(
            "`{text}`: the {what} `{s}` is not a finite number"
        ))),
    }
}

impl Range {
    /// The range of the one value `v`.
    pub fn value(v: f64) -> Range {
        Range {
            text: v.to_string(),
            values: vec![v],
        }
    }
}

impl FromStr for Range {
    type Err = AtlasError;

    fn from_str(text: &str) -> Result<Range, AtlasError> {
        let parts: Vec<&str> = text.split(':').collect();
        match parts.as_slice() {
            [v] => Ok(Range {
                text: text.to_string(),
                values: vec![number(v, "value", text)?],
            }),
            [a, b, s] => {
                let (start, end, step) = (
                    number(a, "start", text)?,
                    number(b, "end", text)?,
                    number(s, "step", text)?,
                );
                if step <= 0.0 {
                    return Err(AtlasError::Parse(format!(
                        "`{text}`: the step must be positive"
                    )));
                }
                if end < start {
                    return Err(AtlasError::Parse(format!(
                        "`{text}`: the end is below the start"
                    )));
                }
                // The last index whose value does not pass the end, allowing for round-off in
                // the division (0.3:2.0:0.05 has 35 values, 1.7 / 0.05 = 33.99999...).
                let last = ((end - start) / step + 1e-9).floor();
                if last >= MAX_VALUES as f64 {
                    return Err(AtlasError::Parse(format!(
                        "`{text}` holds more than {MAX_VALUES} values"
                    )));
                }
                let digits = decimals(a).max(decimals(s)).min(15) as i32;
                let scale = 10f64.powi(digits);
                let values = (0..=last as usize)
                    .map(|i| ((start + i as f64 * step) * scale).round() / scale)
                    .collect();
                Ok(Range {
                    text: text.to_string(),
                    values,
                })
            }
            _ => Err(AtlasError::Parse(format!(
                "`{text}` is not a number or a range start:end:step"
            ))),
        }
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// One swept parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Its name, the atlas column (`speed`, `step_length`, ...).
    pub name: String,
    /// Its values.
    pub range: Range,
}

/// The cells of an atlas: every combination of the axes' values, in row-major order (the last
/// axis fastest). A *line* holds the cells that differ only in the last axis; continuation runs
/// along each line, and the lines' first cells form the *spine*, solved one after the other.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// The swept parameters, slowest first.
    pub axes: Vec<Axis>,
}

impl Grid {
    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.axes.iter().map(|a| a.range.values.len()).product()
    }

    /// Cells per line: the values of the last axis.
    pub fn line_len(&self) -> usize {
        self.axes.last().map_or(1, |a| a.range.values.len())
    }

    /// Number of lines.
    pub fn lines(&self) -> usize {
        self.cells() / self.line_len()
    }

    /// The parameter values of cell `index`, in axis order.
    pub fn values(&self, index: usize) -> Vec<f64> {
        let mut rest = index;
        let mut out = vec![0.0; self.axes.len()];
        for (k, axis) in self.axes.iter().enumerate().rev() {
            let n = axis.range.values.len();
            out[k] = axis.range.values[rest % n];
            rest /= n;
        }
        out
    }

    /// The cells next to cell `index`: one step along each axis, either way, in cell order.
    pub fn neighbours(&self, index: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut stride = 1;
        for axis in self.axes.iter().rev() {
            let n = axis.range.values.len();
            let k = (index / stride) % n;
            if k > 0 {
                out.push(index - stride);
            }
            if k + 1 < n {
                out.push(index + stride);
            }
            stride *= n;
        }
        out.sort_unstable();
        out
    }
}

/// A deterministic share of an atlas's lines: line `l` belongs to shard `l mod count`. Written
/// `index/count`, `index` from 0 (Slurm: `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT`
/// with `--array=0-(count-1)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole atlas.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Whether line `line` is this shard's.
    pub fn owns(&self, line: usize) -> bool {
        line % self.count == self.index
    }
}

impl FromStr for Shard {
    type Err = AtlasError;

    fn from_str(s: &str) -> Result<Shard, AtlasError> {
        let bad = || AtlasError::Parse(format!("`{s}` is not a shard i/n with 0 <= i < n"));
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<usize>().map_err(|_| bad())?,
            n.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_both_ends_and_keep_their_decimals() {
        let r: Range = "0.3:2.0:0.05".parse().unwrap();
        assert_eq!(r.values.len(), 35);
        assert_eq!(r.values[3], 0.45);
        assert_eq!(*r.values.last().unwrap(), 2.0);
        let r: Range = "0.2:0.8:0.02".parse().unwrap();
        assert_eq!(r.values.len(), 31);
        assert_eq!(r.values[15], 0.5);
        let r: Range = "3:5:1".parse().unwrap();
        assert_eq!(r.values, vec![3.0, 4.0, 5.0]);
        let r: Range = "0.1".parse().unwrap();
        assert_eq!(r.values, vec![0.1]);
        // An end that the steps do not land on is not passed.
        let r: Range = "0:1:0.3".parse().unwrap();
        assert_eq!(r.values, vec![0.0, 0.3, 0.6, 0.9]);
    }

    #[test]
    fn a_cells_neighbours_are_a_step_along_each_axis() {
        let axis = |name: &str, r: &str| Axis {
            name: name.into(),
            range: r.parse().unwrap(),
        };
        // 3 x 2 x 4 cells: strides 8, 4, 1.
        let grid = Grid {
            axes: vec![axis("a", "0:2:1"), axis("b", "0:1:1"), axis("c", "0:3:1")],
        };
        assert_eq!(grid.neighbours(0), [1, 4, 8]);
        assert_eq!(grid.neighbours(13), [5, 9, 12, 14, 21]);
        assert_eq!(grid.neighbours(23), [15, 19, 22]);
        for cell in 0..grid.cells() {
            for n in grid.neighbours(cell) {
                let (u, v) = (grid.values(cell), grid.values(n));
                let steps: f64 = u.iter().zip(&v).map(|(a, b)| (a - b).abs()).sum();
                assert_eq!(steps, 1.0, "{cell} {n}");
                assert!(grid.neighbours(n).contains(&cell));
            }
        }
    }

    #[test]
    fn bad_ranges_say_what_is_wrong() {
        let err = |s: &str| s.parse::<Range>().unwrap_err().to_string();
        assert!(err("1:0:0.1").contains("end is below the start"));
        assert!(err("0:1:0").contains("step must be positive"));
        assert!(err("0:1:-1").contains("step must be positive"));
        assert!(err("a:1:0.1").contains("start `a` is not a finite number"));
        assert!(err("0:1").contains("not a number or a range"));
        assert!(err("0:1e9:1e-3").contains("more than"));
        assert!(err("nan").contains("not a finite number"));
    }

    #[test]
    fn cells_are_row_major_and_shards_split_lines() {
        let grid = Grid {
            axes: vec![
                Axis {
                    name: "a".into(),
                    range: "1:3:1".parse().unwrap(),
                },
                Axis {
                    name: "b".into(),
                    range: "10:20:10".parse().unwrap(),
                },
            ],
        };
        assert_eq!((grid.cells(), grid.lines(), grid.line_len()), (6, 3, 2));
        assert_eq!(grid.values(0), vec![1.0, 10.0]);
        assert_eq!(grid.values(1), vec![1.0, 20.0]);
        assert_eq!(grid.values(5), vec![3.0, 20.0]);
        let s: Shard = "1/2".parse().unwrap();
        assert_eq!((0..3).filter(|&l| s.owns(l)).collect::<Vec<_>>(), vec![1]);
        assert!("2/2".parse::<Shard>().is_err());
        assert!("x".parse::<Shard>().is_err());
        assert_eq!(s.to_string(), "1/2");
    }
}
