//! The atlas on disk: `atlas.json` says what the atlas is, `atlas.csv` holds a row per cell and
//! `gaits.jsonl` a gait per line. Rows are appended as cells finish (each with one write, the
//! gait before the row), so a killed run leaves whole rows and at most one torn last line; a
//! resumed run keeps the whole rows of cells that are complete (row, and gait unless the
//! row records none) and solves the rest. When a run ends, both files are rewritten in cell order.

use super::grid::{Grid, Shard};
use super::sweep::Finished;
use super::AtlasError;
use super::{CellResult, Status};
use crate::trajectory::Trajectory;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What an atlas is: two runs with equal manifests compute the same cells, so a folder's
/// manifest decides whether a run resumes it, and shards merge only with equal manifests
/// (their `shard` aside).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The model and problem, in words.
    pub family: String,
    /// The swept parameters and their ranges, as typed (`name`, `start:end:step`).
    pub axes: Vec<(String, String)>,
    /// Every fixed setting that changes a result (parameters, options of the SQP).
    pub settings: serde_json::Value,
    /// The measure columns.
    pub measures: Vec<String>,
    /// The model's joints, the order of each gait's coefficients.
    pub joints: Vec<String>,
    /// The share of the lines (`i/n`).
    pub shard: String,
}

impl Manifest {
    /// The grid of the manifest's axes.
    pub fn grid(&self) -> Result<Grid, AtlasError> {
        let axes = self
            .axes
            .iter()
            .map(|(name, range)| {
                Ok(super::Axis {
                    name: name.clone(),
                    range: range.parse()?,
                })
            })
            .collect::<Result<_, AtlasError>>()?;
        Ok(Grid { axes })
    }

    /// The CSV header: `cell`, the axes, then the fixed columns around the measures.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["cell".to_string()];
        h.extend(self.axes.iter().map(|(n, _)| n.clone()));
        h.extend(["status", "reason"].map(String::from));
        h.extend(self.measures.iter().cloned());
        h.extend(
            [
                "iterations",
                "qp_solves",
                "solve_ms",
                "warm",
                "kkt_residual",
                "max_violation",
                "between_grid_violation",
                "between_grid_constraint",
            ]
            .map(String::from),
        );
        h
    }
}

/// A number as CSV: the shortest text that reads back as the same `f64` (in exponent form when
/// small or large); empty when NaN.
fn num(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else if x != 0.0 && !(1e-3..1e9).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn csv_line(fields: &[String]) -> Result<String, AtlasError> {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let bad = |e: String| AtlasError::Contents(format!("a CSV row: {e}"));
    w.write_record(fields).map_err(|e| bad(e.to_string()))?;
    let bytes = w.into_inner().map_err(|e| bad(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| bad(e.to_string()))
}

/// The fields of one CSV line. A line without quotes is its text between commas (how the csv
/// crate reads it too, without setting up a reader for each row: that was most of the time of
/// reading an atlas back).
fn parse_line(line: &str) -> Option<Vec<String>> {
    let text = line.strip_suffix('\n').unwrap_or(line);
    let text = text.strip_suffix('\r').unwrap_or(text);
    if !text.is_empty() && !text.contains('"') {
        return Some(text.split(',').map(String::from).collect());
    }
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    let record = r.records().next()?.ok()?;
    Some(record.iter().map(String::from).collect())
}

fn row<const N: usize>(cell: &CellResult<N>, measures: usize) -> Result<String, AtlasError> {
    let mut f = vec![cell.index.to_string()];
    f.extend(cell.values.iter().map(|&v| num(v)));
    f.push(cell.status.to_string());
    f.push(cell.reason.clone());
    if cell.measures.is_empty() {
        f.extend((0..measures).map(|_| String::new()));
    } else {
        f.extend(cell.measures.iter().map(|&v| num(v)));
    }
    f.push(cell.iterations.to_string());
    f.push(cell.qp_solves.to_string());
    f.push(format!("{:.3}", cell.solve_ms));
    f.push(cell.warm.to_string());
    f.push(num(cell.kkt_residual));
    f.push(num(cell.max_violation));
    match &cell.between_grid {
        Some(b) => f.extend([num(b.violation), b.constraint.clone()]),
        None => f.extend([String::new(), String::new()]),
    }
    csv_line(&f)
}

/// One line of `gaits.jsonl`.
#[derive(Serialize, Deserialize)]
struct GaitLine {
    cell: usize,
    half_period: f64,
    coefficients: Vec<Vec<f64>>,
}

fn gait_line<const N: usize>(index: usize, t: &Trajectory<N>) -> Result<String, AtlasError> {
    let line = GaitLine {
        cell: index,
        half_period: t.half_period,
        coefficients: t.coefficients.to_vec(),
    };
    serde_json::to_string(&line)
        .map(|s| s + "\n")
        .map_err(|e| AtlasError::Contents(format!("a gait of cell {index}: {e}")))
}

/// The whole lines of a file (a torn last line dropped), or none when it does not exist.
fn whole_lines(path: &Path) -> Result<Vec<String>, AtlasError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(AtlasError::io("read", path)(e)),
    };
    let whole = match text.rfind('\n') {
        Some(end) => &text[..end],
        None => "",
    };
    Ok(whole
        .split('\n')
        .filter(|l| !l.is_empty())
        .map(|l| format!("{l}\n"))
        .collect())
}

fn write_atomic(path: &Path, text: &str) -> Result<(), AtlasError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(AtlasError::io("write", &tmp))?;
    std::fs::rename(&tmp, path).map_err(AtlasError::io("write", path))
}

fn read_manifest(dir: &Path) -> Result<Option<Manifest>, AtlasError> {
    let path = dir.join("atlas.json");
    match std::fs::read_to_string(&path) {
        Ok(t) => serde_json::from_str(&t).map(Some).map_err(|e| {
            AtlasError::Contents(format!("{} is not an atlas manifest: {e}", path.display()))
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(AtlasError::io("read", &path)(e)),
    }
}

/// The rows and gaits of a folder, keyed by cell: each row checked against the header and the
/// grid, each gait against the joints.
struct Contents {
    rows: BTreeMap<usize, (Status, String)>,
    gaits: BTreeMap<usize, (GaitLineParsed, String)>,
}

struct GaitLineParsed {
    half_period: f64,
    coefficients: Vec<Vec<f64>>,
}

fn read_contents(dir: &Path, manifest: &Manifest, grid: &Grid) -> Result<Contents, AtlasError> {
    let header = manifest.header();
    let status_col = manifest.axes.len() + 1;
    let csv_path = dir.join("atlas.csv");
    let lines = whole_lines(&csv_path)?;
    let mut rows = BTreeMap::new();
    // Cells whose row records no gait (empty measures: infeasible, or a solver failure).
    let mut gaitless = std::collections::HashSet::new();
    if let Some((first, rest)) = lines.split_first() {
        if parse_line(first).as_deref() != Some(&header[..]) {
            return Err(AtlasError::Contents(format!(
                "{} does not have the columns of this atlas",
                csv_path.display()
            )));
        }
        for line in rest {
            let Some(f) = parse_line(line).filter(|f| f.len() == header.len()) else {
                continue;
            };
            let (Ok(cell), Ok(status)) = (f[0].parse::<usize>(), f[status_col].parse::<Status>())
            else {
                continue;
            };
            if cell < grid.cells() {
                if f[status_col + 2].is_empty() {
                    gaitless.insert(cell);
                }
                rows.insert(cell, (status, line.clone()));
            }
        }
    }
    let mut gaits = BTreeMap::new();
    for line in whole_lines(&dir.join("gaits.jsonl"))? {
        let Ok(g) = serde_json::from_str::<GaitLine>(&line) else {
            continue;
        };
        if g.coefficients.len() == manifest.joints.len() && g.cell < grid.cells() {
            let parsed = GaitLineParsed {
                half_period: g.half_period,
                coefficients: g.coefficients,
            };
            gaits.insert(g.cell, (parsed, line));
        }
    }
    // A cell is complete with its row and, unless the row records none, its gait.
    rows.retain(|cell, _| gaitless.contains(cell) || gaits.contains_key(cell));
    gaits.retain(|cell, _| rows.contains_key(cell));
    Ok(Contents { rows, gaits })
}

/// The open files of a run.
pub(super) struct Store {
    dir: PathBuf,
    header: String,
    measures: usize,
    inner: Mutex<Inner>,
}

struct Inner {
    atlas: File,
    gaits: File,
    rows: BTreeMap<usize, String>,
    gait_lines: BTreeMap<usize, String>,
}

impl Store {
    /// Opens (creating, or resuming) the atlas in `dir`; returns the finished cells.
    pub(super) fn open<const N: usize>(
        dir: &Path,
        manifest: &Manifest,
        grid: &Grid,
        shard: Shard,
    ) -> Result<(Store, HashMap<usize, Finished<N>>), AtlasError> {
        std::fs::create_dir_all(dir).map_err(AtlasError::io("create", dir))?;
        let mut done = HashMap::new();
        let (mut rows, mut gait_lines) = (BTreeMap::new(), BTreeMap::new());
        match read_manifest(dir)? {
            Some(m) if m != *manifest => {
                return Err(AtlasError::Contents(format!(
                    "{} holds another atlas (its atlas.json differs from this command's); \
                     choose another --out, or remove it",
                    dir.display()
                )))
            }
            Some(_) => {
                let c = read_contents(dir, manifest, grid)?;
                let len = grid.line_len();
                for (cell, (status, line)) in c.rows {
                    if !shard.owns(cell / len) {
                        continue;
                    }
                    let gait = c.gaits.get(&cell).map(|(g, text)| {
                        gait_lines.insert(cell, text.clone());
                        Trajectory {
                            half_period: g.half_period,
                            coefficients: std::array::from_fn(|i| g.coefficients[i].clone()),
                        }
                    });
                    let fields = parse_line(&line).unwrap_or_default();
                    let number = |k: usize| fields.get(k).and_then(|f| f.parse().ok());
                    let measures = manifest.axes.len() + 3;
                    let cost = manifest.measures.iter().position(|m| m == "cost");
                    let qp_solves = measures + manifest.measures.len() + 1;
                    done.insert(
                        cell,
                        Finished {
                            converged: status == Status::Converged,
                            cost: cost.and_then(|k| number(measures + k)).unwrap_or(f64::NAN),
                            qp_solves: number(qp_solves).map_or(0, |q: f64| q as usize),
                            gait,
                        },
                    );
                    rows.insert(cell, line);
                }
            }
            None => {
                if dir.join("atlas.csv").exists() {
                    return Err(AtlasError::Contents(format!(
                        "{} has an atlas.csv but no atlas.json; choose another --out, or \
                         remove it",
                        dir.display()
                    )));
                }
                let text = serde_json::to_string_pretty(manifest)
                    .map_err(|e| AtlasError::Contents(format!("the manifest: {e}")))?;
                write_atomic(&dir.join("atlas.json"), &(text + "\n"))?;
            }
        }
        let header = csv_line(&manifest.header())?;
        // Keep only the complete cells (a torn line or an orphan gait goes), then append.
        write_files(dir, &header, &rows, &gait_lines)?;
        let append = |name: &str| {
            OpenOptions::new()
                .append(true)
                .open(dir.join(name))
                .map_err(AtlasError::io("open", &dir.join(name)))
        };
        let store = Store {
            dir: dir.to_path_buf(),
            header,
            measures: manifest.measures.len(),
            inner: Mutex::new(Inner {
                atlas: append("atlas.csv")?,
                gaits: append("gaits.jsonl")?,
                rows,
                gait_lines,
            }),
        };
        Ok((store, done))
    }

    /// A cell's row and, when it has one, its gait line.
    fn lines<const N: usize>(
        &self,
        cell: &CellResult<N>,
    ) -> Result<(String, Option<String>), AtlasError> {
        let gait = cell.gait.as_ref().map(|g| gait_line(cell.index, g));
        Ok((row(cell, self.measures)?, gait.transpose()?))
    }

    /// Streams one cell: its gait, then its row, each in one write.
    pub(super) fn append<const N: usize>(&self, cell: &CellResult<N>) -> Result<(), AtlasError> {
        let (line, gait) = self.lines(cell)?;
        let mut inner = self.inner.lock().map_err(|_| AtlasError::Poisoned)?;
        let err = |e| AtlasError::io("write to", &self.dir)(e);
        if let Some(text) = gait {
            inner.gaits.write_all(text.as_bytes()).map_err(err)?;
            inner.gait_lines.insert(cell.index, text);
        }
        inner.atlas.write_all(line.as_bytes()).map_err(err)?;
        inner.rows.insert(cell.index, line);
        Ok(())
    }

    /// Replaces a finished cell's row and gait with `cell`'s, in the files `finish` writes (not
    /// streamed: until then the files hold what the cell was, so that a run stopped on the way
    /// starts again from the same cells).
    pub(super) fn replace<const N: usize>(&self, cell: &CellResult<N>) -> Result<(), AtlasError> {
        let (line, gait) = self.lines(cell)?;
        let mut inner = self.inner.lock().map_err(|_| AtlasError::Poisoned)?;
        inner.rows.insert(cell.index, line);
        match gait {
            Some(text) => inner.gait_lines.insert(cell.index, text),
            None => inner.gait_lines.remove(&cell.index),
        };
        Ok(())
    }

    /// Rewrites both files in cell order.
    pub(super) fn finish(self) -> Result<(), AtlasError> {
        let inner = self.inner.into_inner().map_err(|_| AtlasError::Poisoned)?;
        write_files(&self.dir, &self.header, &inner.rows, &inner.gait_lines)
    }
}

fn write_files(
    dir: &Path,
    header: &str,
    rows: &BTreeMap<usize, String>,
    gaits: &BTreeMap<usize, String>,
) -> Result<(), AtlasError> {
    write_atomic(
        &dir.join("atlas.csv"),
        &(header.to_string() + &rows.values().cloned().collect::<String>()),
    )?;
    write_atomic(
        &dir.join("gaits.jsonl"),
        &gaits.values().cloned().collect::<String>(),
    )
}

/// One row of `atlas.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The cell.
    pub cell: usize,
    /// The swept values.
    pub values: Vec<f64>,
    /// Its status.
    pub status: Status,
    /// Its reason.
    pub reason: String,
    /// The measures, in the manifest's order (`None` when infeasible).
    pub measures: Vec<Option<f64>>,
}

/// An atlas read back: its manifest and rows, in cell order.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// What the atlas is.
    pub manifest: Manifest,
    /// The rows.
    pub rows: Vec<Row>,
}

impl Table {
    /// The position of a measure column.
    pub fn measure(&self, name: &str) -> Option<usize> {
        self.manifest.measures.iter().position(|m| m == name)
    }
}

/// Reads the atlas in `dir`.
pub fn read_table(dir: &Path) -> Result<Table, AtlasError> {
    let manifest = read_manifest(dir)?.ok_or_else(|| {
        AtlasError::Contents(format!("{} holds no atlas (no atlas.json)", dir.display()))
    })?;
    let grid = manifest.grid()?;
    let c = read_contents(dir, &manifest, &grid)?;
    let axes = manifest.axes.len();
    let mut rows = Vec::new();
    for (cell, (status, line)) in c.rows {
        let f = parse_line(&line).expect("checked when read");
        let number = |s: &String| s.parse::<f64>().ok();
        rows.push(Row {
            cell,
            values: f[1..=axes]
                .iter()
                .map(|s| number(s).unwrap_or(f64::NAN))
                .collect(),
            status,
            reason: f[axes + 2].clone(),
            measures: f[axes + 3..axes + 3 + manifest.measures.len()]
                .iter()
                .map(number)
                .collect(),
        });
    }
    Ok(Table { manifest, rows })
}

/// Joins the shards in `dirs` (equal manifests but for `shard`, every cell once) into `out`,
/// which then holds the whole atlas as one uninterrupted run would have written it (the
/// `solve_ms` column aside). Returns the number of cells.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<usize, AtlasError> {
    let mut manifest: Option<Manifest> = None;
    let mut rows = BTreeMap::new();
    let mut gaits = BTreeMap::new();
    for dir in dirs {
        let m = read_manifest(dir)?.ok_or_else(|| {
            AtlasError::Contents(format!("{} holds no atlas (no atlas.json)", dir.display()))
        })?;
        let whole = Manifest {
            shard: Shard::WHOLE.to_string(),
            ..m.clone()
        };
        match &manifest {
            Some(first) if *first != whole => {
                return Err(AtlasError::Contents(format!(
                    "{} holds another atlas than {} (their atlas.json differ beyond the shard)",
                    dir.display(),
                    dirs[0].display()
                )))
            }
            Some(_) => {}
            None => manifest = Some(whole),
        }
        let grid = m.grid()?;
        let c = read_contents(dir, &m, &grid)?;
        for (cell, (_, line)) in c.rows {
            if rows.insert(cell, line).is_some() {
                return Err(AtlasError::Contents(format!(
                    "cell {cell} is in more than one of the folders ({} among them)",
                    dir.display()
                )));
            }
        }
        for (cell, (_, line)) in c.gaits {
            gaits.insert(cell, line);
        }
    }
    let manifest = manifest
        .ok_or_else(|| AtlasError::Contents("give the folders of the shards to merge".into()))?;
    let cells = manifest.grid()?.cells();
    if rows.len() != cells {
        let missing = (0..cells).filter(|c| !rows.contains_key(c)).count();
        return Err(AtlasError::Contents(format!(
            "{missing} of the atlas's {cells} cells are in none of the folders (a shard \
             missing or unfinished? rerun it, then merge)"
        )));
    }
    std::fs::create_dir_all(out).map_err(AtlasError::io("create", out))?;
    let text = serde_json::to_string_pretty(&manifest)
        .map_err(|e| AtlasError::Contents(format!("the manifest: {e}")))?;
    write_atomic(&out.join("atlas.json"), &(text + "\n"))?;
    write_files(out, &csv_line(&manifest.header())?, &rows, &gaits)?;
    Ok(cells)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_reads_as_the_csv_crate_reads_it() {
        let fields = |f: &[&str]| f.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let lines = [
            fields(&[
                "12",
                "0.3",
                "converged",
                "",
                "4.5e-7",
                "swing_ankle height >= 0",
            ]),
            fields(&[
                "3",
                "infeasible",
                "ZMP_x(t_i) in [-a, b] (human foot) at t = +0.1 s",
                "",
            ]),
            fields(&["7", "a \"quoted\" name", "x"]),
        ];
        for f in lines {
            let line = csv_line(&f).unwrap();
            let csv = csv::ReaderBuilder::new()
                .has_headers(false)
                .from_reader(line.as_bytes())
                .records()
                .next()
                .unwrap()
                .unwrap();
            let want: Vec<String> = csv.iter().map(String::from).collect();
            assert_eq!(parse_line(&line), Some(want.clone()), "{line}");
            assert_eq!(want, f);
        }
    }

    fn manifest() -> Manifest {
        Manifest {
            family: "test".into(),
            axes: vec![
                ("speed".into(), "1".into()),
                ("step_length".into(), "0.5:0.6:0.1".into()),
            ],
            settings: serde_json::json!({}),
            measures: vec!["cost".into()],
            joints: vec!["j".into()],
            shard: "0/1".into(),
        }
    }

    /// A row without a gait (a solver failure, an infeasible cell) is complete; a row whose gait
    /// is missing is not, and a torn row is dropped.
    #[test]
    fn complete_cells_are_rows_with_their_gaits_or_rows_without_one() {
        let dir = std::env::temp_dir().join(format!("gaitgen-store-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let m = manifest();
        std::fs::write(dir.join("atlas.json"), serde_json::to_string(&m).unwrap()).unwrap();
        let header = csv_line(&m.header()).unwrap();
        let failed = "0,1,0.5,not_converged,QP solver failure,,0,3,1.0,false,,,,\n";
        let solved = "1,1,0.6,converged,,2.5,4,4,1.0,true,1e-7,1e-12,3e-4,knee <= 0\n";
        std::fs::write(
            dir.join("atlas.csv"),
            header.clone() + failed + solved + "2,1,",
        )
        .unwrap();
        let table = read_table(&dir).unwrap();
        assert_eq!(
            table.rows.len(),
            1,
            "the solved row has no gait: incomplete"
        );
        assert_eq!(table.rows[0].status, Status::NotConverged);
        assert_eq!(table.rows[0].measures, vec![None]);
        let gait = r#"{"cell":1,"half_period":0.2,"coefficients":[[0.0,1.0]]}"#;
        std::fs::write(dir.join("gaits.jsonl"), format!("{gait}\n")).unwrap();
        let table = read_table(&dir).unwrap();
        assert_eq!(table.rows.len(), 2);
        assert_eq!(table.rows[1].measures, vec![Some(2.5)]);
        let out = dir.join("merged");
        assert_eq!(merge(std::slice::from_ref(&dir), &out).unwrap(), 2);
        std::fs::remove_dir_all(&dir).ok();
    }
}
