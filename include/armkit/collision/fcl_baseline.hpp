#pragma once
/// @file
/// A plain FCL checker for baselines, set up as MoveIt's FCL plugin does: one FCL object per link
/// geometry and scene shape, robot and scene each in a dynamic AABB-tree broadphase manager, the
/// robot's transforms updated on every query, and the allowed-collision matrix applied in the
/// broadphase callback. It answers like `CollisionScene::in_collision_exact` and exists to be
/// measured against.

#include <memory>

#include "armkit/collision/collision_scene.hpp"

namespace armkit {

/// Not thread-safe (the FCL objects hold transforms): one per thread.
class FclBaselineChecker {
 public:
  /// Takes the scene's geometry, objects and matrix as they are now.
  explicit FclBaselineChecker(const CollisionScene& scene);
  ~FclBaselineChecker();
  FclBaselineChecker(const FclBaselineChecker&) = delete;
  FclBaselineChecker& operator=(const FclBaselineChecker&) = delete;

  /// True if the robot at q touches itself or the scene.
  [[nodiscard]] bool in_collision(const Eigen::Ref<const VecX>& q);

  struct Impl;  ///< defined in the implementation

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace armkit
