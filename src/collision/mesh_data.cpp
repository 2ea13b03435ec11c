#include "mesh_data.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <map>
#include <mutex>
#include <numbers>

#include "armkit/core/error.hpp"

namespace armkit::collision_detail {
namespace {

void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, TriangleMesh& out,
             const Vec3& scale) {
  const aiMatrix4x4 X = parent * node->mTransformation;
  for (unsigned i = 0; i < node->mNumMeshes; ++i) {
    const aiMesh* m = scene->mMeshes[node->mMeshes[i]];
    const int base = static_cast<int>(out.vertices.size());
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D p = X * m->mVertices[v];
      out.vertices.emplace_back(p.x * scale.x(), p.y * scale.y(), p.z * scale.z());
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no volume
      out.triangles.push_back({base + static_cast<int>(face.mIndices[0]),
                               base + static_cast<int>(face.mIndices[1]),
                               base + static_cast<int>(face.mIndices[2])});
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    collect(scene, node->mChildren[c], X, out, scale);
}

TriangleMesh read_mesh(const std::string& path, const Vec3& scale) {
  Assimp::Importer importer;
  // Cameras and lights are dropped: one public Collada file fails validation on duplicate camera
  // names otherwise.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                              aiComponent_CAMERAS | aiComponent_LIGHTS | aiComponent_TEXTURES |
                                  aiComponent_MATERIALS | aiComponent_COLORS | aiComponent_NORMALS);
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                  aiProcess_RemoveComponent | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode)
    throw FileError(path + ": cannot read mesh: " + importer.GetErrorString());
  TriangleMesh mesh;
  // Collada up-axis conversion lives in the root transform; RViz and MoveIt ignore it.
  collect(scene, scene->mRootNode, aiMatrix4x4(), mesh, scale);
  if (mesh.triangles.empty()) throw FileError(path + ": mesh has no triangles");
  return mesh;
}

}  // namespace

const TriangleMesh& GeometryCache::mesh(const std::string& path, const Vec3& scale) {
  const MeshKey key{path, {scale.x(), scale.y(), scale.z()}};
  std::lock_guard lock(mesh_mutex_);
  auto it = meshes_.find(key);
  if (it == meshes_.end())
    it = meshes_.emplace(key, std::make_unique<TriangleMesh>(read_mesh(path, scale))).first;
  return *it->second;
}

namespace {

Sphere bound(const std::vector<Vec3>& pts) {
  Vec3 lo = pts.front(), hi = pts.front();
  for (const auto& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Sphere s{0.5 * (lo + hi), 0.0};
  for (const auto& p : pts) s.r = std::max(s.r, (p - s.c).norm());
  // Rounding margin: the cover must contain every vertex after the transforms applied to it.
  s.r = s.r * (1.0 + 1e-9) + 1e-9;
  return s;
}

}  // namespace

namespace {

// Builds the subtree over `tris` and returns its node index.
int build_node(const TriangleMesh& mesh, std::vector<int>& tris, double leaf_r, int depth,
               SphereTree& tree) {
  std::vector<Vec3> pts;
  pts.reserve(tris.size() * 3);
  for (int t : tris)
    for (int i : mesh.triangles[static_cast<size_t>(t)])
      pts.push_back(mesh.vertices[static_cast<size_t>(i)]);
  const int id = static_cast<int>(tree.nodes.size());
  tree.nodes.push_back({bound(pts), -1, -1, 0, 0});
  auto leaf = [&] {
    auto& n = tree.nodes[static_cast<size_t>(id)];
    n.first = static_cast<int>(tree.triangles.size());
    n.count = static_cast<int>(tris.size());
    for (int t : tris) {
      const auto& v = mesh.triangles[static_cast<size_t>(t)];
      tree.triangles.push_back({mesh.vertices[static_cast<size_t>(v[0])],
                                mesh.vertices[static_cast<size_t>(v[1])],
                                mesh.vertices[static_cast<size_t>(v[2])]});
    }
    return id;
  };
  if (tree.nodes[static_cast<size_t>(id)].s.r <= leaf_r || depth == 0 || tris.size() < 2)
    return leaf();
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  std::vector<Vec3> centroids(tris.size());
  for (size_t k = 0; k < tris.size(); ++k) {
    const auto& t = mesh.triangles[static_cast<size_t>(tris[k])];
    centroids[k] =
        (mesh.vertices[static_cast<size_t>(t[0])] + mesh.vertices[static_cast<size_t>(t[1])] +
         mesh.vertices[static_cast<size_t>(t[2])]) /
        3.0;
    lo = lo.cwiseMin(centroids[k]);
    hi = hi.cwiseMax(centroids[k]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const double mid = 0.5 * (lo[axis] + hi[axis]);
  std::vector<int> left, right;
  for (size_t k = 0; k < tris.size(); ++k)
    (centroids[k][axis] < mid ? left : right).push_back(tris[k]);
  if (left.empty() || right.empty()) return leaf();
  std::vector<int>().swap(tris);
  const int l = build_node(mesh, left, leaf_r, depth - 1, tree);
  const int r = build_node(mesh, right, leaf_r, depth - 1, tree);
  tree.nodes[static_cast<size_t>(id)].left = l;
  tree.nodes[static_cast<size_t>(id)].right = r;
  return id;
}

// A solid box [lo, hi] split in two along its longest side until the parts' spheres are leaves.
int build_volume_node(const Vec3& lo, const Vec3& hi, double leaf_r, int depth, SphereTree& tree) {
  const int id = static_cast<int>(tree.nodes.size());
  const Sphere s{0.5 * (lo + hi), 0.5 * (hi - lo).norm() * (1.0 + 1e-9) + 1e-9};
  tree.nodes.push_back({s, -1, -1, 0, 0});
  if (s.r <= leaf_r || depth == 0) return id;
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  Vec3 mid_hi = hi, mid_lo = lo;
  mid_hi[axis] = mid_lo[axis] = 0.5 * (lo[axis] + hi[axis]);
  const int l = build_volume_node(lo, mid_hi, leaf_r, depth - 1, tree);
  const int r = build_volume_node(mid_lo, hi, leaf_r, depth - 1, tree);
  tree.nodes[static_cast<size_t>(id)].left = l;
  tree.nodes[static_cast<size_t>(id)].right = r;
  return id;
}

SphereTree compute_tree(GeometryCache& cache, const Geometry& g, double leaf_r) {
  SphereTree tree;
  if (g.type == GeometryType::kSphere) {
    tree.nodes.push_back({Sphere{Vec3::Zero(), g.size.x() * (1.0 + 1e-12)}, -1, -1, 0, 0});
    return tree;
  }
  if (g.type != GeometryType::kMesh) {
    // FCL treats primitives as solids (a small object wholly inside a box link collides), so
    // their trees cover the volume, not the surface: sub-boxes of the bounding box, 8 levels deep.
    const auto [lo, hi] = local_bounds(cache, g);
    build_volume_node(lo, hi, leaf_r, 8, tree);
    return tree;
  }
  const TriangleMesh* mesh = &cache.mesh(g.mesh_path, g.mesh_scale);
  // Long thin triangles (a coarse cylinder's sides) would keep every part as long as the link:
  // split them at their longest edge first. The pieces are the same surface.
  TriangleMesh fine;
  fine.vertices = mesh->vertices;
  const double max_edge = leaf_r;
  std::vector<std::array<int, 3>> stack(mesh->triangles.begin(), mesh->triangles.end());
  while (!stack.empty()) {
    const auto t = stack.back();
    stack.pop_back();
    int e = 0;
    double longest = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double len = (fine.vertices[static_cast<size_t>(t[(i + 1) % 3])] -
                          fine.vertices[static_cast<size_t>(t[i])])
                             .norm();
      if (len > longest) {
        longest = len;
        e = i;
      }
    }
    if (longest <= max_edge || fine.triangles.size() + stack.size() > 300000) {
      fine.triangles.push_back(t);
      continue;
    }
    const int a = t[e], b = t[(e + 1) % 3], c = t[(e + 2) % 3];
    fine.vertices.push_back(
        0.5 * (fine.vertices[static_cast<size_t>(a)] + fine.vertices[static_cast<size_t>(b)]));
    const int m = static_cast<int>(fine.vertices.size()) - 1;
    stack.push_back({a, m, c});
    stack.push_back({m, b, c});
  }
  std::vector<int> all(fine.triangles.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  build_node(fine, all, leaf_r, 14, tree);
  return tree;
}

}  // namespace

const SphereTree& GeometryCache::sphere_tree(const Geometry& g, double leaf_radius) {
  // Keyed by everything the tree depends on; primitives by type and size.
  const TreeKey key = std::make_tuple(
      g.type == GeometryType::kMesh ? g.mesh_path : std::string(),
      std::array<double, 7>{static_cast<double>(static_cast<int>(g.type)), g.size.x(), g.size.y(),
                            g.size.z(), g.mesh_scale.x() + leaf_radius * 1e3, g.mesh_scale.y(),
                            g.mesh_scale.z()});
  {
    std::lock_guard lock(tree_mutex_);
    if (auto it = trees_.find(key); it != trees_.end()) return *it->second;
  }
  auto tree = std::make_unique<SphereTree>(compute_tree(*this, g, leaf_radius));
  std::lock_guard lock(tree_mutex_);
  return *trees_.emplace(key, std::move(tree)).first->second;
}

Sphere enclosing_sphere(const std::vector<Sphere>& spheres) {
  Vec3 lo = spheres.front().c, hi = spheres.front().c;
  for (const auto& s : spheres) {
    lo = lo.cwiseMin(s.c - Vec3::Constant(s.r));
    hi = hi.cwiseMax(s.c + Vec3::Constant(s.r));
  }
  Sphere e{0.5 * (lo + hi), 0.0};
  for (const auto& s : spheres) e.r = std::max(e.r, (s.c - e.c).norm() + s.r);
  e.r = e.r * (1.0 + 1e-9) + 1e-9;
  return e;
}

std::pair<Vec3, Vec3> local_bounds(GeometryCache& cache, const Geometry& g) {
  switch (g.type) {
    case GeometryType::kBox:
      return {-0.5 * g.size, 0.5 * g.size};
    case GeometryType::kCylinder: {
      const Vec3 h(g.size.x(), g.size.x(), 0.5 * g.size.y());
      return {-h, h};
    }
    case GeometryType::kSphere:
      return {-Vec3::Constant(g.size.x()), Vec3::Constant(g.size.x())};
    case GeometryType::kMesh: {
      const auto& m = cache.mesh(g.mesh_path, g.mesh_scale);
      Vec3 lo = m.vertices.front(), hi = lo;
      for (const auto& v : m.vertices) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
      }
      return {lo, hi};
    }
  }
  return {Vec3::Zero(), Vec3::Zero()};
}

}  // namespace armkit::collision_detail
