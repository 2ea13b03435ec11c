#pragma once
/// @file
/// Time parameterisation: turning joint-space waypoints into a timed trajectory within velocity,
/// acceleration and (optional) jerk limits. Every method sits behind `TimeParameterizer`: the
/// public `compute` validates the input and applies the scaling factors, the protected
/// `do_compute` does the work. Bad input throws `InvalidArgument`; an outcome (success, an
/// infeasible or failed optimisation) is a `TimingStatus` in the result.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "armkit/core/types.hpp"
#include "armkit/trajectory/cubic_trajectory.hpp"

namespace armkit {

class KinematicChain;

/// Per-joint limits used for timing. All entries must be finite and > 0 (jerk may be empty).
struct TrajectoryLimits {
  std::vector<std::string> joint_names;  ///< empty, or one name per joint
  VecX velocity;                         ///< maximum |θ̇| per joint (rad/s or m/s)
  VecX acceleration;                     ///< maximum |θ̈| per joint (rad/s² or m/s²)
  VecX jerk;  ///< maximum |d³θ/dt³| per joint (rad/s³ or m/s³); empty = no jerk limit

  [[nodiscard]] int dof() const { return static_cast<int>(velocity.size()); }
  [[nodiscard]] bool has_jerk() const { return jerk.size() > 0; }
};

/// Velocity and acceleration limits of a chain's variables, joint names included, no jerk limit.
TrajectoryLimits limits_from_chain(const KinematicChain& chain);

/// Scaling applied to the limits before timing, as MoveIt's factors: the limit used is
/// factor × limit. Each must be in (0, 1].
struct TimingSettings {
  double velocity_scaling = 1.0;      ///< dimensionless, (0, 1]
  double acceleration_scaling = 1.0;  ///< dimensionless, (0, 1]
  double jerk_scaling = 1.0;          ///< dimensionless, (0, 1]; ignored without jerk limits
};

/// Outcome of a timing computation.
enum class TimingStatus {
  kSuccess,     ///< trajectory through every waypoint, at rest at both ends, within the limits
  kNotOptimal,  ///< feasible trajectory returned, but the optimiser stopped early (see message)
  kFailed,      ///< no trajectory could be made (message says why); `trajectory` is empty
};

/// Name of a status ("success", "not_optimal", "failed").
const char* to_string(TimingStatus status);

/// What the computation did.
struct TimingDiagnostics {
  int iterations = 0;              ///< optimiser iterations or passes
  int evaluations = 0;             ///< spline (or profile) evaluations
  double elapsed = 0.0;            ///< wall-clock time of do_compute (s)
  double initial_duration = 0.0;   ///< duration of the feasible starting point (s)
  double max_violation = 0.0;      ///< largest normalised limit excess of the result (checked)
  double feasibility_scale = 1.0;  ///< time scale applied by the final exact feasibility pass
  double path_deviation = 0.0;     ///< densified curve vs the raw-waypoint curve (rad, max-norm)
  int removed_duplicates = 0;      ///< consecutive repeated waypoints dropped
  int num_knots = 0;               ///< knots of the returned trajectory
  std::string message;             ///< human-readable detail (optimiser result, fallbacks)
};

/// A timing result: status, trajectory (empty when failed) and diagnostics.
struct TimingResult {
  TimingStatus status = TimingStatus::kFailed;
  CubicTrajectory trajectory;
  TimingDiagnostics diagnostics;
  /// True when a usable trajectory was returned (success or not optimal).
  [[nodiscard]] bool ok() const { return status != TimingStatus::kFailed; }
};

/// Interface of a time parameteriser. Implementations are immutable; `compute` is thread-safe.
class TimeParameterizer {
 public:
  virtual ~TimeParameterizer() = default;
  /// Short name used in the benchmark and the CLI ("armkit", "spline_uniform", …).
  [[nodiscard]] virtual std::string name() const = 0;

  /// Times the path through `waypoints` (dof × n, n ≥ 1, rad or m), from rest to rest.
  /// @throws InvalidArgument when a waypoint is not finite, the joint counts of waypoints and
  /// limits differ, a limit is not finite and > 0, or a scaling factor is outside (0, 1]; the
  /// message names the offending column, joint and value.
  [[nodiscard]] TimingResult compute(const MatX& waypoints, const TrajectoryLimits& limits,
                                     const TimingSettings& settings = {}) const;

 protected:
  /// Does the work on validated input with the scaled limits. `waypoints` has at least one column
  /// and no two consecutive identical columns; `limits` has dof entries per field.
  virtual TimingResult do_compute(const MatX& waypoints, const TrajectoryLimits& limits) const = 0;
};

using TimeParameterizerPtr = std::shared_ptr<const TimeParameterizer>;

/// Largest normalised limit excess over every segment, checked analytically: for each joint the
/// velocity at both ends of a segment and at its interior extremum τ* = −a2 / (3·a3), the
/// acceleration at both ends (it is linear in a segment) and the constant jerk. Returns
/// max(0, |value| / limit − 1) over all of them (0 means within the limits).
/// @throws InvalidArgument when the joint counts differ.
double max_limit_violation(const CubicTrajectory& trajectory, const TrajectoryLimits& limits);

/// Largest |value| / limit (velocity, acceleration and, when given, jerk) over the trajectory,
/// checked as `max_limit_violation`; ≤ 1 means feasible.
double max_limit_ratio(const CubicTrajectory& trajectory, const TrajectoryLimits& limits);

/// Creates a parameteriser by name: "armkit" (the default profile-guided C2 spline),
/// "armkit_jerk" (the same spline, jerk-limited too), "spline_uniform", "spline_chord",
/// "trapezoid_per_segment", "toppra_reference".
/// @throws InvalidArgument for an unknown name (the message lists the known ones).
TimeParameterizerPtr make_time_parameterizer(const std::string& name);

/// Names accepted by `make_time_parameterizer`, the default first.
std::vector<std::string> time_parameterizer_names();

}  // namespace armkit
