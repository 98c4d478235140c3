// Pinocchio C++ anchor for ftarm's dynamics timings (issue 14): per-call medians of `aba`,
// `rnea` and `crba` on the same models as ftarm, header-only Pinocchio (pip `pin` +
// `cmeel-eigen`), one core.
//
// Input: a model file written by `cargo run --release -p ftarm-dynamics --example
// export_chains` (format below), i.e. the chain exactly as ftarm holds it after its URDF import
// (fixed joints folded, chain reduced to base -> tip) or its random-chain generator. Each joint
// becomes a Pinocchio revolute joint: JointModelRX/RY/RZ when the axis is +x/+y/+z (what
// Pinocchio's URDF parser makes of such axes), JointModelRevoluteUnaligned otherwise.
//
// Model file (whitespace-separated, one record per line):
//   name <name>
//   gravity gx gy gz
//   joints <n>
//   n lines: R00 R01 R02 R10 R11 R12 R20 R21 R22  px py pz  ax ay az  m  cx cy cz
//            Ixx Ixy Ixz Iyy Iyz Izz
//     (placement of joint j in the frame of joint j-1, axis in joint frame, link mass, centre
//      of mass and inertia about it in the joint frame)
//   check q[n] qd[n] qdd[n] tau[n]   (ftarm's RNEA at one state: the program checks it)
//
// Output: one JSON object on stdout:
//   {"model", "n", "aba_ns", "rnea_ns", "crba_ns", "states", "rounds", "check_rnea_max_abs"}
// where *_ns is the median over `rounds` of the mean time per call over `states` seeded states
// (q uniform in [-pi, pi], qd and tau uniform in [-1, 1]). Usage: pin_bench FILE [ROUNDS]

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace pin = pinocchio;

struct Loaded {
  std::string name;
  pin::Model model;
  Eigen::VectorXd q, qd, qdd, tau;
};

static Loaded load(const std::string &path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  Loaded out;
  std::string key;
  int n = -1;
  pin::JointIndex parent = 0;
  while (in >> key) {
    if (key == "name") {
      in >> out.name;
    } else if (key == "gravity") {
      double g[3];
      in >> g[0] >> g[1] >> g[2];
      out.model.gravity.linear(Eigen::Vector3d(g[0], g[1], g[2]));
    } else if (key == "joints") {
      in >> n;
      for (int j = 0; j < n; ++j) {
        double v[25];
        for (double &x : v)
          if (!(in >> x)) throw std::runtime_error("short joint record in " + path);
        Eigen::Matrix3d r;
        r << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
        const Eigen::Vector3d p(v[9], v[10], v[11]), a(v[12], v[13], v[14]);
        const double m = v[15];
        const Eigen::Vector3d c(v[16], v[17], v[18]);
        Eigen::Matrix3d inertia;
        inertia << v[19], v[20], v[21], v[20], v[22], v[23], v[21], v[23], v[24];
        const pin::SE3 placement(r, p);
        const std::string jname = "j" + std::to_string(j + 1);
        pin::JointIndex id;
        const double tol = 1e-12;
        if ((a - Eigen::Vector3d::UnitX()).norm() < tol)
          id = out.model.addJoint(parent, pin::JointModelRX(), placement, jname);
        else if ((a - Eigen::Vector3d::UnitY()).norm() < tol)
          id = out.model.addJoint(parent, pin::JointModelRY(), placement, jname);
        else if ((a - Eigen::Vector3d::UnitZ()).norm() < tol)
          id = out.model.addJoint(parent, pin::JointModelRZ(), placement, jname);
        else
          id = out.model.addJoint(parent, pin::JointModelRevoluteUnaligned(a.normalized()),
                                  placement, jname);
        out.model.appendBodyToJoint(id, pin::Inertia(m, c, inertia), pin::SE3::Identity());
        parent = id;
      }
    } else if (key == "check") {
      out.q.resize(n), out.qd.resize(n), out.qdd.resize(n), out.tau.resize(n);
      for (Eigen::VectorXd *v : {&out.q, &out.qd, &out.qdd, &out.tau})
        for (int j = 0; j < n; ++j) in >> (*v)[j];
    } else {
      throw std::runtime_error("unknown record '" + key + "' in " + path);
    }
  }
  if (n <= 0) throw std::runtime_error("no joints in " + path);
  return out;
}

template <class F>
static double median_ns(int rounds, int states, F &&f) {
  std::vector<double> per_call;
  per_call.reserve(rounds);
  for (int r = 0; r < rounds; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int s = 0; s < states; ++s) f(s);
    const auto t1 = std::chrono::steady_clock::now();
    per_call.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / states);
  }
  std::nth_element(per_call.begin(), per_call.begin() + rounds / 2, per_call.end());
  return per_call[rounds / 2];
}

int main(int argc, char **argv) {
  if (argc < 2) {
    std::cerr << "usage: pin_bench MODEL_FILE [ROUNDS]\n";
    return 2;
  }
  try {
    Loaded l = load(argv[1]);
    const int rounds = argc > 2 ? std::stoi(argv[2]) : 2000;
    const int states = 64;
    pin::Data data(l.model);
    const int n = l.model.nv;

    // The model is ftarm's: its RNEA at ftarm's state must agree.
    pin::rnea(l.model, data, l.q, l.qd, l.qdd);
    const double check = (data.tau - l.tau).cwiseAbs().maxCoeff();

    std::mt19937_64 rng(2026);
    std::uniform_real_distribution<double> angle(-M_PI, M_PI), unit(-1.0, 1.0);
    std::vector<Eigen::VectorXd> qs, vs, ts;
    for (int s = 0; s < states; ++s) {
      Eigen::VectorXd q(n), v(n), t(n);
      for (int j = 0; j < n; ++j) q[j] = angle(rng), v[j] = unit(rng), t[j] = unit(rng);
      qs.push_back(q), vs.push_back(v), ts.push_back(t);
    }
    volatile double sink = 0.0;
    // Warm-up (caches, branch predictors, CPU frequency).
    for (int s = 0; s < 1000; ++s) pin::aba(l.model, data, qs[s % states], vs[s % states], ts[s % states]);
    const double aba_ns = median_ns(rounds, states, [&](int s) {
      pin::aba(l.model, data, qs[s], vs[s], ts[s]);
      sink = sink + data.ddq[0];
    });
    const double rnea_ns = median_ns(rounds, states, [&](int s) {
      pin::rnea(l.model, data, qs[s], vs[s], ts[s]);
      sink = sink + data.tau[0];
    });
    const double crba_ns = median_ns(rounds, states, [&](int s) {
      pin::crba(l.model, data, qs[s]);
      sink = sink + data.M(0, 0);
    });
    std::printf(
        "{\"model\": \"%s\", \"n\": %d, \"aba_ns\": %.1f, \"rnea_ns\": %.1f, \"crba_ns\": %.1f, "
        "\"states\": %d, \"rounds\": %d, \"check_rnea_max_abs\": %.3e}\n",
        l.name.c_str(), n, aba_ns, rnea_ns, crba_ns, states, rounds, check);
    return check < 1e-8 * (1.0 + l.tau.cwiseAbs().maxCoeff()) ? 0 : 1;
  } catch (const std::exception &e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
}
