#pragma once
/// @file
/// Timing a planned path without leaving the checked geometry: the cubic spline through the
/// waypoints bulges away from the straight segments the planner checked, so the timed curve is
/// checked again against the collision world and, where it touches, the segment's midpoint is
/// added (pulling the spline onto the checked line) and the path re-timed.

#include <string>
#include <vector>

#include "armkit/planning/planner.hpp"
#include "armkit/trajectory/time_parameterization.hpp"

namespace armkit {

/// How to time a path against a world.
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

/// Velocity and acceleration limits of a planner's group, from the model.
/// @throws InvalidArgument when a group joint has no velocity limit (0 in the model).
TrajectoryLimits group_limits(const MotionPlanner& planner);

/// Times `path` (full configurations; the group's entries vary) and checks the timed curve with
/// the planner's world at `settings.resolution_rad`, densifying where it touches.
/// @throws InvalidArgument for an empty path, wrong sizes, or an unknown parameteriser.
TimedPathResult time_path(MotionPlanner& planner, const std::vector<VecX>& path,
                          const TrajectoryLimits& limits, const TimedPathSettings& settings = {});

}  // namespace armkit
