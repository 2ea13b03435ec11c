// MoveIt planning scenes (YAML, as written by MoveIt and MotionBenchMaker). Only what armkit uses
// is read; keys of unknown purpose are ignored, while a malformed value of a key that is read is a
// ParseError naming file:line:column and the field.

#include "armkit/model/moveit_scene.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include "load_util.hpp"
#include "moveit_yaml.hpp"
#include "yaml.hpp"

namespace armkit {
namespace fs = std::filesystem;
namespace yaml = detail::yaml;

namespace {

using detail::joint_state;
using detail::kRobotStateKeys;
using detail::mapping;
using detail::root_mapping;
using detail::sequence;

// The fields of the ROS messages these files hold (moveit_msgs, sensor_msgs): any other key is a
// typo, and a typo in "world" would drop every obstacle without a word.
const std::set<std::string> kPlanningSceneKeys = {"name",
                                                  "robot_state",
                                                  "robot_model_name",
                                                  "fixed_frame_transforms",
                                                  "allowed_collision_matrix",
                                                  "link_padding",
                                                  "link_scale",
                                                  "object_colors",
                                                  "world",
                                                  "is_diff"};
const std::set<std::string> kWorldKeys = {"collision_objects", "octomap"};
const std::set<std::string> kCollisionObjectKeys = {
    "header",          "pose",           "id",         "type",   "primitives",
    "primitive_poses", "meshes",         "mesh_poses", "planes", "plane_poses",
    "subframe_names",  "subframe_poses", "operation"};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

/// [x, y, z] or {x, y, z}.
Vec3 position(const std::string& file, const YAML::Node& n, const std::string& field) {
  if (n.IsMap())
    return {yaml::required_number(file, n, "x", field), yaml::required_number(file, n, "y", field),
            yaml::required_number(file, n, "z", field)};
  return yaml::vec3(file, n, field);
}

/// [x, y, z, w] (ROS order) or {x, y, z, w}; normalised.
Quat orientation(const std::string& file, const YAML::Node& n, const std::string& field) {
  double c[4] = {0, 0, 0, 0};
  if (n.IsMap()) {
    const char* keys[4] = {"x", "y", "z", "w"};
    for (int i = 0; i < 4; ++i) c[i] = yaml::required_number(file, n, keys[i], field);
  } else {
    if (!n.IsSequence() || n.size() != 4)
      throw ParseError(yaml::where(file, n), field + ": expected a quaternion [x, y, z, w]");
    for (size_t i = 0; i < 4; ++i)
      c[i] = yaml::number(file, n[i], field + "[" + std::to_string(i) + "]");
  }
  // Scaled by its largest component first: the norm of components near 1e154 overflows, and
  // dividing by an infinite norm would give the zero quaternion, which reads as no rotation.
  double m = 0.0;
  for (double v : c) m = std::max(m, std::abs(v));
  if (m < 1e-9)
    throw ParseError(yaml::where(file, n), field + ": the quaternion [x, y, z, w] is zero");
  Quat q(c[3] / m, c[0] / m, c[1] / m, c[2] / m);
  q.normalize();
  return q;
}

/// A geometry_msgs/Pose: `position` and `orientation`, each optional (zero, identity).
Pose pose(const std::string& file, const YAML::Node& n, const std::string& field) {
  if (!n.IsMap())
    throw ParseError(yaml::where(file, n), field + ": expected a pose {position, orientation}");
  Pose X = Pose::Identity();
  if (const YAML::Node p = n["position"]) X.translation() = position(file, p, field + ".position");
  if (const YAML::Node o = n["orientation"])
    X.linear() = orientation(file, o, field + ".orientation").toRotationMatrix();
  return X;
}

/// A positive number, at most detail::kMaxLength.
double size(const std::string& file, const YAML::Node& n, const std::string& field) {
  const double v = yaml::number(file, n, field);
  if (v <= 0.0)
    throw ParseError(yaml::where(file, n), field + ": must be > 0, found " + n.Scalar());
  if (v > detail::kMaxLength)
    throw ParseError(yaml::where(file, n), field + ": must be at most 1000 m, found " + n.Scalar());
  return v;
}

/// A shape_msgs/SolidPrimitive: box [x, y, z], cylinder [height, radius], sphere [radius].
Geometry primitive(const std::string& file, const YAML::Node& n, const std::string& field) {
  if (!n.IsMap())
    throw ParseError(yaml::where(file, n), field + ": expected a mapping {type, dimensions}");
  const YAML::Node t = n["type"];
  if (!t) throw ParseError(yaml::where(file, n), field + ": missing field 'type'");
  std::string type = lower(yaml::string(file, t, field + ".type"));
  // shape_msgs/SolidPrimitive constants, as a numeric serialisation writes them.
  if (type == "1") type = "box";
  if (type == "2") type = "sphere";
  if (type == "3") type = "cylinder";
  if (type == "4") type = "cone";
  if (type == "cone")
    throw ParseError(yaml::where(file, t), field +
                                               ".type: CONE primitives are not supported "
                                               "(expected BOX, CYLINDER or SPHERE)");
  Geometry g;
  size_t expected = 0;
  std::string layout;
  if (type == "box") {
    g.type = GeometryType::kBox;
    expected = 3;
    layout = "[x, y, z]";
  } else if (type == "cylinder") {
    g.type = GeometryType::kCylinder;
    expected = 2;
    layout = "[height, radius]";
  } else if (type == "sphere") {
    g.type = GeometryType::kSphere;
    expected = 1;
    layout = "[radius]";
  } else {
    throw ParseError(yaml::where(file, t), field + ".type: unknown primitive type '" + t.Scalar() +
                                               "' (expected BOX, CYLINDER or SPHERE)");
  }
  const YAML::Node d = n["dimensions"];
  const std::string df = field + ".dimensions";
  if (!d) throw ParseError(yaml::where(file, n), field + ": missing field 'dimensions'");
  if (!d.IsSequence() || d.size() != expected)
    throw ParseError(yaml::where(file, d),
                     df + ": a " + type + " needs " + std::to_string(expected) + " number(s) " +
                         layout + ", found " +
                         (d.IsSequence() ? std::to_string(d.size()) : std::string("no list")));
  std::vector<double> v;
  for (size_t i = 0; i < expected; ++i)
    v.push_back(size(file, d[i], df + "[" + std::to_string(i) + "]"));
  if (g.type == GeometryType::kBox) g.size = Vec3(v[0], v[1], v[2]);
  if (g.type == GeometryType::kCylinder) g.size = Vec3(v[1], v[0], 0.0);
  if (g.type == GeometryType::kSphere) g.size = Vec3(v[0], 0.0, 0.0);
  return g;
}

/// A mesh named by `resource` (path or package:// URI) with an optional `scale`.
Geometry mesh(const std::string& file, const YAML::Node& n, const std::string& field,
              const fs::path& base_dir) {
  if (!n.IsMap())
    throw ParseError(yaml::where(file, n), field + ": expected a mapping {resource, scale}");
  for (const char* inline_key : {"vertices", "triangles"})
    if (const YAML::Node v = n[inline_key])
      throw ParseError(yaml::where(file, v),
                       field + "." + inline_key +
                           ": inline meshes (vertices/triangles) are not supported; name the mesh "
                           "file with 'resource'");
  const YAML::Node r = n["resource"];
  if (!r) throw ParseError(yaml::where(file, n), field + ": missing field 'resource'");
  Geometry g;
  g.type = GeometryType::kMesh;
  g.mesh_uri = yaml::string(file, r, field + ".resource");
  if (g.mesh_uri.empty())
    throw ParseError(yaml::where(file, r), field + ".resource: expected a file name or URI");
  if (const YAML::Node s = n["scale"]) {
    if (s.IsSequence()) {
      g.mesh_scale = yaml::vec3(file, s, field + ".scale");
      for (int i = 0; i < 3; ++i)
        if (g.mesh_scale[i] <= 0.0 || g.mesh_scale[i] > detail::kMaxLength)
          throw ParseError(yaml::where(file, s[static_cast<size_t>(i)]),
                           field + ".scale[" + std::to_string(i) + "]: must be in (0, 1000]");
    } else {
      g.mesh_scale = Vec3::Constant(size(file, s, field + ".scale"));
    }
  }
  const auto path = detail::resolve_mesh_uri(g.mesh_uri, base_dir, {});
  if (!path)
    throw ParseError(yaml::where(file, r), field + ".resource: mesh '" + g.mesh_uri +
                                               "' not found (relative paths are resolved against " +
                                               (base_dir.empty() ? std::string("the current folder")
                                                                 : "'" + base_dir.string() + "'") +
                                               ")");
  g.mesh_path = fs::absolute(*path).lexically_normal().string();
  g.mesh_source = yaml::where(file, r).str();
  return g;
}

/// `shapes_key` and `poses_key` of a collision object, of equal length, posed in the object frame.
template <typename ReadShape>
void shapes(const std::string& file, const YAML::Node& obj, const char* shapes_key,
            const char* poses_key, const std::string& ctx, std::vector<Geometry>& out,
            ReadShape read) {
  const YAML::Node list = sequence(file, obj, shapes_key, ctx + "." + shapes_key);
  const YAML::Node poses = sequence(file, obj, poses_key, ctx + "." + poses_key);
  if (list.size() != poses.size())
    throw ParseError(yaml::where(file, obj[poses_key] ? obj[poses_key] : obj),
                     ctx + ": " + std::to_string(list.size()) + " " + shapes_key + " but " +
                         std::to_string(poses.size()) + " " + poses_key);
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    Geometry g = read(list[i], ctx + "." + shapes_key + idx);
    g.X_LG = pose(file, poses[i], ctx + "." + poses_key + idx);
    out.push_back(std::move(g));
  }
}

SceneObjectDescription collision_object(const std::string& file, const YAML::Node& n,
                                        const std::string& field, const fs::path& base_dir) {
  yaml::check_keys(file, n, field, kCollisionObjectKeys);
  SceneObjectDescription o;
  o.where = yaml::where(file, n);
  if (!n["id"]) throw ParseError(o.where, field + ": missing field 'id'");
  o.id = yaml::string(file, n["id"], field + ".id");
  const std::string ctx = field + " ('" + o.id + "')";
  if (const YAML::Node op = n["operation"]) {
    const std::string s = lower(yaml::string(file, op, ctx + ".operation"));
    if (s != "add" && s != "0") {
      const bool known =
          s == "remove" || s == "append" || s == "move" || s == "1" || s == "2" || s == "3";
      throw ParseError(yaml::where(file, op),
                       ctx + ".operation: " +
                           (known ? "'" + op.Scalar() + "' is not supported in a scene file"
                                  : "unknown operation '" + op.Scalar() + "'") +
                           " (expected ADD)");
    }
  }
  if (const YAML::Node planes = n["planes"]; planes && planes.IsSequence() && planes.size() > 0)
    throw ParseError(yaml::where(file, planes), ctx + ".planes: planes are not supported");
  if (const YAML::Node p = n["pose"]) o.X_WO = pose(file, p, ctx + ".pose");
  shapes(file, n, "primitives", "primitive_poses", ctx, o.shapes,
         [&](const YAML::Node& s, const std::string& f) { return primitive(file, s, f); });
  shapes(file, n, "meshes", "mesh_poses", ctx, o.shapes,
         [&](const YAML::Node& s, const std::string& f) { return mesh(file, s, f, base_dir); });
  return o;
}

std::vector<std::pair<std::string, std::string>> allowed_pairs(const std::string& file,
                                                               const YAML::Node& acm) {
  const std::string field = "allowed_collision_matrix";
  std::set<std::pair<std::string, std::string>> pairs;
  const YAML::Node names = sequence(file, acm, "entry_names", field + ".entry_names");
  const YAML::Node rows = sequence(file, acm, "entry_values", field + ".entry_values");
  if (rows.size() != names.size())
    throw ParseError(yaml::where(file, acm["entry_values"] ? acm["entry_values"] : acm),
                     field + ".entry_values: " + std::to_string(rows.size()) + " rows for " +
                         std::to_string(names.size()) + " entry_names");
  std::vector<std::string> name;
  for (size_t i = 0; i < names.size(); ++i)
    name.push_back(yaml::string(file, names[i], field + ".entry_names[" + std::to_string(i) + "]"));
  for (size_t i = 0; i < rows.size(); ++i) {
    const std::string rf = field + ".entry_values[" + std::to_string(i) + "]";
    const YAML::Node row = rows[i];
    if (!row.IsSequence() || row.size() != names.size())
      throw ParseError(yaml::where(file, row),
                       rf + ": expected a list of " + std::to_string(names.size()) +
                           " true/false values (one per entry name), found " +
                           (row.IsSequence() ? std::to_string(row.size()) : std::string("none")));
    for (size_t j = 0; j < row.size(); ++j) {
      const bool allowed = yaml::boolean(file, row[j], rf + "[" + std::to_string(j) + "]");
      if (allowed && i != j) pairs.insert(std::minmax(name[i], name[j]));
    }
  }
  return {pairs.begin(), pairs.end()};
}

}  // namespace

PlanningSceneDescription load_moveit_scene_string(const std::string& text,
                                                  const std::string& source_name,
                                                  const fs::path& base_dir) {
  const std::string& file = source_name;
  const YAML::Node root = root_mapping(text, file, "planning scene");
  yaml::check_keys(file, root, "planning scene", kPlanningSceneKeys);
  PlanningSceneDescription scene;
  scene.source_file = file;
  if (const YAML::Node n = root["name"]; n && !n.IsNull())
    scene.name = yaml::string(file, n, "name");
  if (const YAML::Node n = root["robot_model_name"]; n && !n.IsNull())
    scene.robot_model_name = yaml::string(file, n, "robot_model_name");
  if (const YAML::Node rs = mapping(file, root, "robot_state", "robot_state"); rs && rs.IsMap()) {
    yaml::check_keys(file, rs, "robot_state", kRobotStateKeys);
    scene.joint_positions =
        joint_state(file, rs["joint_state"], "robot_state.joint_state", scene.joint_where);
  }
  if (const YAML::Node world = mapping(file, root, "world", "world"); world && world.IsMap()) {
    yaml::check_keys(file, world, "world", kWorldKeys);
    const YAML::Node objs = sequence(file, world, "collision_objects", "world.collision_objects");
    std::set<std::string> ids;
    std::size_t shapes = 0;
    for (size_t i = 0; i < objs.size(); ++i) {
      SceneObjectDescription o = collision_object(
          file, objs[i], "world.collision_objects[" + std::to_string(i) + "]", base_dir);
      if (!ids.insert(o.id).second)
        throw ParseError(o.where, "world.collision_objects[" + std::to_string(i) + "]: id '" +
                                      o.id + "' is used by an earlier object");
      shapes += o.shapes.size();
      if (shapes > detail::kMaxSceneShapes)
        throw ParseError(o.where, "world.collision_objects[" + std::to_string(i) + "]: more than " +
                                      std::to_string(detail::kMaxSceneShapes) +
                                      " shapes in the scene");
      scene.objects.push_back(std::move(o));
    }
  }
  if (const YAML::Node acm =
          mapping(file, root, "allowed_collision_matrix", "allowed_collision_matrix");
      acm && acm.IsMap())
    scene.allowed_pairs = allowed_pairs(file, acm);
  return scene;
}

PlanningSceneDescription load_moveit_scene(const fs::path& file) {
  return load_moveit_scene_string(detail::read_file(file), file.string(), file.parent_path());
}

}  // namespace armkit
