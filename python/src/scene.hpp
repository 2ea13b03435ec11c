#pragma once
// The Python-side collision scene: shared with the planners made on it, with the context of its
// single queries and the lock they take on it (the long ones run without the GIL).

#include <memory>
#include <mutex>

#include "armkit/collision/collision_scene.hpp"

namespace armkit::python {

struct Scene {
  std::shared_ptr<CollisionScene> scene;
  std::shared_ptr<CollisionContext> ctx;
  std::shared_ptr<std::mutex> ctx_mutex = std::make_shared<std::mutex>();
  explicit Scene(CollisionModelPtr model)
      : scene(std::make_shared<CollisionScene>(std::move(model))),
        ctx(std::make_shared<CollisionContext>(*scene)) {}
  explicit Scene(std::shared_ptr<CollisionScene> s)
      : scene(std::move(s)), ctx(std::make_shared<CollisionContext>(*scene)) {}
};

}  // namespace armkit::python
