#pragma once
/// @file
/// Timing methods built on the C2 cubic spline through the waypoints that starts and ends at rest.
/// The spline has two extra knots, one inside the first and one inside the last waypoint segment,
/// whose positions are free: with them the spline is at rest (zero velocity and acceleration) at
/// both ends. Its knot times are the unknowns of the timing methods here.

#include <string>

#include "armkit/trajectory/time_parameterization.hpp"

namespace armkit {

/// The C2 rest-to-rest spline through `waypoints` (dof × n, n ≥ 2, no two consecutive equal) with
/// segment durations `durations` (n + 1 entries, s, all > 0: the first and last waypoint segments
/// are split at the extra knots). Used by every spline method; exposed for tests and tools.
/// @throws InvalidArgument on wrong sizes or non-positive durations.
CubicTrajectory rest_spline(const MatX& waypoints, const VecX& durations,
                            const std::vector<std::string>& joint_names = {});

/// How the knot times of the spline are optimised after the local re-timing.
enum class KnotTimeOptimizer {
  kInteriorPoint,  ///< primal-dual interior point on log(h), banded local sensitivities (default)
  kSlsqp,          ///< NLopt's SLSQP with dense gradients (up to `nlopt_max_segments` segments)
  kNone,           ///< keep the local re-timing's result
};

/// Settings of armkit's spline timing (the "armkit" method).
struct SplineTimingSettings {
  /// Re-knot the curve along its time-optimal profile before the final timing, so that the
  /// spline can follow that profile closely. The curve moves by at most `deviation_tolerance`.
  bool densify = true;
  /// Largest allowed distance of the densified curve from the raw-waypoint spline, max over
  /// joints, measured between matching knots (rad or m). When exceeded, more knots are tried,
  /// then the raw result is kept.
  double deviation_tolerance = 0.05;
  /// Target number of equal profile-time steps over the whole motion when densifying (≥ 1).
  int dense_segments = 72;
  /// Knots spent per unit jump of the profile's normalised joint acceleration (|Δθ̈| / θ̈_max),
  /// where the spline's continuous acceleration must follow a switch (≥ 0): with knots there, the
  /// spline's acceleration can turn quickly. traj-bench, median / p95 duration ratio: 0 gives
  /// 1.0414 / 1.1014, 0.5 gives 1.0252 / 1.0715, 1 gives 1.0198 / 1.0781 (2026-12-16).
  double jump_weight = 0.5;
  /// Most knots inserted inside one waypoint segment (≥ 0).
  int max_knots_per_segment = 8;
  /// Grid points of the time-optimal profile that places the knots (≥ 2).
  int profile_grid_points = 400;
  /// Passes of the local re-timing (each one spline solve). The interior point starts from its
  /// result: on 120 random mega6 paths (raw and densified) 4 passes instead of 16 cost 15 % less
  /// with the total duration 0.016 % longer (2026-12-24).
  int retime_iterations = 4;
  /// Optimise knot times (true) or only scale the initial per-segment timing to feasibility.
  bool optimize = true;
  /// With `knot_optimizer = kSlsqp`: NLopt's SLSQP minimises the duration over the knot times
  /// with the exact per-segment limits as constraints (analytic gradients), on splines of at
  /// most this many segments. SLSQP's dense subproblem grows with segments² × constraints: on an
  /// 85-knot path it took 290 ms (against 0.5 ms without it), so longer splines keep the
  /// local re-timing's result.
  int nlopt_max_segments = 40;
  /// Most constraint evaluations (spline solves with gradients) of one SLSQP run (≥ 1).
  int nlopt_max_evaluations = 60;
  /// The knot-time optimiser run after the local re-timing.
  KnotTimeOptimizer knot_optimizer = KnotTimeOptimizer::kInteriorPoint;
  /// Most trial points (spline solves) of one interior-point run (one per step, ≥ 1; a step
  /// retaken because rows joined the model counts again). The figures behind 8 are in
  /// docs/benchmark-log.md, "Time-parameterisation compute: retaken steps without a solve".
  int interior_point_max_evaluations = 8;
  /// Knots on each side of a duration whose sensitivities enter the interior point's Jacobian
  /// beyond the two it enters directly (≥ 0; the spline couples every knot, the nearest most).
  /// Narrower is cheaper and as good on random paths, not on long smooth ones: on 37 collinear
  /// waypoints the duration against the time-optimal one is 1.008 at 2, 1.021 at 1, 1.014 at 0
  /// (2026-12-24).
  int interior_point_window = 2;
};

/// armkit's default timing: the rest-to-rest C2 cubic spline through the waypoints, re-knotted
/// along the time-optimal profile of its raw curve (within `deviation_tolerance`), then re-timed
/// locally so that every segment saturates a limit (velocity at the ends and at the interior
/// extremum, acceleration at the knots, constant jerk), then knot times optimised against those
/// limits by a banded primal-dual interior-point method (`knot_optimizer`). A final exact pass
/// scales time so that the result never violates a limit. @throws InvalidArgument (constructor) for
/// invalid settings.
class SplineTimeParameterizer : public TimeParameterizer {
 public:
  explicit SplineTimeParameterizer(SplineTimingSettings settings = {});
  [[nodiscard]] std::string name() const override { return "armkit"; }
  [[nodiscard]] const SplineTimingSettings& settings() const { return settings_; }

 protected:
  TimingResult do_compute(const MatX& waypoints, const TrajectoryLimits& limits) const override;

 private:
  SplineTimingSettings settings_;
};

/// Settings of the jerk-limited timing ("armkit_jerk").
struct JerkTimingSettings {
  /// Jerk limit used for a joint whose limits carry none: this times its acceleration limit
  /// (1/s; 10 means the acceleration can go from 0 to its limit in 0.1 s).
  double jerk_per_acceleration = 10.0;
  /// The spline timing underneath (its knot-time optimiser keeps the jerk rows too).
  SplineTimingSettings spline = jerk_spline_settings();

  /// The default spline settings of the jerk-limited timing: a coarser densification than the
  /// cubic timing's (48 profile steps on a 300-point profile instead of 72 on 400) and 7
  /// interior-point trial points instead of 8: it keeps 20-waypoint paths within a millisecond
  /// for a duration within 5 % of the jerk-limited reference (on the two 20-waypoint paths of
  /// traj-bench the seventh is already the best; docs/benchmark-log.md has the figures).
  static SplineTimingSettings jerk_spline_settings() {
    SplineTimingSettings s;
    s.dense_segments = 48;
    s.profile_grid_points = 300;
    s.interior_point_max_evaluations = 7;
    // The jerk rows start far from their optimum: the local re-timing takes 16 passes.
    s.retime_iterations = 16;
    return s;
  }
};

/// Jerk-limited timing over the same waypoints: armkit's rest-to-rest C2 cubic spline, whose jerk
/// is constant on every segment, timed with velocity, acceleration and jerk all within their
/// limits (checked exactly per segment, like the other two). Without jerk limits in the input,
/// each joint gets `jerk_per_acceleration` × its acceleration limit.
/// @throws InvalidArgument (constructor) for a non-positive or non-finite jerk factor.
class JerkLimitedTimeParameterizer : public TimeParameterizer {
 public:
  explicit JerkLimitedTimeParameterizer(JerkTimingSettings settings = {});
  [[nodiscard]] std::string name() const override { return "armkit_jerk"; }
  [[nodiscard]] const JerkTimingSettings& settings() const { return settings_; }
  /// The limits the method times against: `limits` with jerk filled in when it has none.
  [[nodiscard]] TrajectoryLimits jerk_limits(const TrajectoryLimits& limits) const;

 protected:
  TimingResult do_compute(const MatX& waypoints, const TrajectoryLimits& limits) const override;

 private:
  JerkTimingSettings settings_;
  SplineTimeParameterizer spline_;
};

/// How a baseline spline distributes time over the waypoint segments before scaling.
enum class KnotSpacing {
  kUniform,      ///< every waypoint segment gets the same duration
  kChordLength,  ///< durations proportional to the largest joint move (max-norm) of the segment
};

/// Baseline: the same rest-to-rest spline with naive knot times (uniform or chord length), then
/// scaled uniformly in time until it is within the limits. No optimisation.
class NaiveSplineTimeParameterizer : public TimeParameterizer {
 public:
  explicit NaiveSplineTimeParameterizer(KnotSpacing spacing) : spacing_(spacing) {}
  [[nodiscard]] std::string name() const override;

 protected:
  TimingResult do_compute(const MatX& waypoints, const TrajectoryLimits& limits) const override;

 private:
  KnotSpacing spacing_;
};

/// Baseline: stops at every waypoint; each straight segment gets the time-optimal synchronised
/// trapezoidal (or triangular) velocity profile. Exact, but stops at every corner. Ignores jerk.
class TrapezoidalTimeParameterizer : public TimeParameterizer {
 public:
  [[nodiscard]] std::string name() const override { return "trapezoid_per_segment"; }

 protected:
  TimingResult do_compute(const MatX& waypoints, const TrajectoryLimits& limits) const override;
};

}  // namespace armkit
