#pragma once
// Private to ik-bench: the collision-aware track's scene (`--scene`): a MoveIt planning scene
// around the benchmark's robot, its collision checks for the chain's configurations, and the
// retry loop for solvers that take no acceptance test.

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "armkit/collision/collision_scene.hpp"
#include "armkit/ik/ik.hpp"

namespace armkit::bench::detail {

/// The robot of `chain` (loaded with its meshes) in the scene of a MoveIt scene file; the
/// allowed-collision matrix from `srdf` when given, else computed (and cached) from the model.
class IkScene {
 public:
  IkScene(const KinematicChainPtr& chain, const std::string& scene_file, const std::string& srdf);

  /// Free of contact at chain configuration q: bounding spheres first, exact meshes where they
  /// touch (the same answer as the exact check). For the solvers' acceptance test.
  bool free(const VecX& q) const;
  /// Free of contact by the exact meshes on every checked pair: the benchmark's check.
  bool free_exact(const VecX& q) const;
  /// An acceptance test for IkSettings::accept (calls `free`).
  [[nodiscard]] std::function<bool(const VecX&)> accept() const;

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const std::vector<std::string>& objects() const { return objects_; }

 private:
  KinematicChainPtr chain_;
  std::unique_ptr<CollisionScene> scene_;
  std::unique_ptr<CollisionContext> ctx_;
  mutable VecX qm_;
  std::string name_;
  std::vector<std::string> objects_;
};

}  // namespace armkit::bench::detail
