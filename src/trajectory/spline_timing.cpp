#include "armkit/trajectory/spline_timing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "armkit/core/error.hpp"
#include "armkit/trajectory/time_optimal.hpp"
#include "spline_core.hpp"

namespace armkit {

using detail::RestSplineWork;

namespace {

// Waypoint-segment durations T (n − 1) → knot-segment durations h (n + 1): the first and the last
// waypoint segments are split at the extra knots (a single segment is split in three).
VecX split_durations(const VecX& T) {
  const Eigen::Index s = T.size();
  VecX h(s + 2);
  if (s == 1) {
    h.setConstant(T[0] / 3.0);
    return h;
  }
  h[0] = h[1] = 0.5 * T[0];
  for (Eigen::Index i = 1; i + 1 < s; ++i) h[i + 1] = T[i];
  h[s] = h[s + 1] = 0.5 * T[s - 1];
  return h;
}

// Per-segment lower bound on a rest-to-rest move of each joint (s).
VecX segment_bounds(const MatX& P, const TrajectoryLimits& L) {
  VecX T(P.cols() - 1);
  for (Eigen::Index i = 0; i + 1 < P.cols(); ++i) {
    double t = 0.0;
    for (int j = 0; j < L.dof(); ++j) {
      const double d = std::abs(P(j, i + 1) - P(j, i));
      t = std::max({t, d / L.velocity[j], 2.0 * std::sqrt(d / L.acceleration[j])});
      if (L.has_jerk()) t = std::max(t, 2.0 * std::cbrt(2.0 * d / L.jerk[j]));
    }
    T[i] = t > 0.0 ? t : std::numeric_limits<double>::min() * 1e10;
  }
  return T;
}

// Scales h until the solved spline is within the limits (ratio ≤ 1 − 1e−12). Returns the total
// scale applied, or a negative number when the spline cannot be solved; `checked` (optional) is
// set when the spline of the returned h was tested within the limits (not after the last pass).
double make_feasible(RestSplineWork& w, const MatX& P, VecX& h, const TrajectoryLimits& L,
                     bool* checked = nullptr) {
  double total = 1.0;
  if (checked) *checked = false;
  for (int pass = 0; pass < 8; ++pass) {
    if (!w.solve(P, h.data())) return -1.0;
    const double s = detail::feasibility_scale(w.ratios(h.data(), L));
    if (s <= 1.0 - 1e-13) {
      if (checked) *checked = true;
      return total;
    }
    if (!(s > 0.0) || !std::isfinite(s)) return -1.0;
    const double f = s * (1.0 + 1e-12);
    h *= f;
    total *= f;
  }
  return w.solve(P, h.data()) ? total : -1.0;
}

// Waypoint-segment times of a knot-duration vector (inverse of split_durations' grouping).
VecX waypoint_times(const VecX& h, Eigen::Index num_waypoints) {
  VecX t(num_waypoints);
  t[0] = 0.0;
  const Eigen::Index s = num_waypoints - 1;
  if (s == 1) {
    t[1] = h.sum();
    return t;
  }
  t[1] = h[0] + h[1];
  for (Eigen::Index i = 1; i + 1 < s; ++i) t[i + 1] = t[i] + h[i + 1];
  t[s] = t[s - 1] + h[s] + h[s + 1];
  return t;
}

// Most grid points of the profile that re-times the raw curve (12 per knot up to this). On the
// benchmark's random mega6 paths 300 instead of 600 points gives the same total duration (the
// curve it re-times is densified and optimised afterwards) and the longest paths 5 % fewer
// instructions.
constexpr int kRetimeProfileMaxPoints = 300;

// Initial knot times from the time-optimal profile of the current curve: knot k, at path parameter
// t_k, gets the profile's time there. Then scaled to feasibility; kept only if shorter.
void retime_from_profile(RestSplineWork& w, const MatX& P, VecX& h, const TrajectoryLimits& L) {
  const CubicTrajectory path = w.trajectory(h.data(), {});
  const int grid = std::clamp(12 * static_cast<int>(h.size()), 100, kRetimeProfileMaxPoints);
  const TimeOptimalResult pr =
      time_optimal_profile(path, L, {grid, TimeOptimalDiscretization::kInterpolation, false});
  if (!pr.feasible) return;
  const double ds = pr.s[1] - pr.s[0];
  auto time_at = [&](double s) {
    const int i = std::clamp(static_cast<int>(s / ds), 0, grid - 2);
    const double u = std::clamp((s - pr.s[i]) / ds, 0.0, 1.0);
    return pr.time[i] + u * (pr.time[i + 1] - pr.time[i]);
  };
  VecX h2(h.size());
  double prev = 0.0, tk = 0.0;
  for (Eigen::Index k = 0; k < h.size(); ++k) {
    tk += h[k];
    const double t = (k + 1 == h.size()) ? pr.duration : time_at(tk);
    h2[k] = t - prev;
    if (!(h2[k] > 1e-9 * pr.duration)) return;
    prev = t;
  }
  bool checked = false;
  if (make_feasible(w, P, h2, L, &checked) > 0.0 && h2.sum() < h.sum()) {
    h = h2;
    if (checked) return;  // the work holds h2's spline, tested within the limits
  }
  make_feasible(w, P, h, L);
}

// Lookup in a time-optimal profile (constant s̈ between grid points, so both maps are exact).
struct ProfileMap {
  const TimeOptimalResult& p;
  // Profile time at path parameter s.
  [[nodiscard]] double time_at(double s) const {
    const Eigen::Index G = p.s.size();
    const double ds = p.s[1] - p.s[0];
    const Eigen::Index i = std::clamp<Eigen::Index>(static_cast<Eigen::Index>(s / ds), 0, G - 2);
    const double x = std::clamp(s - p.s[i], 0.0, p.s[i + 1] - p.s[i]);
    const double v0 = p.sdot[i], v1 = p.sdot[i + 1];
    const double sdd = (v1 * v1 - v0 * v0) / (2.0 * (p.s[i + 1] - p.s[i]));
    const double den = v0 + std::sqrt(std::max(0.0, v0 * v0 + 2.0 * sdd * x));
    return p.time[i] + (den > 0.0 ? 2.0 * x / den : 0.0);
  }
  // Path parameter at profile time t.
  [[nodiscard]] double s_at(double t) const {
    const double* b = p.time.data();
    const Eigen::Index G = p.time.size();
    const Eigen::Index i = std::clamp<Eigen::Index>(
        static_cast<Eigen::Index>(std::upper_bound(b, b + G, t) - b) - 1, 0, G - 2);
    const double dt = p.time[i + 1] - p.time[i];
    const double tau = std::clamp(t - p.time[i], 0.0, dt);
    const double v0 = p.sdot[i], v1 = p.sdot[i + 1];
    const double sdd = dt > 0.0 ? (v1 - v0) / dt : 0.0;
    return std::clamp(p.s[i] + v0 * tau + 0.5 * sdd * tau * tau, p.s[i], p.s[i + 1]);
  }
};

// Time scale each segment needs to just saturate its own limits: the largest over joints of the
// velocity ratio (ends and interior extremum), the square root of the acceleration ratio at its
// two knots and the cube root of the jerk ratio. 1 = saturated, < 1 = slack, > 1 = violated.
// inv_v, inv_a: 1 / the velocity and acceleration limits. Returns the largest, which equals
// detail::feasibility_scale(w.ratios(h, L)) (the same maxima, grouped by segment).
double segment_scales(const RestSplineWork& w, const double* h, const TrajectoryLimits& L,
                      const VecX& inv_v, const VecX& inv_a, VecX& s) {
  const bool jerk = L.has_jerk();
  double all = 0.0;
  for (int k = 0; k < w.N; ++k) {
    double rv = 0.0, ra = 0.0, rj = 0.0;
    for (int j = 0; j < w.dof; ++j) {
      const double iv = inv_v[j], ia = inv_a[j];
      const double m0 = w.M(j, k), m1 = w.M(j, k + 1);
      rv = std::max({rv, std::abs(w.V(j, k)) * iv, std::abs(w.V(j, k + 1)) * iv,
                     std::abs(detail::interior_velocity(w.V(j, k), m0, m1, h[k])) * iv});
      ra = std::max({ra, std::abs(m0) * ia, std::abs(m1) * ia});
      if (jerk) rj = std::max(rj, std::abs(m1 - m0) / h[k] / L.jerk[j]);
    }
    s[k] = std::max({rv, std::sqrt(ra), std::cbrt(rj)});
    all = std::max(all, s[k]);
  }
  return all;
}

// Local re-timing: every segment is stretched or shrunk by (its own needed scale)^α, so that in
// the end each one saturates some limit (a necessary condition of time-optimality). Each iterate,
// scaled uniformly to feasibility, is a valid answer; the shortest is returned in h (feasible).
// Returns false when the spline cannot be solved.
bool local_retime(RestSplineWork& w, const MatX& P, VecX& h, const TrajectoryLimits& L,
                  int iterations, int& evaluations) {
  // Damping of the local update, and the range of one step's factor: found by measurement on the
  // benchmark's random sets (larger steps oscillate through the spline's global coupling).
  constexpr double kAlpha = 0.6;
  VecX s(h.size()), best = h;
  const VecX inv_v = L.velocity.cwiseInverse(), inv_a = L.acceleration.cwiseInverse();
  double best_T = std::numeric_limits<double>::infinity();
  const double floor = 1e-12 * h.sum();
  for (int it = 0; it <= iterations; ++it) {
    ++evaluations;
    if (!w.solve(P, h.data())) break;
    const double g = segment_scales(w, h.data(), L, inv_v, inv_a, s);
    if (!(g > 0.0) || !std::isfinite(g)) break;
    if (g * h.sum() < best_T) {
      best_T = g * h.sum();
      best = h * g;
    }
    if (it == iterations) break;
    double spread = 0.0;
    for (Eigen::Index k = 0; k < h.size(); ++k) {
      const double f = std::clamp(s[k] / g, 0.6, 1.6);
      spread = std::max(spread, std::abs(f - 1.0));
      h[k] = std::max(floor, h[k] * std::pow(f, kAlpha)) * g;
    }
    if (spread < 1e-4) break;
  }
  if (!std::isfinite(best_T)) return false;
  h = best;
  return make_feasible(w, P, h, L) >= 0.0;
}

// NLopt's knot-time optimisation started from a feasible h, on splines of at most
// `max_segments` segments; its result is kept when it is shorter after the exact feasibility
// scaling. The work holds h's spline on return.
void optimize(RestSplineWork& w, const MatX& P, VecX& h, const TrajectoryLimits& L,
              const SplineTimingSettings& st, int& evaluations) {
  if (st.knot_optimizer == KnotTimeOptimizer::kInteriorPoint) {
    VecX h2 = h;
    detail::InteriorPointOptions o;
    o.max_evaluations = st.interior_point_max_evaluations;
    o.window = st.interior_point_window;
    if (detail::interior_point_knot_times(w, P, h2, L, o, evaluations) &&
        make_feasible(w, P, h2, L) > 0.0 && h2.sum() < h.sum()) {
      h = h2;  // make_feasible's last solve was at h2
      return;
    }
    w.solve(P, h.data());
    return;
  }
  if (st.knot_optimizer != KnotTimeOptimizer::kSlsqp || w.N > st.nlopt_max_segments) return;
  VecX h2 = h;
  detail::KnotOptimizerOptions o;
  o.max_evaluations = st.nlopt_max_evaluations;
  if (detail::optimize_knot_times(w, P, h2, L, o, evaluations) &&
      make_feasible(w, P, h2, L) > 0.0 && h2.sum() < h.sum())
    h = h2;
  w.solve(P, h.data());
}

// Densification guided by the time-optimal profile of the raw curve. A spline's acceleration is
// continuous and piecewise linear, the optimum's jumps (from rest, at every switch between
// accelerating and braking): knots are spread by a monitor that grows by one per `dt_target` of
// profile time plus `jump_weight` per unit of normalised joint-acceleration change (capped per grid
// cell), so knots go both where the motion spends its time and where its acceleration switches.
// The waypoints stay knots; inside each waypoint segment new points of the raw curve sit at equal
// monitor steps. Durations between the new points come from the profile. sigma is each new
// point's parameter on the raw curve.
// Most monitor units (knots) one grid cell's acceleration jump can add: more crowds knots into
// segments so short that the reference's grid no longer resolves them (measured on traj-bench:
// at 2 the reference moved by 18 % between 2001 and 4002 points on one path).
constexpr double kMaxJumpKnots = 1.0;

struct DenseKnots {
  MatX P;
  VecX T, sigma;
};
DenseKnots profile_knots(const CubicTrajectory& raw, const MatX& P, const VecX& raw_times,
                         const TimeOptimalResult& prof, double dt_target, double jump_weight,
                         int max_insert, const TrajectoryLimits& L) {
  const ProfileMap map{prof};
  const Eigen::Index G = prof.s.size();
  const int d = L.dof();
  // Normalised joint acceleration of the profile in every cell, and the monitor at grid points.
  VecX monitor(G);
  {
    VecX q(d), dq(d), ddq(d), prev = VecX::Zero(d), acc(d);
    monitor[0] = 0.0;
    for (Eigen::Index i = 0; i + 1 < G; ++i) {
      raw.evaluate(prof.s[i], q, dq, ddq);
      const double v0 = prof.sdot[i], v1 = prof.sdot[i + 1];
      const double sdd = (v1 * v1 - v0 * v0) / (2.0 * (prof.s[i + 1] - prof.s[i]));
      acc = (dq * sdd + ddq * (v0 * v0)).cwiseQuotient(L.acceleration);
      double jump = (acc - prev).cwiseAbs().maxCoeff();
      if (i + 2 == G) jump += acc.cwiseAbs().maxCoeff();  // back to rest at the end
      prev = acc;
      monitor[i + 1] = monitor[i] + (prof.time[i + 1] - prof.time[i]) / dt_target +
                       std::min(kMaxJumpKnots, jump_weight * jump);
    }
  }
  auto monitor_at = [&](double t) {
    const double* b = prof.time.data();
    const Eigen::Index i = std::clamp<Eigen::Index>(
        static_cast<Eigen::Index>(std::upper_bound(b, b + G, t) - b) - 1, 0, G - 2);
    const double dt = prof.time[i + 1] - prof.time[i];
    const double u = dt > 0.0 ? std::clamp((t - prof.time[i]) / dt, 0.0, 1.0) : 0.0;
    return monitor[i] + u * (monitor[i + 1] - monitor[i]);
  };
  auto time_at_monitor = [&](double m) {
    const double* b = monitor.data();
    const Eigen::Index i = std::clamp<Eigen::Index>(
        static_cast<Eigen::Index>(std::upper_bound(b, b + G, m) - b) - 1, 0, G - 2);
    const double dm = monitor[i + 1] - monitor[i];
    const double u = dm > 0.0 ? std::clamp((m - monitor[i]) / dm, 0.0, 1.0) : 0.0;
    return prof.time[i] + u * (prof.time[i + 1] - prof.time[i]);
  };
  std::vector<double> t, sig;
  std::vector<VecX> pts;
  for (Eigen::Index w = 0; w + 1 < P.cols(); ++w) {
    const double ta = (w == 0) ? 0.0 : map.time_at(raw_times[w]);
    const double tb = (w + 2 == P.cols()) ? prof.duration : map.time_at(raw_times[w + 1]);
    const double ma = monitor_at(ta), mb = monitor_at(tb);
    const int r = std::clamp(static_cast<int>(std::ceil(mb - ma - 0.25)) - 1, 0, max_insert);
    pts.push_back(P.col(w));
    t.push_back(ta);
    sig.push_back(raw_times[w]);
    for (int i = 1; i <= r; ++i) {
      const double ti = std::clamp(time_at_monitor(ma + (mb - ma) * i / (r + 1)), ta, tb);
      // A point on top of its neighbour would only make a degenerate segment.
      if (ti - t.back() <= 1e-3 * (tb - ta) / (r + 1) || tb - ti <= 1e-3 * (tb - ta) / (r + 1))
        continue;
      const double si = map.s_at(ti);
      pts.push_back(raw.position_at(si));
      t.push_back(ti);
      sig.push_back(si);
    }
  }
  pts.push_back(P.col(P.cols() - 1));
  t.push_back(prof.duration);
  sig.push_back(raw_times[raw_times.size() - 1]);
  DenseKnots out;
  const auto m = static_cast<Eigen::Index>(pts.size());
  out.P.resize(P.rows(), m);
  out.T.resize(m - 1);
  out.sigma = Eigen::Map<const VecX>(sig.data(), m);
  const double floor = 1e-9 * prof.duration / static_cast<double>(m);
  for (Eigen::Index i = 0; i < m; ++i) out.P.col(i) = pts[static_cast<size_t>(i)];
  for (Eigen::Index i = 0; i + 1 < m; ++i) {
    double lb = floor;  // |Δq| ≤ v·T is a true lower bound of any timing
    for (int j = 0; j < d; ++j)
      lb = std::max(lb, std::abs(out.P(j, i + 1) - out.P(j, i)) / L.velocity[j]);
    out.T[i] = std::max(lb, t[static_cast<size_t>(i + 1)] - t[static_cast<size_t>(i)]);
  }
  return out;
}

// Distance (max-norm over joints) of the dense curve from the raw curve: at three points inside
// every segment between new waypoints i and i+1, the smallest distance to 9 samples of the raw
// curve between the same two points (sigma_i … sigma_{i+1}). Sampling the raw stretch can only
// overestimate the true distance, so the tolerance test is conservative. The raw samples are
// taken once per set of new waypoints (RawSamples) and serve every dense curve through them.
constexpr int kRawSamples = 9;
struct RawSamples {
  MatX q;  // dof × (9 · segments)
  RawSamples(const CubicTrajectory& raw, const VecX& sigma)
      : q(raw.dof(), kRawSamples * (sigma.size() - 1)) {
    for (Eigen::Index i = 0; i + 1 < sigma.size(); ++i)
      for (int k = 0; k < kRawSamples; ++k)
        raw.position_at(sigma[i] + (sigma[i + 1] - sigma[i]) * k / (kRawSamples - 1),
                        q.col(kRawSamples * i + k));
  }
};
double deviation_from_raw(const CubicTrajectory& dense, const VecX& t2, const RawSamples& raw) {
  const int d = dense.dof();
  VecX a(d);
  double dev = 0.0;
  for (Eigen::Index i = 0; i + 1 < t2.size(); ++i)
    for (double u : {0.25, 0.5, 0.75}) {
      dense.position_at(t2[i] + u * (t2[i + 1] - t2[i]), a);
      // The nearest sample in the max norm; a sample is left as soon as one joint is at least
      // as far as the nearest so far (it cannot be nearer).
      double best = std::numeric_limits<double>::infinity();
      for (int k = 0; k < kRawSamples; ++k) {
        const double* q = raw.q.col(kRawSamples * i + k).data();
        double m = 0.0;
        for (int j = 0; j < d && m < best; ++j) m = std::max(m, std::abs(a[j] - q[j]));
        if (m < best) best = m;
      }
      dev = std::max(dev, best);
    }
  return dev;
}

}  // namespace

CubicTrajectory rest_spline(const MatX& waypoints, const VecX& durations,
                            const std::vector<std::string>& joint_names) {
  if (waypoints.cols() < 2)
    throw InvalidArgument("rest_spline: expected at least 2 waypoints, found " +
                          std::to_string(waypoints.cols()));
  if (durations.size() != waypoints.cols() + 1)
    throw InvalidArgument("rest_spline: expected " + std::to_string(waypoints.cols() + 1) +
                          " segment durations for " + std::to_string(waypoints.cols()) +
                          " waypoints, found " + std::to_string(durations.size()));
  for (Eigen::Index k = 0; k < durations.size(); ++k)
    if (!(durations[k] > 0.0) || !std::isfinite(durations[k]))
      throw InvalidArgument("rest_spline: segment " + std::to_string(k) +
                            " duration must be finite and > 0, found " +
                            std::to_string(durations[k]));
  RestSplineWork w(static_cast<int>(waypoints.rows()), static_cast<int>(waypoints.cols()));
  if (!w.solve(waypoints, durations.data()))
    throw InvalidArgument("rest_spline: the spline system is singular for these durations");
  return w.trajectory(durations.data(), joint_names);
}

SplineTimeParameterizer::SplineTimeParameterizer(SplineTimingSettings settings)
    : settings_(settings) {
  if (!(settings_.deviation_tolerance >= 0.0) || settings_.dense_segments < 1 ||
      settings_.max_knots_per_segment < 0 || settings_.profile_grid_points < 2 ||
      settings_.retime_iterations < 0 || settings_.nlopt_max_segments < 0 ||
      settings_.nlopt_max_evaluations < 1 || settings_.interior_point_max_evaluations < 1 ||
      settings_.interior_point_window < 0)
    throw InvalidArgument(
        "SplineTimeParameterizer: expected deviation_tolerance >= 0, dense_segments >= 1, "
        "max_knots_per_segment >= 0, profile_grid_points >= 2, retime_iterations >= 0, "
        "nlopt_max_segments >= 0, nlopt_max_evaluations >= 1, "
        "interior_point_max_evaluations >= 1 and interior_point_window >= 0");
}

TimingResult SplineTimeParameterizer::do_compute(const MatX& P, const TrajectoryLimits& L) const {
  TimingResult res;
  TimingDiagnostics& diag = res.diagnostics;
  std::string note;
  const int d = static_cast<int>(P.rows());
  VecX h = split_durations(segment_bounds(P, L));
  RestSplineWork w(d, static_cast<int>(P.cols()));
  if (make_feasible(w, P, h, L) < 0.0) {
    diag.message = "the spline system is singular for the initial timing";
    return res;
  }
  if (settings_.optimize) retime_from_profile(w, P, h, L);
  diag.initial_duration = h.sum();
  // The raw-waypoint spline: its curve is the one densification must stay close to.
  const CubicTrajectory raw = w.trajectory(h.data(), L.joint_names);
  bool dense_ok = false;
  const SplineTimingSettings& st = settings_;
  if (settings_.optimize && settings_.densify) {
    const VecX raw_times = waypoint_times(h, P.cols());
    const TimeOptimalResult prof = time_optimal_profile(
        raw, L, {settings_.profile_grid_points, TimeOptimalDiscretization::kInterpolation, false});
    for (int attempt = 0; prof.feasible && attempt < 3 && !dense_ok; ++attempt) {
      const int segments = st.dense_segments << attempt;
      const DenseKnots dk = profile_knots(raw, P, raw_times, prof, prof.duration / segments,
                                          st.jump_weight, st.max_knots_per_segment << attempt, L);
      VecX h2 = split_durations(dk.T);
      RestSplineWork w2(d, static_cast<int>(dk.P.cols()));
      if (!local_retime(w2, dk.P, h2, L, st.retime_iterations, diag.evaluations)) continue;
      ++diag.iterations;
      // The tolerance is checked on the locally re-timed curve first, so that the optimiser runs
      // once; its result is checked again and dropped if it moved the curve too far.
      const VecX t2 = waypoint_times(h2, dk.P.cols());
      const RawSamples samples(raw, dk.sigma);
      double dev = deviation_from_raw(w2.trajectory(h2.data(), {}), t2, samples);
      diag.path_deviation = dev;
      if (dev > settings_.deviation_tolerance) {
        note += "densified curve with " + std::to_string(dk.P.cols()) + " points moved " +
                std::to_string(dev) + " rad (> tolerance); ";
        continue;
      }
      const VecX h_local = h2;
      optimize(w2, dk.P, h2, L, st, diag.evaluations);
      CubicTrajectory dense = w2.trajectory(h2.data(), L.joint_names);
      const double dev_opt = deviation_from_raw(dense, waypoint_times(h2, dk.P.cols()), samples);
      if (dev_opt <= settings_.deviation_tolerance) {
        diag.path_deviation = dev_opt;
      } else {
        note += "optimised knot times moved the curve " + std::to_string(dev_opt) +
                " rad (> tolerance), kept the local re-timing; ";
        h2 = h_local;
        w2.solve(dk.P, h2.data());
        dense = w2.trajectory(h2.data(), L.joint_names);
      }
      res.trajectory = std::move(dense);
      dense_ok = true;
    }
  }
  if (!dense_ok) {
    if (settings_.optimize && !local_retime(w, P, h, L, st.retime_iterations, diag.evaluations)) {
      diag.message = "the spline system became singular";
      return res;
    }
    if (settings_.optimize) optimize(w, P, h, L, st, diag.evaluations);
    diag.path_deviation = 0.0;
    if (settings_.densify) note += "kept the raw-waypoint spline; ";
    res.trajectory = w.trajectory(h.data(), L.joint_names);
  }
  res.status = TimingStatus::kSuccess;
  diag.message = note.empty() ? "ok" : note;
  return res;
}

JerkLimitedTimeParameterizer::JerkLimitedTimeParameterizer(JerkTimingSettings settings)
    : settings_(settings), spline_(settings.spline) {
  if (!(std::isfinite(settings_.jerk_per_acceleration) && settings_.jerk_per_acceleration > 0.0))
    throw InvalidArgument(
        "JerkLimitedTimeParameterizer: jerk_per_acceleration must be finite "
        "and > 0, found " +
        std::to_string(settings_.jerk_per_acceleration));
}

TrajectoryLimits JerkLimitedTimeParameterizer::jerk_limits(const TrajectoryLimits& limits) const {
  TrajectoryLimits L = limits;
  if (!L.has_jerk()) L.jerk = settings_.jerk_per_acceleration * L.acceleration;
  return L;
}

TimingResult JerkLimitedTimeParameterizer::do_compute(const MatX& P,
                                                      const TrajectoryLimits& L) const {
  TimingResult r = spline_.compute(P, jerk_limits(L));
  if (!L.has_jerk() && r.ok())
    r.diagnostics.message +=
        "; jerk limit " + std::to_string(settings_.jerk_per_acceleration) + " x acceleration limit";
  return r;
}

std::string NaiveSplineTimeParameterizer::name() const {
  return spacing_ == KnotSpacing::kUniform ? "spline_uniform" : "spline_chord";
}

TimingResult NaiveSplineTimeParameterizer::do_compute(const MatX& P,
                                                      const TrajectoryLimits& L) const {
  TimingResult res;
  VecX T(P.cols() - 1);
  for (Eigen::Index i = 0; i + 1 < P.cols(); ++i) {
    if (spacing_ == KnotSpacing::kUniform) {
      T[i] = 1.0;
    } else {
      double t = 0.0;
      for (int j = 0; j < L.dof(); ++j)
        t = std::max(t, std::abs(P(j, i + 1) - P(j, i)) / L.velocity[j]);
      T[i] = std::max(t, 1e-300);
    }
  }
  VecX h = split_durations(T);
  RestSplineWork w(static_cast<int>(P.rows()), static_cast<int>(P.cols()));
  const double s = make_feasible(w, P, h, L);
  if (s < 0.0) {
    res.diagnostics.message = "the spline system is singular";
    return res;
  }
  res.diagnostics.feasibility_scale = s;
  res.diagnostics.initial_duration = h.sum() / s;
  res.trajectory = w.trajectory(h.data(), L.joint_names);
  res.status = TimingStatus::kSuccess;
  res.diagnostics.message = "ok";
  return res;
}

TimingResult TrapezoidalTimeParameterizer::do_compute(const MatX& P,
                                                      const TrajectoryLimits& L) const {
  const int d = static_cast<int>(P.rows());
  std::vector<double> times{0.0};
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, 4>> pieces;
  auto add_piece = [&](const VecX& q0, const VecX& dir, double s0, double sd0, double sdd,
                       double dt) {
    if (!(dt > 0.0)) return;
    Eigen::Matrix<double, Eigen::Dynamic, 4> c(d, 4);
    c.col(0) = q0 + s0 * dir;
    c.col(1) = sd0 * dir;
    c.col(2) = 0.5 * sdd * dir;
    c.col(3).setZero();
    pieces.push_back(c);
    times.push_back(times.back() + dt);
  };
  for (Eigen::Index i = 0; i + 1 < P.cols(); ++i) {
    const VecX q0 = P.col(i);
    const VecX dir = P.col(i + 1) - P.col(i);
    // Path s ∈ [0, 1] along the straight segment; the scalar limits are the tightest joint's.
    double vs = std::numeric_limits<double>::infinity(), as = vs;
    for (int j = 0; j < d; ++j) {
      const double a = std::abs(dir[j]);
      if (a == 0.0) continue;
      vs = std::min(vs, L.velocity[j] / a);
      as = std::min(as, L.acceleration[j] / a);
    }
    if (vs * vs / as >= 1.0) {  // triangle
      const double ta = std::sqrt(1.0 / as), vp = as * ta;
      add_piece(q0, dir, 0.0, 0.0, as, ta);
      add_piece(q0, dir, 0.5, vp, -as, ta);
    } else {
      const double ta = vs / as, sa = 0.5 * vs * ta, tc = (1.0 - 2.0 * sa) / vs;
      add_piece(q0, dir, 0.0, 0.0, as, ta);
      add_piece(q0, dir, sa, vs, 0.0, tc);
      add_piece(q0, dir, 1.0 - sa, vs, -as, ta);
    }
  }
  TimingResult res;
  VecX t = Eigen::Map<const VecX>(times.data(), static_cast<Eigen::Index>(times.size()));
  MatX c(d, 4 * static_cast<Eigen::Index>(pieces.size()));
  for (size_t k = 0; k < pieces.size(); ++k)
    c.middleCols(4 * static_cast<Eigen::Index>(k), 4) = pieces[k];
  res.trajectory = CubicTrajectory(L.joint_names, std::move(t), std::move(c));
  res.status = TimingStatus::kSuccess;
  res.diagnostics.message = "ok";
  return res;
}

}  // namespace armkit
