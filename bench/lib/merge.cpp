// Merging benchmark shards (shard.hpp).

#include <cmath>
#include <string>
#include <utility>

#include "armkit/bench/shard.hpp"
#include "armkit/core/error.hpp"

namespace armkit::bench {

PlanBenchResult merge_plan_bench(const std::vector<PlanBenchResult>& shards) {
  PlanBenchResult out;
  for (size_t i = 0; i < shards.size(); ++i) {
    const PlanBenchResult& s = shards[i];
    if (i == 0) {
      out.robot = s.robot;
      for (const auto& p : s.planners) out.planners.push_back({p.name, {}});
    }
    if (s.planners.size() != out.planners.size())
      throw InvalidArgument("merge_plan_bench: shard " + std::to_string(i) + " ran " +
                            std::to_string(s.planners.size()) + " planners, shard 0 " +
                            std::to_string(out.planners.size()));
    for (size_t p = 0; p < s.planners.size(); ++p) {
      if (s.planners[p].name != out.planners[p].name)
        throw InvalidArgument("merge_plan_bench: shard " + std::to_string(i) + " ran '" +
                              s.planners[p].name + "' where shard 0 ran '" + out.planners[p].name +
                              "'");
      out.planners[p].runs.insert(out.planners[p].runs.end(), s.planners[p].runs.begin(),
                                  s.planners[p].runs.end());
    }
    out.problems += s.problems;
    out.valid += s.valid;
    out.invalid.insert(out.invalid.end(), s.invalid.begin(), s.invalid.end());
    for (const auto& [family, n] : s.family_valid) out.family_valid[family] += n;
    out.wall_s += s.wall_s;
  }
  return out;
}

namespace {

void merge_row(IkSolverRow& into, const IkSolverRow& row) {
  into.solved += row.solved;
  into.wrong += row.wrong;
  into.n += row.n;
  into.ms.insert(into.ms.end(), row.ms.begin(), row.ms.end());
  into.joint_jump_sum += row.joint_jump_sum;
  into.deterministic = into.deterministic && row.deterministic;
  into.attempts += row.attempts;
  into.iterations += row.iterations;
  into.queries.insert(into.queries.end(), row.queries.begin(), row.queries.end());
}

}  // namespace

IkBenchResult merge_ik_bench(const std::vector<IkBenchResult>& shards) {
  IkBenchResult out;
  double budget_n = 0.0, branches_n = 0.0;
  std::vector<double> budget_solved;
  double truth = 0.0, solutions = 0.0, us = 0.0;
  for (size_t i = 0; i < shards.size(); ++i) {
    const IkBenchResult& s = shards[i];
    const auto n = static_cast<double>(s.samples);
    if (i == 0) {
      out = s;
      out.samples = 0;
      for (auto& r : out.rows) {
        IkSolverRow empty;
        empty.solver = r.solver;
        r = std::move(empty);
      }
      out.budget_sweep.clear();
      out.all_branches.reset();
      budget_solved.assign(s.budget_sweep.size(), 0.0);
    }
    if (s.rows.size() != out.rows.size())
      throw InvalidArgument("merge_ik_bench: shard " + std::to_string(i) + " measured " +
                            std::to_string(s.rows.size()) + " solvers, shard 0 " +
                            std::to_string(out.rows.size()));
    for (size_t r = 0; r < s.rows.size(); ++r) {
      if (s.rows[r].solver != out.rows[r].solver)
        throw InvalidArgument("merge_ik_bench: shard " + std::to_string(i) + " measured '" +
                              s.rows[r].solver + "' where shard 0 measured '" + out.rows[r].solver +
                              "'");
      merge_row(out.rows[r], s.rows[r]);
    }
    out.samples += s.samples;
    if (s.budget_sweep.size() == budget_solved.size()) {
      for (size_t b = 0; b < s.budget_sweep.size(); ++b)
        budget_solved[b] += std::round(s.budget_sweep[b].solve_rate * n);
      budget_n += n;
    }
    if (s.all_branches) {
      truth += std::round(s.all_branches->truth_found * n);
      solutions += std::round(s.all_branches->mean_solutions * n);
      us += s.all_branches->mean_us * n;
      branches_n += n;
    }
  }
  if (budget_n > 0)
    for (size_t b = 0; b < budget_solved.size(); ++b)
      out.budget_sweep.push_back(
          {shards[0].budget_sweep[b].budget_ms, budget_solved[b] / budget_n});
  if (branches_n > 0)
    out.all_branches = IkAllBranches{truth / branches_n, solutions / branches_n, us / branches_n};
  return out;
}

}  // namespace armkit::bench
