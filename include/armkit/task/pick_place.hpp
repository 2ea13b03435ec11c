#pragma once
/// @file
/// The pick-and-place pipeline: for each task, grasp candidates → IK → transit (OMPL) to the
/// pre-grasp → straight approach → close (the object is attached, its mass becomes payload) →
/// straight lift → transit to the pre-place → straight place → open (the object stays at its new
/// pose) → straight retreat. Every segment is timed and its timed curve checked against the
/// world. A failing step stops the job with the reason; the plan so far is kept.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "armkit/task/scenario.hpp"
#include "armkit/trajectory/cubic_trajectory.hpp"
#include "armkit/trajectory/time_parameterization.hpp"

namespace armkit {

/// Kinds of motion segment.
enum class SegmentKind { kTransit, kApproach, kLift, kPlace, kRetreat };
const char* to_string(SegmentKind kind);

/// What the gripper does at the end of a segment.
struct GripperEvent {
  enum class Type { kNone, kClose, kOpen } type = Type::kNone;
  std::string object;            ///< the object grasped or released
  std::string link;              ///< close: the link it is attached to
  Pose X_LO = Pose::Identity();  ///< close: object frame in that link's frame
  double mass = 0.0;             ///< close: payload (kg)
  double gap = 0.0;              ///< finger gap after the event (m)
};

/// One timed motion.
struct PlanSegment {
  SegmentKind kind = SegmentKind::kTransit;
  int task = -1;
  std::string object;                                        ///< the task's object
  std::vector<std::string> held;                             ///< objects held during the segment
  double gap = 0.0;                                          ///< finger gap during the segment (m)
  std::vector<std::pair<std::string, std::string>> allowed;  ///< contacts allowed (gripper–object)
  std::vector<VecX> waypoints;  ///< full configurations that were timed
  CubicTrajectory trajectory;   ///< over the planning group's joints
  GripperEvent event;           ///< after the segment
  double planning_s = 0.0;      ///< planning and timing time of this segment (s)
};

/// Why a job stopped.
struct TaskFailure {
  int task = -1;
  std::string object;
  std::string stage;  ///< "grasp", "transit to pre-grasp", "approach", "lift", ...
  std::string reason;
};

/// The result of planning a scenario.
struct ScenarioPlan {
  bool success = false;
  std::optional<TaskFailure> failure;
  std::vector<PlanSegment> segments;
  std::vector<std::string> joint_names;  ///< the trajectories' joints
  TrajectoryLimits limits;               ///< scaled limits the segments were timed with
  std::string robot_name, tip_link, base_link;
  double setup_s = 0.0;     ///< loading the robot, collision model and scene (s)
  double planning_s = 0.0;  ///< the pipeline, timing included (s)
  double validation_s = 0.0;
  double motion_s = 0.0;                  ///< total duration of the motion (s)
  double path_length = 0.0;               ///< joint-space length of all segments (rad)
  std::map<std::string, double> stage_s;  ///< planning time per stage (s)
  std::string validation;  ///< "" when the independent check passed, else what failed
  std::uint64_t seed = 0;
};

/// Overrides from the command line.
struct ScenarioPlanOptions {
  std::optional<std::uint64_t> seed;
  std::optional<std::string> planner;
  bool validate = true;  ///< run the independent check (the plan is not a success without it)
};

/// Plans a scenario. @throws what loading the robot or the scene throws (bad input); a planning
/// failure is `success == false` with `failure` set.
ScenarioPlan plan_scenario(const Scenario& scenario, const ScenarioPlanOptions& options = {});

/// The independent check: replays the plan in a fresh world (objects moved by its gripper
/// events), checks every trajectory with exact geometry at no more than the scenario's
/// resolution between samples, joint position limits at the same samples, velocity and
/// acceleration limits analytically (≤ 1e-9 normalised excess) and the joins
/// between segments. Returns "" when it passes, else what failed.
std::string validate_plan(const Scenario& scenario, const ScenarioPlan& plan);

/// The plan file (JSON, format "armkit_plan" version 1): robot and scenario references, gripper,
/// segments (kind, trajectory in armkit's trajectory format, gripper events, held objects) and
/// metrics.
std::string plan_to_json(const Scenario& scenario, const ScenarioPlan& plan);

}  // namespace armkit
