//! The validated kinematic tree of rigid bodies, and its construction from a raw model:
//! the checks (names, parents, roots, cycles, numbers, inertias), the lowering and the
//! numbering of coordinates.

use super::lowering::Lowering;
use super::raw::names_list;
use super::{Coupling, Inertia, Limits, Pose, RawJoint, RawJointKind, RawModel};
use crate::error::{ensure, Error, Result};
use std::collections::HashMap;

/// A movable joint kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis: `q` in rad, torque in N m.
    Revolute,
    /// Translation along the axis: `q` in m, force in N.
    Prismatic,
}

/// The joint that moves a body relative to its parent.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Joint name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Pose of the joint frame at `q = 0` in the parent body frame.
    pub origin: Pose,
    /// Unit motion axis in the joint (= body) frame.
    pub axis: [f64; 3],
    /// The generalised coordinate that drives the joint: its own, or the one it follows.
    pub coordinate: usize,
    /// Position = `coupling(q[coordinate])` (`q[coordinate]` itself for a joint of its own).
    pub coupling: Coupling,
    /// Whether the joint follows another's coordinate (a `<mimic>` honoured, an OpenSim
    /// transform axis after the first its coordinate drives) instead of owning one.
    pub mimic: bool,
    /// Position, effort and velocity limits.
    pub limits: Limits,
    /// The coordinate's default position (rad or m): an OpenSim coordinate's
    /// `<default_value>`, 0 for URDF and DH.
    pub default: f64,
}

/// A rigid body of the tree: one moving link with every link fixed to it.
#[derive(Clone, Debug)]
pub struct Body {
    /// Name of the link that owns the body frame.
    pub name: String,
    /// Parent body (`None` for the root).
    pub parent: Option<usize>,
    /// The joint moving this body (`None` for the root).
    pub joint: Option<Joint>,
    /// Merged inertia, in the body frame.
    pub inertia: Inertia,
}

/// A named frame rigidly attached to a body.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Frame name (the link name).
    pub name: String,
    /// The body it is attached to.
    pub body: usize,
    /// Pose of the frame in the body frame.
    pub offset: Pose,
}

/// The validated kinematic tree.
#[derive(Clone, Debug)]
pub struct Tree {
    /// Robot name as written in the file.
    pub name: String,
    /// Bodies, depth-first; `bodies[0]` is the root (the support, fixed to the ground).
    pub bodies: Vec<Body>,
    /// Every link frame, in body order.
    pub frames: Vec<Frame>,
    /// Gravity in the root frame (m/s^2).
    pub gravity: [f64; 3],
}

impl Tree {
    /// Number of movable joints (generalised coordinates).
    pub fn dof(&self) -> usize {
        self.joints().count()
    }

    /// The independent joints, in generalised-coordinate order.
    pub fn joints(&self) -> impl Iterator<Item = &Joint> {
        self.bodies
            .iter()
            .filter_map(|b| b.joint.as_ref())
            .filter(|j| !j.mimic)
    }

    /// Total mass of the moving bodies (the root is the support and is excluded).
    pub fn moving_mass(&self) -> f64 {
        self.bodies[1..].iter().map(|b| b.inertia.mass).sum()
    }

    /// Validates a raw model and lowers it to bodies and frames. With `honour_mimic`, joints
    /// with `<mimic>` follow their master instead of owning a coordinate. `root` is the index of
    /// the link the tree is rooted at (the support; `None`: the file's root link); the joints between it
    /// and the file's root are reversed (see `ir::lowering`), and `gravity` is in its frame.
    pub fn build(
        raw: &RawModel,
        gravity: [f64; 3],
        honour_mimic: bool,
        root: Option<usize>,
    ) -> Result<Tree> {
        ensure!(!raw.links.is_empty(), "the model has no links");
        ensure!(
            gravity.iter().all(|g| g.is_finite()) && gravity.iter().any(|&g| g != 0.0),
            "gravity {gravity:?} must be finite and non-zero (it defines the ground plane)"
        );
        let r = Resolved::new(raw)?;
        let root = root.unwrap_or(r.file_root);
        let mut tree = Tree {
            name: raw.name.clone(),
            bodies: vec![Body {
                name: raw.links[root].name.clone(),
                parent: None,
                joint: None,
                inertia: raw.links[root].inertia,
            }],
            frames: Vec::new(),
            gravity,
        };
        let mut visited = vec![false; raw.links.len()];
        let mut lowering = Lowering {
            raw,
            limits: &r.limits,
            link_index: &r.link_index,
            incident: &r.incident,
            visited: &mut visited,
            tree: &mut tree,
        };
        lowering.visit(root, 0, Pose::IDENTITY, true);
        tree.assign_coordinates(raw, honour_mimic)?;
        let orphans: Vec<&str> = (0..raw.links.len())
            .filter(|&l| !visited[l])
            .map(|l| raw.links[l].name.as_str())
            .collect();
        ensure!(
            orphans.is_empty(),
            "links {} are not reachable from the root link `{}`: their joints form a closed loop",
            names_list(orphans.into_iter()),
            raw.links[r.file_root].name
        );
        Ok(tree)
    }
}

/// A raw model's names resolved and its numbers checked: what the lowering walks.
struct Resolved<'a> {
    /// Link index by name.
    link_index: HashMap<&'a str, usize>,
    /// The joints at each link, as parent or child, in file order.
    incident: Vec<Vec<usize>>,
    /// Each movable joint's validated limits (unused for fixed joints).
    limits: Vec<Limits>,
    /// The file's root link: the one link without a parent joint.
    file_root: usize,
}

impl<'a> Resolved<'a> {
    /// Checks the links (unique names, valid inertias), the joints (unique names, defined
    /// parents and children, one parent per link, finite origins and axes, valid limits) and
    /// that one root link remains.
    fn new(raw: &'a RawModel) -> Result<Resolved<'a>> {
        let mut link_index = HashMap::new();
        for (i, link) in raw.links.iter().enumerate() {
            if link_index.insert(link.name.as_str(), i).is_some() {
                return Err(Error::new(format!(
                    "link `{}` is defined twice (duplicate link name)",
                    link.name
                )));
            }
            link.inertia.validate(&format!("link `{}`", link.name))?;
        }
        let mut joint_names = HashMap::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; raw.links.len()];
        let mut incident: Vec<Vec<usize>> = vec![Vec::new(); raw.links.len()];
        let mut limits = vec![Limits::UNBOUNDED; raw.joints.len()];
        for (j, joint) in raw.joints.iter().enumerate() {
            if joint_names.insert(joint.name.as_str(), j).is_some() {
                return Err(Error::new(format!(
                    "joint `{}` is defined twice (duplicate joint name)",
                    joint.name
                )));
            }
            let what = format!("joint `{}`", joint.name);
            let link = |name: &str, role: &str| {
                link_index.get(name).copied().ok_or_else(|| {
                    Error::new(format!("{what}: {role} link `{name}` is not defined"))
                })
            };
            let (p, c) = (link(&joint.parent, "parent")?, link(&joint.child, "child")?);
            ensure!(p != c, "{what}: link `{}` is its own parent", joint.parent);
            if let Some(other) = parent_joint[c] {
                return Err(Error::new(format!(
                    "link `{}` is the child of two joints, `{}` and `{}`: closed kinematic \
                     loops are not supported",
                    joint.child, raw.joints[other].name, joint.name
                )));
            }
            limits[j] = check_joint(joint, &what)?;
            parent_joint[c] = Some(j);
            incident[p].push(j);
            incident[c].push(j);
        }
        let file_root = file_root(raw, &parent_joint)?;
        Ok(Resolved {
            link_index,
            incident,
            limits,
            file_root,
        })
    }
}

/// A joint's origin and axis finite, a movable joint's axis not zero; its validated limits.
fn check_joint(joint: &RawJoint, what: &str) -> Result<Limits> {
    ensure!(
        joint.origin.is_finite(),
        "{what}: origin is not finite ({:?})",
        joint.origin
    );
    ensure!(
        joint.axis.iter().all(|x| x.is_finite()),
        "{what}: axis {:?} is not finite",
        joint.axis
    );
    if joint.kind == RawJointKind::Fixed {
        return Ok(Limits::UNBOUNDED);
    }
    let limits = joint.limits.validated(what)?;
    let n = joint.axis.iter().map(|x| x * x).sum::<f64>().sqrt();
    ensure!(
        n > 1e-12,
        "{what}: axis {:?} is the zero vector",
        joint.axis
    );
    Ok(limits)
}

/// The one link without a parent joint: an error for none (a cycle) or several.
fn file_root(raw: &RawModel, parent_joint: &[Option<usize>]) -> Result<usize> {
    let roots: Vec<usize> = (0..raw.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    match roots.as_slice() {
        [r] => Ok(*r),
        [] => Err(Error::new(
            "every link has a parent joint: the joints form a cycle and there is no root link",
        )),
        [a, b, ..] => Err(Error::new(format!(
            "the model has {} root links (`{}`, `{}`{}): a tree has exactly one; connect them \
             with joints",
            roots.len(),
            raw.links[*a].name,
            raw.links[*b].name,
            if roots.len() > 2 { ", ..." } else { "" }
        ))),
    }
}

impl Tree {
    /// Numbers the joints that own a coordinate in body order, and points the joints that follow
    /// one (a `<mimic>` honoured, an OpenSim transform axis) at it, with their couplings.
    fn assign_coordinates(&mut self, raw: &RawModel, honour_mimic: bool) -> Result<()> {
        // The coupling that applies to each joint, by name.
        let coupling_of = |name: &str| {
            raw.joints
                .iter()
                .find(|j| j.name == name)
                .and_then(|j| j.coupling.clone())
                .filter(|c| honour_mimic || !c.optional)
        };
        let mut next = 0;
        let mut coordinate_of = HashMap::new();
        for body in self.bodies.iter_mut() {
            if let Some(j) = body.joint.as_mut() {
                let coupling = coupling_of(&j.name);
                j.mimic = coupling.as_ref().is_some_and(|c| c.follows.is_some());
                if !j.mimic {
                    j.coordinate = next;
                    coordinate_of.insert(j.name.clone(), (next, j.kind));
                    next += 1;
                }
                if let Some(c) = coupling {
                    let what = format!("joint `{}`", j.name);
                    ensure!(c.function.is_finite(), "{what}: its coupling is not finite");
                    j.coupling = c.function;
                }
            }
        }
        for body in self.bodies.iter_mut() {
            let Some(j) = body.joint.as_mut().filter(|j| j.mimic) else {
                continue;
            };
            let c = coupling_of(&j.name).expect("checked above");
            let master = c.follows.as_deref().expect("a follower follows");
            let what = if c.optional {
                format!("joint `{}`: <mimic joint=\"{master}\">", j.name)
            } else {
                format!("joint `{}`: coordinate `{master}`", j.name)
            };
            let &(coordinate, kind) = coordinate_of.get(master).ok_or_else(|| {
                Error::new(format!(
                    "{what}: the mimicked joint is not a movable joint with its own coordinate \
                     (missing, fixed, or itself a mimic)"
                ))
            })?;
            // A `<mimic>` follows a joint of its kind; an OpenSim translation may follow a
            // rotation's coordinate (the knee's).
            ensure!(
                !c.optional || kind == j.kind,
                "{what}: a {:?} joint cannot mimic a {:?} joint",
                j.kind,
                kind
            );
            j.coordinate = coordinate;
        }
        Ok(())
    }
}
