#pragma once
// Private: a symmetric positive definite band matrix and its Cholesky factor, for the Newton
// systems of the interior-point solvers (knot times, the jerk-limited reference).

#include <algorithm>
#include <cmath>

#include "armkit/core/types.hpp"

namespace armkit::detail {

// A symmetric positive definite band matrix, its lower band stored: a(d, c) = A(c + d, c) for
// d = 0 … bw. Factored in place (Cholesky, L in the same band).
struct Band {
  int n = 0, bw = 0;
  MatX a;
  void reset(int size, int bandwidth) {
    n = size;
    bw = std::min(bandwidth, size - 1);
    a.setZero(bw + 1, n);
  }
  void add(int r, int c, double v) { a(r - c, c) += v; }  // r ≥ c, r − c ≤ bw
  bool factor() {
    for (int j = 0; j < n; ++j) {
      double s = a(0, j);
      for (int k = std::max(0, j - bw); k < j; ++k) s -= a(j - k, k) * a(j - k, k);
      if (!(s > 0.0)) return false;
      const double d = std::sqrt(s);
      a(0, j) = d;
      for (int i = j + 1; i <= std::min(n - 1, j + bw); ++i) {
        double t = a(i - j, j);
        for (int k = std::max(0, i - bw); k < j; ++k) t -= a(i - k, k) * a(j - k, k);
        a(i - j, j) = t / d;
      }
    }
    return true;
  }
  void solve(VecX& x) const {
    for (int i = 0; i < n; ++i) {
      double s = x[i];
      for (int k = std::max(0, i - bw); k < i; ++k) s -= a(i - k, k) * x[k];
      x[i] = s / a(0, i);
    }
    for (int i = n - 1; i >= 0; --i) {
      double s = x[i];
      for (int k = i + 1; k <= std::min(n - 1, i + bw); ++k) s -= a(k - i, i) * x[k];
      x[i] = s / a(0, i);
    }
  }
};

}  // namespace armkit::detail
