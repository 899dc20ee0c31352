//! The measures for any model (`measures::ground`) against the paper's planar definitions on
//! biped4, and the reach of eq 17 from a model's geometry.

use gaitgen::measures::ground::{self, Sole};
use gaitgen::measures::{self, RmsConvention, PAPER_FEET};
use gaitgen::paper::{self, PaperOptions};
use gaitgen::{gait_model, sqp, GaitModel, SqpOptions};

gait_model!("models/biped4.urdf");
gait_model!("models/human.urdf", name = Human, root = "left_sole");

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-12 * b.abs().max(1.0),
        "{what}: {a} vs {b}"
    );
}

/// On the planar biped the ground-plane measures are the paper's: PGM over the one stance
/// ankle is eq 30, the ZMP and GCOM stay on the sagittal line so the distance is eq 12's, and
/// the DGM is eq 15, for both RMS conventions.
#[test]
fn ground_measures_reduce_to_the_papers_on_biped4() {
    let problem =
        paper::biped4_problem::<Biped4>(&paper::HUMAN_LIKE, &PaperOptions::default()).unwrap();
    let sol = sqp::solve(&Biped4, &problem, &SqpOptions::default()).unwrap();
    let ankle = ground::stance_ankle::<Biped4, 4>();
    assert_eq!(ankle, vec![Biped4::JOINT_STANCE_ANKLE]);
    let soles: Vec<Sole> = PAPER_FEET.iter().map(Sole::from_foot).collect();
    for rms in [RmsConvention::default(), RmsConvention::GridSamples(11)] {
        let paper = measures::evaluate(
            &Biped4,
            &sol.trajectory,
            &problem.weights,
            problem.quadrature,
            rms,
            &PAPER_FEET,
            paper::table_i_reach(),
        );
        let g = ground::evaluate(
            &Biped4,
            &sol.trajectory,
            &problem.weights,
            problem.quadrature,
            rms,
            &ankle,
            &soles,
            (0, 1),
        );
        close(g.cost, paper.cost, "cost");
        close(g.pgm, paper.pgm, "PGM");
        close(g.dbar, paper.dbar, "dbar");
        close(g.dbar_sagittal, paper.dbar, "sagittal dbar");
        close(g.max_abs_zmp[0], paper.max_abs_zmp_x, "max |ZMP_x|");
        for (s, f) in g.soles.iter().zip(&paper.feet) {
            close(s.dgm, f.dgm, "DGM");
            close(s.dgm_sagittal, f.dgm, "sagittal DGM");
            assert_eq!(s.zmp_in_support, f.zmp_in_support);
            assert_eq!(s.gcom_in_support, f.gcom_in_support);
        }
    }
}

/// Eq 17's reach from the tree is the paper's formula with the model's own centre-of-mass
/// distances: biped4's upper-body mass sits 0.4 m off its 1 cm hip link (Table I), which the
/// paper's 0.905 m counts as 0.005 m along it.
#[test]
fn reach_comes_from_the_model_geometry() {
    let c2 = (0.005f64.powi(2) + 0.4f64.powi(2)).sqrt() / paper::TABLE_I_LENGTHS[1];
    let mut ratios = paper::TABLE_I_RATIOS;
    ratios[1] = c2;
    let expected =
        measures::extended_com_reach(&paper::TABLE_I_LENGTHS, &paper::TABLE_I_MASSES, &ratios);
    close(ground::reach::<Biped4, 4>(), expected, "biped4 reach");
    assert!((paper::table_i_reach() - 0.905).abs() < 5e-4);
    // The human: every segment hangs from the sole through the left leg.
    let r = ground::reach::<Human, 15>();
    assert!(r > 0.9 && r < 1.6, "human reach {r}");
}

#[test]
fn the_stance_ankle_is_the_joints_below_the_first_massive_body() {
    let names: Vec<&str> = ground::stance_ankle::<Human, 15>()
        .into_iter()
        .map(|j| Human::JOINT_NAMES[j])
        .collect();
    assert_eq!(names, ["left_ankle_inversion", "left_ankle_dorsiflexion"]);
}
