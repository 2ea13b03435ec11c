#pragma once
/// @file
/// `traj-bench` (BENCHMARKS.md §3): every time parameterisation on closed-form single-joint moves,
/// random mega6 paths, the shipped scenarios' planner paths and edge cases, against the
/// time-optimal reference on each result's own curve.

#include <cstdint>
#include <string>
#include <vector>

namespace armkit::bench {

/// What `run_traj_bench` runs.
struct TrajBenchSettings {
  std::vector<std::string> paths{"builtin"};  ///< "builtin" and/or JSON path files
  bool smoke = false;                         ///< a small fast subset, one repeat
  int grid_points = 2001;                     ///< reference grid points
  int repeats = 3;                            ///< compute time = median of this many runs
  bool per_path = false;                      ///< keep one line per path and method
  bool jerk = true;             ///< also the jerk-limited method against its jerk reference
  int jerk_grid_points = 1000;  ///< jerk-limited reference grid points (checked against 2×)
};

/// One method on a set of paths.
struct TrajSetStats {
  int paths = 0, failures = 0;
  std::vector<double> ratios;       ///< duration / reference duration
  std::vector<double> ms;           ///< compute time per path (ms)
  std::vector<double> ms20;         ///< compute time of 20-waypoint raw random paths (ms)
  std::vector<double> durations;    ///< trajectory durations (s)
  double max_violation = 0.0;       ///< worst limit violation (relative)
  double max_deviation = 0.0;       ///< worst distance from the waypoint polyline (rad)
  double max_grid_change = 0.0;     ///< reference change from doubling its grid (relative)
  double max_path_deviation = 0.0;  ///< method's own curve change (densified vs raw spline), rad
  int reference_unconverged = 0;    ///< jerk-limited references that missed their tolerances
  /// Adds another set's numbers (for the totals over all sets).
  void add(const TrajSetStats& other);
};

/// A method that failed on a path.
struct TrajFailure {
  std::string method, path, reason;
};

/// What `run_traj_bench` measured.
struct TrajBenchResult {
  size_t paths = 0;
  std::vector<std::string> methods;              ///< time parameterisers, in order
  std::vector<std::string> sets;                 ///< path sets, in order of first appearance
  std::vector<std::vector<TrajSetStats>> stats;  ///< stats[method][set]
  std::vector<TrajFailure> failures;
  std::vector<std::string> per_path_lines;  ///< with `per_path`: one line per path and method
  double closed_form_error = 0.0;        ///< the reference against the closed forms: max error (s)
  double deviation_tolerance = 0.0;      ///< armkit's densification tolerance (rad)
  std::vector<TrajSetStats> jerk_stats;  ///< armkit_jerk with jerk limits, per set
  double jerk_per_acceleration = 0.0;    ///< jerk limit / acceleration limit used (1/s)
  int repeats = 0;
};

/// Runs the benchmark. @throws FileError, ParseError, InvalidArgument for path files.
TrajBenchResult run_traj_bench(const TrajBenchSettings& settings);

/// Prints the report to stdout.
void print_traj_bench(const TrajBenchSettings& settings, const TrajBenchResult& result);

/// The results as JSON text.
std::string traj_bench_json(const TrajBenchSettings& settings, const TrajBenchResult& result);

}  // namespace armkit::bench
