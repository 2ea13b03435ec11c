#pragma once
/// @file
/// Timing a path without leaving the checked geometry: the cubic spline through the waypoints
/// bulges away from the straight segments a planner checked, so the timed curve is checked again
/// in the collision scene and, where it touches, the segment's midpoint is added (pulling the
/// spline onto the checked line) and the path re-timed. Timing needs no planner: a scene and a
/// group, or only the group when no check is wanted.

#include <string>
#include <vector>

#include "armkit/collision/collision_scene.hpp"
#include "armkit/planning/planner.hpp"
#include "armkit/trajectory/time_parameterization.hpp"

namespace armkit {

/// How to time a path (and check it in a scene).
struct TimedPathSettings {
  std::string parameterizer = "armkit";  ///< a `make_time_parameterizer` name
  TimingSettings timing;                 ///< velocity and acceleration scaling
  /// Largest joint change between checked samples of the timed curve (∞-norm, rad or m).
  double resolution_rad = 0.01;
  int max_rounds = 8;  ///< densify-and-retime rounds before giving up
};

/// A timed path and what it took.
struct TimedPathResult {
  TimingResult timing;          ///< the trajectory over the group's joints
  std::vector<VecX> waypoints;  ///< the waypoints timed in the end (full configurations)
  int inserted = 0;             ///< midpoints added
  int rounds = 0;               ///< timings computed
  bool collision_free = false;  ///< the timed curve passed the check
  std::string message;          ///< why it failed, in words
  [[nodiscard]] bool ok() const { return timing.ok() && collision_free; }
};

/// Velocity and acceleration limits of a group's joints, from the model.
/// @throws InvalidArgument when a group joint has no velocity limit (0 in the model) or a group
/// position is not one of the model's.
TrajectoryLimits group_limits(const RobotModel& model, const PlanningGroup& group);

/// Times `path` (full configurations; the group's entries vary) with no collision check: one
/// timing of the waypoints, the trajectory over the group's joints.
/// @throws InvalidArgument for an empty path, a waypoint without the group's positions, limits
/// of another size, or an unknown parameteriser.
TimingResult time_path(const PlanningGroup& group, const std::vector<VecX>& path,
                       const TrajectoryLimits& limits, const TimedPathSettings& settings = {});

/// Times `path` (full configurations of the scene's robot; the group's entries vary) and checks
/// the timed curve in `scene` at `settings.resolution_rad`, densifying where it touches.
/// @throws InvalidArgument for an empty path, wrong sizes, or an unknown parameteriser.
TimedPathResult time_path(const CollisionScene& scene, const PlanningGroup& group,
                          const std::vector<VecX>& path, const TrajectoryLimits& limits,
                          const TimedPathSettings& settings = {});

}  // namespace armkit
