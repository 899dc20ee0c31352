// Times gaitgen's generated code (through its C ABI), Pinocchio 4.1 (instantiated from its
// headers with this file's flags) and CasADi 3.8's generated C on the same robots, in one
// process, in interleaved rounds. `robots.inc` (written by peers.py) lists the robots and
// declares their functions.
//
//   bench [--rounds N] [--json FILE]
//
// Each round times every (robot, implementation, function) once, in a batch of calls long
// enough for the clock (about 2 ms); the medians over the rounds are reported, with the ratios
// ours / theirs. Before timing, every implementation is checked against Pinocchio's values.
#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <vector>

typedef long long int casadi_int;
typedef int (*CasadiFn)(const double**, double**, casadi_int*, double*, int);
typedef int (*CasadiWork)(casadi_int*, casadi_int*, casadi_int*, casadi_int*);

// gaitgen's C ABI (the cdylib that peers.py generates).
struct Ours {
  size_t (*dof)();
  const char* (*joint_name)(size_t);
  void (*rnea)(const double*, const double*, const double*, double*);
  // Writes the derivatives into an opaque buffer of `rnea_d_size()` bytes (the result as Rust
  // returns it, no copy), and `rnea_d_unpack` reads it into tau and three row-major matrices.
  size_t (*rnea_d_size)();
  void (*rnea_d)(const double*, const double*, const double*, void*);
  void (*rnea_d_unpack)(const void*, double*, double*, double*, double*);
  void (*mass)(const double*, double*);
  size_t (*zmp_d_size)();
  void (*zmp_d)(const double*, const double*, const double*, void*);
};

struct Casadi {
  CasadiFn f;
  CasadiWork work;
};

struct Robot {
  const char* name;
  const char* model;  // Pinocchio's model, exported as text by peers.py
  Ours ours;
  Casadi rnea, rnea_d;
};

#include "robots.inc"  // static std::vector<Robot> robots()

// Pinocchio's model of a robot, rebuilt from the text that peers.py exports with Pinocchio's
// own URDF parser (one joint a line): the same joint models, placements and inertias, in this
// translation unit's Eigen layout.
struct JointRecord {
  std::string name, type;
  int parent;
  double axis[3], rot[9], pos[3], mass, com[3], inertia[6];
};

static std::vector<JointRecord> read_model(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<JointRecord> out;
  JointRecord r;
  while (in >> r.name >> r.parent >> r.type) {
    for (double* x : {r.axis, r.rot, r.pos})
      for (int k = 0; k < (x == r.rot ? 9 : 3); ++k) in >> x[k];
    in >> r.mass;
    for (double& x : r.com) in >> x;
    for (double& x : r.inertia) in >> x;
    out.push_back(r);
  }
  return out;
}

static void build_model(const std::string& path, pinocchio::Model& model) {
  using namespace pinocchio;
  for (const JointRecord& r : read_model(path)) {
    Eigen::Matrix3d R;
    R << r.rot[0], r.rot[1], r.rot[2], r.rot[3], r.rot[4], r.rot[5], r.rot[6], r.rot[7], r.rot[8];
    const SE3 placement(R, Eigen::Vector3d(r.pos[0], r.pos[1], r.pos[2]));
    const Eigen::Vector3d axis(r.axis[0], r.axis[1], r.axis[2]);
    JointModel jm;
    const std::string& t = r.type;
    if (t == "JointModelRX") jm = JointModelRX();
    else if (t == "JointModelRY") jm = JointModelRY();
    else if (t == "JointModelRZ") jm = JointModelRZ();
    else if (t == "JointModelRevoluteUnaligned") jm = JointModelRevoluteUnaligned(axis);
    else if (t == "JointModelRUBX") jm = JointModelRUBX();
    else if (t == "JointModelRUBY") jm = JointModelRUBY();
    else if (t == "JointModelRUBZ") jm = JointModelRUBZ();
    else if (t == "JointModelRevoluteUnboundedUnaligned") jm = JointModelRevoluteUnboundedUnaligned(axis);
    else if (t == "JointModelPX") jm = JointModelPX();
    else if (t == "JointModelPY") jm = JointModelPY();
    else if (t == "JointModelPZ") jm = JointModelPZ();
    else if (t == "JointModelPrismaticUnaligned") jm = JointModelPrismaticUnaligned(axis);
    else throw std::runtime_error(path + ": joint `" + r.name + "` of type " + t + " is not handled");
    const JointIndex id = model.addJoint(JointIndex(r.parent), jm, placement, r.name);
    Eigen::Matrix3d I;
    I << r.inertia[0], r.inertia[1], r.inertia[3], r.inertia[1], r.inertia[2], r.inertia[4],
        r.inertia[3], r.inertia[4], r.inertia[5];
    model.appendBodyToJoint(id, Inertia(r.mass, Eigen::Vector3d(r.com[0], r.com[1], r.com[2]), I),
                            SE3::Identity());
  }
}

// A CasADi function with its work arrays.
struct CasadiCall {
  CasadiFn f;
  std::vector<const double*> arg;
  std::vector<double*> res;
  std::vector<casadi_int> iw;
  std::vector<double> w;
  CasadiCall(Casadi c) : f(c.f) {
    casadi_int na, nr, niw, nw;
    c.work(&na, &nr, &niw, &nw);
    arg.resize(na);
    res.resize(nr);
    iw.resize(niw);
    w.resize(nw);
  }
  void operator()() { f(arg.data(), res.data(), iw.data(), w.data(), 0); }
};

static double max_rel(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  double scale = std::max(1.0, b.cwiseAbs().maxCoeff());
  return (a - b).cwiseAbs().maxCoeff() / scale;
}

struct Timed {
  std::string robot, impl, fn;
  std::function<void()> call;
  long reps = 1;
  std::vector<double> ns;
};

static volatile double sink;

int main(int argc, char** argv) {
  int rounds = 21;
  std::string json;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--rounds" && i + 1 < argc) rounds = std::atoi(argv[++i]);
    else if (a == "--json" && i + 1 < argc) json = argv[++i];
    else {
      std::fprintf(stderr, "bench: unknown argument `%s` (use --rounds N, --json FILE)\n", a.c_str());
      return 2;
    }
  }
  using Clock = std::chrono::steady_clock;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::vector<Timed> timed;
  struct Info { std::string name; size_t dof; double err_ours, err_casadi; };
  std::vector<Info> infos;
  // Storage that the timed closures use; kept alive for the whole run.
  std::vector<std::shared_ptr<void>> keep;
  for (const Robot& r : robots()) {
    auto model = std::make_shared<pinocchio::Model>();
    build_model(r.model, *model);
    auto data = std::make_shared<pinocchio::Data>(*model);
    keep.push_back(model);
    keep.push_back(data);
    const size_t n = r.ours.dof();
    if (size_t(model->nv) != n) {
      std::fprintf(stderr, "%s: gaitgen has %zu joints, Pinocchio %d\n", r.name, n, int(model->nv));
      return 1;
    }
    // Our joint i is Pinocchio's joint of the same name.
    std::vector<int> iq(n), iv(n), nq(n);
    for (size_t i = 0; i < n; ++i) {
      std::string name = r.ours.joint_name(i);
      if (!model->existJointName(name)) {
        std::fprintf(stderr, "%s: Pinocchio has no joint `%s`\n", r.name, name.c_str());
        return 1;
      }
      auto id = model->getJointId(name);
      iq[i] = model->joints[id].idx_q();
      iv[i] = model->joints[id].idx_v();
      nq[i] = model->joints[id].nq();
    }
    auto st = std::make_shared<std::vector<double>>(3 * n);
    keep.push_back(st);
    double* q = st->data();
    double* qd = q + n;
    double* qdd = qd + n;
    for (size_t i = 0; i < 3 * n; ++i) (*st)[i] = uni(rng) * (i < n ? 1.0 : 2.0);
    auto pq = std::make_shared<Eigen::VectorXd>(model->nq);
    auto pv = std::make_shared<Eigen::VectorXd>(model->nv);
    auto pa = std::make_shared<Eigen::VectorXd>(model->nv);
    keep.push_back(pq); keep.push_back(pv); keep.push_back(pa);
    for (size_t i = 0; i < n; ++i) {
      if (nq[i] == 2) {  // continuous joint: (cos, sin)
        (*pq)[iq[i]] = std::cos(q[i]);
        (*pq)[iq[i] + 1] = std::sin(q[i]);
      } else {
        (*pq)[iq[i]] = q[i];
      }
      (*pv)[iv[i]] = qd[i];
      (*pa)[iv[i]] = qdd[i];
    }
    // Pinocchio's values, in our joint order.
    Eigen::VectorXd tau_p = pinocchio::rnea(*model, *data, *pq, *pv, *pa);
    Eigen::MatrixXd dq_p(n, n), dv_p(n, n), da_p(n, n);
    pinocchio::computeRNEADerivatives(*model, *data, *pq, *pv, *pa, dq_p, dv_p, da_p);
    Eigen::MatrixXd m_p = pinocchio::crba(*model, *data, *pq);
    m_p.triangularView<Eigen::StrictlyLower>() = m_p.transpose();
    auto reorder = [&](const Eigen::MatrixXd& m) {
      Eigen::MatrixXd out(n, n);
      for (size_t i = 0; i < n; ++i)
        for (size_t j = 0; j < n; ++j) out(i, j) = m(iv[i], iv[j]);
      return out;
    };
    Eigen::VectorXd tau_pr(n);
    for (size_t i = 0; i < n; ++i) tau_pr[i] = tau_p[iv[i]];
    // Ours.
    typedef Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> RowMat;
    Eigen::VectorXd tau_o(n);
    r.ours.rnea(q, qd, qdd, tau_o.data());
    auto dbuf = std::make_shared<std::vector<char>>(r.ours.rnea_d_size());
    auto zbuf = std::make_shared<std::vector<char>>(r.ours.zmp_d_size());
    keep.push_back(dbuf); keep.push_back(zbuf);
    r.ours.rnea_d(q, qd, qdd, dbuf->data());
    Eigen::VectorXd tau_d(n);
    RowMat dq_o(n, n), dv_o(n, n), da_o(n, n), m_o(n, n);
    r.ours.rnea_d_unpack(dbuf->data(), tau_d.data(), dq_o.data(), dv_o.data(), da_o.data());
    r.ours.mass(q, m_o.data());
    double err = std::max({max_rel(tau_o, tau_pr), max_rel(tau_d, tau_pr),
                           max_rel(dq_o, reorder(dq_p)), max_rel(dv_o, reorder(dv_p)),
                           max_rel(da_o, reorder(m_p)), max_rel(m_o, reorder(m_p))});
    // CasADi, in Pinocchio's order.
    auto c_rnea = std::make_shared<CasadiCall>(r.rnea);
    auto c_rnea_d = std::make_shared<CasadiCall>(r.rnea_d);
    keep.push_back(c_rnea); keep.push_back(c_rnea_d);
    auto c_out = std::make_shared<std::vector<double>>(n + 2 * n * n);
    keep.push_back(c_out);
    for (auto* c : {c_rnea.get(), c_rnea_d.get()}) {
      c->arg[0] = pq->data(); c->arg[1] = pv->data(); c->arg[2] = pa->data();
    }
    c_rnea->res[0] = c_out->data();
    c_rnea_d->res[0] = c_out->data();
    c_rnea_d->res[1] = c_out->data() + n;
    c_rnea_d->res[2] = c_out->data() + n + n * n;
    (*c_rnea_d)();
    Eigen::Map<Eigen::VectorXd> tau_c(c_out->data(), n);
    Eigen::Map<Eigen::MatrixXd> dq_c(c_out->data() + n, n, n), dv_c(c_out->data() + n + n * n, n, n);
    double err_c = std::max({max_rel(tau_c, tau_p), max_rel(dq_c, dq_p), max_rel(dv_c, dv_p)});
    infos.push_back({r.name, n, err, err_c});
    std::printf("%-12s %2zu joints: max relative difference to Pinocchio: gaitgen %.1e, CasADi %.1e\n",
                r.name, n, err, err_c);

    auto add = [&](const char* impl, const char* fn, std::function<void()> f) {
      timed.push_back({r.name, impl, fn, std::move(f)});
    };
    const Ours o = r.ours;
    char* db = dbuf->data();
    char* zb = zbuf->data();
    double* to = c_out->data();
    add("gaitgen", "rnea", [=] { o.rnea(q, qd, qdd, to); });
    add("gaitgen", "rnea_derivatives", [=] { o.rnea_d(q, qd, qdd, db); });
    add("gaitgen", "mass_matrix", [=] { o.mass(q, to); });
    add("gaitgen", "zmp_derivatives", [=] { o.zmp_d(q, qd, qdd, zb); });
    pinocchio::Model* mp = model.get();
    pinocchio::Data* dp = data.get();
    auto dq_buf = std::make_shared<Eigen::MatrixXd>(Eigen::MatrixXd::Zero(n, n));
    auto dv_buf = std::make_shared<Eigen::MatrixXd>(Eigen::MatrixXd::Zero(n, n));
    auto da_buf = std::make_shared<Eigen::MatrixXd>(Eigen::MatrixXd::Zero(n, n));
    keep.push_back(dq_buf); keep.push_back(dv_buf); keep.push_back(da_buf);
    Eigen::VectorXd* qp = pq.get();
    Eigen::VectorXd* vp = pv.get();
    Eigen::VectorXd* ap = pa.get();
    add("pinocchio", "rnea", [=] { pinocchio::rnea(*mp, *dp, *qp, *vp, *ap); });
    add("pinocchio", "rnea_derivatives", [=] {
      pinocchio::computeRNEADerivatives(*mp, *dp, *qp, *vp, *ap, *dq_buf, *dv_buf, *da_buf);
    });
    add("pinocchio", "crba", [=] { pinocchio::crba(*mp, *dp, *qp); });
    CasadiCall* cr = c_rnea.get();
    CasadiCall* crd = c_rnea_d.get();
    add("casadi", "rnea", [=] { (*cr)(); });
    add("casadi", "rnea_derivatives", [=] { (*crd)(); });
  }
  // Batch sizes: about 2 ms a batch.
  for (Timed& t : timed) {
    long reps = 1;
    for (;;) {
      auto t0 = Clock::now();
      for (long k = 0; k < reps; ++k) t.call();
      double s = std::chrono::duration<double>(Clock::now() - t0).count();
      if (s > 2e-3 || reps > (1L << 26)) break;
      reps *= 2;
    }
    t.reps = reps;
  }
  for (int round = 0; round < rounds; ++round) {
    for (Timed& t : timed) {
      auto t0 = Clock::now();
      for (long k = 0; k < t.reps; ++k) t.call();
      double s = std::chrono::duration<double>(Clock::now() - t0).count();
      t.ns.push_back(1e9 * s / t.reps);
    }
  }
  std::map<std::string, double> med;
  for (Timed& t : timed) {
    std::sort(t.ns.begin(), t.ns.end());
    med[t.robot + "/" + t.impl + "/" + t.fn] = t.ns[t.ns.size() / 2];
  }
  auto m = [&](const std::string& robot, const char* impl, const char* fn) {
    return med[robot + "/" + impl + "/" + fn];
  };
  std::printf("\nmedians of %d interleaved rounds, ns; ratios ours / theirs\n", rounds);
  std::printf("%-12s %3s | %9s %9s %5s | %9s %9s %9s %5s %5s | %8s %8s %5s | %9s %5s\n", "robot", "dof",
              "rnea", "CasADi", "r", "rnea_d", "CasADi", "Pinocchio", "r_C", "r_P", "M", "crba", "r",
              "zmp_d", "z/r");
  FILE* out = json.empty() ? nullptr : std::fopen(json.c_str(), "w");
  if (out) std::fprintf(out, "{\n  \"rounds\": %d,\n  \"robots\": [\n", rounds);
  for (size_t k = 0; k < infos.size(); ++k) {
    const std::string& r = infos[k].name;
    double rn = m(r, "gaitgen", "rnea"), rn_c = m(r, "casadi", "rnea");
    double rd = m(r, "gaitgen", "rnea_derivatives"), rd_c = m(r, "casadi", "rnea_derivatives"),
           rd_p = m(r, "pinocchio", "rnea_derivatives");
    double mm = m(r, "gaitgen", "mass_matrix"), crba = m(r, "pinocchio", "crba");
    double zd = m(r, "gaitgen", "zmp_derivatives");
    std::printf("%-12s %3zu | %9.0f %9.0f %5.2f | %9.0f %9.0f %9.0f %5.2f %5.2f | %8.0f %8.0f %5.2f | %9.0f %5.2f\n",
                r.c_str(), infos[k].dof, rn, rn_c, rn / rn_c, rd, rd_c, rd_p, rd / rd_c, rd / rd_p, mm,
                crba, mm / crba, zd, zd / rd);
    if (out) {
      std::fprintf(out,
                   "    {\"robot\": \"%s\", \"dof\": %zu, \"max_rel_diff_to_pinocchio\": {\"gaitgen\": %.3e, \"casadi\": %.3e},\n"
                   "     \"ns\": {\"gaitgen\": {\"rnea\": %.1f, \"rnea_derivatives\": %.1f, \"mass_matrix\": %.1f, \"zmp_derivatives\": %.1f},\n"
                   "            \"casadi\": {\"rnea\": %.1f, \"rnea_derivatives\": %.1f},\n"
                   "            \"pinocchio\": {\"rnea\": %.1f, \"rnea_derivatives\": %.1f, \"crba\": %.1f}},\n"
                   "     \"ratios\": {\"rnea_vs_casadi\": %.3f, \"rnea_derivatives_vs_casadi\": %.3f, \"rnea_derivatives_vs_pinocchio\": %.3f,\n"
                   "                \"mass_matrix_vs_crba\": %.3f, \"zmp_derivatives_vs_rnea_derivatives\": %.3f}}%s\n",
                   r.c_str(), infos[k].dof, infos[k].err_ours, infos[k].err_casadi, rn, rd, mm, zd, rn_c, rd_c,
                   m(r, "pinocchio", "rnea"), rd_p, crba, rn / rn_c, rd / rd_c, rd / rd_p, mm / crba, zd / rd,
                   k + 1 < infos.size() ? "," : "");
    }
  }
  if (out) {
    std::fprintf(out, "  ]\n}\n");
    std::fclose(out);
  }
  sink = 0;
  return 0;
}
