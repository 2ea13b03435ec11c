#include "load_util.hpp"

#include <fstream>
#include <sstream>

#include "armkit/core/error.hpp"
#include "yaml.hpp"

namespace armkit::detail {
namespace fs = std::filesystem;

namespace {
bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}
}  // namespace

std::optional<fs::path> resolve_mesh_uri(const std::string& uri, const fs::path& base_dir,
                                         const std::vector<fs::path>& package_path) {
  constexpr std::string_view kPackage = "package://";
  constexpr std::string_view kFile = "file://";
  if (uri.rfind(kFile, 0) == 0) {
    fs::path p(uri.substr(kFile.size()));
    if (p.is_relative()) p = base_dir / p;
    return is_file(p) ? std::optional<fs::path>(p) : std::nullopt;
  }
  if (uri.rfind(kPackage, 0) == 0) {
    const std::string rest = uri.substr(kPackage.size());
    const auto slash = rest.find('/');
    const std::string pkg = rest.substr(0, slash);
    const std::string sub = slash == std::string::npos ? std::string() : rest.substr(slash + 1);
    for (const auto& dir : package_path) {
      if (is_file(dir / pkg / sub)) return dir / pkg / sub;
      if (is_file(dir / sub)) return dir / sub;
    }
    // The package is often the folder that holds the URDF, or one of its ancestors.
    fs::path anc = base_dir.empty() ? fs::current_path() : fs::absolute(base_dir);
    while (true) {
      if (anc.filename() == pkg && is_file(anc / sub)) return anc / sub;
      if (is_file(anc / pkg / sub)) return anc / pkg / sub;
      if (!anc.has_parent_path() || anc.parent_path() == anc) break;
      anc = anc.parent_path();
    }
    if (is_file(base_dir / sub)) return base_dir / sub;
    return std::nullopt;
  }
  fs::path p(uri);
  if (p.is_relative()) p = base_dir / p;
  return is_file(p) ? std::optional<fs::path>(p) : std::nullopt;
}

std::vector<JointLimitOverride> read_joint_limits_yaml(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw FileError(file.string() + ": cannot open joint limits file");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string name = file.string();
  const YAML::Node root = yaml::load_text(ss.str(), name);
  const YAML::Node limits = root["joint_limits"];
  if (!limits || !limits.IsMap())
    throw ParseError(yaml::where(name, root), "expected a mapping 'joint_limits' (MoveIt format)");
  std::vector<JointLimitOverride> out;
  for (const auto& kv : limits) {
    JointLimitOverride o;
    o.joint = yaml::key(name, kv.first, "joint_limits");
    o.where = yaml::where(name, kv.first);
    const YAML::Node& j = kv.second;
    const std::string ctx = "joint_limits." + o.joint;
    yaml::check_keys(name, j, ctx,
                     {"has_velocity_limits", "max_velocity", "has_acceleration_limits",
                      "max_acceleration", "has_jerk_limits", "max_jerk", "has_effort_limits",
                      "max_effort", "has_position_limits", "min_position", "max_position"});
    const bool has_v = j["has_velocity_limits"] ? yaml::boolean(name, j["has_velocity_limits"], ctx)
                                                : static_cast<bool>(j["max_velocity"]);
    const bool has_a = j["has_acceleration_limits"]
                           ? yaml::boolean(name, j["has_acceleration_limits"], ctx)
                           : static_cast<bool>(j["max_acceleration"]);
    if (has_v) {
      o.max_velocity = yaml::required_number(name, j, "max_velocity", ctx);
      if (o.max_velocity <= 0.0)
        throw ParseError(yaml::where(name, j["max_velocity"]), ctx + ".max_velocity must be > 0");
    }
    if (has_a) {
      o.max_acceleration = yaml::required_number(name, j, "max_acceleration", ctx);
      if (o.max_acceleration <= 0.0)
        throw ParseError(yaml::where(name, j["max_acceleration"]),
                         ctx + ".max_acceleration must be > 0");
    }
    out.push_back(o);
  }
  return out;
}

}  // namespace armkit::detail

namespace armkit::detail {

std::optional<fs::path> find_limits_sidecar(const fs::path& robot_file) {
  const fs::path dir = robot_file.parent_path();
  std::string stem = robot_file.filename().string();
  for (const char* ext : {".urdf", ".xml", ".dh.yaml", ".yaml", ".yml"}) {
    const std::string e(ext);
    if (stem.size() > e.size() && stem.compare(stem.size() - e.size(), e.size(), e) == 0) {
      stem.resize(stem.size() - e.size());
      break;
    }
  }
  for (const fs::path& p : {dir / (stem + ".joint_limits.yaml"), dir / "joint_limits.yaml"})
    if (is_file(p)) return p;
  return std::nullopt;
}

std::string apply_acceleration_limits(std::vector<Joint>& joints, const LoadOptions& options) {
  std::vector<JointLimitOverride> overrides;
  if (options.limits_file) overrides = read_joint_limits_yaml(*options.limits_file);
  for (const auto& o : overrides) {
    bool found = false;
    for (const auto& j : joints) found = found || j.name == o.joint;
    if (!found)
      throw ParseError(o.where,
                       "joint_limits names joint '" + o.joint + "', which the robot does not have");
  }
  int from_file = 0, kept = 0, defaulted = 0;
  for (auto& j : joints) {
    if (!j.is_movable()) continue;
    const JointLimitOverride* o = nullptr;
    for (const auto& c : overrides)
      if (c.joint == j.name) o = &c;
    if (o && o->max_velocity > 0.0) j.limits.velocity = o->max_velocity;
    if (o && o->max_acceleration > 0.0) {
      j.limits.acceleration = o->max_acceleration;
      j.limits.acceleration_source = AccelerationSource::kSidecar;
      ++from_file;
    } else if (j.limits.acceleration > 0.0) {
      ++kept;
    } else {
      j.limits.acceleration = j.type == JointType::kPrismatic ? kDefaultLinearAcceleration
                                                              : kDefaultAngularAcceleration;
      j.limits.acceleration_source = AccelerationSource::kDefault;
      ++defaulted;
    }
  }
  std::ostringstream note;
  note << "acceleration limits:";
  if (from_file) note << " " << from_file << " from " << options.limits_file->string() << ";";
  if (kept) note << " " << kept << " from the robot file;";
  if (defaulted)
    note << " " << defaulted << " default (" << kDefaultAngularAcceleration << " rad/s^2, "
         << kDefaultLinearAcceleration << " m/s^2);";
  std::string s = note.str();
  if (s.back() == ';') s.pop_back();
  return s;
}

}  // namespace armkit::detail
