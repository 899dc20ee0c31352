//! Helpers shared by the cross-check tests.
#![allow(dead_code)]

pub mod opensim;

/// A small deterministic generator (SplitMix64): reproducible random states without a dependency.
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// A random array in [lo, hi)^N.
    pub fn array<const N: usize>(&mut self, lo: f64, hi: f64) -> [f64; N] {
        std::array::from_fn(|_| self.uniform(lo, hi))
    }
}

/// Asserts `|a - b| <= tol * max(1, |b|)` element-wise (relative, with an absolute floor at the
/// scale of one unit, so that entries that are zero in theory compare to round-off).
#[track_caller]
pub fn assert_close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * scale,
            "{what}[{i}]: {x} vs {y} (diff {:e}, scale {scale})",
            (x - y).abs()
        );
    }
}

/// Flattens a row-major matrix.
pub fn flat<const R: usize, const C: usize>(m: &[[f64; C]; R]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

/// Flattens a `Vec` matrix.
pub fn flat_vec(m: &[Vec<f64>]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

use gaitgen::{oracle, GaitModel};

/// Relative tolerance of the cross-checks.
pub const TOL: f64 = 1e-10;

/// Every generated function of `model` against the interpreted oracle on 50 random states.
pub fn check_against_oracle<M: GaitModel<N>, const N: usize>(model: M, seed: u64) {
    check_against_oracle_on(model, seed, 50);
}

/// [`check_against_oracle`] on `cases` random states.
pub fn check_against_oracle_on<M: GaitModel<N>, const N: usize>(model: M, seed: u64, cases: usize) {
    let tree = &M::TREE;
    let mut rng = Rng::new(seed);
    for case in 0..cases {
        let q: [f64; N] = rng.array(-3.0, 3.0);
        let qd: [f64; N] = rng.array(-4.0, 4.0);
        let qdd: [f64; N] = rng.array(-20.0, 20.0);
        let what = |s: &str| format!("{} case {case}: {s}", M::NAME);

        let tau = model.rnea(&q, &qd, &qdd);
        assert_close(&tau, &oracle::rnea(tree, &q, &qd, &qdd), TOL, &what("rnea"));

        let d = model.rnea_derivatives(&q, &qd, &qdd);
        let (tau_o, [dq, dqd, dqdd]) = oracle::rnea_derivatives(tree, &q, &qd, &qdd);
        assert_close(&d.tau, &tau_o, TOL, &what("rnea_derivatives.tau"));
        assert_close(&flat(&d.dtau_dq), &flat_vec(&dq), TOL, &what("dtau/dq"));
        assert_close(&flat(&d.dtau_dqd), &flat_vec(&dqd), TOL, &what("dtau/dqd"));
        assert_close(
            &flat(&d.dtau_dqdd),
            &flat_vec(&dqdd),
            TOL,
            &what("dtau/dqdd"),
        );

        let m = model.mass_matrix(&q);
        assert_close(
            &flat(&m),
            &flat_vec(&oracle::mass_matrix(tree, &q)),
            TOL,
            &what("M"),
        );

        assert_close(&model.com(&q), &oracle::com(tree, &q), TOL, &what("com"));
        assert_close(&model.gcom(&q), &oracle::gcom(tree, &q), TOL, &what("gcom"));
        for f in 0..M::FRAME_NAMES.len() {
            let name = format!("frame {}", M::FRAME_NAMES[f]);
            assert_close(
                &model.frame_position(f, &q),
                &oracle::frame_position(tree, f, &q),
                TOL,
                &what(&name),
            );
            assert_close(
                &flat(&model.frame_jacobian(f, &q)),
                &flat_vec(&oracle::frame_jacobian(tree, f, &q)),
                TOL,
                &what(&format!("{name} jacobian")),
            );
            assert_close(
                &flat(&model.frame_rotation(f, &q)),
                &flat(&oracle::frame_rotation(tree, f, &q)),
                TOL,
                &what(&format!("{name} rotation")),
            );
            assert_close(
                &flat(&model.frame_angular_jacobian(f, &q)),
                &flat_vec(&oracle::frame_angular_jacobian(tree, f, &q)),
                TOL,
                &what(&format!("{name} angular jacobian")),
            );
        }

        let z = model.zmp(&q, &qd, &qdd);
        assert_close(&z, &oracle::zmp(tree, &q, &qd, &qdd), TOL, &what("zmp"));
        let zd = model.zmp_derivatives(&q, &qd, &qdd);
        let (z_o, [zq, zqd, zqdd]) = oracle::zmp_derivatives(tree, &q, &qd, &qdd);
        assert_close(&zd.zmp, &z_o, TOL, &what("zmp_derivatives.zmp"));
        // The ZMP divides by the vertical ground reaction: compare its derivatives relative to
        // their own scale, which the division amplifies.
        assert_close(&flat(&zd.dzmp_dq), &flat_vec(&zq), TOL, &what("dzmp/dq"));
        assert_close(&flat(&zd.dzmp_dqd), &flat_vec(&zqd), TOL, &what("dzmp/dqd"));
        assert_close(
            &flat(&zd.dzmp_dqdd),
            &flat_vec(&zqdd),
            TOL,
            &what("dzmp/dqdd"),
        );

        let f = model.support_force(&q, &qd, &qdd);
        assert_close(
            &f,
            &oracle::support_force(tree, &q, &qd, &qdd),
            TOL,
            &what("support force"),
        );
        let fd = model.support_force_derivatives(&q, &qd, &qdd);
        let (f_o, [fq, fqd, fqdd]) = oracle::support_force_derivatives(tree, &q, &qd, &qdd);
        assert_close(
            &fd.force,
            &f_o,
            TOL,
            &what("support_force_derivatives.force"),
        );
        assert_close(&flat(&fd.dforce_dq), &flat_vec(&fq), TOL, &what("df/dq"));
        assert_close(&flat(&fd.dforce_dqd), &flat_vec(&fqd), TOL, &what("df/dqd"));
        assert_close(
            &flat(&fd.dforce_dqdd),
            &flat_vec(&fqdd),
            TOL,
            &what("df/dqdd"),
        );
        // At rest the foot carries the weight: f = -m g, whatever the posture.
        let zero = [0.0; N];
        let rest = model.support_force(&q, &zero, &zero);
        let weight = M::GRAVITY.map(|g| -M::TOTAL_MASS * g);
        assert_close(&rest, &weight, TOL, &what("support force at rest"));
    }
}

/// The gradients of the NLP's cost and of every constraint row at `c` against central
/// differences: `|fd - exact| <= tol * max(1, |exact|)`.
pub fn check_nlp_gradients<M: GaitModel<N>, const N: usize>(
    nlp: &gaitgen::GaitNlp<'_, M, N>,
    c: &[f64],
    tol: f64,
) {
    let (_, grad) = nlp.cost(c);
    let rows = nlp.constraints(c);
    for j in 0..nlp.variables() {
        // Step relative to the coefficient's unit (t^k with t ~ 0.16 s).
        let h = 1e-6 * (1.0 + c[j].abs());
        let (mut p, mut m) = (c.to_vec(), c.to_vec());
        p[j] += h;
        m[j] -= h;
        let fd = (nlp.cost(&p).0 - nlp.cost(&m).0) / (2.0 * h);
        assert!(
            (fd - grad[j]).abs() <= tol * grad[j].abs().max(1.0),
            "dJ/dc[{j}]: {} vs fd {fd}",
            grad[j]
        );
        let (rp, rm) = (nlp.constraints(&p), nlp.constraints(&m));
        for (k, row) in rows.iter().enumerate() {
            let fd = (rp[k].value - rm[k].value) / (2.0 * h);
            assert!(
                (fd - row.gradient[j]).abs() <= tol * row.gradient[j].abs().max(1.0),
                "d({})/dc[{j}]: {} vs fd {fd}",
                row.name,
                row.gradient[j]
            );
        }
    }
}

/// A function of (q, qd, qdd).
type StateFn<'a, const N: usize, const K: usize> =
    &'a dyn Fn(&[f64; N], &[f64; N], &[f64; N]) -> [f64; K];

/// Central difference of `f` along coordinate `j` of input `which` (0 = q, 1 = qd, 2 = qdd).
fn central<const N: usize, const K: usize>(
    f: StateFn<'_, N, K>,
    x: [[f64; N]; 3],
    which: usize,
    j: usize,
    h: f64,
) -> [f64; K] {
    let mut p = x;
    let mut m = x;
    p[which][j] += h;
    m[which][j] -= h;
    let (fp, fm) = (f(&p[0], &p[1], &p[2]), f(&m[0], &m[1], &m[2]));
    std::array::from_fn(|k| (fp[k] - fm[k]) / (2.0 * h))
}

/// The exact derivatives of `rnea`, `zmp` and every frame's position against central finite
/// differences, at 20 random states.
#[allow(clippy::needless_range_loop)] // index loops mirror the [i][j] of the Jacobians
pub fn check_by_finite_differences<M: GaitModel<N>, const N: usize>(model: M, seed: u64) {
    let mut rng = Rng::new(seed);
    // Central differences have O(h^2) truncation and O(eps/h) round-off: 1e-7 relative is what
    // they can confirm; the exact derivatives themselves are checked to 1e-10 by the oracle test.
    let (h, tol) = (1e-5, 1e-7);
    for _ in 0..20 {
        let x = [
            rng.array::<N>(-2.0, 2.0),
            rng.array::<N>(-3.0, 3.0),
            rng.array::<N>(-10.0, 10.0),
        ];
        let d = model.rnea_derivatives(&x[0], &x[1], &x[2]);
        let rnea = |q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]| model.rnea(q, qd, qdd);
        let jacs = [d.dtau_dq, d.dtau_dqd, d.dtau_dqdd];
        for (which, jac) in jacs.iter().enumerate() {
            for j in 0..N {
                let fd = central(&rnea, x, which, j, h);
                let exact: Vec<f64> = (0..N).map(|i| jac[i][j]).collect();
                assert_close(
                    &exact,
                    &fd,
                    tol,
                    &format!("{} dtau/d[{which}][{j}]", M::NAME),
                );
            }
        }
        // Keep the ZMP away from a vanishing vertical reaction: scale down velocities for it.
        let xz = [x[0], x[1].map(|v| 0.1 * v), x[2].map(|v| 0.1 * v)];
        let zd = model.zmp_derivatives(&xz[0], &xz[1], &xz[2]);
        let zmp = |q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]| model.zmp(q, qd, qdd);
        for (which, jac) in [zd.dzmp_dq, zd.dzmp_dqd, zd.dzmp_dqdd].iter().enumerate() {
            for j in 0..N {
                let fd = central(&zmp, xz, which, j, h);
                let exact: Vec<f64> = (0..3).map(|k| jac[k][j]).collect();
                assert_close(
                    &exact,
                    &fd,
                    tol,
                    &format!("{} dzmp/d[{which}][{j}]", M::NAME),
                );
            }
        }
        for f in 0..M::FRAME_NAMES.len() {
            let pos = |q: &[f64; N], _: &[f64; N], _: &[f64; N]| model.frame_position(f, q);
            let jac = model.frame_jacobian(f, &x[0]);
            for j in 0..N {
                let fd = central(&pos, x, 0, j, h);
                let exact: Vec<f64> = (0..3).map(|k| jac[k][j]).collect();
                assert_close(&exact, &fd, tol, &format!("{} frame {f} jacobian", M::NAME));
            }
        }
    }
}
