#pragma once
// Private: what a CollisionContext holds, and the steps of a check that the scene's queries and
// the certified motion checks (certified_motion.cpp) share.

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "armkit/collision/collision_scene.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "scene_data.hpp"

namespace armkit {

struct CollisionContext::Impl {
  explicit Impl(const RobotModel& model) : robot(&model), tree(model), cell_tree(model) {}
  const RobotModel* robot;  // the model the workspaces were made for
  TreeWorkspace tree;
  const collision_detail::SceneData* scene = nullptr;  // the scene last synced to
  std::uint64_t generation = ~0ull;
  std::vector<Pose> X_WB;    // body reference frames
  std::vector<Vec3> body_c;  // the centres of the bodies' bounding spheres in the world
  std::vector<Pose> X_WG;    // geometry poses (valid where stamp == current)
  std::vector<std::uint32_t> stamp;
  std::uint32_t current = 0;
  std::uint64_t checks = 0;
  std::uint64_t exact = 0;
  std::uint64_t grid_skips = 0;  // pair tests a proven grid cell made unnecessary
  std::uint64_t motions = 0;     // motion_free queries (each also counted in checks)
  // motion_free: per joint its half change and axis at the middle (world); per body the world's
  // pose in it and how far its bounding sphere can move in the world.
  std::vector<double> joint_delta;
  std::vector<Vec3> joint_w, joint_o;
  std::vector<Pose> X_BW;
  std::vector<double> body_growth;
  std::array<Vec3, 32> ball_c;  // a run's bounding spheres (in_collision)
  std::array<double, 32> ball_r{};
  TreeWorkspace cell_tree;  // poses at a grid cell's centre
  VecX q_cell;
  // Certified motion checks (certified_motion.cpp): per body, for each joint of its chain, how
  // far a point of the body can move per unit turn of that joint, for the scene generation
  // `radii_generation`; the configuration, rates and box of the stretch being proven.
  std::vector<std::vector<double>> chain_radii;
  const collision_detail::SceneData* radii_scene = nullptr;
  std::uint64_t radii_generation = ~0ull;
  VecX cert_q, cert_rate, cert_lo, cert_hi, cert_dir;
  std::vector<collision_detail::ChainMotion::InFrame> cert_motion;  // per body, straight motions
  std::vector<double> cert_turn;                                    // per body: Σ|δ| of its chain
  std::vector<std::pair<double, int>> cert_leaves;  // leaves within reach, nearest first
  std::vector<double> cert_kappa;  // per body: m per unit of the motion's parameter
  std::uint64_t distances = 0;     // FCL distance queries of certified checks
  std::vector<std::pair<double, double>> cert_stack;  // stretches left to prove

  void sync(const collision_detail::SceneData& d) {
    if (scene == &d && generation == d.generation) return;
    if (d.robot.get() != robot)
      throw InvalidArgument("collision check: the context was made for the robot '" +
                            robot->name() + "', the scene is of '" + d.robot->name() + "'");
    scene = &d;
    X_WB.assign(d.bodies.size(), Pose::Identity());
    body_c.assign(d.bodies.size(), Vec3::Zero());
    X_WG.assign(d.geoms.size(), Pose::Identity());
    stamp.assign(d.geoms.size(), 0);
    current = 0;
    generation = d.generation;
  }
};

namespace collision_detail {

/// Poses the bodies at q and places their bounding spheres' centres (syncs the context to the
/// scene first); counts one check.
/// @throws InvalidArgument for a configuration of the wrong size.
void prepare(const RobotModel& model, const SceneData& d, CollisionContext::Impl& c,
             const Eigen::Ref<const VecX>& q);
/// The world pose of geometry g at the configuration last prepared.
const Pose& geom_pose(const SceneData& d, CollisionContext::Impl& c, int g);
/// Is the k-th pair of a body pair proven free (at the scene's padding) in every grid cell that
/// the box between q_a and q_b meets? Proves cells on their first use.
bool grid_range_free(const SceneData& d, CollisionContext::Impl& c, const BodyPair& bp, size_t k,
                     const Eigen::Ref<const VecX>& q_a, const Eigen::Ref<const VecX>& q_b);

/// Each moving joint's half change over a stretch (`half(p)` for the position p it follows, times
/// a mimic's multiplier) and its axis and origin in the world frame at the poses in `c.tree`, into
/// c.joint_delta, c.joint_w and c.joint_o; false when a prismatic joint moves (the motion bound is
/// for turning joints).
template <class HalfChange>
bool set_joint_motion(const RobotModel& model, CollisionContext::Impl& c, HalfChange half) {
  const int nj = model.num_joints();
  c.joint_delta.assign(static_cast<size_t>(nj), 0.0);
  c.joint_w.resize(static_cast<size_t>(nj));
  c.joint_o.resize(static_cast<size_t>(nj));
  for (int ji = 0; ji < nj; ++ji) {
    const Joint& j = model.joint(ji);
    const int p = j.is_mimic() ? model.joint(j.mimic.master).position_index : j.position_index;
    if (j.type == JointType::kFixed || p < 0) continue;
    const double delta = half(p) * (j.is_mimic() ? j.mimic.multiplier : 1.0);
    if (delta == 0.0) continue;
    if (j.type == JointType::kPrismatic) return false;
    const auto u = static_cast<size_t>(ji);
    const Pose& X = c.tree.X_RL[static_cast<size_t>(j.child_link)];
    c.joint_delta[u] = delta;
    c.joint_w[u] = X.linear() * j.axis;
    c.joint_o[u] = X.translation();
  }
  return true;
}

}  // namespace collision_detail
}  // namespace armkit
