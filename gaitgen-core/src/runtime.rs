//! A model read from its file at run time (URDF, DH table, OpenSim model), for the programs that
//! take any model file without compiling it: the same loader and validation as `gait_model!`
//! (the `gaitgen-ir` crate), evaluated by the interpreted [`oracle`](crate::oracle).

use crate::coupling::{Coupling, Spline};
use crate::tree::{BodyModel, FrameModel, JointKind, JointModel, Pose, TreeModel};
use gaitgen_ir::ir;
use std::fmt;
use std::path::{Path, PathBuf};

/// A model file that cannot be read, with the loader's reason (the element at fault).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub message: String,
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for ModelError {}

/// A model read at run time.
#[derive(Clone, Debug)]
pub struct RuntimeModel {
    /// The validated tree, as `gait_model!`'s `TREE` would be.
    pub tree: TreeModel,
    /// The generalised coordinates' names (`JOINT_NAMES`).
    pub joint_names: Vec<&'static str>,
    /// The named frames (`FRAME_NAMES`).
    pub frame_names: Vec<&'static str>,
    /// Each coordinate's `[lower, upper]` position limits.
    pub position_limits: Vec<[f64; 2]>,
    /// Each coordinate's default position (`DEFAULT_POSITIONS`).
    pub default_positions: Vec<f64>,
}

/// Reads and validates the model file at `path` (as the macro does without options: the file's
/// gravity or z down, rooted at the file's root).
///
/// The model's tables are allocated once and kept for the life of the program (a
/// [`TreeModel`] holds `'static` data, as the compiled one's); read each model once.
pub fn read(path: &Path) -> Result<RuntimeModel, ModelError> {
    model(path, gaitgen_ir::tree(path))
}

/// Where [`read_cached`] keeps what it reads: `$GAITGEN_CACHE` (`off`: nowhere), else
/// `$XDG_CACHE_HOME/gaitgen`, else `$HOME/.cache/gaitgen`.
pub fn cache_dir() -> Option<PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty());
    if let Some(dir) = var("GAITGEN_CACHE") {
        return (dir != "off").then(|| PathBuf::from(dir));
    }
    if let Some(dir) = var("XDG_CACHE_HOME") {
        return Some(PathBuf::from(dir).join("gaitgen"));
    }
    var("HOME").map(|h| PathBuf::from(h).join(".cache").join("gaitgen"))
}

/// [`read`] through the cache in [`cache_dir`]: the model as the loader made it from the file,
/// kept until the file changes and read again without parsing the file
/// (`gaitgen_ir::load::cache`); the same model either way.
pub fn read_cached(path: &Path) -> Result<RuntimeModel, ModelError> {
    match cache_dir() {
        Some(cache) => model(path, gaitgen_ir::tree_cached(path, &cache)),
        None => read(path),
    }
}

fn model(
    path: &Path,
    tree: gaitgen_ir::error::Result<ir::Tree>,
) -> Result<RuntimeModel, ModelError> {
    let tree = tree.map_err(|e| ModelError {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok(RuntimeModel {
        joint_names: tree.joints().map(|j| leak_str(&j.name)).collect(),
        frame_names: tree.frames.iter().map(|f| leak_str(&f.name)).collect(),
        position_limits: tree.joints().map(|j| j.limits.position).collect(),
        default_positions: tree.joints().map(|j| j.default).collect(),
        tree: tree_model(&tree),
    })
}

fn leak_str(s: &str) -> &'static str {
    Box::leak(s.to_string().into_boxed_str())
}

fn leak<T>(v: Vec<T>) -> &'static [T] {
    Box::leak(v.into_boxed_slice())
}

fn pose(p: &ir::Pose) -> Pose {
    Pose {
        rot: p.rot,
        pos: p.pos,
    }
}

fn coupling(c: &ir::Coupling) -> Coupling {
    match c {
        ir::Coupling::Linear { multiplier, offset } => Coupling::Linear {
            multiplier: *multiplier,
            offset: *offset,
        },
        ir::Coupling::Polynomial(c) => Coupling::Polynomial(leak(c.clone())),
        ir::Coupling::Spline(s) => Coupling::Spline(Box::leak(Box::new(Spline {
            knots: leak(s.knots.clone()),
            coefficients: leak(s.coefficients.clone()),
        }))),
    }
}

/// The tree as `gait_model!` emits it (`TREE`).
fn tree_model(tree: &ir::Tree) -> TreeModel {
    let bodies = tree.bodies.iter().map(|b| BodyModel {
        name: leak_str(&b.name),
        parent: b.parent,
        joint: b.joint.as_ref().map(|j| JointModel {
            name: leak_str(&j.name),
            kind: match j.kind {
                ir::JointKind::Revolute => JointKind::Revolute,
                ir::JointKind::Prismatic => JointKind::Prismatic,
            },
            origin: pose(&j.origin),
            axis: j.axis,
            coordinate: j.coordinate,
            coupling: coupling(&j.coupling),
            mimic: j.mimic,
        }),
        mass: b.inertia.mass,
        com: b.inertia.com,
        inertia: b.inertia.inertia,
    });
    let frames = tree.frames.iter().map(|f| FrameModel {
        name: leak_str(&f.name),
        body: f.body,
        offset: pose(&f.offset),
    });
    TreeModel {
        name: leak_str(&tree.name),
        bodies: leak(bodies.collect()),
        frames: leak(frames.collect()),
        gravity: tree.gravity,
    }
}
