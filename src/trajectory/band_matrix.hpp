#pragma once
// Private: a symmetric positive definite band matrix and its Cholesky factor, for the Newton
// systems of the interior-point solvers (knot times, the jerk-limited reference).

#include <algorithm>
#include <cmath>
#include <cstddef>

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
  // The loops below address the band through a local pointer and leading dimension (the same
  // operations in the same order as through a(d, c), which the compiler re-reads after every
  // store).
  bool factor() {
    double* A = a.data();
    const int ld = bw + 1;
    for (int j = 0; j < n; ++j) {
      double* cj = A + static_cast<std::ptrdiff_t>(j) * ld;  // column j: A(j + d, j) at cj[d]
      double s = cj[0];
      for (int k = std::max(0, j - bw); k < j; ++k) {
        const double l = A[static_cast<std::ptrdiff_t>(k) * ld + (j - k)];
        s -= l * l;
      }
      if (!(s > 0.0)) return false;
      const double d = std::sqrt(s);
      cj[0] = d;
      for (int i = j + 1; i <= std::min(n - 1, j + bw); ++i) {
        double t = cj[i - j];
        for (int k = std::max(0, i - bw); k < j; ++k) {
          const double* ck = A + static_cast<std::ptrdiff_t>(k) * ld;
          t -= ck[i - k] * ck[j - k];
        }
        cj[i - j] = t / d;
      }
    }
    return true;
  }
  void solve(VecX& x) const {
    const double* A = a.data();
    const int ld = bw + 1;
    double* v = x.data();
    for (int i = 0; i < n; ++i) {
      double s = v[i];
      for (int k = std::max(0, i - bw); k < i; ++k)
        s -= A[static_cast<std::ptrdiff_t>(k) * ld + (i - k)] * v[k];
      v[i] = s / A[static_cast<std::ptrdiff_t>(i) * ld];
    }
    for (int i = n - 1; i >= 0; --i) {
      const double* ci = A + static_cast<std::ptrdiff_t>(i) * ld;
      double s = v[i];
      for (int k = i + 1; k <= std::min(n - 1, i + bw); ++k) s -= ci[k - i] * v[k];
      v[i] = s / ci[0];
    }
  }
};

}  // namespace armkit::detail
