#pragma once
/// @file
/// MoveIt motion-plan requests (`moveit_msgs/MotionPlanRequest` serialised to YAML, as MoveIt and
/// MotionBenchMaker write them) and MoveIt planning problems: a planning scene plus a request,
/// turned into what a `MotionPlanner` takes (collision scene, group, start and goal).
/// Every error names the file, line and column.

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armkit/collision/collision_scene.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/types.hpp"
#include "armkit/model/moveit_scene.hpp"
#include "armkit/model/srdf.hpp"
#include "armkit/planning/planner.hpp"

namespace armkit {

/// A motion-plan request (joint-space start and goal).
struct MotionPlanRequestDescription {
  std::string source_file;
  std::string group_name;
  std::string planner_id;
  double allowed_planning_time = 0.0;  ///< s; 0 when absent
  int num_planning_attempts = 0;       ///< 0 when absent
  /// `start_state.joint_state`, by joint name (rad or m).
  std::map<std::string, double> start;
  std::map<std::string, SourceLocation> start_where;  ///< where each name is
  /// The first `goal_constraints` entry's `joint_constraints`, by joint name (rad or m), with
  /// their tolerances (`tolerance_above`/`tolerance_below`, 0 when absent).
  std::map<std::string, double> goal;
  std::map<std::string, double> goal_tolerance_above;
  std::map<std::string, double> goal_tolerance_below;
  std::map<std::string, SourceLocation> goal_where;  ///< where each joint_name is
};

/// Reads a motion-plan-request YAML file.
/// @throws FileError if unreadable; ParseError (file:line:column) when `start_state.joint_state`
/// names and positions differ in length, a goal has no joint constraints (position and
/// orientation constraints are not supported: error saying so), or a value is not a finite
/// number.
MotionPlanRequestDescription load_motion_plan_request(const std::filesystem::path& file);

/// Reads motion-plan-request YAML text; `source_name` is used in messages.
MotionPlanRequestDescription load_motion_plan_request_string(const std::string& yaml,
                                                             const std::string& source_name);

/// The robot a MoveIt problem is posed for: its model, its SRDF (groups) when there is one, and
/// the collision pairs to skip.
struct MoveItRobot {
  RobotModelPtr model;
  std::optional<Srdf> srdf;
  AllowedCollisionMatrix acm;
  /// The robot's collision model, shared by the scenes of every problem (so the proven cells of
  /// its pair grids serve them all); null: each problem builds its own from `model` and `acm`.
  CollisionModelPtr collision;
};

/// A MoveIt problem ready to plan: the scene's objects in a collision scene over the robot, the
/// request's group, its start (the scene's robot state, then the request's start state, over the
/// model's neutral configuration) and its joint goal (the start with the goal's joints set).
struct MoveItProblem {
  std::shared_ptr<CollisionScene> scene;  ///< owned by the problem; a planner refers to it
  PlanningGroup group;
  VecX start;  ///< full model configuration (rad or m)
  VecX goal;   ///< full model configuration (rad or m)
};

/// Sets the joints `values` names in the full configuration `q`. Every name must be a joint of
/// the model (a fixed or mimic joint, such as a gripper's, is accepted and left alone); `what`
/// names the field in the error and `where` the place of each name in its file.
/// @throws ParseError naming the file place for a name that is not a joint of the model.
void apply_joints(const RobotModel& model, const std::map<std::string, double>& values,
                  const std::map<std::string, SourceLocation>& where, const std::string& what,
                  VecX& q);

/// Checks that the request's goal constrains exactly the group's joints: none outside the group
/// (it could not be reached), none of the group's left out (it would stay at its start value).
/// @throws ParseError naming the request file and the joints.
void check_goal_joints(const RobotModel& model, const PlanningGroup& group,
                       const MotionPlanRequestDescription& request);

/// Reads a planning scene and a request and poses the problem for `robot`. The group is the
/// request's SRDF group when the robot has an SRDF and the request names one, else the joints the
/// goal constrains.
/// @throws FileError, ParseError as the readers do; InvalidArgument when the request's group is not
/// in the SRDF or the request has no joint goal; ParseError from `check_goal_joints`.
MoveItProblem load_moveit_problem(const MoveItRobot& robot, const std::filesystem::path& scene_file,
                                  const std::filesystem::path& request_file);

/// One problem of a MotionBenchMaker folder: `sceneNNNN.yaml` beside `requestNNNN.yaml`.
struct MoveItProblemFiles {
  std::string family;  ///< the folder's name
  std::string name;    ///< family/NNNN
  std::filesystem::path scene, request;
};

/// The problems of MotionBenchMaker folders, each folder's requests in name order, at most
/// `max_per_dir` per folder (0: all).
/// @throws FileError for a folder that does not exist, holds no request, or lacks a request's
/// scene; InvalidArgument for a folder given twice.
std::vector<MoveItProblemFiles> find_moveit_problems(const std::vector<std::string>& dirs,
                                                     int max_per_dir);

}  // namespace armkit
