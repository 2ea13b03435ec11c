#pragma once
/// @file
/// `ik-bench`: protocol A of BENCHMARKS.md. Random configurations within the limits, their FK
/// poses as targets, every solver asked for each under a wall-clock budget, the answers checked
/// by an FK independent of the solvers; KDL's solvers measured beside armkit's in the same run.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armkit/ik/ik.hpp"

namespace armkit::bench {

/// A solver of the caller's, measured under the same protocol, on the same queries and in the
/// same run as armkit's solvers and the KDL peers.
struct IkSolverEntry {
  std::string name;  ///< its row in the table and the JSON
  /// Makes the solver for the benchmark's chain (called once per run).
  std::function<std::unique_ptr<IkSolver>(KinematicChainPtr)> make;
};

/// What `run_ik_bench` runs.
struct IkBenchSettings {
  std::string urdf;                   ///< robot file (URDF, DH YAML) or a shipped robot's name
  std::string base, tip;              ///< chain ends; empty: the root link, tool0
  int samples = 10000;                ///< random configurations
  double budget_ms = 5.0;             ///< wall-clock budget per query (ms)
  std::string seed_mode = "nominal";  ///< nominal (mid-limits), random or tracking
  std::vector<std::string> solvers;   ///< empty: every solver that applies
  std::vector<IkSolverEntry> extra_solvers;  ///< the caller's own, measured after `solvers`
  std::string samples_in;       ///< read the configurations from this file (one a line)
  std::string samples_out;      ///< write the configurations to this file
  std::uint64_t seed = 42;      ///< seed of the samples and the solvers' restarts
  double tolerance = 1e-5;      ///< per-component pose tolerance (m and rad)
  double rot_tolerance = -1.0;  ///< rad; <= 0: same as tolerance
  int threads = 0;              ///< > 0: thread scaling with 1, 2, 4 ... threads
  bool budget_sweep = false;    ///< armkit's success rate against the budget
  bool all_branches = false;    ///< the analytic solver's all-branch coverage
  bool quiet = false;           ///< no progress bar on stderr
  /// `ik_bench_csv`'s format: "summary" (a row per solver) or "picknik" (a row per query with the
  /// columns of PickNik's ik_benchmarking, see `ik_bench_csv`).
  std::string csv_format = "summary";
  /// The collision-aware track: a MoveIt planning-scene file around the robot (loaded with its
  /// meshes). The configurations are drawn among the collision-free ones, armkit's solvers get
  /// the scene's collision test as `IkSettings::accept`, other solvers are re-seeded while their
  /// answer collides, and only answers free of contact by the exact meshes count.
  std::string scene;
  std::string srdf;  ///< with `scene`: the allowed-collision matrix (empty: computed, cached)
};

/// One query's outcome, kept for the per-query CSV (`IkBenchSettings::csv_format` "picknik").
struct IkQueryRecord {
  bool found = false;              ///< the answer passed the independent FK check
  double solve_us = 0.0;           ///< time of the query (µs)
  double position_error = 0.0;     ///< found: |p − p_target| (m)
  double orientation_error = 0.0;  ///< found: angle of the rotation between the two (rad)
  double joints_error = 0.0;       ///< found: |q − q_sampled|, 2-norm (rad, m)
};

/// One solver's answers.
struct IkSolverRow {
  std::string solver;
  int solved = 0, wrong = 0, n = 0;     ///< checked successes, wrong claims, queries
  std::vector<double> ms;               ///< time of each query (ms)
  double joint_jump_sum = 0.0;          ///< ∞-norm distance from the seed, summed over successes
  bool deterministic = true;            ///< the same queries again gave bit-identical answers
  double attempts = 0, iterations = 0;  ///< sums over queries (armkit solvers)
  std::vector<IkQueryRecord> queries;   ///< per query, when csv_format is "picknik"
  int colliding = 0;                    ///< with a scene: answers that met the pose but collided
  double rejected = 0;    ///< solutions armkit's solvers' acceptance test refused, summed
  double cpu_ms_sum = 0;  ///< CPU time of the queries (ms, the thread's), summed
};

/// Success rate at one budget.
struct IkBudgetPoint {
  double budget_ms = 0.0;
  double solve_rate = 0.0;
};

/// The analytic solver's all-branch mode.
struct IkAllBranches {
  double truth_found = 0.0;     ///< fraction of poses whose sampled configuration is a solution
  double mean_solutions = 0.0;  ///< solutions per pose
  double mean_us = 0.0;         ///< µs per pose
};

/// Queries per second with a number of threads.
struct IkThreadPoint {
  int threads = 0;
  double queries_per_s = 0.0;
  double solve_rate = 0.0;
};

/// What `run_ik_bench` measured.
struct IkBenchResult {
  std::string robot, file, base, tip;
  int dof = 0;
  size_t samples = 0;
  double rotation_tolerance = 0.0;  ///< rad
  bool analytic_applies = false;
  std::string scene;                       ///< the collision-aware track's scene name, or empty
  std::vector<std::string> scene_objects;  ///< its objects
  std::vector<IkSolverRow> rows;
  std::vector<std::string> skipped;  ///< solvers that do not apply, with the reason
  std::vector<IkBudgetPoint> budget_sweep;
  std::optional<IkAllBranches> all_branches;
  std::vector<IkThreadPoint> thread_scaling;
};

/// Runs the benchmark. @throws InvalidArgument for bad settings or an unknown solver named in
/// `solvers`; FileError, ParseError for files.
IkBenchResult run_ik_bench(const IkBenchSettings& settings);

/// The results as JSON text.
std::string ik_bench_json(const IkBenchSettings& settings, const IkBenchResult& result);
/// The results as CSV text. csv_format "summary": solver,solve_rate,mean_ms,median_ms,p99_ms,wrong.
/// "picknik": the per-query columns of PickNik's ik_benchmarking,
/// trial,found_ik,solve_time,position_error,orientation_error,joints_error (trial from 1, found_ik
/// yes/no, solve_time in µs, errors as in `IkQueryRecord`, "not_available" when not found), then a
/// solver column, since one file holds every solver's rows.
std::string ik_bench_csv(const IkBenchSettings& settings, const IkBenchResult& result);
/// Prints the table (and the extensions that ran) to stdout.
void print_ik_bench_table(const IkBenchSettings& settings, const IkBenchResult& result);

}  // namespace armkit::bench
