#include "spline_core.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <type_traits>

namespace armkit::detail {

RestSplineWork::RestSplineWork(int dof_, int num_waypoints)
    : dof(dof_),
      n(num_waypoints),
      N(num_waypoints + 1),
      Q(dof_, num_waypoints + 2),
      M(dof_, num_waypoints + 2),
      V(dof_, num_waypoints + 2),
      diag_(static_cast<size_t>(num_waypoints)),
      sub_(static_cast<size_t>(num_waypoints)),
      sup_(static_cast<size_t>(num_waypoints)),
      du2_(static_cast<size_t>(num_waypoints)),
      pivot_(static_cast<size_t>(num_waypoints)),
      a_diag_(static_cast<size_t>(num_waypoints)),
      a_sub_(static_cast<size_t>(num_waypoints)),
      a_sup_(static_cast<size_t>(num_waypoints)) {}

// Unknowns: accelerations M_1 … M_{N−1} (M_0 = M_N = 0). The extra knots Q_1 and Q_{N−1} follow
// from zero end velocity: Q_1 = Q_0 + h_0²·M_1/6 and Q_{N−1} = Q_N + h_{N−1}²·M_{N−1}/6. Velocity
// continuity at knot k gives the tridiagonal row
//   h_{k−1} M_{k−1} + 2(h_{k−1}+h_k) M_k + h_k M_{k+1} = 6[(Q_{k+1}−Q_k)/h_k −
//   (Q_k−Q_{k−1})/h_{k−1}]
// with the extra knots substituted. Factored with partial pivoting (LAPACK dgttrf's scheme),
// since the substitution can break diagonal dominance; the factors stay for apply_inverse().
namespace {

// Calls f(std::integral_constant<int, D>) with D = n for 6 and 7 joints (the loops unrolled) and
// D = 0 (n entries) otherwise.
template <class F>
void with_width(int n, F&& f) {
  switch (n) {
    case 6:
      f(std::integral_constant<int, 6>{});
      return;
    case 7:
      f(std::integral_constant<int, 7>{});
      return;
    default:
      f(std::integral_constant<int, 0>{});
  }
}

// out = a·x + b·y + c·z over n = D entries (D > 0: unrolled, computed before the stores so that
// they vectorise; D = 0: n entries).
template <int D>
void combine3(int n, double a, const double* x, double b, const double* y, double c,
              const double* z, double* out) {
  if constexpr (D > 0) {
    double o[D];
    for (int j = 0; j < D; ++j) o[j] = a * x[j] + b * y[j] + c * z[j];
    for (int j = 0; j < D; ++j) out[j] = o[j];
  } else {
    for (int j = 0; j < n; ++j) out[j] = a * x[j] + b * y[j] + c * z[j];
  }
}
void combine3(int n, double a, const double* x, double b, const double* y, double c,
              const double* z, double* out) {
  with_width(n, [&](auto w) { combine3<decltype(w)::value>(n, a, x, b, y, c, z, out); });
}

// v = (q1 − q0)/h − c6·(2·m0 + m1) over n = D entries, as combine3.
template <int D>
void knot_velocity(int n, double h, double c6, const double* q0, const double* q1, const double* m0,
                   const double* m1, double* v) {
  if constexpr (D > 0) {
    double o[D];
    for (int j = 0; j < D; ++j) o[j] = (q1[j] - q0[j]) / h - c6 * (2.0 * m0[j] + m1[j]);
    for (int j = 0; j < D; ++j) v[j] = o[j];
  } else {
    for (int j = 0; j < n; ++j) v[j] = (q1[j] - q0[j]) / h - c6 * (2.0 * m0[j] + m1[j]);
  }
}
void knot_velocity(int n, double h, double c6, const double* q0, const double* q1, const double* m0,
                   const double* m1, double* v) {
  with_width(n, [&](auto w) { knot_velocity<decltype(w)::value>(n, h, c6, q0, q1, m0, m1, v); });
}

// y = y − l·x, and x = (x − u·x1 − u2·x2) / d (x1, x2 may be x), over n = D entries, as
// combine3.
template <int D>
void eliminate(int n, double l, const double* x, double* y) {
  if constexpr (D > 0) {
    double o[D];
    for (int j = 0; j < D; ++j) o[j] = y[j] - l * x[j];
    for (int j = 0; j < D; ++j) y[j] = o[j];
  } else {
    for (int j = 0; j < n; ++j) y[j] -= l * x[j];
  }
}
void eliminate(int n, double l, const double* x, double* y) {
  with_width(n, [&](auto w) { eliminate<decltype(w)::value>(n, l, x, y); });
}
template <int D>
void back_substitute(int n, double d, double u, const double* x1, double u2, const double* x2,
                     double* x) {
  if constexpr (D > 0) {
    double o[D];
    for (int j = 0; j < D; ++j) o[j] = (x[j] - u * x1[j] - u2 * x2[j]) / d;
    for (int j = 0; j < D; ++j) x[j] = o[j];
  } else {
    for (int j = 0; j < n; ++j) x[j] = (x[j] - u * x1[j] - u2 * x2[j]) / d;
  }
}
void back_substitute(int n, double d, double u, const double* x1, double u2, const double* x2,
                     double* x) {
  with_width(n, [&](auto w) { back_substitute<decltype(w)::value>(n, d, u, x1, u2, x2, x); });
}

}  // namespace

bool RestSplineWork::solve(const MatX& P, const double* h) {
  const int m = N - 1;  // equations
  Q.col(0) = P.col(0);
  Q.col(N) = P.col(n - 1);
  for (int k = 2; k <= N - 2; ++k) Q.col(k) = P.col(k - 1);
  // The right-hand side of equation r (all joints) goes straight into M.col(r + 1), where the
  // solve leaves M_{r+1}: every row operation below is on contiguous dof-vectors.
  const auto rhs = [this](int r) { return M.col(r + 1).data(); };
  for (int r = 0; r < m; ++r) {
    const int k = r + 1;
    const double hl = h[k - 1], hr = h[k];
    diag_[static_cast<size_t>(r)] = 2.0 * (hl + hr);
    sub_[static_cast<size_t>(r)] = (k - 1 >= 1) ? hl : 0.0;      // coefficient of M_{k−1}
    sup_[static_cast<size_t>(r)] = (k + 1 <= N - 1) ? hr : 0.0;  // coefficient of M_{k+1}
    double* out = rhs(r);
    const int idx[3] = {k - 1, k, k + 1};
    const double w[3] = {6.0 / hl, -6.0 * (1.0 / hl + 1.0 / hr), 6.0 / hr};
    if (k - 1 > 1 && k + 1 < N - 1) {  // no extra knot in this row: the three terms at once
      const double *q0 = Q.col(k - 1).data(), *q1 = Q.col(k).data(), *q2 = Q.col(k + 1).data();
      combine3(dof, w[0], q0, w[1], q1, w[2], q2, out);
      continue;
    }
    std::fill(out, out + dof, 0.0);
    for (int t = 0; t < 3; ++t) {
      const int j = idx[t];
      if (j == 1 || j == N - 1) {
        const int base = (j == 1) ? 0 : N;
        const double hb = (j == 1) ? h[0] : h[N - 1];
        const double* q = Q.col(base).data();
        for (int c = 0; c < dof; ++c) out[c] += w[t] * q[c];
        const double c = -w[t] * hb * hb / 6.0;  // moves to the left-hand side on M_j
        const int col = j - 1;                   // unknown index of M_j
        if (col == r)
          diag_[static_cast<size_t>(r)] += c;
        else if (col == r - 1)
          sub_[static_cast<size_t>(r)] += c;
        else
          sup_[static_cast<size_t>(r)] += c;
      } else {
        const double* q = Q.col(j).data();
        for (int c = 0; c < dof; ++c) out[c] += w[t] * q[c];
      }
    }
  }
  a_diag_ = diag_;
  a_sub_ = sub_;
  a_sup_ = sup_;
  if (!factor()) return false;
  // tri_apply's steps, on the columns of M.
  for (int i = 0; i < m - 1; ++i) {
    double *x = rhs(i), *y = rhs(i + 1);
    const double l = sub_[static_cast<size_t>(i) + 1];
    if (pivot_[static_cast<size_t>(i)] == 0) {
      eliminate(dof, l, x, y);
    } else {
      for (int c = 0; c < dof; ++c) {
        const double t = x[c];
        x[c] = y[c];
        y[c] = t - l * y[c];
      }
    }
  }
  for (int i = m - 1; i >= 0; --i) {
    double* x = rhs(i);
    const double d = diag_[static_cast<size_t>(i)];
    const double u = i + 1 < m ? sup_[static_cast<size_t>(i)] : 0.0;
    const double u2 = i + 2 < m ? du2_[static_cast<size_t>(i)] : 0.0;
    const double* x1 = i + 1 < m ? rhs(i + 1) : x;
    const double* x2 = i + 2 < m ? rhs(i + 2) : x;
    back_substitute(dof, d, u, x1, u2, x2, x);
  }
  M.col(0).setZero();
  M.col(N).setZero();
  // Every entry finite: x·0 is 0 for a finite x and NaN otherwise, so the sum is NaN exactly
  // when one is not (one pass without a test per entry).
  double nonfinite = 0.0;
  for (Eigen::Index e = 0; e < M.size(); ++e) nonfinite += M.data()[e] * 0.0;
  if (nonfinite != 0.0) return false;
  Q.col(1) = Q.col(0) + (h[0] * h[0] / 6.0) * M.col(1);
  Q.col(N - 1) = Q.col(N) + (h[N - 1] * h[N - 1] / 6.0) * M.col(N - 1);
  // V_k = (Q_{k+1} − Q_k)/h_k − h_k/6·(2M_k + M_{k+1}), column by column through pointers (an
  // Eigen expression per column costs more than its dof operations).
  for (int k = 0; k < N; ++k) {
    const double hk = h[k], c6 = hk / 6.0;
    const double *q0 = Q.col(k).data(), *q1 = Q.col(k + 1).data();
    const double *m0 = M.col(k).data(), *m1 = M.col(k + 1).data();
    knot_velocity(dof, hk, c6, q0, q1, m0, m1, V.col(k).data());
  }
  V.col(N).setZero();
  return true;
}

namespace {

// dgttrf on the m rows of a tridiagonal system: sub[r] is A[r][r−1], so the multiplier of row
// i + 1 goes to sub[i + 1]; a row interchange moves fill-in to the second superdiagonal du2.
bool tri_factor(int m, double* sub, double* diag, double* sup, double* du2, unsigned char* piv) {
  auto dl = [sub](int i) -> double& { return sub[i + 1]; };
  std::fill(du2, du2 + m, 0.0);
  for (int i = 0; i < m - 1; ++i) {
    if (std::abs(diag[i]) >= std::abs(dl(i))) {
      if (diag[i] == 0.0) return false;
      const double fact = dl(i) / diag[i];
      dl(i) = fact;
      diag[i + 1] -= fact * sup[i];
      piv[i] = 0;
    } else {
      const double fact = diag[i] / dl(i);
      diag[i] = dl(i);
      dl(i) = fact;
      const double temp = sup[i];
      sup[i] = diag[i + 1];
      diag[i + 1] = temp - fact * diag[i + 1];
      if (i < m - 2) {
        du2[i] = sup[i + 1];
        sup[i + 1] = -fact * sup[i + 1];
      }
      piv[i] = 1;
    }
  }
  return diag[m - 1] != 0.0;
}

// Solves with the factors of tri_factor, B (m rows) in place.
void tri_apply(int m, const double* sub, const double* diag, const double* sup, const double* du2,
               const unsigned char* piv, Eigen::Ref<MatX> B) {
  for (int i = 0; i < m - 1; ++i) {
    if (piv[i] == 0) {
      B.row(i + 1) -= sub[i + 1] * B.row(i);
    } else {
      for (Eigen::Index c = 0; c < B.cols(); ++c) {
        const double temp = B(i, c);
        B(i, c) = B(i + 1, c);
        B(i + 1, c) = temp - sub[i + 1] * B(i, c);
      }
    }
  }
  B.row(m - 1) /= diag[m - 1];
  if (m >= 2) B.row(m - 2) = (B.row(m - 2) - sup[m - 2] * B.row(m - 1)) / diag[m - 2];
  for (int i = m - 3; i >= 0; --i)
    B.row(i) = (B.row(i) - sup[i] * B.row(i + 1) - du2[i] * B.row(i + 2)) / diag[i];
}

// dM's columns 0 … m − 1 (from `out`, dof entries each) from the window's solutions x (two per
// row, interleaved) and the two rows g0, g1 of ∂F/∂h_i: dM = −(x0·g0 + x1·g1). D = dof, or 0
// for any dof (the loops then run to `dof`).
template <int D>
void window_accelerations(int m, int dof, const double* x, const double* g0, const double* g1,
                          double* out) {
  if constexpr (D > 0) {
    // Local copies, which the stores into dM cannot alias: they stay in registers.
    double a[D], b[D];
    for (int j = 0; j < D; ++j) {
      a[j] = g0[j];
      b[j] = g1[j];
    }
    for (int r = 0; r < m; ++r, out += D) {
      const double x0 = x[2 * r], x1 = x[2 * r + 1];
      double o[D];
      for (int j = 0; j < D; ++j) o[j] = -(x0 * a[j] + x1 * b[j]);
      for (int j = 0; j < D; ++j) out[j] = o[j];
    }
  } else {
    for (int r = 0; r < m; ++r, out += dof) {
      const double x0 = x[2 * r], x1 = x[2 * r + 1];
      for (int j = 0; j < dof; ++j) out[j] = -(x0 * g0[j] + x1 * g1[j]);
    }
  }
}

// The curvature part of dV_k = −h_k/6·(2·dM_k + dM_{k+1}) for k = first … last (column-major,
// dof rows), D as in window_accelerations.
template <int D>
void window_curvature(int first, int last, int dof, const double* h, const double* dM, double* dV) {
  const int d = D > 0 ? D : dof;
  for (int k = first; k <= last; ++k) {
    const double c6 = h[k] / 6.0;
    const double* m0 = dM + static_cast<std::ptrdiff_t>(k) * d;
    const double* m1 = m0 + d;
    double* v = dV + static_cast<std::ptrdiff_t>(k) * d;
    if constexpr (D > 0) {
      double o[D];  // computed before the stores, which cannot then alias dM
      for (int j = 0; j < D; ++j) o[j] = -c6 * (2.0 * m0[j] + m1[j]);
      for (int j = 0; j < D; ++j) v[j] = o[j];
    } else {
      for (int j = 0; j < d; ++j) v[j] = -c6 * (2.0 * m0[j] + m1[j]);
    }
  }
}

}  // namespace

bool RestSplineWork::factor() {
  return tri_factor(N - 1, sub_.data(), diag_.data(), sup_.data(), du2_.data(), pivot_.data());
}

void RestSplineWork::apply_inverse(MatX& B) const {
  tri_apply(N - 1, sub_.data(), diag_.data(), sup_.data(), du2_.data(), pivot_.data(),
            B.topRows(N - 1));
}

// dM/dh_i and dV/dh_i into dM, dV. The system F(z, h) = 0 of the knot accelerations
// z = (M_1 … M_{N−1}) gives dz/dh_i = −A⁻¹ ∂F/∂h_i, where ∂F/∂h_i holds z fixed but includes
// the extra knots' dependence on h (Q_1 on h_0, Q_{N−1} on h_{N−1}).
void RestSplineWork::sensitivities(const double* h, int i, MatX& G, MatX& dM, MatX& dV) const {
  G.setZero(N - 1, dof);
  dM.resize(dof, N + 1);
  dV.resize(dof, N + 1);
  // Row r of G is equation k = r + 1.
  if (i >= 1 && i <= N - 1) {  // equation k = i, through h_k
    const int k = i;
    G.row(k - 1) +=
        (2.0 * M.col(k) + M.col(k + 1) + 6.0 * (Q.col(k + 1) - Q.col(k)) / (h[k] * h[k]))
            .transpose();
  }
  if (i + 1 <= N - 1) {  // equation k = i + 1, through h_{k−1}
    const int k = i + 1;
    G.row(k - 1) +=
        (M.col(k - 1) + 2.0 * M.col(k) - 6.0 * (Q.col(k) - Q.col(k - 1)) / (h[k - 1] * h[k - 1]))
            .transpose();
  }
  if (i == 0) {  // Q_1 = Q_0 + h_0² M_1 / 6
    const VecX dq = h[0] / 3.0 * M.col(1);
    G.row(0) += ((6.0 / h[1] + 6.0 / h[0]) * dq).transpose();
    if (N - 1 >= 2) G.row(1) += (-6.0 / h[1] * dq).transpose();
  }
  if (i == N - 1) {  // Q_{N−1} = Q_N + h_{N−1}² M_{N−1} / 6
    const VecX dq = h[N - 1] / 3.0 * M.col(N - 1);
    G.row(N - 2) += ((6.0 / h[N - 1] + 6.0 / h[N - 2]) * dq).transpose();
    if (N - 2 >= 1) G.row(N - 3) += (-6.0 / h[N - 2] * dq).transpose();
  }
  apply_inverse(G);
  dM.col(0).setZero();
  dM.col(N).setZero();
  for (int k = 1; k <= N - 1; ++k) dM.col(k) = -G.row(k - 1).transpose();
  // Knot positions: only the two extra knots move with h.
  VecX dq1 = (h[0] * h[0] / 6.0) * dM.col(1);
  if (i == 0) dq1 += h[0] / 3.0 * M.col(1);
  VecX dqn = (h[N - 1] * h[N - 1] / 6.0) * dM.col(N - 1);
  if (i == N - 1) dqn += h[N - 1] / 3.0 * M.col(N - 1);
  // V_k = (Q_{k+1} − Q_k)/h_k − h_k/6·(2M_k + M_{k+1}); no temporaries (one call per h_i and
  // optimiser evaluation).
  for (int k = 0; k < N; ++k) {
    const VecX* up = (k + 1 == 1) ? &dq1 : (k + 1 == N - 1) ? &dqn : nullptr;  // dQ_{k+1}
    const VecX* at = (k == 1) ? &dq1 : (k == N - 1) ? &dqn : nullptr;          // dQ_k
    auto out = dV.col(k);
    const auto curvature = (h[k] / 6.0) * (2.0 * dM.col(k) + dM.col(k + 1));
    if (up && at)
      out = (*up - *at) / h[k] - curvature;
    else if (up)
      out = *up / h[k] - curvature;
    else if (at)
      out = -*at / h[k] - curvature;
    else
      out = -curvature;
    if (k == i)
      out -= (Q.col(k + 1) - Q.col(k)) / (h[k] * h[k]) + (2.0 * M.col(k) + M.col(k + 1)) / 6.0;
  }
  dV.col(N).setZero();
}

// As sensitivities(), on the rows lo … hi of the system only: ∂F/∂h_i has its nonzero rows in
// two neighbouring rows a, a + 1 (i − 1 and i inside, 0 and 1 or N − 3 and N − 2 at the ends,
// where the extra knots move), and the window's sub-system (the couplings to rows outside
// dropped) stands for A⁻¹, whose entries decay geometrically with the distance to the diagonal.
// The window is solved for the two unit vectors e_a, e_{a+1} (scalars), and every joint's
// derivative is their combination with its two entries of ∂F/∂h_i.
void RestSplineWork::local_sensitivities(const double* h, int i, int width, MatX& dM, MatX& dV,
                                         int& first, int& last) const {
  const int lo = std::max(0, i - 2 - width), hi = std::min(N - 2, i + 1 + width);
  const int m = hi - lo + 1;
  const auto um = static_cast<size_t>(m);
  w_diag_.resize(um);
  w_sub_.resize(um);
  w_sup_.resize(um);
  w_du2_.resize(um);
  w_pivot_.resize(um);
  std::copy(a_diag_.begin() + lo, a_diag_.begin() + lo + m, w_diag_.begin());
  std::copy(a_sub_.begin() + lo, a_sub_.begin() + lo + m, w_sub_.begin());
  std::copy(a_sup_.begin() + lo, a_sup_.begin() + lo + m, w_sup_.begin());
  // The two rows of ∂F/∂h_i (row = equation k − 1 of knot k), g0 on row a and g1 on row a + 1.
  const int a = std::max(0, std::min(i - 1, N - 3));
  if (w_B_.rows() != dof || w_B_.cols() < std::max(N, 2)) w_B_.resize(dof, std::max(N, 2));
  double* g0 = w_B_.col(0).data();
  double* g1 = w_B_.col(1).data();
  std::fill(g0, g0 + dof, 0.0);
  std::fill(g1, g1 + dof, 0.0);
  auto add = [&](int row, double cm0, int k0, double cm1, int k1, double cq, int qa, int qb) {
    double* out = row == a ? g0 : g1;
    for (int j = 0; j < dof; ++j)
      out[j] += cm0 * M(j, k0) + cm1 * M(j, k1) + cq * (Q(j, qa) - Q(j, qb));
  };
  if (i >= 1 && i <= N - 1) add(i - 1, 2.0, i, 1.0, i + 1, 6.0 / (h[i] * h[i]), i + 1, i);
  if (i + 1 <= N - 1) add(i, 1.0, i, 2.0, i + 1, -6.0 / (h[i] * h[i]), i + 1, i);
  if (i == 0) {  // Q_1 = Q_0 + h_0² M_1 / 6
    const double c = h[0] / 3.0;
    add(0, c * (6.0 / h[1] + 6.0 / h[0]), 1, 0.0, 1, 0.0, 0, 0);
    if (N - 1 >= 2) add(1, c * (-6.0 / h[1]), 1, 0.0, 1, 0.0, 0, 0);
  }
  if (i == N - 1) {  // Q_{N−1} = Q_N + h_{N−1}² M_{N−1} / 6
    const double c = h[N - 1] / 3.0;
    add(N - 2, c * (6.0 / h[N - 1] + 6.0 / h[N - 2]), N - 1, 0.0, N - 1, 0.0, 0, 0);
    if (N - 2 >= 1) add(N - 3, c * (-6.0 / h[N - 2]), N - 1, 0.0, N - 1, 0.0, 0, 0);
  }
  if (!tri_factor(m, w_sub_.data(), w_diag_.data(), w_sup_.data(), w_du2_.data(),
                  w_pivot_.data())) {
    first = 0;
    last = -1;
    return;
  }
  // x (window row r: x[2r], x[2r+1]) solves the window for e_{a−lo} and e_{a+1−lo}: dgttrs
  // on two right-hand sides. Both are zero above row a − lo, so the forward sweep starts at
  // its step a − lo − 1 (the first that can move a nonzero entry, by a row interchange).
  w_x_.assign(2 * um, 0.0);
  double* x = w_x_.data();
  x[2 * (a - lo)] = 1.0;
  if (a + 1 <= hi) x[2 * (a + 1 - lo) + 1] = 1.0;
  for (int r = std::max(0, a - lo - 1); r < m - 1; ++r) {
    double *u = x + 2 * r, *v = x + 2 * r + 2;
    const double l = w_sub_[static_cast<size_t>(r) + 1];
    if (w_pivot_[static_cast<size_t>(r)] == 0) {
      v[0] -= l * u[0];
      v[1] -= l * u[1];
    } else {
      for (int c = 0; c < 2; ++c) {
        const double t = u[c];
        u[c] = v[c];
        v[c] = t - l * v[c];
      }
    }
  }
  for (int r = m - 1; r >= 0; --r) {
    double* u = x + 2 * r;
    const double d = w_diag_[static_cast<size_t>(r)];
    const double s1 = r + 1 < m ? w_sup_[static_cast<size_t>(r)] : 0.0;
    const double s2 = r + 2 < m ? w_du2_[static_cast<size_t>(r)] : 0.0;
    const double* u1 = r + 1 < m ? u + 2 : u;
    const double* u2 = r + 2 < m ? u + 4 : u;
    for (int c = 0; c < 2; ++c) u[c] = (u[c] - s1 * u1[c] - s2 * u2[c]) / d;
  }
  // Knot accelerations lo + 1 … hi + 1 from the window, the two beyond it taken as unmoved.
  dM.col(lo).setZero();
  with_width(dof, [&](auto w) {
    window_accelerations<decltype(w)::value>(m, dof, x, g0, g1, dM.col(lo + 1).data());
  });
  if (hi + 2 <= N) dM.col(hi + 2).setZero();
  first = lo;
  last = hi + 1;
  // V_k = (Q_{k+1} − Q_k)/h_k − h_k/6·(2M_k + M_{k+1}); the extra knots Q_1 (on h_0 and M_1)
  // and Q_{N−1} (on h_{N−1} and M_{N−1}) move too.
  const bool has1 = lo == 0, hasn = hi == N - 2;
  with_width(dof, [&](auto w) {
    window_curvature<decltype(w)::value>(first, last, dof, h, dM.data(), dV.data());
  });
  // Only knots 0, 1, N − 2, N − 1 and i take a term beyond the curvature: those columns, in
  // increasing order (each once), instead of a test per column.
  int cand[5] = {i, 0, 1, N - 2, N - 1};
  const int count = first > 1 && last < N - 2 ? 1 : 5;  // away from the ends: i alone
  std::sort(cand, cand + count);
  for (int c = 0; c < count; ++c) {
    const int k = cand[c];
    if (k < first || k > last || (c > 0 && k == cand[c - 1])) continue;
    const double hk = h[k];
    double* v = dV.col(k).data();
    if (k + 1 == 1 || k == 1)
      for (int j = 0; j < dof; ++j) {
        double dq1 = has1 ? (h[0] * h[0] / 6.0) * dM(j, 1) : 0.0;
        if (i == 0) dq1 += h[0] / 3.0 * M(j, 1);
        v[j] += (k + 1 == 1 ? dq1 : -dq1) / hk;
      }
    if (k + 1 == N - 1 || k == N - 1)
      for (int j = 0; j < dof; ++j) {
        double dqn = hasn ? (h[N - 1] * h[N - 1] / 6.0) * dM(j, N - 1) : 0.0;
        if (i == N - 1) dqn += h[N - 1] / 3.0 * M(j, N - 1);
        v[j] += (k + 1 == N - 1 ? dqn : -dqn) / hk;
      }
    if (k == i)
      for (int j = 0; j < dof; ++j)
        v[j] -= (Q(j, k + 1) - Q(j, k)) / (hk * hk) + (2.0 * M(j, k) + M(j, k + 1)) / 6.0;
  }
  if (last == N - 1) {
    dV.col(N).setZero();
    last = N;
  }
}

RestSplineWork::Ratios RestSplineWork::ratios(const double* h,
                                              const TrajectoryLimits& limits) const {
  Ratios r;
  const bool jerk = limits.has_jerk();
  // Joint by joint, so that each joint's limits are inverted once (the maxima do not depend on
  // the order).
  for (int j = 0; j < dof; ++j) {
    const double iv = 1.0 / limits.velocity[j], ia = 1.0 / limits.acceleration[j];
    const double jl = jerk ? limits.jerk[j] : 1.0;
    for (int k = 0; k < N; ++k) {
      const double m0 = M(j, k), m1 = M(j, k + 1);
      r.velocity = std::max(r.velocity, std::abs(V(j, k)) * iv);
      r.velocity = std::max(r.velocity, std::abs(interior_velocity(V(j, k), m0, m1, h[k])) * iv);
      r.acceleration = std::max(r.acceleration, std::abs(m0) * ia);
      if (jerk) r.jerk = std::max(r.jerk, std::abs(m1 - m0) / h[k] / jl);
    }
  }
  // Final knot: V = M = 0 by construction, nothing to add.
  return r;
}

CubicTrajectory RestSplineWork::trajectory(const double* h,
                                           const std::vector<std::string>& names) const {
  VecX t(N + 1);
  t[0] = 0.0;
  for (int k = 0; k < N; ++k) t[k + 1] = t[k] + h[k];
  MatX c(dof, 4 * N);
  for (int k = 0; k < N; ++k) {
    c.col(4 * k) = Q.col(k);
    c.col(4 * k + 1) = V.col(k);
    c.col(4 * k + 2) = 0.5 * M.col(k);
    c.col(4 * k + 3) = (M.col(k + 1) - M.col(k)) / (6.0 * h[k]);
  }
  return CubicTrajectory(names, std::move(t), std::move(c));
}

double feasibility_scale(const RestSplineWork::Ratios& r) {
  return std::max({r.velocity, std::sqrt(r.acceleration), std::cbrt(r.jerk)});
}

}  // namespace armkit::detail
