#pragma once
/// @file
/// Loading robot models from files: URDF, and armkit's DH-table YAML. Every error names the file
/// and line and says what was expected.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "armkit/model/robot_model.hpp"

namespace armkit {

/// Acceleration limit used when neither a sidecar file nor the DH table gives one: rad/s² for
/// revolute joints.
inline constexpr double kDefaultAngularAcceleration = 10.0;
/// Same for prismatic joints, m/s².
inline constexpr double kDefaultLinearAcceleration = 2.0;

/// How to load a robot file.
struct LoadOptions {
  /// Folders searched for `package://NAME/rest` mesh URIs: `DIR/NAME/rest`, then `DIR/rest`. The
  /// URDF's own folder and its ancestors are always tried too.
  std::vector<std::filesystem::path> package_path;
  /// A missing or unreadable mesh is an error (true) or leaves `mesh_path` empty (false).
  bool require_meshes = true;
  /// Acceleration limits in MoveIt's joint_limits.yaml format. When empty, the loader looks beside
  /// the URDF for `<stem>.joint_limits.yaml`, then `joint_limits.yaml`; without one, defaults
  /// apply.
  std::optional<std::filesystem::path> limits_file;
};

/// Loads a URDF file (revolute, continuous, prismatic, fixed and mimic joints).
/// @throws ParseError with file:line for malformed XML or invalid content; FileError if unreadable.
RobotModelPtr load_urdf(const std::filesystem::path& file, const LoadOptions& options = {});

/// Loads URDF text. `source_name` is used in messages and `base_dir` resolves relative mesh paths.
/// @throws ParseError as `load_urdf`.
RobotModelPtr load_urdf_string(const std::string& xml, const std::string& source_name,
                               const std::filesystem::path& base_dir = {},
                               const LoadOptions& options = {});

/// Loads a robot described by a DH table (YAML; see `docs/dh-format.md`).
/// @throws ParseError with file:line:column and the field for invalid content.
RobotModelPtr load_dh_yaml(const std::filesystem::path& file, const LoadOptions& options = {});

/// Loads a DH table from YAML text.
RobotModelPtr load_dh_yaml_string(const std::string& yaml, const std::string& source_name,
                                  const std::filesystem::path& base_dir = {},
                                  const LoadOptions& options = {});

/// Loads by extension: `.urdf`/`.xml` as URDF, `.yaml`/`.yml` as a DH table; a bare name that is
/// no file (`mega6`) is a robot shipped with armkit (`resolve_robot_argument`).
/// @throws InvalidArgument for another extension, and whatever the loader throws.
RobotModelPtr load_robot(const std::filesystem::path& file, const LoadOptions& options = {});

/// Writes the model as URDF text (meshes referenced by their resolved paths when known, otherwise
/// by their original URIs). Acceleration limits are not part of URDF; see `to_joint_limits_yaml`.
std::string to_urdf(const RobotModel& model);

/// MoveIt-style joint_limits.yaml text with the model's velocity and acceleration limits.
std::string to_joint_limits_yaml(const RobotModel& model);

}  // namespace armkit
