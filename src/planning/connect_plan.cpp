#include <algorithm>
#include <random>
#include <string>

#include "connect_search.hpp"
#include "planner_impl.hpp"

namespace armkit::planning_detail {

namespace {

/// The dynamic domain (rad) of a node whose extension towards a sample failed (see
/// connect_search.hpp). Measured (docs/benchmark-log.md): 3–4 rad is best on cage-like pockets
/// and no worse elsewhere; 6 rad rarely rejects a sample, 1–2 rad starves the trees.
constexpr double kDomainRadius = 4.0;

std::vector<double> group_vector(const MotionPlanner::Impl& impl, const VecX& q) {
  const VecX g = impl.group_of(q);
  return std::vector<double>(g.data(), g.data() + g.size());
}

}  // namespace

bool direct_motion(MotionPlanner::Impl& impl, const PlanProblem& problem, bool certify,
                   PlanResult& r) {
  const VecX& start = problem.start;
  const auto& goals = problem.goals;
  std::vector<size_t> order(goals.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return (goals[a] - start).norm() < (goals[b] - start).norm();
  });
  // The coarse step first: it finds most blocked motions with a fifth of the checks; then the
  // final check: the fine points (which skip those the coarse step covered), or the certificate,
  // which proves every point the fine check would sample.
  for (size_t i : order)
    if (impl.edge_free(start, goals[i], problem.search_step) &&
        impl.final_edge_free(start, goals[i], certify)) {
      r.status = PlanStatus::kSuccess;
      r.certified = certify && !impl.custom;
      r.path = {start, goals[i]};
      r.goal_index = problem.goal_ids[i];
      r.message = "direct motion";
      return true;
    }
  return false;
}

bool connect_plan(MotionPlanner::Impl& impl, const PlanProblem& problem,
                  const PlannerSettings& settings, PlanResult& r, std::vector<VecX>& path) {
  // armkit's own RRT-Connect with dynamic domains, on the coarse step (see connect_search.hpp).
  // Restarts: RRT-Connect's run time is heavy-tailed (a tree that grew into a pocket rarely gets
  // out), so a run that is not done after a budget of iterations starts afresh with new
  // samples, with budgets doubling. Iteration budgets keep seeded runs deterministic.
  const int dim = static_cast<int>(impl.positions.size());
  const double search_step = problem.search_step;
  ConnectSearchSettings cs;
  cs.range = param_or(settings, "range", 1.0);
  cs.domain_radius = param_or(settings, "domain_radius", kDomainRadius);
  const std::uint64_t base_seed = settings.seed ? *settings.seed : impl.seeds.next();
  ConnectSearch search(
      dim, problem.lower, problem.upper, [&](const double* q) { return impl.valid_group(q); },
      [&](const double* a, const double* b) { return impl.segment_free(a, b, dim, search_step); });
  const std::vector<double> gstart = group_vector(impl, problem.start);
  std::vector<std::vector<double>> ggoals;
  for (const auto& g : problem.goals) ggoals.push_back(group_vector(impl, g));
  const auto ts = Clock::now();
  std::vector<std::vector<double>> gpath;
  std::uint64_t iterations = 0;
  std::uint64_t budget = 1500;
  SplitMix64 restart_seeds{base_seed ^ 0x94d049bb133111ebull};
  // The first search checks conservatively unless a root is one only the exact test calls
  // free (a grasp a few mm from its object): then its tree could not grow.
  bool conservative = problem.conservative;
  if (conservative) {
    const MotionPlanner::Impl::Conservative on(impl, true);
    conservative = impl.valid_group(gstart.data());
    for (const auto& g : ggoals) conservative = conservative && impl.valid_group(g.data());
  }
  const std::uint64_t max_it = problem.max_iterations;
  for (int restart = 0;; ++restart) {
    const MotionPlanner::Impl::Conservative mode(impl, conservative && restart == 0);
    const std::uint64_t stop_at = iterations + budget;
    // A restart's samples from a stream of its own (a seed that differs by SplitMix64's
    // increment would replay the last run's samples, shifted by one).
    cs.seed = restart == 0 ? base_seed : restart_seeds.next();
    gpath = search.solve(
        gstart, ggoals, cs,
        [&] {
          return iterations >= max_it || iterations >= stop_at ||
                 seconds_since(problem.t0) > problem.deadline;
        },
        iterations);
    if (!gpath.empty() || iterations >= max_it || seconds_since(problem.t0) > problem.deadline)
      break;
    ++r.restarts;
    budget *= 2;
  }
  r.solve_s = seconds_since(ts);
  r.iterations = iterations;
  if (gpath.empty()) {
    r.status = PlanStatus::kTimeout;
    r.message = "no path found within the " +
                std::string(settings.seed ? "iteration or time limit" : "time limit") + " (" +
                std::to_string(iterations) + " iterations, " + std::to_string(r.restarts) +
                " restarts)";
    return false;
  }
  for (const auto& v : gpath) path.push_back(impl.to_full(v.data()));
  return true;
}

}  // namespace armkit::planning_detail
