#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>

#include "armkit/core/error.hpp"
#include "planner_impl.hpp"

namespace armkit::planning_detail {

namespace {

/// Unknown planner names and parameters are errors before anything is planned.
/// Unknown planner names and parameters are errors before anything is planned.
void validate_planner(MotionPlanner::Impl& impl, const PlannerSettings& settings, unsigned dim) {
  check_planner_name(settings.planner);
  if (settings.params.empty()) return;
  const auto names = settings.planner == "armkit"
                         ? std::vector<std::string>{"domain_radius", "range"}
                         : planner_parameters(impl, settings.planner, std::max(dim, 1u));
  for (const auto& [k, v] : settings.params)
    if (std::find(names.begin(), names.end(), k) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw InvalidArgument("planner '" + settings.planner + "' has no parameter '" + k +
                            "' (parameters: " + list + ")");
    }
  if (settings.planner == "armkit") {
    for (const auto& [k, v] : settings.params) (void)param_or(settings, k, 0.0);  // values too
    if (settings.params.count("range") && !(param_or(settings, "range", 1.0) > 0.0))
      throw InvalidArgument("planner 'armkit': parameter 'range' must be > 0");
  }
}

// ---------------------------------------------------------------------------------------------
// The planner.

}  // namespace

/// A numeric parameter of the armkit configuration, or its default.
double param_or(const PlannerSettings& settings, const std::string& name, double fallback) {
  const auto it = settings.params.find(name);
  if (it == settings.params.end()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (end == it->second.c_str() || *end != '\0' || !std::isfinite(v) || v < 0.0)
    throw InvalidArgument("planner 'armkit': bad value '" + it->second + "' for parameter '" +
                          name + "' (expected a number >= 0)");
  return v;
}

void check_config(const RobotModel& m, const VecX& q, const char* what) {
  if (q.size() != m.num_positions())
    throw InvalidArgument(std::string("plan: ") + what + " has " + std::to_string(q.size()) +
                          " values, the robot '" + m.name() + "' has " +
                          std::to_string(m.num_positions()) + " positions");
  if (!q.allFinite()) throw InvalidArgument(std::string("plan: ") + what + " has NaN or inf");
}

std::string pairs_text(const std::vector<CollisionPair>& pairs) {
  std::string s;
  for (const auto& p : pairs)
    s += (s.empty() ? "" : "; ") + std::string(p.with_scene ? "link '" : "links '") + p.first +
         (p.with_scene ? "' with object '" : "' and '") + p.second + "'";
  return s.empty() ? "no pair found by the exact check" : s;
}

void validate_request(MotionPlanner::Impl& impl, const RobotModel& m, const PlanningGroup& group,
                      const VecX& start, const std::vector<VecX>& goals,
                      const PlannerSettings& settings) {
  check_config(m, start, "start");
  for (const auto& g : goals) check_config(m, g, "goal");
  if (!(settings.time_limit_s > 0.0 && settings.time_limit_s <= 3600.0))
    throw InvalidArgument("plan: the time limit must be in (0, 3600] s");
  if (!(settings.resolution_rad >= kMinResolution) || !std::isfinite(settings.resolution_rad) ||
      !(settings.coarse_resolution_rad >= kMinResolution) ||
      !std::isfinite(settings.coarse_resolution_rad))
    throw InvalidArgument("plan: resolution " + std::to_string(settings.resolution_rad) +
                          " and coarse resolution " +
                          std::to_string(settings.coarse_resolution_rad) +
                          " rad must be finite and at least " + std::to_string(kMinResolution));
  validate_planner(impl, settings, static_cast<unsigned>(group.positions.size()));
}

bool set_up_problem(MotionPlanner::Impl& impl, const CollisionScene& scene,
                    const PlanningGroup& group, const VecX& start, const std::vector<VecX>& goals,
                    const PlannerSettings& settings, PlanProblem& problem, PlanResult& r) {
  const RobotModel& m = scene.model();
  const auto& pos = group.positions;
  const int dim = static_cast<int>(pos.size());
  if (auto why = limits_violation(m, start, pos); !why.empty()) {
    r.status = PlanStatus::kInvalidStart;
    r.message = "start out of limits: " + why;
    return false;
  }
  if (!impl.valid_full(start)) {
    r.status = PlanStatus::kInvalidStart;
    r.collisions = scene.colliding_pairs(impl.ctx, start);
    r.message = "start in collision: " + pairs_text(r.collisions);
    return false;
  }
  problem.start = start;
  problem.goals.clear();
  problem.goal_ids.clear();
  std::string goal_why;
  for (size_t i = 0; i < goals.size(); ++i) {
    VecX g = start;
    for (int p : pos) g[p] = goals[i][p];
    if (auto why = limits_violation(m, g, pos); !why.empty()) {
      goal_why = "goal out of limits: " + why;
      continue;
    }
    if (!impl.valid_full(g)) {
      if (r.collisions.empty()) r.collisions = scene.colliding_pairs(impl.ctx, g);
      goal_why = "goal in collision: " + pairs_text(r.collisions);
      continue;
    }
    problem.goals.push_back(g);
    problem.goal_ids.push_back(static_cast<int>(i));
  }
  r.num_valid_goals = static_cast<int>(problem.goals.size());
  if (problem.goals.empty()) {
    r.status = PlanStatus::kInvalidGoal;
    r.message = goals.empty() ? "no goal given" : goal_why;
    return false;
  }
  r.collisions.clear();
  impl.full = start;

  problem.armkit_config = settings.planner == "armkit";
  // The armkit configuration's search and simplification check conservatively (a replaced
  // state checker decides alone).
  problem.conservative = problem.armkit_config && settings.conservative_search && !impl.custom;
  problem.peer = settings.ompl_segment_fraction > 0.0;
  problem.search_step = problem.armkit_config
                            ? std::max(settings.coarse_resolution_rad, settings.resolution_rad)
                            : settings.resolution_rad;
  problem.deadline = settings.time_limit_s;
  problem.max_iterations = settings.seed ? settings.max_iterations : ~0ull;
  // The search's bounds: the joint limits, ±π where a joint has none.
  problem.lower.assign(static_cast<size_t>(dim), 0.0);
  problem.upper.assign(static_cast<size_t>(dim), 0.0);
  const VecX lo = m.lower_limits(), hi = m.upper_limits();
  for (int i = 0; i < dim; ++i) {
    const int p = pos[static_cast<size_t>(i)];
    problem.lower[static_cast<size_t>(i)] = std::isfinite(lo[p]) ? lo[p] : -std::numbers::pi;
    problem.upper[static_cast<size_t>(i)] = std::isfinite(hi[p]) ? hi[p] : std::numbers::pi;
  }
  return true;
}

}  // namespace armkit::planning_detail
