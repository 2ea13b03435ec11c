#pragma once
// The Python-side collision scene: shared with the planners made on it, with the context of the
// calls made under the GIL.

#include <memory>

#include "armkit/collision/collision_scene.hpp"

namespace armkit::python {

struct Scene {
  std::shared_ptr<CollisionScene> scene;
  std::shared_ptr<CollisionContext> ctx;
  explicit Scene(CollisionModelPtr model)
      : scene(std::make_shared<CollisionScene>(std::move(model))),
        ctx(std::make_shared<CollisionContext>(*scene)) {}
  explicit Scene(std::shared_ptr<CollisionScene> s)
      : scene(std::move(s)), ctx(std::make_shared<CollisionContext>(*scene)) {}
};

}  // namespace armkit::python
