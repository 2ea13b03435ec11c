#include "armkit/collision/collision_scene.hpp"

#include <fcl/fcl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <set>

#include "armkit/core/check.hpp"
#include "armkit/core/error.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "mesh_data.hpp"
#include "scene_context.hpp"
#include "scene_data.hpp"

namespace armkit {

using collision_detail::Sphere;

namespace collision_detail {

void SceneData::rebuild_pairs(const AllowedCollisionMatrix& acm) {
  for (auto& b : bodies) {
    b.geoms.clear();
  }
  for (int i = 0; i < static_cast<int>(geoms.size()); ++i)
    bodies[static_cast<size_t>(geoms[static_cast<size_t>(i)].body)].geoms.push_back(i);
  for (auto& b : bodies) {
    std::vector<Sphere> all;
    for (int g : b.geoms) all.push_back(geoms[static_cast<size_t>(g)].bound);
    b.bound = all.empty() ? Sphere{} : collision_detail::enclosing_sphere(all);
  }
  auto allowed = [&](const Owner& a, const Owner& b) {
    if (!a.attached && !b.attached) return acm.allowed(a.link, b.link);
    if (a.attached && !b.attached)
      return b.link == a.link || a.touch.count(b.name) > 0 || acm.names_allowed(a.name, b.name);
    if (!a.attached && b.attached)
      return a.link == b.link || b.touch.count(a.name) > 0 || acm.names_allowed(a.name, b.name);
    return acm.names_allowed(a.name, b.name);
  };
  body_pairs.clear();
  std::map<std::pair<int, int>, size_t> index;
  for (int i = 0; i < static_cast<int>(geoms.size()); ++i)
    for (int j = i + 1; j < static_cast<int>(geoms.size()); ++j) {
      const auto& a = geoms[static_cast<size_t>(i)];
      const auto& b = geoms[static_cast<size_t>(j)];
      if (a.owner == b.owner) continue;
      const Owner& oa = owners[static_cast<size_t>(a.owner)];
      const Owner& ob = owners[static_cast<size_t>(b.owner)];
      // Links joined rigidly never move against each other: nothing to check.
      if (!oa.attached && !ob.attached && a.body == b.body) continue;
      if (allowed(oa, ob)) continue;
      const auto key = std::minmax(a.body, b.body);
      auto it = index.find(key);
      if (it == index.end()) {
        it = index.emplace(key, body_pairs.size()).first;
        body_pairs.push_back(BodyPair{key.first, key.second, {}, {}, {}, {}});
      }
      body_pairs[it->second].pairs.emplace_back(i, j);
    }
  for (auto& bp : body_pairs) {
    attach_grids(bp);
    // Runs of pairs sharing their first geometry. The shared descent only for three or more
    // parts, each at most a quarter the geometry's size (a UR5 forearm against a Robotiq
    // gripper's parts, 10-13 % off the planning median): with parts as large as the link (a Panda
    // link against its hand and fingers) the descent reaches far down before it rules a part
    // out, and the Panda's median was 40-60 % slower. At most 32 parts a run (one bit each).
    bp.runs.clear();
    for (size_t k = 0; k < bp.pairs.size();) {
      PairRun run{k, k + 1, false};
      while (run.end < bp.pairs.size() && run.end - run.first < 32 &&
             bp.pairs[run.end].first == bp.pairs[k].first)
        ++run.end;
      const double r = geoms[static_cast<size_t>(bp.pairs[k].first)].bound.r;
      run.shared_descent = run.end - run.first > 2;
      for (size_t q = run.first; q < run.end && run.shared_descent; ++q)
        run.shared_descent = geoms[static_cast<size_t>(bp.pairs[q].second)].bound.r <= 0.25 * r;
      bp.runs.push_back(run);
      k = run.end;
    }
  }
  // Scene pairs: every geometry against every object it is not allowed to touch.
  for (auto& g : geoms) {
    g.scene_objects.clear();
    for (int o = 0; o < static_cast<int>(objects.size()); ++o)
      if (!acm.names_allowed(owners[static_cast<size_t>(g.owner)].name,
                             objects[static_cast<size_t>(o)].id))
        g.scene_objects.push_back(o);
  }
  for (auto& b : bodies) {
    b.object_geoms.assign(objects.size(), {});
    for (int g : b.geoms)
      for (int o : geoms[static_cast<size_t>(g)].scene_objects)
        b.object_geoms[static_cast<size_t>(o)].push_back(g);
    b.objects.clear();
    for (int o = 0; o < static_cast<int>(objects.size()); ++o)
      if (!b.object_geoms[static_cast<size_t>(o)].empty()) b.objects.push_back(o);
  }
  object_bounds.clear();
  for (const auto& o : objects) object_bounds.push_back(o.bound);
  ++generation;
}

void SceneData::attach_grids(BodyPair& bp) {
  const Body& A = bodies[static_cast<size_t>(bp.a)];
  const Body& B = bodies[static_cast<size_t>(bp.b)];
  auto in_chain = [](const Body& body, int joint) {
    return std::any_of(body.chain.begin(), body.chain.end(),
                       [&](const AncestorJoint& a) { return a.joint == joint; });
  };
  bp.joints.clear();
  for (size_t e = 0; e < A.chain.size(); ++e)
    if (!in_chain(B, A.chain[e].joint)) bp.joints.emplace_back(0, static_cast<int>(e));
  for (size_t e = 0; e < B.chain.size(); ++e)
    if (!in_chain(A, B.chain[e].joint)) bp.joints.emplace_back(1, static_cast<int>(e));
  bp.grids.assign(bp.pairs.size(), nullptr);
  // Grids for pairs moved against each other by one or two revolute joints' entries, over
  // finite ranges, at most kMaxJoints joints a side.
  std::vector<int> positions;
  int per_side[2] = {0, 0};
  for (const auto& [side, e] : bp.joints) {
    const auto& j = (side == 0 ? A : B).chain[static_cast<size_t>(e)];
    if (robot->joint(j.joint).type == JointType::kPrismatic || j.position < 0) return;
    if (++per_side[side] > NodeMotion::kMaxJoints) return;
    if (std::find(positions.begin(), positions.end(), j.position) == positions.end())
      positions.push_back(j.position);
  }
  if (positions.empty() || positions.size() > 2) return;
  const VecX lo = robot->lower_limits(), hi = robot->upper_limits();
  for (int p : positions) {
    const double range = hi[p] - lo[p];
    if (!std::isfinite(range) || range > 8.0 * std::numbers::pi) return;
  }
  for (size_t k = 0; k < bp.pairs.size(); ++k) {
    const auto& ga = geoms[static_cast<size_t>(bp.pairs[k].first)];
    const auto& gb = geoms[static_cast<size_t>(bp.pairs[k].second)];
    if (ga.source < 0 || gb.source < 0) continue;  // a held object: it may change
    bp.grids[k] = model_data->grid(ga.link, ga.source, gb.link, gb.source, positions);
  }
}

SceneObject SceneData::make_object(const SceneObjectDescription& d) {
  if (d.shapes.empty())
    throw InvalidArgument((d.where.file.empty() ? "" : d.where.str() + ": ") + "scene object '" +
                          d.id + "' has no shapes");
  SceneObject o;
  o.id = d.id;
  o.X_WO = d.X_WO;
  std::vector<Sphere> bounds;
  for (const auto& g : d.shapes) {
    SceneShape s;
    s.geom = make_fcl_geometry(*cache, g);
    s.X_WS = d.X_WO * g.X_LG;
    s.X_SW = s.X_WS.inverse();
    switch (g.type) {
      case GeometryType::kBox:
        s.kind = SceneShape::Kind::kBox;
        s.half = 0.5 * g.size;
        s.solid = true;
        break;
      case GeometryType::kCylinder:
        s.kind = SceneShape::Kind::kCylinder;
        s.half = Vec3(g.size.x(), g.size.x(), 0.5 * g.size.y());
        break;
      case GeometryType::kSphere:
        s.kind = SceneShape::Kind::kSphere;
        s.half = Vec3::Constant(g.size.x());
        s.solid = true;
        break;
      case GeometryType::kMesh: {
        const auto [lo, hi] = collision_detail::local_bounds(*cache, g);
        s.kind = SceneShape::Kind::kBox;
        s.offset = 0.5 * (lo + hi);
        s.half = 0.5 * (hi - lo);
        break;
      }
    }
    s.primitive = g.type != GeometryType::kMesh;
    if (s.primitive) s.exact_half = s.half;
    // A small margin keeps the sphere tests conservative under rounding.
    s.half = s.half * (1.0 + 1e-9) + Vec3::Constant(1e-9);
    s.bound = Sphere{s.X_WS * s.offset, s.half.norm()};
    bounds.push_back(s.bound);
    o.shapes.push_back(std::move(s));
  }
  o.bound = collision_detail::enclosing_sphere(bounds);
  return o;
}

}  // namespace collision_detail

// ---------------------------------------------------------------------------------------------
// Context.

CollisionContext::CollisionContext(const CollisionScene& scene)
    : impl_(std::make_unique<Impl>(scene.model())) {
  impl_->sync(scene.data());
}
CollisionContext::~CollisionContext() = default;
CollisionContext::CollisionContext(CollisionContext&&) noexcept = default;
CollisionContext& CollisionContext::operator=(CollisionContext&&) noexcept = default;
std::uint64_t CollisionContext::checks() const {
  return impl_->checks;
}
std::uint64_t CollisionContext::exact_tests() const {
  return impl_->exact;
}
std::uint64_t CollisionContext::motion_checks() const {
  return impl_->motions;
}
std::uint64_t CollisionContext::grid_skips() const {
  return impl_->grid_skips;
}

// ---------------------------------------------------------------------------------------------
// Scene.

CollisionScene::CollisionScene(CollisionModelPtr model)
    : model_(std::move(model)), data_(std::make_unique<Data>()) {
  if (!model_) throw InvalidArgument("CollisionScene: no collision model");
  acm_ = model_->acm();
  static_cast<collision_detail::SceneData&>(*data_) = model_->data().robot_part;
  data_->rebuild_pairs(acm_);
}

CollisionScene::~CollisionScene() = default;

std::vector<std::string> CollisionScene::object_ids() const {
  std::vector<std::string> ids;
  for (const auto& o : data_->objects) ids.push_back(o.id);
  for (const auto& o : data_->owners)
    if (o.attached) ids.push_back(o.name);
  return ids;
}

namespace {
bool id_taken(const collision_detail::SceneData& d, const std::string& id) {
  for (const auto& o : d.objects)
    if (o.id == id) return true;
  for (const auto& o : d.owners)
    if (o.name == id) return true;  // also rejects ids equal to link names
  return false;
}
}  // namespace

void CollisionScene::add_object(const SceneObjectDescription& object) {
  if (object.id.empty()) throw InvalidArgument("scene object without an id");
  if (id_taken(*data_, object.id))
    throw InvalidArgument("scene object id '" + object.id +
                          "' is already used by an object or a link");
  data_->objects.push_back(data_->make_object(object));
  data_->rebuild_pairs(acm_);
}

void CollisionScene::add_scene(const PlanningSceneDescription& scene) {
  for (const auto& o : scene.objects) {
    if (id_taken(*data_, o.id))
      throw InvalidArgument(scene.source_file + ": scene object id '" + o.id +
                            "' is already used by an object or a link");
    data_->objects.push_back(data_->make_object(o));
  }
  for (const auto& [a, b] : scene.allowed_pairs) {
    const auto la = model().find_link(a), lb = model().find_link(b);
    if (la && lb)
      acm_.set(*la, *lb, AllowedReason::kUser);
    else
      acm_.allow_names(a, b);
  }
  data_->rebuild_pairs(acm_);
}

void CollisionScene::remove_object(const std::string& id) {
  auto& objs = data_->objects;
  auto it = std::find_if(objs.begin(), objs.end(), [&](const auto& o) { return o.id == id; });
  if (it != objs.end()) {
    objs.erase(it);
    data_->rebuild_pairs(acm_);
    return;
  }
  for (int o = model().num_links(); o < static_cast<int>(data_->owners.size()); ++o)
    if (data_->owners[static_cast<size_t>(o)].name == id) {
      data_->remove_owner(o);
      data_->rebuild_pairs(acm_);
      return;
    }
  throw InvalidArgument("no scene or held object '" + id + "'");
}

void CollisionScene::attach_object(const SceneObjectDescription& object, const std::string& link,
                                   const Pose& X_LO, const std::vector<std::string>& touch_links) {
  const auto l = model().find_link(link);
  if (!l) throw InvalidArgument("attach '" + object.id + "': the robot has no link '" + link + "'");
  if (object.id.empty()) throw InvalidArgument("attached object without an id");
  if (object.shapes.empty())
    throw InvalidArgument("attached object '" + object.id + "' has no shapes");
  if (id_taken(*data_, object.id))
    throw InvalidArgument("object id '" + object.id + "' is already used by an object or a link");
  for (const auto& t : touch_links)
    if (!model().find_link(t))
      throw InvalidArgument("attach '" + object.id + "': touch link '" + t + "' is not a link");
  const int owner = static_cast<int>(data_->owners.size());
  data_->owners.push_back(collision_detail::Owner{
      object.id, *l, true, std::set<std::string>(touch_links.begin(), touch_links.end())});
  data_->attached_X_LO.emplace(owner, X_LO);
  data_->attached_desc.emplace(owner, object);
  for (const auto& g : object.shapes) data_->add_geom(owner, *l, X_LO * g.X_LG, g);
  data_->rebuild_pairs(acm_);
}

void CollisionScene::detach_object(const std::string& id, const Eigen::Ref<const VecX>& q) {
  for (int o = model().num_links(); o < static_cast<int>(data_->owners.size()); ++o) {
    if (data_->owners[static_cast<size_t>(o)].name != id) continue;
    TreeWorkspace ws(model());
    forward_kinematics(model(), ws, q);
    SceneObjectDescription d = data_->attached_desc.at(o);
    d.X_WO = ws.X_RL[static_cast<size_t>(data_->owners[static_cast<size_t>(o)].link)] *
             data_->attached_X_LO.at(o);
    data_->remove_owner(o);
    data_->objects.push_back(data_->make_object(d));
    data_->rebuild_pairs(acm_);
    return;
  }
  throw InvalidArgument("no held object '" + id + "'");
}

void CollisionScene::set_allowed(const std::string& a, const std::string& b, bool allowed) {
  const auto la = model().find_link(a), lb = model().find_link(b);
  if (la && lb)
    acm_.set(*la, *lb, allowed ? AllowedReason::kUser : AllowedReason::kNone);
  else if (allowed)
    acm_.allow_names(a, b);
  else
    acm_.forbid_names(a, b);
  data_->rebuild_pairs(acm_);
}

Pose CollisionScene::object_pose(const std::string& id) const {
  for (const auto& o : data_->objects)
    if (o.id == id) return o.X_WO;
  throw InvalidArgument("no scene object '" + id + "'");
}

bool shapes_touch(const Geometry& a, const Pose& X_Wa, const Geometry& b, const Pose& X_Wb) {
  collision_detail::GeometryCache cache;
  const auto ga = collision_detail::make_fcl_geometry(cache, a);
  const auto gb = collision_detail::make_fcl_geometry(cache, b);
  return collision_detail::exact_pair(ga, X_Wa, gb, X_Wb, 0.0);
}

namespace collision_detail {

void prepare(const RobotModel& model, const SceneData& d, CollisionContext::Impl& c,
             const Eigen::Ref<const VecX>& q) {
  if (q.size() != model.num_positions())
    throw InvalidArgument("collision check: expected " + std::to_string(model.num_positions()) +
                          " joint values, got " + std::to_string(q.size()));
  c.sync(d);
  forward_kinematics_rigid(model, c.tree, q);
  for (size_t b = 0; b < d.bodies.size(); ++b) {
    c.X_WB[b] = c.tree.X_RL[static_cast<size_t>(d.bodies[b].ref_link)];
    c.body_c[b] = apply(c.X_WB[b], d.bodies[b].bound.c);
  }
  if (++c.current == 0) {
    std::fill(c.stamp.begin(), c.stamp.end(), 0u);
    c.current = 1;
  }
  ++c.checks;
}

const Pose& geom_pose(const SceneData& d, CollisionContext::Impl& c, int g) {
  const auto i = static_cast<size_t>(g);
  if (c.stamp[i] != c.current) {
    c.X_WG[i] = c.X_WB[static_cast<size_t>(d.geoms[i].body)] * d.geoms[i].X_BG;
    c.stamp[i] = c.current;
  }
  return c.X_WG[i];
}

}  // namespace collision_detail

namespace {

using collision_detail::exact_pair;
using collision_detail::geom_pose;
using collision_detail::prepare;
using collision_detail::SceneData;

bool exact_geom_shape(const SceneData& d, CollisionContext::Impl& c, int g,
                      const collision_detail::SceneShape& s, double pad) {
  ++c.exact;
  return exact_pair(d.geoms[static_cast<size_t>(g)].geom, geom_pose(d, c, g), s.geom, s.X_WS, pad);
}

bool exact_geom_geom(const SceneData& d, CollisionContext::Impl& c, int a, int b, double pad) {
  ++c.exact;
  return exact_pair(d.geoms[static_cast<size_t>(a)].geom, geom_pose(d, c, a),
                    d.geoms[static_cast<size_t>(b)].geom, geom_pose(d, c, b), pad);
}

/// Up to this many touching leaves, a mesh against a box or a ball is decided by the leaves'
/// triangles; beyond, by FCL (unless a part of the surface lies inside the shape).
constexpr int kMaxExactLeaves = 16;

// Conservative sphere tests: false proves the pair is apart by more than the padding.
bool may_touch_scene(const SceneData& d, const CollisionContext::Impl& c, int g,
                     const collision_detail::SceneShape& shape, double pad) {
  const auto& geom = d.geoms[static_cast<size_t>(g)];
  const Pose& X = c.X_WB[static_cast<size_t>(geom.body)];
  const Vec3 cg = collision_detail::apply(X, geom.bound.c);
  if (!collision_detail::spheres_overlap(cg, geom.bound.r + pad, shape.bound.c, shape.bound.r))
    return false;
  return collision_detail::tree_touches_shape(geom, X, shape, pad);
}

/// Tries to prove a grid cell free for the k-th pair of a body pair.
bool prove_cell(const SceneData& d, CollisionContext::Impl& c, const collision_detail::BodyPair& bp,
                size_t k, const collision_detail::PairGrid& grid,
                const collision_detail::PairGrid::Level& level, long cell,
                const Eigen::Ref<const VecX>& q) {
  // The cell's centre; the other entries do not move the pair against itself.
  c.q_cell = q;
  long rest = cell;
  for (int dim = grid.dims - 1; dim >= 0; --dim) {
    const auto u = static_cast<size_t>(dim);
    const long i = rest % level.cells[u];
    rest /= level.cells[u];
    c.q_cell[grid.position[u]] = grid.lo[u] + (static_cast<double>(i) + 0.5) * level.cell;
  }
  forward_kinematics_rigid(*d.robot, c.cell_tree, c.q_cell);
  const int bodies[2] = {bp.a, bp.b};
  Pose X_WB[2];
  for (int side = 0; side < 2; ++side)
    X_WB[side] =
        c.cell_tree.X_RL[static_cast<size_t>(d.bodies[static_cast<size_t>(bodies[side])].ref_link)];
  const Pose X_BW[2] = {X_WB[0].inverse(Eigen::Isometry), X_WB[1].inverse(Eigen::Isometry)};
  collision_detail::NodeMotion motion[2];
  double S = 0.0;
  for (const auto& [side, e] : bp.joints) {
    const auto& a = d.bodies[static_cast<size_t>(bodies[side])].chain[static_cast<size_t>(e)];
    const Joint& j = d.robot->joint(a.joint);
    // The axis passes through the child frame's origin.
    const Pose& X = c.cell_tree.X_RL[static_cast<size_t>(j.child_link)];
    const double turn = 0.5 * level.cell * a.multiplier;
    motion[side].add(X_BW[side].linear() * (X.linear() * j.axis), X_BW[side] * X.translation(),
                     turn);
    S += turn;
  }
  motion[0].factor = motion[1].factor = S < 1e-12 ? 1.0 : std::expm1(S) / S;
  const auto& ga = d.geoms[static_cast<size_t>(bp.pairs[k].first)];
  const auto& gb = d.geoms[static_cast<size_t>(bp.pairs[k].second)];
  const int sa = ga.body == bp.a ? 0 : 1;
  return !collision_detail::moving_trees_touch(ga, X_WB[sa], motion[sa], gb, X_WB[1 - sa],
                                               motion[1 - sa], d.padding);
}

/// Is a grid cell proven free for the k-th pair of a body pair? Proves it on its first use, or
/// with `defer` on its PairGrid::kUsesBeforeProof-th (q: a configuration whose other entries pose
/// the pair).
bool cell_free(const SceneData& d, CollisionContext::Impl& c, const collision_detail::BodyPair& bp,
               size_t k, const collision_detail::PairGrid& grid,
               const collision_detail::PairGrid::Level& level, long cell,
               const Eigen::Ref<const VecX>& q, bool defer) {
  using collision_detail::PairGrid;
  std::atomic_ref<std::uint8_t> state(level.state[static_cast<size_t>(cell)]);
  std::uint8_t known = state.load(std::memory_order_relaxed);
  if (known == PairGrid::kFree) return true;
  if (known == PairGrid::kTest) return false;
  // Unknown, or seen by earlier point checks.
  const int uses = known == PairGrid::kUnknown ? 0 : known - PairGrid::kSeen + 1;
  if (defer && uses + 1 < PairGrid::kUsesBeforeProof) {
    state.store(static_cast<std::uint8_t>(PairGrid::kSeen + uses), std::memory_order_relaxed);
    return false;
  }
  known = prove_cell(d, c, bp, k, grid, level, cell, q) ? PairGrid::kFree : PairGrid::kTest;
  state.store(known, std::memory_order_relaxed);
  return known == PairGrid::kFree;
}

/// Is the k-th pair of a body pair proven free in a grid cell that holds q? Proves cells on
/// their PairGrid::kUsesBeforeProof-th use, coarse first.
bool grid_free(const SceneData& d, CollisionContext::Impl& c, const collision_detail::BodyPair& bp,
               size_t k, const Eigen::Ref<const VecX>& q) {
  const auto* grid = bp.grids[k].get();
  if (!grid) return false;
  for (const auto& level : grid->levels) {
    const long cell = grid->cell_of(level, q.data());
    if (cell < 0) return false;
    if (cell_free(d, c, bp, k, *grid, level, cell, q, true)) {
      ++c.grid_skips;
      return true;
    }
  }
  return false;
}

bool may_touch_self(const SceneData& d, const CollisionContext::Impl& c, int i, int j, double pad) {
  const auto& gi = d.geoms[static_cast<size_t>(i)];
  const auto& gj = d.geoms[static_cast<size_t>(j)];
  return collision_detail::trees_touch(gi, c.X_WB[static_cast<size_t>(gi.body)], gj,
                                       c.X_WB[static_cast<size_t>(gj.body)], pad);
}

}  // namespace

namespace collision_detail {

/// Is the k-th pair of a body pair proven free in every grid cell the box between q_a and q_b
/// meets (at most kMaxRangeCells of them, on one level)? Proves cells on their first use, coarse
/// first; a level with an unprovable cell passes on to the finer one.
bool grid_range_free(const SceneData& d, CollisionContext::Impl& c,
                     const collision_detail::BodyPair& bp, size_t k,
                     const Eigen::Ref<const VecX>& q_a, const Eigen::Ref<const VecX>& q_b) {
  constexpr long kMaxRangeCells = 8;
  const auto* grid = bp.grids[k].get();
  if (!grid) return false;
  for (const auto& level : grid->levels) {
    std::array<long, 2> first{0, 0}, count{1, 1};
    long total = 1;
    for (int u = 0; u < grid->dims; ++u) {
      const auto du = static_cast<size_t>(u);
      const int p = grid->position[du];
      const double x0 = (std::min(q_a[p], q_b[p]) - grid->lo[du]) / level.cell;
      const double x1 = (std::max(q_a[p], q_b[p]) - grid->lo[du]) / level.cell;
      if (!(x0 >= 0.0) || !(x1 < level.cells[du])) return false;
      first[du] = static_cast<long>(x0);
      count[du] = static_cast<long>(x1) - first[du] + 1;
      total *= count[du];
    }
    if (total > kMaxRangeCells) return false;  // and more on the finer levels
    bool all_free = true;
    for (long i = 0; i < count[0] && all_free; ++i)
      for (long j = 0; j < count[1] && all_free; ++j) {
        const long cell =
            grid->dims == 1 ? first[0] + i : (first[0] + i) * level.cells[1] + first[1] + j;
        all_free = cell_free(d, c, bp, k, *grid, level, cell, q_a, false);
      }
    if (all_free) {
      ++c.grid_skips;
      return true;
    }
  }
  return false;
}

}  // namespace collision_detail

using collision_detail::grid_range_free;

bool CollisionScene::in_collision(CollisionContext& ctx, const Eigen::Ref<const VecX>& q) const {
  return sphere_check(ctx, q, false);
}

bool CollisionScene::in_collision_conservative(CollisionContext& ctx,
                                               const Eigen::Ref<const VecX>& q) const {
  return sphere_check(ctx, q, true);
}

bool CollisionScene::sphere_check(CollisionContext& ctx, const Eigen::Ref<const VecX>& q,
                                  bool conservative) const {
  const SceneData& d = *data_;
  auto& c = *ctx.impl_;
  prepare(model(), d, c, q);
  const double pad = d.padding;
  // Scene: body sphere against the object's sphere, then against the shape itself, then each
  // geometry's sphere, its tree, and exact geometry.
  auto scene_contact = [&](size_t b) {
    const auto& body = d.bodies[b];
    if (body.geoms.empty()) return false;
    const Pose& X = c.X_WB[b];
    const Vec3& cb = c.body_c[b];
    const double rb = body.bound.r + pad;
    for (const int o : body.objects) {
      const auto uo = static_cast<size_t>(o);
      const Sphere& bound = d.object_bounds[uo];
      if (!collision_detail::spheres_overlap(cb, rb, bound.c, bound.r)) continue;
      const auto& obj = d.objects[uo];
      const auto& gs = body.object_geoms[uo];
      for (const auto& shape : obj.shapes) {
        if (!collision_detail::sphere_touches_shape(shape, cb, rb)) continue;
        const Pose X_SB = shape.X_SW * X;  // the body frame in the shape's
        for (int g : gs) {
          const auto& geom = d.geoms[static_cast<size_t>(g)];
          if (gs.size() > 1 &&
              !collision_detail::sphere_touches_shape_local(
                  shape, collision_detail::apply(X_SB, geom.bound.c), geom.bound.r + pad))
            continue;
          if (conservative) {
            // The trees alone: the first touching leaf answers (docs/planning.md, "Conservative
            // checks").
            if (collision_detail::tree_touches_shape_rel(geom, X_SB, shape, pad)) return true;
          } else if (shape.primitive && geom.triangles) {
            // A mesh against a primitive: a part of the surface inside it, or the touching
            // leaves' triangles, decide; FCL where they cannot.
            const auto contact = collision_detail::mesh_meets_primitive(geom, X_SB, shape, pad,
                                                                        kMaxExactLeaves, c.exact);
            if (contact == collision_detail::LeafContact::kContact) return true;
            if (contact == collision_detail::LeafContact::kNone) continue;
            if (exact_geom_shape(d, c, g, shape, pad)) return true;
          } else if (collision_detail::tree_touches_shape_rel(geom, X_SB, shape, pad) &&
                     exact_geom_shape(d, c, g, shape, pad)) {
            return true;
          }
        }
      }
    }
    return false;
  };
  // Bodies from the tool back to the base: a contact ends the check, and the far bodies, which
  // move the most, meet the scene most often (docs/planning.md, "Body order").
  for (size_t b = d.bodies.size(); b-- > 0;)
    if (scene_contact(b)) return true;
  // Self: body spheres, geometry spheres, cover-sphere pairs, then exact geometry.
  for (const auto& bp : d.body_pairs) {
    const Pose& Xa = c.X_WB[static_cast<size_t>(bp.a)];
    const Pose& Xb = c.X_WB[static_cast<size_t>(bp.b)];
    const auto& ba = d.bodies[static_cast<size_t>(bp.a)];
    const auto& bb = d.bodies[static_cast<size_t>(bp.b)];
    if (!collision_detail::spheres_overlap(c.body_c[static_cast<size_t>(bp.a)], ba.bound.r + pad,
                                           c.body_c[static_cast<size_t>(bp.b)], bb.bound.r))
      continue;
    // b's frame in a's (and back), once for every geometry pair of the two bodies.
    const Pose X_ab = Xa.inverse(Eigen::Isometry) * Xb;
    Pose X_ba;
    bool have_ba = false;
    for (const auto& run : bp.runs) {
      // A run of pairs of one geometry with several of the other body's (a link against a
      // gripper's parts): one descent of its tree finds the parts whose bounding spheres it may
      // touch; only those pairs go on to the pair test.
      const int i = bp.pairs[run.first].first;
      const auto& gi = d.geoms[static_cast<size_t>(i)];
      if (gi.body != bp.a && !have_ba) {
        X_ba = X_ab.inverse(Eigen::Isometry);
        have_ba = true;
      }
      const Pose& X_ij = gi.body == bp.a ? X_ab : X_ba;  // the other body's frame in gi's
      std::uint32_t near = ~0u;
      if (run.shared_descent) {
        for (size_t r = run.first; r < run.end; ++r) {
          const auto& gj = d.geoms[static_cast<size_t>(bp.pairs[r].second)];
          c.ball_c[r - run.first] = collision_detail::apply(X_ij, gj.bound.c);
          c.ball_r[r - run.first] = gj.bound.r;
        }
        near = collision_detail::tree_meets_balls(gi, c.ball_c.data(), c.ball_r.data(),
                                                  static_cast<int>(run.end - run.first), pad);
      }
      for (size_t k = run.first; k < run.end; ++k) {
        if (!(near & (1u << (k - run.first))) || grid_free(d, c, bp, k, q)) continue;
        const int j = bp.pairs[k].second;
        const auto& gj = d.geoms[static_cast<size_t>(j)];
        if (collision_detail::trees_touch_rel(gi, gj, X_ij, pad) &&
            (conservative || exact_geom_geom(d, c, i, j, pad)))
          return true;
      }
    }
  }
  return false;
}

bool CollisionScene::motion_free(CollisionContext& ctx, const Eigen::Ref<const VecX>& q_a,
                                 const Eigen::Ref<const VecX>& q_b) const {
  const SceneData& d = *data_;
  auto& c = *ctx.impl_;
  const RobotModel& model = this->model();
  if (q_a.size() != model.num_positions() || q_b.size() != model.num_positions())
    throw InvalidArgument("motion check: expected " + std::to_string(model.num_positions()) +
                          " joint values at each end, got " + std::to_string(q_a.size()) + " and " +
                          std::to_string(q_b.size()));
  if (!q_a.allFinite() || !q_b.allFinite()) return false;
  // Poses at the segment's middle; every configuration of the segment is within half of each
  // entry's change from it.
  c.q_cell = 0.5 * (q_a + q_b);
  prepare(model, d, c, c.q_cell);
  ++c.motions;
  const double pad = d.padding;
  using collision_detail::ChainMotion;
  // Each moving joint's half change and axis (world frame, at the middle). The bound is for
  // turning joints: a prismatic joint that moves leaves the motion unproven.
  if (!collision_detail::set_joint_motion(model, c, [&](int p) { return 0.5 * (q_b[p] - q_a[p]); }))
    return false;
  auto add = [&](ChainMotion& m, const collision_detail::AncestorJoint& a) {
    const auto u = static_cast<size_t>(a.joint);
    if (c.joint_delta[u] != 0.0) m.add(c.joint_w[u], c.joint_o[u], c.joint_delta[u]);
  };
  // Scene: each body moved by its whole chain.
  const size_t nb = d.bodies.size();
  c.X_BW.resize(nb);
  c.body_growth.assign(nb, 0.0);
  for (size_t b = nb; b-- > 0;) {  // from the tool back, as in sphere_check
    const auto& body = d.bodies[b];
    const Pose& X = c.X_WB[b];
    c.X_BW[b] = X.inverse(Eigen::Isometry);
    if (body.geoms.empty()) continue;
    ChainMotion world_motion;
    for (const auto& a : body.chain) add(world_motion, a);
    world_motion.finish();
    const Vec3& cb = c.body_c[b];
    world_motion.cap_for(cb, body.bound.r);
    const auto m = world_motion.in_frame(c.X_BW[b], X.translation());
    c.body_growth[b] = m.of(body.bound);
    const double rb = body.bound.r + pad + c.body_growth[b];
    for (const int o : body.objects) {
      const auto uo = static_cast<size_t>(o);
      const Sphere& bound = d.object_bounds[uo];
      if (!collision_detail::spheres_overlap(cb, rb, bound.c, bound.r)) continue;
      const auto& gs = body.object_geoms[uo];
      for (const auto& shape : d.objects[uo].shapes) {
        if (!collision_detail::sphere_touches_shape(shape, cb, rb)) continue;
        const Pose X_SB = shape.X_SW * X;
        for (int g : gs)
          if (collision_detail::grown_tree_touches_shape_rel(
                  d.geoms[static_cast<size_t>(g)], X_SB, shape, pad,
                  [&](const Sphere& n) { return m.of(n); }))
            return false;
      }
    }
  }
  // Self: each body of a pair moved against their common ancestor by the joints above it alone,
  // which is less than each moves in the world: pairs apart by more than both bodies' motion in
  // the world are done with a sphere test.
  for (const auto& bp : d.body_pairs) {
    const auto ia = static_cast<size_t>(bp.a), ib = static_cast<size_t>(bp.b);
    const auto& ba = d.bodies[ia];
    const auto& bb = d.bodies[ib];
    const Pose& Xa = c.X_WB[ia];
    const Pose& Xb = c.X_WB[ib];
    if (!collision_detail::spheres_overlap(c.body_c[ia], ba.bound.r + pad + c.body_growth[ia],
                                           c.body_c[ib], bb.bound.r + c.body_growth[ib]))
      continue;
    ChainMotion side[2];
    for (const auto& [s, e] : bp.joints)
      add(side[s], d.bodies[s == 0 ? ia : ib].chain[static_cast<size_t>(e)]);
    side[0].finish();
    side[1].finish();
    side[0].cap_for(c.body_c[ia], ba.bound.r);
    side[1].cap_for(c.body_c[ib], bb.bound.r);
    const auto ma = side[0].in_frame(c.X_BW[ia], Xa.translation());
    const auto mb = side[1].in_frame(c.X_BW[ib], Xb.translation());
    const Pose X_ab = c.X_BW[ia] * Xb;
    for (size_t k = 0; k < bp.pairs.size(); ++k) {
      const auto [i, j] = bp.pairs[k];
      // The geometry on body a, then the one on body b.
      const bool swap = d.geoms[static_cast<size_t>(i)].body != bp.a;
      const auto& ga = d.geoms[static_cast<size_t>(swap ? j : i)];
      const auto& gb = d.geoms[static_cast<size_t>(swap ? i : j)];
      if (!collision_detail::spheres_overlap(ga.bound.c, ga.bound.r + pad + ma.of(ga.bound),
                                             collision_detail::apply(X_ab, gb.bound.c),
                                             gb.bound.r + mb.of(gb.bound)))
        continue;
      if (grid_range_free(d, c, bp, k, q_a, q_b)) continue;
      if (collision_detail::grown_apart_trees_touch(
              ga, gb, X_ab, pad, [&](const Sphere& sa) { return ma.of(sa); },
              [&](const Sphere& sb) { return mb.of(sb); }))
        return false;
    }
  }
  return true;
}

bool CollisionScene::in_collision_exact(CollisionContext& ctx,
                                        const Eigen::Ref<const VecX>& q) const {
  const SceneData& d = *data_;
  auto& c = *ctx.impl_;
  prepare(model(), d, c, q);
  const double pad = d.padding;
  for (int g = 0; g < static_cast<int>(d.geoms.size()); ++g)
    for (int o : d.geoms[static_cast<size_t>(g)].scene_objects)
      for (const auto& shape : d.objects[static_cast<size_t>(o)].shapes)
        if (exact_geom_shape(d, c, g, shape, pad)) return true;
  for (const auto& bp : d.body_pairs)
    for (const auto& [i, j] : bp.pairs)
      if (exact_geom_geom(d, c, i, j, pad)) return true;
  return false;
}

std::vector<CollisionPair> CollisionScene::colliding_pairs(CollisionContext& ctx,
                                                           const Eigen::Ref<const VecX>& q) const {
  const SceneData& d = *data_;
  auto& c = *ctx.impl_;
  prepare(model(), d, c, q);
  const double pad = d.padding;
  std::set<std::tuple<std::string, std::string, bool>> found;
  for (int g = 0; g < static_cast<int>(d.geoms.size()); ++g)
    for (int o : d.geoms[static_cast<size_t>(g)].scene_objects)
      for (const auto& shape : d.objects[static_cast<size_t>(o)].shapes)
        if (may_touch_scene(d, c, g, shape, pad) && exact_geom_shape(d, c, g, shape, pad))
          found.emplace(d.owners[static_cast<size_t>(d.geoms[static_cast<size_t>(g)].owner)].name,
                        d.objects[static_cast<size_t>(o)].id, true);
  for (const auto& bp : d.body_pairs)
    for (const auto& [i, j] : bp.pairs)
      if (may_touch_self(d, c, i, j, pad) && exact_geom_geom(d, c, i, j, pad)) {
        std::string a = d.owners[static_cast<size_t>(d.geoms[static_cast<size_t>(i)].owner)].name;
        std::string b = d.owners[static_cast<size_t>(d.geoms[static_cast<size_t>(j)].owner)].name;
        if (b < a) std::swap(a, b);
        found.emplace(a, b, false);
      }
  std::vector<CollisionPair> out;
  for (const auto& [a, b, scene] : found) out.push_back({a, b, scene});
  return out;
}

double CollisionScene::scene_clearance(CollisionContext& ctx,
                                       const Eigen::Ref<const VecX>& q) const {
  const SceneData& d = *data_;
  auto& c = *ctx.impl_;
  prepare(model(), d, c, q);
  double best = std::numeric_limits<double>::infinity();
  for (int g = 0; g < static_cast<int>(d.geoms.size()); ++g) {
    const auto& geom = d.geoms[static_cast<size_t>(g)];
    const Vec3 cg = c.X_WB[static_cast<size_t>(geom.body)] * geom.bound.c;
    for (int o : geom.scene_objects)
      for (const auto& shape : d.objects[static_cast<size_t>(o)].shapes) {
        // The bounding spheres give a lower bound: skip pairs that cannot beat the best so far.
        const double lower = (cg - shape.bound.c).norm() - geom.bound.r - shape.bound.r;
        if (lower >= best) continue;
        fcl::CollisionRequestd creq;
        fcl::CollisionResultd cres;
        ++c.exact;
        if (fcl::collide(geom.geom.collide.get(), geom_pose(d, c, g), shape.geom.collide.get(),
                         shape.X_WS, creq, cres) > 0)
          return 0.0;
        fcl::DistanceRequestd req;
        fcl::DistanceResultd res;
        const double dist = fcl::distance(geom.geom.distance.get(), geom_pose(d, c, g),
                                          shape.geom.distance.get(), shape.X_WS, req, res);
        best = std::min(best, std::max(dist, 0.0));
      }
  }
  return best;
}

}  // namespace armkit

namespace armkit::collision_detail {

void SceneData::remove_owner(int owner) {
  geoms.erase(std::remove_if(geoms.begin(), geoms.end(),
                             [&](const RobotGeom& g) { return g.owner == owner; }),
              geoms.end());
  for (auto& g : geoms)
    if (g.owner > owner) --g.owner;
  owners.erase(owners.begin() + owner);
  std::map<int, Pose> x;
  std::map<int, SceneObjectDescription> dsc;
  for (auto& [k, v] : attached_X_LO)
    if (k != owner) x.emplace(k > owner ? k - 1 : k, v);
  for (auto& [k, v] : attached_desc)
    if (k != owner) dsc.emplace(k > owner ? k - 1 : k, v);
  attached_X_LO = std::move(x);
  attached_desc = std::move(dsc);
}

}  // namespace armkit::collision_detail
