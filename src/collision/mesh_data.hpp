#pragma once
// Private: triangle meshes read with assimp, and conservative bounding-sphere sets.

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "armkit/core/types.hpp"
#include "armkit/model/robot_model.hpp"

namespace armkit::collision_detail {

struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
};

/// Reads every triangle of a mesh file, node transforms applied below the root (whose own
/// transform is reset, as RViz and MoveIt do), scaled per axis. Cached per (path, scale) for the
/// process. @throws FileError for an unreadable or empty mesh.
const TriangleMesh& load_mesh(const std::string& path, const Vec3& scale);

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

/// The sphere tree of a geometry (meshes cached per file and scale for the process): triangles are
/// split at their longest edge until no edge is longer than a leaf, then split in two along the
/// longest extent until a part's sphere is no bigger than `leaf_radius` (m) or 14 levels deep.
const SphereTree& sphere_tree(const Geometry& g, double leaf_radius);

/// One sphere containing all the given spheres.
Sphere enclosing_sphere(const std::vector<Sphere>& spheres);

/// Local axis-aligned bounds (min, max) of a geometry in its own frame.
std::pair<Vec3, Vec3> local_bounds(const Geometry& g);

}  // namespace armkit::collision_detail
