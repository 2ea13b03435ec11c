// view_data_json: the robot, the scene and the motion, sampled and packed for the page.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <optional>

#include "../collision/mesh_data.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/paths.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "armkit/model/load.hpp"
#include "armkit/task/scenario.hpp"
#include "armkit/view/view.hpp"
#include "file.hpp"
#include "view_detail.hpp"

namespace armkit {
namespace {

namespace fs = std::filesystem;
using collision_detail::GeometryCache;
using nlohmann::json;

// The leaf size of the sphere trees (m): the collision layer's, so that the spheres shown are
// the upper levels of the trees it tests.
constexpr double kSphereLeaf = 0.003;

// A file a plan names: as written when it exists, else beside the plan file.
std::optional<fs::path> beside_plan(const Plan& plan, const std::string& file) {
  if (file.empty()) return std::nullopt;
  std::error_code ec;
  const fs::path p(file);
  if (fs::is_regular_file(p, ec)) return p;
  if (p.is_relative()) {
    const fs::path dir = fs::path(plan.source).parent_path();
    if (fs::is_regular_file(dir / p, ec)) return dir / p;
    if (fs::is_regular_file(dir / p.filename(), ec)) return dir / p.filename();
  }
  return std::nullopt;
}

json pose_json(const Pose& X) {
  const Eigen::Quaterniond q(X.rotation());
  const Vec3 p = X.translation();
  return {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
}

void append_pose(std::vector<float>& out, const Pose& X) {
  const Eigen::Quaterniond q(X.rotation());
  const Vec3 p = X.translation();
  for (double v : {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()})
    out.push_back(static_cast<float>(v));
}

Pose translate(const Vec3& t) {
  Pose X = Pose::Identity();
  X.translation() = t;
  return X;
}

// Meshes by file and scale, each packed once; shapes refer to them by index.
class MeshTable {
 public:
  MeshTable(GeometryCache& cache, int budget) : cache_(cache), budget_(budget) {}

  // The shape of a geometry for the page: a primitive, or a mesh by index.
  json shape(const Geometry& g) {
    json s{{"pose", pose_json(g.X_LG)}};
    switch (g.type) {
      case GeometryType::kBox:
        s["box"] = {g.size.x(), g.size.y(), g.size.z()};
        break;
      case GeometryType::kCylinder:
        s["cylinder"] = {g.size.x(), g.size.y()};
        break;
      case GeometryType::kSphere:
        s["sphere"] = g.size.x();
        break;
      case GeometryType::kMesh:
        s["mesh"] = index(g);
        break;
    }
    return s;
  }
  // A visual mesh, read once.
  const view_detail::Mesh& mesh(const Geometry& g) {
    const auto key = key_of(g);
    if (auto it = visual_.find(key); it != visual_.end()) return it->second;
    const auto& m = cache_.mesh(g);
    view_detail::Mesh v{m.vertices, m.triangles};
    return visual_.emplace(key, std::move(v)).first->second;
  }
  // Every mesh packed, decimated to its share of the budget (in proportion to its triangles).
  json take() {
    json packed = json::array();
    const double scale =
        original_ > budget_ ? static_cast<double>(budget_) / static_cast<double>(original_) : 1.0;
    for (std::size_t i = 0; i < order_.size(); ++i) {
      const auto& m = visual_.at(order_[i]);
      const int n = static_cast<int>(m.triangles.size());
      const int share = std::max(std::min(n, 200), static_cast<int>(scale * n));
      json p = view_detail::pack_mesh(view_detail::decimate(m, share));
      p["file"] = fs::path(order_[i].first).filename().string();
      p["original_triangles"] = n;
      packed.push_back(std::move(p));
    }
    return packed;
  }
  int original_triangles() const { return original_; }

 private:
  using Key = std::pair<std::string, std::array<double, 3>>;
  static Key key_of(const Geometry& g) {
    return {g.mesh_path, {g.mesh_scale.x(), g.mesh_scale.y(), g.mesh_scale.z()}};
  }
  int index(const Geometry& g) {
    const Key key = key_of(g);
    if (auto it = ids_.find(key); it != ids_.end()) return it->second;
    original_ += static_cast<int>(mesh(g).triangles.size());
    order_.push_back(key);
    return ids_[key] = static_cast<int>(order_.size()) - 1;
  }

  GeometryCache& cache_;
  int budget_;
  int original_ = 0;
  std::vector<Key> order_;
  std::map<Key, int> ids_;
  std::map<Key, view_detail::Mesh> visual_;
};

// The collision spheres of a geometry in its link's frame: the sphere tree cut where a node's
// radius is at most `fraction` of the root's, or at the leaves.
json sphere_cut(GeometryCache& cache, const Geometry& g, double fraction) {
  const auto& tree = cache.sphere_tree(g, kSphereLeaf);
  json out = json::array();
  if (tree.nodes.empty()) return out;
  const double limit = fraction * tree.nodes.front().s.r;
  std::vector<int> stack{0};
  while (!stack.empty()) {
    const auto& n = tree.nodes[static_cast<std::size_t>(stack.back())];
    stack.pop_back();
    if (n.left < 0 || n.s.r <= limit) {
      const Vec3 c = g.X_LG * n.s.c;
      out.push_back({c.x(), c.y(), c.z(), n.s.r});
    } else {
      stack.push_back(n.left);
      stack.push_back(n.right);
    }
  }
  return out;
}

// The page's tracks: every link with geometry, the held objects, the gripper.
struct Track {
  std::string name, kind;  // kind: "link", "object", "gripper"
  int link = -1;           // link tracks: the model's link
  json shapes = json::array(), spheres = json::array();
};

// A surface point of the robot near the tool for the browser test: the vertex of the tip's (or
// the nearest ancestor's) first visual mesh closest to its bounds' centre, in that link's frame.
std::optional<std::pair<int, Vec3>> probe_point(const RobotModel& m, MeshTable& meshes, int tip,
                                                const std::vector<int>& track_of_link) {
  for (int l = tip; l >= 0;) {
    const Link& link = m.link(l);
    for (const auto& g : link.visuals) {
      if (g.type != GeometryType::kMesh || track_of_link[static_cast<std::size_t>(l)] < 0) continue;
      const auto& mesh = meshes.mesh(g);
      Vec3 lo = mesh.vertices.front(), hi = lo;
      for (const auto& v : mesh.vertices) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
      }
      const Vec3 mid = 0.5 * (lo + hi);
      Vec3 best = mesh.vertices.front();
      for (const auto& v : mesh.vertices)
        if ((v - mid).squaredNorm() < (best - mid).squaredNorm()) best = v;
      return std::pair{track_of_link[static_cast<std::size_t>(l)], Vec3(g.X_LG * best)};
    }
    if (link.parent_joint < 0) break;
    l = m.joint(link.parent_joint).parent_link;
  }
  return std::nullopt;
}

// What the page draws and how it moves, in the robot's root frame.
struct Motion {
  std::vector<Track> tracks;
  std::vector<float> poses, tool;  // per frame: 7 per track; TCP xyz
  std::vector<int> frame_segment;  // per frame
  std::vector<float> q, qd, qdd;   // per plot sample, joint-major rows
  std::vector<float> plot_t;
  std::vector<double> segment_start;  // per segment (s)
};

struct Context {
  const Plan& plan;
  const RobotModel& model;
  std::optional<Scenario> scenario;
  std::vector<int> chain_positions;  // the plan's joints in the model's configuration
  VecX q_full;                       // the configuration the chain's values go into
  int tip = -1;
};

Context make_context(const Plan& plan, const RobotModel& model, std::optional<Scenario> scenario) {
  Context c{plan, model, std::move(scenario), {}, VecX::Zero(model.num_positions()), -1};
  const std::string source = plan.source.empty() ? std::string("plan") : plan.source;
  for (const auto& name : plan.joint_names) {
    const auto j = model.find_joint(name);
    if (!j || model.joint(*j).position_index < 0)
      throw InvalidArgument(source + ": joint '" + name + "' is not a movable joint of " +
                            model.name());
    c.chain_positions.push_back(model.joint(*j).position_index);
  }
  const auto tip = model.find_link(plan.tip_link);
  if (!tip)
    throw InvalidArgument(source + ": tip link '" + plan.tip_link + "' is not a link of " +
                          model.name());
  c.tip = *tip;
  if (c.scenario && c.scenario->start && c.scenario->start->size() == model.num_positions())
    c.q_full = *c.scenario->start;
  const VecX lo = model.lower_limits(), hi = model.upper_limits();
  for (Eigen::Index i = 0; i < c.q_full.size(); ++i)
    c.q_full[i] = std::clamp(c.q_full[i], std::max(lo[i], -1e9), std::min(hi[i], 1e9));
  return c;
}

// Objects: where each rests, and the grasp (link, X_LO) of the held ones.
struct ObjectState {
  Pose rest = Pose::Identity();
  int link = -1;
  Pose X_LO = Pose::Identity();
};

void add_gripper_tracks(const Context& c, std::vector<Track>& tracks) {
  if (!c.scenario) return;
  const GripperSpec& g = c.scenario->gripper;
  const Vec3 finger(g.finger.y(), g.finger.x(), g.finger.z());
  for (const char* side : {"finger_left", "finger_right"}) {
    Track t{std::string("gripper/") + side, "gripper", -1, json::array(), json::array()};
    t.shapes.push_back(
        {{"pose", pose_json(Pose::Identity())}, {"box", {finger.x(), finger.y(), finger.z()}}});
    tracks.push_back(std::move(t));
  }
  if ((g.palm.array() > 0).all()) {
    Track t{"gripper/palm", "gripper", -1, json::array(), json::array()};
    t.shapes.push_back(
        {{"pose", pose_json(Pose::Identity())}, {"box", {g.palm.x(), g.palm.y(), g.palm.z()}}});
    tracks.push_back(std::move(t));
  }
}

// The gripper parts' poses at a tip pose and finger gap, as the task layer places them.
void append_gripper(const Context& c, const Pose& X_R_tcp, double gap, std::vector<float>& out) {
  if (!c.scenario) return;
  const GripperSpec& g = c.scenario->gripper;
  const double L = g.finger.z(), y = 0.5 * gap + 0.5 * g.finger.x();
  append_pose(out, X_R_tcp * translate(Vec3(0, y, -0.5 * L)));
  append_pose(out, X_R_tcp * translate(Vec3(0, -y, -0.5 * L)));
  if ((g.palm.array() > 0).all())
    append_pose(out, X_R_tcp * translate(Vec3(0, 0, -L - 0.5 * g.palm.z())));
}

// Samples the poses of every track at the frame rate, segment by segment, objects carried from
// each grasp to each place.
void sample_frames(const Context& c, const ViewSettings& s, Motion& m,
                   std::map<std::string, ObjectState>& objects,
                   const std::vector<std::string>& object_order) {
  TreeWorkspace ws(c.model);
  VecX q = c.q_full;
  const int dof = static_cast<int>(c.chain_positions.size());
  VecX qj(dof);
  auto pose_at = [&](const PlanSegment& seg, double tau) {
    qj = seg.trajectory.position_at(tau);
    for (int i = 0; i < dof; ++i) q[c.chain_positions[static_cast<std::size_t>(i)]] = qj[i];
    forward_kinematics(c.model, ws, q);
  };
  auto attached = [&](const ObjectState& o) {
    return Pose(ws.X_RL[static_cast<std::size_t>(o.link)] * o.X_LO);
  };
  const double dt = 1.0 / s.frame_rate_hz;
  double start = 0.0;
  for (std::size_t k = 0; k < c.plan.segments.size(); ++k) {
    const PlanSegment& seg = c.plan.segments[k];
    const double T = seg.trajectory.duration();
    m.segment_start.push_back(start);
    const bool last = k + 1 == c.plan.segments.size();
    // Frames at global times n·dt in [start, start + T), and the very end on the last segment.
    for (auto n = static_cast<long>(std::ceil(start / dt - 1e-9));; ++n) {
      double t = static_cast<double>(n) * dt;
      if (t >= start + T - 1e-12) {
        if (!last || t > start + T + dt - 1e-12) break;
        t = start + T;
      }
      pose_at(seg, t - start);
      for (const auto& tr : m.tracks)
        if (tr.kind == "link") append_pose(m.poses, ws.X_RL[static_cast<std::size_t>(tr.link)]);
      for (const auto& name : object_order) {
        const ObjectState& o = objects[name];
        const bool held = std::find(seg.held.begin(), seg.held.end(), name) != seg.held.end();
        append_pose(m.poses, held && o.link >= 0 ? attached(o) : o.rest);
      }
      const Pose X_tcp = ws.X_RL[static_cast<std::size_t>(c.tip)] * c.plan.X_tip_tcp;
      append_gripper(c, X_tcp, seg.gap, m.poses);
      for (int a = 0; a < 3; ++a) m.tool.push_back(static_cast<float>(X_tcp.translation()[a]));
      m.frame_segment.push_back(static_cast<int>(k));
      if (t == start + T) break;
    }
    // At the segment's end: the held objects rest where the gripper is; a close event grasps.
    pose_at(seg, T);
    for (const auto& name : seg.held)
      if (auto it = objects.find(name); it != objects.end() && it->second.link >= 0)
        it->second.rest = attached(it->second);
    if (seg.event.type == GripperEvent::Type::kClose) {
      if (auto it = objects.find(seg.event.object); it != objects.end()) {
        const auto l = c.model.find_link(seg.event.link);
        it->second.link = l ? *l : c.tip;
        it->second.X_LO = seg.event.X_LO;
      }
    }
    start += T;
  }
}

// Joint position, velocity and acceleration at `rate` for the plots.
void sample_joints(const Plan& plan, double rate, Motion& m) {
  const auto dof = static_cast<Eigen::Index>(plan.joint_names.size());
  VecX q(dof), qd(dof), qdd(dof);
  std::vector<std::vector<float>> rows(3 * static_cast<std::size_t>(dof));
  double start = 0.0;
  for (std::size_t k = 0; k < plan.segments.size(); ++k) {
    const auto& tr = plan.segments[k].trajectory;
    const double T = tr.duration();
    const bool last = k + 1 == plan.segments.size();
    for (double tau = 0.0;; tau += 1.0 / rate) {
      const bool end = tau >= T - 1e-12;
      if (end && !last) break;
      tr.evaluate(std::min(tau, T), q, qd, qdd);
      m.plot_t.push_back(static_cast<float>(start + std::min(tau, T)));
      for (Eigen::Index j = 0; j < dof; ++j) {
        const auto r = static_cast<std::size_t>(j);
        rows[r].push_back(static_cast<float>(q[j]));
        rows[static_cast<std::size_t>(dof) + r].push_back(static_cast<float>(qd[j]));
        rows[2 * static_cast<std::size_t>(dof) + r].push_back(static_cast<float>(qdd[j]));
      }
      if (end) break;
    }
    start += T;
  }
  for (Eigen::Index j = 0; j < dof; ++j) {
    const auto r = static_cast<std::size_t>(j);
    m.q.insert(m.q.end(), rows[r].begin(), rows[r].end());
    m.qd.insert(m.qd.end(), rows[static_cast<std::size_t>(dof) + r].begin(),
                rows[static_cast<std::size_t>(dof) + r].end());
    m.qdd.insert(m.qdd.end(), rows[2 * static_cast<std::size_t>(dof) + r].begin(),
                 rows[2 * static_cast<std::size_t>(dof) + r].end());
  }
}

void robot_tracks(const Context& c, MeshTable& meshes, GeometryCache& cache, const ViewSettings& s,
                  Motion& m, std::vector<int>& track_of_link) {
  track_of_link.assign(static_cast<std::size_t>(c.model.num_links()), -1);
  for (int l = 0; l < c.model.num_links(); ++l) {
    const Link& link = c.model.link(l);
    if (link.visuals.empty() && link.collisions.empty()) continue;
    Track t{link.name, "link", l, json::array(), json::array()};
    for (const auto& g : link.visuals) t.shapes.push_back(meshes.shape(g));
    for (const auto& g : link.collisions)
      for (auto& sp : sphere_cut(cache, g, s.sphere_fraction)) t.spheres.push_back(std::move(sp));
    track_of_link[static_cast<std::size_t>(l)] = static_cast<int>(m.tracks.size());
    m.tracks.push_back(std::move(t));
  }
}

json limits_json(const Context& c) {
  json j = json::array();
  for (std::size_t i = 0; i < c.plan.joint_names.size(); ++i) {
    const Joint& joint = c.model.joint(c.model.joint_index(c.plan.joint_names[i]));
    auto finite = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
    const auto k = static_cast<Eigen::Index>(i);
    j.push_back(
        {{"name", joint.name},
         {"type", to_string(joint.type)},
         {"lower", finite(joint.limits.lower)},
         {"upper", finite(joint.limits.upper)},
         {"velocity",
          c.plan.limits.velocity.size() > k ? c.plan.limits.velocity[k] : joint.limits.velocity},
         {"acceleration", c.plan.limits.acceleration.size() > k ? c.plan.limits.acceleration[k]
                                                                : joint.limits.acceleration},
         {"model_velocity", joint.limits.velocity},
         {"model_acceleration", joint.limits.acceleration}});
  }
  return j;
}

// The scenario of a plan, or nullopt with a note saying why there is none.
std::optional<Scenario> plan_scenario(const Plan& plan, const ViewSettings& s, std::string& note) {
  const std::string named = s.scenario_file.empty() ? plan.scenario_file : s.scenario_file.string();
  auto file =
      s.scenario_file.empty() ? beside_plan(plan, named) : std::optional<fs::path>(s.scenario_file);
  std::error_code ec;
  if (!file && !named.empty() && fs::path(named).is_relative() &&
      fs::is_regular_file(data_dir() / named, ec))
    file = data_dir() / named;  // a shipped scenario, planned from the source tree's root
  if (!file) {
    note += named.empty() ? "the plan names no scenario: no scene or objects shown\n"
                          : "scenario '" + named +
                                "' not found (give --scenario): no scene or "
                                "objects shown\n";
    return std::nullopt;
  }
  return load_scenario(*file);
}

}  // namespace

std::string view_data_json(const Plan& plan, const ViewExecution* execution,
                           const ViewSettings& settings, std::string* notes) {
  if (!(settings.frame_rate_hz > 0 && settings.frame_rate_hz <= 1000))
    throw InvalidArgument("view: the frame rate must be within (0, 1000] Hz");
  if (settings.triangle_budget < 1000)
    throw InvalidArgument("view: triangle_budget must be ≥ 1000");
  if (!(settings.sphere_fraction > 0 && settings.sphere_fraction <= 1))
    throw InvalidArgument("view: sphere_fraction must be within (0, 1]");
  check_plan(plan);
  std::string note;
  const auto robot_file = beside_plan(plan, plan.robot_file);
  if (!robot_file)
    throw FileError((plan.source.empty() ? std::string("plan") : plan.source) + ": robot file '" +
                    plan.robot_file + "' not found");
  const RobotModelPtr model = load_robot(*robot_file);
  Context c = make_context(plan, *model, plan_scenario(plan, settings, note));
  GeometryCache cache;
  MeshTable meshes(cache, settings.triangle_budget);
  Motion m;
  std::vector<int> track_of_link;
  robot_tracks(c, meshes, cache, settings, m, track_of_link);
  std::map<std::string, ObjectState> objects;
  std::vector<std::string> object_order;
  json scene = json::array();
  if (c.scenario) {
    for (const auto& o : c.scenario->objects) {
      Geometry g = o.geometry;
      g.X_LG = Pose::Identity();
      Track t{o.id, "object", -1, json::array(), json::array()};
      t.shapes.push_back(meshes.shape(g));
      m.tracks.push_back(std::move(t));
      objects[o.id].rest = o.geometry.X_LG;
      object_order.push_back(o.id);
    }
    for (const auto& o : c.scenario->scene)
      scene.push_back({{"name", o.id}, {"shape", meshes.shape(o.geometry)}});
    add_gripper_tracks(c, m.tracks);
  }
  sample_frames(c, settings, m, objects, object_order);
  const double plot_rate = std::max(settings.frame_rate_hz, 100.0);
  sample_joints(plan, plot_rate, m);

  json tracks = json::array();
  for (auto& t : m.tracks)
    tracks.push_back({{"name", t.name},
                      {"kind", t.kind},
                      {"shapes", std::move(t.shapes)},
                      {"spheres", std::move(t.spheres)}});
  json segments = json::array();
  for (std::size_t k = 0; k < plan.segments.size(); ++k) {
    const auto& seg = plan.segments[k];
    json e{{"kind", to_string(seg.kind)},
           {"task", seg.task},
           {"object", seg.object},
           {"start", m.segment_start[k]},
           {"duration", seg.trajectory.duration()},
           {"held", seg.held}};
    if (seg.event.type != GripperEvent::Type::kNone)
      e["event"] = {{"type", seg.event.type == GripperEvent::Type::kClose ? "close" : "open"},
                    {"object", seg.event.object}};
    segments.push_back(std::move(e));
  }
  double total = 0.0;
  for (const auto& seg : plan.segments) total += seg.trajectory.duration();
  json j{{"format", "armkit_view"},
         {"version", 1},
         {"title", plan.scenario_name.empty() ? plan.robot_name : plan.scenario_name},
         {"robot", plan.robot_name},
         {"scenario", plan.scenario_name},
         {"plan_file", fs::path(plan.source).filename().string()},
         {"duration", total},
         {"up", c.scenario ? json{c.scenario->up.x(), c.scenario->up.y(), c.scenario->up.z()}
                           : json{0, 0, 1}},
         {"joints", limits_json(c)},
         {"segments", std::move(segments)},
         {"meshes", meshes.take()},
         {"original_triangles", meshes.original_triangles()},
         {"tracks", std::move(tracks)},
         {"scene", std::move(scene)},
         {"frames",
          {{"rate", settings.frame_rate_hz},
           {"count", m.frame_segment.size()},
           {"poses_f32", view_detail::pack_f32(m.poses)},
           {"tool_f32", view_detail::pack_f32(m.tool)},
           {"segment", m.frame_segment}}},
         {"plot",
          {{"rate", plot_rate},
           {"count", m.plot_t.size()},
           {"t_f32", view_detail::pack_f32(m.plot_t)},
           {"q_f32", view_detail::pack_f32(m.q)},
           {"qd_f32", view_detail::pack_f32(m.qd)},
           {"qdd_f32", view_detail::pack_f32(m.qdd)}}}};
  if (const auto probe = probe_point(*model, meshes, c.tip, track_of_link))
    j["probe"] = {{"track", probe->first},
                  {"point", {probe->second.x(), probe->second.y(), probe->second.z()}}};
  if (execution) j["execution"] = view_detail::execution_json(*execution, plan.joint_names);
  if (notes) *notes = note;
  return j.dump();
}

}  // namespace armkit
