// The jerk-limited time-optimal reference: ṡ² on a uniform grid of the path parameter; velocity
// at the grid points, acceleration per grid interval (s̈ constant there) and jerk as the change of
// acceleration between intervals over the time between them, for every joint; the duration
// minimised by a primal-dual interior point on log ṡ² with a banded Newton system.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "armkit/core/error.hpp"
#include "armkit/trajectory/time_optimal.hpp"
#include "band_matrix.hpp"

namespace armkit {

namespace {

enum class JKind : unsigned char { kVelocity, kAcceleration, kJerk, kRestJerk, kEnd };

// One row r(x) ≤ 1 of joint j over x[a], x[a+1], x[a+2] (x = ṡ² at the grid points):
//  - kVelocity at point i: q'_i²·x_i / v²;
//  - kAcceleration on interval i, where s̈ = (x_{i+1} − x_i)/(2Δs) is constant and the joint's
//    acceleration is A_i = q''_m·(x_i + x_{i+1})/2 + q'_m·s̈ at the interval's midpoint;
//  - kJerk between intervals i and i + 1: |A_{i+1} − A_i| over the time between their midpoints
//    (Δt_i + Δt_{i+1})/2, Δt_i = 2Δs/(ṡ_i + ṡ_{i+1}), as a fraction of the jerk limit;
//  - kRestJerk: the same from rest (acceleration 0) to the first interval's midpoint, and from
//    the last one to rest;
//  - kEnd: x at an end where the path moves (q' ≠ 0) held near 0.
// Differences of the acceleration over time stay meaningful where ṡ → 0 (at rest), where a
// jerk written with (ṡ²)'' is singular.
struct JRow {
  JKind kind;
  int i, j, a;
};

struct Reference {
  const TrajectoryLimits& L;
  int G = 0, d = 0;
  double ds = 0.0, end_cap = 0.0;
  MatX d1, d1m, d2m;  // q' at the grid points, q' and q'' at the interval midpoints
  std::vector<JRow> rows;

  // Acceleration of joint j on interval i and its derivatives with respect to x_i and x_{i+1}.
  double accel(int j, int i, const VecX& x, double& g0, double& g1) const {
    const double q1 = d1m(j, i), q2 = d2m(j, i);
    g0 = 0.5 * q2 - 0.5 * q1 / ds;
    g1 = 0.5 * q2 + 0.5 * q1 / ds;
    return g0 * x[i] + g1 * x[i + 1];
  }
  // Δt_i and its derivatives.
  double dt(int i, const VecX& x, double& g0, double& g1) const {
    const double a = std::sqrt(x[i]), b = std::sqrt(x[i + 1]), S = a + b;
    const double t = 2.0 * ds / S;
    g0 = -t / S * 0.5 / a;
    g1 = -t / S * 0.5 / b;
    return t;
  }

  // Value of a row at x and its gradient g[0..2] over x[a], x[a+1], x[a+2].
  double row(const JRow& r, const VecX& x, double g[3]) const {
    g[0] = g[1] = g[2] = 0.0;
    const int o = r.i - r.a;  // position of x_i in the stencil
    switch (r.kind) {
      case JKind::kEnd:
        g[o] = 1.0 / end_cap;
        return x[r.i] / end_cap;
      case JKind::kVelocity: {
        const double c = d1(r.j, r.i) * d1(r.j, r.i) / (L.velocity[r.j] * L.velocity[r.j]);
        g[o] = c;
        return c * x[r.i];
      }
      case JKind::kAcceleration: {
        double a0 = 0.0, a1 = 0.0;
        const double v = accel(r.j, r.i, x, a0, a1);
        const double sg = (v < 0.0 ? -1.0 : 1.0) / L.acceleration[r.j];
        g[o] = sg * a0;
        g[o + 1] = sg * a1;
        return std::abs(v) / L.acceleration[r.j];
      }
      case JKind::kJerk: {
        double a0, a1, b0, b1, t0, t1, u0, u1;
        const double D = accel(r.j, r.i + 1, x, b0, b1) - accel(r.j, r.i, x, a0, a1);
        const double tau = 0.5 * (dt(r.i, x, t0, t1) + dt(r.i + 1, x, u0, u1));
        const double Jl = L.jerk[r.j], v = std::abs(D) / (Jl * tau), sg = D < 0.0 ? -1.0 : 1.0;
        const double dD[3] = {-a0, b0 - a1, b1}, dtau[3] = {0.5 * t0, 0.5 * (t1 + u0), 0.5 * u1};
        for (int t = 0; t < 3; ++t) g[o + t] = sg * dD[t] / (Jl * tau) - v / tau * dtau[t];
        return v;
      }
      case JKind::kRestJerk: {
        const int k = r.i == 0 ? 0 : G - 2;  // the interval next to the end
        double a0, a1, t0, t1;
        const double A = accel(r.j, k, x, a0, a1), tau = 0.5 * dt(k, x, t0, t1);
        const double Jl = L.jerk[r.j], v = std::abs(A) / (Jl * tau), sg = A < 0.0 ? -1.0 : 1.0;
        const int p = k - r.a;
        g[p] = sg * a0 / (Jl * tau) - v / tau * 0.5 * t0;
        g[p + 1] = sg * a1 / (Jl * tau) - v / tau * 0.5 * t1;
        return v;
      }
    }
    return 0.0;
  }

  double duration(const VecX& x) const {
    double T = 0.0;
    for (int i = 0; i + 1 < G; ++i) T += 2.0 * ds / (std::sqrt(x[i]) + std::sqrt(x[i + 1]));
    return T;
  }

  // Uniform scale of x that brings every row within its limit (velocity and acceleration rows
  // scale with x, jerk rows with x^1.5; the end rows are left to the optimiser).
  double feasible_scale(const VecX& x) const {
    double c = 1.0;
    double g[3];
    for (const JRow& r : rows) {
      const double v = row(r, x, g);
      if (!(v > 1.0) || r.kind == JKind::kEnd) continue;
      const bool jerk = r.kind == JKind::kJerk || r.kind == JKind::kRestJerk;
      c = std::min(c, jerk ? std::pow(v, -2.0 / 3.0) : 1.0 / v);
    }
    return c;
  }
};

Reference build(const CubicTrajectory& path, const TrajectoryLimits& L, int G) {
  Reference R{L, G, path.dof(), 0.0, 0.0, {}, {}, {}, {}};
  const double S = path.duration();
  R.ds = S / (G - 1);
  R.d1.resize(R.d, G);
  R.d1m.resize(R.d, G - 1);
  R.d2m.resize(R.d, G - 1);
  VecX q(R.d), qd(R.d), qdd(R.d);
  for (int i = 0; i < G; ++i) {
    path.evaluate(i == G - 1 ? S : R.ds * i, q, qd, qdd);
    R.d1.col(i) = qd;
    if (i + 1 < G) {
      path.evaluate(R.ds * (i + 0.5), q, qd, qdd);
      R.d1m.col(i) = qd;
      R.d2m.col(i) = qdd;
    }
  }
  const auto base = [G](int i) { return std::clamp(i, 0, G - 3); };
  for (int i = 0; i < G; ++i)
    for (int j = 0; j < R.d; ++j) {
      if (R.d1(j, i) != 0.0) R.rows.push_back({JKind::kVelocity, i, j, base(i)});
      if (i + 1 < G) R.rows.push_back({JKind::kAcceleration, i, j, base(i)});
      if (i + 2 < G) R.rows.push_back({JKind::kJerk, i, j, i});
    }
  for (int j = 0; j < R.d; ++j) {
    R.rows.push_back({JKind::kRestJerk, 0, j, 0});
    R.rows.push_back({JKind::kRestJerk, G - 1, j, G - 3});
  }
  const double speed = R.d1.cwiseAbs().maxCoeff();
  for (int i : {0, G - 1})
    if (R.d1.col(i).cwiseAbs().maxCoeff() > 1e-12 * speed)
      R.rows.push_back({JKind::kEnd, i, 0, base(i)});
  return R;
}

}  // namespace

JerkTimeOptimalResult jerk_time_optimal_profile(const CubicTrajectory& path,
                                                const TrajectoryLimits& L,
                                                const JerkTimeOptimalSettings& settings) {
  if (path.num_segments() < 1)
    throw InvalidArgument("jerk_time_optimal_profile: the path has no segment");
  if (path.dof() != L.dof() || L.acceleration.size() != L.dof() || L.jerk.size() != L.dof())
    throw InvalidArgument("jerk_time_optimal_profile: the path has " + std::to_string(path.dof()) +
                          " joints; expected as many velocity, acceleration and jerk limits");
  if (settings.grid_points < 10 || settings.max_iterations < 1)
    throw InvalidArgument(
        "jerk_time_optimal_profile: expected at least 10 grid points and 1 iteration, found " +
        std::to_string(settings.grid_points) + " and " + std::to_string(settings.max_iterations));
  const int G = settings.grid_points;
  Reference R = build(path, L, G);
  // Start: the path's own timing (ṡ = 1) scaled uniformly into the limits.
  VecX x = VecX::Ones(G);
  x *= 0.9 * R.feasible_scale(x);
  R.end_cap = 1e-6 * x[G / 2];
  const auto m = static_cast<Eigen::Index>(R.rows.size());
  VecX r(m), s(m), z(m), ds(m), dz(m), y = x.array().log(), step(G), grad(G);
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> J(m, 3);
  const double T0 = R.duration(x);
  detail::Band H, Hs;
  double g[3];
  const auto evaluate = [&] {
    for (Eigen::Index c = 0; c < m; ++c) {
      r[c] = R.row(R.rows[static_cast<size_t>(c)], x, g);
      const int a = R.rows[static_cast<size_t>(c)].a;
      for (int t = 0; t < 3; ++t) J(c, t) = g[t] * x[a + t];  // with respect to log x
    }
  };
  evaluate();
  double mu = 0.0;
  // Slacks and multipliers from the current point (at the start, and to restart after a
  // breakdown of the Newton system).
  const auto start = [&] {
    for (Eigen::Index c = 0; c < m; ++c) {
      s[c] = std::max(1.0 - r[c], 1e-2);
      z[c] = 1.0 / static_cast<double>(G);
    }
    mu = 0.1 * s.dot(z) / static_cast<double>(m);
  };
  start();
  int restarts = 0;
  JerkTimeOptimalResult out;
  for (out.iterations = 0; out.iterations < settings.max_iterations; ++out.iterations) {
    // Objective T(y)/T0: gradient and the (regularised) 2 × 2 blocks of its Hessian.
    H.reset(G, 2);
    grad.setZero();
    for (int i = 0; i + 1 < G; ++i) {
      const double a = std::sqrt(x[i]), b = std::sqrt(x[i + 1]), S = a + b;
      const double k = 2.0 * R.ds / T0;
      grad[i] += -k * 0.5 * a / (S * S);
      grad[i + 1] += -k * 0.5 * b / (S * S);
      const double haa = k * (0.5 * a * a / (S * S * S) - 0.25 * a / (S * S));
      const double hbb = k * (0.5 * b * b / (S * S * S) - 0.25 * b / (S * S));
      const double hab = k * 0.5 * a * b / (S * S * S);
      H.add(i, i, std::max(0.0, haa) + std::abs(hab));
      H.add(i + 1, i + 1, std::max(0.0, hbb) + std::abs(hab));
      H.add(i + 1, i, hab);
    }
    for (int i = 0; i < G; ++i) H.add(i, i, 1e-10);
    for (Eigen::Index c = 0; c < m; ++c) {
      const double w = z[c] / s[c], e = mu / s[c] + w * (r[c] - 1.0 + s[c]);
      const int a = R.rows[static_cast<size_t>(c)].a;
      for (int t = 0; t < 3; ++t) {
        if (J(c, t) == 0.0) continue;
        grad[a + t] += e * J(c, t);
        for (int u = t; u < 3; ++u) H.add(a + u, a + t, w * J(c, t) * J(c, u));
      }
    }
    // Rounding can make the system indefinite where x spans many decades: regularise then.
    bool factored = false;
    for (double reg = 1e-9; !factored && reg < 1e4; reg *= 100.0) {
      Hs = H;
      for (int i = 0; i < G; ++i) Hs.add(i, i, reg * H.a(0, i));
      factored = Hs.factor();
    }
    if (!factored && restarts < 3) {
      ++restarts;
      start();
      continue;
    }
    if (!factored) {
      out.message = "the Newton system could not be factored";
      break;
    }
    H = Hs;
    step = -grad;
    H.solve(step);
    if (!step.allFinite()) {
      out.message = "the Newton step is not finite";
      break;
    }
    for (Eigen::Index c = 0; c < m; ++c) {
      const int a = R.rows[static_cast<size_t>(c)].a;
      const double jd = J(c, 0) * step[a] + J(c, 1) * step[a + 1] + J(c, 2) * step[a + 2];
      ds[c] = -(r[c] - 1.0 + s[c]) - jd;
      dz[c] = mu / s[c] - z[c] - z[c] / s[c] * ds[c];
    }
    double ap = std::min(1.0, 0.5 / std::max(1e-300, step.cwiseAbs().maxCoeff())), ad = 1.0;
    for (Eigen::Index c = 0; c < m; ++c) {
      if (ds[c] < 0.0) ap = std::min(ap, -0.99 * s[c] / ds[c]);
      if (dz[c] < 0.0) ad = std::min(ad, -0.99 * z[c] / dz[c]);
    }
    // A step into overflow or underflow of x (rows no longer finite) is halved.
    const VecX y0 = y;
    for (int t = 0; t < 30; ++t, ap *= 0.5) {
      y = y0 + ap * step;
      x = y.array().exp();
      evaluate();
      if (r.allFinite() && J.allFinite() && (x.array() > 0.0).all()) break;
    }
    s += ap * ds;
    z += ad * dz;
    // Multipliers kept within a factor 1e10 of the barrier's s·z = mu (a safeguard against the
    // dual step running away while the primal one is blocked).
    for (Eigen::Index c = 0; c < m; ++c)
      z[c] = std::clamp(z[c], mu / (1e10 * s[c]), 1e10 * mu / s[c]);
    const double gap = s.dot(z) / static_cast<double>(m);
    const double excess = r.maxCoeff() - 1.0;
    if (gap < 1e-11 && excess < 1e-7) {
      out.converged = true;
      break;
    }
    mu = 0.1 * gap;
  }
  out.max_excess = std::max(0.0, r.maxCoeff() - 1.0);
  // The result, scaled uniformly so that every grid row holds.
  x *= R.feasible_scale(x);
  out.duration = R.duration(x);
  out.s.resize(G);
  for (int i = 0; i < G; ++i) out.s[i] = (i == G - 1) ? path.duration() : R.ds * i;
  out.sdot = x.array().sqrt();
  return out;
}

}  // namespace armkit
