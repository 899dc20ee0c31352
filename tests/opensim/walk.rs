//! The shipped walk (models/opensim/walk, made by models/opensim/make_walk.py): its ground
//! reactions are the wrench OpenSim 4.6 says the motion needs, so the ZMP that gaitgen computes
//! from the kinematics must land on the plates' centre of pressure, but for the 6 Hz filter and
//! the plates' noise; and every path to the measures (compiled, run time) gives the same numbers.

use super::Gait2392;
use gaitgen::trial::analysis::{analyse, AnalysisOptions};
use gaitgen::trial::dynamics::{compiled, Multibody};
use gaitgen::trial::motion::Trial;
use gaitgen::GaitModel;
use std::path::{Path, PathBuf};

fn walk(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models/opensim/walk")
        .join(file)
}

fn read<M: Multibody + ?Sized>(model: &M, cutoff: Option<f64>) -> Trial {
    Trial::read(
        model,
        &walk("walk_ik.mot"),
        Some(&walk("external_loads.xml")),
        None,
        cutoff,
        None,
    )
    .expect("the shipped walk reads")
}

/// Four single-support windows, alternating feet, on the ankle and subtalar joints; the ZMP
/// from the kinematics within 1 cm RMS of the measured COP in each (seen: 4.4-5.4 mm; 1.5 mm
/// unfiltered, the plates' 1 mm noise). A ZMP on the wrong plane, of the wrong sign or without the bodies' rotational inertia
/// is centimetres to metres off.
#[test]
fn the_zmp_from_the_kinematics_lands_on_the_plates_cop() {
    let model = compiled(Gait2392);
    for (cutoff, bound) in [(Some(6.0), 0.01), (None, 0.003)] {
        let trial = read(&model, cutoff);
        let a = analyse(&model, &trial, &AnalysisOptions::default()).expect("analysed");
        let sides: Vec<&str> = a.windows.iter().map(|w| w.stance.as_str()).collect();
        assert_eq!(sides, ["calcn_r", "calcn_l", "calcn_r", "calcn_l"]);
        for w in &a.windows {
            let m = &w.measures;
            let d = m.zmp_cop_rms.expect("a COP in single support");
            println!(
                "window {} ({cutoff:?} Hz): ZMP-COP {:.2} mm",
                w.index,
                1e3 * d
            );
            assert!(d < bound, "window {}: ZMP-COP RMS {d} m", w.index);
            // Minkowski: the two RMS distances from the GCOM differ by at most the RMS ZMP-COP.
            assert!((m.dbar_zmp - m.dbar_cop.unwrap()).abs() <= d + 1e-12);
            assert_eq!(w.ankle_joints[0], format!("ankle_angle_{}", &w.stance[6..]));
            assert!(m.pgm > 0.0 && m.pgm < 1.0 && m.k > m.dgm_zmp);
        }
        // The residuals: the wrench the plates apply is the one the motion needs.
        let f = &a.frames;
        let weight = Gait2392::weight();
        for &j in &a.residuals[3..] {
            let rms = (f.tau.iter().map(|t| t[j] * t[j]).sum::<f64>() / f.tau.len() as f64).sqrt();
            assert!(rms < 0.05 * weight, "{}: {rms} N", Gait2392::JOINT_NAMES[j]);
        }
    }
}

/// The model read at run time (what `gaitgen analyse` uses) gives the compiled model's frames
/// and measures to 1e-12.
#[test]
fn the_run_time_model_measures_as_the_compiled_one() {
    let compiled = compiled(Gait2392);
    let runtime = gaitgen::runtime::read(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("models/opensim/gait2392_subject01.osim"),
    )
    .expect("the model reads");
    let options = AnalysisOptions::default();
    let a = analyse(&compiled, &read(&compiled, Some(6.0)), &options).unwrap();
    let b = analyse(&runtime, &read(&runtime, Some(6.0)), &options).unwrap();
    let same = |x: f64, y: f64, what: &str| {
        assert!(
            (x - y).abs() <= 1e-12 * x.abs().max(1.0),
            "{what}: {x} vs {y}"
        )
    };
    for k in 0..a.frames.time.len() {
        for (x, y) in a.frames.tau[k].iter().zip(&b.frames.tau[k]) {
            same(*x, *y, "moment");
        }
        for i in 0..3 {
            same(a.frames.zmp[k][i], b.frames.zmp[k][i], "ZMP");
            same(a.frames.xcom[k][i], b.frames.xcom[k][i], "XCoM");
            let (u, v) = (a.frames.com_velocity[k][i], b.frames.com_velocity[k][i]);
            same(u, v, "COM velocity (dual numbers against the forward pass)");
        }
    }
    assert_eq!(a.windows.len(), b.windows.len());
    for (x, y) in a.windows.iter().zip(&b.windows) {
        let (m, n) = (&x.measures, &y.measures);
        for (p, q, what) in [
            (m.pgm, n.pgm, "PGM"),
            (m.dgm_zmp, n.dgm_zmp, "DGM"),
            (m.k, n.k, "K"),
            (m.mos_ap_min, n.mos_ap_min, "MoS AP"),
            (m.mos_ml_min, n.mos_ml_min, "MoS ML"),
        ] {
            same(p, q, what);
        }
    }
}

/// The centre of mass's velocity (the XCoM's) is the derivative of its position: against
/// central differences along the state's velocity.
#[test]
fn the_com_velocity_is_the_derivative_of_the_com() {
    let model = compiled(Gait2392);
    let trial = read(&model, Some(6.0));
    for k in [10, 60, 150] {
        let (q, qd) = (&trial.q[k], &trial.qd[k]);
        let h = 1e-6;
        let at = |s: f64| {
            let x: Vec<f64> = q.iter().zip(qd).map(|(q, v)| q + s * v).collect();
            model.com(&x)
        };
        let (a, b) = (at(h), at(-h));
        let v = model.com_velocity(q, qd);
        for i in 0..3 {
            let fd = (a[i] - b[i]) / (2.0 * h);
            assert!(
                (v[i] - fd).abs() < 1e-7,
                "frame {k} axis {i}: {} vs {fd}",
                v[i]
            );
        }
    }
}
