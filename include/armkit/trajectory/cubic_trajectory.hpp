#pragma once
/// @file
/// A joint-space trajectory made of cubic polynomial segments, θ(τ) = a0 + a1·τ + a2·τ² + a3·τ³
/// with τ = t − t_k the time since the segment's first knot. Every timing method of armkit returns
/// one (the C2 spline, the trapezoidal baseline whose pieces have a3 = 0, the Hermite output of the
/// time-optimal reference). Positions, velocities and accelerations come from the polynomials'
/// analytic derivatives, never from finite differences.

#include <string>
#include <vector>

#include "armkit/core/types.hpp"

namespace armkit {

/// Samples of a trajectory at a fixed rate. Matrices are dof × samples.
struct SampledTrajectory {
  VecX time;          ///< sample times (s), from 0 to the duration inclusive
  MatX position;      ///< rad (or m)
  MatX velocity;      ///< rad/s (or m/s)
  MatX acceleration;  ///< rad/s² (or m/s²)
};

/// A piecewise-cubic trajectory: knot times t_0 = 0 < t_1 < … < t_K (s) and, per segment k and
/// joint j, the coefficients a0..a3 in local time τ ∈ [0, t_{k+1} − t_k]. A trajectory with a
/// single knot and no segment holds one configuration for zero time. Immutable after
/// construction; const members are thread-safe and allocate nothing unless they return a container.
class CubicTrajectory {
 public:
  CubicTrajectory() = default;

  /// `knot_times` has K+1 ≥ 1 entries starting at 0 and strictly increasing (s); `coefficients` is
  /// dof × 4K with column 4k+p holding a_p of segment k (units rad/s^p). With K = 0,
  /// `hold_position` (dof) is the configuration held. `joint_names` is empty or has dof entries.
  /// @throws InvalidArgument on inconsistent sizes, non-finite values or non-increasing times.
  CubicTrajectory(std::vector<std::string> joint_names, VecX knot_times, MatX coefficients,
                  VecX hold_position = VecX());

  /// Joints (rows of every matrix).
  [[nodiscard]] int dof() const { return dof_; }
  /// Number of cubic segments K (0 for a single held configuration).
  [[nodiscard]] int num_segments() const { return static_cast<int>(knot_times_.size()) - 1; }
  /// Number of knots K+1.
  [[nodiscard]] int num_knots() const { return static_cast<int>(knot_times_.size()); }
  /// Total duration t_K (s); 0 for an empty or single-knot trajectory.
  [[nodiscard]] double duration() const;
  /// Knot times (s), K+1 entries.
  [[nodiscard]] const VecX& knot_times() const { return knot_times_; }
  /// dof × 4K coefficient matrix, column 4k+p = a_p of segment k.
  [[nodiscard]] const MatX& coefficients() const { return coefficients_; }
  /// Joint names (may be empty).
  [[nodiscard]] const std::vector<std::string>& joint_names() const { return joint_names_; }
  /// True when the trajectory holds at least one knot.
  [[nodiscard]] bool empty() const { return knot_times_.size() == 0; }

  /// Segment containing time t (s), clamped to [0, K−1]; the last segment owns its end knot.
  /// Binary search, no allocation. Requires num_segments() ≥ 1.
  [[nodiscard]] int segment_at(double t) const;

  /// Position, velocity and acceleration at time t (s); t is clamped to [0, duration]. Each output
  /// must have dof() entries. No allocation.
  void evaluate(double t, Eigen::Ref<VecX> position, Eigen::Ref<VecX> velocity,
                Eigen::Ref<VecX> acceleration) const;
  /// Position at time t (s), clamped; allocates the returned vector.
  [[nodiscard]] VecX position_at(double t) const;
  /// Position at time t (s), clamped, into `position` (dof() entries): the position alone, no
  /// velocity or acceleration, no allocation.
  void position_at(double t, Eigen::Ref<VecX> position) const;

  /// Knot k's position, velocity and acceleration (left limit at the final knot), dof entries.
  [[nodiscard]] VecX knot_position(int k) const;
  [[nodiscard]] VecX knot_velocity(int k) const;
  [[nodiscard]] VecX knot_acceleration(int k) const;

  /// Samples at `rate_hz` (> 0) from 0 to the duration; the final sample is at the duration
  /// exactly. @throws InvalidArgument for a non-positive or non-finite rate.
  [[nodiscard]] SampledTrajectory sample(double rate_hz) const;

 private:
  void eval_segment(int k, double tau, Eigen::Ref<VecX> q, Eigen::Ref<VecX> qd,
                    Eigen::Ref<VecX> qdd) const;

  int dof_ = 0;
  std::vector<std::string> joint_names_;
  VecX knot_times_;
  MatX coefficients_;
  VecX hold_;  // configuration of a single-knot trajectory
};

}  // namespace armkit
