//! The gait optimisation: one SQP solve of the human-like gait from the default start, the full
//! multi-start, and the same solve with finite-difference derivatives instead of the generated
//! ones (what the compiler buys); then one step of the bundled 3D human from its specification
//! (`models/human.gait.toml`, the `human_walk` example's problem) and biped4's from its own.
//!
//! `cargo bench --bench sqp`

use criterion::{criterion_group, criterion_main, Criterion};
use gaitgen::paper::{self, PaperOptions};
use gaitgen::spec::GaitSpec;
use gaitgen::sqp::{self, SqpOptions};
use gaitgen::{
    gait_model, ForceDerivatives, GaitModel, RneaDerivatives, TreeModel, ZmpDerivatives,
};
use std::hint::black_box;

gait_model!("models/biped4.urdf");
gait_model!("models/human.urdf", name = Human, root = "left_sole");

/// biped4 with every derivative replaced by central differences of the generated values.
struct FdBiped4;

const H: f64 = 1e-6;

fn fd<const K: usize>(
    f: impl Fn(&[f64; 4], &[f64; 4], &[f64; 4]) -> [f64; K],
    x: [[f64; 4]; 3],
    which: usize,
) -> [[f64; 4]; K] {
    let mut out = [[0.0; 4]; K];
    for j in 0..4 {
        let (mut p, mut m) = (x, x);
        p[which][j] += H;
        m[which][j] -= H;
        let (a, b) = (f(&p[0], &p[1], &p[2]), f(&m[0], &m[1], &m[2]));
        for k in 0..K {
            out[k][j] = (a[k] - b[k]) / (2.0 * H);
        }
    }
    out
}

impl GaitModel<4> for FdBiped4 {
    const NAME: &'static str = Biped4::NAME;
    const JOINT_NAMES: [&'static str; 4] = Biped4::JOINT_NAMES;
    const FRAME_NAMES: &'static [&'static str] = Biped4::FRAME_NAMES;
    const TOTAL_MASS: f64 = Biped4::TOTAL_MASS;
    const GRAVITY: [f64; 3] = Biped4::GRAVITY;
    const TREE: TreeModel = Biped4::TREE;
    const POSITION_LIMITS: [[f64; 2]; 4] = Biped4::POSITION_LIMITS;
    const EFFORT_LIMITS: [f64; 4] = Biped4::EFFORT_LIMITS;
    const VELOCITY_LIMITS: [f64; 4] = Biped4::VELOCITY_LIMITS;

    fn rnea(&self, q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> [f64; 4] {
        Biped4.rnea(q, qd, qdd)
    }
    fn rnea_derivatives(&self, q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> RneaDerivatives<4> {
        let f = |a: &[f64; 4], b: &[f64; 4], c: &[f64; 4]| Biped4.rnea(a, b, c);
        let x = [*q, *qd, *qdd];
        RneaDerivatives {
            tau: Biped4.rnea(q, qd, qdd),
            dtau_dq: fd(f, x, 0),
            dtau_dqd: fd(f, x, 1),
            dtau_dqdd: fd(f, x, 2),
        }
    }
    fn mass_matrix(&self, q: &[f64; 4]) -> [[f64; 4]; 4] {
        Biped4.mass_matrix(q)
    }
    fn frame_position(&self, frame: usize, q: &[f64; 4]) -> [f64; 3] {
        Biped4.frame_position(frame, q)
    }
    fn frame_jacobian(&self, frame: usize, q: &[f64; 4]) -> [[f64; 4]; 3] {
        fd(
            |a, _, _| Biped4.frame_position(frame, a),
            [*q, [0.0; 4], [0.0; 4]],
            0,
        )
    }
    fn frame_rotation(&self, frame: usize, q: &[f64; 4]) -> [[f64; 3]; 3] {
        Biped4.frame_rotation(frame, q)
    }
    fn frame_angular_jacobian(&self, frame: usize, q: &[f64; 4]) -> [[f64; 4]; 3] {
        Biped4.frame_angular_jacobian(frame, q)
    }
    fn com(&self, q: &[f64; 4]) -> [f64; 3] {
        Biped4.com(q)
    }
    fn gcom(&self, q: &[f64; 4]) -> [f64; 3] {
        Biped4.gcom(q)
    }
    fn zmp(&self, q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> [f64; 3] {
        Biped4.zmp(q, qd, qdd)
    }
    fn zmp_derivatives(&self, q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> ZmpDerivatives<4> {
        let f = |a: &[f64; 4], b: &[f64; 4], c: &[f64; 4]| Biped4.zmp(a, b, c);
        let x = [*q, *qd, *qdd];
        ZmpDerivatives {
            zmp: Biped4.zmp(q, qd, qdd),
            dzmp_dq: fd(f, x, 0),
            dzmp_dqd: fd(f, x, 1),
            dzmp_dqdd: fd(f, x, 2),
        }
    }
    fn support_force(&self, q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> [f64; 3] {
        Biped4.support_force(q, qd, qdd)
    }
    fn support_force_derivatives(
        &self,
        q: &[f64; 4],
        qd: &[f64; 4],
        qdd: &[f64; 4],
    ) -> ForceDerivatives<4> {
        let f = |a: &[f64; 4], b: &[f64; 4], c: &[f64; 4]| Biped4.support_force(a, b, c);
        let x = [*q, *qd, *qdd];
        ForceDerivatives {
            force: Biped4.support_force(q, qd, qdd),
            dforce_dq: fd(f, x, 0),
            dforce_dqd: fd(f, x, 1),
            dforce_dqdd: fd(f, x, 2),
        }
    }
}

fn bench(c: &mut Criterion) {
    let problem =
        paper::biped4_problem::<Biped4>(&paper::HUMAN_LIKE, &PaperOptions::default()).unwrap();
    let one = SqpOptions::default();
    let multi = SqpOptions {
        starts: 16,
        ..SqpOptions::default()
    };
    // Iteration and QP counts, printed once beside the timings.
    for (what, opts) in [("default start", &one), ("16 starts", &multi)] {
        let s = sqp::solve(&Biped4, &problem, opts).unwrap();
        let f = sqp::solve(&FdBiped4, &problem, opts).unwrap();
        eprintln!(
            "human-like, {what}: generated {} iterations / {} QPs (J = {:.6}); finite differences {} iterations / {} QPs (J = {:.6})",
            s.iterations, s.qp_solves, s.cost, f.iterations, f.qp_solves, f.cost
        );
    }
    let mut g = c.benchmark_group("sqp/human-like");
    g.sample_size(20);
    g.bench_function("default start, generated derivatives", |b| {
        b.iter(|| sqp::solve(&Biped4, black_box(&problem), &one).unwrap())
    });
    g.bench_function("default start, finite differences", |b| {
        b.iter(|| sqp::solve(&FdBiped4, black_box(&problem), &one).unwrap())
    });
    g.sample_size(10);
    g.bench_function("16 starts, generated derivatives", |b| {
        b.iter(|| sqp::solve(&Biped4, black_box(&problem), &multi).unwrap())
    });
    g.finish();
    specified(c);
}

/// One step from a gait specification, from the specification's own start.
fn specified(c: &mut Criterion) {
    let read = |path: &str| GaitSpec::read(std::path::Path::new(path)).expect("spec reads");
    let human = read("models/human.gait.toml")
        .problem(&Human)
        .expect("problem");
    let biped4 = read("models/biped4.gait.toml")
        .problem(&Biped4)
        .expect("problem");
    let opts = SqpOptions::default();
    let h = sqp::solve(&Human, &human, &opts).unwrap();
    let b = sqp::solve(&Biped4, &biped4, &opts).unwrap();
    eprintln!(
        "specified: human {} iterations / {} QPs (J = {:.5}, KKT {:.1e}); biped4 {} / {} (J = {:.5})",
        h.iterations, h.qp_solves, h.cost, h.kkt_residual, b.iterations, b.qp_solves, b.cost
    );
    let mut g = c.benchmark_group("sqp/specified");
    g.sample_size(20);
    g.bench_function("human step, models/human.gait.toml", |b| {
        b.iter(|| sqp::solve(&Human, black_box(&human), &opts).unwrap())
    });
    g.bench_function("biped4, models/biped4.gait.toml", |b| {
        b.iter(|| sqp::solve(&Biped4, black_box(&biped4), &opts).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
