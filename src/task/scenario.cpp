#include "armkit/task/scenario.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <functional>
#include <numbers>
#include <set>
#include <sstream>

#include "armkit/core/paths.hpp"
#include "armkit/planning/planner.hpp"
#include "armkit/trajectory/time_parameterization.hpp"
#include "scenario_yaml.hpp"

namespace armkit {
namespace task_detail {

namespace fs = std::filesystem;
namespace yaml = ::armkit::detail::yaml;
using yaml::check_keys;
using yaml::number;
using yaml::vec3;
using yaml::where;

/// The slowest motion a scenario asks for: below a thousandth of the limits, durations overflow
/// the timing (a scaling of 1e-300 once gave infinite coefficients).
constexpr double kMinScaling = 1e-3;

/// Reads a scenario, either stopping at the first error (errors == nullptr) or collecting them.
class ScenarioReader {
 public:
  /// A task as read, and whether it named its pick grasp (else the scenario's applies).
  struct ReadTask {
    PickPlaceTask task;
    bool pick_given = false;
  };

  ScenarioReader(std::string file, fs::path base, std::vector<std::string>* errors)
      : file_(std::move(file)), base_(std::move(base)), errors_(errors) {}

  /// Runs one field's parser; collects its error instead of stopping when collecting.
  template <typename F>
  bool field(F&& f) {
    try {
      f();
      return true;
    } catch (const ParseError& e) {
      if (!errors_) throw;
      if (errors_->empty()) first_ = e.where();
      errors_->push_back(e.what());
      return false;
    }
  }

  /// Where the first collected error is.
  [[nodiscard]] const SourceLocation& first_error() const { return first_; }

  Scenario read(const std::string& text) {
    Scenario s;
    s.source_file = file_;
    const YAML::Node root = load_scenario_yaml(text, file_);
    if (!root.IsMap()) throw ParseError({file_, 1, 1}, "a scenario is a YAML mapping");
    field([&] {
      check_keys(file_, root, "scenario",
                 {"name", "robot", "tool", "scene", "objects", "tasks", "grasp", "planner",
                  "limits", "seed", "start", "start_state"});
    });
    field([&] { s.name = root["name"] ? yaml::string(file_, root["name"], "name") : "scenario"; });
    if (!root["robot"])
      field([&] { throw ParseError(where(file_, root), "missing field 'robot'"); });
    else
      field([&] { read_robot(root["robot"], s); });
    if (root["tool"]) field([&] { read_tool(root["tool"], s); });
    if (root["scene"]) read_shapes(root["scene"], "scene", false, s.scene);
    if (!root["objects"])
      field([&] { throw ParseError(where(file_, root), "missing field 'objects'"); });
    else
      read_shapes(root["objects"], "objects", true, s.objects);
    if (!root["tasks"])
      field([&] { throw ParseError(where(file_, root), "missing field 'tasks'"); });
    else
      read_tasks(root["tasks"]);
    if (root["grasp"]) field([&] { read_grasp(root["grasp"], s.grasp); });
    if (root["planner"]) field([&] { read_planner(root["planner"], s); });
    if (root["limits"]) field([&] { read_limits(root["limits"], s); });
    if (root["seed"])
      field([&] {
        const double v = number(file_, root["seed"], "seed");
        if (v < 0 || v != std::floor(v) || v > 9.0e15)
          throw ParseError(where(file_, root["seed"]), "seed: expected a whole number >= 0");
        s.seed = static_cast<std::uint64_t>(v);
      });
    if (root["start"])
      field([&] {
        const YAML::Node n = root["start"];
        s.start_where = where(file_, n);
        if (!n.IsSequence() || n.size() == 0)
          throw ParseError(where(file_, n), "start: expected a list of joint values (rad)");
        VecX q(static_cast<Eigen::Index>(n.size()));
        for (size_t i = 0; i < n.size(); ++i)
          q[static_cast<Eigen::Index>(i)] = number(file_, n[i], "start[" + std::to_string(i) + "]");
        s.start = q;
      });
    if (root["start_state"])
      field([&] {
        s.start_state_where = where(file_, root["start_state"]);
        s.start_state = yaml::string(file_, root["start_state"], "start_state");
        if (s.srdf_file.empty() && !s.robot.empty())
          throw ParseError(s.start_state_where,
                           "start_state: a named state needs the robot's SRDF (robot.srdf)");
      });
    for (auto& t : tasks_) {
      if (!t.pick_given) t.task.pick_grasp = s.grasp.strategy;
      s.tasks.push_back(t.task);
    }
    to_base_frame(s);
    // Cross-references that need no robot.
    std::set<std::string> ids;
    for (const auto* list : {&s.scene, &s.objects})
      for (const auto& o : *list)
        if (!ids.insert(o.id).second)
          field([&] { throw ParseError(o.where, "id '" + o.id + "' is used twice"); });
    // A task naming an object whose entry was refused has that entry's error already.
    std::set<std::string> objects;
    for (const auto& o : s.objects) objects.insert(o.id);
    if (objects_readable_)
      for (const auto& t : s.tasks)
        if (!objects.count(t.object) && !refused_objects_.count(t.object))
          field([&] {
            throw ParseError(t.where, "task picks '" + t.object + "', which is not in 'objects'");
          });
    s.warnings = std::move(warnings_);
    return s;
  }

 private:
  Pose read_pose(const YAML::Node& map, const std::string& ctx) {
    Vec3 xyz = Vec3::Zero(), rpy = Vec3::Zero();
    if (map["xyz"]) xyz = vec3(file_, map["xyz"], ctx + ".xyz");
    if (map["rpy"]) rpy = read_rpy(map["rpy"], ctx + ".rpy");
    return pose_from_xyz_rpy(xyz, rpy);
  }

  /// Roll, pitch, yaw (rad); values beyond a full turn look like degrees and get a warning.
  Vec3 read_rpy(const YAML::Node& n, const std::string& field) {
    const Vec3 rpy = vec3(file_, n, field);
    if ((rpy.cwiseAbs().array() > 2.0 * std::numbers::pi).any()) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "%s: [%g, %g, %g] looks like degrees; rpy is in radians (%g° = %.4f rad)",
                    field.c_str(), rpy.x(), rpy.y(), rpy.z(), rpy.cwiseAbs().maxCoeff(),
                    rpy.cwiseAbs().maxCoeff() * std::numbers::pi / 180.0);
      warn(where(file_, n), buf);
    }
    return rpy;
  }

  void warn(const SourceLocation& w, const std::string& msg) {
    warnings_.push_back(w.str() + ": warning: " + msg);
  }

  /// A path of the file: relative to the scenario, or under `${ARMKIT_SHARED_DIR}/`.
  fs::path path_of(const std::string& written) const {
    for (const char* prefix : {"${ARMKIT_SHARED_DIR}/", "$ARMKIT_SHARED_DIR/"}) {
      const std::string p(prefix);
      if (written.rfind(p, 0) == 0) return shared_dir() / written.substr(p.size());
    }
    return base_ / written;
  }

  void read_robot(const YAML::Node& n, Scenario& s) {
    s.robot_where = where(file_, n);
    if (n.IsScalar()) {
      s.robot = n.Scalar();
    } else {
      check_keys(file_, n, "robot", {"file", "srdf", "tip", "base", "limits"});
      if (n["base"]) {
        check_keys(file_, n["base"], "robot.base", {"xyz", "rpy"});
        s.X_world_base = read_pose(n["base"], "robot.base");
      }
      if (!n["file"]) throw ParseError(where(file_, n), "robot: missing field 'file'");
      s.robot = yaml::string(file_, n["file"], "robot.file");
      s.robot_where = where(file_, n["file"]);
      if (n["tip"]) s.tip = yaml::string(file_, n["tip"], "robot.tip");
      if (n["srdf"]) {
        const fs::path p = path_of(yaml::string(file_, n["srdf"], "robot.srdf"));
        if (!fs::exists(p))
          throw ParseError(where(file_, n["srdf"]), "robot.srdf: no file " + p.string());
        s.srdf_file = p;
      }
      if (n["limits"]) {
        s.limits_where = where(file_, n["limits"]);
        const fs::path p = path_of(yaml::string(file_, n["limits"], "robot.limits"));
        if (!fs::is_regular_file(p))
          throw ParseError(s.limits_where, "robot.limits: no file " + p.string());
        s.limits_file = p;
      }
    }
    const fs::path rel = path_of(s.robot);
    if (fs::exists(rel) && fs::is_regular_file(rel)) {
      s.robot_file = fs::weakly_canonical(rel);
    } else if (auto shipped = resolve_robot_argument(s.robot)) {
      s.robot_file = *shipped;
    } else if (rel.string().rfind(base_.string(), 0) != 0) {
      throw ParseError(s.robot_where, "robot: no file " + rel.string() + " (ARMKIT_SHARED_DIR is " +
                                          shared_dir().string() + ")");
    } else {
      throw ParseError(s.robot_where, "robot: '" + s.robot +
                                          "' is neither a file (relative to the scenario) nor a "
                                          "shipped robot (mega6)");
    }
  }

  // Every world pose of the scenario into the robot's base frame.
  static void to_base_frame(Scenario& s) {
    const Pose X_BW = s.X_world_base.inverse();
    const Mat3 R_BW = X_BW.linear();
    s.up = R_BW * Vec3::UnitZ();
    for (auto* list : {&s.scene, &s.objects})
      for (auto& o : *list) o.geometry.X_LG = X_BW * o.geometry.X_LG;
    for (auto& t : s.tasks) {
      t.place.xyz = X_BW * t.place.xyz;
      t.place.region_axes = R_BW;
      if (t.place.rpy) {
        const Mat3 R =
            R_BW * rotation_from_rpy(t.place.rpy->x(), t.place.rpy->y(), t.place.rpy->z());
        t.place.rpy = rpy_from_rotation(R);
      }
    }
  }

  void read_tool(const YAML::Node& n, Scenario& s) {
    check_keys(file_, n, "tool", {"tcp", "gripper"});
    if (n["tcp"]) {
      check_keys(file_, n["tcp"], "tool.tcp", {"xyz", "rpy"});
      s.X_tip_tcp = read_pose(n["tcp"], "tool.tcp");
    }
    if (n["gripper"]) {
      const YAML::Node g = n["gripper"];
      check_keys(file_, g, "tool.gripper",
                 {"open_width", "closed_width", "finger", "palm", "body", "touch_links"});
      if (g["body"]) s.gripper.body = read_body(g["body"]);
      if (g["touch_links"]) {
        if (!g["touch_links"].IsSequence())
          throw ParseError(where(file_, g["touch_links"]),
                           "tool.gripper.touch_links: expected a list of link names");
        for (const auto& l : g["touch_links"]) {
          s.gripper.touch_links.push_back(yaml::string(file_, l, "tool.gripper.touch_links[]"));
          s.gripper.touch_links_where.push_back(where(file_, l));
        }
      }
      auto& gs = s.gripper;
      gs.open_width = yaml::number_or(file_, g, "open_width", "tool.gripper", gs.open_width);
      gs.closed_width = yaml::number_or(file_, g, "closed_width", "tool.gripper", gs.closed_width);
      if (g["finger"]) gs.finger = vec3(file_, g["finger"], "tool.gripper.finger");
      if (g["palm"]) gs.palm = vec3(file_, g["palm"], "tool.gripper.palm");
      if (!(gs.open_width > 0))
        throw ParseError(where(file_, g), "tool.gripper.open_width: must be > 0 m");
      if (gs.closed_width < 0 || gs.closed_width >= gs.open_width)
        throw ParseError(where(file_, g),
                         "tool.gripper.closed_width: must be >= 0 and below open_width");
      if ((gs.finger.array() <= 0).any())
        throw ParseError(where(file_, g["finger"] ? g["finger"] : g),
                         "tool.gripper.finger: every size must be > 0 m");
      if ((gs.palm.array() < 0).any())
        throw ParseError(where(file_, g["palm"]), "tool.gripper.palm: sizes must be >= 0 m");
    }
  }

  // The gripper's body: {box: [x, y, z] | mesh: FILE, [scale], xyz, rpy} on the tip link.
  Geometry read_body(const YAML::Node& n) {
    const std::string c = "tool.gripper.body";
    check_keys(file_, n, c, {"box", "mesh", "scale", "xyz", "rpy"});
    Geometry g;
    if (n["box"] && !n["mesh"]) {
      g.type = GeometryType::kBox;
      g.size = vec3(file_, n["box"], c + ".box");
      if ((g.size.array() <= 0).any())
        throw ParseError(where(file_, n["box"]), c + ".box: every size must be > 0 m");
    } else if (n["mesh"] && !n["box"]) {
      g.type = GeometryType::kMesh;
      g.mesh_uri = yaml::string(file_, n["mesh"], c + ".mesh");
      const fs::path p = path_of(g.mesh_uri);
      if (!fs::exists(p))
        throw ParseError(where(file_, n["mesh"]), c + ".mesh: no file " + p.string());
      g.mesh_path = fs::weakly_canonical(p).string();
      if (n["scale"]) g.mesh_scale = vec3(file_, n["scale"], c + ".scale");
      if ((g.mesh_scale.array() <= 0).any())
        throw ParseError(where(file_, n["scale"]), c + ".scale: every factor must be > 0");
    } else {
      throw ParseError(where(file_, n), c + ": expected exactly one of box, mesh");
    }
    g.X_LG = read_pose(n, c);
    return g;
  }

  // One shape: {id, box|cylinder|sphere|mesh, [scale], xyz, rpy, [mass]}.
  ScenarioShape read_shape(const YAML::Node& n, const std::string& ctx, bool is_object) {
    std::set<std::string> keys{"id", "box", "cylinder", "sphere", "mesh", "scale", "xyz", "rpy"};
    if (is_object) keys.insert("mass");
    check_keys(file_, n, ctx, keys);
    ScenarioShape s;
    s.where = where(file_, n);
    if (!n["id"]) throw ParseError(where(file_, n), ctx + ": missing field 'id'");
    s.id = yaml::string(file_, n["id"], ctx + ".id");
    if (s.id.empty()) throw ParseError(where(file_, n["id"]), ctx + ".id: must not be empty");
    const std::string c = ctx + " '" + s.id + "'";
    int kinds = 0;
    Geometry& g = s.geometry;
    if (n["box"]) {
      ++kinds;
      g.type = GeometryType::kBox;
      g.size = vec3(file_, n["box"], c + ".box");
      if ((g.size.array() <= 0).any())
        throw ParseError(where(file_, n["box"]), c + ".box: every size must be > 0 m");
    }
    if (n["cylinder"]) {
      ++kinds;
      const YAML::Node y = n["cylinder"];
      if (!y.IsSequence() || y.size() != 2)
        throw ParseError(where(file_, y), c + ".cylinder: expected [radius, length] (m)");
      g.type = GeometryType::kCylinder;
      g.size = Vec3(number(file_, y[0], c + ".cylinder[0]"),
                    number(file_, y[1], c + ".cylinder[1]"), 0.0);
      if (g.size.x() <= 0 || g.size.y() <= 0)
        throw ParseError(where(file_, y), c + ".cylinder: radius and length must be > 0 m");
    }
    if (n["sphere"]) {
      ++kinds;
      g.type = GeometryType::kSphere;
      g.size = Vec3(number(file_, n["sphere"], c + ".sphere"), 0.0, 0.0);
      if (g.size.x() <= 0)
        throw ParseError(where(file_, n["sphere"]), c + ".sphere: the radius must be > 0 m");
    }
    if (n["mesh"]) {
      ++kinds;
      g.type = GeometryType::kMesh;
      g.mesh_uri = yaml::string(file_, n["mesh"], c + ".mesh");
      const fs::path p = path_of(g.mesh_uri);
      if (!fs::exists(p))
        throw ParseError(where(file_, n["mesh"]), c + ".mesh: no file " + p.string());
      g.mesh_path = fs::weakly_canonical(p).string();
      g.mesh_source = where(file_, n["mesh"]).str();
      if (n["scale"]) g.mesh_scale = vec3(file_, n["scale"], c + ".scale");
      if ((g.mesh_scale.array() <= 0).any())
        throw ParseError(where(file_, n["scale"]), c + ".scale: every factor must be > 0");
    } else if (n["scale"]) {
      throw ParseError(where(file_, n["scale"]), c + ".scale: only meshes have a scale");
    }
    if (kinds != 1)
      throw ParseError(where(file_, n),
                       c + ": expected exactly one of box, cylinder, sphere, mesh");
    g.X_LG = read_pose(n, c);
    if (is_object) {
      if (!n["mass"]) throw ParseError(where(file_, n), c + ": missing field 'mass' (kg)");
      s.mass = number(file_, n["mass"], c + ".mass");
      if (s.mass < 0) throw ParseError(where(file_, n["mass"]), c + ".mass: must be >= 0 kg");
      if (s.mass == 0)
        warn(where(file_, n["mass"]),
             c + ".mass: 0 kg; the arm carries it as no payload (give its mass in kg)");
      if (g.type == GeometryType::kMesh)
        throw ParseError(where(file_, n["mesh"]), c + ": objects to pick are boxes, cylinders or "
                                                      "spheres (the grasp needs their width)");
    }
    return s;
  }

  void read_shapes(const YAML::Node& list, const std::string& ctx, bool objects,
                   std::vector<ScenarioShape>& out) {
    if (!list.IsSequence()) {
      if (objects) objects_readable_ = false;
      field([&] { throw ParseError(where(file_, list), ctx + ": expected a list"); });
      return;
    }
    if (list.size() > 2000)  // the collision check's set-up grows with the square of the count
      throw ParseError(where(file_, list), ctx + ": more than 2000 shapes");
    for (size_t i = 0; i < list.size(); ++i)
      if (!field([&] {
            out.push_back(read_shape(list[i], ctx + "[" + std::to_string(i) + "]", objects));
          }) &&
          objects && list[i].IsMap() && list[i]["id"] && list[i]["id"].IsScalar())
        refused_objects_.insert(list[i]["id"].Scalar());
  }

  void read_tasks(const YAML::Node& list) {
    if (!list.IsSequence() || list.size() == 0) {
      field([&] { throw ParseError(where(file_, list), "tasks: expected a non-empty list"); });
      return;
    }
    for (size_t i = 0; i < list.size(); ++i)
      field([&] {
        const std::string ctx = "tasks[" + std::to_string(i) + "]";
        const YAML::Node t = list[i];
        check_keys(file_, t, ctx, {"pick", "place", "grasp"});
        ReadTask read;
        PickPlaceTask& task = read.task;
        task.where = where(file_, t);
        if (!t["pick"]) throw ParseError(where(file_, t), ctx + ": missing field 'pick'");
        task.object = yaml::string(file_, t["pick"], ctx + ".pick");
        if (!t["place"]) throw ParseError(where(file_, t), ctx + ": missing field 'place'");
        const YAML::Node p = t["place"];
        task.place.where = where(file_, p);
        check_keys(file_, p, ctx + ".place", {"xyz", "rpy", "region"});
        if (p["region"]) {
          const YAML::Node r = p["region"];
          check_keys(file_, r, ctx + ".place.region", {"xyz", "size"});
          if (!r["xyz"] || !r["size"])
            throw ParseError(where(file_, r), ctx + ".place.region: needs 'xyz' and 'size'");
          task.place.is_region = true;
          task.place.xyz = vec3(file_, r["xyz"], ctx + ".place.region.xyz");
          task.place.region_size = vec3(file_, r["size"], ctx + ".place.region.size");
          if ((task.place.region_size.array() < 0).any())
            throw ParseError(where(file_, r["size"]), ctx + ".place.region.size: must be >= 0 m");
          if (p["xyz"])
            throw ParseError(where(file_, p["xyz"]),
                             ctx + ".place: give 'xyz' or 'region', not both");
        } else {
          if (!p["xyz"]) throw ParseError(where(file_, p), ctx + ".place: missing field 'xyz'");
          task.place.xyz = vec3(file_, p["xyz"], ctx + ".place.xyz");
        }
        if (p["rpy"]) task.place.rpy = read_rpy(p["rpy"], ctx + ".place.rpy");
        if (t["grasp"]) read_task_grasp(t["grasp"], ctx, read);
        if (task.place_grasp && task.place.rpy)
          throw ParseError(where(file_, p["rpy"]),
                           ctx +
                               ".place.rpy: the place grasp sets the orientation; give one of "
                               "them, not both");
        tasks_.push_back(read);
      });
  }

  GraspStrategy strategy(const YAML::Node& n, const std::string& field) {
    const std::string v = yaml::string(file_, n, field);
    if (v == "top_down") return GraspStrategy::kTopDown;
    if (v == "side") return GraspStrategy::kSide;
    throw ParseError(where(file_, n), field + ": expected top_down or side, found '" + v + "'");
  }

  /// A task's `grasp`: one strategy for the pick, or {pick: ..., place: ...}.
  void read_task_grasp(const YAML::Node& n, const std::string& ctx, ReadTask& read) {
    if (n.IsScalar()) {
      read.task.pick_grasp = strategy(n, ctx + ".grasp");
      read.pick_given = true;
      return;
    }
    check_keys(file_, n, ctx + ".grasp", {"pick", "place"});
    if (n["pick"]) {
      read.task.pick_grasp = strategy(n["pick"], ctx + ".grasp.pick");
      read.pick_given = true;
    }
    if (n["place"]) read.task.place_grasp = strategy(n["place"], ctx + ".grasp.place");
  }

  void read_grasp(const YAML::Node& n, GraspSettings& g) {
    check_keys(file_, n, "grasp", {"strategy", "approach", "lift", "retreat"});
    if (n["strategy"]) g.strategy = strategy(n["strategy"], "grasp.strategy");
    for (auto [key, ref] : {std::pair<const char*, double*>{"approach", &g.approach},
                            {"lift", &g.lift},
                            {"retreat", &g.retreat}}) {
      *ref = yaml::number_or(file_, n, key, "grasp", *ref);
      if (*ref < 0)
        throw ParseError(where(file_, n[key]), std::string("grasp.") + key + ": must be >= 0 m");
    }
  }

  void read_planner(const YAML::Node& n, Scenario& s) {
    check_keys(file_, n, "planner", {"name", "time_limit", "resolution"});
    if (n["name"]) {
      s.planner = yaml::string(file_, n["name"], "planner.name");
      try {
        check_planner_name(s.planner);
      } catch (const InvalidArgument& e) {
        throw ParseError(where(file_, n["name"]), std::string("planner.name: ") + e.what());
      }
    }
    s.time_limit_s = yaml::number_or(file_, n, "time_limit", "planner", s.time_limit_s);
    s.resolution_rad = yaml::number_or(file_, n, "resolution", "planner", s.resolution_rad);
    if (!(s.time_limit_s > 0 && s.time_limit_s <= 3600))
      throw ParseError(where(file_, n["time_limit"]), "planner.time_limit: must be in (0, 3600] s");
    if (!(s.resolution_rad >= kMinResolution) || s.resolution_rad > 0.01)
      throw ParseError(where(file_, n["resolution"]),
                       "planner.resolution: must be in [0.0001, 0.01] rad");
  }

  void read_limits(const YAML::Node& n, Scenario& s) {
    check_keys(file_, n, "limits", {"velocity_scaling", "acceleration_scaling", "timing"});
    if (n["timing"]) {
      s.timing = yaml::string(file_, n["timing"], "limits.timing");
      const auto names = time_parameterizer_names();
      if (std::find(names.begin(), names.end(), s.timing) == names.end())
        throw ParseError(where(file_, n["timing"]),
                         "limits.timing: expected a timing method (armkit, armkit_jerk, ...), "
                         "found '" +
                             s.timing + "'");
    }
    s.velocity_scaling = yaml::number_or(file_, n, "velocity_scaling", "limits", 1.0);
    s.acceleration_scaling = yaml::number_or(file_, n, "acceleration_scaling", "limits", 1.0);
    for (auto [key, v] : {std::pair<const char*, double>{"velocity_scaling", s.velocity_scaling},
                          {"acceleration_scaling", s.acceleration_scaling}})
      if (!(v >= kMinScaling && v <= 1))
        throw ParseError(where(file_, n[key]),
                         std::string("limits.") + key + ": must be in [0.001, 1]");
  }

  std::string file_;
  fs::path base_;
  std::vector<std::string>* errors_;
  SourceLocation first_;
  std::vector<std::string> warnings_;
  std::vector<ReadTask> tasks_;
  std::set<std::string> refused_objects_;  // ids of object entries whose reading failed
  bool objects_readable_ = true;
};

Scenario read_scenario(const fs::path& file, std::vector<std::string>* errors) {
  std::ifstream in(file);
  if (!in) throw FileError(file.string() + ": cannot read the scenario");
  std::stringstream ss;
  ss << in.rdbuf();
  std::vector<std::string> own;
  ScenarioReader reader(file.string(), file.parent_path(), errors ? errors : &own);
  Scenario s = reader.read(ss.str());
  if (!errors && !own.empty()) throw ScenarioError(reader.first_error(), own);
  return s;
}

}  // namespace task_detail

namespace {
std::string after_location(const SourceLocation& where, const std::string& message) {
  const std::string prefix = where.str() + ": ";
  return message.rfind(prefix, 0) == 0 ? message.substr(prefix.size()) : message;
}
std::string joined_detail(const SourceLocation& first, const std::vector<std::string>& messages) {
  std::string d =
      messages.empty() ? std::string("invalid scenario") : after_location(first, messages.front());
  for (size_t i = 1; i < messages.size(); ++i) d += "\n" + messages[i];
  return d;
}
}  // namespace

ScenarioError::ScenarioError(SourceLocation first, std::vector<std::string> messages)
    : ParseError(first, joined_detail(first, messages)), messages_(std::move(messages)) {}

Scenario load_scenario(const std::filesystem::path& file) {
  return task_detail::read_scenario(file, nullptr);
}

}  // namespace armkit
