#pragma once
/// @file
/// The planning benchmarks (BENCHMARKS.md §2): `plan-bench` plans MotionBenchMaker problems with
/// armkit's planners beside the OMPL RRTConnect peer configured as MoveIt's; `collision-bench`
/// measures validity checks per second in the problems' scenes beside plain FCL.

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "armkit/planning/moveit_request.hpp"
#include "armkit/planning/planner.hpp"

namespace armkit::bench {

/// A robot for the planning benchmarks: the URDF, and the SRDF when `srdf_file` is not empty
/// (its warnings are printed to stderr), or else the collision pairs computed from the model.
/// @throws what loading throws.
MoveItRobot load_planning_robot(const std::string& urdf, const std::string& srdf_file);

/// What `run_plan_bench` runs.
struct PlanBenchSettings {
  std::string robot;                  ///< robot URDF
  std::string srdf;                   ///< SRDF (groups, disabled collision pairs); may be empty
  std::vector<std::string> problems;  ///< MotionBenchMaker folders
  int seeds = 10;                     ///< runs per problem and planner
  double time_limit = 1.0;            ///< s per run
  double resolution = 0.01;           ///< joint step of the strict re-check (rad)
  std::string planners = "armkit";    ///< comma-separated planner names
  int max_per_dir = 0;                ///< problems per folder (0: all)
  bool no_peer = false;               ///< leave out the OMPL RRTConnect peer
  bool fcl_peer = false;              ///< also run the peer on a plain FCL checker
  bool quiet = false;                 ///< no progress on stderr
  /// Next to each armkit configuration, the same with the sampled final check
  /// (`PlannerSettings::certify` off), named NAME_sampled, run after it on every problem.
  bool compare_sampled = false;
  /// Every returned path is also sampled at this joint step (rad, ∞-norm) by plain FCL
  /// (`FclBaselineChecker`, which shares no code with the certificate); 0: not.
  double dense_step = 0.0;
  /// Report each path's certified clearance (`certified_clearance`, outside the timing).
  bool clearance = true;
};

/// One planning run.
struct PlanRun {
  std::string problem;
  std::uint64_t seed = 0;
  PlanStatus status = PlanStatus::kTimeout;
  bool recheck_ok = false;  ///< the path passed the strict re-check
  double time_s = 0.0, solve_s = 0.0, simplify_s = 0.0, verify_s = 0.0;  ///< s
  double length = 0.0;                                                   ///< rad
  std::uint64_t checks = 0, exact_tests = 0;
  size_t waypoints = 0;
  bool certified = false;    ///< the path is certified over its whole motion (`certify_path`)
  double clearance_m = 0.0;  ///< its certified clearance (m; `certified_clearance`), if measured
  int dense_touch = -1;      ///< the dense FCL sampling found a contact (1), none (0), not run (-1)
};

/// Where a dense sampling of a path touched something.
struct DenseTouch {
  bool touches = false;
  size_t segment = 0;     ///< the segment (from 0)
  double fraction = 0.0;  ///< how far along it
  std::uint64_t samples = 0;
};

/// Fills a run's `certified`, `clearance_m` (with `settings.clearance`) and `dense_touch` (with
/// `settings.dense_step`) for a returned path.
void inspect_path(const CollisionScene& scene, const std::vector<VecX>& path,
                  const PlanBenchSettings& settings, PlanRun& run);

/// Samples every segment of a path (full configurations) at `step` (∞-norm, rad) with a plain
/// FCL checker (FclBaselineChecker) and stops at the first contact.
DenseTouch dense_touch(const CollisionScene& scene, const std::vector<VecX>& path, double step);

/// Every run of one planner (configuration).
struct PlannerRuns {
  std::string name;
  std::vector<PlanRun> runs;
};

/// A problem left out because its start or goal is out of limits or in collision.
struct InvalidProblem {
  std::string problem, which, reason;
  std::vector<std::pair<std::string, std::string>> pairs;  ///< colliding links or objects
};

/// What `run_plan_bench` measured.
struct PlanBenchResult {
  std::string robot;  ///< the model's name
  size_t problems = 0;
  int valid = 0;
  std::vector<InvalidProblem> invalid;
  std::map<std::string, int> family_valid;  ///< valid problems per folder
  std::vector<PlannerRuns> planners;
  double wall_s = 0.0;  ///< s, the whole run
};

/// Runs every planner on every valid problem `seeds` times. Run k of a problem is seeded from k
/// and the problem's name (the peer runs on wall-clock time).
/// @throws InvalidArgument for bad planner names; what loading the robot and problems throws.
PlanBenchResult run_plan_bench(const PlanBenchSettings& settings);

/// The results as JSON text (per planner and per folder: success rate, time percentiles, mean
/// path length, checks per second, re-check failures).
std::string plan_bench_json(const PlanBenchSettings& settings, const PlanBenchResult& result);

/// Every run in OMPL's benchmark log format (Planner Arena), one experiment over all problems.
std::string plan_bench_ompl_log(const PlanBenchSettings& settings, const PlanBenchResult& result);

/// Per folder (family) and planner, one line: success rate, median and p95 of the total time, the
/// medians of the search, simplification and final check (µs), and each part's share (%) of the
/// family's summed time (the rest: the start and goal checks and the direct motion).
std::string plan_bench_family_table(const PlanBenchResult& result);

/// Prints the summary table, then the per-family table, to stdout.
void print_plan_bench_table(const PlanBenchSettings& settings, const PlanBenchResult& result);

/// What `run_collision_bench` runs.
struct CollisionBenchSettings {
  std::string robot, srdf;
  std::vector<std::string> problems;  ///< MotionBenchMaker folders (their scenes)
  int samples = 20000;                ///< random configurations per scene
  int max_per_dir = 10;               ///< scenes per folder (0: all)
  int segments = 200;                 ///< random straight segments per scene (certified check)
  double segment_rad = 0.2;           ///< their length (∞-norm, rad)
};

/// What `run_collision_bench` measured: armkit's check, FCL's broad phase (MoveIt's setup) and
/// FCL on every pair, on the same random configurations.
struct CollisionBenchResult {
  std::string robot;
  size_t problems = 0;
  std::uint64_t samples = 0, colliding = 0, exact_tests = 0;
  std::uint64_t disagreements = 0;              ///< answers that differ from the exact check
  double fast_s = 0, exact_s = 0, broad_s = 0;  ///< s spent by each checker
  /// Segments with free ends: sampled at 0.01 rad (as the planner's re-check did) and
  /// certified; `unsound` counts certified segments the sampling found in contact (must be 0).
  std::uint64_t segments = 0, sampled_free = 0, certified = 0, unsound = 0;
  double segment_rad = 0.0;  ///< their length (rad)
  std::uint64_t sampled_checks = 0, certified_checks = 0, distance_queries = 0;
  double sampled_s = 0, certified_s = 0;  ///< s
};

/// Checks the same seeded random configurations with each checker.
CollisionBenchResult run_collision_bench(const CollisionBenchSettings& settings);

/// The results as JSON text.
std::string collision_bench_json(const CollisionBenchResult& result);

}  // namespace armkit::bench
