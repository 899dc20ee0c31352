//! OpenSim's ExternalLoads files: each `ExternalForce` names the body it is applied to, the frames
//! its force and point are expressed in, and the column prefixes of its force (`..._v`), point
//! (`..._p`) and torque (`..._`) in the ground-reaction Storage file (`<datafile>`).

use super::storage::Storage;
use super::TrialError;
use std::path::{Path, PathBuf};

/// One external force of an ExternalLoads file.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalForce {
    /// Its name.
    pub name: String,
    /// The body it pushes on.
    pub body: String,
    /// The frame its force (and torque) are expressed in (`ground`, or a body).
    pub force_frame: String,
    /// The frame its point is expressed in.
    pub point_frame: String,
    /// Column prefixes: force `{force}x`, `{force}y`, `{force}z`; the same for point and torque.
    pub force: String,
    /// See `force`.
    pub point: String,
    /// See `force`; empty when the file gives no torque.
    pub torque: String,
}

/// An ExternalLoads file.
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalLoads {
    /// Its enabled forces.
    pub forces: Vec<ExternalForce>,
    /// The ground-reaction Storage file it names (`<datafile>`), relative to its own folder.
    pub datafile: Option<PathBuf>,
}

fn element<'a, 'i>(n: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    n.children()
        .find(|c| c.is_element() && c.tag_name().name() == tag)
}

fn text<'a>(n: roxmltree::Node<'a, '_>, tag: &str) -> &'a str {
    element(n, tag).and_then(|e| e.text()).unwrap_or("").trim()
}

impl ExternalLoads {
    /// Reads an ExternalLoads file.
    pub fn read(path: &Path) -> Result<ExternalLoads, TrialError> {
        let err = |line: Option<usize>, message: String| TrialError {
            path: path.to_path_buf(),
            line,
            message,
        };
        let xml =
            std::fs::read_to_string(path).map_err(|e| err(None, format!("cannot read it: {e}")))?;
        let doc = roxmltree::Document::parse(&xml)
            .map_err(|e| err(None, format!("malformed XML: {e}")))?;
        let line = |n: roxmltree::Node| Some(doc.text_pos_at(n.range().start).row as usize);
        let loads = doc
            .descendants()
            .find(|n| n.has_tag_name("ExternalLoads"))
            .ok_or_else(|| err(None, "no <ExternalLoads> element".into()))?;
        let mut forces = Vec::new();
        let objects = element(loads, "objects");
        for f in objects
            .iter()
            .flat_map(|o| o.children())
            .filter(|c| c.is_element())
        {
            if f.tag_name().name() != "ExternalForce" {
                return Err(err(
                    line(f),
                    format!("<{}> is not an ExternalForce", f.tag_name().name()),
                ));
            }
            let disabled = text(f, "isDisabled") == "true" || text(f, "appliesForce") == "false";
            if disabled {
                continue;
            }
            let name = f.attribute("name").unwrap_or("").to_string();
            let required = |tag: &str| {
                let v = text(f, tag);
                if v.is_empty() {
                    Err(err(line(f), format!("ExternalForce `{name}`: no <{tag}>")))
                } else {
                    Ok(v.to_string())
                }
            };
            forces.push(ExternalForce {
                body: required("applied_to_body")?,
                force_frame: required("force_expressed_in_body")?,
                point_frame: required("point_expressed_in_body")?,
                force: required("force_identifier")?,
                point: required("point_identifier")?,
                torque: text(f, "torque_identifier").to_string(),
                name,
            });
        }
        let datafile = Some(text(loads, "datafile"))
            .filter(|d| !d.is_empty() && *d != "Unassigned")
            .map(|d| path.parent().unwrap_or(Path::new("")).join(d));
        Ok(ExternalLoads { forces, datafile })
    }
}

/// One force's samples from a ground-reaction file: per row, force, point and torque in their
/// frames.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceSamples {
    /// The force's description.
    pub force: ExternalForce,
    /// Per row: force (N), point (m), torque (N m); the torque zero where the file has none.
    pub rows: Vec<[[f64; 3]; 3]>,
}

impl ForceSamples {
    /// The columns of `force` in `grf`; an error names the first column missing.
    pub fn of(force: &ExternalForce, grf: &Storage) -> Result<ForceSamples, TrialError> {
        let triple = |prefix: &str, optional: bool| -> Result<Vec<[f64; 3]>, TrialError> {
            let n = grf.time.len();
            if optional && prefix.is_empty() {
                return Ok(vec![[0.0; 3]; n]);
            }
            let cols = ["x", "y", "z"].map(|axis| grf.required(&format!("{prefix}{axis}")));
            let [x, y, z] = cols;
            let (x, y, z) = (x?, y?, z?);
            Ok((0..n).map(|i| [x[i], y[i], z[i]]).collect())
        };
        let (f, p, m) = (
            triple(&force.force, false)?,
            triple(&force.point, false)?,
            triple(&force.torque, true)?,
        );
        Ok(ForceSamples {
            force: force.clone(),
            rows: (0..f.len()).map(|i| [f[i], p[i], m[i]]).collect(),
        })
    }
}
