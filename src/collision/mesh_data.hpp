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

/// Spheres whose union contains the geometry (in the geometry's own frame, before X_LG): the
/// triangles are split into slabs along the main axis and each slab's vertices bounded.
std::vector<Sphere> cover_spheres(const Geometry& g);
/// The same, without the per-process cache of mesh covers.
std::vector<Sphere> compute_cover(const Geometry& g);

/// One sphere containing all the given spheres.
Sphere enclosing_sphere(const std::vector<Sphere>& spheres);

/// Local axis-aligned bounds (min, max) of a geometry in its own frame.
std::pair<Vec3, Vec3> local_bounds(const Geometry& g);

}  // namespace armkit::collision_detail
