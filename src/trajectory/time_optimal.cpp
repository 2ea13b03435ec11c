#include "armkit/trajectory/time_optimal.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <span>
#include <string>

#include "armkit/core/error.hpp"
#include "armkit/trajectory/spline_timing.hpp"

namespace armkit {

namespace {

// One grid point's constraints on (x, u) = (ṡ², s̈), as bounds on u affine in x plus a direct
// bound on x. lower: u ≥ α·x + β; upper: u ≤ α·x + β.
struct Line {
  double alpha, beta;
};
struct PointConstraints {
  std::vector<Line> lower, upper;
  double x_max = std::numeric_limits<double>::infinity();
  void clear() {
    lower.clear();
    upper.clear();
    x_max = std::numeric_limits<double>::infinity();
  }
};

void build_constraints(const VecX& dq, const VecX& ddq, const TrajectoryLimits& L,
                       PointConstraints& pc) {
  pc.clear();
  const double scale = std::max(1e-300, dq.cwiseAbs().maxCoeff());
  for (Eigen::Index j = 0; j < dq.size(); ++j) {
    const double a = L.acceleration[j], v = L.velocity[j];
    const double d1 = dq[j], d2 = ddq[j];
    if (std::abs(d1) <= 1e-14 * scale) {  // this joint is at a turning point: only q''·x counts
      if (d2 != 0.0) pc.x_max = std::min(pc.x_max, a / std::abs(d2));
      continue;
    }
    pc.x_max = std::min(pc.x_max, (v * v) / (d1 * d1));
    const Line hi{-d2 / d1, a / d1}, lo{-d2 / d1, -a / d1};
    if (d1 > 0.0) {
      pc.upper.push_back(hi);
      pc.lower.push_back(lo);
    } else {
      pc.upper.push_back(lo);
      pc.lower.push_back(hi);
    }
  }
}

double eval_max(const std::vector<Line>& ls, double x) {
  double m = -std::numeric_limits<double>::infinity();
  for (const Line& l : ls) m = std::max(m, l.alpha * x + l.beta);
  return m;
}
double eval_min(const std::vector<Line>& ls, double x) {
  double m = std::numeric_limits<double>::infinity();
  for (const Line& l : ls) m = std::min(m, l.alpha * x + l.beta);
  return m;
}
bool feasible_at(const PointConstraints& pc, double x) {
  const double lo = eval_max(pc.lower, x), hi = eval_min(pc.upper, x);
  return lo <= hi + 1e-12 * (1.0 + std::abs(hi) + std::abs(lo));
}

// Largest x in [0, x_max] for which some u satisfies every bound (a 2-variable LP: the optimum is
// x_max or the crossing of a lower and an upper bound line).
double max_feasible_x(const PointConstraints& pc) {
  double best = 0.0;
  if (std::isfinite(pc.x_max) && feasible_at(pc, pc.x_max)) return pc.x_max;
  for (const Line& lo : pc.lower)
    for (const Line& up : pc.upper) {
      const double den = lo.alpha - up.alpha;
      if (den == 0.0) continue;
      const double x = (up.beta - lo.beta) / den;
      if (!(x > best) || x > pc.x_max) continue;
      if (feasible_at(pc, x)) best = x;
    }
  return best;
}

// Discretisation of one grid interval [s_i, s_{i+1}] in (x, y) = (ṡ_i², ṡ_{i+1}²): s̈ = (y − x) /
// (2Δ) is constant on it (so ṡ² is linear in s and the duration Σ 2Δ/(ṡ_i + ṡ_{i+1}) is exact), and
// each joint's acceleration q''·ṡ² + q'·s̈ is bounded
//  - at the interval's midpoint (q', q'' there, ṡ² = (x + y)/2): second order, used when the
//    joint's q' keeps its sign over the interval, |q'_m| ≥ Δ·|q''_m|;
//  - otherwise (the joint turns round inside the interval: a zero-inertia point) at both ends with
//    the same s̈, which stops s̈ from growing without bound where q' vanishes (bounding it at the
//    start only, as before, let the grid profile jump and made it grid-dependent by up to 30 %).
// All rows are multiplied through by 2Δ, so no coefficient blows up where q' vanishes.
// Rows p·x + q·y ≤ c.
struct Row {
  double p, q, c;
};

struct IntervalDerivs {
  const double *d1a, *d2a, *d1m, *d2m, *d1b, *d2b;  // at the start, the middle and the end
  int dof;
};

// The rows into out (at most 4 per joint); returns how many.
int interval_rows(const IntervalDerivs& D, const TrajectoryLimits& L, double ds, Row* out) {
  const double h = 2.0 * ds;
  Row* const begin = out;
  const auto both = [&out](double p, double q, double c) {
    *out++ = {p, q, c};
    *out++ = {-p, -q, c};
  };
  for (int j = 0; j < D.dof; ++j) {
    const double c = h * L.acceleration[j];
    if (std::abs(D.d1m[j]) >= ds * std::abs(D.d2m[j])) {
      // midpoint: ds·q''_m·(x + y) + q'_m·(y − x)
      both(ds * D.d2m[j] - D.d1m[j], ds * D.d2m[j] + D.d1m[j], c);
      continue;
    }
    // at s_i:     (h·q''_i − q'_i)·x + q'_i·y
    both(h * D.d2a[j] - D.d1a[j], D.d1a[j], c);
    // at s_{i+1}: −q'_{i+1}·x + (h·q''_{i+1} + q'_{i+1})·y
    both(-D.d1b[j], h * D.d2b[j] + D.d1b[j], c);
  }
  return static_cast<int>(out - begin);
}

double velocity_bound(const Eigen::Ref<const VecX>& d1, const TrajectoryLimits& L) {
  double x = std::numeric_limits<double>::infinity();
  for (Eigen::Index j = 0; j < d1.size(); ++j)
    if (d1[j] != 0.0) x = std::min(x, (L.velocity[j] * L.velocity[j]) / (d1[j] * d1[j]));
  return x;
}

// The interval [lo, hi] of y ∈ [0, ymax] allowed by the rows at a given x, with the slopes
// d lo/dx and d hi/dx of the active bounds. Rows with q = 0 only test x.
struct YRange {
  double lo, hi, dlo, dhi;
  bool x_ok;
};
YRange y_range(std::span<const Row> rows, double x, double ymax) {
  YRange r{0.0, ymax, 0.0, 0.0, true};
  for (const Row& w : rows) {
    if (w.q == 0.0) {
      if (w.p * x > w.c) r.x_ok = false;
      continue;
    }
    const double b = (w.c - w.p * x) / w.q, slope = -w.p / w.q;
    if (w.q > 0.0) {
      if (b < r.hi) {
        r.hi = b;
        r.dhi = slope;
      }
    } else if (b > r.lo) {
      r.lo = b;
      r.dlo = slope;
    }
  }
  return r;
}

// Largest x ∈ [0, xmax] with a feasible y ∈ [0, ymax]. hi(x) − lo(x) is concave and ≥ 0 at x = 0
// (x = y = 0 satisfies every row), so Newton's method from the right lands on its root in finitely
// many steps (one linear piece per step).
double max_feasible_x(std::span<const Row> rows, double xmax, double ymax) {
  // A first bound: every row with p > 0 at its most favourable y.
  double x = xmax;
  for (const Row& w : rows)
    if (w.p > 0.0) x = std::min(x, (w.c - (w.q < 0.0 ? w.q * ymax : 0.0)) / w.p);
  x = std::max(0.0, x);
  const auto feasible = [&](double xt, YRange& r) {
    r = y_range(rows, xt, ymax);
    return r.x_ok && r.hi - r.lo >= -1e-13 * (std::abs(r.hi) + std::abs(r.lo));
  };
  YRange r{};
  for (int it = 0; it < 100 && x > 0.0; ++it) {
    if (feasible(x, r)) return x;
    const double g = r.hi - r.lo, slope = r.dhi - r.dlo;
    const double next = x - g / slope;
    if (!r.x_ok || !(slope < 0.0) || !std::isfinite(next) || !(next < x) || !(next > 0.0)) break;
    x = next;
  }
  if (!(x > 0.0)) return 0.0;
  // Rounding stalled Newton: bisect between 0 (always feasible) and x.
  double lo = 0.0, hi = x;
  for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (feasible(mid, r) ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

// From ṡ² at the grid points to ṡ, the time stamps and the duration: Δt = 2Δs / (ṡ_i + ṡ_{i+1}).
// A zero speed inside the path (both ends of an interval at rest) makes the profile infeasible.
static void integrate_times(const VecX& x, TimeOptimalResult& out) {
  const int G = static_cast<int>(x.size());
  out.feasible = true;
  out.time[0] = 0.0;
  for (int i = 0; i < G; ++i) out.sdot[i] = std::sqrt(std::max(0.0, x[i]));
  for (int i = 0; i + 1 < G; ++i) {
    const double v = out.sdot[i] + out.sdot[i + 1];
    if (!(v > 0.0)) {
      out.feasible = false;
      out.duration = std::numeric_limits<double>::infinity();
      out.time.tail(G - 1 - i).setConstant(out.duration);
      return;
    }
    out.time[i + 1] = out.time[i] + 2.0 * (out.s[i + 1] - out.s[i]) / v;
  }
  out.duration = out.time[G - 1];
}

double rest_to_rest_time(double distance, double velocity, double acceleration) {
  if (!(velocity > 0.0) || !(acceleration > 0.0) || !std::isfinite(velocity) ||
      !std::isfinite(acceleration) || !std::isfinite(distance))
    throw InvalidArgument(
        "rest_to_rest_time: expected finite limits > 0 and a finite distance, "
        "found v = " +
        std::to_string(velocity) + ", a = " + std::to_string(acceleration) +
        ", d = " + std::to_string(distance));
  const double d = std::abs(distance);
  if (d <= velocity * velocity / acceleration) return 2.0 * std::sqrt(d / acceleration);
  return d / velocity + velocity / acceleration;
}

// Input is validated by time_optimal_profile, the only caller.
static TimeOptimalResult profile_collocation(const CubicTrajectory& path, const TrajectoryLimits& L,
                                             const TimeOptimalSettings& settings) {
  const int G = settings.grid_points;
  const int d = path.dof();
  const double S = path.duration();
  const double ds = S / (G - 1);
  TimeOptimalResult out;
  out.s.resize(G);
  out.sdot.resize(G);
  out.time.resize(G);
  MatX dq(d, G), ddq(d, G);
  VecX q(d);
  for (int i = 0; i < G; ++i) {
    out.s[i] = (i == G - 1) ? S : ds * i;
    path.evaluate(out.s[i], q, dq.col(i), ddq.col(i));
  }
  // Backward pass: K_i = [0, Ku_i] is the set of ṡ² at point i from which rest at the end is
  // reachable (0 is always inside: standing still is allowed).
  VecX Ku(G);
  Ku[G - 1] = 0.0;
  PointConstraints pc;
  const double inv2ds = 1.0 / (2.0 * ds);
  for (int i = G - 2; i >= 0; --i) {
    build_constraints(dq.col(i), ddq.col(i), L, pc);
    pc.upper.push_back({-inv2ds, Ku[i + 1] * inv2ds});  // x + 2Δu ≤ Ku_{i+1}
    pc.lower.push_back({-inv2ds, 0.0});                 // x + 2Δu ≥ 0
    Ku[i] = max_feasible_x(pc);
  }
  // Forward pass: from rest, the largest admissible s̈ that stays controllable.
  VecX x(G);
  x[0] = 0.0;
  for (int i = 0; i + 1 < G; ++i) {
    build_constraints(dq.col(i), ddq.col(i), L, pc);
    const double xi = std::min(x[i], Ku[i]);
    double u = std::min(eval_min(pc.upper, xi), (Ku[i + 1] - xi) * inv2ds);
    if (!std::isfinite(u)) u = (Ku[i + 1] - xi) * inv2ds;
    x[i + 1] = std::clamp(xi + 2.0 * ds * u, 0.0, Ku[i + 1]);
  }
  integrate_times(x, out);
  return out;
}

namespace {

// The grid: uniform in the path parameter, or (knot_aligned) every knot of the path plus points
// spread over the segments in proportion to their length, each segment getting at least one
// interval, so that no grid interval straddles a knot (where q'' may jump) and short segments are
// resolved. Then the grid has max(grid_points, knots) points, about.
VecX make_grid(const CubicTrajectory& path, const TimeOptimalSettings& settings) {
  const int G = settings.grid_points;
  const double S = path.duration();
  if (!settings.knot_aligned || path.num_segments() < 2) {
    VecX g(G);
    for (int i = 0; i < G; ++i) g[i] = (i == G - 1) ? S : S * i / (G - 1);
    return g;
  }
  const VecX& t = path.knot_times();
  const int K = path.num_segments();
  std::vector<double> g{0.0};
  g.reserve(static_cast<size_t>(std::max(G, K + 1)) + static_cast<size_t>(K));
  const double per = std::max(0, G - 1 - K) / S;  // extra intervals per unit of s
  for (int k = 0; k < K; ++k) {
    const double h = t[k + 1] - t[k];
    const int n = 1 + static_cast<int>(std::lround(per * h));
    for (int m = 1; m < n; ++m) g.push_back(t[k] + h * m / n);
    g.push_back(k + 1 == K ? S : t[k + 1]);
  }
  return Eigen::Map<const VecX>(g.data(), static_cast<Eigen::Index>(g.size()));
}

TimeOptimalResult profile_interpolation(const CubicTrajectory& path, const TrajectoryLimits& L,
                                        const TimeOptimalSettings& settings) {
  const int d = path.dof();
  const VecX grid = make_grid(path, settings);
  const int G = static_cast<int>(grid.size());
  TimeOptimalResult out;
  out.s = grid;
  out.sdot.resize(G);
  out.time.resize(G);
  // Per interval, q' and q'' at its start, middle and end from the polynomial of the segment that
  // holds it (one-sided at knots, where q'' may jump).
  const int n = G - 1;
  MatX dA(d, n), ddA(d, n), dM(d, n), ddM(d, n), dB(d, n), ddB(d, n);
  const MatX& C = path.coefficients();
  const VecX& kt = path.knot_times();
  for (int i = 0; i < n; ++i) {
    const int k = path.segment_at(0.5 * (out.s[i] + out.s[i + 1]));
    const auto c = 4 * static_cast<Eigen::Index>(k);
    const double taus[3] = {out.s[i] - kt[k], 0.5 * (out.s[i] + out.s[i + 1]) - kt[k],
                            out.s[i + 1] - kt[k]};
    MatX* d1s[3] = {&dA, &dM, &dB};
    MatX* d2s[3] = {&ddA, &ddM, &ddB};
    for (int e = 0; e < 3; ++e) {
      const double t = taus[e];
      d1s[e]->col(i) = C.col(c + 1) + 2.0 * t * C.col(c + 2) + 3.0 * t * t * C.col(c + 3);
      d2s[e]->col(i) = 2.0 * C.col(c + 2) + 6.0 * t * C.col(c + 3);
    }
  }
  // Interval i's derivatives, read in place from the columns above.
  const auto derivs = [&](int i) {
    return IntervalDerivs{dA.col(i).data(),
                          ddA.col(i).data(),
                          dM.col(i).data(),
                          ddM.col(i).data(),
                          dB.col(i).data(),
                          ddB.col(i).data(),
                          d};
  };

  // Rest at an end is q'·ṡ = 0: ṡ = 0, unless the path itself is at rest there (q' = 0, as for
  // the rest splines and the trapezoids), where any ṡ with |q''|·ṡ² within the acceleration
  // limits will do. Forcing ṡ = 0 there anyway costs O(Δs) of time (the first-order error that
  // dominated the grid change on the trapezoids).
  const double path_speed = std::max(dA.cwiseAbs().maxCoeff(), dB.cwiseAbs().maxCoeff());
  const auto end_bound = [&](const auto& d1, const auto& d2) {
    if (!(d1.cwiseAbs().maxCoeff() <= 1e-12 * path_speed)) return 0.0;
    double x = std::numeric_limits<double>::max();
    for (Eigen::Index j = 0; j < d; ++j)
      if (d2[j] != 0.0) x = std::min(x, L.acceleration[j] / std::abs(d2[j]));
    return x;
  };
  // Backward pass: K_i = [0, Ku_i] of ṡ_i² from which rest at the end is reachable.
  VecX Ku(G);
  Ku[G - 1] = end_bound(dB.col(n - 1), ddB.col(n - 1));
  // Every interval's rows, kept from the backward pass for the forward one: at most 4 per joint
  // each, interval i's from stored[i · 4d], count[i] of them.
  const size_t per = 4 * static_cast<size_t>(d);
  const std::unique_ptr<Row[]> stored(new Row[per * static_cast<size_t>(n)]);  // not zeroed
  std::vector<int> count(static_cast<size_t>(n));
  const auto interval = [&](int i) {
    return std::span<const Row>(stored.get() + per * static_cast<size_t>(i),
                                static_cast<size_t>(count[static_cast<size_t>(i)]));
  };
  for (int i = G - 2; i >= 0; --i) {
    count[static_cast<size_t>(i)] = interval_rows(derivs(i), L, out.s[i + 1] - out.s[i],
                                                  stored.get() + per * static_cast<size_t>(i));
    Ku[i] = max_feasible_x(interval(i), velocity_bound(dA.col(i), L), Ku[i + 1]);
  }
  // Forward pass: from rest, the largest next ṡ² that stays controllable.
  VecX x(G);
  x[0] = std::min(end_bound(dA.col(0), ddA.col(0)), Ku[0]);
  for (int i = 0; i + 1 < G; ++i) {
    const double xi = std::min(x[i], Ku[i]);
    x[i] = xi;
    const YRange r = y_range(interval(i), xi, Ku[i + 1]);
    x[i + 1] = std::clamp(r.hi, 0.0, Ku[i + 1]);
  }
  integrate_times(x, out);
  return out;
}

}  // namespace

TimeOptimalResult time_optimal_profile(const CubicTrajectory& path, const TrajectoryLimits& L,
                                       const TimeOptimalSettings& settings) {
  if (path.num_segments() < 1)
    throw InvalidArgument("time_optimal_profile: the path has no segment");
  if (path.dof() != L.dof() || L.acceleration.size() != L.dof())
    throw InvalidArgument("time_optimal_profile: the path has " + std::to_string(path.dof()) +
                          " joints, the limits " + std::to_string(L.dof()));
  if (settings.grid_points < 2)
    throw InvalidArgument("time_optimal_profile: expected at least 2 grid points, found " +
                          std::to_string(settings.grid_points));
  return settings.discretization == TimeOptimalDiscretization::kCollocation
             ? profile_collocation(path, L, settings)
             : profile_interpolation(path, L, settings);
}

GridConvergence time_optimal_convergence(const CubicTrajectory& path, const TrajectoryLimits& L,
                                         int grid_points) {
  GridConvergence c;
  c.duration = time_optimal_profile(path, L, {grid_points}).duration;
  c.duration_fine = time_optimal_profile(path, L, {2 * grid_points}).duration;
  c.relative_change = std::abs(c.duration - c.duration_fine) / c.duration_fine;
  return c;
}

TimingResult TimeOptimalParameterizer::do_compute(const MatX& P, const TrajectoryLimits& L) const {
  TimingResult res;
  // The geometric path: the chord-length rest spline through the waypoints.
  TimingResult chord = NaiveSplineTimeParameterizer(KnotSpacing::kChordLength).compute(P, L);
  if (!chord.ok()) {
    res.diagnostics.message = "could not build the geometric path: " + chord.diagnostics.message;
    return res;
  }
  const CubicTrajectory& path = chord.trajectory;
  const TimeOptimalResult prof = time_optimal_profile(path, L, settings_);
  if (!prof.feasible) {
    res.diagnostics.message = "no rest-to-rest profile on the grid";
    return res;
  }
  // C1 cubic Hermite between grid points through (q, q'·ṡ).
  const int G = static_cast<int>(prof.s.size()), d = path.dof();
  MatX Qp(d, G), Vp(d, G);
  VecX q(d), dq(d), ddq(d);
  for (int i = 0; i < G; ++i) {
    path.evaluate(prof.s[i], q, dq, ddq);
    Qp.col(i) = q;
    Vp.col(i) = dq * prof.sdot[i];
  }
  std::vector<double> t{0.0};
  std::vector<int> keep;
  for (int i = 1; i < G; ++i)
    if (prof.time[i] > t.back()) {
      t.push_back(prof.time[i]);
      keep.push_back(i);
    }
  MatX c(d, 4 * static_cast<Eigen::Index>(keep.size()));
  int prev = 0;
  for (size_t k = 0; k < keep.size(); ++k) {
    const int i = keep[k];
    const double h = t[k + 1] - t[k];
    const auto col = 4 * static_cast<Eigen::Index>(k);
    const VecX dqs = (Qp.col(i) - Qp.col(prev)) / h;
    c.col(col) = Qp.col(prev);
    c.col(col + 1) = Vp.col(prev);
    c.col(col + 2) = (3.0 * dqs - 2.0 * Vp.col(prev) - Vp.col(i)) / h;
    c.col(col + 3) = (-2.0 * dqs + Vp.col(prev) + Vp.col(i)) / (h * h);
    prev = i;
  }
  res.trajectory = CubicTrajectory(
      L.joint_names, Eigen::Map<const VecX>(t.data(), static_cast<Eigen::Index>(t.size())), c);
  res.status = TimingStatus::kSuccess;
  res.diagnostics.iterations = 2;
  res.diagnostics.evaluations = G;
  res.diagnostics.message = "C1 Hermite through the grid profile; may exceed limits between points";
  return res;
}

}  // namespace armkit
