// Knot-time optimisation of the rest spline with NLopt's SLSQP: minimise the duration Σ h_k over
// the segment durations, subject to the exact per-segment limits, with analytic gradients from
// the implicit differentiation of the spline system.

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "band_matrix.hpp"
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

// A row's derivative as a linear form of the knot sensitivities: d(value)/dh_i =
// a0·dM(j,k) + a1·dM(j,k+1) + b0·dV(j,k) + b1·dV(j,k+1) + e·[i = k] (the same as derivative(),
// with the coefficients computed once per point instead of once per duration).
struct Linear {
  double a0 = 0.0, a1 = 0.0, b0 = 0.0, b1 = 0.0, e = 0.0;
};

Linear linear_form(const Problem& p, const Constraint& c) {
  const RestSplineWork& w = p.w;
  const double* h = p.h.data();
  const int j = c.j, k = c.k;
  Linear f;
  switch (c.kind) {
    case Kind::kAcceleration:
      f.a0 = sign(w.M(j, k)) / p.L.acceleration[j];
      break;
    case Kind::kVelocity:
      f.b0 = sign(w.V(j, k)) / p.L.velocity[j];
      break;
    case Kind::kInterior: {
      const double m0 = w.M(j, k), m1 = w.M(j, k + 1);
      const double s = sign(interior(w, h, j, k)) / p.L.velocity[j];
      if (m0 * m1 < 0.0) {
        const double e = m0 - m1;
        f.b0 = s;
        f.a0 = s * 0.5 * h[k] * (2.0 * m0 * e - m0 * m0) / (e * e);
        f.a1 = s * 0.5 * h[k] * m0 * m0 / (e * e);
        f.e = s * 0.5 * m0 * m0 / e;
      } else if (std::abs(m0) > std::abs(m1)) {
        f.b1 = s;
      } else {
        f.b0 = s;
      }
      break;
    }
    case Kind::kJerk: {
      const double dm = w.M(j, k + 1) - w.M(j, k);
      const double s = sign(dm) / p.L.jerk[j];
      f.a0 = -s / h[k];
      f.a1 = s / h[k];
      f.e = -s * dm / (h[k] * h[k]);
      break;
    }
  }
  return f;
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

// Every limit row of the spline, ordered by knot (or segment) index.
std::vector<Constraint> all_rows(int N, int dof, bool jerk) {
  std::vector<Constraint> rows;
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < dof; ++j) {
      if (k >= 1) {
        rows.push_back({Kind::kAcceleration, k, j});
        rows.push_back({Kind::kVelocity, k, j});
      }
      rows.push_back({Kind::kInterior, k, j});
      if (jerk) rows.push_back({Kind::kJerk, k, j});
    }
  return rows;
}

// The work of one interior-point run: the selected rows, their values, the band Jacobian in
// log(h) (its rows in knot order: selected row c = order[q] at row q, column i at
// J(q, i − k_c + W)) and the Newton system.
struct InteriorPoint {
  Problem& p;
  const InteriorPointOptions& o;
  int W;
  double T0;
  std::vector<Constraint> all;
  std::vector<unsigned char> selected;  // per row of `all`
  std::vector<int> pick;                // row of `all` behind each selected row
  std::vector<double> r;                // values of the selected rows at the current point
  std::vector<double> now, trial;       // values of every row at the current and a trial point
  std::vector<int> start, order;  // selected rows at knot k: order[start[k] … start[k+1]−1]
  // A selected row as the Jacobian assembly reads it: its form, knot, joint, and whether it
  // needs knot k + 1 (segment rows).
  struct SortedRow {
    Linear f;
    int k, j;
    bool next;
  };
  std::vector<SortedRow> sorted;  // the selected rows in knot order (order[])
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> J;
  // sensitivities(): per duration i, columns sens_first[i] … sens_last[i] of dM and dV at
  // sens_M / sens_V + i·C·dof, computed at the durations sens_h.
  int C;
  VecX sens_M, sens_V;  // not zeroed when sized (every entry read is written first)
  std::vector<int> sens_first, sens_last;
  VecX sens_h;
  bool regular = false;  // every window factored: away from the ends first = i − W, last = i + W
  Band H;
  VecX grad, step;

  bool feasible() const {
    return detail::feasibility_scale(p.w.ratios(p.h.data(), p.L)) < 1.0 - 1e-12;
  }
  // value() of every row of `all` on the spline of work w (solved for p.h), in all_rows' order,
  // without the dispatch per row.
  void values(const RestSplineWork& w, std::vector<double>& v) const {
    v.resize(all.size());
    const double* h = p.h.data();
    const bool jerk = p.L.has_jerk();
    size_t q = 0;
    for (int k = 0; k < w.N; ++k)
      for (int j = 0; j < w.dof; ++j) {
        if (k >= 1) {
          v[q++] = std::abs(w.M(j, k)) / p.L.acceleration[j];
          v[q++] = std::abs(w.V(j, k)) / p.L.velocity[j];
        }
        v[q++] = std::abs(interior(w, h, j, k)) / p.L.velocity[j];
        if (jerk) v[q++] = std::abs(w.M(j, k + 1) - w.M(j, k)) / h[k] / p.L.jerk[j];
      }
  }
  // Selects the rows of `all` above `threshold` in `v` (values at the current point in `now`);
  // returns how many were added.
  size_t add_rows(const std::vector<double>& v, double threshold) {
    selected.resize(all.size(), 0);
    const size_t before = p.cons.size();
    for (size_t q = 0; q < all.size(); ++q)
      if (!selected[q] && v[q] > threshold) {
        selected[q] = 1;
        pick.push_back(static_cast<int>(q));
        p.cons.push_back(all[q]);
        r.push_back(now[q]);
      }
    if (p.cons.size() != before) index();
    return p.cons.size() - before;
  }
  void index() {
    start.assign(static_cast<size_t>(p.w.N) + 2, 0);
    for (const Constraint& c : p.cons) ++start[static_cast<size_t>(c.k) + 1];
    for (size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
    order.resize(p.cons.size());
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (size_t q = 0; q < p.cons.size(); ++q)
      order[static_cast<size_t>(fill[static_cast<size_t>(p.cons[q].k)]++)] = static_cast<int>(q);
  }
  // The time scale that brings every row of v within its limit (feasibility_scale()).
  double scale(const std::vector<double>& v) const {
    // The rows in all_rows' pattern (per knot and joint: acceleration and velocity from knot 1,
    // interior velocity, jerk), so that no row's kind is looked up.
    double rv = 0.0, ra = 0.0, rj = 0.0;
    const bool jerk = p.L.has_jerk();
    const double* x = v.data();
    for (int k = 0; k < p.w.N; ++k)
      for (int j = 0; j < p.w.dof; ++j) {
        if (k >= 1) {
          ra = std::max(ra, *x++);
          rv = std::max(rv, *x++);
        }
        rv = std::max(rv, *x++);
        if (jerk) rj = std::max(rj, *x++);
      }
    return std::max({rv, std::sqrt(ra), std::cbrt(rj)});
  }
  // Largest value over the rows not selected, in v.
  double unselected_max(const std::vector<double>& v) const {
    double m = 0.0;
    for (size_t q = 0; q < all.size(); ++q)
      if (!selected[q]) m = std::max(m, v[q]);
    return m;
  }
  // Every duration's windowed sensitivities at p.h, kept per duration (columns first … last of
  // dM and dV, dof entries each) so that the Jacobian rows are built row by row afterwards; a
  // step retaken from the same point (rows joined) reuses them.
  void sensitivities() {
    const int N = p.w.N, d = p.w.dof;
    const auto stride = static_cast<size_t>(C) * static_cast<size_t>(d);
    sens_M.resize(static_cast<Eigen::Index>(static_cast<size_t>(N) * stride));
    sens_V.resize(static_cast<Eigen::Index>(static_cast<size_t>(N) * stride));
    sens_first.resize(static_cast<size_t>(N));
    sens_last.resize(static_cast<size_t>(N));
    const Eigen::Index ld = p.dM.rows();
    regular = true;
    for (int i = 0; i < N; ++i) {
      int first = 0, last = -1;
      p.w.local_sensitivities(p.h.data(), i, o.window, p.dM, p.dV, first, last);
      sens_first[static_cast<size_t>(i)] = first;
      sens_last[static_cast<size_t>(i)] = last;
      if (last < first) {
        regular = false;  // a window that could not be factored
        continue;
      }
      const auto count = static_cast<size_t>(last - first + 1) * static_cast<size_t>(d);
      const double* m = p.dM.data() + first * ld;
      const double* v = p.dV.data() + first * ld;
      std::copy(m, m + count, sens_M.data() + i * stride);
      std::copy(v, v + count, sens_V.data() + i * stride);
    }
    sens_h = p.h;
  }
  void jacobian() {
    const int N = p.w.N, d = p.w.dof;
    const auto m = static_cast<Eigen::Index>(p.cons.size());
    if (sens_h.size() != p.h.size() || sens_h != p.h) sensitivities();
    J.resize(m, 2 * W + 1);
    sorted.resize(static_cast<size_t>(m));
    for (size_t q = 0; q < sorted.size(); ++q) {
      const Constraint& c = p.cons[static_cast<size_t>(order[q])];
      const Linear f = linear_form(p, c);
      sorted[q] = {f, c.k, c.j, f.a1 != 0.0 || f.b1 != 0.0};
    }
    // Row by row: entry t of a row at knot k is its derivative by h_i, i = k − W + t, from
    // duration i's window (zero where the window does not reach knot k, or knot k + 1 for a
    // segment row), the direct term added when i = k.
    const auto stride = static_cast<std::ptrdiff_t>(C) * d;
    const double *sm = sens_M.data(), *sv = sens_V.data();
    const int *sf = sens_first.data(), *sl = sens_last.data();
    const double* hd = p.h.data();
    for (size_t q = 0; q < sorted.size(); ++q) {
      const SortedRow& sr = sorted[q];
      const Linear& f = sr.f;
      const int k = sr.k, j = sr.j;
      double* row = J.data() + static_cast<Eigen::Index>(q) * J.cols();
      if (regular && k >= 2 * W && k <= N - 2 - 2 * W) {
        // Every window of the row is a full one (first = i − W, last = i + W): knot k sits at
        // column 2W − t of duration i's block, a fixed stride apart from one t to the next, and
        // only the first (i = k − W) lacks knot k + 1.
        const std::ptrdiff_t gap = stride - d;
        const double* pm = sm + (k - W) * stride + 2 * W * d + j;
        const double* pv = sv + (k - W) * stride + 2 * W * d + j;
        const double* ht = hd + (k - W);
        row[0] = sr.next ? 0.0 : ht[0] * (f.a0 * pm[0] + f.b0 * pv[0]);
        for (int t = 1; t <= 2 * W; ++t) {
          const std::ptrdiff_t at = t * gap;
          double e = f.a0 * pm[at] + f.b0 * pv[at];
          e += f.a1 * pm[at + d] + f.b1 * pv[at + d];
          if (t == W) e += f.e;
          row[t] = ht[t] * e;
        }
        continue;
      }
      for (int t = 0; t <= 2 * W; ++t) {
        const int i = k - W + t;
        row[t] = 0.0;
        if (i < 0 || i >= N) continue;
        const int first = sf[i], last = sl[i];
        if (k < first || k > last) continue;
        const bool next = k + 1 <= last;
        if (!next && sr.next) continue;
        const std::ptrdiff_t at = i * stride + (k - first) * d + j;
        double e = f.a0 * sm[at] + f.b0 * sv[at];
        if (next) e += f.a1 * sm[at + d] + f.b1 * sv[at + d];
        if (k == i) e += f.e;
        row[t] = hd[i] * e;
      }
    }
  }
  // J·v for the selected rows (out[c] for selected row c).
  void times(const VecX& v, VecX& out) const {
    const int N = p.w.N;
    out.resize(static_cast<Eigen::Index>(p.cons.size()));
    const double* vd = v.data();
    for (size_t q = 0; q < sorted.size(); ++q) {
      const int k = sorted[q].k;
      const double* row = J.data() + static_cast<Eigen::Index>(q) * J.cols();
      const int lo = std::max(0, k - W), hi = std::min(N - 1, k + W);
      double d = 0.0;
      if (W == 4 && lo == k - W && hi == k + W) {
        // A full row of the default window: its 9 entries in one fixed-length loop (the same
        // sum, in the same order).
        for (int t = 0; t < 9; ++t) d += row[t] * vd[lo + t];
      } else {
        for (int i = lo; i <= hi; ++i) d += row[i - k + W] * vd[i];
      }
      out[order[q]] = d;
    }
  }
  // H(lo + u, lo + t) += d·row[t]·row[u] for t ≤ u < L and grad(lo + t) += e·row[t]: the
  // update of one row whose L Jacobian entries (durations lo … lo + L − 1) are all inside the
  // spline, column by column of the band (H's column lo + t from its diagonal down is contiguous).
  template <int L>
  void add_row(const double* row, int lo, double d, double e) {
    const Eigen::Index ld = H.a.rows();
    double jr[L];  // a copy, so that the band's updates cannot alias it
    for (int t = 0; t < L; ++t) jr[t] = row[t];
    band_columns<L, 0>(H.a.data() + lo * ld, ld, jr, grad.data() + lo, d, e);
  }
  // Column t … L − 1 of add_row's update, each a fixed-length vector operation.
  template <int L, int T>
  static void band_columns(double* band, Eigen::Index ld, const double* jr, double* g, double d,
                           double e) {
    if constexpr (T < L) {
      const double ja = jr[T];
      g[T] += e * ja;
      Eigen::Map<Eigen::Matrix<double, L - T, 1>>(band + T * ld) +=
          (d * ja) * Eigen::Map<const Eigen::Matrix<double, L - T, 1>>(jr + T);
      band_columns<L, T + 1>(band, ld, jr, g, d, e);
    }
  }
  // Primal-dual Newton direction for the rows r(y) − 1 + s = 0, s·z = mu (the curvature of the
  // rows left out of the Hessian): (H + Jᵀ·D·J)·dy = −∇f − Jᵀ·(mu/s + D·(r − 1 + s)), D = z/s.
  bool direction(const VecX& s, const VecX& z, double mu) {
    const int N = p.w.N;
    H.reset(N, 2 * W);
    grad = p.h / T0;
    for (int i = 0; i < N; ++i) H.add(i, i, p.h[i] / T0 + 1e-9);
    for (size_t q = 0; q < sorted.size(); ++q) {
      const auto c = static_cast<size_t>(order[q]);
      const auto ci = static_cast<Eigen::Index>(c);
      const int k = sorted[q].k;
      const double d = z[ci] / s[ci];
      const double e = mu / s[ci] + d * (r[c] - 1.0 + s[ci]);
      const int lo = std::max(0, k - W), hi = std::min(N - 1, k + W);
      const auto row = J.row(static_cast<Eigen::Index>(q));
      if (lo == k - W && hi == k + W) {
        // A full row: the fixed-width update (the same operations, unrolled).
        switch (W) {
          case 2:
            add_row<5>(row.data(), lo, d, e);
            continue;
          case 3:
            add_row<7>(row.data(), lo, d, e);
            continue;
          case 4:
            add_row<9>(row.data(), lo, d, e);
            continue;
          default:
            break;
        }
      }
      for (int a = lo; a <= hi; ++a) {
        const double ja = row[a - k + W];
        if (ja == 0.0) continue;
        grad[a] += e * ja;
        for (int b = a; b <= hi; ++b) H.add(b, a, d * ja * row[b - k + W]);
      }
    }
    if (!H.factor()) return false;
    step = -grad;
    H.solve(step);
    return step.allFinite();
  }
};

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

namespace armkit::detail {

bool interior_point_knot_times(RestSplineWork& w, const MatX& P, VecX& h, const TrajectoryLimits& L,
                               const InteriorPointOptions& o, int& evaluations) {
  const int N = w.N;
  Problem p{w, P, L, h, h, 1.0, {}, MatX(N - 1, w.dof), MatX(w.dof, N + 1), MatX(w.dof, N + 1)};
  InteriorPoint b{p,     o,  o.window + 2, h.sum(), all_rows(N, w.dof, L.has_jerk()),
                  {},    {}, {},           {},      {},
                  {},    {}, {},           {},      2 * o.window + 6,
                  {},    {}, {},           {},      {},
                  false, {}, {},           {}};
  ++evaluations;
  if (!w.solve(P, p.h.data())) return false;
  b.values(w, b.now);
  b.add_rows(b.now, o.row_threshold);
  auto m = static_cast<Eigen::Index>(p.cons.size());
  if (m == 0) return false;
  VecX s(m), z(m), ds(m), dz(m), Jdy(m);
  for (Eigen::Index c = 0; c < m; ++c) {
    s[c] = std::max(1.0 - b.r[static_cast<size_t>(c)], 1e-2);
    z[c] = 1.0 / static_cast<double>(m);
  }
  double mu = o.mu_start * s.dot(z) / static_cast<double>(m);
  VecX y = p.h.array().log(), best = h;
  double best_T = h.sum() * detail::feasibility_scale(w.ratios(h.data(), L));
  const double T_start = best_T;
  int used = 1;
  // Trial points are solved in a second work, so that the current point's spline stays in w
  // when a trial is not taken (the two swap when it is).
  RestSplineWork trial = w;
  const auto fraction = [](const VecX& v, const VecX& dv, double tau) {
    double a = 1.0;
    for (Eigen::Index c = 0; c < v.size(); ++c)
      if (dv[c] < 0.0) a = std::min(a, -tau * v[c] / dv[c]);
    return a;
  };
  while (used < o.max_evaluations) {
    b.jacobian();
    if (!b.direction(s, z, mu)) break;
    b.times(b.step, Jdy);
    for (Eigen::Index c = 0; c < m; ++c) {
      ds[c] = -(b.r[static_cast<size_t>(c)] - 1.0 + s[c]) - Jdy[c];
      dz[c] = mu / s[c] - z[c] - z[c] / s[c] * ds[c];
    }
    double ap = std::min(1.0, o.max_step / std::max(1e-300, b.step.cwiseAbs().maxCoeff()));
    ap = std::min(ap, fraction(s, ds, 0.99));
    const double ad = fraction(z, dz, 0.99);
    ++used;
    p.h = (y + ap * b.step).array().exp();
    if (!trial.solve(P, p.h.data())) break;
    b.values(trial, b.trial);
    // A row outside the model that the step drove near its limit joins it, and the step is
    // taken again from the same point (whose spline is still in w).
    if (b.unselected_max(b.trial) > o.join_threshold) {
      b.add_rows(b.trial, o.row_threshold);
      const auto m2 = static_cast<Eigen::Index>(p.cons.size());
      const double gap = s.dot(z) / static_cast<double>(m);
      s.conservativeResize(m2);
      z.conservativeResize(m2);
      for (Eigen::Index c = m; c < m2; ++c) {
        s[c] = std::max(1.0 - b.r[static_cast<size_t>(c)], 1e-2);
        z[c] = gap / s[c];
      }
      m = m2;
      ds.resize(m);
      dz.resize(m);
      p.h = y.array().exp();
      continue;
    }
    std::swap(w, trial);
    y += ap * b.step;
    s += ap * ds;
    z += ad * dz;
    std::swap(b.now, b.trial);
    for (Eigen::Index c = 0; c < m; ++c)
      b.r[static_cast<size_t>(c)] = b.now[static_cast<size_t>(b.pick[static_cast<size_t>(c)])];
    const double T = p.h.sum() * b.scale(b.now);
    if (T < best_T) {
      best_T = T;
      best = p.h;
    }
    const double gap = s.dot(z) / static_cast<double>(m);
    if (gap < o.mu_end / static_cast<double>(m)) break;
    mu = o.mu_factor * gap;
  }
  evaluations += used - 1;
  if (!(best_T < T_start)) return false;
  h = best;
  return std::isfinite(h.sum());
}

}  // namespace armkit::detail
