#pragma once
// Private core of the spline timing methods: the rest-to-rest C2 spline solve into preallocated
// buffers, its exact limit ratios, and the time scale that makes it feasible.

#include <algorithm>
#include <vector>

#include "armkit/core/types.hpp"
#include "armkit/trajectory/cubic_trajectory.hpp"
#include "armkit/trajectory/time_parameterization.hpp"

namespace armkit::detail {

// Buffers for the rest spline through n waypoints: N = n + 1 segments, N + 1 knots. Sized once;
// solve() allocates nothing.
class RestSplineWork {
 public:
  RestSplineWork(int dof, int num_waypoints);
  // Solves for segment durations h (N entries, > 0) through P (dof × n). Fills Q (knot positions),
  // M (knot accelerations), V (knot velocities), all dof × (N+1). Returns false if the linear
  // system is singular (Q, M and V are then unspecified until the next solve that succeeds).
  bool solve(const MatX& P, const double* h);
  // Largest |v|/v_max, |a|/a_max, |jerk|/j_max over all segments (exact per segment).
  struct Ratios {
    double velocity = 0.0, acceleration = 0.0, jerk = 0.0;
  };
  [[nodiscard]] Ratios ratios(const double* h, const TrajectoryLimits& limits) const;
  // Builds the trajectory from the last solve.
  [[nodiscard]] CubicTrajectory trajectory(const double* h,
                                           const std::vector<std::string>& names) const;

  // Applies the inverse of the last solve's system matrix (factored) to B ((N−1) × any, in
  // place): the sensitivities of the knot accelerations M_1 … M_{N−1} use it.
  void apply_inverse(MatX& B) const;
  // Derivatives of the last solve's knot accelerations and velocities with respect to the
  // segment duration h_i (h: the durations of that solve): dM, dV (dof × N+1) are resized and
  // filled; G ((N−1) × dof) is a work buffer.
  void sensitivities(const double* h, int i, MatX& G, MatX& dM, MatX& dV) const;
  // The same derivatives, solved on the rows of knots i − width … i + width + 1 only (the
  // inverse of the spline system decays geometrically away from the diagonal, ≈ 0.27 per knot
  // for even durations): the columns first … last of dM and dV (dof × N+1, sized by the caller)
  // are filled, the others are left untouched. O(width · dof) instead of O(N · dof).
  void local_sensitivities(const double* h, int i, int width, MatX& dM, MatX& dV, int& first,
                           int& last) const;

  int dof, n, N;
  MatX Q, M, V;

 private:
  bool factor();

  std::vector<double> diag_, sub_, sup_, du2_;
  std::vector<unsigned char> pivot_;
  std::vector<double> a_diag_, a_sub_, a_sup_;  // the system matrix before factoring
  // Window solve of local_sensitivities: factors of its rows, the two rows of ∂F/∂h_i (in w_B_)
  // and the window's solutions for their two unit vectors (w_x_, interleaved).
  mutable std::vector<double> w_diag_, w_sub_, w_sup_, w_du2_, w_x_;
  mutable std::vector<unsigned char> w_pivot_;
  mutable MatX w_B_;
};

// Time scale λ ≥ 0 that brings ratios to ≤ 1: max(r_v, sqrt(r_a), cbrt(r_j)).
double feasibility_scale(const RestSplineWork::Ratios& r);

// The velocity of the cubic with end velocity v0, end accelerations m0, m1 over h at its interior
// extremum, clamped to the segment (equals an end velocity when there is none inside).
// (Inline: the timing methods call it once per joint and segment in their inner loops.)
inline double interior_velocity(double v0, double m0, double m1, double h) {
  // a(τ) = m0 + (m1 − m0)·τ/h vanishes at τ* = h·m0 / (m0 − m1).
  const double dm = m0 - m1;
  double tau = 0.0;
  if (dm != 0.0) tau = std::clamp(h * m0 / dm, 0.0, h);
  return v0 + m0 * tau - 0.5 * (m0 - m1) / h * tau * tau;
}

// Settings of optimize_knot_times.
struct KnotOptimizerOptions {
  int max_evaluations = 60;                  // spline solves (with their gradients)
  double ftol_rel = 1e-7;                    // relative change of the duration that stops it
  double constraint_tolerance = 1e-9;        // of the normalised limits
  double active_threshold = 0.3;             // limits below this ratio at the start are left out
  double min_scale = 1e-3, max_scale = 1e3;  // bounds of each duration relative to the start
};

// Minimises the duration Σ h over the segment durations of the spline through P with NLopt's
// SLSQP, subject to the exact limits of every segment (velocity at the knots and at the interior
// extremum, acceleration at the knots, jerk), with analytic gradients. h (feasible) is replaced
// by the optimiser's result, which is close to feasible but not checked: the caller scales it
// to feasibility and keeps it only if shorter. Returns false (h unchanged) when NLopt fails.
bool optimize_knot_times(RestSplineWork& w, const MatX& P, VecX& h, const TrajectoryLimits& L,
                         const KnotOptimizerOptions& options, int& evaluations);

// Settings of interior_point_knot_times.
struct InteriorPointOptions {
  int max_evaluations = 8;      // trial points (one solve per step, a retaken step again)
  int window = 2;               // knots on each side of a duration whose sensitivities count
  double row_threshold = 0.5;   // rows below this ratio stay out of the Newton system …
  double join_threshold = 0.9;  // … until a step takes one of them above this ratio
  double mu_start = 1e-2;       // first barrier weight, relative to the starting gap
  double mu_end = 1e-8;         // stop when the gap (slack · multiplier) per row is below this
  double mu_factor = 0.1;       // barrier weight of the next step: this times the current gap
  double max_step = 1.0;        // largest change of log(h) per step
};

// Minimises Σ h over y = log(h) with a primal-dual interior-point method: the rows r_c(h) ≤ 1 are
// the exact per-segment limits of optimize_knot_times; each step solves
// (diag(h)/T + Jᵀ·(z/s)·J)·dy = −∇, banded because J is built from the local sensitivities
// (`window` knots each side of a duration), so a step costs O(N·window² + rows·window²) where
// SLSQP's dense subproblem costs O(N²·rows). Rows start in the system when above
// `row_threshold` and join it when a step takes them above `join_threshold` (the step is then
// taken again). Iterates may leave the limits; each one, scaled uniformly to feasibility, is a
// candidate and the shortest replaces h (feasible on entry). Returns false (h unchanged) when no
// candidate is shorter than h.
bool interior_point_knot_times(RestSplineWork& w, const MatX& P, VecX& h, const TrajectoryLimits& L,
                               const InteriorPointOptions& options, int& evaluations);

}  // namespace armkit::detail
