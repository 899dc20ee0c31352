//! OpenSim joints as chains of one-coordinate steps.
//!
//! A joint places its child frame `M` on its parent frame `F` (each a body, or an offset frame
//! `PhysicalOffsetFrame` on one: a translation and an orientation, body-fixed X-Y-Z angles).
//! `X_F_M` is, by type:
//! - `CustomJoint`: its `SpatialTransform`: the translations `sum f_i(q) t_i` along the three
//!   translation axes, in `F`, then the rotations by `f_1`, `f_2`, `f_3` about the three rotation
//!   axes in sequence, each about the axis in the frame the previous ones turned (body-fixed);
//! - `PinJoint`: a rotation about `z`; `SliderJoint`: a translation along `x`;
//!   `UniversalJoint`: rotations about `x` then `y`; `GimbalJoint`: about `x`, `y`, `z`;
//!   `PlanarJoint` (coordinates `rz tx ty`): translations along `x` and `y`, then a rotation
//!   about `z`; `WeldJoint`: none.
//!
//! Each step moves a link of its own (massless, not a named frame) on the one before; the child
//! body is fixed to the last at `X_M_child`. A step with a `Constant` function is a fixed offset;
//! one at zero is left out.
//!
//! Each coordinate is owned by one step: the first it drives with a linear function (else the
//! first it drives). That step carries the coordinate's name and range; the others follow the
//! coordinate through their functions (`JOINT/translation1`, ...).

use super::functions::{function, Function};
use super::xml::{numbers, vec3, Element, Within};
use crate::error::{ensure, Error, Result};
use crate::ir::{Coupling, Inertia, Pose, RawCoupling, RawJoint, RawJointKind, RawLimits, RawLink};
use std::fmt::Display;

/// One step of a joint's chain.
enum Step {
    /// A rotation about (translation along) `axis` by `f(q)` of the joint's coordinate `coordinate`.
    Motion {
        /// `translation1`, `rotation2`, ...: what the follower's name says.
        label: String,
        kind: RawJointKind,
        axis: [f64; 3],
        coordinate: usize,
        function: Coupling,
    },
    /// A fixed offset.
    Fixed(Pose),
}

/// A joint's coordinate.
struct Coordinate {
    name: String,
    range: [f64; 2],
    default: f64,
}

/// The chains of the model's joints, as raw links and joints.
pub struct Chains<'b> {
    bodies: &'b [String],
    links: Vec<RawLink>,
    joints: Vec<RawJoint>,
}

impl<'b> Chains<'b> {
    /// No joints yet, between the model's `bodies` (`ground` first).
    pub fn new(bodies: &'b [String]) -> Self {
        Chains {
            bodies,
            links: Vec::new(),
            joints: Vec::new(),
        }
    }

    /// The steps' links (to add to the model's) and every joint.
    pub fn finish(self) -> (Vec<RawLink>, Vec<RawJoint>) {
        (self.links, self.joints)
    }

    /// Adds the chain of the joint element `j`.
    pub fn add(&mut self, j: &Element) -> Result<()> {
        let what = *j;
        let (parent, x_parent_f) = self.frame(j, "socket_parent_frame")?;
        let (child, x_child_m) = self.frame(j, "socket_child_frame")?;
        let coordinates = coordinates(j)?;
        let steps = steps(j, &coordinates)?;
        let owners = owners(&steps, &coordinates, &what)?;
        let name = j.name();
        let mut link = parent;
        let mut origin = x_parent_f;
        for (s, step) in steps.into_iter().enumerate() {
            let (label, kind, axis, c, f) = match step {
                Step::Fixed(pose) => {
                    origin = origin.then(&pose);
                    continue;
                }
                Step::Motion {
                    label,
                    kind,
                    axis,
                    coordinate,
                    function,
                } => (label, kind, axis, coordinate, function),
            };
            let step_link = format!("{name}/{label}");
            self.links.push(RawLink {
                name: step_link.clone(),
                inertia: Inertia::ZERO,
                frame: false,
            });
            let coordinate = &coordinates[c];
            let owns = owners[c] == s;
            let identity = f == Coupling::IDENTITY;
            self.joints.push(RawJoint {
                name: if owns {
                    coordinate.name.clone()
                } else {
                    step_link.clone()
                },
                kind,
                parent: link,
                child: step_link.clone(),
                origin,
                axis,
                coupling: (!owns || !identity).then(|| RawCoupling {
                    follows: (!owns).then(|| coordinate.name.clone()),
                    function: f,
                    optional: false,
                }),
                limits: RawLimits {
                    lower: Some(coordinate.range[0]),
                    upper: Some(coordinate.range[1]),
                    ..RawLimits::default()
                },
                default: if owns { coordinate.default } else { 0.0 },
            });
            link = step_link;
            origin = Pose::IDENTITY;
        }
        self.joints.push(RawJoint {
            name: name.to_string(),
            kind: RawJointKind::Fixed,
            parent: link,
            child,
            origin: origin.then(&x_child_m.inverse()),
            axis: [1.0, 0.0, 0.0],
            coupling: None,
            limits: RawLimits::default(),
            default: 0.0,
        });
        Ok(())
    }

    /// The body a joint's socket `tag` names and the frame's pose in it: a body (`/bodyset/B`,
    /// `/ground`) at the identity, or one of the joint's `PhysicalOffsetFrame`s.
    fn frame(&self, j: &Element, tag: &str) -> Result<(String, Pose)> {
        let path = j.required(tag)?.text();
        let name = last(path);
        let offset = j
            .child("frames")
            .and_then(|f| f.elements().find(|e| e.name() == name));
        let Some(offset) = offset else {
            ensure!(
                self.bodies.iter().any(|b| b == name),
                "{}: <{tag}> `{path}` is neither a body nor one of the joint's frames",
                j
            );
            return Ok((name.to_string(), Pose::IDENTITY));
        };
        let body = last(offset.required("socket_parent")?.text());
        ensure!(
            self.bodies.iter().any(|b| b == body),
            "{}: frame `{name}` is attached to `{body}`, which is not a body (frames on frames \
             are not supported)",
            j
        );
        let pose = body_fixed_xyz(vec3(&offset, "orientation")?, vec3(&offset, "translation")?);
        Ok((body.to_string(), pose))
    }
}

/// The last component of a component path (`/bodyset/femur_r` -> `femur_r`).
fn last(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}

/// The pose of an OpenSim offset: body-fixed X-Y-Z rotations, then the translation.
fn body_fixed_xyz(angles: [f64; 3], translation: [f64; 3]) -> Pose {
    let r = Pose::rot_axis(0, angles[0])
        .then(&Pose::rot_axis(1, angles[1]))
        .then(&Pose::rot_axis(2, angles[2]));
    Pose {
        rot: r.rot,
        pos: translation,
    }
}

/// The joint's coordinates, in order.
fn coordinates(j: &Element) -> Result<Vec<Coordinate>> {
    let Some(list) = j.child("coordinates") else {
        return Ok(Vec::new());
    };
    list.elements()
        .map(|c| {
            ensure!(
                c.tag() == "Coordinate" && !c.name().is_empty(),
                "{}: <coordinates> holds named <Coordinate> elements",
                c
            );
            let range = match c.child("range") {
                Some(_) => {
                    let r = numbers(&c, "range", Some(2))?;
                    [r[0], r[1]]
                }
                None => [f64::NEG_INFINITY, f64::INFINITY],
            };
            let default = match c.child("default_value") {
                Some(_) => numbers(&c, "default_value", Some(1))?[0],
                None => 0.0,
            };
            Ok(Coordinate {
                name: c.name().to_string(),
                range,
                default,
            })
        })
        .collect()
}

/// The steps of a joint, by its type.
fn steps(j: &Element, coordinates: &[Coordinate]) -> Result<Vec<Step>> {
    let what = *j;
    let n = coordinates.len();
    let expect = |count: usize| {
        ensure!(
            n == count,
            "{what}: a {} has {count} coordinates, not {n}",
            j.tag()
        );
        Ok(())
    };
    let x = [1.0, 0.0, 0.0];
    let y = [0.0, 1.0, 0.0];
    let z = [0.0, 0.0, 1.0];
    let motion = |label: &str, kind, axis, coordinate| Step::Motion {
        label: label.to_string(),
        kind,
        axis,
        coordinate,
        function: Coupling::IDENTITY,
    };
    use RawJointKind::{Prismatic as T, Revolute as R};
    Ok(match j.tag() {
        "CustomJoint" => return spatial_transform(j, coordinates),
        "WeldJoint" => {
            expect(0)?;
            Vec::new()
        }
        "PinJoint" => {
            expect(1)?;
            vec![motion("rotation", R, z, 0)]
        }
        "SliderJoint" => {
            expect(1)?;
            vec![motion("translation", T, x, 0)]
        }
        "UniversalJoint" => {
            expect(2)?;
            vec![motion("rotation1", R, x, 0), motion("rotation2", R, y, 1)]
        }
        "GimbalJoint" => {
            expect(3)?;
            vec![
                motion("rotation1", R, x, 0),
                motion("rotation2", R, y, 1),
                motion("rotation3", R, z, 2),
            ]
        }
        "PlanarJoint" => {
            expect(3)?;
            vec![
                motion("translation1", T, x, 1),
                motion("translation2", T, y, 2),
                motion("rotation", R, z, 0),
            ]
        }
        "BallJoint" | "FreeJoint" | "EllipsoidJoint" | "ScapulothoracicJoint" => {
            return Err(Error::new(format!(
                "{what}: a {} is not a chain of one-coordinate rotations and translations in \
                 Simbody (its rotation is a quaternion or a surface): write it as a CustomJoint \
                 of three rotations and three translations",
                j.tag()
            )))
        }
        other => {
            return Err(Error::new(format!(
                "{what}: the joint type `{other}` is not supported"
            )))
        }
    })
}

/// A `CustomJoint`'s steps: its translation axes (in `F`), then its rotation axes in sequence.
fn spatial_transform(j: &Element, coordinates: &[Coordinate]) -> Result<Vec<Step>> {
    let st = j.required("SpatialTransform")?;
    let axes: Vec<Element> = st.elements().collect();
    let find = |label: &str| {
        axes.iter()
            .find(|a| a.name() == label)
            .copied()
            .ok_or_else(|| Error::new(format!("{}: no TransformAxis `{label}`", st)))
    };
    let labels = [
        "translation1",
        "translation2",
        "translation3",
        "rotation1",
        "rotation2",
        "rotation3",
    ];
    let mut steps = Vec::new();
    for label in labels {
        let axis_el = find(label)?;
        let what = Within(axis_el, *j);
        let axis = vec3(&axis_el, "axis")?;
        let kind = if label.starts_with("rotation") {
            RawJointKind::Revolute
        } else {
            RawJointKind::Prismatic
        };
        let names: Vec<&str> = axis_el
            .child("coordinates")
            .map(|c| c.text().split_whitespace().collect())
            .unwrap_or_default();
        ensure!(
            names.len() <= 1,
            "{what}: a function of {} coordinates ({}) is not supported; one at most",
            names.len(),
            names.join(", ")
        );
        let f = axis_el
            .elements()
            .find(|e| e.tag() != "coordinates" && e.tag() != "axis")
            .ok_or_else(|| Error::new(format!("{what}: no function")))?;
        let f = function(&f).map_err(|e| Error::new(format!("{what}: {e}")))?;
        let coordinate =
            match names.first() {
                Some(&c) => Some(coordinates.iter().position(|k| k.name == c).ok_or_else(
                    || {
                        Error::new(format!(
                            "{what}: coordinate `{c}` is not one of the joint's coordinates"
                        ))
                    },
                )?),
                None => None,
            };
        match (f, coordinate) {
            (Function::Constant(v), _) => {
                if v != 0.0 {
                    steps.push(Step::Fixed(fixed(kind, axis, v, &what)?));
                }
            }
            (Function::Of(f), Some(coordinate)) => steps.push(Step::Motion {
                label: label.to_string(),
                kind,
                axis,
                coordinate,
                function: f,
            }),
            (Function::Of(_), None) => {
                return Err(Error::new(format!(
                    "{what}: a function that is not a Constant needs a coordinate"
                )))
            }
        }
    }
    Ok(steps)
}

/// The fixed offset of a constant rotation (translation) by `v` about (along) `axis`.
fn fixed(kind: RawJointKind, axis: [f64; 3], v: f64, what: &dyn Display) -> Result<Pose> {
    let n = axis.iter().map(|x| x * x).sum::<f64>().sqrt();
    ensure!(n > 1e-12, "{what}: the axis is the zero vector");
    let u = axis.map(|x| x / n);
    Ok(match kind {
        RawJointKind::Prismatic => Pose::translation(u.map(|x| x * v)),
        _ => Pose::rotation(u, v),
    })
}

/// The step that owns each coordinate: the first it drives linearly, else the first it drives.
fn owners(steps: &[Step], coordinates: &[Coordinate], what: &dyn Display) -> Result<Vec<usize>> {
    coordinates
        .iter()
        .enumerate()
        .map(|(c, coordinate)| {
            let driven: Vec<(usize, bool)> = steps
                .iter()
                .enumerate()
                .filter_map(|(s, step)| match step {
                    Step::Motion {
                        coordinate,
                        function,
                        ..
                    } if *coordinate == c => Some((s, matches!(function, Coupling::Linear { .. }))),
                    _ => None,
                })
                .collect();
            let first_linear = driven.iter().find(|d| d.1).or(driven.first());
            first_linear.map(|d| d.0).ok_or_else(|| {
                Error::new(format!(
                    "{what}: coordinate `{}` drives none of the joint's axes",
                    coordinate.name
                ))
            })
        })
        .collect()
}
