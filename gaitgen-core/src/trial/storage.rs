//! OpenSim Storage files (`.mot`, `.sto`): a header ending in `endheader` (with `inDegrees=yes`
//! or `no` among its `key=value` lines), a line of tab-separated column labels, `time` first,
//! then one row of numbers per frame.

use super::TrialError;
use std::path::{Path, PathBuf};

/// A Storage file's table.
#[derive(Clone, Debug, PartialEq)]
pub struct Storage {
    /// The file it was read from.
    pub path: PathBuf,
    /// The column labels after `time`.
    pub labels: Vec<String>,
    /// The time of each row (s), strictly increasing.
    pub time: Vec<f64>,
    /// Per column (in `labels`' order), its value at each row.
    pub columns: Vec<Vec<f64>>,
    /// Whether the header says the angles are in degrees (`inDegrees=yes`).
    pub in_degrees: bool,
}

impl Storage {
    /// Reads a Storage file; an error names the file, the line and the column at fault.
    pub fn read(path: &Path) -> Result<Storage, TrialError> {
        let text = std::fs::read_to_string(path).map_err(|e| TrialError {
            path: path.to_path_buf(),
            line: None,
            message: format!("cannot read it: {e}"),
        })?;
        Storage::parse(path, &text)
    }

    /// Parses the text of a Storage file read from `path`.
    pub fn parse(path: &Path, text: &str) -> Result<Storage, TrialError> {
        let err = |line: usize, message: String| TrialError {
            path: path.to_path_buf(),
            line: Some(line),
            message,
        };
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
        let in_degrees = header(&mut lines).map_err(|(n, m)| err(n, m))?;
        let (labels, time, columns) = table(path, lines, '\t', str::split_ascii_whitespace)?;
        Ok(Storage {
            path: path.to_path_buf(),
            labels,
            time,
            columns,
            in_degrees,
        })
    }

    /// Parses a comma-separated table read from `path`: a line of labels, `time` first, then a
    /// row of numbers per frame, in SI units (angles in radians). Lines starting with `#` are
    /// comments.
    pub fn parse_csv(path: &Path, text: &str) -> Result<Storage, TrialError> {
        let lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l))
            .filter(|(_, l)| !l.trim_start().starts_with('#'));
        let (labels, time, columns) = table(path, lines, ',', comma_separated)?;
        Ok(Storage {
            path: path.to_path_buf(),
            labels,
            time,
            columns,
            in_degrees: false,
        })
    }

    /// The column labelled `label`.
    pub fn column(&self, label: &str) -> Option<&[f64]> {
        let k = self.labels.iter().position(|l| l == label)?;
        Some(&self.columns[k])
    }

    /// The column labelled `label`, or an error naming the file and the column.
    pub fn required(&self, label: &str) -> Result<&[f64], TrialError> {
        self.column(label).ok_or_else(|| TrialError {
            path: self.path.clone(),
            line: None,
            message: format!("no column `{label}`"),
        })
    }
}

/// The table after a header: the first line that is not blank holds the labels (separated by
/// `sep`, `time` first), the rest the rows (fields split by `split`). The labels after `time`,
/// the times and the columns.
#[allow(clippy::type_complexity)]
fn table<'a, F: Iterator<Item = &'a str>>(
    path: &Path,
    mut lines: impl Iterator<Item = (usize, &'a str)>,
    sep: char,
    split: impl Fn(&'a str) -> F,
) -> Result<(Vec<String>, Vec<f64>, Vec<Vec<f64>>), TrialError> {
    let err = |line: usize, message: String| TrialError {
        path: path.to_path_buf(),
        line: Some(line),
        message,
    };
    let (n, labels) = lines
        .by_ref()
        .find(|(_, l)| !l.trim().is_empty())
        .ok_or_else(|| err(1, "no line of column labels".into()))?;
    let labels: Vec<String> = labels.split(sep).map(|s| s.trim().to_string()).collect();
    if labels.first().map(String::as_str) != Some("time") {
        return Err(err(
            n,
            format!("the first column is `{}`, not `time`", labels[0]),
        ));
    }
    let (time, columns) = rows(lines, &labels, split).map_err(|(n, m)| err(n, m))?;
    if time.is_empty() {
        return Err(err(n, "no rows after the column labels".into()));
    }
    Ok((labels[1..].to_vec(), time, columns))
}

/// A line number and what is wrong there.
type LineError = (usize, String);

/// Reads the header up to `endheader`: whether the angles are in degrees.
fn header<'a>(lines: &mut impl Iterator<Item = (usize, &'a str)>) -> Result<bool, LineError> {
    let mut in_degrees = None;
    for (n, line) in lines.by_ref() {
        let line = line.trim();
        if line == "endheader" {
            return in_degrees.ok_or_else(|| {
                let why = "the header does not say inDegrees=yes or inDegrees=no: the angles' \
                           unit is unknown";
                (1, why.to_string())
            });
        }
        if let Some(v) = line.strip_prefix("inDegrees=") {
            in_degrees = Some(match v.trim() {
                "yes" => true,
                "no" => false,
                other => return Err((n, format!("inDegrees is `{other}`, not yes or no"))),
            });
        }
    }
    Err((1, "no `endheader` line: not an OpenSim Storage file".into()))
}

fn comma_separated(line: &str) -> impl Iterator<Item = &str> {
    line.split(',').map(str::trim)
}

/// Reads the rows after the labels: the times and each column's values.
#[allow(clippy::type_complexity)]
fn rows<'a, F: Iterator<Item = &'a str>>(
    lines: impl Iterator<Item = (usize, &'a str)>,
    labels: &[String],
    split: impl Fn(&'a str) -> F,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), LineError> {
    let mut time: Vec<f64> = Vec::new();
    let mut columns = vec![Vec::new(); labels.len() - 1];
    for (n, line) in lines.filter(|(_, l)| !l.trim().is_empty()) {
        let mut count = 0;
        for (k, field) in split(line).enumerate() {
            count = k + 1;
            let Some(label) = labels.get(k) else { continue };
            let v: f64 = field
                .parse()
                .map_err(|_| (n, format!("column `{label}`: `{field}` is not a number")))?;
            if !v.is_finite() {
                return Err((n, format!("column `{label}`: {v} is not finite")));
            }
            if k > 0 {
                columns[k - 1].push(v);
            } else if time.last().is_some_and(|&t| v <= t) {
                return Err((n, format!("time {v} s does not increase")));
            } else {
                time.push(v);
            }
        }
        if count != labels.len() {
            let why = format!("{count} values where the labels name {}", labels.len());
            return Err((n, why));
        }
    }
    Ok((time, columns))
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "walk.mot\nversion=1\nnRows=2\nnColumns=3\ninDegrees=yes\nendheader\n\
                        time\tknee\thip\n0\t10\t-5\n0.01\t12.5\t-4\n";

    #[test]
    fn a_storage_file_reads() {
        let s = Storage::parse(Path::new("walk.mot"), GOOD).unwrap();
        assert!(s.in_degrees);
        assert_eq!(s.labels, ["knee", "hip"]);
        assert_eq!(s.time, [0.0, 0.01]);
        assert_eq!(s.column("knee"), Some(&[10.0, 12.5][..]));
        assert!(s
            .required("ankle")
            .unwrap_err()
            .to_string()
            .contains("no column `ankle`"));
    }

    #[test]
    fn bad_files_name_the_line_and_column() {
        let path = Path::new("walk.mot");
        let bad = |text: &str| Storage::parse(path, text).unwrap_err().to_string();
        let nan = GOOD.replace("12.5", "NaN");
        assert_eq!(bad(&nan), "walk.mot:9: column `knee`: NaN is not finite");
        let word = GOOD.replace("12.5", "x");
        assert_eq!(bad(&word), "walk.mot:9: column `knee`: `x` is not a number");
        let back = GOOD.replace("0.01", "0");
        assert_eq!(bad(&back), "walk.mot:9: time 0 s does not increase");
        let short = GOOD.replace("\t-4", "");
        assert_eq!(bad(&short), "walk.mot:9: 2 values where the labels name 3");
        let unit = GOOD.replace("inDegrees=yes\n", "");
        assert!(
            bad(&unit).contains("does not say inDegrees"),
            "{}",
            bad(&unit)
        );
        let degrees = GOOD.replace("inDegrees=yes", "inDegrees=maybe");
        assert_eq!(
            bad(&degrees),
            "walk.mot:5: inDegrees is `maybe`, not yes or no"
        );
    }
}
