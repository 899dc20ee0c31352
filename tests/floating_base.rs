//! URDF joints of several degrees of freedom (`floating`, `planar`) as chains of one-coordinate
//! joints in the documented order: the base's pose is the coordinates' (`T(x, y, z) Rz(yaw)
//! Ry(pitch) Rx(roll)` in the joint frame), the chain equals the same robot with the chain
//! written out by hand, and the dynamics conserve energy (the power of the generalised forces
//! is the rate of change of kinetic plus potential energy, by central differences).

mod common;

use common::{assert_close, Rng};
use gaitgen::{gait_model, GaitModel};

gait_model!("tests/models/floating_walker.urdf", name = Floating);
gait_model!(
    "tests/models/floating_walker_expanded.urdf",
    name = Expanded
);
gait_model!("tests/models/planar_walker.urdf", name = Planar);

type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

fn rot(axis: usize, t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
    let mut r = [[0.0; 3]; 3];
    r[axis][axis] = 1.0;
    r[i][i] = c;
    r[j][j] = c;
    r[i][j] = -s;
    r[j][i] = s;
    r
}

fn apply(r: &M3, v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| (0..3).map(|k| r[i][k] * v[k]).sum())
}

#[test]
fn a_floating_joint_is_translations_then_yaw_pitch_roll() {
    assert_eq!(
        Floating::JOINT_NAMES[..6],
        [
            "base_x",
            "base_y",
            "base_z",
            "base_yaw",
            "base_pitch",
            "base_roll"
        ]
    );
    assert!(Floating::FRAME_NAMES.iter().all(|f| !f.contains('/')));
    let pelvis = Floating::frame_index("pelvis").unwrap();
    // The joint's origin: xyz (0.1, -0.2, 0.9), rpy (0, 0, 0.3).
    let origin = rot(2, 0.3);
    let mut rng = Rng::new(7);
    for _ in 0..20 {
        let q: [f64; 14] = rng.array(-1.2, 1.2);
        let expected_rot = mul(
            &origin,
            &mul(&rot(2, q[3]), &mul(&rot(1, q[4]), &rot(0, q[5]))),
        );
        let moved = apply(&origin, [q[0], q[1], q[2]]);
        let expected_pos = [0.1 + moved[0], -0.2 + moved[1], 0.9 + moved[2]];
        let r = Floating.frame_rotation(pelvis, &q);
        for i in 0..3 {
            assert_close(&r[i], &expected_rot[i], 1e-14, "pelvis rotation");
        }
        assert_close(
            &Floating.frame_position(pelvis, &q),
            &expected_pos,
            1e-14,
            "pelvis",
        );
    }
}

#[test]
fn a_floating_joint_equals_its_chain_written_out() {
    assert_eq!(Floating::JOINT_NAMES, Expanded::JOINT_NAMES);
    let mut rng = Rng::new(11);
    for _ in 0..20 {
        let (q, qd, qdd) = (
            rng.array(-1.5, 1.5),
            rng.array(-2.0, 2.0),
            rng.array(-5.0, 5.0),
        );
        let (a, b) = (Floating.rnea(&q, &qd, &qdd), Expanded.rnea(&q, &qd, &qdd));
        assert_close(&a, &b, 1e-12, "rnea");
        let (ma, mb) = (Floating.mass_matrix(&q), Expanded.mass_matrix(&q));
        for (ra, rb) in ma.iter().zip(&mb) {
            assert_close(ra, rb, 1e-12, "mass matrix");
        }
        assert_close(
            &Floating.zmp(&q, &qd, &qdd),
            &Expanded.zmp(&q, &qd, &qdd),
            1e-12,
            "zmp",
        );
    }
}

/// `tau . qd = d/dt (qd' M qd / 2 + m g h)` along a smooth motion, by central differences.
fn conserves_energy<M: GaitModel<N>, const N: usize>(model: M, seed: u64) {
    let mut rng = Rng::new(seed);
    let (a, b, w): ([f64; N], [f64; N], [f64; N]) = (
        rng.array(-0.8, 0.8),
        rng.array(-0.5, 0.5),
        rng.array(0.5, 3.0),
    );
    let state = |t: f64| -> [[f64; N]; 3] {
        [
            std::array::from_fn(|i| a[i] + b[i] * (w[i] * t).sin()),
            std::array::from_fn(|i| b[i] * w[i] * (w[i] * t).cos()),
            std::array::from_fn(|i| -b[i] * w[i] * w[i] * (w[i] * t).sin()),
        ]
    };
    let g = M::GRAVITY;
    let energy = |t: f64| {
        let [q, qd, _] = state(t);
        let m = model.mass_matrix(&q);
        let kinetic: f64 = (0..N)
            .map(|i| (0..N).map(|j| qd[i] * m[i][j] * qd[j]).sum::<f64>())
            .sum::<f64>()
            / 2.0;
        let c = model.com(&q);
        kinetic - M::TOTAL_MASS * (0..3).map(|i| g[i] * c[i]).sum::<f64>()
    };
    for t in [0.1, 0.7, 1.3] {
        let [q, qd, qdd] = state(t);
        let tau = model.rnea(&q, &qd, &qdd);
        let power: f64 = (0..N).map(|i| tau[i] * qd[i]).sum();
        let h = 1e-4;
        // Fourth-order central difference: its error, h^4 times the fifth derivative, is far
        // below the tolerance.
        let rate = (8.0 * (energy(t + h) - energy(t - h))
            - (energy(t + 2.0 * h) - energy(t - 2.0 * h)))
            / (12.0 * h);
        assert!(
            (power - rate).abs() <= 1e-8 * power.abs().max(1.0),
            "{}: power {power} vs rate of energy {rate}",
            M::NAME
        );
    }
}

#[test]
fn the_floating_and_planar_walkers_conserve_energy() {
    conserves_energy(Floating, 3);
    conserves_energy(Planar, 5);
}

#[test]
fn a_planar_joint_about_y_is_x_z_then_pitch() {
    assert_eq!(Planar::JOINT_NAMES[..3], ["base_x", "base_z", "base_pitch"]);
    let pelvis = Planar::frame_index("pelvis").unwrap();
    let mut rng = Rng::new(9);
    for _ in 0..10 {
        let q: [f64; 11] = rng.array(-1.0, 1.0);
        let r = Planar.frame_rotation(pelvis, &q);
        let expected = rot(1, q[2]);
        for i in 0..3 {
            assert_close(&r[i], &expected[i], 1e-14, "pelvis rotation");
        }
        let p = Planar.frame_position(pelvis, &q);
        assert_close(&p, &[q[0], 0.0, 0.9 + q[1]], 1e-14, "pelvis");
    }
}
