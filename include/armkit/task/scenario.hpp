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

/// How objects are grasped: the direction the tool points when it closes on the object or when
/// it opens at the place.
enum class GraspStrategy {
  kTopDown,  ///< along the world's down (square to the face that faces up)
  kSide,     ///< horizontally, into a face that faces the robot (or around a cylinder's axis)
};

/// One pick and place.
struct PickPlaceTask {
  std::string object;
  PlaceTarget place;
  /// How the object is picked (after reading: the task's `grasp`, else the scenario's strategy).
  GraspStrategy pick_grasp = GraspStrategy::kTopDown;
  /// How the tool points at the place; absent: as held, the object at `place.rpy` or as picked.
  /// Given, the object's orientation at the place follows from the grasp (a side pick placed
  /// top-down turns the object over onto its far face).
  std::optional<GraspStrategy> place_grasp;
  SourceLocation where;
};

struct GraspSettings {
  GraspStrategy strategy = GraspStrategy::kTopDown;
  double approach = 0.05;  ///< straight approach to the grasp and to the place (m)
  double lift = 0.05;      ///< straight lift after closing (m)
  double retreat = 0.05;   ///< straight retreat after opening (m)
};

/// A parallel gripper on the tip link, around the TCP: two finger boxes that move with the
/// opening, a palm box behind them, and the gripper's body between the tip link and the palm.
/// All are checked for collision like links (they may touch the tip link's rigid body and
/// `touch_links`).
struct GripperSpec {
  double open_width = 0.05;   ///< gap between the fingers when open (m)
  double closed_width = 0.0;  ///< gap when closed on nothing (m); on an object: its width
  Vec3 finger = Vec3(0.006, 0.012, 0.035);  ///< finger box: across the gap, depth, length (m)
  Vec3 palm = Vec3(0.0, 0.0, 0.0);          ///< palm box (m); zero size = no palm
  /// The gripper's body (a box or a mesh, `X_LG` its pose in the tip link's frame); absent: none.
  std::optional<Geometry> body;
  /// Robot links the gripper and a held object may touch besides the tip's rigid body (e.g. a
  /// robot's own hand and fingers).
  std::vector<std::string> touch_links;
  std::vector<SourceLocation> touch_links_where;  ///< where each entry is written (same order)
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
  /// The robot's joint limits file (MoveIt's joint_limits.yaml: velocity and acceleration
  /// limits); empty: the loader's own search beside the robot file, else its defaults.
  std::filesystem::path limits_file;
  /// Start configuration (rad or m): every position of the model, or the planned joints only (the
  /// chain base → tip in `armkit model info` order; the others from `start_state` or zero).
  /// Absent: `start_state`, else zeros.
  std::optional<VecX> start;
  /// An SRDF `group_state` (robot.srdf) giving the start of the joints `start` does not.
  std::string start_state;
  std::string planner = "armkit";
  double time_limit_s = 1.0;
  double resolution_rad = 0.01;
  double velocity_scaling = 1.0;
  double acceleration_scaling = 1.0;
  std::string timing = "armkit";  ///< limits.timing: a make_time_parameterizer name
  std::uint64_t seed = 1;
  SourceLocation robot_where, start_where, start_state_where, limits_where;
  /// What reading found suspicious but usable ("file:line:column: warning: ..."): a zero mass, an
  /// angle that looks like degrees.
  std::vector<std::string> warnings;
};

/// Every problem of a scenario at once: a ParseError at the first one whose `what()` lists them
/// all, one "file:line:column: message" per line.
class ScenarioError : public ParseError {
 public:
  ScenarioError(SourceLocation first, std::vector<std::string> messages);
  /// Each problem, "file:line:column: message".
  [[nodiscard]] const std::vector<std::string>& messages() const { return messages_; }

 private:
  std::vector<std::string> messages_;
};

/// What a scenario plans on a robot: the tip it uses (`tip`, or without one tool0, else the last
/// link of the longest chain from the root that is no gripper finger), the planned joints in the
/// order `start` lists them, and the model's other positions (from `start_state`, else zero).
struct ScenarioJoints {
  std::string tip;
  std::vector<std::string> planned, others;
};
/// @throws InvalidArgument for a tip the model lacks.
ScenarioJoints scenario_joints(const RobotModel& model, const std::string& tip = "");

/// The tool of a scenario in words, one part a line: the tip link, the TCP in it, the fingers
/// (gap open and closed, size, where they reach), the palm, the body, the touch links.
std::string describe_tool(const Scenario& s);

/// Reads a scenario: the file's own problems (syntax, types, unknown keys, missing fields, NaN,
/// duplicate ids, unknown objects in tasks). Paths are relative to the file; a path that starts
/// with `${ARMKIT_SHARED_DIR}/` is in the shared data folder (`shared_dir()`).
/// @throws ScenarioError (file:line:column, field, what was expected) listing every problem the
/// file has; FileError when unreadable.
Scenario load_scenario(const std::filesystem::path& file);

/// Every problem of a scenario file, without planning: what `load_scenario` finds, then what
/// needs the robot (`plan_scenario` runs the same checks first): the robot file, tip and touch
/// links, the start (its size, limits, collisions), objects inside obstacles or each other, place
/// poses inside obstacles, objects wider than the open gripper, objects and place poses out of
/// reach. Each entry is "file:line:column: message"; empty when all is well. `warnings`, when
/// given, receives the warnings ("file:line:column: warning: ...").
std::vector<std::string> check_scenario(const std::filesystem::path& file,
                                        std::vector<std::string>* warnings = nullptr);

}  // namespace armkit
