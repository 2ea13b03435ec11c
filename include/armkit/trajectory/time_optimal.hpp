#pragma once
/// @file
/// The time-optimal reference: a TOPP-RA style reachability analysis (controllable sets backward,
/// greedy forward pass) of a fixed geometric path on a grid, with velocity and acceleration limits
/// (jerk is not modelled). Written for armkit's benchmark; also selectable as a parameteriser.

#include <string>

#include "armkit/trajectory/time_parameterization.hpp"

namespace armkit {

/// How the acceleration constraint is imposed on a grid interval (s̈ is constant on it).
enum class TimeOptimalDiscretization {
  kInterpolation,  ///< at both ends of the interval, with the same s̈ (converges; the default)
  kCollocation,    ///< at the interval's start only (cheaper, not grid-converged near turning
                   ///< points of a joint: kept for comparison)
};

/// Settings of the reachability analysis.
struct TimeOptimalSettings {
  int grid_points = 1000;  ///< points of the uniform grid in the path parameter (≥ 2)
  TimeOptimalDiscretization discretization = TimeOptimalDiscretization::kInterpolation;
  /// Interpolation only: put every knot of the path on the grid and spread the other points over
  /// the segments in proportion to their length (at least one interval per segment, so the grid
  /// has about max(grid_points, knots) points and is not uniform). Off: uniform grid.
  bool knot_aligned = true;
};

/// Result of the reachability analysis on a path q(s), s ∈ [0, S].
struct TimeOptimalResult {
  bool feasible = false;  ///< false when no rest-to-rest profile exists (cannot happen for
                          ///< finite positive limits; kept for robustness)
  double duration = 0.0;  ///< time-optimal duration (s), piecewise-constant s̈ between points
  VecX s;                 ///< grid (path parameter, the path's own time unit)
  VecX sdot;              ///< ṡ at the grid points (path parameter per second)
  VecX time;              ///< time at the grid points (s)
};

/// Time-optimal rest-to-rest timing of the geometric path traced by `path` (its own time is the
/// path parameter s), under `limits` (jerk ignored). O(grid · dof).
/// @throws InvalidArgument when the joint counts differ, the path has no segment, or fewer than 2
/// grid points are asked for.
TimeOptimalResult time_optimal_profile(const CubicTrajectory& path, const TrajectoryLimits& limits,
                                       const TimeOptimalSettings& settings = {});

/// Grid convergence of the reference: durations at `grid_points` and at twice as many.
struct GridConvergence {
  double duration = 0.0;         ///< at grid_points (s)
  double duration_fine = 0.0;    ///< at 2 · grid_points (s)
  double relative_change = 0.0;  ///< |duration − duration_fine| / duration_fine
};

/// Runs `time_optimal_profile` at `grid_points` and 2 · grid_points.
GridConvergence time_optimal_convergence(const CubicTrajectory& path,
                                         const TrajectoryLimits& limits, int grid_points);

/// Settings of the jerk-limited reference.
struct JerkTimeOptimalSettings {
  int grid_points = 1000;     ///< points of the uniform grid in the path parameter (≥ 10)
  int max_iterations = 1000;  ///< interior-point steps (≥ 1)
};

/// Result of the jerk-limited reference on a path q(s), s ∈ [0, S].
struct JerkTimeOptimalResult {
  bool converged = false;   ///< the interior point met its tolerances (gap 1e-11, rows 1e-7)
  double duration = 0.0;    ///< duration of the grid profile (s), after the uniform scaling
                            ///< that makes every grid row hold
  double max_excess = 0.0;  ///< largest row excess before that scaling (relative)
  int iterations = 0;       ///< interior-point steps taken
  std::string message;      ///< why it stopped early (empty when converged or out of steps)
  VecX s;                   ///< grid (path parameter)
  VecX sdot;                ///< ṡ at the grid points
};

/// Jerk-limited time-optimal timing of the geometric path traced by `path` (its own time is the
/// path parameter s), written for armkit's benchmark independently of the spline timing: ṡ² on a
/// uniform grid, every joint's velocity q'·ṡ, acceleration q''·ṡ² + q'·s̈ and jerk
/// q'''·ṡ³ + 3·q''·ṡ·s̈ + q'·s⃛ bounded at every grid point, with s̈ = (ṡ²)'/2 and
/// s⃛ = ṡ·(ṡ²)''/2 by central differences (one-sided at the ends); the duration
/// Σ 2Δs/(ṡ_i + ṡ_{i+1}) is minimised by a primal-dual interior point on log ṡ² (banded Newton
/// system, O(grid · dof) per step), started from the path's own timing scaled into the limits.
/// The problem is not convex (the jerk), so the result is a local optimum. Where the path moves
/// at an end (q' ≠ 0), ṡ² is held near 0 there. @throws InvalidArgument when the joint counts
/// differ, jerk limits are missing, the path has no segment or the settings are out of range.
JerkTimeOptimalResult jerk_time_optimal_profile(const CubicTrajectory& path,
                                                const TrajectoryLimits& limits,
                                                const JerkTimeOptimalSettings& settings = {});

/// Closed-form time-optimal rest-to-rest duration of a single joint moving `distance` (rad or m)
/// with limits `velocity` and `acceleration`: 2·sqrt(d/a) when acceleration-limited (d ≤ v²/a),
/// otherwise d/v + v/a. @throws InvalidArgument for a non-positive limit or a non-finite distance.
double rest_to_rest_time(double distance, double velocity, double acceleration);

/// The reference as a parameteriser ("toppra_reference"): the geometric path is the chord-length
/// rest spline through the waypoints; the output is the C1 cubic Hermite interpolation of the
/// optimal profile between grid points (it may exceed limits between grid points; the benchmark
/// reports by how much).
class TimeOptimalParameterizer : public TimeParameterizer {
 public:
  /// Uniform grid by default: a knot-aligned grid would give the short segments of a path their
  /// own tiny Hermite pieces, which exceed the limits far more between grid points.
  explicit TimeOptimalParameterizer(
      TimeOptimalSettings settings = {1000, TimeOptimalDiscretization::kInterpolation, false})
      : settings_(settings) {}
  [[nodiscard]] std::string name() const override { return "toppra_reference"; }

 protected:
  TimingResult do_compute(const MatX& waypoints, const TrajectoryLimits& limits) const override;

 private:
  TimeOptimalSettings settings_;
};

}  // namespace armkit
