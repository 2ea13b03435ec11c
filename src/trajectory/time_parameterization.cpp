#include "armkit/trajectory/time_parameterization.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "armkit/core/enum_names.hpp"
#include "armkit/core/error.hpp"
#include "armkit/kinematics/chain.hpp"
#include "armkit/trajectory/spline_timing.hpp"
#include "armkit/trajectory/time_optimal.hpp"

namespace armkit {

constexpr EnumName<TimingStatus> kTimingStatusNames[] = {{TimingStatus::kSuccess, "success"},
                                                         {TimingStatus::kNotOptimal, "not_optimal"},
                                                         {TimingStatus::kFailed, "failed"}};

const char* to_string(TimingStatus status) {
  return enum_name(kTimingStatusNames, status, "unknown");
}

TrajectoryLimits limits_from_chain(const KinematicChain& chain) {
  TrajectoryLimits l;
  l.joint_names = chain.variable_names();
  l.velocity = chain.max_velocity();
  l.acceleration = chain.max_acceleration();
  return l;
}

namespace {

std::string num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

void check_limit_vector(const char* fn, const char* what, const VecX& v, int dof,
                        const std::vector<std::string>& names) {
  if (v.size() != dof)
    throw InvalidArgument(std::string(fn) + ": expected " + std::to_string(dof) + " " + what +
                          " limits (one per joint), found " + std::to_string(v.size()));
  for (int j = 0; j < dof; ++j) {
    if (!(std::isfinite(v[j]) && v[j] > 0.0)) {
      const std::string joint =
          names.empty() ? "joint " + std::to_string(j)
                        : "joint " + std::to_string(j) + " '" + names[static_cast<size_t>(j)] + "'";
      throw InvalidArgument(std::string(fn) + ": " + joint + ": " + what +
                            " limit must be finite and > 0, found " + num(v[j]));
    }
  }
}

void check_scaling(const char* what, double s) {
  if (!(std::isfinite(s) && s > 0.0 && s <= 1.0))
    throw InvalidArgument(std::string("TimeParameterizer::compute: ") + what +
                          " scaling must be in (0, 1], found " + num(s));
}

struct SegmentExtremes {
  double velocity = 0.0, acceleration = 0.0, jerk = 0.0;
};

// Exact extremes of |θ̇|, |θ̈|, |θ⃛| of one cubic on [0, h].
SegmentExtremes extremes(double a1, double a2, double a3, double h) {
  SegmentExtremes e;
  auto vel = [&](double t) { return a1 + t * (2.0 * a2 + 3.0 * a3 * t); };
  e.velocity = std::max(std::abs(vel(0.0)), std::abs(vel(h)));
  if (a3 != 0.0) {
    const double ts = -a2 / (3.0 * a3);
    if (ts > 0.0 && ts < h) e.velocity = std::max(e.velocity, std::abs(vel(ts)));
  }
  e.acceleration = std::max(std::abs(2.0 * a2), std::abs(2.0 * a2 + 6.0 * a3 * h));
  e.jerk = std::abs(6.0 * a3);
  return e;
}

}  // namespace

double max_limit_ratio(const CubicTrajectory& trajectory, const TrajectoryLimits& limits) {
  if (trajectory.dof() != limits.dof() || limits.acceleration.size() != limits.dof())
    throw InvalidArgument("max_limit_ratio: trajectory has " + std::to_string(trajectory.dof()) +
                          " joints, limits have " + std::to_string(limits.dof()));
  double worst = 0.0;
  const MatX& c = trajectory.coefficients();
  const VecX& t = trajectory.knot_times();
  for (int k = 0; k < trajectory.num_segments(); ++k) {
    const double h = t[k + 1] - t[k];
    for (int j = 0; j < trajectory.dof(); ++j) {
      const SegmentExtremes e = extremes(c(j, 4 * k + 1), c(j, 4 * k + 2), c(j, 4 * k + 3), h);
      worst = std::max(worst, e.velocity / limits.velocity[j]);
      worst = std::max(worst, e.acceleration / limits.acceleration[j]);
      if (limits.has_jerk()) worst = std::max(worst, e.jerk / limits.jerk[j]);
    }
  }
  return worst;
}

double max_limit_violation(const CubicTrajectory& trajectory, const TrajectoryLimits& limits) {
  return std::max(0.0, max_limit_ratio(trajectory, limits) - 1.0);
}

TimingResult TimeParameterizer::compute(const MatX& waypoints, const TrajectoryLimits& limits,
                                        const TimingSettings& settings) const {
  constexpr const char* fn = "TimeParameterizer::compute";
  const int dof = static_cast<int>(waypoints.rows());
  if (waypoints.cols() < 1 || dof < 1)
    throw InvalidArgument(std::string(fn) + ": expected at least one waypoint with at least one " +
                          "joint, found " + std::to_string(waypoints.rows()) + " x " +
                          std::to_string(waypoints.cols()));
  if (limits.dof() != dof)
    throw InvalidArgument(std::string(fn) + ": waypoints have " + std::to_string(dof) +
                          " joints but the limits have " + std::to_string(limits.dof()));
  if (!limits.joint_names.empty() && static_cast<int>(limits.joint_names.size()) != dof)
    throw InvalidArgument(std::string(fn) + ": expected " + std::to_string(dof) +
                          " joint names, found " + std::to_string(limits.joint_names.size()));
  check_limit_vector(fn, "velocity", limits.velocity, dof, limits.joint_names);
  check_limit_vector(fn, "acceleration", limits.acceleration, dof, limits.joint_names);
  if (limits.has_jerk()) check_limit_vector(fn, "jerk", limits.jerk, dof, limits.joint_names);
  check_scaling("velocity", settings.velocity_scaling);
  check_scaling("acceleration", settings.acceleration_scaling);
  check_scaling("jerk", settings.jerk_scaling);
  for (Eigen::Index i = 0; i < waypoints.cols(); ++i)
    for (int j = 0; j < dof; ++j)
      if (!std::isfinite(waypoints(j, i)))
        throw InvalidArgument(std::string(fn) + ": waypoint " + std::to_string(i) + ", joint " +
                              std::to_string(j) + ": expected a finite value, found " +
                              num(waypoints(j, i)));

  TrajectoryLimits scaled = limits;
  scaled.velocity *= settings.velocity_scaling;
  scaled.acceleration *= settings.acceleration_scaling;
  if (scaled.has_jerk()) scaled.jerk *= settings.jerk_scaling;

  // Consecutive repeated waypoints carry no geometry: drop them (relative to the joint's scale).
  MatX unique(dof, waypoints.cols());
  int n = 0;
  for (Eigen::Index i = 0; i < waypoints.cols(); ++i) {
    if (n > 0) {
      const double diff = (waypoints.col(i) - unique.col(n - 1)).cwiseAbs().maxCoeff();
      const double scale = 1.0 + unique.col(n - 1).cwiseAbs().maxCoeff();
      if (diff <= 1e-14 * scale) continue;
    }
    unique.col(n++) = waypoints.col(i);
  }
  unique.conservativeResize(dof, n);

  const auto start = std::chrono::steady_clock::now();
  TimingResult result;
  if (n == 1) {
    VecX t(1);
    t[0] = 0.0;
    result.status = TimingStatus::kSuccess;
    result.trajectory = CubicTrajectory(limits.joint_names, t, MatX(dof, 0), unique.col(0));
    result.diagnostics.message = "single configuration: zero-duration trajectory";
  } else {
    result = do_compute(unique, scaled);
  }
  result.diagnostics.elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.diagnostics.removed_duplicates = static_cast<int>(waypoints.cols()) - n;
  if (result.ok()) {
    result.diagnostics.num_knots = result.trajectory.num_knots();
    result.diagnostics.max_violation = max_limit_violation(result.trajectory, scaled);
  }
  return result;
}

std::vector<std::string> time_parameterizer_names() {
  return {"armkit",       "armkit_jerk",           "spline_uniform",
          "spline_chord", "trapezoid_per_segment", "toppra_reference"};
}

TimeParameterizerPtr make_time_parameterizer(const std::string& name) {
  if (name == "armkit") return std::make_shared<SplineTimeParameterizer>();
  if (name == "armkit_jerk") return std::make_shared<JerkLimitedTimeParameterizer>();
  if (name == "spline_uniform")
    return std::make_shared<NaiveSplineTimeParameterizer>(KnotSpacing::kUniform);
  if (name == "spline_chord")
    return std::make_shared<NaiveSplineTimeParameterizer>(KnotSpacing::kChordLength);
  if (name == "trapezoid_per_segment") return std::make_shared<TrapezoidalTimeParameterizer>();
  if (name == "toppra_reference") return std::make_shared<TimeOptimalParameterizer>();
  std::string known;
  for (const auto& k : time_parameterizer_names()) known += (known.empty() ? "" : ", ") + k;
  throw InvalidArgument("make_time_parameterizer: unknown method '" + name + "' (known: " + known +
                        ")");
}

}  // namespace armkit
