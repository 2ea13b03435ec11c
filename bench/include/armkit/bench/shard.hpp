#pragma once
/// @file
/// Benchmarks split into shards and merged back: a shard runs part of the (problem, seed) or
/// query set, and the merge of every shard, in order, is the result of the whole run (the same
/// runs in the same order; only the measured times differ). The Python module's Dask scale-out
/// runs shards on a cluster's workers with these.

#include <cstddef>
#include <vector>

#include "armkit/bench/ik_bench.hpp"
#include "armkit/bench/plan_bench.hpp"

namespace armkit::bench {

/// `run_plan_bench` on `problems` (a part of what `find_moveit_problems` lists) with a robot
/// already loaded by `load_planning_robot`. The settings' `robot`, `srdf`, `problems` and
/// `max_per_dir` are not read. `wall_s` is the time of this call.
/// @throws as `run_plan_bench`.
PlanBenchResult run_plan_bench_problems(const PlanBenchSettings& settings, const MoveItRobot& robot,
                                        const std::vector<MoveItProblemFiles>& problems);

/// The shards of one run, each the result of `run_plan_bench_problems` on consecutive parts of the
/// problem list, as one result: problems, valid and invalid problems, families and every
/// planner's runs in the order of the whole list. `wall_s` is the sum of the shards' (the caller
/// that ran them in parallel sets its own).
/// @throws InvalidArgument when the shards ran different planners.
PlanBenchResult merge_plan_bench(const std::vector<PlanBenchResult>& shards);

/// `run_ik_bench` on the queries [first, first + count) of the run `settings` describes: the same
/// samples, targets and seeds as in the whole run, so each query's answer is the whole run's (the
/// KDL peers, which draw restarts from one stream through the queries, excepted). The determinism
/// check repeats the shard's first queries. `thread_scaling` must be 0.
/// @throws as `run_ik_bench`; InvalidArgument for thread scaling.
IkBenchResult run_ik_bench_range(const IkBenchSettings& settings, std::size_t first,
                                 std::size_t count);

/// The shards of one run (`run_ik_bench_range` on consecutive ranges), as one result: per solver
/// the queries' times and records in order, counts and sums added, determinism of all shards; the
/// budget sweep and the analytic branch coverage weighted by the shards' sizes.
/// @throws InvalidArgument when the shards measured different solvers.
IkBenchResult merge_ik_bench(const std::vector<IkBenchResult>& shards);

}  // namespace armkit::bench
