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
        let (labels, time, columns) = table(path, lines, text.len(), '\t', Fields::Blanks)?;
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
        let (labels, time, columns) = table(path, lines, text.len(), ',', Fields::Commas)?;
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
/// `sep`, `time` first), the rest the rows (numbers separated as `fields` says); `text_len` is
/// the file's length, to size the columns. The labels after `time`, the times and the columns.
#[allow(clippy::type_complexity)]
fn table<'a>(
    path: &Path,
    mut lines: impl Iterator<Item = (usize, &'a str)>,
    text_len: usize,
    sep: char,
    fields: Fields,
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
    let (time, columns) = rows(lines, text_len, &labels, fields).map_err(|(n, m)| err(n, m))?;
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

/// How a row's numbers are separated.
#[derive(Clone, Copy, PartialEq)]
enum Fields {
    /// By runs of spaces and tabs (a Storage file).
    Blanks,
    /// By one comma, with blanks around it (a CSV joint log).
    Commas,
}

/// Reads the rows after the labels: the times and each column's values (sized for a file of
/// `text_len` bytes).
#[allow(clippy::type_complexity)]
fn rows<'a>(
    lines: impl Iterator<Item = (usize, &'a str)>,
    text_len: usize,
    labels: &[String],
    fields: Fields,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), LineError> {
    let mut time: Vec<f64> = Vec::new();
    let mut columns = vec![Vec::new(); labels.len() - 1];
    let mut row = Vec::with_capacity(labels.len());
    for (n, line) in lines.filter(|(_, l)| !l.trim().is_empty()) {
        numbers(line, fields, &mut row).map_err(|(k, field)| match labels.get(k) {
            Some(label) => (n, format!("column `{label}`: `{field}` is not a number")),
            None => (n, format!("more values than the {} labels", labels.len())),
        })?;
        if row.len() != labels.len() {
            let why = format!(
                "{} values where the labels name {}",
                row.len(),
                labels.len()
            );
            return Err((n, why));
        }
        if let Some(k) = row.iter().position(|v| !v.is_finite()) {
            return Err((
                n,
                format!("column `{}`: {} is not finite", labels[k], row[k]),
            ));
        }
        if time.last().is_some_and(|&t| row[0] <= t) {
            return Err((n, format!("time {} s does not increase", row[0])));
        }
        if time.is_empty() {
            // Room for as many rows as the text holds lines like the first.
            let rows = text_len / (line.len() + 1) + 1;
            time.reserve(rows);
            columns.iter_mut().for_each(|c| c.reserve(rows));
        }
        time.push(row[0]);
        for (column, &v) in columns.iter_mut().zip(&row[1..]) {
            column.push(v);
        }
    }
    Ok((time, columns))
}

/// Reads a row's numbers into `row`, each parsed where it starts (a trial's rows are most of its
/// bytes, so they are read once, not split and then parsed). A field that is not a number is
/// `Err` with its index and text.
fn numbers<'a>(line: &'a str, fields: Fields, row: &mut Vec<f64>) -> Result<(), (usize, &'a str)> {
    let bytes = line.as_bytes();
    let blank = |b: u8| b == b' ' || b == b'\t' || b == b'\r';
    let skip_blanks = |mut at: usize| {
        while at < bytes.len() && blank(bytes[at]) {
            at += 1;
        }
        at
    };
    // The text of the field that starts at `at`, to name it in a message.
    let field = |at: usize| {
        let end = bytes[at..]
            .iter()
            .position(|&b| {
                if fields == Fields::Commas {
                    b == b','
                } else {
                    blank(b)
                }
            })
            .map_or(bytes.len(), |k| at + k);
        line[at..end].trim()
    };
    row.clear();
    let mut at = skip_blanks(0);
    if at == bytes.len() {
        return Ok(());
    }
    // Each field: a number, then the line's end or a separator (after a comma, a field must
    // follow: a trailing comma is an empty field, which is not a number).
    loop {
        let Ok((v, used)) = fast_float2::parse_partial::<f64, _>(&bytes[at..]) else {
            return Err((row.len(), field(at)));
        };
        let end = skip_blanks(at + used);
        let next = match (fields, bytes.get(end)) {
            (_, None) => None,
            (Fields::Commas, Some(b',')) => Some(skip_blanks(end + 1)),
            (Fields::Blanks, Some(_)) if end > at + used => Some(end),
            _ => return Err((row.len(), field(at))),
        };
        row.push(v);
        match next {
            Some(n) => at = n,
            None => return Ok(()),
        }
    }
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

    #[test]
    fn a_row_reads_as_the_standard_parser_reads_each_field() {
        // Written shortest (zmij), with exponents, signs, leading and trailing points, subnormal
        // and huge: the value must be the correctly rounded one, bit for bit.
        let mut fields: Vec<String> = [
            "0",
            "-0",
            "+3",
            ".5",
            "5.",
            "1e-300",
            "4.9e-324",
            "1.7976931348623157e308",
        ]
        .map(String::from)
        .to_vec();
        let mut x = 0.123_456_789_f64;
        for _ in 0..2000 {
            x = (x * 7919.0 + 0.5).fract();
            let v = (x - 0.5) * 10f64.powi((x * 40.0) as i32 - 20);
            fields.push(zmij::Buffer::new().format(v).to_string());
            fields.push(format!("{v:.9}"));
            fields.push(format!("{v:e}"));
        }
        let mut row = Vec::new();
        for (fields_of, sep) in [(Fields::Blanks, " \t "), (Fields::Commas, " , ")] {
            numbers(&fields.join(sep), fields_of, &mut row).unwrap();
            let want: Vec<f64> = fields.iter().map(|f| f.parse().unwrap()).collect();
            assert_eq!(row.len(), want.len());
            for (got, want) in row.iter().zip(&want) {
                assert_eq!(got.to_bits(), want.to_bits());
            }
        }
    }

    #[test]
    fn a_field_that_is_not_a_number_is_named_whole() {
        let mut row = Vec::new();
        let mut bad = |line: &'static str, fields| numbers(line, fields, &mut row).unwrap_err();
        assert_eq!(bad("1\t12.5x\t3", Fields::Blanks), (1, "12.5x"));
        assert_eq!(bad("1\t-\t3", Fields::Blanks), (1, "-"));
        assert_eq!(bad("1, 1.5 x ,2", Fields::Commas), (1, "1.5 x"));
        assert_eq!(bad("1,,2", Fields::Commas), (1, ""));
        assert_eq!(bad("1,2,", Fields::Commas), (2, ""));
        assert_eq!(bad("1 2", Fields::Commas), (0, "1 2"));
        numbers(" 1\t 2 \r", Fields::Blanks, &mut row).unwrap();
        assert_eq!(row, [1.0, 2.0]);
        let text = GOOD.replace("\t-4\n", "\t-4\t7\n");
        let err = Storage::parse(Path::new("walk.mot"), &text).unwrap_err();
        assert_eq!(
            err.to_string(),
            "walk.mot:9: 4 values where the labels name 3"
        );
    }
}
