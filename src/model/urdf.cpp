// URDF loading: tinyxml2 pre-scan for file:line diagnostics, urdfdom for the values, then the
// RobotModelBuilder for semantic checks.

#include <console_bridge/console.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <tuple>

#include "armkit/model/load.hpp"
#include "load_util.hpp"
#include "xml_util.hpp"

namespace armkit {
namespace fs = std::filesystem;

namespace {

// ---- pre-scan -------------------------------------------------------------------------------

struct ScannedJoint {
  std::string name, type, parent, child, mimic;
  int line = 0;
};

struct GeometryLines {
  std::vector<int> visual, collision;  // line of each <visual>/<collision>, file order
};

struct Scan {
  std::string robot_name;
  std::vector<std::pair<std::string, int>> links;  // name, line; file order
  std::vector<ScannedJoint> joints;                // file order
  std::map<std::string, GeometryLines> geometry;   // by link name
  std::map<std::string, int> link_line, joint_line;
};

struct NumericAttr {
  const char* element;
  const char* attribute;
  int count;             // numbers expected
  double max_abs = 0.0;  // largest magnitude accepted; 0: any finite number
};

using detail::kMaxLength;

constexpr NumericAttr kNumericAttrs[] = {
    {"origin", "xyz", 3, kMaxLength},
    {"origin", "rpy", 3},
    {"axis", "xyz", 3},
    {"limit", "lower", 1},
    {"limit", "upper", 1},
    {"limit", "effort", 1},
    {"limit", "velocity", 1},
    {"mass", "value", 1},
    {"inertia", "ixx", 1},
    {"inertia", "ixy", 1},
    {"inertia", "ixz", 1},
    {"inertia", "iyy", 1},
    {"inertia", "iyz", 1},
    {"inertia", "izz", 1},
    {"box", "size", 3, kMaxLength},
    {"cylinder", "radius", 1, kMaxLength},
    {"cylinder", "length", 1, kMaxLength},
    {"sphere", "radius", 1, kMaxLength},
    {"mesh", "scale", 3, kMaxLength},
    {"mimic", "multiplier", 1},
    {"mimic", "offset", 1},
    {"dynamics", "damping", 1},
    {"dynamics", "friction", 1},
};

int line_of(const tinyxml2::XMLElement* e) {
  return e ? e->GetLineNum() : 0;
}

void check_numbers(const std::string& file, const tinyxml2::XMLElement* e,
                   const std::string& owner) {
  for (const auto& spec : kNumericAttrs) {
    if (std::string(e->Name()) != spec.element) continue;
    const char* text = e->Attribute(spec.attribute);
    if (text == nullptr) continue;
    std::istringstream in(text);
    std::string token;
    int n = 0;
    while (in >> token) {
      char* end = nullptr;
      const double v = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0')
        throw ParseError({file, line_of(e)}, owner + ": <" + spec.element + " " + spec.attribute +
                                                 "=\"" + text + "\">: '" + token +
                                                 "' is not a number");
      if (!std::isfinite(v))
        throw ParseError({file, line_of(e)},
                         owner + ": <" + spec.element + " " + spec.attribute + "=\"" + text +
                             "\">: expected finite numbers, found '" + token + "'");
      if (spec.max_abs > 0.0 && std::abs(v) > spec.max_abs)
        throw ParseError({file, line_of(e)}, owner + ": <" + spec.element + " " + spec.attribute +
                                                 "=\"" + text + "\">: '" + token + "' is beyond " +
                                                 std::to_string(static_cast<int>(spec.max_abs)) +
                                                 " in magnitude");
      ++n;
    }
    if (n != spec.count)
      throw ParseError({file, line_of(e)}, owner + ": <" + spec.element + " " + spec.attribute +
                                               "=\"" + text + "\">: expected " +
                                               std::to_string(spec.count) + " number(s), found " +
                                               std::to_string(n));
  }
  for (auto* c = e->FirstChildElement(); c; c = c->NextSiblingElement())
    check_numbers(file, c, owner);
}

Scan prescan(const std::string& xml, const std::string& file) {
  tinyxml2::XMLDocument doc;
  xml::parse(doc, xml, file);
  const tinyxml2::XMLElement* robot = doc.RootElement();
  if (robot == nullptr || std::string(robot->Name()) != "robot")
    throw ParseError({file, line_of(robot)}, "expected <robot> as the root element, found <" +
                                                 std::string(robot ? robot->Name() : "nothing") +
                                                 ">");
  Scan s;
  const char* rname = robot->Attribute("name");
  s.robot_name = rname ? rname : "";
  for (auto* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string tag = e->Name();
    if (tag == "link") {
      const char* name = e->Attribute("name");
      if (!name || !*name) throw ParseError({file, line_of(e)}, "<link> without a name attribute");
      const std::string owner = std::string("link '") + name + "'";
      check_numbers(file, e, owner);
      GeometryLines g;
      for (auto* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
        const std::string ct = c->Name();
        if (ct != "visual" && ct != "collision") continue;
        const auto* geom = c->FirstChildElement("geometry");
        if (!geom || !geom->FirstChildElement())
          throw ParseError({file, line_of(c)}, owner + ": <" + ct +
                                                   "> needs a <geometry> with a box, cylinder, "
                                                   "sphere or mesh");
        const std::string shape = geom->FirstChildElement()->Name();
        if (shape != "box" && shape != "cylinder" && shape != "sphere" && shape != "mesh")
          throw ParseError({file, line_of(geom->FirstChildElement())},
                           owner + ": unsupported geometry <" + shape +
                               ">; expected box, cylinder, sphere or mesh");
        const auto* shape_el = geom->FirstChildElement();
        auto need = [&](const char* attr) {
          if (!shape_el->Attribute(attr))
            throw ParseError({file, line_of(shape_el)},
                             owner + ": <" + shape + "> needs the attribute '" + attr + "'");
        };
        if (shape == "box") need("size");
        if (shape == "cylinder") need("radius"), need("length");
        if (shape == "sphere") need("radius");
        if (shape == "mesh") need("filename");
        (ct == "visual" ? g.visual : g.collision).push_back(line_of(shape_el));
      }
      s.links.emplace_back(name, line_of(e));
      s.geometry[name] = std::move(g);
      s.link_line.emplace(name, line_of(e));
    } else if (tag == "joint") {
      ScannedJoint j;
      j.line = line_of(e);
      const char* name = e->Attribute("name");
      if (!name || !*name) throw ParseError({file, j.line}, "<joint> without a name attribute");
      j.name = name;
      const std::string owner = "joint '" + j.name + "'";
      const char* type = e->Attribute("type");
      if (!type) throw ParseError({file, j.line}, owner + ": missing attribute 'type'");
      j.type = type;
      if (j.type == "floating" || j.type == "planar")
        throw ParseError({file, j.line}, owner + ": joint type '" + j.type +
                                             "' is not supported; expected revolute, continuous, "
                                             "prismatic or fixed");
      if (!enum_from_name(detail::kJointTypeNames, j.type))
        throw ParseError({file, j.line}, owner + ": unknown joint type '" + j.type +
                                             "'; expected " +
                                             enum_names_text(detail::kJointTypeNames));
      const auto* parent = e->FirstChildElement("parent");
      const auto* child = e->FirstChildElement("child");
      if (!parent || !parent->Attribute("link"))
        throw ParseError({file, j.line}, owner + ": missing <parent link=\"...\"/>");
      if (!child || !child->Attribute("link"))
        throw ParseError({file, j.line}, owner + ": missing <child link=\"...\"/>");
      j.parent = parent->Attribute("link");
      j.child = child->Attribute("link");
      if (const auto* m = e->FirstChildElement("mimic")) {
        if (!m->Attribute("joint"))
          throw ParseError({file, line_of(m)}, owner + ": <mimic> needs the attribute 'joint'");
        j.mimic = m->Attribute("joint");
      }
      if (const auto* lim = e->FirstChildElement("limit")) {
        // urdfdom requires both; say where they are missing.
        for (const char* attr : {"effort", "velocity"})
          if (!lim->Attribute(attr))
            throw ParseError({file, line_of(lim)},
                             owner + ": <limit> needs the attribute '" + attr + "'");
      }
      if ((j.type == "revolute" || j.type == "prismatic") && !e->FirstChildElement("limit"))
        throw ParseError({file, j.line}, owner + ": a " + j.type +
                                             " joint needs <limit lower upper effort velocity>");
      check_numbers(file, e, owner);
      s.joint_line.emplace(j.name, j.line);
      s.joints.push_back(std::move(j));
    }
  }
  if (s.links.empty()) throw ParseError({file, line_of(robot)}, "<robot> has no <link>");
  return s;
}

JointType joint_type_from(const std::string& t) {
  return enum_from_name(detail::kJointTypeNames, t).value_or(JointType::kFixed);
}

// Structural checks (duplicates, unknown links, cycles, roots, mimic masters) on the scanned names,
// so that they carry line numbers: urdfdom would reject the same files without saying where.
void check_structure(const Scan& s, const std::string& file) {
  RobotModelBuilder b(s.robot_name, file);
  for (const auto& [name, line] : s.links) {
    Link l;
    l.name = name;
    b.add_link(l, {file, line});
  }
  for (const auto& sj : s.joints) {
    Joint j;
    j.name = sj.name;
    j.type = joint_type_from(sj.type);
    b.add_joint(j, sj.parent, sj.child, sj.mimic, {file, sj.line});
  }
  (void)b.build();
}

// ---- urdfdom ---------------------------------------------------------------------------------

class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first_error.empty())
      first_error = text;
  }
  std::string first_error;
};

// The line urdfdom's message points at: its messages name the element as "[NAME]" (a link or a
// joint), the line of the first name="NAME"; or quote a bad value as "(VALUE)", the line of the
// first attribute of that value. 0 when the message names neither.
int urdfdom_error_line(const std::string& xml, const std::string& message) {
  for (const auto& [open_ch, close_ch, prefix] :
       {std::tuple{'[', ']', std::string("name=")}, std::tuple{'(', ')', std::string("=")}}) {
    const auto open = message.find(open_ch);
    const auto close = open == std::string::npos ? open : message.find(close_ch, open + 1);
    if (close == std::string::npos || close == open + 1) continue;
    const std::string value = message.substr(open + 1, close - open - 1);
    for (const char q : {'"', '\''}) {
      const auto at = xml.find(prefix + q + value + q);
      if (at != std::string::npos) return line_at(xml, at);
    }
  }
  return 0;
}

urdf::ModelInterfaceSharedPtr parse_with_urdfdom(const std::string& xml, const std::string& file) {
  static std::mutex mutex;  // console_bridge's handler is process-global
  std::lock_guard<std::mutex> lock(mutex);
  CaptureHandler handler;
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr m;
  try {
    m = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    handler.first_error = e.what();
  }
  console_bridge::restorePreviousOutputHandler();
  if (!m)
    throw ParseError(
        {file, urdfdom_error_line(xml, handler.first_error)},
        "urdfdom rejected the file: " +
            (handler.first_error.empty() ? std::string("no reason given") : handler.first_error));
  return m;
}

Pose to_pose(const urdf::Pose& p) {
  Pose X = Pose::Identity();
  X.translation() = Vec3(p.position.x, p.position.y, p.position.z);
  X.linear() = Quat(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
  return X;
}

Geometry to_geometry(const urdf::GeometrySharedPtr& g, const urdf::Pose& origin) {
  Geometry out;
  out.X_LG = to_pose(origin);
  switch (g->type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(*g);
      out.type = GeometryType::kBox;
      out.size = Vec3(b.dim.x, b.dim.y, b.dim.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(*g);
      out.type = GeometryType::kCylinder;
      out.size = Vec3(c.radius, c.length, 0.0);
      break;
    }
    case urdf::Geometry::SPHERE: {
      out.type = GeometryType::kSphere;
      out.size = Vec3(static_cast<const urdf::Sphere&>(*g).radius, 0.0, 0.0);
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(*g);
      out.type = GeometryType::kMesh;
      out.mesh_uri = m.filename;
      out.mesh_scale = Vec3(m.scale.x, m.scale.y, m.scale.z);
      break;
    }
  }
  return out;
}

void resolve_meshes(std::vector<Geometry>& geoms, const std::vector<int>& lines,
                    const std::string& link, const char* kind, const std::string& file,
                    const fs::path& base_dir, const LoadOptions& options) {
  for (size_t i = 0; i < geoms.size(); ++i) {
    Geometry& g = geoms[i];
    if (g.type != GeometryType::kMesh) continue;
    const int line = i < lines.size() ? lines[i] : 0;
    g.mesh_source = SourceLocation{file, line, 0}.str();
    auto p = detail::resolve_mesh_uri(g.mesh_uri, base_dir, options.package_path);
    if (p) {
      std::ifstream probe(*p, std::ios::binary);
      if (!probe || probe.peek() == std::ifstream::traits_type::eof()) {
        if (options.require_meshes)
          throw ParseError({file, line}, "link '" + link + "': " + kind + " mesh '" + g.mesh_uri +
                                             "' (" + p->string() + ") is unreadable or empty");
        continue;
      }
      g.mesh_path = fs::absolute(*p).lexically_normal().string();
    } else if (options.require_meshes) {
      throw ParseError({file, line}, "link '" + link + "': " + kind + " mesh '" + g.mesh_uri +
                                         "' not found (looked relative to " +
                                         (base_dir.empty() ? std::string(".") : base_dir.string()) +
                                         " and the package path)");
    }
  }
}

}  // namespace

RobotModelPtr load_urdf_string(const std::string& xml, const std::string& source_name,
                               const fs::path& base_dir, const LoadOptions& options) {
  const Scan scan = prescan(xml, source_name);
  check_structure(scan, source_name);
  const urdf::ModelInterfaceSharedPtr um = parse_with_urdfdom(xml, source_name);

  RobotModelBuilder builder(scan.robot_name, source_name);
  for (const auto& [name, line] : scan.links) {
    const urdf::LinkConstSharedPtr ul = um->getLink(name);
    if (!ul) throw ParseError({source_name, line}, "urdfdom lost link '" + name + "'");
    Link l;
    l.name = name;
    if (ul->inertial) {
      const auto& ui = *ul->inertial;
      Inertial in;
      in.mass = ui.mass;
      const Pose X_LI = to_pose(ui.origin);
      in.com = X_LI.translation();
      Mat3 I;
      I << ui.ixx, ui.ixy, ui.ixz, ui.ixy, ui.iyy, ui.iyz, ui.ixz, ui.iyz, ui.izz;
      in.inertia = X_LI.linear() * I * X_LI.linear().transpose();
      l.inertial = in;
    }
    for (const auto& v : ul->visual_array)
      if (v && v->geometry) l.visuals.push_back(to_geometry(v->geometry, v->origin));
    for (const auto& c : ul->collision_array)
      if (c && c->geometry) l.collisions.push_back(to_geometry(c->geometry, c->origin));
    const auto& gl = scan.geometry.at(name);
    resolve_meshes(l.visuals, gl.visual, name, "visual", source_name, base_dir, options);
    resolve_meshes(l.collisions, gl.collision, name, "collision", source_name, base_dir, options);
    builder.add_link(std::move(l), {source_name, line});
  }
  std::vector<Joint> joints;
  joints.reserve(scan.joints.size());
  for (const auto& sj : scan.joints) {
    const urdf::JointConstSharedPtr uj = um->getJoint(sj.name);
    if (!uj) throw ParseError({source_name, sj.line}, "urdfdom lost joint '" + sj.name + "'");
    Joint j;
    j.name = sj.name;
    j.type = joint_type_from(sj.type);
    j.X_PJ = to_pose(uj->parent_to_joint_origin_transform);
    j.axis = Vec3(uj->axis.x, uj->axis.y, uj->axis.z);
    if (uj->limits) {
      j.limits.lower = uj->limits->lower;
      j.limits.upper = uj->limits->upper;
      j.limits.velocity = uj->limits->velocity;
      j.limits.effort = uj->limits->effort;
    }
    if (uj->dynamics) {
      j.damping = uj->dynamics->damping;
      j.friction = uj->dynamics->friction;
    }
    if (uj->mimic) {
      j.mimic.multiplier = uj->mimic->multiplier;
      j.mimic.offset = uj->mimic->offset;
    }
    joints.push_back(std::move(j));
  }
  builder.set_acceleration_note(detail::apply_acceleration_limits(joints, options));
  for (size_t i = 0; i < joints.size(); ++i) {
    const auto& sj = scan.joints[i];
    // A written velocity="0" that no limits file replaced: the model takes 0 as "not given".
    if (joints[i].is_movable() && sj.mimic.empty() && joints[i].limits.velocity == 0.0 &&
        um->getJoint(sj.name)->limits)
      builder.add_warning(source_name + ":" + std::to_string(sj.line) + ": joint '" + sj.name +
                          "': velocity limit 0 taken as not given (timing a path through this "
                          "joint needs one: give it in a joint_limits.yaml)");
    builder.add_joint(std::move(joints[i]), sj.parent, sj.child, sj.mimic, {source_name, sj.line});
  }
  return builder.build();
}

RobotModelPtr load_urdf(const fs::path& file, const LoadOptions& options) {
  const std::string xml = detail::read_file(file);
  const std::string name = file.string();
  LoadOptions opts = options;
  if (!opts.limits_file) opts.limits_file = detail::find_limits_sidecar(file);
  return load_urdf_string(xml, name, file.parent_path(), opts);
}

}  // namespace armkit
