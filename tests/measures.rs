//! The measures of any model (`measures::evaluate`) against the paper's planar formulas on
//! biped4, and the reach of eq 17 from a model's geometry.

use gaitgen::measures::ground;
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

/// The paper's planar measures of a gait, computed here from eqs 12, 15 and 30 as printed:
/// cost, PGM, dbar, and DGM per paper foot, with means over `rule` (times and weights summing to
/// one).
fn planar_measures(
    traj: &gaitgen::Trajectory<4>,
    weights: &[f64; 4],
    cost_rule: gaitgen::Quadrature,
    rule: (Vec<f64>, Vec<f64>),
    lim: impl Fn(&measures::Foot) -> f64,
) -> (f64, f64, f64, Vec<f64>) {
    let half = traj.half_period;
    let cost_rule = cost_rule.rule(-half, half);
    let cost: f64 = cost_rule
        .nodes
        .iter()
        .zip(&cost_rule.weights)
        .map(|(&t, w)| {
            let (q, qd, qdd) = traj.state(t);
            let tau = Biped4.rnea(&q, &qd, &qdd);
            w * (0..4).map(|i| weights[i] * tau[i] * tau[i]).sum::<f64>()
        })
        .sum();
    let (mut ankle, mut all, mut d2) = (0.0, 0.0, 0.0);
    for (&t, w) in rule.0.iter().zip(&rule.1) {
        let (q, qd, qdd) = traj.state(t);
        let tau = Biped4.rnea(&q, &qd, &qdd);
        ankle += w * tau[0] * tau[0];
        all += w * tau.iter().map(|x| x * x).sum::<f64>();
        let d = Biped4.zmp(&q, &qd, &qdd)[0] - Biped4.gcom(&q)[0];
        d2 += w * d * d;
    }
    let dbar = d2.sqrt();
    let dgm = PAPER_FEET.iter().map(|f| dbar / lim(f)).collect();
    (cost, 1.0 - (ankle / all).sqrt(), dbar, dgm)
}

/// On the planar biped the measures are the paper's: PGM over the one stance ankle is eq 30, the
/// ZMP and GCOM stay on the sagittal line so the distance is eq 12's, and the DGM is eq 15, for
/// both RMS conventions (the sampled one's `d_lim` the sampled RMS of eq 14's `GCOM_lim`).
#[test]
fn the_measures_reduce_to_the_papers_planar_formulas_on_biped4() {
    let problem =
        paper::biped4_problem::<Biped4>(&paper::HUMAN_LIKE, &PaperOptions::default()).unwrap();
    let sol = sqp::solve(&Biped4, &problem, &SqpOptions::default()).unwrap();
    let traj = &sol.trajectory;
    let half = traj.half_period;
    let setup = paper::measure_setup::<Biped4>(RmsConvention::default());
    assert_eq!(setup.ankle, vec![Biped4::JOINT_STANCE_ANKLE]);
    assert_eq!(setup.reach, paper::table_i_reach());
    let gauss = gaitgen::Quadrature::Gauss(48).rule(-half, half);
    let mean_weights = gauss.weights.iter().map(|w| w / (2.0 * half)).collect();
    let grid = traj.grid(11);
    let samples = (grid.clone(), vec![1.0 / 11.0; 11]);
    let sampled_lim = |f: &measures::Foot| {
        let g2: f64 = grid
            .iter()
            .map(|&t| measures::gcom_lim(f.a, f.b, half, t).powi(2) / 11.0)
            .sum();
        g2.sqrt()
    };
    let cases = [
        (
            RmsConvention::default(),
            planar_measures(
                traj,
                &problem.weights,
                problem.quadrature,
                (gauss.nodes.clone(), mean_weights),
                |f| measures::dbar_lim(f.a, f.b),
            ),
        ),
        (
            RmsConvention::GridSamples(11),
            planar_measures(
                traj,
                &problem.weights,
                problem.quadrature,
                samples,
                sampled_lim,
            ),
        ),
    ];
    for (rms, (cost, pgm, dbar, dgm)) in cases {
        let g = measures::evaluate(
            &Biped4,
            traj,
            &problem.weights,
            problem.quadrature,
            &paper::measure_setup::<Biped4>(rms),
        );
        close(g.cost, cost, "cost");
        close(g.pgm, pgm, "PGM");
        close(g.dbar, dbar, "dbar");
        close(g.dbar_sagittal, dbar, "sagittal dbar");
        for ((s, f), d) in g.soles.iter().zip(&PAPER_FEET).zip(&dgm) {
            assert_eq!(s.sole.name, f.name);
            close(s.dgm, *d, "DGM");
            close(s.dgm_sagittal, *d, "sagittal DGM");
            close(s.k, measures::k_bound(paper::table_i_reach(), f), "K");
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

/// A recorded walk's measures (`measures::recorded`, the frames of a window in, the measures
/// out) reduce to the paper's on a generated gait: biped4's human-like step sampled at the
/// trapezoid rule's nodes, measured as a window of frames, equals `measures::evaluate` with the
/// same rule (PGM, d-bar in the plane and along the heading, DGM and K on the human foot).
#[test]
fn a_recorded_window_reduces_to_the_papers_measures() {
    use gaitgen::measures::recorded::{measure, WindowFrames, WindowSetup};
    use gaitgen::trial::foot::SoleSize;
    let problem =
        paper::biped4_problem::<Biped4>(&paper::HUMAN_LIKE, &PaperOptions::default()).unwrap();
    let sol = sqp::solve(&Biped4, &problem, &SqpOptions::default()).unwrap();
    let traj = &sol.trajectory;
    let n = 801;
    let rule = gaitgen::Quadrature::Trapezoid(n);
    let time = rule.rule(-traj.half_period, traj.half_period).nodes;
    let (mut tau, mut zmp, mut gcom) = (Vec::new(), Vec::new(), Vec::new());
    for &t in &time {
        let (q, qd, qdd) = traj.state(t);
        tau.push(Biped4.rnea(&q, &qd, &qdd).to_vec());
        zmp.push(Biped4.zmp(&q, &qd, &qdd));
        gcom.push(Biped4.gcom(&q));
    }
    let frames = WindowFrames {
        time: &time,
        tau: &tau,
        zmp: &zmp,
        cop: &vec![None; n],
        gcom: &gcom,
        xcom: &gcom,
        ankle: &vec![[0.0; 3]; n],
        heading: &vec![[1.0, 0.0, 0.0]; n],
        up: [0.0, 0.0, 1.0],
    };
    let human = measures::HUMAN;
    let mut setup = paper::measure_setup::<Biped4>(RmsConvention::Integral(rule));
    setup.soles = vec![ground::Sole::from_foot(&human)];
    let window = WindowSetup {
        actuated: (0..4).collect(),
        ankle: setup.ankle.clone(),
        sole: SoleSize {
            heel: human.a,
            toe: human.b,
            width: 0.1,
        },
        reach: setup.reach,
    };
    let ours = measure(&frames, &window);
    let paper = measures::evaluate(&Biped4, traj, &problem.weights, problem.quadrature, &setup);
    close(ours.pgm, paper.pgm, "PGM");
    close(ours.dbar_zmp, paper.dbar, "dbar");
    close(ours.dbar_zmp_sagittal, paper.dbar_sagittal, "sagittal dbar");
    close(ours.dgm_zmp, paper.soles[0].dgm, "DGM");
    close(ours.k, paper.soles[0].k, "K");
    assert_eq!(ours.dgm_cop, None, "no plates, no COP");
}
