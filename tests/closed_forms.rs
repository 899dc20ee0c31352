//! biped4 against the closed forms of the paper: joint positions (eq 3), point-mass positions
//! (eq 4), torques from Lagrange's equations of the point-mass chain, ZMP (eq 10), GCOM (eq 11);
//! and the URDF and DH versions of the model against each other.

mod common;

use common::{assert_close, flat, Rng};
use gaitgen::{gait_model, GaitModel};

gait_model!("models/biped4.urdf");
gait_model!("models/biped4.dh.toml", name = Biped4Dh);
gait_model!("tests/models/biped4_modified.dh.toml");

const G: f64 = 9.81;
/// Table I: link lengths, masses, COM ratios.
const L: [f64; 4] = [0.9, 0.01, 0.43, 0.47];
const M: [f64; 4] = [13.9, 47.2, 10.6, 3.3];
const C: [f64; 4] = [0.674, 0.5, 0.445, 0.405];
/// The torso sits 0.4 m along the local y_2 axis of link 2.
const TORSO: f64 = 0.4;

/// Absolute link angles phi_k = theta_1 + ... + theta_k and their rates.
fn phis(q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> [[f64; 3]; 4] {
    let mut out = [[0.0; 3]; 4];
    let mut acc = [0.0; 3];
    for k in 0..4 {
        acc[0] += q[k];
        acc[1] += qd[k];
        acc[2] += qdd[k];
        out[k] = acc;
    }
    out
}

/// A point fixed in link `i` at (along, perp) in its local (x_i, y_i) axes, with origin at the
/// proximal joint: position, velocity, acceleration in the sagittal plane (x forward, y up),
/// and its partial derivatives w.r.t. theta_j.
struct PlanarPoint {
    pos: [f64; 2],
    acc: [f64; 2],
    jac: [[f64; 2]; 4],
}

fn planar_point(
    i: usize,
    along: f64,
    perp: f64,
    q: &[f64; 4],
    qd: &[f64; 4],
    qdd: &[f64; 4],
) -> PlanarPoint {
    let ph = phis(q, qd, qdd);
    let mut p = PlanarPoint {
        pos: [0.0; 2],
        acc: [0.0; 2],
        jac: [[0.0; 2]; 4],
    };
    // Segments: full links 0..i, then the offset inside link i.
    let mut segs: Vec<(usize, f64, f64)> = (0..i).map(|k| (k, L[k], 0.0)).collect();
    segs.push((i, along, perp));
    for (k, a, b) in segs {
        let [phi, w, wd] = ph[k];
        let (s, c) = phi.sin_cos();
        // r = a (c, s) + b (-s, c)
        p.pos[0] += a * c - b * s;
        p.pos[1] += a * s + b * c;
        // d r / d phi = a (-s, c) + b (-c, -s) = perp(r); d^2 r / d phi^2 = -r
        let dr = [-a * s - b * c, a * c - b * s];
        let rr = [a * c - b * s, a * s + b * c];
        p.acc[0] += wd * dr[0] - w * w * rr[0];
        p.acc[1] += wd * dr[1] - w * w * rr[1];
        // phi_k depends on theta_0..=theta_k with unit slope.
        for j in 0..=k {
            p.jac[j][0] += dr[0];
            p.jac[j][1] += dr[1];
        }
    }
    p
}

fn masses(q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> [PlanarPoint; 4] {
    std::array::from_fn(|i| {
        let perp = if i == 1 { TORSO } else { 0.0 };
        planar_point(i, C[i] * L[i], perp, q, qd, qdd)
    })
}

/// Lagrange's equations for point masses, `d/dt dL/dqd - dL/dq = tau` with
/// `L = sum m (|s'|^2 / 2 - g y)`, reduce to `tau_j = sum_i m_i (ds_i/dtheta_j) . (s_i'' + g e_y)`.
fn lagrange_torques(q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> [f64; 4] {
    let pts = masses(q, qd, qdd);
    std::array::from_fn(|j| {
        pts.iter()
            .zip(M)
            .map(|(p, m)| m * (p.jac[j][0] * p.acc[0] + p.jac[j][1] * (p.acc[1] + G)))
            .sum()
    })
}

/// Maps the paper's (x, y) plane to REP-103 (x, z).
fn xz(p: [f64; 2]) -> [f64; 3] {
    [p[0], 0.0, p[1]]
}

#[test]
fn joint_positions_follow_eq_3() {
    let mut rng = Rng::new(11);
    let zero = [0.0; 4];
    for _ in 0..100 {
        let q: [f64; 4] = rng.array(-3.2, 3.2);
        // p_1 (hip) = far end of the stance leg = origin of the pelvis frame, ..., p_4 the ankle.
        let frames = [
            Biped4::FRAME_PELVIS,
            Biped4::FRAME_SWING_THIGH,
            Biped4::FRAME_SWING_SHANK,
            Biped4::FRAME_SWING_ANKLE,
        ];
        for (i, f) in frames.into_iter().enumerate() {
            let p = planar_point(i, L[i], 0.0, &q, &zero, &zero).pos;
            assert_close(
                &Biped4.frame_position(f, &q),
                &xz(p),
                1e-12,
                &format!("p_{}", i + 1),
            );
        }
        let torso = planar_point(1, C[1] * L[1], TORSO, &q, &zero, &zero).pos;
        assert_close(
            &Biped4.frame_position(Biped4::FRAME_TORSO, &q),
            &xz(torso),
            1e-12,
            "s_2",
        );
    }
}

#[test]
fn torques_follow_lagranges_equations() {
    let mut rng = Rng::new(12);
    for _ in 0..200 {
        let q: [f64; 4] = rng.array(-3.2, 3.2);
        let qd: [f64; 4] = rng.array(-5.0, 5.0);
        let qdd: [f64; 4] = rng.array(-30.0, 30.0);
        let expect = lagrange_torques(&q, &qd, &qdd);
        assert_close(&Biped4.rnea(&q, &qd, &qdd), &expect, 1e-11, "tau (URDF)");
        assert_close(&Biped4Dh.rnea(&q, &qd, &qdd), &expect, 1e-11, "tau (DH)");
        assert_close(
            &Biped4Modified.rnea(&q, &qd, &qdd),
            &expect,
            1e-11,
            "tau (modified DH)",
        );
    }
}

#[test]
fn zmp_follows_eq_10_and_gcom_eq_11() {
    let mut rng = Rng::new(13);
    for _ in 0..200 {
        // Near-upright states so that the vertical reaction stays well away from zero.
        let q = [
            rng.uniform(1.2, 1.9),
            rng.uniform(-1.9, -1.2),
            rng.uniform(-2.0, -1.2),
            rng.uniform(-0.8, 0.0),
        ];
        let qd: [f64; 4] = rng.array(-2.0, 2.0);
        let qdd: [f64; 4] = rng.array(-5.0, 5.0);
        let pts = masses(&q, &qd, &qdd);
        let num: f64 = pts
            .iter()
            .zip(M)
            .map(|(p, m)| m * p.pos[0] * (p.acc[1] + G) - m * p.pos[1] * p.acc[0])
            .sum();
        let den: f64 = pts.iter().zip(M).map(|(p, m)| m * (p.acc[1] + G)).sum();
        let zmp = Biped4.zmp(&q, &qd, &qdd);
        assert_close(&zmp, &[num / den, 0.0, 0.0], 1e-12, "ZMP (eq 10)");
        let zmp_dh = Biped4Dh.zmp(&q, &qd, &qdd);
        assert_close(&[zmp_dh[0]], &[num / den], 1e-12, "ZMP_x (DH)");

        let gx: f64 = pts
            .iter()
            .zip(M)
            .map(|(p, m)| m * p.pos[0] * G)
            .sum::<f64>()
            / (M.iter().sum::<f64>() * G);
        assert_close(&Biped4.gcom(&q), &[gx, 0.0, 0.0], 1e-12, "GCOM (eq 11)");
        let cy: f64 = pts.iter().zip(M).map(|(p, m)| m * p.pos[1]).sum::<f64>() / 75.0;
        assert_close(&Biped4.com(&q), &[gx, 0.0, cy], 1e-12, "COM");
    }
}

#[test]
fn urdf_and_dh_give_the_same_joint_space_dynamics() {
    let mut rng = Rng::new(14);
    for _ in 0..100 {
        let q: [f64; 4] = rng.array(-3.2, 3.2);
        let qd: [f64; 4] = rng.array(-5.0, 5.0);
        let qdd: [f64; 4] = rng.array(-30.0, 30.0);
        let a = Biped4.rnea_derivatives(&q, &qd, &qdd);
        let b = Biped4Dh.rnea_derivatives(&q, &qd, &qdd);
        assert_close(&a.tau, &b.tau, 1e-11, "tau");
        assert_close(&flat(&a.dtau_dq), &flat(&b.dtau_dq), 1e-11, "dtau/dq");
        assert_close(&flat(&a.dtau_dqd), &flat(&b.dtau_dqd), 1e-11, "dtau/dqd");
        assert_close(&flat(&a.dtau_dqdd), &flat(&b.dtau_dqdd), 1e-11, "M");
        // The DH base has y up, the URDF root z up: the swing ankle is the same point.
        let pu = Biped4.frame_position(Biped4::FRAME_SWING_ANKLE, &q);
        let pd = Biped4Dh.frame_position(Biped4Dh::FRAME_SWING_ANKLE, &q);
        assert_close(&[pu[0], pu[2]], &[pd[0], pd[1]], 1e-12, "p_4");
        // Modified DH: frame i is on joint i, so the shank frame is the knee p_3.
        let knee = Biped4.frame_position(Biped4::FRAME_SWING_SHANK, &q);
        let km = Biped4Modified.frame_position(Biped4Modified::FRAME_SWING_SHANK, &q);
        assert_close(
            &[knee[0], knee[2]],
            &[km[0], km[1]],
            1e-12,
            "p_3 (modified DH)",
        );
        let m = Biped4Modified.mass_matrix(&q);
        assert_close(&flat(&a.dtau_dqdd), &flat(&m), 1e-11, "M (modified DH)");
    }
}
