#include "armkit/collision/fcl_baseline.hpp"

#include <fcl/fcl.h>

#include <vector>

#include "armkit/core/error.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "scene_data.hpp"

namespace armkit {

struct FclBaselineChecker::Impl {
  Impl(const CollisionScene& s) : source(s), tree(s.model()) {}
  const CollisionScene& source;  // the scene it was built from
  TreeWorkspace tree;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> robot, scene;
  // Which pairs are checked: robot geometry × robot geometry, robot geometry × scene object.
  std::vector<char> self_checked, scene_checked;
  std::vector<int> scene_object;  // scene FCL object -> scene object index
  int n = 0, m = 0;
  fcl::DynamicAABBTreeCollisionManagerd robot_manager, scene_manager;
  bool hit = false;
};

namespace {

// FCL user data: robot objects carry 1 + geometry index, scene objects -(1 + shape index).
intptr_t tag(const fcl::CollisionObjectd* o) {
  return reinterpret_cast<intptr_t>(o->getUserData());
}

bool callback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data) {
  auto& s = *static_cast<FclBaselineChecker::Impl*>(data);
  if (s.hit) return true;
  intptr_t a = tag(o1), b = tag(o2);
  if (a < 0 && b < 0) return false;
  if (a < 0) std::swap(a, b);
  const auto i = static_cast<size_t>(a - 1);
  if (b > 0) {
    if (!s.self_checked[i * static_cast<size_t>(s.n) + static_cast<size_t>(b - 1)]) return false;
  } else {
    const auto obj = static_cast<size_t>(s.scene_object[static_cast<size_t>(-b - 1)]);
    if (!s.scene_checked[i * static_cast<size_t>(s.m) + obj]) return false;
  }
  fcl::CollisionRequestd req;
  fcl::CollisionResultd res;
  if (fcl::collide(o1, o2, req, res) > 0) s.hit = true;
  return s.hit;
}

}  // namespace

FclBaselineChecker::FclBaselineChecker(const CollisionScene& scene)
    : impl_(std::make_unique<Impl>(scene)) {
  auto& s = *impl_;
  const auto& d = scene.data();
  s.n = static_cast<int>(d.geoms.size());
  s.m = static_cast<int>(d.objects.size());
  s.self_checked.assign(static_cast<size_t>(s.n * s.n), 0);
  s.scene_checked.assign(static_cast<size_t>(s.n * s.m), 0);
  for (const auto& bp : d.body_pairs)
    for (const auto& [i, j] : bp.pairs) {
      s.self_checked[static_cast<size_t>(i * s.n + j)] = 1;
      s.self_checked[static_cast<size_t>(j * s.n + i)] = 1;
    }
  for (int g = 0; g < s.n; ++g) {
    for (int o : d.geoms[static_cast<size_t>(g)].scene_objects)
      s.scene_checked[static_cast<size_t>(g * s.m + o)] = 1;
    auto obj =
        std::make_unique<fcl::CollisionObjectd>(d.geoms[static_cast<size_t>(g)].geom.collide);
    obj->setUserData(reinterpret_cast<void*>(static_cast<intptr_t>(g + 1)));
    s.robot.push_back(std::move(obj));
  }
  for (int o = 0; o < s.m; ++o)
    for (const auto& shape : d.objects[static_cast<size_t>(o)].shapes) {
      auto obj = std::make_unique<fcl::CollisionObjectd>(shape.geom.collide, shape.X_WS);
      obj->setUserData(reinterpret_cast<void*>(-static_cast<intptr_t>(s.scene_object.size() + 1)));
      s.scene_object.push_back(o);
      s.scene.push_back(std::move(obj));
    }
  for (auto& o : s.robot) s.robot_manager.registerObject(o.get());
  for (auto& o : s.scene) s.scene_manager.registerObject(o.get());
  s.robot_manager.setup();
  s.scene_manager.setup();
}

FclBaselineChecker::~FclBaselineChecker() = default;

bool FclBaselineChecker::in_collision(const Eigen::Ref<const VecX>& q) {
  auto& s = *impl_;
  const RobotModel& model = s.source.model();
  if (q.size() != model.num_positions())
    throw InvalidArgument("FclBaselineChecker: expected " + std::to_string(model.num_positions()) +
                          " joint values, got " + std::to_string(q.size()));
  const auto& d = s.source.data();
  forward_kinematics(model, s.tree, q);
  for (int g = 0; g < s.n; ++g) {
    const auto& geom = d.geoms[static_cast<size_t>(g)];
    auto& obj = *s.robot[static_cast<size_t>(g)];
    obj.setTransform(s.tree.X_RL[static_cast<size_t>(geom.link)] * geom.X_LG);
    obj.computeAABB();
  }
  s.robot_manager.update();
  s.hit = false;
  s.robot_manager.collide(&s.scene_manager, &s, callback);
  if (!s.hit) s.robot_manager.collide(&s, callback);
  return s.hit;
}

}  // namespace armkit
