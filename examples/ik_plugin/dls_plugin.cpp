// An IK solver plugin (armkit/ik/plugin.h): damped least squares with random restarts, written
// with armkit's public API the way a user wraps their own solver for `armkit ik-bench --plugin`.
#include <armkit/ik/plugin.h>
#include <armkit/armkit.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>

struct armkit_ik_handle {
  armkit::KinematicChainPtr chain;
  armkit::ChainWorkspace ws;
};
namespace {
armkit_ik_handle* create(const char* urdf, const char* base, const char* tip, const char*,
                         char* error, size_t error_size) {
  try {  // no exception may cross the C ABI
    auto chain = armkit::KinematicChain::extract(armkit::load_robot(urdf), base, tip);
    return new armkit_ik_handle{chain, armkit::ChainWorkspace(*chain)};
  } catch (const std::exception& e) {
    std::snprintf(error, error_size, "%s", e.what());
    return nullptr;
  }
}

int solve(armkit_ik_handle* h, const double* p, const double* R, const double* seed,
          double budget_s, double* q_out) try {
  const auto stop = std::chrono::steady_clock::now() + std::chrono::duration<double>(budget_s);
  armkit::Pose target(Eigen::Translation3d(p[0], p[1], p[2]));
  target.linear() = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>(R);
  const armkit::KinematicChain& c = *h->chain;
  armkit::VecX q = Eigen::Map<const armkit::VecX>(seed, c.dof());
  std::mt19937_64 rng(1);  // restarts drawn the same on every call: the same query, the same answer
  for (int it = 1; std::chrono::steady_clock::now() < stop; ++it) {
    armkit::jacobian(c, h->ws, q);  // the tip pose is ws.X_WT (the chain has no TCP offset)
    const armkit::Vec6 e = armkit::pose_error(target, h->ws.X_WT);
    if (e.cwiseAbs().maxCoeff() < 1e-7) {
      Eigen::Map<armkit::VecX>(q_out, c.dof()) = q;
      return ARMKIT_IK_SOLVED;
    }
    const Eigen::Matrix<double, 6, 6> JJt = h->ws.J * h->ws.J.transpose();
    q += h->ws.J.transpose() * (JJt + 1e-4 * JJt.Identity()).ldlt().solve(e);  // λ² = 1e-4
    q = q.cwiseMax(c.lower()).cwiseMin(c.upper());
    for (int i = 0; it % 100 == 0 && i < c.dof(); ++i)  // restart: random within ±π and limits
      q[i] = std::uniform_real_distribution<double>(std::max(c.lower()[i], -3.14),
                                                    std::min(c.upper()[i], 3.14))(rng);
  }
  return ARMKIT_IK_NO_SOLUTION;
} catch (const std::exception&) {
  return ARMKIT_IK_ERROR;
}
auto num_joints = [](const armkit_ik_handle* h) { return h->chain->dof(); };
auto destroy = [](armkit_ik_handle* h) { delete h; };
const armkit_ik_plugin kTable = {
    ARMKIT_IK_PLUGIN_ABI_VERSION, "dls_plugin", create, num_joints, solve, destroy};
}  // namespace
extern "C" const armkit_ik_plugin* armkit_ik_plugin_v1() {
  return &kTable;
}
