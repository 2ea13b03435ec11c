#pragma once
// Private helpers of the loaders: mesh URIs (package://, file://, relative, absolute), the
// joint_limits.yaml sidecar. Reading files (`detail::read_file`) comes from armkit_io.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "armkit/core/enum_names.hpp"
#include "armkit/model/load.hpp"
#include "file.hpp"

namespace armkit::detail {

/// Lengths beyond this (m) in robot and scene files are input errors: no arm is a kilometre long,
/// and sizes near the largest double overflow the collision checker's bounds.
inline constexpr double kMaxLength = 1e3;

/// At most this many shapes in a scene file: setting up the collision check of a scene grows with
/// the square of its shapes (20,000 spheres took 92 s).
inline constexpr std::size_t kMaxSceneShapes = 2000;

/// The joint types by their URDF names, for `to_string(JointType)` and the loaders' parsers.
inline constexpr EnumName<JointType> kJointTypeNames[] = {{JointType::kRevolute, "revolute"},
                                                          {JointType::kContinuous, "continuous"},
                                                          {JointType::kPrismatic, "prismatic"},
                                                          {JointType::kFixed, "fixed"}};

/// The file a mesh URI names, or nullopt when no candidate exists.
std::optional<std::filesystem::path> resolve_mesh_uri(
    const std::string& uri, const std::filesystem::path& base_dir,
    const std::vector<std::filesystem::path>& package_path);

struct JointLimitOverride {
  std::string joint;
  double max_velocity = -1.0;      // < 0: not given
  double max_acceleration = -1.0;  // < 0: not given
  SourceLocation where;            // the joint's key in the file
};
std::vector<JointLimitOverride> read_joint_limits_yaml(const std::filesystem::path& file);

/// `<stem>.joint_limits.yaml`, then `joint_limits.yaml`, beside a robot file; nullopt if neither.
std::optional<std::filesystem::path> find_limits_sidecar(const std::filesystem::path& robot_file);

/// Sets the acceleration limit of every movable joint: from `options.limits_file` when it names the
/// joint (velocity too, if given), else the value already set (e.g. from a DH table), else the
/// default. Returns a one-line note saying where the numbers came from.
/// @throws ParseError if the limits file names a joint that does not exist.
std::string apply_acceleration_limits(std::vector<Joint>& joints, const LoadOptions& options);

}  // namespace armkit::detail
