//! Generated code against the interpreted oracle, in one run: rnea, rnea_derivatives, mass
//! matrix, ZMP and its derivatives, on biped4, the 6-joint 3D test tree and the 36-joint humanoid.
//!
//! `cargo bench --bench dynamics`

use criterion::{criterion_group, criterion_main, Criterion};
use gaitgen::{gait_model, oracle, GaitModel};
use std::hint::black_box;

gait_model!("models/biped4.urdf");
gait_model!("tests/models/tree3d.urdf");
gait_model!("tests/models/humanoid36.urdf");

fn state<const N: usize>() -> ([f64; N], [f64; N], [f64; N]) {
    (
        std::array::from_fn(|i| 0.3 + 0.4 * i as f64),
        std::array::from_fn(|i| -0.5 + 0.3 * i as f64),
        std::array::from_fn(|i| 1.5 - 0.7 * i as f64),
    )
}

/// One benchmark group: the generated function against its interpreted twin, in one run.
fn pair<G, I, A, B>(c: &mut Criterion, name: &str, generated: G, interpreted: I)
where
    G: Fn() -> A,
    I: Fn() -> B,
{
    let mut g = c.benchmark_group(name);
    g.bench_function("generated", |b| b.iter(&generated));
    g.bench_function("interpreted", |b| b.iter(&interpreted));
    g.finish();
}

fn model<M: GaitModel<N>, const N: usize>(c: &mut Criterion, m: M) {
    let (q, qd, qdd) = state::<N>();
    let tree = &M::TREE;
    let name = M::NAME;
    let (q, qd, qdd) = (&q, &qd, &qdd);
    let bb = |x| black_box(x);
    pair(
        c,
        &format!("{name}/rnea"),
        || m.rnea(bb(q), bb(qd), bb(qdd)),
        || oracle::rnea(tree, bb(q), bb(qd), bb(qdd)),
    );
    pair(
        c,
        &format!("{name}/rnea_derivatives"),
        || m.rnea_derivatives(bb(q), bb(qd), bb(qdd)),
        || oracle::rnea_derivatives(tree, bb(q), bb(qd), bb(qdd)),
    );
    pair(
        c,
        &format!("{name}/mass_matrix"),
        || m.mass_matrix(bb(q)),
        || oracle::mass_matrix(tree, bb(q)),
    );
    pair(
        c,
        &format!("{name}/zmp"),
        || m.zmp(bb(q), bb(qd), bb(qdd)),
        || oracle::zmp(tree, bb(q), bb(qd), bb(qdd)),
    );
    pair(
        c,
        &format!("{name}/zmp_derivatives"),
        || m.zmp_derivatives(bb(q), bb(qd), bb(qdd)),
        || oracle::zmp_derivatives(tree, bb(q), bb(qd), bb(qdd)),
    );
}

/// What the joint angles' sines and cosines cost on their own (biped4 needs four): one libm
/// call per angle against the fused, vectorised `gaitgen::trig::sin_cos` the generated code uses.
fn trig(c: &mut Criterion) {
    let (q, _, _) = state::<4>();
    let mut g = c.benchmark_group("biped4/sin_cos of 4 angles");
    g.bench_function("f64::sin_cos each", |b| {
        b.iter(|| black_box(&q).map(f64::sin_cos))
    });
    g.bench_function("gaitgen::trig::sin_cos", |b| {
        b.iter(|| gaitgen::trig::sin_cos(*black_box(&q)))
    });
    g.finish();
}

fn all(c: &mut Criterion) {
    model(c, Biped4);
    model(c, Tree3d);
    model(c, Humanoid36);
    trig(c);
}

criterion_group!(benches, all);
criterion_main!(benches);
