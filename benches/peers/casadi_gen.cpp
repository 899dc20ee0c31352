// Generates CasADi C for one URDF: Pinocchio's RNEA and its analytical derivatives
// (computeRNEADerivatives) traced with Scalar = casadi::SX, written out by CasADi's code generator.
//
//   casadi_gen NAME ROBOT.urdf OUTDIR
//
// Functions in OUTDIR/NAME_casadi.c: NAME_rnea(q, v, a) -> tau, and NAME_rnea_d(q, v, a) -> (tau, dtau_dq,
// dtau_dv), with q of size nq and v, a of size nv (Pinocchio's order; matrices column-major).
#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: casadi_gen NAME ROBOT.urdf OUTDIR\n");
    return 2;
  }
  const std::string name = argv[1];
  pinocchio::Model model;
  pinocchio::urdf::buildModel(argv[2], model);
  typedef casadi::SX SX;
  typedef pinocchio::ModelTpl<SX> ADModel;
  ADModel ad_model = model.cast<SX>();
  ADModel::Data ad_data(ad_model);
  SX q = SX::sym("q", model.nq), v = SX::sym("v", model.nv), a = SX::sym("a", model.nv);
  typedef Eigen::Matrix<SX, Eigen::Dynamic, 1> VectorSX;
  VectorSX q_e(model.nq), v_e(model.nv), a_e(model.nv);
  for (int i = 0; i < model.nq; ++i) q_e[i] = q(i);
  for (int i = 0; i < model.nv; ++i) { v_e[i] = v(i); a_e[i] = a(i); }
  auto to_sx = [](const auto& m) {
    SX out = SX::zeros(m.rows(), m.cols());
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      for (Eigen::Index j = 0; j < m.cols(); ++j) out(i, j) = m(i, j);
    return out;
  };
  pinocchio::rnea(ad_model, ad_data, q_e, v_e, a_e);
  SX tau = to_sx(ad_data.tau);
  casadi::Function rnea(name + "_rnea", {q, v, a}, {tau});
  pinocchio::computeRNEADerivatives(ad_model, ad_data, q_e, v_e, a_e);
  SX dq = to_sx(ad_data.dtau_dq), dv = to_sx(ad_data.dtau_dv);
  casadi::Function rnea_d(name + "_rnea_d", {q, v, a}, {to_sx(ad_data.tau), dq, dv});
  casadi::CodeGenerator gen(name + "_casadi.c", casadi::Dict{{"with_header", false}});
  gen.add(rnea);
  gen.add(rnea_d);
  gen.generate(std::string(argv[3]) + "/");
  std::printf("%s: nq %d nv %d, rnea %lld and rnea_d %lld SX instructions\n", name.c_str(),
              int(model.nq), int(model.nv), (long long)rnea.n_instructions(),
              (long long)rnea_d.n_instructions());
  return 0;
}
