#pragma once
/// @file
/// `ik-bench --track completeness`: is an all-solutions solver complete? For each of a few poses
/// (the FK of uniform samples), the solver in `IkMode::kAll`, then many independent numerical runs
/// (armkit's bounded Levenberg–Marquardt from uniform random seeds, each returning one solution);
/// every distinct solution the runs find must be among the solver's (within 1e-3 rad, ∞-norm),
/// each run's answer first polished to a pose error of 1e-12 by Gauss–Newton steps.

#include <string>
#include <vector>

#include "armkit/bench/ik_bench.hpp"

namespace armkit::bench {

/// What the completeness track runs (robot, tolerance and seed from `IkBenchSettings`).
struct IkCompletenessSettings {
  int poses = 20;       ///< poses checked
  int restarts = 1000;  ///< numerical runs per pose
  /// The all-solutions solver: "search" (the closed forms, the 1-D search, or general_6r on any
  /// other 6R arm), "analytic" or "general_6r".
  std::string solver = "search";
};

/// One pose's outcome.
struct IkCompletenessPose {
  int solutions = 0;          ///< the solver's, within the limits (±2π variants included)
  int restart_solutions = 0;  ///< distinct solutions the runs found
  int missing = 0;            ///< of those, not among the solver's
  std::vector<double> missing_distance;  ///< each missing one's distance to the nearest (rad)
  bool truth_found = false;              ///< the sampled configuration is among the solver's
  double solver_ms = 0.0;                ///< the all-solutions call (ms)
};

/// What the completeness track measured.
struct IkCompletenessResult {
  std::string robot, base, tip, solver;
  int dof = 0, restarts = 0;
  std::vector<IkCompletenessPose> poses;
};

/// @throws InvalidArgument for bad settings or a solver that does not apply to the chain.
IkCompletenessResult run_ik_completeness(const IkBenchSettings& settings,
                                         const IkCompletenessSettings& completeness);
/// The results as JSON text.
std::string ik_completeness_json(const IkCompletenessResult& result);
/// Prints the summary to stdout.
void print_ik_completeness(const IkCompletenessResult& result);

}  // namespace armkit::bench
