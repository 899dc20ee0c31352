//! The interpreted oracle: the same algorithms as the generated code, written as loops over a
//! [`TreeModel`] and run on `f64` or on dual numbers.
//!
//! It shares no code with the compiler: the joint rotation is the textbook Rodrigues formula,
//! the mass matrix comes from `n` RNEA calls (`M e_j = rnea(q, 0, e_j) - rnea(q, 0, 0)`), and the
//! derivatives from forward-mode automatic differentiation (one dual-number sweep per input).
//! It allocates and loops; it is the reference for the tests and the baseline for benchmarks.

pub mod floating;
pub mod kinematics;
pub mod rnea;
pub mod scalar;

use crate::tree::TreeModel;
use scalar::Dual;

/// Joint torques.
pub fn rnea(tree: &TreeModel, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
    rnea::rnea(tree, q, qd, qdd).tau
}

/// Mass matrix by columns: `M e_j = rnea(q, 0, e_j) - rnea(q, 0, 0)`.
pub fn mass_matrix(tree: &TreeModel, q: &[f64]) -> Vec<Vec<f64>> {
    let n = tree.dof();
    let zero = vec![0.0; n];
    let bias = rnea(tree, q, &zero, &zero);
    let mut m = vec![vec![0.0; n]; n];
    for j in 0..n {
        let mut e = zero.clone();
        e[j] = 1.0;
        let col = rnea(tree, q, &zero, &e);
        for i in 0..n {
            m[i][j] = col[i] - bias[i];
        }
    }
    m
}

/// Which input a directional derivative seeds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    /// Joint positions.
    Q,
    /// Joint velocities.
    Qd,
    /// Joint accelerations.
    Qdd,
}

/// Runs `f` on dual numbers seeded along input `which`, coordinate `j`.
fn seeded<T>(
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    which: Input,
    j: usize,
    f: impl Fn(&[Dual], &[Dual], &[Dual]) -> T,
) -> T {
    let lift = |x: &[f64], me: Input| -> Vec<Dual> {
        x.iter()
            .enumerate()
            .map(|(k, &v)| Dual::new(v, if me == which && k == j { 1.0 } else { 0.0 }))
            .collect()
    };
    f(
        &lift(q, Input::Q),
        &lift(qd, Input::Qd),
        &lift(qdd, Input::Qdd),
    )
}

/// Jacobians `[output][joint]` of a vector function, by forward-mode AD.
fn jacobians(
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    outputs: usize,
    f: impl Fn(&[Dual], &[Dual], &[Dual]) -> Vec<Dual>,
) -> [Vec<Vec<f64>>; 3] {
    let n = q.len();
    [Input::Q, Input::Qd, Input::Qdd].map(|which| {
        let mut jac = vec![vec![0.0; n]; outputs];
        for j in 0..n {
            let out = seeded(q, qd, qdd, which, j, &f);
            for (row, o) in jac.iter_mut().zip(out) {
                row[j] = o.d;
            }
        }
        jac
    })
}

/// Torques and their Jacobians w.r.t. q, qd, qdd (`[i][j] = d tau_i / d x_j`).
pub fn rnea_derivatives(
    tree: &TreeModel,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> (Vec<f64>, [Vec<Vec<f64>>; 3]) {
    let tau = rnea(tree, q, qd, qdd);
    let jac = jacobians(q, qd, qdd, tau.len(), |q, qd, qdd| {
        rnea::rnea(tree, q, qd, qdd).tau
    });
    (tau, jac)
}

/// The ZMP on the ground plane.
pub fn zmp(tree: &TreeModel, q: &[f64], qd: &[f64], qdd: &[f64]) -> [f64; 3] {
    rnea::zmp(tree, q, qd, qdd)
}

/// The ZMP and its Jacobians (`[axis][joint]`).
pub fn zmp_derivatives(
    tree: &TreeModel,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> ([f64; 3], [Vec<Vec<f64>>; 3]) {
    let z = zmp(tree, q, qd, qdd);
    let jac = jacobians(q, qd, qdd, 3, |q, qd, qdd| {
        rnea::zmp(tree, q, qd, qdd).to_vec()
    });
    (z, jac)
}

/// The support force (the root wrench's force, root frame).
pub fn support_force(tree: &TreeModel, q: &[f64], qd: &[f64], qdd: &[f64]) -> [f64; 3] {
    rnea::rnea(tree, q, qd, qdd).root_force
}

/// The support force and its Jacobians (`[axis][joint]`).
pub fn support_force_derivatives(
    tree: &TreeModel,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> ([f64; 3], [Vec<Vec<f64>>; 3]) {
    let f = support_force(tree, q, qd, qdd);
    let jac = jacobians(q, qd, qdd, 3, |q, qd, qdd| {
        rnea::rnea(tree, q, qd, qdd).root_force.to_vec()
    });
    (f, jac)
}

/// World position of a frame.
pub fn frame_position(tree: &TreeModel, frame: usize, q: &[f64]) -> [f64; 3] {
    kinematics::frame_position(tree, frame, q)
}

/// Jacobian `[axis][joint]` of a frame position.
pub fn frame_jacobian(tree: &TreeModel, frame: usize, q: &[f64]) -> Vec<Vec<f64>> {
    let zero = vec![0.0; q.len()];
    let [dq, _, _] = jacobians(q, &zero, &zero, 3, |q, _, _| {
        kinematics::frame_position(tree, frame, q).to_vec()
    });
    dq
}

/// `root_R_frame` of a frame.
pub fn frame_rotation(tree: &TreeModel, frame: usize, q: &[f64]) -> [[f64; 3]; 3] {
    kinematics::frame_rotation(tree, frame, q)
}

/// Angular Jacobian `[axis][joint]` of a frame, from the rotation's derivatives:
/// `[omega_j]x = (d R / d q_j) R^T`.
pub fn frame_angular_jacobian(tree: &TreeModel, frame: usize, q: &[f64]) -> Vec<Vec<f64>> {
    let zero = vec![0.0; q.len()];
    let r = frame_rotation(tree, frame, q);
    let columns: Vec<[f64; 3]> = (0..q.len())
        .map(|j| {
            let dr = seeded(q, &zero, &zero, Input::Q, j, |q, _, _| {
                kinematics::frame_rotation(tree, frame, q)
            })
            .map(|row| row.map(|x| x.d));
            // W = dR R^T is skew: omega = (W21, W02, W10).
            let w = |a: usize, b: usize| (0..3).map(|k| dr[a][k] * r[b][k]).sum::<f64>();
            [w(2, 1), w(0, 2), w(1, 0)]
        })
        .collect();
    (0..3)
        .map(|a| columns.iter().map(|c| c[a]).collect())
        .collect()
}

/// Centre of mass of the moving bodies.
pub fn com(tree: &TreeModel, q: &[f64]) -> [f64; 3] {
    kinematics::com(tree, q)
}

/// Ground projection of the centre of mass.
pub fn gcom(tree: &TreeModel, q: &[f64]) -> [f64; 3] {
    kinematics::gcom(tree, q)
}
