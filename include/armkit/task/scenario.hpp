#pragma once
/// @file
/// Pick-and-place scenario files (YAML; the format is documented with a complete example in
/// `scenarios/README.md`). Every error names file:line:column and the field.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "armkit/core/error.hpp"
#include "armkit/core/types.hpp"
#include "armkit/model/robot_model.hpp"

namespace armkit {

/// A posed shape of the scene or an object to pick. `geometry.X_LG` is the pose in the world.
struct ScenarioShape {
  std::string id;
  Geometry geometry;
  double mass = 0.0;  ///< kg (objects to pick)
  SourceLocation where;
};

/// Where an object goes: a pose, or any position in a box-shaped region (orientation kept). The
/// region's size is along the world's axes, `region_axes` (base frame).
struct PlaceTarget {
  bool is_region = false;
  Vec3 xyz = Vec3::Zero();              ///< object position (m), or the region's centre
  Vec3 region_size = Vec3::Zero();      ///< full extents of the region (m)
  Mat3 region_axes = Mat3::Identity();  ///< the world's axes in the base frame
  std::optional<Vec3> rpy;              ///< object orientation (rad); absent: as picked
  SourceLocation where;
};

/// One pick and place.
struct PickPlaceTask {
  std::string object;
  PlaceTarget place;
  SourceLocation where;
};

/// How objects are grasped.
enum class GraspStrategy { kTopDown, kSide };

struct GraspSettings {
  GraspStrategy strategy = GraspStrategy::kTopDown;
  double approach = 0.05;  ///< straight approach to the grasp and to the place (m)
  double lift = 0.05;      ///< straight lift after closing (m)
  double retreat = 0.05;   ///< straight retreat after opening (m)
};

/// A parallel gripper: a palm and two finger boxes on the tip link, around the TCP.
struct GripperSpec {
  double open_width = 0.05;   ///< gap between the fingers when open (m)
  double closed_width = 0.0;  ///< gap when closed on nothing (m); on an object: its width
  Vec3 finger = Vec3(0.006, 0.012, 0.035);  ///< finger box: across the gap, depth, length (m)
  Vec3 palm = Vec3(0.0, 0.0, 0.0);          ///< palm box (m); zero size = no palm
  /// Robot links the gripper and a held object may touch besides the tip's rigid body (e.g. a
  /// robot's own hand and fingers).
  std::vector<std::string> touch_links;
};

/// A whole scenario.
struct Scenario {
  std::string name;
  std::string source_file;
  std::string robot;                 ///< as written: a path or a shipped robot's name
  std::filesystem::path robot_file;  ///< resolved
  std::filesystem::path srdf_file;   ///< optional SRDF (disabled collisions)
  std::string tip;                   ///< tip link ("" = tool0 when present, else the last link)
  /// Where the robot stands in the scenario's world. Every pose of the scenario is converted to the
  /// robot's base frame when read (the fields below hold base-frame values); `X_world_base` keeps
  /// the original, and `up` is the world's up direction in the base frame.
  Pose X_world_base = Pose::Identity();
  Vec3 up = Vec3::UnitZ();
  Pose X_tip_tcp = Pose::Identity();
  GripperSpec gripper;
  std::vector<ScenarioShape> scene;
  std::vector<ScenarioShape> objects;
  std::vector<PickPlaceTask> tasks;
  GraspSettings grasp;
  std::optional<VecX> start;  ///< start configuration (rad or m); absent: the model's zero
  std::string planner = "armkit";
  double time_limit_s = 1.0;
  double resolution_rad = 0.01;
  double velocity_scaling = 1.0;
  double acceleration_scaling = 1.0;
  std::string timing = "armkit";  ///< limits.timing: a make_time_parameterizer name
  std::uint64_t seed = 1;
  SourceLocation robot_where, start_where;
};

/// Reads a scenario. @throws ParseError (file:line:column, field, what was expected) for the first
/// problem found; FileError when unreadable.
Scenario load_scenario(const std::filesystem::path& file);

/// Every problem of a scenario file, without planning: syntax and types, unknown keys, missing
/// fields, NaN, duplicate ids, unknown objects in tasks, the robot file and tip link, a start out
/// of limits or in collision, objects or place poses inside obstacles, objects out of reach (no
/// IK solution for any grasp). Each entry is "file:line:column: message". Empty when all is well.
std::vector<std::string> check_scenario(const std::filesystem::path& file);

}  // namespace armkit
