#include "armkit/trajectory/cubic_trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "armkit/core/error.hpp"

namespace armkit {

CubicTrajectory::CubicTrajectory(std::vector<std::string> joint_names, VecX knot_times,
                                 MatX coefficients, VecX hold_position)
    : joint_names_(std::move(joint_names)),
      knot_times_(std::move(knot_times)),
      coefficients_(std::move(coefficients)),
      hold_(std::move(hold_position)) {
  const std::string where = "CubicTrajectory: ";
  if (knot_times_.size() == 0) throw InvalidArgument(where + "expected at least one knot time");
  const int segments = num_segments();
  if (segments == 0) {
    if (hold_.size() == 0)
      throw InvalidArgument(where + "a single-knot trajectory needs the held configuration");
    dof_ = static_cast<int>(hold_.size());
    coefficients_.resize(dof_, 0);
  } else {
    if (coefficients_.cols() != 4 * segments)
      throw InvalidArgument(where + "expected " + std::to_string(4 * segments) +
                            " coefficient columns for " + std::to_string(segments) +
                            " segments, found " + std::to_string(coefficients_.cols()));
    dof_ = static_cast<int>(coefficients_.rows());
  }
  if (knot_times_[0] != 0.0)
    throw InvalidArgument(where + "the first knot time must be 0, found " +
                          std::to_string(knot_times_[0]));
  for (int k = 0; k < segments; ++k)
    if (!(knot_times_[k + 1] > knot_times_[k]) || !std::isfinite(knot_times_[k + 1]))
      throw InvalidArgument(where + "knot times must be finite and strictly increasing; knot " +
                            std::to_string(k + 1) + " is " + std::to_string(knot_times_[k + 1]) +
                            " after " + std::to_string(knot_times_[k]));
  if (!coefficients_.allFinite() || !hold_.allFinite())
    throw InvalidArgument(where + "coefficients must be finite");
  if (!joint_names_.empty() && static_cast<int>(joint_names_.size()) != dof_)
    throw InvalidArgument(where + "expected " + std::to_string(dof_) + " joint names, found " +
                          std::to_string(joint_names_.size()));
}

double CubicTrajectory::duration() const {
  return knot_times_.size() == 0 ? 0.0 : knot_times_[knot_times_.size() - 1];
}

int CubicTrajectory::segment_at(double t) const {
  const int segments = num_segments();
  // Largest k with t_k <= t, clamped to the segment range.
  const double* begin = knot_times_.data();
  const double* end = begin + knot_times_.size();
  const int k = static_cast<int>(std::upper_bound(begin, end, t) - begin) - 1;
  return std::clamp(k, 0, segments - 1);
}

void CubicTrajectory::eval_segment(int k, double tau, Eigen::Ref<VecX> q, Eigen::Ref<VecX> qd,
                                   Eigen::Ref<VecX> qdd) const {
  const auto c = coefficients_.middleCols(4 * k, 4);
  for (int j = 0; j < dof_; ++j) {
    const double a0 = c(j, 0), a1 = c(j, 1), a2 = c(j, 2), a3 = c(j, 3);
    q[j] = a0 + tau * (a1 + tau * (a2 + tau * a3));
    qd[j] = a1 + tau * (2.0 * a2 + tau * 3.0 * a3);
    qdd[j] = 2.0 * a2 + 6.0 * a3 * tau;
  }
}

void CubicTrajectory::evaluate(double t, Eigen::Ref<VecX> position, Eigen::Ref<VecX> velocity,
                               Eigen::Ref<VecX> acceleration) const {
  if (num_segments() == 0) {
    position = hold_;
    velocity.setZero();
    acceleration.setZero();
    return;
  }
  t = std::clamp(t, 0.0, duration());
  const int k = segment_at(t);
  eval_segment(k, t - knot_times_[k], position, velocity, acceleration);
}

VecX CubicTrajectory::position_at(double t) const {
  VecX q(dof_);
  position_at(t, q);
  return q;
}

void CubicTrajectory::position_at(double t, Eigen::Ref<VecX> position) const {
  if (num_segments() == 0) {
    position = hold_;
    return;
  }
  t = std::clamp(t, 0.0, duration());
  const int k = segment_at(t);
  const double tau = t - knot_times_[k];
  const auto c = coefficients_.middleCols(4 * k, 4);
  for (int j = 0; j < dof_; ++j)
    position[j] = c(j, 0) + tau * (c(j, 1) + tau * (c(j, 2) + tau * c(j, 3)));
}

namespace {
void check_knot(int k, int knots) {
  if (k < 0 || k >= knots)
    throw InvalidArgument("CubicTrajectory: knot " + std::to_string(k) + " out of range [0, " +
                          std::to_string(knots - 1) + "]");
}
}  // namespace

VecX CubicTrajectory::knot_position(int k) const {
  check_knot(k, num_knots());
  return position_at(knot_times_[k]);
}

VecX CubicTrajectory::knot_velocity(int k) const {
  check_knot(k, num_knots());
  VecX q(dof_), qd(dof_), qdd(dof_);
  evaluate(knot_times_[k], q, qd, qdd);
  return qd;
}

VecX CubicTrajectory::knot_acceleration(int k) const {
  check_knot(k, num_knots());
  VecX q(dof_), qd(dof_), qdd(dof_);
  evaluate(knot_times_[k], q, qd, qdd);
  return qdd;
}

SampledTrajectory CubicTrajectory::sample(double rate_hz) const {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz))
    throw InvalidArgument("CubicTrajectory::sample: expected a finite rate > 0 Hz, found " +
                          std::to_string(rate_hz));
  const double T = duration();
  const double dt = 1.0 / rate_hz;
  // Samples at k·dt strictly before T, then T itself.
  const long n_inner = static_cast<long>(std::ceil(T / dt - 1e-9));
  const long n = std::max(1L, n_inner) + (T > 0.0 ? 1 : 0);
  SampledTrajectory out;
  out.time.resize(n);
  out.position.resize(dof_, n);
  out.velocity.resize(dof_, n);
  out.acceleration.resize(dof_, n);
  for (long i = 0; i < n; ++i) {
    const double t = (i == n - 1) ? T : static_cast<double>(i) * dt;
    out.time[i] = t;
    evaluate(t, out.position.col(i), out.velocity.col(i), out.acceleration.col(i));
  }
  return out;
}

}  // namespace armkit
