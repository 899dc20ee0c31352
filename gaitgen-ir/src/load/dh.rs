//! Denavit-Hartenberg tables in TOML.
//!
//! ```toml
//! name = "biped4"
//! convention = "standard"        # eq 2 of the paper; or "modified" (Craig)
//! gravity = [0.0, -9.81, 0.0]    # in the base frame, m/s^2
//! base = "stance_foot"           # optional name of the base frame (default "base")
//!
//! [[link]]
//! name = "stance_leg"            # name of DH frame i
//! joint = "stance_ankle"         # optional joint name (default "<name>_joint")
//! type = "revolute"              # or "prismatic"
//! a = 0.9                        # m
//! alpha = 0.0                    # rad
//! d = 0.0                        # m
//! theta = 0.0                    # rad, offset added to q for a revolute joint
//! mass = 13.9                    # kg
//! com = [-0.2934, 0.0, 0.0]      # centre of mass in DH frame i, m
//! inertia = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]  # optional, about the com
//! lower = -3.14159               # optional limits, as a URDF <limit>: rad or m,
//! upper = 3.14159                #   N m or N, rad/s or m/s; absent ones are unbounded
//! effort = 1000.0
//! velocity = 20.0
//! ```
//!
//! Standard DH: `A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`, joint `i` about `z_{i-1}`, frame
//! `i` at the distal end of link `i`. Row `i` becomes a body turning with joint `i` (named
//! `<name>_axis`) and a fixed frame `<name>` at `Tz(d) Tx(a) Rx(alpha)` on it.
//! Modified DH: `A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)`, row `i` holding
//! `alpha_{i-1}` and `a_{i-1}`; frame `i` sits on joint `i` and is the body frame.

use crate::error::{ensure, Error, Result};
use crate::ir::{Inertia, Pose, RawJoint, RawJointKind, RawLimits, RawLink, RawModel};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    name: Option<String>,
    convention: Option<String>,
    gravity: Option<[f64; 3]>,
    base: Option<String>,
    #[serde(default)]
    link: Vec<Row>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Row {
    name: Option<String>,
    joint: Option<String>,
    #[serde(rename = "type")]
    kind: Option<String>,
    a: Option<f64>,
    alpha: Option<f64>,
    d: Option<f64>,
    theta: Option<f64>,
    mass: Option<f64>,
    com: Option<[f64; 3]>,
    inertia: Option<[[f64; 3]; 3]>,
    /// Optional joint limits, as a URDF `<limit>`: `lower`, `upper` (rad or m), `effort`
    /// (N m or N), `velocity` (rad/s or m/s); absent ones are unbounded.
    lower: Option<f64>,
    upper: Option<f64>,
    effort: Option<f64>,
    velocity: Option<f64>,
}

/// Parses a DH table.
pub fn parse(text: &str) -> Result<RawModel> {
    let table: Table =
        toml::from_str(text).map_err(|e| Error::new(format!("invalid DH table: {e}")))?;
    let modified = match table.convention.as_deref() {
        None | Some("standard") => false,
        Some("modified") => true,
        Some(other) => {
            return Err(Error::new(format!(
                "unknown DH convention `{other}` (expected \"standard\" or \"modified\")"
            )))
        }
    };
    ensure!(!table.link.is_empty(), "the DH table has no [[link]] rows");
    let base = table.base.clone().unwrap_or_else(|| "base".to_string());
    let mut model = RawModel {
        name: table.name.clone().unwrap_or_else(|| "model".to_string()),
        links: vec![RawLink {
            name: base.clone(),
            inertia: Inertia::ZERO,
            frame: true,
        }],
        joints: Vec::new(),
        gravity: table.gravity,
    };
    let mut parent = base;
    for (i, row) in table.link.iter().enumerate() {
        let link = Checked::new(i + 1, row)?;
        let name = link.name.clone();
        link.push(&mut model, &parent, modified);
        parent = name;
    }
    Ok(model)
}

/// A row's columns, checked.
struct Checked {
    name: String,
    joint: String,
    kind: RawJointKind,
    /// `a`, `alpha`, `d`, `theta`.
    dh: [f64; 4],
    inertia: Inertia,
    limits: RawLimits,
}

impl Checked {
    /// Row `n` (from 1): every required column present and finite, a known joint type.
    fn new(n: usize, row: &Row) -> Result<Checked> {
        let name = row
            .name
            .clone()
            .ok_or_else(|| Error::new(format!("DH row {n}: missing column `name`")))?;
        let what = format!("DH row {n} (`{name}`)");
        let col = |v: Option<f64>, c: &str| {
            v.ok_or_else(|| Error::new(format!("{what}: missing column `{c}`")))
                .and_then(|x| {
                    if x.is_finite() {
                        Ok(x)
                    } else {
                        Err(Error::new(format!("{what}: `{c}` = {x} is not finite")))
                    }
                })
        };
        let dh = [
            col(row.a, "a")?,
            col(row.alpha, "alpha")?,
            col(row.d, "d")?,
            col(row.theta, "theta")?,
        ];
        let mass = col(row.mass, "mass")?;
        let com = row
            .com
            .ok_or_else(|| Error::new(format!("{what}: missing column `com`")))?;
        let kind = match row.kind.as_deref() {
            Some("revolute") => RawJointKind::Revolute,
            Some("prismatic") => RawJointKind::Prismatic,
            Some(other) => {
                return Err(Error::new(format!(
                    "{what}: unknown joint type `{other}` (expected \"revolute\" or \"prismatic\")"
                )))
            }
            None => return Err(Error::new(format!("{what}: missing column `type`"))),
        };
        Ok(Checked {
            joint: row.joint.clone().unwrap_or_else(|| format!("{name}_joint")),
            name,
            kind,
            dh,
            inertia: Inertia {
                mass,
                com,
                inertia: row.inertia.unwrap_or([[0.0; 3]; 3]),
            },
            limits: RawLimits {
                lower: row.lower,
                upper: row.upper,
                effort: row.effort,
                velocity: row.velocity,
            },
        })
    }

    /// The row's link and joint on `parent`: modified DH, one joint at
    /// `Rx(alpha) Tx(a) Rz(theta) Tz(d)`; standard DH, the joint at its axis (`Rz(theta)`, and
    /// `Tz(d)` for a prismatic one) with the rest of the transform as a fixed joint to the link.
    fn push(self, model: &mut RawModel, parent: &str, modified: bool) {
        let [a, alpha, d, theta] = self.dh;
        let rz = Pose::rot_axis(2, theta);
        let tz = Pose::translation([0.0, 0.0, d]);
        let tx = Pose::translation([a, 0.0, 0.0]);
        let rx = Pose::rot_axis(0, alpha);
        let z = [0.0, 0.0, 1.0];
        let joint = |name: String, kind, parent: &str, child: &str, origin, limits| RawJoint {
            name,
            kind,
            parent: parent.to_string(),
            child: child.to_string(),
            origin,
            axis: z,
            coupling: None,
            limits,
            default: 0.0,
        };
        let name = self.name.clone();
        if modified {
            let origin = rx.then(&tx).then(&rz).then(&tz);
            model.joints.push(joint(
                self.joint,
                self.kind,
                parent,
                &name,
                origin,
                self.limits,
            ));
        } else {
            let axis_link = format!("{name}_axis");
            let (origin, rest) = if self.kind == RawJointKind::Revolute {
                (rz, tz.then(&tx).then(&rx))
            } else {
                (rz.then(&tz), tx.then(&rx))
            };
            model.joints.push(joint(
                self.joint,
                self.kind,
                parent,
                &axis_link,
                origin,
                self.limits,
            ));
            let fixed = RawJointKind::Fixed;
            let dh = format!("{name}_dh");
            model.joints.push(joint(
                dh,
                fixed,
                &axis_link,
                &name,
                rest,
                RawLimits::default(),
            ));
            model.links.push(RawLink {
                name: axis_link,
                inertia: Inertia::ZERO,
                frame: true,
            });
        }
        model.links.push(RawLink {
            name,
            inertia: self.inertia,
            frame: true,
        });
    }
}
