// Pinocchio C++ timings beside passim's criterion benches (`cargo bench -p passim --bench urdf`):
// crba, rnea, crba + rnea, nonLinearEffects, aba and computeJointTorqueRegressor on one URDF
// robot with a planar root joint, at the criterion bench's generic state.
//
// Built by bench/pinocchio/run.sh against the headers of the `pin` wheel and Debian's Eigen,
// with -O3 -march=native, header-only: every algorithm is instantiated in this file. The wheel
// ships no urdfdom headers, so run.sh builds each model from its URDF with the wheel's Python
// parser (planar root joint) and saves it as a Pinocchio text archive, which this program
// loads (Model::loadFromText).
//
// Usage: bench MODEL.txt NAME [CALLS] [REPEATS]; prints one JSON object.

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

namespace pin = pinocchio;

// CPU time of this thread, so that time spent descheduled on a shared machine is not counted.
static double thread_seconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static volatile double sink = 0.0;

template <class F>
static double median_per_call(F f, int calls, int repeats) {
  std::vector<double> per_call;
  for (int r = 0; r < repeats; ++r) {
    const double t0 = thread_seconds();
    for (int i = 0; i < calls; ++i) f();
    per_call.push_back((thread_seconds() - t0) / calls);
  }
  std::sort(per_call.begin(), per_call.end());
  return per_call[per_call.size() / 2];
}

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s MODEL.txt NAME [CALLS] [REPEATS]\n", argv[0]);
    return 2;
  }
  const int calls = argc > 3 ? std::atoi(argv[3]) : 20000;
  const int repeats = argc > 4 ? std::atoi(argv[4]) : 15;
  pin::Model model;
  model.loadFromText(argv[1]);
  pin::Data data(model);

  // The criterion bench's generic state: coordinate k (x, y, θ, then the joints in the
  // model's order) at 0.3 + 0.07 k, rate k at 0.5 − 0.06 k, acceleration k at −0.2 + 0.03 k.
  // Angles of planar and continuous joints become Pinocchio's (cos, sin) pairs.
  Eigen::VectorXd q(model.nq), v(model.nv), a(model.nv);
  int k = 0;
  for (pin::JointIndex j = 1; j < model.joints.size(); ++j) {
    const auto& joint = model.joints[j];
    const int iq = joint.idx_q(), nq = joint.nq(), nv = joint.nv();
    std::vector<double> coords;
    for (int c = 0; c < nv; ++c) coords.push_back(0.3 + 0.07 * (k + c));
    if (nq == nv) {
      for (int c = 0; c < nq; ++c) q[iq + c] = coords[c];
    } else if (nv == 3 && nq == 4) {  // planar: x, y, cos θ, sin θ
      q[iq] = coords[0];
      q[iq + 1] = coords[1];
      q[iq + 2] = std::cos(coords[2]);
      q[iq + 3] = std::sin(coords[2]);
    } else if (nv == 1 && nq == 2) {  // continuous: cos, sin
      q[iq] = std::cos(coords[0]);
      q[iq + 1] = std::sin(coords[0]);
    } else {
      std::fprintf(stderr, "joint %s: nq %d, nv %d not handled\n", model.names[j].c_str(), nq, nv);
      return 1;
    }
    k += nv;
  }
  for (int i = 0; i < model.nv; ++i) {
    v[i] = 0.5 - 0.06 * i;
    a[i] = -0.2 + 0.03 * i;
  }
  const Eigen::VectorXd tau = pin::rnea(model, data, q, v, a);

  const double crba = median_per_call([&] { sink = pin::crba(model, data, q)(0, 0); }, calls, repeats);
  const double rnea = median_per_call([&] { sink = pin::rnea(model, data, q, v, a)[0]; }, calls, repeats);
  const double both = median_per_call(
      [&] {
        sink = pin::crba(model, data, q)(0, 0);
        sink = pin::rnea(model, data, q, v, a)[0];
      },
      calls, repeats);
  const double nle = median_per_call([&] { sink = pin::nonLinearEffects(model, data, q, v)[0]; }, calls, repeats);
  const double aba = median_per_call([&] { sink = pin::aba(model, data, q, v, tau)[0]; }, calls, repeats);
  const double regressor = median_per_call(
      [&] { sink = pin::computeJointTorqueRegressor(model, data, q, v, a)(0, 0); }, calls, repeats);
  const auto& y = data.jointTorqueRegressor;

  std::printf(
      "{\"robot\": \"%s\", \"nq\": %d, \"nv\": %d, \"bodies\": %d, \"regressor\": [%d, %d], "
      "\"calls\": %d, \"repeats\": %d, \"us_per_call\": {\"crba\": %.4f, \"rnea\": %.4f, "
      "\"crba+rnea\": %.4f, \"nonLinearEffects\": %.4f, \"aba\": %.4f, "
      "\"computeJointTorqueRegressor\": %.4f}}\n",
      argv[2], model.nq, model.nv, (int)model.njoints - 1, (int)y.rows(), (int)y.cols(), calls,
      repeats, 1e6 * crba, 1e6 * rnea, 1e6 * both, 1e6 * nle, 1e6 * aba, 1e6 * regressor);
  return 0;
}
