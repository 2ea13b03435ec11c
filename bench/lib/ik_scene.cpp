// The collision-aware track's scene (see ik_scene.hpp).

#include "ik_scene.hpp"

#include <cstdio>

#include "armkit/collision/acm.hpp"
#include "armkit/collision/collision_model.hpp"
#include "armkit/model/moveit_scene.hpp"
#include "armkit/model/srdf.hpp"
#include "armkit/planning/moveit_request.hpp"

namespace armkit::bench::detail {

IkScene::IkScene(const KinematicChainPtr& chain, const std::string& scene_file,
                 const std::string& srdf)
    : chain_(chain), qm_(chain->model().neutral_configuration()) {
  const PlanningSceneDescription desc = load_moveit_scene(scene_file);
  AllowedCollisionMatrix acm;
  if (!srdf.empty()) {
    const Srdf s = load_srdf(srdf);
    for (const auto& w : validate_srdf(chain->model(), s))
      std::fprintf(stderr, "armkit: warning: %s\n", w.c_str());
    acm = AllowedCollisionMatrix::from_srdf(chain->model(), s);
  } else {
    acm = compute_acm(chain->model_ptr());
  }
  scene_ = std::make_unique<CollisionScene>(
      std::make_shared<const CollisionModel>(chain->model_ptr(), acm));
  scene_->add_scene(desc);
  ctx_ = std::make_unique<CollisionContext>(*scene_);
  name_ = desc.name.empty() ? scene_file : desc.name;
  objects_ = scene_->object_ids();
  // The scene's robot state places the joints off the chain (those of the chain are solved for).
  apply_joints(chain->model(), desc.joint_positions, desc.joint_where, "robot_state.joint_state",
               qm_);
}

bool IkScene::free(const VecX& q) const {
  chain_->write_into_model(q, qm_);
  return !scene_->in_collision(*ctx_, qm_);
}

bool IkScene::free_exact(const VecX& q) const {
  chain_->write_into_model(q, qm_);
  return !scene_->in_collision_exact(*ctx_, qm_);
}

std::function<bool(const VecX&)> IkScene::accept() const {
  return [this](const VecX& q) { return free(q); };
}

}  // namespace armkit::bench::detail
