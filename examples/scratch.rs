use gaitgen::{gait_model, measures, paper, sqp, GaitModel};
gait_model!("models/biped4.urdf");
fn main() {
    for params in [paper::HUMAN_LIKE, paper::ROBOTIC] {
        let prob = paper::biped4_problem::<Biped4>(&params, &paper::PaperOptions::default()).unwrap();
        println!("init {:?}", prob.initial);
        let opts = sqp::SqpOptions { starts: 1, ..Default::default() };
        let t0 = std::time::Instant::now();
        let sol = sqp::solve(&Biped4, &prob, &opts);
        let dt = t0.elapsed();
        match sol {
            Ok(s) => {
                println!("cost {} it {} qp {} conv {} kkt {:e} viol {:e} in {:?}", s.cost, s.iterations, s.qp_solves, s.converged, s.kkt_residual, s.max_violation, dt);
                for st in &s.starts { println!("  start {:?}", st); }
                println!("coef {:?}", s.trajectory.coefficients);
                for conv in [measures::RmsConvention::default(), measures::RmsConvention::GridSamples(11)] {
                    let m = measures::evaluate(&Biped4, &s.trajectory, &prob.weights, prob.quadrature, conv, &measures::PAPER_FEET, paper::table_i_reach());
                    println!("J {:.3} pgm {:.3} dbar {:.4} dgm {:?} maxzmp {:.3}", m.cost, m.pgm, m.dbar, m.feet.iter().map(|f| (f.dgm, f.k, f.zmp_in_support, f.gcom_in_support)).collect::<Vec<_>>(), m.max_abs_zmp_x);
                }
            }
            Err(e) => println!("err {e}"),
        }
    }
}
