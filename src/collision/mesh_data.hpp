#pragma once
// Private: triangle meshes read with assimp, and conservative bounding-sphere sets.

#include <fcl/geometry/collision_geometry.h>

#include <array>
#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "armkit/collision/collision_model.hpp"
#include "armkit/core/types.hpp"
#include "armkit/model/robot_model.hpp"

namespace armkit::collision_detail {

class SetupCacheStore;

struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
};

/// A sphere in some frame.
struct Sphere {
  Vec3 c = Vec3::Zero();
  double r = 0.0;
};

/// A binary tree of spheres over a geometry's surface, in the geometry's frame: every node holds
/// the triangles of its subtree, so "no leaf touches" proves "no contact". Node 0 is the root; a
/// leaf has `left < 0`.
struct SphereTree {
  struct Node {
    Sphere s;
    int left = -1, right = -1;
    int first = 0, count = 0;  // a mesh leaf's triangles in `triangles`
  };
  std::vector<Node> nodes;
  /// A mesh tree's triangles (the mesh's, split), leaf by leaf; empty for a primitive.
  std::vector<std::array<Vec3, 3>> triangles;
};

/// An FCL geometry that a mesh's hierarchy is built into on its first use: collision checking
/// decides most pairs from the sphere trees and never asks FCL about most meshes, so set-up does
/// not build their OBB and OBBRSS hierarchies (FCL's fitting is most of a warm set-up on meshes of
/// 10^5 triangles). A primitive is given made. Copies share one geometry; `get` may be called from
/// any number of threads (the first builds, the others wait), and what it returns lives as long as
/// any copy. A mesh's builder reads the `GeometryCache` that made it, which must outlive its first
/// `get`.
class FclRef {
 public:
  FclRef() = default;
  /// A geometry already made (a primitive).
  FclRef(std::shared_ptr<fcl::CollisionGeometryd> made)  // NOLINT(google-explicit-constructor)
      : made_(std::move(made)) {}
  /// A geometry that `make` builds on the first `get`.
  explicit FclRef(std::function<std::shared_ptr<fcl::CollisionGeometryd>()> make);

  /// The geometry, built now when it is not yet (null for an empty reference).
  [[nodiscard]] fcl::CollisionGeometryd* get() const {
    if (made_) return made_.get();
    if (!lazy_) return nullptr;
    if (auto* p = lazy_->ready.load(std::memory_order_acquire)) return p;
    return build();
  }
  /// Shared ownership of the geometry (built now when it is not yet), e.g. for an FCL object.
  operator std::shared_ptr<fcl::CollisionGeometryd>() const {  // NOLINT
    if (made_) return made_;
    if (!lazy_) return nullptr;
    (void)get();
    return lazy_->geometry;
  }
  /// Whether the geometry is made (a primitive, or a mesh whose hierarchy was built).
  [[nodiscard]] bool built() const {
    return made_ || (lazy_ && lazy_->ready.load(std::memory_order_acquire));
  }

 private:
  struct Lazy {
    std::function<std::shared_ptr<fcl::CollisionGeometryd>()> make;
    std::once_flag once;
    std::shared_ptr<fcl::CollisionGeometryd> geometry;
    std::atomic<fcl::CollisionGeometryd*> ready{nullptr};
  };
  fcl::CollisionGeometryd* build() const;

  std::shared_ptr<fcl::CollisionGeometryd> made_;
  std::shared_ptr<Lazy> lazy_;
};

/// Meshes read from files, the sphere trees of geometries and the FCL hierarchies of meshes, each
/// made once and kept: one cache per collision model, shared by its scenes and their threads
/// (every member locks). What it returns lives as long as the cache.
class GeometryCache {
 public:
  /// Without the set-up cache on disk.
  GeometryCache();
  /// Meshes and mesh sphere trees read from (and written to) the set-up cache `disk` describes.
  explicit GeometryCache(const SetupCacheOptions& disk);
  ~GeometryCache();
  GeometryCache(const GeometryCache&) = delete;
  GeometryCache& operator=(const GeometryCache&) = delete;

  /// Every triangle of a mesh geometry's file, node transforms applied below the root (whose own
  /// transform is reset, as RViz and MoveIt do), scaled per axis; read once per (path, scale), in
  /// a child process with bounded memory and time (a broken file cannot crash this one). Every
  /// vertex is finite and within 1000 m.
  /// @throws FileError "WHERE: PATH: cannot read mesh: REASON" for an unreadable, empty, too big
  /// or broken mesh or a scale outside [1e-6, 1000]; WHERE is `g.mesh_source` when set.
  const TriangleMesh& mesh(const Geometry& g);
  /// What the set-up cache on disk did so far.
  [[nodiscard]] SetupCacheStats disk_stats() const;
  /// The sphere tree of a geometry (primitives by type and size, meshes by file and scale):
  /// triangles are split at their longest edge until no edge is longer than a leaf, then split in
  /// two along the longest extent until a part's sphere is no bigger than `leaf_radius` (m) or 14
  /// levels deep.
  const SphereTree& sphere_tree(const Geometry& g, double leaf_radius);
  /// A mesh's FCL hierarchy of one bounding-volume kind (`kind` tells them apart), made by
  /// `make(mesh)` on its first use (see `FclRef`), once per (path, scale, kind). The mesh is read
  /// now (its errors are thrown here).
  template <class Make>
  FclRef bvh(const Geometry& g, int kind, const Make& make) {
    const BvhKey key{g.mesh_path, {g.mesh_scale.x(), g.mesh_scale.y(), g.mesh_scale.z()}, kind};
    const TriangleMesh& m = mesh(g);
    std::lock_guard lock(bvh_mutex_);
    if (auto it = bvhs_.find(key); it != bvhs_.end()) return it->second;
    const TriangleMesh* mp = &m;
    return bvhs_.emplace(key, FclRef([mp, make] { return make(*mp); })).first->second;
  }
  /// Where the fitted volumes of a mesh's OBB hierarchy are kept: the set-up cache on disk (null
  /// without one) and the key of their file (none when the mesh's content is not known). The
  /// mesh is read now.
  std::pair<SetupCacheStore*, std::optional<std::uint64_t>> obb_place(const Geometry& g);
  /// How many mesh hierarchies were asked for, and how many of them are built so far.
  [[nodiscard]] std::pair<int, int> bvh_counts() const;

 private:
  using MeshKey = std::pair<std::string, std::array<double, 3>>;
  using TreeKey = std::tuple<std::string, std::array<double, 7>>;
  using BvhKey = std::tuple<std::string, std::array<double, 3>, int>;
  struct ReadMesh {
    TriangleMesh mesh;
    std::optional<std::uint64_t> content;  // the hash of the bytes it was read from
  };
  /// The tree of a mesh from the disk cache, or built and written there.
  SphereTree mesh_tree(const Geometry& g, double leaf_radius);

  std::unique_ptr<SetupCacheStore> disk_;
  std::mutex mesh_mutex_, tree_mutex_;
  mutable std::mutex bvh_mutex_;
  std::map<MeshKey, std::unique_ptr<ReadMesh>> meshes_;
  std::map<TreeKey, std::unique_ptr<SphereTree>> trees_;
  std::map<BvhKey, FclRef> bvhs_;
};

/// One sphere containing all the given spheres.
Sphere enclosing_sphere(const std::vector<Sphere>& spheres);

/// Local axis-aligned bounds (min, max) of a geometry in its own frame (a mesh's read through
/// `cache`).
std::pair<Vec3, Vec3> local_bounds(GeometryCache& cache, const Geometry& g);

}  // namespace armkit::collision_detail
