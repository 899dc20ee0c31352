//! Stage 2: the kinematic-tree IR and its validation.
//!
//! Loaders (URDF, DH) produce a [`RawModel`]: links and joints as written in the file, with
//! names still unresolved. [`Tree::build`] checks it (names, parents, roots, cycles, numbers,
//! inertias) and lowers it to a [`Tree`] of rigid bodies: each movable joint starts a body, fixed
//! joints merge their child link into the parent body (inertias combined) and keep its frame as a
//! named frame. Bodies are numbered depth-first from the root link (the file's, or the one the
//! macro's `root` option names: then the joints towards the file's root are reversed, see
//! [`lowering`]), each link's joints in file order; body `i` (for `i >= 1`) is moved by joint
//! `i - 1`, which is generalised coordinate `q[i - 1]` (mimic joints aside).

mod lowering;

use crate::error::{ensure, Error, Result};
use lowering::Lowering;
use nalgebra::{Matrix3, Rotation3, Vector3};
use std::collections::HashMap;

/// A rigid transform: `x_parent = rot * x_child + pos`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Rotation, row-major.
    pub rot: [[f64; 3]; 3],
    /// Translation.
    pub pos: [f64; 3],
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        rot: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        pos: [0.0; 3],
    };

    /// A URDF `<origin xyz rpy>`: fixed-axis roll, pitch, yaw (`R = Rz(y) Ry(p) Rx(r)`).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
        let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        let mut pose = Pose::IDENTITY;
        pose.pos = xyz;
        for (i, row) in pose.rot.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                // Exact zeros and ones for the common multiples of a quarter turn keep
                // the generated code free of terms like `1e-17 * x`.
                *x = clean(r[(i, j)]);
            }
        }
        pose
    }

    /// A pure rotation about a coordinate axis (`axis` 0, 1, 2 = x, y, z).
    pub fn rot_axis(axis: usize, angle: f64) -> Pose {
        let mut u = [0.0; 3];
        u[axis] = 1.0;
        let r = Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(Vector3::from(u)), angle);
        let mut pose = Pose::IDENTITY;
        for (i, row) in pose.rot.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = clean(r[(i, j)]);
            }
        }
        pose
    }

    /// A pure translation.
    pub fn translation(pos: [f64; 3]) -> Pose {
        Pose {
            rot: Pose::IDENTITY.rot,
            pos,
        }
    }

    fn rot_m(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| self.rot[i][j])
    }

    /// `self * other`: first `other`, then `self`.
    pub fn then(&self, other: &Pose) -> Pose {
        let r = self.rot_m() * other.rot_m();
        let p = self.apply(other.pos);
        Pose {
            rot: std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)])),
            pos: p,
        }
    }

    /// The inverse transform, `x_child = rot^T (x_parent - pos)`.
    pub fn inverse(&self) -> Pose {
        let rot = std::array::from_fn(|i| std::array::from_fn(|j| self.rot[j][i]));
        let back = Pose { rot, pos: [0.0; 3] }.rotate(self.pos);
        Pose {
            rot,
            pos: back.map(|x| -x),
        }
    }

    /// Maps a point from child to parent coordinates.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let v = self.rot_m() * Vector3::from(p) + Vector3::from(self.pos);
        [v.x, v.y, v.z]
    }

    /// Rotates a vector from child to parent axes.
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        let v = self.rot_m() * Vector3::from(v);
        [v.x, v.y, v.z]
    }

    fn is_finite(&self) -> bool {
        self.pos
            .iter()
            .chain(self.rot.iter().flatten())
            .all(|x| x.is_finite())
    }
}

/// `` `a`, `b`, `c` ``, shortened after eight names.
fn names_list<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let names: Vec<String> = names.map(|n| format!("`{n}`")).collect();
    match names.len() {
        0..=8 => names.join(", "),
        n => format!("{}, ... ({n} links)", names[..8].join(", ")),
    }
}

/// Rounds values within 1e-15 of -1, 0 or 1 to them exactly.
fn clean(x: f64) -> f64 {
    for k in [-1.0, 0.0, 1.0] {
        if (x - k).abs() < 1e-15 {
            return k;
        }
    }
    x
}

/// Mass, centre of mass and rotational inertia about the centre of mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, body axes (kg m^2), symmetric.
    pub inertia: [[f64; 3]; 3],
}

impl Inertia {
    /// A massless body.
    pub const ZERO: Inertia = Inertia {
        mass: 0.0,
        com: [0.0; 3],
        inertia: [[0.0; 3]; 3],
    };

    /// The same inertia seen from a parent frame, `pose` mapping this frame into it.
    pub fn transformed(&self, pose: &Pose) -> Inertia {
        let r = pose.rot_m();
        let i = Matrix3::from_fn(|a, b| self.inertia[a][b]);
        let ir = r * i * r.transpose();
        Inertia {
            mass: self.mass,
            com: pose.apply(self.com),
            inertia: std::array::from_fn(|a| std::array::from_fn(|b| ir[(a, b)])),
        }
    }

    /// The inertia of two bodies rigidly joined (both in the same frame).
    pub fn combined(&self, other: &Inertia) -> Inertia {
        let m = self.mass + other.mass;
        if m == 0.0 {
            return Inertia::ZERO;
        }
        let c: [f64; 3] =
            std::array::from_fn(|k| (self.mass * self.com[k] + other.mass * other.com[k]) / m);
        let shifted = |b: &Inertia| {
            // Parallel-axis theorem: I_c + m (|d|^2 E - d d^T), d = com_b - c.
            let d = Vector3::from(std::array::from_fn(|k| b.com[k] - c[k]));
            Matrix3::from_fn(|a, k| b.inertia[a][k])
                + b.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose())
        };
        let i = shifted(self) + shifted(other);
        Inertia {
            mass: m,
            com: c,
            inertia: std::array::from_fn(|a| std::array::from_fn(|b| i[(a, b)])),
        }
    }

    /// Checks mass and inertia: finite, non-negative mass, symmetric positive semidefinite
    /// tensor whose principal moments satisfy the triangle inequality.
    pub fn validate(&self, what: &str) -> Result<()> {
        ensure!(
            self.mass.is_finite(),
            "{what}: mass is not a finite number ({})",
            self.mass
        );
        ensure!(self.mass >= 0.0, "{what}: mass {} is negative", self.mass);
        ensure!(
            self.com.iter().all(|x| x.is_finite()),
            "{what}: centre of mass {:?} is not finite",
            self.com
        );
        ensure!(
            self.inertia.iter().flatten().all(|x| x.is_finite()),
            "{what}: inertia {:?} is not finite",
            self.inertia
        );
        let i = Matrix3::from_fn(|a, b| self.inertia[a][b]);
        let scale = i.abs().max().max(f64::MIN_POSITIVE);
        let tol = 1e-9 * scale;
        ensure!(
            (i - i.transpose()).abs().max() <= tol,
            "{what}: inertia tensor is not symmetric ({:?})",
            self.inertia
        );
        let e = i.symmetric_eigenvalues();
        let mut p = [e[0], e[1], e[2]];
        p.sort_by(f64::total_cmp);
        ensure!(
            p[0] >= -tol,
            "{what}: inertia tensor is not positive semidefinite (principal moments {:?})",
            p
        );
        ensure!(
            p[0] + p[1] >= p[2] - tol,
            "{what}: principal moments of inertia {:?} violate the triangle inequality \
             (I1 + I2 >= I3)",
            p
        );
        Ok(())
    }
}

/// Joint types as written in the model file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RawJointKind {
    /// Rotation about the axis, limited or not.
    Revolute,
    /// Translation along the axis.
    Prismatic,
    /// No motion.
    Fixed,
}

/// A link as written in the file.
#[derive(Clone, Debug)]
pub struct RawLink {
    /// Link name.
    pub name: String,
    /// Inertia in the link frame (massless when the file gives none).
    pub inertia: Inertia,
}

/// A joint as written in the file.
#[derive(Clone, Debug)]
pub struct RawJoint {
    /// Joint name.
    pub name: String,
    /// Joint type.
    pub kind: RawJointKind,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Pose of the joint frame (the child link frame at zero motion) in the parent link frame.
    pub origin: Pose,
    /// Motion axis in the joint frame (normalised by [`Tree::build`]).
    pub axis: [f64; 3],
    /// `<mimic joint multiplier offset>`, if the file gives one.
    pub mimic: Option<RawMimic>,
    /// `<limit>`, as far as the file gives it.
    pub limits: RawLimits,
}

/// A joint's limits as the file gives them, `None` where it gives none (a continuous joint's
/// position is unbounded whatever it says).
#[derive(Clone, Copy, Debug, Default)]
pub struct RawLimits {
    /// Lowest position, rad or m.
    pub lower: Option<f64>,
    /// Highest position, rad or m.
    pub upper: Option<f64>,
    /// Largest torque or force magnitude, N m or N.
    pub effort: Option<f64>,
    /// Largest speed, rad/s or m/s.
    pub velocity: Option<f64>,
}

impl RawLimits {
    /// The limits, unbounded (infinite) where none is given; an error names the joint when a
    /// bound is NaN, the position range is empty, or an effort or velocity is negative.
    pub fn validated(&self, what: &str) -> Result<Limits> {
        let none = Limits::UNBOUNDED;
        let limits = Limits {
            position: [
                self.lower.unwrap_or(none.position[0]),
                self.upper.unwrap_or(none.position[1]),
            ],
            effort: self.effort.unwrap_or(none.effort),
            velocity: self.velocity.unwrap_or(none.velocity),
        };
        let all = [
            limits.position[0],
            limits.position[1],
            limits.effort,
            limits.velocity,
        ];
        ensure!(!all.iter().any(|x| x.is_nan()), "{what}: a <limit> is NaN");
        ensure!(
            limits.position[0] <= limits.position[1],
            "{what}: <limit> lower {} is above upper {}",
            limits.position[0],
            limits.position[1]
        );
        ensure!(
            limits.effort >= 0.0 && limits.velocity >= 0.0,
            "{what}: <limit> effort {} and velocity {} must not be negative",
            limits.effort,
            limits.velocity
        );
        Ok(limits)
    }
}

/// A joint's limits; unbounded ones are infinite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// `[lower, upper]` position, rad or m.
    pub position: [f64; 2],
    /// Largest torque or force magnitude, N m or N.
    pub effort: f64,
    /// Largest speed, rad/s or m/s.
    pub velocity: f64,
}

impl Limits {
    /// No limit at all.
    pub const UNBOUNDED: Limits = Limits {
        position: [f64::NEG_INFINITY, f64::INFINITY],
        effort: f64::INFINITY,
        velocity: f64::INFINITY,
    };
}

/// A URDF `<mimic>`: this joint's position is `multiplier * q(joint) + offset`.
#[derive(Clone, Debug)]
pub struct RawMimic {
    /// The joint followed.
    pub joint: String,
    /// Multiplier (URDF default 1).
    pub multiplier: f64,
    /// Offset (URDF default 0).
    pub offset: f64,
}

/// A model as loaded, before validation.
#[derive(Clone, Debug)]
pub struct RawModel {
    /// Robot name.
    pub name: String,
    /// Links, in file order.
    pub links: Vec<RawLink>,
    /// Joints, in file order.
    pub joints: Vec<RawJoint>,
    /// Gravity from the file, if the format carries it (DH tables do).
    pub gravity: Option<[f64; 3]>,
}

impl RawModel {
    /// The index of the link called `name`; an error lists the links when there is none.
    pub fn link_named(&self, name: &str) -> Result<usize> {
        self.links
            .iter()
            .position(|l| l.name == name)
            .ok_or_else(|| {
                Error::new(format!(
                    "root link `{name}` is not a link of the model (its links: {})",
                    names_list(self.links.iter().map(|l| l.name.as_str()))
                ))
            })
    }
}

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
    /// The generalised coordinate that drives the joint: its own, or its mimic master's.
    pub coordinate: usize,
    /// Position = `multiplier * q[coordinate] + offset` (1 and 0 for an independent joint).
    pub multiplier: f64,
    /// See `multiplier`.
    pub offset: f64,
    /// Whether the joint follows another (`<mimic>` honoured) instead of owning a coordinate.
    pub mimic: bool,
    /// Position, effort and velocity limits.
    pub limits: Limits,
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
    /// and the file's root are reversed (see [`lowering`]), and `gravity` is in its frame.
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
        // Each movable joint's validated limits (unused for fixed joints).
        let mut limits = vec![Limits::UNBOUNDED; raw.joints.len()];
        for (j, joint) in raw.joints.iter().enumerate() {
            if joint_names.insert(joint.name.as_str(), j).is_some() {
                return Err(Error::new(format!(
                    "joint `{}` is defined twice (duplicate joint name)",
                    joint.name
                )));
            }
            let what = format!("joint `{}`", joint.name);
            let p = *link_index.get(joint.parent.as_str()).ok_or_else(|| {
                Error::new(format!(
                    "{what}: parent link `{}` is not defined",
                    joint.parent
                ))
            })?;
            let c = *link_index.get(joint.child.as_str()).ok_or_else(|| {
                Error::new(format!(
                    "{what}: child link `{}` is not defined",
                    joint.child
                ))
            })?;
            ensure!(p != c, "{what}: link `{}` is its own parent", joint.parent);
            if let Some(other) = parent_joint[c] {
                return Err(Error::new(format!(
                    "link `{}` is the child of two joints, `{}` and `{}`: closed kinematic \
                     loops are not supported",
                    joint.child, raw.joints[other].name, joint.name
                )));
            }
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
            if joint.kind != RawJointKind::Fixed {
                limits[j] = joint.limits.validated(&what)?;
                let n = joint.axis.iter().map(|x| x * x).sum::<f64>().sqrt();
                ensure!(
                    n > 1e-12,
                    "{what}: axis {:?} is the zero vector",
                    joint.axis
                );
            }
            parent_joint[c] = Some(j);
            incident[p].push(j);
            incident[c].push(j);
        }
        let roots: Vec<usize> = (0..raw.links.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        let file_root =
            match roots.as_slice() {
                [r] => *r,
                [] => return Err(Error::new(
                    "every link has a parent joint: the joints form a cycle and there is no root \
                     link",
                )),
                [a, b, ..] => {
                    return Err(Error::new(format!(
                        "the model has {} root links (`{}`, `{}`{}): a tree has exactly one; \
                     connect them with joints",
                        roots.len(),
                        raw.links[*a].name,
                        raw.links[*b].name,
                        if roots.len() > 2 { ", ..." } else { "" }
                    )))
                }
            };
        let root = root.unwrap_or(file_root);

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
            limits: &limits,
            link_index: &link_index,
            incident: &incident,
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
            raw.links[file_root].name
        );
        Ok(tree)
    }
}

impl Tree {
    /// Numbers the independent joints in body order and points mimic joints at their masters.
    fn assign_coordinates(&mut self, raw: &RawModel, honour_mimic: bool) -> Result<()> {
        let mimic_of = |name: &str| {
            raw.joints
                .iter()
                .find(|j| j.name == name)
                .and_then(|j| j.mimic.clone())
        };
        let mut next = 0;
        let mut coordinate_of = HashMap::new();
        for body in self.bodies.iter_mut() {
            if let Some(j) = body.joint.as_mut() {
                j.mimic = honour_mimic && mimic_of(&j.name).is_some();
                if !j.mimic {
                    j.coordinate = next;
                    coordinate_of.insert(j.name.clone(), (next, j.kind));
                    next += 1;
                }
            }
        }
        for body in self.bodies.iter_mut() {
            let Some(j) = body.joint.as_mut().filter(|j| j.mimic) else {
                continue;
            };
            let m = mimic_of(&j.name).expect("checked above");
            let what = format!("joint `{}`: <mimic joint=\"{}\">", j.name, m.joint);
            ensure!(
                m.multiplier.is_finite() && m.offset.is_finite(),
                "{what}: multiplier and offset must be finite"
            );
            let &(master, kind) = coordinate_of.get(&m.joint).ok_or_else(|| {
                Error::new(format!(
                    "{what}: the mimicked joint is not a movable joint with its own coordinate \
                     (missing, fixed, or itself a mimic)"
                ))
            })?;
            ensure!(
                kind == j.kind,
                "{what}: a {:?} joint cannot mimic a {:?} joint",
                j.kind,
                kind
            );
            j.coordinate = master;
            j.multiplier = m.multiplier;
            j.offset = m.offset;
        }
        Ok(())
    }
}
