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

/// The triangles of a mesh's sphere tree as collision queries read them (leaf by leaf, as
/// `SphereTree::triangles`): either held from the start (a tree built, or read whole), or read
/// from the set-up cache when a query first asks for one (most of a robot's meshes never have a
/// leaf's triangles tested, and their triangles are most of a warm set-up's bytes). Any number of
/// threads may ask (the first reads, the others wait). A read that fails builds the tree again;
/// when the tree built is not the one whose nodes the scenes already use (a cache file changed to
/// a wrong tree with right checksums), every use throws `FileError` (the file is rewritten, so
/// the next process reads the right tree).
class LeafTriangles {
 public:
  /// Triangles held in `held` (which outlives this).
  explicit LeafTriangles(const std::vector<std::array<Vec3, 3>>* held)
      : data_(held->data()), size_(held->size()) {
    ready_.store(true, std::memory_order_release);
  }
  /// `count` triangles that `load` puts into its tree's vector on the first use and returns.
  LeafTriangles(std::size_t count, std::function<const std::vector<std::array<Vec3, 3>>&()> load)
      : size_(count), load_(std::move(load)) {}
  LeafTriangles(const LeafTriangles&) = delete;
  LeafTriangles& operator=(const LeafTriangles&) = delete;

  [[nodiscard]] const std::array<Vec3, 3>& operator[](std::size_t i) const { return data()[i]; }
  /// The first triangle (read now when they are not yet). @throws FileError (see the class).
  [[nodiscard]] const std::array<Vec3, 3>* data() const {
    if (ready_.load(std::memory_order_acquire)) return data_;
    return load();
  }
  [[nodiscard]] std::size_t size() const { return size_; }
  /// Whether the triangles are in memory.
  [[nodiscard]] bool loaded() const { return ready_.load(std::memory_order_acquire); }

 private:
  const std::array<Vec3, 3>* load() const;

  mutable std::mutex mutex_;
  mutable std::atomic<bool> ready_{false};
  mutable const std::array<Vec3, 3>* data_ = nullptr;
  mutable std::string error_;  // why they cannot be given, once known
  std::size_t size_ = 0;
  std::function<const std::vector<std::array<Vec3, 3>>&()> load_;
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
  /// `file_content_hash` of a file, read once per cache (the ACM's key and the set-up cache's
  /// keys read each mesh file's bytes: a robot's are megabytes).
  std::optional<std::uint64_t> content_of(const std::string& path);
  /// The sphere tree of a geometry (primitives by type and size, meshes by file and scale):
  /// triangles are split at their longest edge until no edge is longer than a leaf, then split in
  /// two along the longest extent until a part's sphere is no bigger than `leaf_radius` (m) or 14
  /// levels deep.
  const SphereTree& sphere_tree(const Geometry& g, double leaf_radius);
  /// The same tree for a collision scene: its nodes now, its triangles (`triangles`, null for a
  /// primitive) when first used. From the set-up cache, `tree->triangles` stays empty until
  /// then; read the triangles through `triangles` alone. @throws FileError from `triangles`'
  /// first use (see `LeafTriangles`).
  struct SceneTree {
    const SphereTree* tree = nullptr;
    const LeafTriangles* triangles = nullptr;
  };
  SceneTree scene_tree(const Geometry& g, double leaf_radius);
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
  struct TreeEntry {
    SphereTree tree;
    std::unique_ptr<LeafTriangles> triangles;  // null for a primitive
  };
  /// The tree of a mesh from the disk cache, or built and written there; with `defer`, a tree
  /// from the disk has its nodes alone, its triangles read on their first use.
  std::unique_ptr<TreeEntry> mesh_tree(const Geometry& g, double leaf_radius, bool defer);
  /// The entry of a geometry's tree, made now when there is none (see `mesh_tree`).
  TreeEntry& tree_entry(const Geometry& g, double leaf_radius, bool defer);

  std::unique_ptr<SetupCacheStore> disk_;
  std::mutex mesh_mutex_, tree_mutex_;
  mutable std::mutex bvh_mutex_;
  std::map<MeshKey, std::unique_ptr<ReadMesh>> meshes_;
  std::map<TreeKey, std::unique_ptr<TreeEntry>> trees_;
  std::map<BvhKey, FclRef> bvhs_;
  std::mutex content_mutex_;
  std::map<std::string, std::optional<std::uint64_t>> contents_;
};

/// The hash (`hash_bytes`, seed 0) of a file's bytes; none when it cannot be read whole or is
/// bigger than a mesh may be (256 MiB).
std::optional<std::uint64_t> file_content_hash(const std::string& path);

/// One sphere containing all the given spheres.
Sphere enclosing_sphere(const std::vector<Sphere>& spheres);

/// Local axis-aligned bounds (min, max) of a geometry in its own frame (a mesh's read through
/// `cache`).
std::pair<Vec3, Vec3> local_bounds(GeometryCache& cache, const Geometry& g);

}  // namespace armkit::collision_detail
