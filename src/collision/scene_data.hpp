#pragma once
// Private: what a CollisionModel and a CollisionScene hold, in the form the queries use.

#include <fcl/geometry/collision_geometry.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "armkit/collision/collision_model.hpp"
#include "armkit/collision/collision_scene.hpp"
#include "distance_primitives.hpp"
#include "mesh_data.hpp"
#include "triangle_tests.hpp"

namespace armkit::collision_detail {

/// FCL geometry for contact tests and for distance queries (the same object for primitives; a
/// mesh's hierarchies are built on their first use, see `FclRef`).
struct FclGeometry {
  FclRef collide;
  FclRef distance;
};

/// A scene shape: FCL geometry, its pose, and a conservative analytic bound for sphere tests
/// (a mesh is bounded by its local box).
struct SceneShape {
  enum class Kind { kBox, kCylinder, kSphere };
  FclGeometry geom;
  Pose X_WS = Pose::Identity();
  Pose X_SW = Pose::Identity();
  Kind kind = Kind::kBox;
  Vec3 half = Vec3::Zero();  // box: half extents; cylinder: (r, r, half length); sphere: (r, r, r)
  Vec3 offset = Vec3::Zero();  // centre of the bound in the shape frame
  Sphere bound;                // in the world
  /// A box, cylinder or sphere primitive (not a mesh bounded by a box), with its exact half
  /// extents (a cylinder's (r, r, half length), a sphere's radius in x): a robot surface inside it
  /// is a contact. `solid`: a box or a sphere, which the triangle tests also take.
  bool primitive = false;
  bool solid = false;
  Vec3 exact_half = Vec3::Zero();
};

struct SceneObject {
  std::string id;
  Pose X_WO = Pose::Identity();
  std::vector<SceneShape> shapes;
  Sphere bound;
};

/// Who owns a robot-side geometry: a link, or an object held by a link.
struct Owner {
  std::string name;
  int link = -1;
  bool attached = false;
  std::set<std::string> touch;
};

/// A robot geometry's sphere-tree nodes (centres in its body's frame), made once by `add_geom`
/// and shared by every copy of the geometry: each scene starts from a copy of its model's robot
/// part, and the nodes of a robot with meshes are megabytes. Read-only; read as a vector is.
class SharedNodes {
 public:
  SharedNodes() = default;
  explicit SharedNodes(std::vector<SphereTree::Node> nodes)
      : owner_(std::make_shared<const std::vector<SphereTree::Node>>(std::move(nodes))),
        data_(owner_->data()),
        size_(owner_->size()) {}
  [[nodiscard]] const SphereTree::Node& operator[](std::size_t i) const { return data_[i]; }
  [[nodiscard]] const SphereTree::Node* data() const { return data_; }
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] const SphereTree::Node& front() const { return data_[0]; }

 private:
  std::shared_ptr<const std::vector<SphereTree::Node>> owner_;
  const SphereTree::Node* data_ = nullptr;  // owner_'s, kept here: no extra load in descents
  std::size_t size_ = 0;
};

/// A geometry that moves with the robot. Spheres are in its body's reference frame.
struct RobotGeom {
  int owner = -1;
  int link = -1;
  int source = -1;  // index in the link's collision elements; -1 for a held object
  int body = -1;
  Pose X_LG = Pose::Identity();
  FclGeometry geom;
  SharedNodes nodes;  // the geometry's sphere tree, centres in the body frame
  /// A mesh's triangles, leaf by leaf, in the geometry's frame (the cached tree's, read from the
  /// set-up cache on their first use); null for a primitive. X_BG: the geometry's frame in its
  /// body's.
  const LeafTriangles* triangles = nullptr;
  Pose X_BG = Pose::Identity();
  Sphere bound;                    // the root
  std::vector<int> scene_objects;  // objects to check against, ascending
};

/// A moving joint between the root and a body's reference link.
struct AncestorJoint {
  int joint = -1;           // index in the model's joints
  int position = -1;        // the configuration entry that drives it (its master's, for a mimic)
  double multiplier = 1.0;  // |dθ / dq| (a mimic's multiplier)
};

/// Links joined by fixed joints move as one body, posed by its reference link.
struct Body {
  int ref_link = -1;
  std::vector<int> geoms;
  Sphere bound;
  std::vector<AncestorJoint> chain;            // the moving joints above the body, nearest first
  std::vector<std::vector<int>> object_geoms;  // per scene object: the geometries checked with it
  std::vector<int> objects;  // the scene objects with geometries checked with it, ascending
};

/// Grids over the one or two configuration entries that move two robot geometries against each
/// other, from coarse to fine cells. A cell is proven free for the pair when the pair's sphere
/// trees, each node grown by how far it can move within the cell, do not touch; a configuration
/// in a proven cell needs no test of the pair at all. Where a cell cannot be proven, its finer
/// cells are tried. A point check proves a cell on its kUsesBeforeProof-th use only (a proof costs
/// about as much as four whole point checks, and most fine cells a search meets it never meets
/// again; measured in docs/benchmark-log.md, "Deferred cell proofs"); a motion check proves the
/// cells it meets at once, since it cannot test the pair otherwise. Owned by the collision model,
/// used by all its scenes (see ModelData::grid).
struct PairGrid {
  static constexpr double kCoarsestCell = 0.32;  // rad
  static constexpr int kLevels = 5;              // down to 0.02 rad
  /// kUnknown; after n uses by point checks and no proof yet, kSeen + n − 1.
  enum State : std::uint8_t { kUnknown = 0, kFree = 1, kTest = 2, kSeen = 3 };
  static constexpr int kUsesBeforeProof = 8;
  struct Level {
    double cell = 0.0;
    std::array<int, 2> cells{1, 1};
    /// A State per cell, used through std::atomic_ref (threads fill cells). Zeroed memory from
    /// calloc: pages of cells never used are never touched (a UR5's 2-D grids hold 0.5 MB each).
    struct Free {
      void operator()(std::uint8_t* p) const { std::free(p); }
    };
    std::unique_ptr<std::uint8_t[], Free> state;
  };
  int dims = 0;
  std::array<int, 2> position{-1, -1};
  std::array<double, 2> lo{0.0, 0.0};
  std::array<Level, kLevels> levels;

  /// The cell of a configuration on a level, or -1 outside the grid.
  [[nodiscard]] long cell_of(const Level& level, const double* q) const {
    long index = 0;
    for (int k = 0; k < dims; ++k) {
      const auto u = static_cast<size_t>(k);
      const double x = (q[position[u]] - lo[u]) / level.cell;
      if (!(x >= 0.0) || x >= level.cells[u]) return -1;
      index = index * level.cells[u] + static_cast<long>(x);
    }
    return index;
  }
};

/// Consecutive pairs of a body pair that share their first geometry (a link against a gripper's
/// parts), [first, end) in `pairs`. `shared_descent`: checked with one descent of the first
/// geometry's tree against all the others' bounding spheres (see in_collision).
struct PairRun {
  size_t first = 0, end = 0;
  bool shared_descent = false;
};

struct BodyPair {
  int a = -1, b = -1;
  std::vector<std::pair<int, int>> pairs;        // geometry pairs to check
  std::vector<PairRun> runs;                     // the pairs, run by run
  std::vector<std::shared_ptr<PairGrid>> grids;  // per pair; null where there is none
  /// The joints that move one body against the other (those above only one of them), as
  /// (0 for body a or 1 for body b, index in its chain).
  std::vector<std::pair<int, int>> joints;
};

struct ModelData;

/// A scene: the model's robot part (copied from the model), held objects and scene objects, and
/// the pairs to check.
struct SceneData {
  RobotModelPtr robot;
  double padding = 0.0;
  /// Where meshes and grids come from; the scene's CollisionModel keeps them alive.
  const ModelData* model_data = nullptr;
  GeometryCache* cache = nullptr;
  std::vector<int> link_body;
  std::vector<Pose> X_ref_link;  // link frame in its body's reference frame
  std::vector<Body> bodies;
  std::vector<Owner> owners;  // links first, then held objects
  std::vector<RobotGeom> geoms;
  std::vector<BodyPair> body_pairs;
  std::vector<SceneObject> objects;
  /// The objects' bounds, one after the other: the checks' first loop over bodies and objects
  /// reads these only (measured in docs/benchmark-log.md, "Flat object bounds").
  std::vector<Sphere> object_bounds;
  std::map<int, Pose> attached_X_LO;
  std::map<int, SceneObjectDescription> attached_desc;
  std::uint64_t generation = 0;

  /// The robot part: bodies, a link owner per link and the links' geometries (the model's).
  void build_robot(const RobotModelPtr& m, double pad);
  void add_geom(int owner, int link, const Pose& X_LG, const Geometry& g, int source = -1);
  void attach_grids(BodyPair& bp);
  void rebuild_pairs(const AllowedCollisionMatrix& acm);
  SceneObject make_object(const SceneObjectDescription& d);
  void remove_owner(int owner);
};

/// What a collision model holds: the robot part every scene starts from, the geometry cache its
/// scenes share, and the pair grids, made on a scene's first need of them.
struct ModelData {
  std::shared_ptr<MeshCache> meshes;  // its Impl is the GeometryCache
  SceneData robot_part;               // no objects, no pairs

  /// The grid of a pair of link geometries (link, index among its collision elements) over the
  /// given configuration entries, made on first use; the same grid for every scene.
  std::shared_ptr<PairGrid> grid(int link_a, int source_a, int link_b, int source_b,
                                 const std::vector<int>& positions) const;

 private:
  struct GridKey {
    int link_a, source_a, link_b, source_b;
    auto operator<=>(const GridKey&) const = default;
  };
  mutable std::mutex grid_mutex_;
  mutable std::map<GridKey, std::shared_ptr<PairGrid>> grids_;
};

FclGeometry make_fcl_geometry(GeometryCache& cache, const Geometry& g);
bool exact_pair(const FclGeometry& a, const Pose& Xa, const FclGeometry& b, const Pose& Xb,
                double padding);

/// R·p + t written out and always inlined: Eigen's expression is an out-of-line call in some of
/// the checks' loops.
template <class Rotation, class Translation>
[[gnu::always_inline]] inline Vec3 rotate_translate(const Rotation& R, const Translation& t,
                                                    const Vec3& p) {
  return {R(0, 0) * p.x() + R(0, 1) * p.y() + R(0, 2) * p.z() + t.x(),
          R(1, 0) * p.x() + R(1, 1) * p.y() + R(1, 2) * p.z() + t.y(),
          R(2, 0) * p.x() + R(2, 1) * p.y() + R(2, 2) * p.z() + t.z()};
}

/// A pose as a rotation and a translation, applied inline in the descents' loops (a Pose's
/// product with a point is an out-of-line call there: 7 % of a search's instructions).
struct Frame {
  Eigen::Matrix3d R;
  Vec3 t;
  explicit Frame(const Pose& X) : R(X.linear()), t(X.translation()) {}
  [[nodiscard, gnu::always_inline]] Vec3 operator*(const Vec3& p) const {
    return rotate_translate(R, t, p);
  }
};

/// X·p written out and always inlined, for the checks' loops (Eigen's product of a pose and a point
/// is an out-of-line call there: 5 % of a search's instructions).
[[gnu::always_inline]] inline Vec3 apply(const Pose& X, const Vec3& p) {
  return rotate_translate(X.linear(), X.translation(), p);
}

inline bool spheres_overlap(const Vec3& a, double ra, const Vec3& b, double rb) {
  const double r = ra + rb;
  return (a - b).squaredNorm() <= r * r;
}

/// Leaf size of the robot's sphere trees (m): surfaces farther apart than about twice this are
/// told apart without an exact test.
inline constexpr double kLeafRadius = 0.003;

/// May a sphere (centre p in the shape's frame, radius r) touch the shape? Conservative: true
/// whenever the sphere meets the shape's bound. Always inlined: GCC left it an out-of-line call
/// in the shape descents (1–3 % of a plan's instructions).
[[gnu::always_inline]] inline bool sphere_touches_shape_local(const SceneShape& s,
                                                              const Vec3& p_shape, double r) {
  const Vec3 p = p_shape - s.offset;
  switch (s.kind) {
    case SceneShape::Kind::kBox: {
      const Vec3 d = (p.cwiseAbs() - s.half).cwiseMax(0.0);
      return d.squaredNorm() <= r * r;
    }
    case SceneShape::Kind::kCylinder: {
      const double dr = std::max(planar_norm(p.x(), p.y()) - s.half.x(), 0.0);
      const double dz = std::max(std::abs(p.z()) - s.half.z(), 0.0);
      return dr * dr + dz * dz <= r * r;
    }
    case SceneShape::Kind::kSphere:
      return p.norm() <= r + s.half.x();
  }
  return true;
}

/// The same with the centre in the world.
inline bool sphere_touches_shape(const SceneShape& s, const Vec3& c_world, double r) {
  return sphere_touches_shape_local(s, apply(s.X_SW, c_world), r);
}

/// A scene descent visits a node's left child next (stored right after it, so mostly in a cache
/// line already loaded) and asks for the right one to be loaded meanwhile (measured in
/// docs/benchmark-log.md, "Descent order").
inline void prefetch_node(const RobotGeom& g, int i) {
  __builtin_prefetch(g.nodes.data() + i);
}

/// Which of up to 32 balls (centres in the geometry's body frame) may a leaf of the geometry's
/// tree touch, within `pad`? Bit i of the result for ball i. One descent of the tree serves all
/// the balls: a link against the parts of a gripper.
inline std::uint32_t tree_meets_balls(const RobotGeom& g, const Vec3* centres, const double* radii,
                                      int count, double pad) {
  std::pair<int, std::uint32_t> stack[64];
  int top = 0;
  const std::uint32_t all = count >= 32 ? ~0u : (1u << count) - 1u;
  stack[top++] = {0, all};
  std::uint32_t met = 0;
  while (top > 0) {
    const auto [i, mask] = stack[--top];
    const auto& n = g.nodes[static_cast<size_t>(i)];
    std::uint32_t near = 0;
    for (std::uint32_t rest = mask & ~met; rest != 0; rest &= rest - 1) {
      const int b = std::countr_zero(rest);
      const double r = n.s.r + radii[b] + pad;
      if ((n.s.c - centres[b]).squaredNorm() <= r * r) near |= 1u << b;
    }
    if (near == 0) continue;
    if (n.left < 0) {
      met |= near;
      if (met == all) break;
      continue;
    }
    stack[top++] = {n.left, near};
    stack[top++] = {n.right, near};
  }
  return met;
}

/// Does any leaf of the geometry's tree touch the shape (within `pad`, each node's sphere grown by
/// `grow(node)` more)? X_SB: the geometry's body frame in the shape's frame. With the growth of a
/// motion (how far each node can move), false proves the geometry apart from the shape by more
/// than `pad` over the whole motion.
template <class Grow>
inline bool grown_tree_touches_shape_rel(const RobotGeom& g, const Pose& X_SB, const SceneShape& s,
                                         double pad, const Grow& grow) {
  // Node centres straight into the shape's frame: one transform per visit.
  const Frame F(X_SB);
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const auto& n = g.nodes[static_cast<size_t>(stack[--top])];
    if (!sphere_touches_shape_local(s, F * n.s.c, n.s.r + pad + grow(n.s))) continue;
    if (n.left < 0) return true;
    prefetch_node(g, n.right);
    stack[top++] = n.right;
    stack[top++] = n.left;
  }
  return false;
}

/// Does any leaf of the geometry's tree touch the shape (within `pad`)? X_SB: the geometry's body
/// frame in the shape's frame.
inline bool tree_touches_shape_rel(const RobotGeom& g, const Pose& X_SB, const SceneShape& s,
                                   double pad) {
  return grown_tree_touches_shape_rel(g, X_SB, s, pad, [](const Sphere&) { return 0.0; });
}

/// Is a sphere (centre p in the shape's frame, radius r) wholly inside a primitive? Exact
/// dimensions, less a margin for rounding.
inline bool sphere_inside_primitive_local(const SceneShape& s, const Vec3& p, double r) {
  constexpr double kMargin = 1e-9;
  const double rr = r + kMargin;
  switch (s.kind) {
    case SceneShape::Kind::kBox:
      return (p.cwiseAbs().array() + rr <= s.exact_half.array()).all();
    case SceneShape::Kind::kCylinder:
      return planar_norm(p.x(), p.y()) + rr <= s.exact_half.x() &&
             std::abs(p.z()) + rr <= s.exact_half.z();
    case SceneShape::Kind::kSphere:
      return p.norm() + rr <= s.exact_half.x();
  }
  return false;
}

/// What a mesh's sphere tree decided against a scene primitive.
enum class LeafContact { kNone, kContact, kUndecided };

/// Contact of a mesh's surface with a scene primitive (padded by `pad`), through the tree:
/// - a node wholly inside the primitive holds triangles inside it: contact;
/// - no leaf touching the padded primitive: none;
/// - otherwise, with a box or a ball and no padding, the triangles of up to `max_leaves` touching
///   leaves decide; more leaves than that (a surface lying along a face), a cylinder, or padding
///   leave it undecided, for FCL.
/// X_SB: the body frame in the shape's. `tests` counts the leaves whose triangles were tested.
inline LeafContact mesh_meets_primitive(const RobotGeom& g, const Pose& X_SB, const SceneShape& s,
                                        double pad, int max_leaves, std::uint64_t& tests) {
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  int leaves[64];
  int n_leaves = 0;
  const bool triangles = s.solid && pad == 0.0;
  if (!triangles) max_leaves = 0;
  bool undecided = false;
  const Frame F(X_SB);
  while (top > 0) {
    const int id = stack[--top];
    const auto& n = g.nodes[static_cast<size_t>(id)];
    const Vec3 p = F * n.s.c;
    if (!sphere_touches_shape_local(s, p, n.s.r + pad)) continue;
    if (sphere_inside_primitive_local(s, p - s.offset, n.s.r)) return LeafContact::kContact;
    if (n.left < 0) {
      if (n_leaves < max_leaves)
        leaves[n_leaves++] = id;
      else
        undecided = true;
      continue;
    }
    prefetch_node(g, n.right);
    stack[top++] = n.right;
    stack[top++] = n.left;
  }
  if (n_leaves == 0) return undecided ? LeafContact::kUndecided : LeafContact::kNone;
  const Pose X_SG = X_SB * g.X_BG;
  const Triangle* triangles_of = g.triangles->data();
  for (int k = 0; k < n_leaves; ++k) {
    const auto& n = g.nodes[static_cast<size_t>(leaves[k])];
    ++tests;
    for (int v = n.first; v < n.first + n.count; ++v) {
      const auto& tv = triangles_of[v];
      const Triangle t{X_SG * tv[0] - s.offset, X_SG * tv[1] - s.offset, X_SG * tv[2] - s.offset};
      if (s.kind == SceneShape::Kind::kBox ? triangle_meets_box(t, s.exact_half)
                                           : triangle_meets_ball(t, s.exact_half.x()))
        return LeafContact::kContact;
    }
  }
  return undecided ? LeafContact::kUndecided : LeafContact::kNone;
}

/// The same with the body frame in the world.
inline bool tree_touches_shape(const RobotGeom& g, const Pose& X_WB, const SceneShape& s,
                               double pad) {
  return tree_touches_shape_rel(g, s.X_SW * X_WB, s, pad);
}

/// The pair descent under grown_trees_touch and grown_apart_trees_touch. `Growth` gives each
/// side's own growth of a node (`a(sphere)`, `b(sphere)`, kept with the node pairs on the stack
/// so that a split computes it for the new node only) and a node pair's from those
/// (`pair(sphere_a, growth_a, sphere_b, growth_b)`).
template <class Growth>
inline bool descend_tree_pair(const RobotGeom& a, const RobotGeom& b, const Pose& X_ab, double pad,
                              const Growth& growth) {
  // b's centres into a's body frame: one transform per tested pair or fewer.
  const Frame F(X_ab);
  struct Entry {
    int i, j;
    double ga, gb;  // the nodes' own growths
  };
  // r² − d² of a node pair's grown spheres, with r (set) their summed radii and d their centres'
  // distance: >= 0 where they overlap.
  auto overlap = [&](const Sphere& sa, double ga, const Sphere& sb, double gb, const Vec3& cb,
                     double& r) {
    r = sa.r + sb.r + pad + growth.pair(sa, ga, sb, gb);
    return r * r - (sa.c - cb).squaredNorm();
  };
  Entry root{0, 0, growth.a(a.nodes[0].s), growth.b(b.nodes[0].s)};
  {
    double r;
    if (overlap(a.nodes[0].s, root.ga, b.nodes[0].s, root.gb, F * b.nodes[0].s.c, r) < 0.0)
      return false;
  }
  Entry stack[128];
  int top = 0;
  stack[top++] = root;  // pairs on the stack overlap
  while (top > 0) {
    const Entry e = stack[--top];
    const auto& na = a.nodes[static_cast<size_t>(e.i)];
    const auto& nb = b.nodes[static_cast<size_t>(e.j)];
    const bool leaf_a = na.left < 0, leaf_b = nb.left < 0;
    if (leaf_a && leaf_b) return true;
    Entry child[2];
    double o[2], r[2];
    if (!leaf_a && (leaf_b || na.s.r >= nb.s.r)) {
      const Vec3 cb = F * nb.s.c;
      const int ids[2] = {na.left, na.right};
      for (int s = 0; s < 2; ++s) {
        const auto& nc = a.nodes[static_cast<size_t>(ids[s])].s;
        child[s] = {ids[s], e.j, growth.a(nc), e.gb};
        o[s] = overlap(nc, child[s].ga, nb.s, e.gb, cb, r[s]);
      }
    } else {
      const int ids[2] = {nb.left, nb.right};
      for (int s = 0; s < 2; ++s) {
        const auto& nc = b.nodes[static_cast<size_t>(ids[s])].s;
        child[s] = {e.i, ids[s], e.ga, growth.b(nc)};
        o[s] = overlap(na.s, e.ga, nc, child[s].gb, F * nc.c, r[s]);
      }
    }
    // Kept unless proven apart (a NaN keeps a pair, as the comparison did before).
    const bool keep0 = !(o[0] < 0.0), keep1 = !(o[1] < 0.0);
    if (keep0 && keep1) {
      // The deeper overlap, r − d, first.
      const double d0 = std::sqrt(std::max(r[0] * r[0] - o[0], 0.0));
      const double d1 = std::sqrt(std::max(r[1] * r[1] - o[1], 0.0));
      const int deeper = r[1] - d1 > r[0] - d0 ? 1 : 0;
      stack[top++] = child[1 - deeper];
      stack[top++] = child[deeper];
    } else if (keep0) {
      stack[top++] = child[0];
    } else if (keep1) {
      stack[top++] = child[1];
    }
  }
  return false;
}

/// Do any two leaves of two geometries' trees touch (within `pad`, each node pair's spheres grown
/// by `grow(node_a, node_b)` more)? X_ab: b's body frame in a's. A node pair's two children pairs
/// are tested when it is split and only those that overlap are kept, the one overlapping deeper
/// visited first: a descent that ends at a touching leaf pair goes straight down to it, one that
/// proves the trees apart tests the same pairs in another order (measured in
/// docs/benchmark-log.md, "Deepest pair first").
template <class Grow>
inline bool grown_trees_touch(const RobotGeom& a, const RobotGeom& b, const Pose& X_ab, double pad,
                              const Grow& grow) {
  struct Growth {
    const Grow& grow;
    [[nodiscard]] double a(const Sphere&) const { return 0.0; }
    [[nodiscard]] double b(const Sphere&) const { return 0.0; }
    [[nodiscard]] double pair(const Sphere& sa, double, const Sphere& sb, double) const {
      return grow(sa, sb);
    }
  };
  return descend_tree_pair(a, b, X_ab, pad, Growth{grow});
}

/// The same with a node pair grown by `grow_a(node_a) + grow_b(node_b)`: each node's growth is
/// computed once per descent step that reaches it, not once per pair.
template <class GrowA, class GrowB>
inline bool grown_apart_trees_touch(const RobotGeom& a, const RobotGeom& b, const Pose& X_ab,
                                    double pad, const GrowA& grow_a, const GrowB& grow_b) {
  struct Growth {
    const GrowA& ga;
    const GrowB& gb;
    [[nodiscard]] double a(const Sphere& s) const { return ga(s); }
    [[nodiscard]] double b(const Sphere& s) const { return gb(s); }
    [[nodiscard]] double pair(const Sphere&, double x, const Sphere&, double y) const {
      return x + y;
    }
  };
  return descend_tree_pair(a, b, X_ab, pad, Growth{grow_a, grow_b});
}

/// Do any two leaves of two geometries' trees touch (within `pad`)? X_ab: b's body frame in a's.
inline bool trees_touch_rel(const RobotGeom& a, const RobotGeom& b, const Pose& X_ab, double pad) {
  return grown_trees_touch(a, b, X_ab, pad, [](const Sphere&, const Sphere&) { return 0.0; });
}

/// The same with both body frames in the world.
inline bool trees_touch(const RobotGeom& a, const Pose& Xa, const RobotGeom& b, const Pose& Xb,
                        double pad) {
  return trees_touch_rel(a, b, Xa.inverse(Eigen::Isometry) * Xb, pad);
}

/// How far the points of a sphere-tree node can move: for each joint that moves the node's body
/// (against the other body of a pair), its turn times the largest distance from the node to the
/// joint's axis (centre to axis plus radius; axes in the body frame at the cell's centre), all
/// times a Grönwall factor (a point's distance to an axis grows by at most the point's own
/// displacement M, so M' <= Σ|θ'|(d + M) integrates to M <= A·(e^S − 1)/S with A = Σ|Δθ|·d and
/// S = Σ|Δθ|).
struct NodeMotion {
  static constexpr int kMaxJoints = 4;
  int count = 0;
  std::array<Vec3, kMaxJoints> w{}, o{};  // axis direction and a point on it, body frame
  std::array<double, kMaxJoints> turn{};  // rad
  double factor = 1.0;

  void add(const Vec3& axis, const Vec3& point, double t) {
    w[static_cast<size_t>(count)] = axis;
    o[static_cast<size_t>(count)] = point;
    turn[static_cast<size_t>(count)] = t;
    ++count;
  }
  [[nodiscard]] double of(const Sphere& s) const {
    double m = 0.0;
    for (int i = 0; i < count; ++i)
      m += turn[static_cast<size_t>(i)] *
           (w[static_cast<size_t>(i)].cross(s.c - o[static_cast<size_t>(i)]).norm() + s.r);
    return factor * m;
  }
};

/// How far a point can move while revolute joints turn together from the middle of a straight
/// joint-space segment to either end, joint i by δ_i (signed, S = Σ|δ_i|), each joint's axis
/// (direction w_i through o_i) taken at the middle. With the point's velocity along the segment
/// v = Σ δ_i w_i × (p − o_i) and R the largest distance from the point to an o_i: the axes turn
/// at most S and the o_i move at most S·R per unit of the segment, so the acceleration is at most
/// 2·S²·R, R grows at most by the factor e^S, and the point moves at most
///   |v(middle)| + S²·e^S·R(middle).
/// A ball moves as its centre does. All vectors in one frame fixed to the link above the joints.

struct ChainMotion {
  Vec3 omega = Vec3::Zero();  // Σ δ_i w_i
  Vec3 k = Vec3::Zero();      // Σ δ_i w_i × o_i, so that v = omega × p − k
  Vec3 o_ref = Vec3::Zero();  // the first o_i; every o_i is within rho of it
  double rho = 0.0;
  double S = 0.0;
  double quad = 0.0;  // S²·e^S, set by finish()
  /// A second-order term for every point of one ball (see cap_for); +inf until it is set.
  double cap = std::numeric_limits<double>::infinity();
  static constexpr int kMaxJoints = 16;
  int count = 0;
  std::array<double, kMaxJoints> turn{};  // |δ_i|, in the order added
  std::array<Vec3, kMaxJoints> o{};

  void add(const Vec3& w, const Vec3& point, double delta) {
    omega += delta * w;
    k += delta * w.cross(point);
    if (count == 0) o_ref = point;
    rho = std::max(rho, (point - o_ref).norm());
    S += std::abs(delta);
    if (count < kMaxJoints) {
      turn[static_cast<size_t>(count)] = std::abs(delta);
      o[static_cast<size_t>(count)] = point;
    }
    ++count;
  }
  void finish() { quad = S * S * std::exp(S); }
  /// The second-order term joint by joint, for the points within r of c (same frame as the
  /// axes), the joints added nearest the body first. With R_i the distance to o_i, A_i the turn
  /// of the joints above joint i and B_i = Σ |δ_j|·R_j over joint i and those below it, the
  /// acceleration is at most Σ |δ_i|·(2·A_i·R_i + B_i) (the axis turns by A_i, o_i moves by
  /// A_i·R_i, the point by B_i more); each R_j grows by at most (e^S − 1)·max R. Tighter than
  /// S²·e^S·R where most of the turn is near the body.
  void cap_for(const Vec3& c, double r) {
    if (count > kMaxJoints || count == 0) return;
    double above = S, below = 0.0, sum = 0.0, r_max = 0.0;
    for (int t = 0; t < count; ++t) {
      const auto u = static_cast<size_t>(t);
      const double R = (c - o[u]).norm() + r;
      r_max = std::max(r_max, R);
      above -= turn[u];
      below += turn[u] * R;
      sum += turn[u] * (2.0 * std::max(above, 0.0) * R + below);
    }
    cap = 0.5 * sum + std::expm1(S) * S * S * r_max;
  }
  /// How far a ball can move, with the vectors in a frame B (X_BW: the world's pose in B; v is
  /// a velocity: v_B = R·v_W, and omega × p − k at p_W = X_WB·p_B gives k_B = R·(k − omega ×
  /// t_WB)).
  struct InFrame {
    Vec3 omega, k, o_ref;
    double rho, quad, cap;
    bool any;  // a joint moves
    [[nodiscard]] double of(const Sphere& s) const {
      if (!any) return 0.0;
      return (omega.cross(s.c) - k).norm() + second_order(s.c);
    }
    /// The second-order part of how far a point at c (or a ball holding it, by rho) moves.
    [[nodiscard]] double second_order(const Vec3& c) const {
      return std::min(cap, quad * ((c - o_ref).norm() + rho));
    }
  };
  [[nodiscard]] InFrame in_frame(const Pose& X_BW, const Vec3& t_WB) const {
    return {X_BW.linear() * omega,
            X_BW.linear() * (k - omega.cross(t_WB)),
            X_BW * o_ref,
            rho,
            quad,
            cap,
            count > 0};
  }
};

/// trees_touch with each tree's nodes grown by how far they can move: false proves the two
/// geometries apart by more than `pad` over the whole motion.
inline bool moving_trees_touch(const RobotGeom& a, const Pose& Xa, const NodeMotion& ma,
                               const RobotGeom& b, const Pose& Xb, const NodeMotion& mb,
                               double pad) {
  return grown_apart_trees_touch(
      a, b, Xa.inverse(Eigen::Isometry) * Xb, pad, [&](const Sphere& sa) { return ma.of(sa); },
      [&](const Sphere& sb) { return mb.of(sb); });
}

}  // namespace armkit::collision_detail

namespace armkit {
struct MeshCache::Impl : collision_detail::GeometryCache {
  explicit Impl(const SetupCacheOptions& disk) : GeometryCache(disk) {}
};
struct CollisionModel::Data : collision_detail::ModelData {};
struct CollisionScene::Data : collision_detail::SceneData {};
}  // namespace armkit
