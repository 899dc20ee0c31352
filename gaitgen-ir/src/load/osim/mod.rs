//! OpenSim model loading (`.osim`, the format of OpenSim 4): bodies, joints and gravity into the
//! raw IR. What enters the dynamics is read; the rest is ignored.
//!
//! - **Bodies**: `<mass>`, `<mass_center>` and `<inertia>` (`Ixx Iyy Izz Ixy Ixz Iyz` about the
//!   mass centre, body axes). Each body is a named frame (`FRAME_NAMES`), as is `ground`.
//! - **Joints** (`joints`): each becomes a chain of one-coordinate steps between its parent
//!   frame and its child frame, every step a rotation about or a translation along a constant
//!   axis by a function of one coordinate (the function of its `TransformAxis`, `functions`).
//! - **Coordinates** are the generalised coordinates, by their OpenSim names (`JOINT_NAMES`), in
//!   depth-first order from the ground, a `CustomJoint`'s translations before its rotations;
//!   their `<range>` is `POSITION_LIMITS`, their `<default_value>` `DEFAULT_POSITIONS`. A locked or clamped coordinate is still a coordinate
//!   (its flags are ignored: the dynamics are those of the free tree, as OpenSim's inverse
//!   dynamics computes them).
//! - **Gravity** is the model's `<gravity>`, in ground (y up in OpenSim): the ground plane of the
//!   ZMP and GCOM is the plane through the ground origin orthogonal to it.
//! - **Ignored**: forces (muscles, actuators, contact, ligaments), markers, geometry, wrap
//!   objects, probes, controllers. An enforced constraint is an error naming it.

mod functions;
mod joints;
mod xml;

use crate::error::{ensure, Error, Result};
use crate::ir::{Inertia, RawLink, RawModel};
use xml::{numbers, vec3, Element};

/// Parses an OpenSim model document.
pub fn parse(text: &str) -> Result<RawModel> {
    model(&xml::Document::parse(text)?)
}

/// The model of the document `doc`.
fn model(doc: &xml::Document) -> Result<RawModel> {
    let root = Element::root(doc);
    ensure!(
        root.tag() == "OpenSimDocument",
        "the root element is <{}>, not <OpenSimDocument>: not an OpenSim model",
        root.tag()
    );
    let version: u32 = root
        .attribute("Version")
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    ensure!(
        version >= 40000,
        "the file is in the format of OpenSim {} (Version=\"{version}\"): open it in OpenSim 4 \
         and save it again, which converts it",
        version / 10000
    );
    let model = root.required("Model")?;
    units(&model)?;
    let gravity = vec3(&model, "gravity")?;
    let mut links = vec![RawLink {
        name: "ground".into(),
        inertia: Inertia::ZERO,
        frame: true,
    }];
    for body in set(&model, "BodySet")? {
        ensure!(
            body.tag() == "Body",
            "{}: a <BodySet> holds <Body> elements",
            body
        );
        links.push(RawLink {
            name: body.name().to_string(),
            inertia: inertia(&body)?,
            frame: true,
        });
    }
    let bodies: Vec<String> = links.iter().map(|l| l.name.clone()).collect();
    let mut chains = joints::Chains::new(&bodies);
    for joint in set(&model, "JointSet")? {
        chains.add(&joint)?;
    }
    constraints(&model)?;
    let (hidden, joints) = chains.finish();
    links.extend(hidden);
    Ok(RawModel {
        name: model.name().to_string(),
        links,
        joints,
        gravity: Some(gravity),
    })
}

/// The elements of the set `tag` of the model (`<BodySet><objects>...`); none when absent.
fn set<'a, 'i>(model: &Element<'a, 'i>, tag: &str) -> Result<Vec<Element<'a, 'i>>> {
    Ok(match model.child(tag).and_then(|s| s.child("objects")) {
        Some(objects) => objects.elements().collect(),
        None => Vec::new(),
    })
}

/// Lengths in metres and forces in newtons, or an error.
fn units(model: &Element) -> Result<()> {
    for (tag, allowed) in [
        ("length_units", ["meters", "m"]),
        ("force_units", ["N", "N"]),
    ] {
        if let Some(u) = model.child(tag) {
            ensure!(
                allowed.contains(&u.text()),
                "{}: <{tag}> is `{}`; only {} are supported",
                model,
                u.text(),
                allowed[0]
            );
        }
    }
    Ok(())
}

/// A body's inertia: mass, mass centre and `Ixx Iyy Izz Ixy Ixz Iyz` about the mass centre.
fn inertia(body: &Element) -> Result<Inertia> {
    let mass = numbers(body, "mass", Some(1))?[0];
    let com = vec3(body, "mass_center")?;
    let i = numbers(body, "inertia", Some(6))?;
    Ok(Inertia {
        mass,
        com,
        inertia: [[i[0], i[3], i[4]], [i[3], i[1], i[5]], [i[4], i[5], i[2]]],
    })
}

/// An error for the first enforced constraint: a closed chain or a coupling of coordinates is
/// not a tree.
fn constraints(model: &Element) -> Result<()> {
    for c in set(model, "ConstraintSet")? {
        let enforced = c
            .child("isEnforced")
            .map(|e| e.text() != "false")
            .unwrap_or(true)
            && c.child("isDisabled")
                .map(|e| e.text() != "true")
                .unwrap_or(true);
        if !enforced {
            continue;
        }
        let why = if c.tag() == "CoordinateCouplerConstraint" {
            "a coordinate coupled to others by a function is not supported: replace the dependent \
             coordinate's transform axes by functions of the independent coordinate, or disable \
             the constraint (<isEnforced>false</isEnforced>)"
        } else {
            "constraints close kinematic loops, and gaitgen compiles trees: disable it \
             (<isEnforced>false</isEnforced>) to compile the tree without it"
        };
        return Err(Error::new(format!("{}: {why}", c)));
    }
    Ok(())
}
