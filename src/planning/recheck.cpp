#include <algorithm>

#include "planner_impl.hpp"

namespace armkit::planning_detail {

bool recheck_and_repair(MotionPlanner& planner, MotionPlanner::Impl& impl,
                        const PlanProblem& problem, const PlannerSettings& settings,
                        Clock::time_point t_simplify, std::vector<VecX>& path, PlanResult& r) {
  const auto t_verify = Clock::now();
  // The fine re-check: every segment at the stated resolution. A segment found only by the
  // coarse search step is repaired by planning it again at the fine step.
  // Every segment, even when the search used the fine step: planners that keep the valid part
  // of a blocked motion (KPIECE, EST) hold edges checked at another motion's points.
  for (size_t k = 1; k < path.size(); ++k) {
    if (impl.fine_edge_free(path[k - 1], path[k])) continue;
    // Repaired by the armkit configuration searching at the fine step; bounded depth.
    if (impl.repair_depth >= 3) {
      r.status = PlanStatus::kTimeout;
      r.message = "a segment kept failing the fine re-check after repairs";
      return false;
    }
    PlannerSettings fine = settings;
    fine.planner = "armkit";
    fine.params.clear();
    fine.coarse_resolution_rad = settings.resolution_rad;
    fine.time_limit_s = std::max(1e-3, problem.deadline - seconds_since(problem.t0));
    fine.simplify = false;
    ++impl.repair_depth;
    PlanResult sub = planner.plan(path[k - 1], {path[k]}, fine);
    --impl.repair_depth;
    if (!sub.success()) {
      r.status = PlanStatus::kTimeout;
      r.message = "re-check failed and the repair did not finish in time";
      r.simplify_s = seconds_since(t_simplify);
      return false;
    }
    path.erase(path.begin() + static_cast<long>(k));
    path.insert(path.begin() + static_cast<long>(k), sub.path.begin() + 1, sub.path.end());
    k += sub.path.size() - 2;
  }
  r.verify_s = seconds_since(t_verify);
  return true;
}

}  // namespace armkit::planning_detail
