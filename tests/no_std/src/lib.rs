//! A `no_std` crate with a compiled biped: what firmware links. The model is generated against
//! `robot_runtime` (gaitgen renamed), so nothing here can fall back on `::gaitgen` or on std.
#![no_std]

#[cfg(test)]
extern crate std;

robot_runtime::gait_model!("../../models/biped4.urdf", crate = ::robot_runtime);

pub use robot_runtime::GaitModel;

/// The joint torques of biped4 at `(q, qd, qdd)`: a function firmware would call.
pub fn biped4_torques(q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> [f64; 4] {
    Biped4.rnea(q, qd, qdd)
}

#[cfg(test)]
mod tests {
    use super::*;

    const Q: [f64; 4] = [1.6, -1.6, -1.7, -0.3];
    const QD: [f64; 4] = [0.5, -0.5, 2.0, -1.0];
    const QDD: [f64; 4] = [0.0, 0.0, 5.0, 3.0];

    /// The torques the `std` build's portable code computes at the same state (printed by
    /// `Biped4.rnea` in the workspace with `arith::force_portable(true)`): the portable
    /// arithmetic is the same IEEE operations in the same order on every target.
    const TAU_STD: [f64; 4] = [
        -33.85326314370366,
        5.896025735292243,
        2.326320213794829,
        -0.5743564581255519,
    ];

    #[test]
    fn without_std_the_portable_code_runs_and_agrees_with_std() {
        assert!(!robot_runtime::arith::fused_available() || cfg!(target_feature = "fma"));
        let tau = biped4_torques(&Q, &QD, &QDD);
        for (a, b) in tau.iter().zip(TAU_STD) {
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                "{tau:?} vs {TAU_STD:?}"
            );
        }
        let d = Biped4.rnea_derivatives(&Q, &QD, &QDD);
        assert_eq!(d.tau, tau);
        assert_eq!(d.dtau_dqdd, Biped4.mass_matrix(&Q));
    }

    #[test]
    fn libm_square_root_gives_the_weight() {
        let w = Biped4::weight();
        assert!((w - Biped4::TOTAL_MASS * 9.81).abs() <= 1e-12 * w);
        let f = Biped4.support_force(&Q, &[0.0; 4], &[0.0; 4]);
        assert!((f[2] - w).abs() <= 1e-9 * w);
    }
}
