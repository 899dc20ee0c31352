//! A trial's files as read, before they meet a model: the motion and the external loads.
//!
//! - The motion is an OpenSim Storage file (`.mot`, `.sto`), or a **joint log** (`.csv`): a
//!   line of labels, `time` first, then a row per frame, every column a coordinate by its name
//!   (SI units, angles in radians), except the wrench columns.
//! - A joint log's **wrench columns** are, per named frame `F` of the model, the six columns
//!   `F_fx, F_fy, F_fz, F_tx, F_ty, F_tz`: the force the body carrying `F` receives from outside
//!   (N) and its moment about `F`'s origin (N m), both in `F`'s axes, as a six-axis
//!   force-torque sensor at `F` reports them (a robot's foot sensor; a plate under the foot, its
//!   wrench moved to the frame).
//! - An ExternalLoads file names the bodies its plates push on and its ground-reaction Storage
//!   file ([`super::loads`]).

use super::loads::{ExternalForce, ExternalLoads, ForceSamples};
use super::storage::Storage;
use super::TrialError;
use std::path::{Path, PathBuf};

/// The suffixes of a frame's wrench columns in a joint log: force, then moment.
pub const WRENCH_COLUMNS: [&str; 6] = ["_fx", "_fy", "_fz", "_tx", "_ty", "_tz"];

/// External forces sampled on one time base (one ground-reaction file, or a joint log).
#[derive(Clone, Debug, PartialEq)]
pub struct LoadSamples {
    /// The file they come from (for messages).
    pub path: PathBuf,
    /// The sample times (s).
    pub time: Vec<f64>,
    /// The forces, each with a row per sample.
    pub forces: Vec<ForceSamples>,
}

/// A trial's files as read.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// The motion: a column per coordinate, by name.
    pub motion: Storage,
    /// The external loads.
    pub loads: Vec<LoadSamples>,
}

fn unreadable(path: &Path, e: std::io::Error) -> TrialError {
    TrialError {
        path: path.to_path_buf(),
        line: None,
        message: format!("cannot read it: {e}"),
    }
}

impl Recording {
    /// Reads the motion `motion` (a Storage file, or a joint log if its name ends in `.csv`) and
    /// the ExternalLoads file `loads` with its ground reactions (from `grf`, else from the file
    /// it names).
    pub fn read(
        motion: &Path,
        loads: Option<&Path>,
        grf: Option<&Path>,
    ) -> Result<Recording, TrialError> {
        let csv = motion
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
        let mut recording = if csv {
            let text = std::fs::read_to_string(motion).map_err(|e| unreadable(motion, e))?;
            joint_log(Storage::parse_csv(motion, &text)?)?
        } else {
            Recording {
                motion: Storage::read(motion)?,
                loads: Vec::new(),
            }
        };
        if let Some(path) = loads {
            recording.loads.push(external(path, grf)?);
        }
        Ok(recording)
    }
}

/// A joint log's table split into the coordinates and the wrenches of its frames.
fn joint_log(mut table: Storage) -> Result<Recording, TrialError> {
    let frames: Vec<String> = table
        .labels
        .iter()
        .filter_map(|l| l.strip_suffix(WRENCH_COLUMNS[0]))
        .map(str::to_string)
        .collect();
    let mut forces = Vec::new();
    for frame in frames {
        let mut six = Vec::with_capacity(6);
        for suffix in WRENCH_COLUMNS {
            let label = format!("{frame}{suffix}");
            let Some(k) = table.labels.iter().position(|l| *l == label) else {
                return Err(TrialError {
                    path: table.path.clone(),
                    line: None,
                    message: format!(
                        "`{frame}_fx` starts the wrench of frame `{frame}`, which has no column \
                         `{label}` (a wrench is {})",
                        WRENCH_COLUMNS.map(|s| format!("{frame}{s}")).join(", ")
                    ),
                });
            };
            table.labels.remove(k);
            six.push(table.columns.remove(k));
        }
        let rows = (0..table.time.len())
            .map(|i| {
                let at = |c: usize| [six[c][i], six[c + 1][i], six[c + 2][i]];
                [at(0), [0.0; 3], at(3)]
            })
            .collect();
        forces.push(ForceSamples {
            force: ExternalForce {
                name: frame.clone(),
                body: frame.clone(),
                force_frame: frame.clone(),
                point_frame: frame.clone(),
                force: format!("{frame}_f"),
                point: String::new(),
                torque: format!("{frame}_t"),
            },
            rows,
        });
    }
    let loads = if forces.is_empty() {
        Vec::new()
    } else {
        vec![LoadSamples {
            path: table.path.clone(),
            time: table.time.clone(),
            forces,
        }]
    };
    Ok(Recording {
        motion: table,
        loads,
    })
}

/// The external forces of the ExternalLoads file `path` (ground reactions from `grf`, else from
/// its `<datafile>`).
fn external(path: &Path, grf: Option<&Path>) -> Result<LoadSamples, TrialError> {
    let loads = ExternalLoads::read(path)?;
    let grf_path = match (grf, &loads.datafile) {
        (Some(g), _) => g.to_path_buf(),
        (None, Some(d)) => d.clone(),
        (None, None) => {
            return Err(TrialError {
                path: path.to_path_buf(),
                line: None,
                message: "no <datafile>: give the ground reactions' file".into(),
            })
        }
    };
    let grf = Storage::read(&grf_path)?;
    let forces = loads
        .forces
        .iter()
        .map(|f| ForceSamples::of(f, &grf))
        .collect::<Result<_, _>>()?;
    Ok(LoadSamples {
        path: grf_path,
        time: grf.time,
        forces,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_joint_logs_wrench_columns_become_a_load_on_their_frame() {
        let text =
            "# a robot's log\ntime,hip,foot_fx,foot_fy,foot_fz,foot_tx,foot_ty,foot_tz,knee\n\
                    0,0.1,1,2,3,4,5,6,0.2\n0.01,0.15,1.5,2,3,4,5,6.5,0.25\n";
        let log = Storage::parse_csv(Path::new("log.csv"), text).unwrap();
        let rec = joint_log(log).unwrap();
        assert_eq!(rec.motion.labels, ["hip", "knee"]);
        assert_eq!(rec.motion.column("knee"), Some(&[0.2, 0.25][..]));
        assert!(!rec.motion.in_degrees);
        let load = &rec.loads[0];
        assert_eq!(load.time, [0.0, 0.01]);
        let f = &load.forces[0];
        assert_eq!(
            (f.force.body.as_str(), f.force.force_frame.as_str()),
            ("foot", "foot")
        );
        assert_eq!(f.rows[1], [[1.5, 2.0, 3.0], [0.0; 3], [4.0, 5.0, 6.5]]);
    }

    #[test]
    fn a_broken_joint_log_names_the_file_line_and_column() {
        let bad = |text: &str| {
            let log = Storage::parse_csv(Path::new("log.csv"), text)?;
            joint_log(log).map(|_| ())
        };
        let err = |text: &str| bad(text).unwrap_err().to_string();
        assert_eq!(
            err("time,hip\n0,0.1\n0.01,x\n"),
            "log.csv:3: column `hip`: `x` is not a number"
        );
        assert_eq!(
            err("t,hip\n0,1\n"),
            "log.csv:1: the first column is `t`, not `time`"
        );
        assert_eq!(
            err("time,hip\n0,1\n0,2\n"),
            "log.csv:3: time 0 s does not increase"
        );
        assert!(err("time,foot_fx,foot_fy\n0,1,2\n").contains("has no column `foot_fz`"));
    }
}
