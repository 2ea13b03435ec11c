// armkit's RRT-Connect (src/planning/connect_search.hpp) in a plane: a goal at the bottom of a
// pocket whose only way out is a slit, with the checks counted and every returned edge checked
// again densely.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "connect_search.hpp"

namespace armkit::planning_detail {
namespace {

// The unit square [0, 1]²; a pocket x ∈ [0.6, 0.9], y ∈ [0.1, 0.9] with walls 0.02 thick, open
// only through a slit of `slit` at the middle of its left wall.
struct Pocket {
  double slit = 0.03;
  bool free(const double* q) const {
    const double x = q[0], y = q[1];
    const auto in = [&](double x0, double x1, double y0, double y1) {
      return x >= x0 && x <= x1 && y >= y0 && y <= y1;
    };
    if (in(0.58, 0.60, 0.1, 0.9) && std::abs(y - 0.5) > 0.5 * slit) return false;  // left
    if (in(0.90, 0.92, 0.1, 0.9)) return false;                                    // right
    if (in(0.58, 0.92, 0.08, 0.10) || in(0.58, 0.92, 0.90, 0.92)) return false;    // bottom, top
    return true;
  }
  // The interior of a→b at 1e-3 steps.
  bool segment(const double* a, const double* b) const {
    const double d = std::hypot(b[0] - a[0], b[1] - a[1]);
    const int n = std::max(1, static_cast<int>(std::ceil(d / 1e-3)));
    for (int k = 1; k < n; ++k) {
      const double t = static_cast<double>(k) / n;
      const double q[2] = {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])};
      if (!free(q)) return false;
    }
    return true;
  }
};

struct SearchRun {
  std::vector<std::vector<double>> path;
  std::uint64_t iterations = 0;
  std::uint64_t checks = 0;
};

SearchRun run(const Pocket& pocket, ConnectSearchSettings settings, std::uint64_t max_iterations) {
  SearchRun r;
  ConnectSearch search(
      2, {0.0, 0.0}, {1.0, 1.0},
      [&](const double* q) {
        ++r.checks;
        return pocket.free(q);
      },
      [&](const double* a, const double* b) {
        ++r.checks;
        return pocket.segment(a, b);
      });
  r.path = search.solve(
      {0.1, 0.5}, {{0.8, 0.5}}, settings, [&] { return r.iterations >= max_iterations; },
      r.iterations);
  return r;
}

void expect_free_path(const Pocket& pocket, const std::vector<std::vector<double>>& path) {
  ASSERT_GE(path.size(), 2u);
  EXPECT_DOUBLE_EQ(path.front()[0], 0.1);
  EXPECT_DOUBLE_EQ(path.back()[0], 0.8);
  for (size_t k = 0; k < path.size(); ++k) {
    EXPECT_TRUE(pocket.free(path[k].data())) << "waypoint " << k;
    if (k > 0) {
      EXPECT_TRUE(pocket.segment(path[k - 1].data(), path[k].data())) << "edge " << k;
    }
  }
}

TEST(ConnectSearch, LeavesAPocketThroughItsSlit) {
  const Pocket pocket;
  ConnectSearchSettings s;
  s.range = 0.1;
  s.domain_radius = 0.2;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    s.seed = seed;
    const SearchRun r = run(pocket, s, 200000);
    expect_free_path(pocket, r.path);
    // The way out is through the slit: some waypoint or edge crosses x = 0.59 near y = 0.5.
    bool through = false;
    for (size_t k = 1; k < r.path.size(); ++k) {
      const auto &a = r.path[k - 1], &b = r.path[k];
      if ((a[0] - 0.59) * (b[0] - 0.59) <= 0.0 && std::abs(a[0] - b[0]) > 1e-12) {
        const double t = (0.59 - a[0]) / (b[0] - a[0]);
        through |= std::abs(a[1] + t * (b[1] - a[1]) - 0.5) <= 0.015;
      }
    }
    EXPECT_TRUE(through) << "seed " << seed;
  }
}

TEST(ConnectSearch, TheSameSeedGivesTheSamePath) {
  const Pocket pocket;
  ConnectSearchSettings s;
  s.range = 0.1;
  s.seed = 42;
  const SearchRun a = run(pocket, s, 200000), b = run(pocket, s, 200000);
  ASSERT_FALSE(a.path.empty());
  EXPECT_EQ(a.path, b.path);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.checks, b.checks);
  s.seed = 43;
  EXPECT_NE(run(pocket, s, 200000).path, a.path);
}

TEST(ConnectSearch, StopsWhenTheConditionSaysAndReturnsNoPath) {
  Pocket closed;
  closed.slit = 0.0;  // no way in
  ConnectSearchSettings s;
  s.range = 0.1;
  const SearchRun r = run(closed, s, 3000);
  EXPECT_TRUE(r.path.empty());
  EXPECT_EQ(r.iterations, 3000u);
}

TEST(ConnectSearch, ScannedAndGnatNearestNodesGiveTheSameSearch) {
  // A narrow slit keeps the trees growing past the scan's limit: the scan, the GNAT from the
  // first node on, and a switch to it in the middle must pick the same nodes all along.
  Pocket pocket;
  pocket.slit = 0.01;
  ConnectSearchSettings s;
  s.range = 0.05;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    s.seed = seed;
    s.scanned_nodes = 1 << 30;
    const SearchRun scan = run(pocket, s, 200000);
    ASSERT_FALSE(scan.path.empty());
    ASSERT_GT(scan.iterations, 1000u) << "the trees stayed small: no switch to the GNAT was tested";
    for (int limit : {0, 40}) {
      s.scanned_nodes = limit;
      const SearchRun other = run(pocket, s, 200000);
      EXPECT_EQ(other.path, scan.path) << "seed " << seed << ", limit " << limit;
      EXPECT_EQ(other.iterations, scan.iterations) << "seed " << seed << ", limit " << limit;
      EXPECT_EQ(other.checks, scan.checks) << "seed " << seed << ", limit " << limit;
    }
  }
}

TEST(ConnectSearch, DynamicDomainsNeedFewerChecksInAPocket) {
  // Summed over seeds, so that one lucky run does not decide.
  const Pocket pocket;
  ConnectSearchSettings off, on;
  off.range = on.range = 0.1;
  on.domain_radius = 0.2;
  std::uint64_t checks_off = 0, checks_on = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    off.seed = on.seed = seed;
    const SearchRun a = run(pocket, off, 400000), b = run(pocket, on, 400000);
    ASSERT_FALSE(a.path.empty());
    ASSERT_FALSE(b.path.empty());
    checks_off += a.checks;
    checks_on += b.checks;
  }
  EXPECT_LT(checks_on, checks_off);
}

}  // namespace
}  // namespace armkit::planning_detail
