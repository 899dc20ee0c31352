//! OpenSim 4.6 as the reference: a Python with `opensim` (provisioned on first use), the
//! reference states of `tests/opensim/reference.py`, and the comparison of a compiled model with
//! them.

use super::assert_close;
use gaitgen::trial::dynamics::{compiled, inverse_dynamics, AppliedForce};
use gaitgen::GaitModel;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The OpenSim release the references come from.
pub const OPENSIM: &str = "4.6";

/// Whether `python` imports OpenSim 4.6.
fn has_opensim(python: &Path) -> bool {
    Command::new(python)
        .args([
            "-c",
            "import opensim, sys; sys.exit(opensim.__version__ != '4.6')",
        ])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// A Python interpreter with OpenSim 4.6: `GAITGEN_PYTHON`, else a `python3` that has it, else a
/// virtual environment in the target folder, made once with `pip install opensim==4.6` (about
/// 72 MB from PyPI).
pub fn python() -> &'static Path {
    static PYTHON: OnceLock<PathBuf> = OnceLock::new();
    PYTHON.get_or_init(|| {
        if let Some(p) = std::env::var_os("GAITGEN_PYTHON") {
            let p = PathBuf::from(p);
            assert!(
                has_opensim(&p),
                "GAITGEN_PYTHON {p:?} does not import opensim {OPENSIM}"
            );
            return p;
        }
        let system = PathBuf::from("python3");
        if has_opensim(&system) {
            return system;
        }
        let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join("opensim-venv");
        let python = venv.join("bin").join("python");
        if !has_opensim(&python) {
            let ok = Command::new("python3")
                .args(["-m", "venv"])
                .arg(&venv)
                .status()
                .is_ok_and(|s| s.success())
                && Command::new(&python)
                    .args(["-m", "pip", "install", "--quiet"])
                    .arg(format!("opensim=={OPENSIM}"))
                    .status()
                    .is_ok_and(|s| s.success());
            assert!(
                ok && has_opensim(&python),
                "could not install OpenSim {OPENSIM} from PyPI into {venv:?}: the OpenSim \
                 cross-checks need it (or set GAITGEN_PYTHON to a Python that has it)"
            );
        }
        python
    })
}

/// OpenSim's reference for `model` (a path from the repository's root): `samples` random states
/// from `seed`, as `tests/opensim/reference.py` prints them.
pub fn reference(model: &str, seed: u64, samples: usize) -> Value {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(python())
        .arg(root.join("tests/opensim/reference.py"))
        .arg(root.join(model))
        .arg(seed.to_string())
        .arg(samples.to_string())
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "reference.py failed on {model}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("reference.py prints JSON")
}

fn three(v: &Value) -> [f64; 3] {
    let n = numbers(v);
    [n[0], n[1], n[2]]
}

/// The model's frame named `name`.
fn frame_of<M: GaitModel<N>, const N: usize>(name: &str) -> usize {
    M::FRAME_NAMES
        .iter()
        .position(|n| *n == name)
        .unwrap_or_else(|| panic!("no frame `{name}`"))
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// Checks `model` against OpenSim 4.6 on `samples` random states of the model file `file`:
/// generalised forces (without and with three random external loads), mass matrix, centre of
/// mass and every body's pose, matched by name, to
/// `tol` relative to each quantity's largest entry (at least 1).
pub fn check_against_opensim<M: GaitModel<N> + Copy, const N: usize>(
    model: &M,
    file: &str,
    seed: u64,
    samples: usize,
    tol: f64,
) {
    let r = reference(file, seed, samples);
    let tree: Vec<&str> = r["coordinates"]
        .as_array()
        .expect("coordinates")
        .iter()
        .map(|c| c.as_str().expect("a name"))
        .collect();
    assert_eq!(tree.len(), N, "{file}: OpenSim's coordinates {tree:?}");
    // Our coordinate of each of OpenSim's, by name.
    let ours: Vec<usize> = tree
        .iter()
        .map(|name| {
            M::JOINT_NAMES
                .iter()
                .position(|n| n == name)
                .unwrap_or_else(|| panic!("{file}: no coordinate `{name}` in {:?}", M::JOINT_NAMES))
        })
        .collect();
    for (k, s) in r["samples"].as_array().expect("samples").iter().enumerate() {
        let by_name = |key: &str| -> [f64; N] {
            std::array::from_fn(|i| s[key][M::JOINT_NAMES[i]].as_f64().expect("a value"))
        };
        let (q, qd, qdd) = (by_name("q"), by_name("u"), by_name("udot"));
        let what = |x: &str| format!("{file} state {k}: {x}");
        for (body, pose) in s["bodies"].as_object().expect("bodies") {
            let f = M::FRAME_NAMES
                .iter()
                .position(|n| n == body)
                .unwrap_or_else(|| panic!("{file}: no frame `{body}`"));
            let rot: Vec<f64> = model
                .frame_rotation(f, &q)
                .iter()
                .flatten()
                .copied()
                .collect();
            let r_ref: Vec<f64> = pose["R"]
                .as_array()
                .expect("R")
                .iter()
                .flat_map(numbers)
                .collect();
            assert_close(&rot, &r_ref, tol, &what(&format!("rotation of `{body}`")));
            let p = model.frame_position(f, &q);
            assert_close(
                &p,
                &numbers(&pose["p"]),
                tol,
                &what(&format!("origin of `{body}`")),
            );
        }
        let tau = model.rnea(&q, &qd, &qdd);
        let tau_tree: Vec<f64> = ours.iter().map(|&i| tau[i]).collect();
        assert_close(
            &tau_tree,
            &numbers(&s["tau"]),
            tol,
            &what("generalised forces"),
        );
        let m = model.mass_matrix(&q);
        let m_tree: Vec<f64> = ours
            .iter()
            .flat_map(|&i| ours.iter().map(move |&j| (i, j)))
            .map(|(i, j)| m[i][j])
            .collect();
        let m_ref: Vec<f64> = s["mass_matrix"]
            .as_array()
            .expect("rows")
            .iter()
            .flat_map(numbers)
            .collect();
        assert_close(&m_tree, &m_ref, tol, &what("mass matrix"));
        assert_close(
            &model.com(&q),
            &numbers(&s["com"]),
            tol,
            &what("centre of mass"),
        );
        // With external loads applied: `tau - J^T w`, for the compiled model.
        let loads: Vec<AppliedForce> = s["loads"]
            .as_array()
            .expect("loads")
            .iter()
            .map(|l| AppliedForce {
                frame: frame_of::<M, N>(l["body"].as_str().expect("a body")),
                force: three(&l["force"]),
                point: three(&l["point"]),
                torque: three(&l["torque"]),
            })
            .collect();
        let loaded = inverse_dynamics(&compiled(*model), &q, &qd, &qdd, &loads);
        let loaded_tree: Vec<f64> = ours.iter().map(|&i| loaded[i]).collect();
        assert_close(
            &loaded_tree,
            &numbers(&s["tau_loaded"]),
            tol,
            &what("forces with loads"),
        );
    }
}

/// OpenSim 4.6's InverseDynamicsTool on a synthetic walking trial of `model` (a path from the
/// repository's root), run by `tests/opensim/trial.py` in a folder of its own: the folder, with
/// `walk_ik.mot`, `walk_grf.mot`, `external_loads.xml` and the tool's `id.sto`.
pub fn tool_on_trial(model: &str, name: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("trial-{name}"));
    std::fs::create_dir_all(&dir).expect("a folder for the trial");
    let out = Command::new(python())
        .arg(root.join("tests/opensim/trial.py"))
        .arg(root.join(model))
        .arg(&dir)
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "trial.py failed on {model}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}
