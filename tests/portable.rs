//! Both arithmetics of the generated code against the interpreted oracle: the portable one
//! (plain IEEE operations, forced with `arith::force_portable`) and the fused one (FMA and AVX2
//! sines, which the other tests run on a CPU that has them). One test of the switch only: it is
//! process-wide, and no other test in this binary may see it flip. The lane form of the fused
//! Jacobians is also run in portable arithmetic, which every CPU can, against the scalar form.
#![deny(warnings, clippy::all)]

mod common;

use common::{check_against_oracle, Rng};
use gaitgen::{arith, gait_model, GaitModel};

gait_model!("models/biped4.urdf");
gait_model!("models/biped4.urdf", name = Biped4Portable, fused = false);
gait_model!("tests/models/tree3d.urdf");
gait_model!("tests/models/biped5.dh.toml");

#[test]
fn portable_and_fused_code_both_match_the_oracle() {
    let fused_cpu = arith::fused_available();
    let mut rng = Rng::new(21);
    let states: Vec<[[f64; 4]; 3]> = (0..20)
        .map(|_| {
            [
                rng.array(-3.0, 3.0),
                rng.array(-4.0, 4.0),
                rng.array(-20.0, 20.0),
            ]
        })
        .collect();
    fn run<M: GaitModel<4>>(m: M, states: &[[[f64; 4]; 3]]) -> Vec<f64> {
        states
            .iter()
            .flat_map(|[q, qd, qdd]| {
                let d = m.rnea_derivatives(q, qd, qdd);
                let mut v = d.tau.to_vec();
                v.extend(d.dtau_dq.iter().flatten());
                v.extend(m.zmp(q, qd, qdd));
                v
            })
            .collect()
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    arith::force_portable(true);
    assert!(!arith::fused_available());
    check_against_oracle(Biped4, 31);
    check_against_oracle(Tree3d, 32);
    check_against_oracle(Biped5, 36);
    let portable = run(Biped4, &states);
    // `fused = false` emits exactly the portable instantiation, whatever the switch says.
    assert_eq!(bits(&run(Biped4Portable, &states)), bits(&portable));
    arith::force_portable(false);
    assert_eq!(arith::fused_available(), fused_cpu);
    check_against_oracle(Biped4, 33);
    check_against_oracle(Tree3d, 34);
    check_against_oracle(Biped5, 37);
    check_against_oracle(Biped4Portable, 35);
    let fused = run(Biped4, &states);
    assert_eq!(bits(&run(Biped4Portable, &states)), bits(&portable));
    let differ = portable
        .iter()
        .zip(&fused)
        .filter(|(p, f)| p.to_bits() != f.to_bits())
        .count();
    for (p, f) in portable.iter().zip(&fused) {
        assert!((p - f).abs() <= 1e-12 * (1.0 + p.abs()), "{p} vs {f}");
    }
    if fused_cpu {
        // The fused code really ran: single roundings change some last bits.
        assert!(differ > 0, "fused and portable results are bit-identical");
    } else {
        assert_eq!(differ, 0, "without FMA both paths are the portable code");
    }
}

/// The lane bodies (four derivatives to a vector, the fused code's form) and the scalar bodies
/// compute the same Jacobians, both in portable arithmetic, on any CPU.
#[test]
fn lane_and_scalar_jacobians_agree() {
    use arith::Portable;
    fn close(a: &[f64], b: &[f64], what: &str) {
        let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        for (k, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= 1e-13 * scale, "{what}[{k}]: {x} vs {y}");
        }
    }
    fn flat<const N: usize>(m: &[[f64; N]]) -> Vec<f64> {
        m.iter().flatten().copied().collect()
    }
    let mut rng = Rng::new(41);
    for _ in 0..20 {
        let (q, qd, qdd) = (
            rng.array(-3.0, 3.0),
            rng.array(-4.0, 4.0),
            rng.array(-20.0, 20.0),
        );
        let l = Biped4::rnea_derivatives_lanes::<Portable>(&q, &qd, &qdd);
        let s = Biped4::rnea_derivatives_with::<Portable>(&q, &qd, &qdd);
        assert_eq!(l.tau, s.tau, "the torques are the same scalar nodes");
        assert_eq!(l.dtau_dqdd, s.dtau_dqdd, "d tau / d qdd is scalar in both");
        close(&flat(&l.dtau_dq), &flat(&s.dtau_dq), "biped4 dtau_dq");
        close(&flat(&l.dtau_dqd), &flat(&s.dtau_dqd), "biped4 dtau_dqd");
        let l = Biped4::zmp_derivatives_lanes::<Portable>(&q, &qd, &qdd);
        let s = Biped4::zmp_derivatives_with::<Portable>(&q, &qd, &qdd);
        assert_eq!(l.zmp, s.zmp);
        close(&flat(&l.dzmp_dq), &flat(&s.dzmp_dq), "biped4 dzmp_dq");
        close(&flat(&l.dzmp_dqd), &flat(&s.dzmp_dqd), "biped4 dzmp_dqd");
        close(&flat(&l.dzmp_dqdd), &flat(&s.dzmp_dqdd), "biped4 dzmp_dqdd");
    }
    for _ in 0..20 {
        let (q, qd, qdd) = (
            rng.array(-3.0, 3.0),
            rng.array(-4.0, 4.0),
            rng.array(-20.0, 20.0),
        );
        let l = Biped5::rnea_derivatives_lanes::<Portable>(&q, &qd, &qdd);
        let s = Biped5::rnea_derivatives_with::<Portable>(&q, &qd, &qdd);
        assert_eq!(l.tau, s.tau);
        close(&flat(&l.dtau_dq), &flat(&s.dtau_dq), "biped5 dtau_dq");
        close(&flat(&l.dtau_dqd), &flat(&s.dtau_dqd), "biped5 dtau_dqd");
        let l = Biped5::zmp_derivatives_lanes::<Portable>(&q, &qd, &qdd);
        let s = Biped5::zmp_derivatives_with::<Portable>(&q, &qd, &qdd);
        close(&flat(&l.dzmp_dq), &flat(&s.dzmp_dq), "biped5 dzmp_dq");
        close(&flat(&l.dzmp_dqdd), &flat(&s.dzmp_dqdd), "biped5 dzmp_dqdd");
    }
}
