//! Both arithmetics of the generated code against the interpreted oracle: the portable one
//! (plain IEEE operations, forced with `arith::force_portable`) and the fused one (FMA and AVX2
//! sines, which the other tests run on a CPU that has them). One test only: the switch is
//! process-wide, and no other test in this binary may see it flip.
#![deny(warnings, clippy::all)]

mod common;

use common::{check_against_oracle, Rng};
use gaitgen::{arith, gait_model, GaitModel};

gait_model!("models/biped4.urdf");
gait_model!("models/biped4.urdf", name = Biped4Portable, fused = false);
gait_model!("tests/models/tree3d.urdf");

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
    let portable = run(Biped4, &states);
    // `fused = false` emits exactly the portable instantiation, whatever the switch says.
    assert_eq!(bits(&run(Biped4Portable, &states)), bits(&portable));
    arith::force_portable(false);
    assert_eq!(arith::fused_available(), fused_cpu);
    check_against_oracle(Biped4, 33);
    check_against_oracle(Tree3d, 34);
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
