#include "armkit/collision/collision_model.hpp"

#include <fcl/fcl.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <new>

#include "armkit/core/error.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "mesh_data.hpp"
#include "scene_data.hpp"
#include "setup_cache.hpp"

namespace armkit {

using GeomPtr = std::shared_ptr<fcl::CollisionGeometryd>;

namespace collision_detail {

namespace {

template <typename BV>
FclRef make_bvh(GeometryCache& cache, const Geometry& g, int kind) {
  // One hierarchy per (file, scale, kind), shared by every link, scene and thread of the model,
  // built when a query first needs it.
  return cache.bvh(g, kind, [](const TriangleMesh& mesh) -> GeomPtr {
    auto bvh = std::make_shared<fcl::BVHModel<BV>>();
    fill_bvh(*bvh, mesh);
    return bvh;
  });
}

// The OBB hierarchy, its fitted volumes replayed from the set-up cache when it holds them.
FclRef make_obb(GeometryCache& cache, const Geometry& g) {
  const auto [disk, key] = cache.obb_place(g);
  return cache.bvh(g, 0, [store = disk, file = key](const TriangleMesh& mesh) -> GeomPtr {
    return build_obb_hierarchy(mesh, store, file);
  });
}

}  // namespace

FclGeometry make_fcl_geometry(GeometryCache& cache, const Geometry& g) {
  switch (g.type) {
    case GeometryType::kBox: {
      GeomPtr p = std::make_shared<fcl::Boxd>(g.size.x(), g.size.y(), g.size.z());
      return {p, p};
    }
    case GeometryType::kCylinder: {
      GeomPtr p = std::make_shared<fcl::Cylinderd>(g.size.x(), g.size.y());
      return {p, p};
    }
    case GeometryType::kSphere: {
      GeomPtr p = std::make_shared<fcl::Sphered>(g.size.x());
      return {p, p};
    }
    case GeometryType::kMesh:
      // OBB for contact tests: FCL bounds a box, cylinder or sphere in closed form for OBB but
      // fits an OBBRSS by an eigen-decomposition on every query. OBBRSS for distances.
      return {make_obb(cache, g), make_bvh<fcl::OBBRSSd>(cache, g, 1)};
  }
  return {};
}

bool exact_pair(const FclGeometry& a, const Pose& Xa, const FclGeometry& b, const Pose& Xb,
                double padding) {
  fcl::CollisionRequestd creq;
  fcl::CollisionResultd cres;
  if (fcl::collide(a.collide.get(), Xa, b.collide.get(), Xb, creq, cres) > 0) return true;
  if (padding <= 0.0) return false;
  fcl::DistanceRequestd req;
  fcl::DistanceResultd res;
  return fcl::distance(a.distance.get(), Xa, b.distance.get(), Xb, req, res) < padding;
}

// ---------------------------------------------------------------------------------------------
// Building.

void SceneData::build_robot(const RobotModelPtr& m, double pad) {
  robot = m;
  padding = pad;
  const RobotModel& model = *m;
  const int nl = model.num_links();
  // Body of each link: walk up through fixed joints.
  link_body.assign(static_cast<size_t>(nl), -1);
  std::vector<int> body_of_ref(static_cast<size_t>(nl), -1);
  TreeWorkspace ws(model);
  forward_kinematics(model, ws, model.neutral_configuration());
  X_ref_link.assign(static_cast<size_t>(nl), Pose::Identity());
  for (int l = 0; l < nl; ++l) {
    const int ref = model.rigid_root(l);
    if (body_of_ref[static_cast<size_t>(ref)] < 0) {
      body_of_ref[static_cast<size_t>(ref)] = static_cast<int>(bodies.size());
      bodies.push_back(Body{ref, {}, {}, {}, {}, {}});
    }
    link_body[static_cast<size_t>(l)] = body_of_ref[static_cast<size_t>(ref)];
    // Fixed joints only between ref and l: this pose does not depend on q.
    X_ref_link[static_cast<size_t>(l)] =
        ws.X_RL[static_cast<size_t>(ref)].inverse() * ws.X_RL[static_cast<size_t>(l)];
  }
  // The moving joints above each body.
  for (auto& body : bodies) {
    int link = body.ref_link;
    while (model.link(link).parent_joint >= 0) {
      const Joint& j = model.joint(model.link(link).parent_joint);
      if (j.is_movable()) {
        AncestorJoint a;
        a.joint = model.link(link).parent_joint;
        a.position = j.is_mimic() ? model.joint(j.mimic.master).position_index : j.position_index;
        a.multiplier = j.is_mimic() ? std::abs(j.mimic.multiplier) : 1.0;
        body.chain.push_back(a);
      }
      link = j.parent_link;
    }
  }
  owners.clear();
  for (int l = 0; l < nl; ++l) owners.push_back(Owner{model.link(l).name, l, false, {}});
  for (int l = 0; l < nl; ++l) {
    const auto& collisions = model.link(l).collisions;
    for (size_t k = 0; k < collisions.size(); ++k)
      add_geom(l, l, collisions[k].X_LG, collisions[k], static_cast<int>(k));
  }
}

void SceneData::add_geom(int owner, int link, const Pose& X_LG, const Geometry& g, int source) {
  RobotGeom rg;
  rg.owner = owner;
  rg.link = link;
  rg.source = source;
  rg.body = link_body[static_cast<size_t>(link)];
  rg.X_LG = X_LG;
  rg.geom = make_fcl_geometry(*cache, g);
  const Pose X_BG = X_ref_link[static_cast<size_t>(link)] * X_LG;
  const auto [tree, triangles] = cache->scene_tree(g, kLeafRadius);
  std::vector<SphereTree::Node> nodes = tree->nodes;
  const Frame F(X_BG);  // inline: a Pose's product with a point is an out-of-line call
  for (auto& n : nodes) n.s.c = F * n.s.c;
  rg.nodes = SharedNodes(std::move(nodes));
  rg.triangles = triangles;
  rg.X_BG = X_BG;
  rg.bound = rg.nodes.front().s;
  geoms.push_back(std::move(rg));
}

std::shared_ptr<PairGrid> ModelData::grid(int link_a, int source_a, int link_b, int source_b,
                                          const std::vector<int>& positions) const {
  std::lock_guard lock(grid_mutex_);
  auto& grid = grids_[GridKey{link_a, source_a, link_b, source_b}];
  if (grid) return grid;
  const RobotModel& model = *robot_part.robot;
  const VecX lo = model.lower_limits(), hi = model.upper_limits();
  grid = std::make_shared<PairGrid>();
  grid->dims = static_cast<int>(positions.size());
  for (size_t d = 0; d < positions.size(); ++d) {
    grid->position[d] = positions[d];
    grid->lo[d] = lo[positions[d]];
  }
  double cell = PairGrid::kCoarsestCell;
  for (auto& level : grid->levels) {
    level.cell = cell;
    size_t n = 1;
    for (size_t d = 0; d < positions.size(); ++d) {
      const double range = hi[positions[d]] - lo[positions[d]];
      level.cells[d] = std::max(1, static_cast<int>(std::ceil(range / cell)));
      n *= static_cast<size_t>(level.cells[d]);
    }
    static_assert(PairGrid::kUnknown == 0);
    level.state.reset(static_cast<std::uint8_t*>(std::calloc(n, 1)));
    if (!level.state) throw std::bad_alloc();
    cell *= 0.5;
  }
  return grid;
}

}  // namespace collision_detail

MeshCache::MeshCache() : MeshCache(SetupCacheOptions::from_environment()) {}
MeshCache::MeshCache(const SetupCacheOptions& disk) : impl_(std::make_unique<Impl>(disk)) {}
MeshCache::~MeshCache() = default;

SetupCacheStats MeshCache::disk_stats() const {
  return impl_->disk_stats();
}

CollisionModel::CollisionModel(RobotModelPtr robot, AllowedCollisionMatrix acm,
                               CollisionOptions options, std::shared_ptr<MeshCache> meshes)
    : robot_(std::move(robot)),
      acm_(std::move(acm)),
      options_(options),
      data_(std::make_unique<Data>()) {
  if (!robot_) throw InvalidArgument("CollisionModel: no robot model");
  if (!std::isfinite(options_.padding) || options_.padding < 0.0)
    throw InvalidArgument("CollisionModel: padding must be a finite number >= 0 m, got " +
                          std::to_string(options_.padding));
  if (acm_.size() != robot_->num_links())
    throw InvalidArgument("CollisionModel: the allowed-collision matrix has " +
                          std::to_string(acm_.size()) + " links, the model '" + robot_->name() +
                          "' has " + std::to_string(robot_->num_links()));
  for (int l = 0; l < robot_->num_links(); ++l)
    if (acm_.link_names()[static_cast<size_t>(l)] != robot_->link(l).name)
      throw InvalidArgument(
          "CollisionModel: the allowed-collision matrix was made for another "
          "robot (link " +
          std::to_string(l) + " is '" + acm_.link_names()[static_cast<size_t>(l)] + "', not '" +
          robot_->link(l).name + "')");
  data_->meshes = meshes ? std::move(meshes) : std::make_shared<MeshCache>();
  data_->robot_part.cache = &data_->meshes->impl();
  data_->robot_part.model_data = data_.get();
  data_->robot_part.build_robot(robot_, options_.padding);
}

CollisionModel::~CollisionModel() = default;

}  // namespace armkit
