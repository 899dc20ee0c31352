//! The forms of large bodies, on the 36-joint humanoid: every function over 1500 statements is
//! cut into parts (`NAME_pK`), instantiated in portable and in fused arithmetic, and the fused
//! Jacobians run four joints to a lane in parts of their own. Each form against the oracle; the
//! arithmetic switch is process-wide, so this binary holds one test.
#![deny(warnings, clippy::all)]

mod common;

use common::{check_against_oracle_on, Rng};
use gaitgen::{arith, gait_model, GaitModel};

gait_model!("tests/models/humanoid36.urdf");

#[test]
fn humanoid36_parts_match_the_oracle_in_both_arithmetics() {
    let fused_cpu = arith::fused_available();
    let mut rng = Rng::new(61);
    let (q, qd, qdd) = (
        rng.array::<36>(-3.0, 3.0),
        rng.array::<36>(-4.0, 4.0),
        rng.array::<36>(-20.0, 20.0),
    );
    let values = |m: Humanoid36| {
        let d = m.rnea_derivatives(&q, &qd, &qdd);
        let z = m.zmp_derivatives(&q, &qd, &qdd);
        let mut v = d.tau.to_vec();
        for jac in [d.dtau_dq, d.dtau_dqd, d.dtau_dqdd, m.mass_matrix(&q)] {
            v.extend(jac.iter().flatten());
        }
        for jac in [z.dzmp_dq, z.dzmp_dqd, z.dzmp_dqdd] {
            v.extend(jac.iter().flatten());
        }
        v
    };
    arith::force_portable(true);
    check_against_oracle_on(Humanoid36, 62, 4);
    let portable = values(Humanoid36);
    arith::force_portable(false);
    check_against_oracle_on(Humanoid36, 63, 4);
    let fused = values(Humanoid36);
    let scale = portable.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let mut differ = 0;
    for (p, f) in portable.iter().zip(&fused) {
        assert!((p - f).abs() <= 1e-12 * scale, "{p} vs {f}");
        differ += (p.to_bits() != f.to_bits()) as usize;
    }
    if fused_cpu {
        // The fused parts really ran: multiply-adds and lanes change some last bits.
        assert!(differ > 0, "fused and portable results are bit-identical");
    } else {
        assert_eq!(differ, 0, "without FMA both paths are the portable code");
    }
}
