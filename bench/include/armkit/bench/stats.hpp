#pragma once
/// @file
/// Summary statistics shared by the benchmarks.

#include <algorithm>
#include <cmath>
#include <vector>

namespace armkit::bench {

/// The p-quantile (0–1) of v by linear interpolation between order statistics; `if_empty` for
/// an empty v.
inline double percentile(std::vector<double> v, double p, double if_empty = std::nan("")) {
  if (v.empty()) return if_empty;
  std::sort(v.begin(), v.end());
  const double idx = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<size_t>(std::floor(idx)), hi = static_cast<size_t>(std::ceil(idx));
  return v[lo] + (idx - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace armkit::bench
