//! URDF loading, through urdf-rs, with the checks urdf-rs does not make.
//!
//! urdf-rs reports XML errors without a position and silently defaults missing elements, so the
//! document is first read with roxmltree: syntax errors get a line and column, and every joint is
//! checked for a known, supported `type` and for its `<parent>` and `<child>` before urdf-rs
//! converts the document. A link without `<inertial>` is massless (the URDF meaning); a joint
//! without `<axis>` moves about `1 0 0` (the URDF default). `<mimic>` is read; the macro option
//! `mimic = true` honours it (otherwise mimic joints are independent, as in Pinocchio's default).

use crate::error::{ensure, Error, Result};
use crate::ir::{
    Coupling, Inertia, Pose, RawCoupling, RawJoint, RawJointKind, RawLimits, RawLink, RawModel,
};

/// Parses a URDF document.
pub fn parse(text: &str) -> Result<RawModel> {
    let doc =
        roxmltree::Document::parse(text).map_err(|e| Error::new(format!("malformed XML: {e}")))?;
    precheck(&doc)?;
    let limits = limits(&doc)?;
    let robot =
        urdf_rs::read_from_string(text).map_err(|e| Error::new(format!("invalid URDF: {e}")))?;
    let links = robot
        .links
        .iter()
        .map(|l| {
            let i = &l.inertial;
            let t = &i.inertia;
            let local = Inertia {
                mass: i.mass.value,
                com: [0.0; 3],
                inertia: [
                    [t.ixx, t.ixy, t.ixz],
                    [t.ixy, t.iyy, t.iyz],
                    [t.ixz, t.iyz, t.izz],
                ],
            };
            let pose = Pose::from_xyz_rpy(i.origin.xyz.0, i.origin.rpy.0);
            RawLink {
                name: l.name.clone(),
                inertia: local.transformed(&pose),
                frame: true,
            }
        })
        .collect();
    let mut links: Vec<RawLink> = links;
    let (mut chains, mut single) = (Vec::new(), Vec::new());
    for j in &robot.joints {
        match chain_steps(j) {
            Some(steps) => chains.extend(chain(j, &steps, &mut links)),
            None => single.push(j),
        }
    }
    let joints = single
        .into_iter()
        .map(|j| {
            let kind = match &j.joint_type {
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    RawJointKind::Revolute
                }
                urdf_rs::JointType::Prismatic => RawJointKind::Prismatic,
                urdf_rs::JointType::Fixed => RawJointKind::Fixed,
                // `precheck` already rejected these with the joint's line number.
                other => {
                    return Err(Error::new(format!(
                        "joint `{}`: joint type {other:?} is not supported",
                        j.name
                    )))
                }
            };
            Ok(RawJoint {
                name: j.name.clone(),
                kind,
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                origin: Pose::from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0),
                axis: j.axis.xyz.0,
                coupling: j.mimic.as_ref().map(|m| RawCoupling {
                    follows: Some(m.joint.clone()),
                    function: Coupling::Linear {
                        multiplier: m.multiplier.unwrap_or(1.0),
                        offset: m.offset.unwrap_or(0.0),
                    },
                    optional: true,
                }),
                limits: match j.joint_type {
                    // A continuous joint turns without bound, whatever its <limit> says.
                    urdf_rs::JointType::Continuous => RawLimits {
                        lower: None,
                        upper: None,
                        ..limits.get(&j.name).copied().unwrap_or_default()
                    },
                    _ => limits.get(&j.name).copied().unwrap_or_default(),
                },
                default: 0.0,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(RawModel {
        name: robot.name,
        links,
        joints: joints.into_iter().chain(chains).collect(),
        gravity: None,
    })
}

/// The one-coordinate steps of a joint of several degrees of freedom (`None` for the others):
/// suffix, kind and axis in the joint frame, in order from the parent.
fn chain_steps(j: &urdf_rs::Joint) -> Option<Vec<(&'static str, RawJointKind, [f64; 3])>> {
    use RawJointKind::{Prismatic as T, Revolute as R};
    let (x, y, z) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
    match j.joint_type {
        urdf_rs::JointType::Floating => Some(vec![
            ("x", T, x),
            ("y", T, y),
            ("z", T, z),
            ("yaw", R, z),
            ("pitch", R, y),
            ("roll", R, x),
        ]),
        urdf_rs::JointType::Planar => {
            let n = j.axis.xyz.0;
            let normal = (0..3).find(|&i| n[i] != 0.0 && (0..3).all(|k| k == i || n[k] == 0.0));
            // `precheck` rejected a normal off the joint frame's axes.
            let normal = normal.unwrap_or(2);
            let axes = [("x", x), ("y", y), ("z", z)];
            let mut steps: Vec<_> = (0..3)
                .filter(|&i| i != normal)
                .map(|i| (axes[i].0, T, axes[i].1))
                .collect();
            let rotation = ["roll", "pitch", "yaw"][normal];
            steps.push((rotation, R, n));
            Some(steps)
        }
        _ => None,
    }
}

/// The chain of `steps` from `j`'s parent to its child, through massless links added to
/// `links`: the first step at the joint's origin, the others at their predecessor's.
fn chain(
    j: &urdf_rs::Joint,
    steps: &[(&'static str, RawJointKind, [f64; 3])],
    links: &mut Vec<RawLink>,
) -> Vec<RawJoint> {
    let mut parent = j.parent.link.clone();
    let mut origin = Pose::from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0);
    let mut joints = Vec::new();
    for (k, &(suffix, kind, axis)) in steps.iter().enumerate() {
        let child = if k + 1 == steps.len() {
            j.child.link.clone()
        } else {
            let hidden = format!("{}/{suffix}", j.name);
            links.push(RawLink {
                name: hidden.clone(),
                inertia: Inertia::ZERO,
                frame: false,
            });
            hidden
        };
        joints.push(RawJoint {
            name: format!("{}_{suffix}", j.name),
            kind,
            parent: std::mem::replace(&mut parent, child.clone()),
            child,
            origin: std::mem::replace(&mut origin, Pose::IDENTITY),
            axis,
            coupling: None,
            limits: RawLimits::default(),
            default: 0.0,
        });
    }
    joints
}

/// Checks the XML and the joint elements, with positions.
/// Each joint's `<limit>` attributes, as given. (urdf-rs reads an absent attribute as 0, which
/// for `lower` and `upper` would lock the joint: an absent bound is unbounded here.)
fn limits(doc: &roxmltree::Document) -> Result<std::collections::HashMap<String, RawLimits>> {
    let mut out = std::collections::HashMap::new();
    for joint in doc
        .root_element()
        .children()
        .filter(|n| n.has_tag_name("joint"))
    {
        let (Some(name), Some(limit)) = (
            joint.attribute("name"),
            joint.children().find(|n| n.has_tag_name("limit")),
        ) else {
            continue;
        };
        let attr = |key: &str| -> Result<Option<f64>> {
            limit
                .attribute(key)
                .map(|v| {
                    v.trim().parse::<f64>().map_err(|_| {
                        Error::new(format!(
                            "joint `{name}` (line {}): <limit {key}=\"{v}\"> is not a number",
                            doc.text_pos_at(limit.range().start).row
                        ))
                    })
                })
                .transpose()
        };
        out.insert(
            name.to_string(),
            RawLimits {
                lower: attr("lower")?,
                upper: attr("upper")?,
                effort: attr("effort")?,
                velocity: attr("velocity")?,
            },
        );
    }
    Ok(out)
}

fn precheck(doc: &roxmltree::Document) -> Result<()> {
    let robot = doc.root_element();
    ensure!(
        robot.has_tag_name("robot"),
        "the root element is <{}>, a URDF file has <robot>",
        robot.tag_name().name()
    );
    for el in robot.children().filter(|n| n.is_element()) {
        let pos = doc.text_pos_at(el.range().start);
        let name = el.attribute("name");
        let tag = el.tag_name().name();
        if tag != "joint" && tag != "link" {
            continue;
        }
        let Some(name) = name else {
            return Err(Error::new(format!(
                "<{tag}> at line {} has no `name` attribute",
                pos.row
            )));
        };
        let what = format!("{tag} `{name}` (line {})", pos.row);
        for attr_el in el.descendants().filter(|n| n.is_element()) {
            for a in attr_el.attributes() {
                let bad = a
                    .value()
                    .split_whitespace()
                    .any(|w| w.parse::<f64>().is_ok_and(|x| !x.is_finite()));
                ensure!(
                    !bad,
                    "{what}: <{} {}=\"{}\"> is not a finite number",
                    attr_el.tag_name().name(),
                    a.name(),
                    a.value()
                );
            }
        }
        if tag != "joint" {
            continue;
        }
        let ty = el.attribute("type").unwrap_or("");
        match ty {
            "revolute" | "continuous" | "prismatic" | "fixed" | "floating" | "planar" => {}
            "spherical" => {
                return Err(Error::new(format!(
                    "{what}: joint type `spherical` is not supported (a ball has no chain of \
                     one-coordinate rotations free of singularities: write it as three revolute \
                     joints through massless links, in the order your data uses)"
                )))
            }
            "" => return Err(Error::new(format!("{what}: missing `type` attribute"))),
            _ => {
                return Err(Error::new(format!(
                    "{what}: unknown joint type `{ty}` (expected revolute, continuous, \
                     prismatic, fixed, floating or planar)"
                )))
            }
        }
        if ty == "planar" {
            let axis = el
                .children()
                .find(|n| n.has_tag_name("axis"))
                .and_then(|n| n.attribute("xyz"))
                .unwrap_or("1 0 0");
            let v: Vec<f64> = axis
                .split_whitespace()
                .filter_map(|t| t.parse().ok())
                .collect();
            let aligned = v.len() == 3 && v.iter().filter(|x| **x != 0.0).count() == 1;
            ensure!(
                aligned,
                "{what}: a planar joint's <axis xyz=\"{axis}\"> must lie along x, y or z of the \
                 joint frame (turn the joint's <origin> instead)"
            );
        }
        for part in ["parent", "child"] {
            let link = el
                .children()
                .find(|n| n.has_tag_name(part))
                .and_then(|n| n.attribute("link"));
            ensure!(link.is_some(), "{what}: missing <{part} link=\"...\"/>");
        }
    }
    Ok(())
}
