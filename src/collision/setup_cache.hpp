#pragma once
// Private: the set-up cache on disk. What a collision model builds from a mesh file alone (the
// mesh as the reader process read it, the sphere tree over it) is kept in one file per item,
// named by a hash of the mesh file's content and of everything else the item depends on, so that
// the next process finds it instead of building it. Every file is validated when read (sizes,
// counts, indices, finite values, the checksum of its content, the leaves' spheres around their
// triangles); one that fails is built again and rewritten. A sphere tree's file is read in two
// sections, each with its own checksum: the nodes, and the triangles (most of its bytes), which a
// collision scene reads only when a query first needs them.

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/collision_geometry.h>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "armkit/collision/collision_model.hpp"

namespace armkit::collision_detail {

struct TriangleMesh;
struct SphereTree;

/// A 64-bit hash of bytes (two lanes over 32-byte blocks, a 128-bit product per 16 bytes, then
/// the tail), seeded.
std::uint64_t hash_bytes(const void* data, std::size_t n, std::uint64_t seed);

/// `hash_bytes` of `total` bytes given in parts (of any sizes, in order).
class ByteHasher {
 public:
  ByteHasher(std::uint64_t seed, std::size_t total);
  void update(const void* data, std::size_t n);
  [[nodiscard]] std::uint64_t finish() const;

 private:
  void rounds(const unsigned char* p);
  std::uint64_t lane_[2];
  std::size_t total_;
  unsigned char block_[32] = {};
  std::size_t pending_ = 0;
};

/// Bumped whenever what a cache file holds, or how the mesh reader or the sphere-tree builder
/// make it, changes: a file of another version is never read.
inline constexpr std::uint32_t kSetupCacheFormat = 3;

/// The files of one cache folder.
class SetupCacheStore {
 public:
  enum class Kind : std::uint32_t { kMesh = 1, kTree = 2, kObb = 3 };

  explicit SetupCacheStore(SetupCacheOptions options);

  [[nodiscard]] bool enabled() const { return options_.enabled && !dir_.empty(); }
  /// A cache file's content (read into memory left uninitialised first: no zeroing of what the
  /// read overwrites).
  struct Content {
    std::unique_ptr<char[]> data;
    std::size_t size = 0;
    [[nodiscard]] std::string_view bytes() const { return {data.get(), size}; }
  };

  /// The content of the file of `key` when it is complete and its checksum matches (its meaning
  /// is then checked by the decoder); nothing when there is none or it is damaged (counted).
  std::optional<Content> read(Kind kind, std::uint64_t key);
  /// A sphere tree read straight into `out` (its triangles never copied), then validated as
  /// `decode_tree` does; false (a damaged file counted) when there is none or it fails.
  bool read_tree(std::uint64_t key, SphereTree& out);
  /// Where a tree file's triangles are, once its nodes are read: the file's key, the checksum of
  /// its header (which covers the counts, the triangles' checksum and the nodes), the counts.
  struct TreeFile {
    std::uint64_t key = 0, header_checksum = 0, nodes = 0, triangles = 0, triangle_checksum = 0;
  };
  /// The nodes of the tree file of `key` into `out.nodes` (`out.triangles` left empty), validated
  /// as `decode_tree` validates them without the triangles (checksum, structure, finite values,
  /// leaf ranges that cover the triangles); nothing (a damaged file counted) when there is none or
  /// it fails.
  std::optional<TreeFile> read_tree_nodes(std::uint64_t key, SphereTree& out);
  /// The triangles of the tree file `at` into `out.triangles`, when the file is still the one
  /// `out.nodes` were read from (the same header checksum), the triangles hash to the checksum
  /// its header covers, and every leaf of `out.nodes` holds its triangles. False (`out.triangles`
  /// empty, a damaged file counted) otherwise.
  bool read_tree_triangles(const TreeFile& at, SphereTree& out);
  /// Writes the file of `key` whole (a temporary beside it, renamed), then removes the least
  /// recently used files while the folder holds more than the bound. A failure is no error.
  void write(Kind kind, std::uint64_t key, const std::string& payload);

  void count_hit() { ++hits_; }
  void count_miss() { ++misses_; }
  void count_rejected() { ++rejected_; }
  [[nodiscard]] SetupCacheStats stats() const;

 private:
  [[nodiscard]] std::filesystem::path file_of(Kind kind, std::uint64_t key) const;
  /// The open file of `key` (-1 when none) and its header, checked against the file's size.
  int open_checked(Kind kind, std::uint64_t key, std::uint64_t& bytes, std::uint64_t& checksum);
  /// `read_tree_nodes` on an open file (closed by the caller).
  std::optional<TreeFile> tree_nodes_from(int fd, std::uint64_t key, std::uint64_t bytes,
                                          std::uint64_t checksum, SphereTree& out);
  /// The triangles `at` names from an open file into `out.triangles`, checked (see
  /// `read_tree_triangles`).
  static bool tree_triangles_from(int fd, const TreeFile& at, SphereTree& out);
  void trim();

  SetupCacheOptions options_;
  std::filesystem::path dir_;
  std::atomic<int> hits_{0}, misses_{0}, rejected_{0}, written_{0};
};

/// The key of a mesh as read (the file's content hash, the scale) and of its sphere tree (the
/// same and the leaf radius).
std::uint64_t mesh_key(std::uint64_t content, const Vec3& scale);
std::uint64_t tree_key(std::uint64_t content, const Vec3& scale, double leaf_radius);

/// The key of the fitted volumes of a mesh's OBB hierarchy (the mesh's content and scale, and
/// FCL's version: its fitting order is its builder's).
std::uint64_t obb_key(std::uint64_t content, const Vec3& scale);

/// Builds `bvh` over the triangles of `mesh` with the bounding-volume fitter `bvh` has.
template <class BV, class Mesh>
void fill_bvh(fcl::BVHModel<BV>& bvh, const Mesh& mesh) {  // Mesh: a TriangleMesh
  std::vector<fcl::Triangle> tris;
  tris.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    tris.emplace_back(static_cast<size_t>(t[0]), static_cast<size_t>(t[1]),
                      static_cast<size_t>(t[2]));
  bvh.beginModel(static_cast<int>(tris.size()), static_cast<int>(mesh.vertices.size()));
  bvh.addSubModel(mesh.vertices, tris);
  bvh.endModel();
  bvh.computeLocalAABB();
}

/// FCL's OBB hierarchy of `mesh`. With a `disk` that is on and a `key`, the fitted volumes are
/// replayed from the file of `key`: each one only when FCL asks for a volume of as many triangles
/// as it was fitted to and it holds every vertex of them (1e-9 relative); from the first that
/// does not, FCL fits the rest. A file that is missing, damaged or not wholly replayed is written
/// again with the volumes of this build. The hierarchy is the one FCL builds without the file.
std::shared_ptr<fcl::CollisionGeometryd> build_obb_hierarchy(const TriangleMesh& mesh,
                                                             SetupCacheStore* disk,
                                                             std::optional<std::uint64_t> key);

std::string encode_mesh(const TriangleMesh& mesh);
/// False (and `out` unspecified) for anything a reader's reply could not be: counts beyond the
/// reader's limits, a size that does not match them, vertices not finite or beyond 1000 m,
/// triangles naming missing vertices, no triangle.
bool decode_mesh(std::string_view payload, TriangleMesh& out);
/// A tree's content: its counts and the checksum of its triangles (32 bytes), its nodes (48 bytes
/// each), its triangles (72 bytes each). The file's header checksum covers the first two parts.
std::string encode_tree(const SphereTree& tree);
/// False for a tree that is not one the builder makes: children after their parent, leaves whose
/// triangle ranges follow each other and cover every triangle, finite spheres that hold each
/// leaf's triangles, at most 2^15 - 1 nodes, triangles that hash to their checksum.
bool decode_tree(std::string_view payload, SphereTree& out);

}  // namespace armkit::collision_detail
