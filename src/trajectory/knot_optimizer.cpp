// Knot-time optimisation of the rest spline with NLopt's SLSQP: minimise the duration Σ h_k over
// the segment durations, subject to the exact per-segment limits, with analytic gradients from
// the implicit differentiation of the spline system.

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "spline_core.hpp"

namespace armkit::detail {
namespace {

enum class Kind : unsigned char { kAcceleration, kVelocity, kInterior, kJerk };

// One normalised limit r(h) ≤ 1 of joint j: at knot k (acceleration, velocity) or in segment k
// (interior velocity extremum, jerk).
struct Constraint {
  Kind kind;
  int k, j;
};

struct Problem {
  RestSplineWork& w;
  const MatX& P;
  const TrajectoryLimits& L;
  VecX h0;  // the variables are x = h / h0
  VecX h;
  double inv_total = 1.0;
  std::vector<Constraint> cons;
  MatX G, dM, dV;  // ∂F/∂h_i (N−1 × dof), then dM/dh_i and dV/dh_i (dof × N+1)
  int evaluations = 0;
  bool singular = false;
};

// Velocity at the extremum of segment k's velocity (where its acceleration crosses zero), or
// the end velocity it tends to when the acceleration keeps its sign, so that the value is
// continuous as either end acceleration crosses zero.
double interior(const RestSplineWork& w, const double* h, int j, int k) {
  const double m0 = w.M(j, k), m1 = w.M(j, k + 1);
  if (m0 * m1 < 0.0) return w.V(j, k) + 0.5 * h[k] * m0 * m0 / (m0 - m1);
  return std::abs(m0) > std::abs(m1) ? w.V(j, k + 1) : w.V(j, k);
}

double value(const Problem& p, const Constraint& c) {
  const RestSplineWork& w = p.w;
  const double* h = p.h.data();
  switch (c.kind) {
    case Kind::kAcceleration:
      return std::abs(w.M(c.j, c.k)) / p.L.acceleration[c.j];
    case Kind::kVelocity:
      return std::abs(w.V(c.j, c.k)) / p.L.velocity[c.j];
    case Kind::kInterior:
      return std::abs(interior(w, h, c.j, c.k)) / p.L.velocity[c.j];
    case Kind::kJerk:
      return std::abs(w.M(c.j, c.k + 1) - w.M(c.j, c.k)) / h[c.k] / p.L.jerk[c.j];
  }
  return 0.0;
}

double sign(double x) {
  return x < 0.0 ? -1.0 : 1.0;
}

// d(value)/dh_i from dM = dM/dh_i and dV = dV/dh_i of the current solve.
double derivative(const Problem& p, const Constraint& c, int i) {
  const RestSplineWork& w = p.w;
  const double* h = p.h.data();
  const int j = c.j, k = c.k;
  switch (c.kind) {
    case Kind::kAcceleration:
      return sign(w.M(j, k)) * p.dM(j, k) / p.L.acceleration[j];
    case Kind::kVelocity:
      return sign(w.V(j, k)) * p.dV(j, k) / p.L.velocity[j];
    case Kind::kInterior: {
      const double m0 = w.M(j, k), m1 = w.M(j, k + 1);
      const double s = sign(interior(w, h, j, k)) / p.L.velocity[j];
      if (m0 * m1 < 0.0) {
        const double dm0 = p.dM(j, k), dm1 = p.dM(j, k + 1), e = m0 - m1;
        double d = p.dV(j, k) + 0.5 * h[k] * (2.0 * m0 * dm0 * e - m0 * m0 * (dm0 - dm1)) / (e * e);
        if (i == k) d += 0.5 * m0 * m0 / e;
        return s * d;
      }
      return s * (std::abs(m0) > std::abs(m1) ? p.dV(j, k + 1) : p.dV(j, k));
    }
    case Kind::kJerk: {
      const double dm = w.M(j, k + 1) - w.M(j, k);
      double d = (p.dM(j, k + 1) - p.dM(j, k)) / h[k];
      if (i == k) d -= dm / (h[k] * h[k]);
      return sign(dm) * d / p.L.jerk[j];
    }
  }
  return 0.0;
}

double objective(unsigned n, const double* x, double* grad, void* data) {
  const auto& p = *static_cast<const Problem*>(data);
  double f = 0.0;
  for (unsigned i = 0; i < n; ++i) {
    f += p.h0[i] * x[i];
    if (grad) grad[i] = p.h0[i] * p.inv_total;
  }
  return f * p.inv_total;
}

void constraints(unsigned m, double* result, unsigned n, const double* x, double* grad,
                 void* data) {
  auto& p = *static_cast<Problem*>(data);
  for (unsigned i = 0; i < n; ++i) p.h[i] = p.h0[i] * x[i];
  ++p.evaluations;
  if (!p.w.solve(p.P, p.h.data())) {
    p.singular = true;
    std::fill(result, result + m, 1.0);
    if (grad) std::fill(grad, grad + static_cast<size_t>(m) * n, 0.0);
    return;
  }
  for (unsigned c = 0; c < m; ++c) result[c] = value(p, p.cons[c]) - 1.0;
  if (!grad) return;
  for (unsigned i = 0; i < n; ++i) {
    p.w.sensitivities(p.h.data(), static_cast<int>(i), p.G, p.dM, p.dV);
    for (unsigned c = 0; c < m; ++c)
      grad[static_cast<size_t>(c) * n + i] =
          derivative(p, p.cons[c], static_cast<int>(i)) * p.h0[i];  // chain rule: dh/dx = h0
  }
}

}  // namespace

bool optimize_knot_times(RestSplineWork& w, const MatX& P, VecX& h, const TrajectoryLimits& L,
                         const KnotOptimizerOptions& options, int& evaluations) {
  const int N = w.N;
  Problem p{
      w, P, L, h, h, 1.0 / h.sum(), {}, MatX(N - 1, w.dof), MatX(w.dof, N + 1), MatX(w.dof, N + 1)};
  if (!w.solve(P, h.data())) return false;
  ++evaluations;
  // Limits far from active at the start stay out of the problem: the result is re-checked on
  // every limit (make_feasible) by the caller anyway.
  auto consider = [&](Kind kind, int k, int j) {
    const Constraint c{kind, k, j};
    if (value(p, c) >= options.active_threshold) p.cons.push_back(c);
  };
  for (int j = 0; j < w.dof; ++j) {
    for (int k = 1; k <= N - 1; ++k) {
      consider(Kind::kAcceleration, k, j);
      consider(Kind::kVelocity, k, j);
    }
    for (int k = 0; k < N; ++k) {
      consider(Kind::kInterior, k, j);
      if (L.has_jerk()) consider(Kind::kJerk, k, j);
    }
  }
  if (p.cons.empty()) return false;
  const auto n = static_cast<unsigned>(N);
  const auto m = static_cast<unsigned>(p.cons.size());
  nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, n);
  if (!opt) return false;
  std::vector<double> x(n, 1.0), lb(n, options.min_scale), ub(n, options.max_scale),
      tol(m, options.constraint_tolerance);
  nlopt_set_lower_bounds(opt, lb.data());
  nlopt_set_upper_bounds(opt, ub.data());
  nlopt_set_min_objective(opt, objective, &p);
  nlopt_add_inequality_mconstraint(opt, m, constraints, &p, tol.data());
  nlopt_set_ftol_rel(opt, options.ftol_rel);
  nlopt_set_maxeval(opt, options.max_evaluations);
  double f = 0.0;
  const nlopt_result r = nlopt_optimize(opt, x.data(), &f);
  nlopt_destroy(opt);
  evaluations += p.evaluations;
  if (r < 0 && r != NLOPT_ROUNDOFF_LIMITED) return false;
  if (p.singular) return false;
  for (unsigned i = 0; i < n; ++i) h[i] = p.h0[i] * x[i];
  return std::isfinite(h.sum());
}

}  // namespace armkit::detail
