#include <algorithm>

#include "planner_impl.hpp"

namespace armkit::planning_detail {

void simplify_path(MotionPlanner::Impl& impl, const PlanProblem& problem, std::uint64_t seed,
                   std::vector<VecX>& path) {
  SplitMix64 rng{seed};
  const double search_step = problem.search_step;
  const MotionPlanner::Impl::Conservative mode(impl, problem.conservative);
  // Vertex reduction: connect each waypoint to the farthest later one it sees.
  std::vector<VecX> reduced{path.front()};
  size_t i = 0;
  while (i + 1 < path.size()) {
    size_t j = path.size() - 1;
    while (j > i + 1 && !impl.edge_free(path[i], path[j], search_step)) --j;
    reduced.push_back(path[j]);
    i = j;
  }
  path = std::move(reduced);
  // Random shortcuts between points on two different segments (not only waypoints). One
  // that buys less than kMinGain of the path's length is not checked and counts as a
  // failure; 3 failures in a row end shortcutting (docs/benchmark-log.md, "Shortcut stop").
  constexpr int kFailuresInARow = 3;
  constexpr double kMinGain = 0.01;
  const int attempts = std::min(2 * static_cast<int>(path.size()) + 10, 40);
  int failures_in_a_row = 0;
  double length = path_length(path);
  for (int a = 0; a < attempts && failures_in_a_row < kFailuresInARow && path.size() > 2 &&
                  seconds_since(problem.t0) < problem.deadline;
       ++a) {
    ++failures_in_a_row;
    const int n = static_cast<int>(path.size());
    // Segments s1 < s2 of the n - 1.
    const int s1 = static_cast<int>(rng.uniform() * (n - 2));
    const int s2 = s1 + 1 + static_cast<int>(rng.uniform() * (n - 2 - s1));
    const double u1 = rng.uniform(), u2 = rng.uniform();
    const VecX p1 = path[static_cast<size_t>(s1)] +
                    u1 * (path[static_cast<size_t>(s1) + 1] - path[static_cast<size_t>(s1)]);
    const VecX p2 = path[static_cast<size_t>(s2)] +
                    u2 * (path[static_cast<size_t>(s2) + 1] - path[static_cast<size_t>(s2)]);
    // Shorter only if the new segment replaces a longer stretch.
    double old_len = (path[static_cast<size_t>(s1) + 1] - p1).norm() +
                     (p2 - path[static_cast<size_t>(s2)]).norm();
    for (int k = s1 + 1; k < s2; ++k)
      old_len += (path[static_cast<size_t>(k) + 1] - path[static_cast<size_t>(k)]).norm();
    const double gain = old_len - (p2 - p1).norm();
    if (gain < kMinGain * length) continue;
    if (!impl.valid_group(impl.group_of(p1).data()) || !impl.valid_group(impl.group_of(p2).data()))
      continue;
    if (!impl.edge_free(p1, p2, search_step)) continue;
    failures_in_a_row = 0;
    length -= gain;
    std::vector<VecX> np(path.begin(), path.begin() + s1 + 1);
    if ((p1 - np.back()).norm() > 1e-12) np.push_back(p1);
    np.push_back(p2);
    // The rest of the path from the end of s2's segment, not twice the same point.
    int rest = s2 + 1;
    if ((path[static_cast<size_t>(rest)] - p2).norm() <= 1e-12)
      np.back() = path[static_cast<size_t>(rest++)];
    for (int k = rest; k < n; ++k) np.push_back(path[static_cast<size_t>(k)]);
    path = std::move(np);
  }
}

}  // namespace armkit::planning_detail
