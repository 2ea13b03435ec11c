// Robots described by a Denavit–Hartenberg table (YAML). Standard DH (the seed paper's T_i) is
// T_i = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i), θ_i = q_i + θ_offset_i. In URDF terms joint i
// rotates about z of its joint frame, whose origin in link i-1 is the previous row's fixed part
// Tz(d)·Tx(a)·Rx(α) times Rz(θ_offset_i); a fixed joint to `flange` carries the last row's fixed
// part. Modified DH (Craig) is T_i = Rx(α_{i-1}) · Tx(a_{i-1}) · Rz(θ_i) · Tz(d_i), each row giving
// its own (α, a) of the preceding axis.

#include <cmath>
#include <numbers>
#include <system_error>

#include "armkit/core/paths.hpp"
#include "armkit/model/load.hpp"
#include "load_util.hpp"
#include "yaml.hpp"

namespace armkit {
namespace fs = std::filesystem;
namespace yaml = detail::yaml;

namespace {

Pose rot_z(double t) {
  Pose X = Pose::Identity();
  X.linear() = Eigen::AngleAxisd(t, Vec3::UnitZ()).toRotationMatrix();
  return X;
}
Pose rot_x(double t) {
  Pose X = Pose::Identity();
  X.linear() = Eigen::AngleAxisd(t, Vec3::UnitX()).toRotationMatrix();
  return X;
}
Pose trans(double x, double y, double z) {
  Pose X = Pose::Identity();
  X.translation() = Vec3(x, y, z);
  return X;
}

Pose read_pose(const std::string& file, const YAML::Node& n, const std::string& ctx, double angle) {
  yaml::check_keys(file, n, ctx, {"xyz", "rpy", "name"});
  const Vec3 xyz = n["xyz"] ? yaml::vec3(file, n["xyz"], ctx + ".xyz") : Vec3::Zero();
  const Vec3 rpy = n["rpy"] ? Vec3(yaml::vec3(file, n["rpy"], ctx + ".rpy") * angle) : Vec3::Zero();
  return pose_from_xyz_rpy(xyz, rpy);
}

}  // namespace

RobotModelPtr load_dh_yaml_string(const std::string& text, const std::string& file,
                                  const fs::path& base_dir, const LoadOptions& options) {
  const YAML::Node root = yaml::load_text(text, file);
  if (!root || !root.IsMap()) throw ParseError({file, 1}, "expected a DH table (a YAML mapping)");
  yaml::check_keys(file, root, "DH table",
                   {"name", "convention", "angle_unit", "base_link", "base_pose", "joints", "tool",
                    "flange_link"});
  if (!root["name"]) throw ParseError(yaml::where(file, root), "DH table: missing field 'name'");
  const std::string name = yaml::string(file, root["name"], "name");
  std::string convention = "standard";
  if (root["convention"]) convention = yaml::string(file, root["convention"], "convention");
  if (convention != "standard" && convention != "modified")
    throw ParseError(yaml::where(file, root["convention"]),
                     "convention: expected 'standard' or 'modified', found '" + convention + "'");
  double angle = 1.0;
  if (root["angle_unit"]) {
    const std::string u = yaml::string(file, root["angle_unit"], "angle_unit");
    if (u == "deg")
      angle = std::numbers::pi / 180.0;
    else if (u != "rad")
      throw ParseError(yaml::where(file, root["angle_unit"]),
                       "angle_unit: expected 'rad' or 'deg', found '" + u + "'");
  }
  const YAML::Node rows = root["joints"];
  if (!rows || !rows.IsSequence() || rows.size() == 0)
    throw ParseError(yaml::where(file, rows ? rows : root), "joints: expected a non-empty list");
  const std::string base_link =
      root["base_link"] ? yaml::string(file, root["base_link"], "base_link") : "base_link";
  const std::string flange =
      root["flange_link"] ? yaml::string(file, root["flange_link"], "flange_link") : "flange";
  const Pose X_base =
      root["base_pose"] ? read_pose(file, root["base_pose"], "base_pose", angle) : Pose::Identity();
  const bool standard = convention == "standard";

  RobotModelBuilder builder(name, file);
  {
    Link l;
    l.name = base_link;
    builder.add_link(l, yaml::where(file, root));
  }
  std::vector<Joint> joints;
  std::vector<std::pair<std::string, std::string>> ends;  // parent, child
  std::vector<SourceLocation> wheres;
  std::string parent = base_link;
  Pose fixed_prev = X_base;  // what precedes the next joint's motion
  for (size_t i = 0; i < rows.size(); ++i) {
    const YAML::Node r = rows[i];
    const std::string ctx = "joints[" + std::to_string(i) + "]";
    yaml::check_keys(file, r, ctx,
                     {"name", "link", "type", "a", "alpha", "d", "theta_offset", "lower", "upper",
                      "velocity", "effort", "acceleration", "damping", "friction"});
    Joint j;
    j.name =
        r["name"] ? yaml::string(file, r["name"], ctx + ".name") : "joint_" + std::to_string(i + 1);
    const std::string child =
        r["link"] ? yaml::string(file, r["link"], ctx + ".link") : "link_" + std::to_string(i + 1);
    const std::string type = r["type"] ? yaml::string(file, r["type"], ctx + ".type") : "revolute";
    const auto joint_type = enum_from_name(detail::kJointTypeNames, type);
    if (!joint_type || *joint_type == JointType::kFixed)
      throw ParseError(yaml::where(file, r["type"]), ctx +
                                                         ".type: expected revolute, continuous or "
                                                         "prismatic, found '" +
                                                         type + "'");
    j.type = *joint_type;
    const double a = yaml::required_number(file, r, "a", ctx);
    const double alpha = yaml::required_number(file, r, "alpha", ctx) * angle;
    const double d = yaml::required_number(file, r, "d", ctx);
    const double offset = yaml::number_or(file, r, "theta_offset", ctx, 0.0) * angle;
    const double lin_or_ang = j.type == JointType::kPrismatic ? 1.0 : angle;
    if (j.type != JointType::kContinuous) {
      j.limits.lower = yaml::required_number(file, r, "lower", ctx) * lin_or_ang;
      j.limits.upper = yaml::required_number(file, r, "upper", ctx) * lin_or_ang;
    }
    j.limits.velocity = yaml::required_number(file, r, "velocity", ctx) * lin_or_ang;
    j.limits.effort = yaml::number_or(file, r, "effort", ctx, 0.0);
    if (const YAML::Node acc = r["acceleration"]) {
      // Given: it must be a limit (> 0); only an absent one takes the default.
      j.limits.acceleration = yaml::number(file, acc, ctx + ".acceleration") * lin_or_ang;
      if (!(j.limits.acceleration > 0.0))
        throw ParseError(yaml::where(file, acc),
                         ctx + ".acceleration: must be > 0, found " + acc.Scalar());
      j.limits.acceleration_source = AccelerationSource::kDhTable;
    }
    j.damping = yaml::number_or(file, r, "damping", ctx, 0.0);
    j.friction = yaml::number_or(file, r, "friction", ctx, 0.0);
    if (j.limits.velocity <= 0.0)
      throw ParseError(yaml::where(file, r["velocity"]), ctx + ".velocity: must be > 0");
    j.axis = Vec3::UnitZ();
    if (standard) {
      j.X_PJ = fixed_prev * rot_z(offset);
      fixed_prev = trans(0, 0, d) * trans(a, 0, 0) * rot_x(alpha);
    } else {
      j.X_PJ = fixed_prev * rot_x(alpha) * trans(a, 0, 0) * trans(0, 0, d) * rot_z(offset);
      fixed_prev = Pose::Identity();
    }
    Link l;
    l.name = child;
    builder.add_link(l, yaml::where(file, r));
    joints.push_back(j);
    ends.emplace_back(parent, child);
    wheres.push_back(yaml::where(file, r));
    parent = child;
  }
  {
    Link l;
    l.name = flange;
    builder.add_link(l, yaml::where(file, rows));
    Joint j;
    j.name = flange + "_joint";
    j.type = JointType::kFixed;
    j.X_PJ = fixed_prev;
    joints.push_back(j);
    ends.emplace_back(parent, flange);
    wheres.push_back(yaml::where(file, rows));
  }
  if (const YAML::Node tool = root["tool"]) {
    const std::string tname =
        tool["name"] ? yaml::string(file, tool["name"], "tool.name") : "tool0";
    Link l;
    l.name = tname;
    builder.add_link(l, yaml::where(file, tool));
    Joint j;
    j.name = tname + "_joint";
    j.type = JointType::kFixed;
    j.X_PJ = read_pose(file, tool, "tool", angle);
    joints.push_back(j);
    ends.emplace_back(flange, tname);
    wheres.push_back(yaml::where(file, tool));
  }
  LoadOptions opts = options;
  if (!opts.limits_file && !base_dir.empty())
    opts.limits_file = detail::find_limits_sidecar(base_dir / fs::path(file).filename());
  builder.set_acceleration_note(detail::apply_acceleration_limits(joints, opts));
  for (size_t i = 0; i < joints.size(); ++i)
    builder.add_joint(std::move(joints[i]), ends[i].first, ends[i].second, {}, wheres[i]);
  return builder.build();
}

RobotModelPtr load_dh_yaml(const fs::path& file, const LoadOptions& options) {
  return load_dh_yaml_string(detail::read_file(file), file.string(), file.parent_path(), options);
}

RobotModelPtr load_robot(const fs::path& file, const LoadOptions& options) {
  if (!file.has_parent_path() && !file.has_extension()) {
    std::error_code ec;
    if (!fs::exists(file, ec))
      if (const auto shipped = resolve_robot_argument(file.string()))
        return load_robot(*shipped, options);
  }
  const std::string f = file.filename().string();
  auto ends_with = [&](const std::string& e) {
    return f.size() >= e.size() && f.compare(f.size() - e.size(), e.size(), e) == 0;
  };
  if (ends_with(".urdf") || ends_with(".xml") || ends_with(".URDF"))
    return load_urdf(file, options);
  if (ends_with(".yaml") || ends_with(".yml")) return load_dh_yaml(file, options);
  throw InvalidArgument(
      file.string() + ": unknown robot file type; expected .urdf/.xml (URDF) or .yaml (DH table)");
}

}  // namespace armkit
