// An IK solver plugin (armkit/ik/plugin.h) around KDL's ChainIkSolverPos_LMA, the way a user puts
// an existing solver beside armkit's in `armkit ik-bench --plugin`. The KDL chain is built from
// the URDF as armkit reads it (one KDL segment per joint on the path from the base to the tip);
// LMA runs from the seed, then from random restarts, until the budget is spent.
#include <armkit/ik/plugin.h>
#include <armkit/armkit.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <random>
#include <stdexcept>
#include <vector>

#include <kdl/chain.hpp>
#include <kdl/chainiksolverpos_lma.hpp>

struct armkit_ik_handle {
  KDL::Chain chain;
  std::vector<double> lower, upper;  // joint limits (rad, m), ±π for continuous joints
  std::unique_ptr<KDL::ChainIkSolverPos_LMA> lma;
  std::mt19937_64 rng;
};
namespace {

KDL::Frame to_kdl(const armkit::Pose& X) {
  const armkit::Mat3 R = X.linear();
  return KDL::Frame(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0),
                                  R(2, 1), R(2, 2)),
                    KDL::Vector(X.translation().x(), X.translation().y(), X.translation().z()));
}

// The joints on the path from `base` down to `tip`, as KDL segments.
void build_chain(const armkit::RobotModel& m, const char* base, const char* tip,
                 armkit_ik_handle& h) {
  std::vector<int> path;
  for (int link = m.link_index(tip); link != m.link_index(base);) {
    const int j = m.link(link).parent_joint;
    if (j < 0) throw std::invalid_argument(std::string(base) + " is not above " + tip);
    path.insert(path.begin(), j);
    link = m.joint(j).parent_link;
  }
  for (int ji : path) {
    const armkit::Joint& j = m.joint(ji);
    if (j.is_mimic()) throw std::invalid_argument("mimic joint '" + j.name + "' on the chain");
    const KDL::Frame F = to_kdl(j.X_PJ);
    const std::string& child = m.link(j.child_link).name;
    if (!j.is_movable()) {
      h.chain.addSegment(KDL::Segment(child, KDL::Joint(j.name, KDL::Joint::None), F));
      continue;
    }
    const KDL::Vector axis = F.M * KDL::Vector(j.axis.x(), j.axis.y(), j.axis.z());
    const auto type =
        j.type == armkit::JointType::kPrismatic ? KDL::Joint::TransAxis : KDL::Joint::RotAxis;
    h.chain.addSegment(KDL::Segment(child, KDL::Joint(j.name, F.p, axis, type), F));
    const bool continuous = j.type == armkit::JointType::kContinuous;
    h.lower.push_back(continuous ? -3.141592653589793 : j.limits.lower);
    h.upper.push_back(continuous ? 3.141592653589793 : j.limits.upper);
  }
}

armkit_ik_handle* create(const char* urdf, const char* base, const char* tip, const char*,
                         char* error, size_t error_size) {
  try {  // no exception may cross the C ABI
    auto h = std::make_unique<armkit_ik_handle>();
    armkit::LoadOptions options;
    options.require_meshes = false;  // kinematics only
    build_chain(*armkit::load_robot(urdf, options), base, tip, *h);
    h->lma = std::make_unique<KDL::ChainIkSolverPos_LMA>(h->chain, 1e-7, 500);
    return h.release();
  } catch (const std::exception& e) {
    std::snprintf(error, error_size, "%s", e.what());
    return nullptr;
  }
}

bool within(const armkit_ik_handle* h, const KDL::JntArray& q) {
  for (unsigned i = 0; i < q.rows(); ++i)
    if (q(i) < h->lower[i] || q(i) > h->upper[i]) return false;
  return true;
}

int solve(armkit_ik_handle* h, const double* p, const double* R, const double* seed,
          double budget_s, double* q_out) try {
  const auto stop = std::chrono::steady_clock::now() + std::chrono::duration<double>(budget_s);
  const KDL::Frame target(KDL::Rotation(R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8]),
                          KDL::Vector(p[0], p[1], p[2]));
  const unsigned n = h->chain.getNrOfJoints();
  KDL::JntArray start(n), q(n);
  for (unsigned i = 0; i < n; ++i) start(i) = seed[i];
  h->rng.seed(1);  // the same restarts on every call: the same query, the same answer
  while (std::chrono::steady_clock::now() < stop) {
    if (h->lma->CartToJnt(start, target, q) >= 0 && within(h, q)) {
      for (unsigned i = 0; i < n; ++i) q_out[i] = q(i);
      return ARMKIT_IK_SOLVED;
    }
    for (unsigned i = 0; i < n; ++i)
      start(i) = std::uniform_real_distribution<double>(h->lower[i], h->upper[i])(h->rng);
  }
  return ARMKIT_IK_NO_SOLUTION;
} catch (const std::exception&) {
  return ARMKIT_IK_ERROR;
}
auto num_joints = [](const armkit_ik_handle* h) {
  return static_cast<int>(h->chain.getNrOfJoints());
};
auto destroy = [](armkit_ik_handle* h) { delete h; };
const armkit_ik_plugin kTable = {
    ARMKIT_IK_PLUGIN_ABI_VERSION, "kdl_lma_plugin", create, num_joints, solve, destroy};
}  // namespace
extern "C" const armkit_ik_plugin* armkit_ik_plugin_v1() {
  return &kTable;
}
