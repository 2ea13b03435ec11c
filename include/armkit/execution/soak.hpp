#pragma once
/// @file
/// Soak runs (`armkit soak`): one plan executed cycle after cycle on one rig, the arm brought back
/// to the plan's start after every cycle by the plan's own path played backwards, and what must
/// not change over a long run measured per cycle: completion, the place error and the process's
/// peak memory.

#include <functional>
#include <string>
#include <vector>

#include "armkit/control/executor.hpp"
#include "armkit/execution/rig.hpp"
#include "armkit/plan/plan.hpp"

namespace armkit {

/// The path of `plan` played backwards, from its last configuration to its first: every segment
/// reversed in time and the segments in reverse order, nothing held, no gripper event. It passes
/// the same collision-free path with the same (symmetric) limits. @throws InvalidArgument for a
/// plan without segments.
Plan reversed_plan(const Plan& plan);

/// One cycle of a soak run.
struct SoakCycle {
  bool completed = false;       ///< the plan and the return both executed to their end
  std::string fault;            ///< "" or why the cycle stopped
  double place_error_mm = 0.0;  ///< the worst place error of the cycle (mm)
  double ee_max_mm = 0.0;       ///< the worst TCP error during the plan's motion (mm)
  double peak_rss_mb = 0.0;     ///< the process's peak resident memory after the cycle (MiB)
  double wall_s = 0.0;          ///< wall-clock time of the cycle, return included (s)
};

/// How to soak.
struct SoakSettings {
  int cycles = 10;            ///< ≥ 1
  ExecutorSettings executor;  ///< for every execution (progress and log ignored)
  /// Called after every cycle with its index (0-based) and result; optional.
  std::function<void(int, const SoakCycle&)> on_cycle;
};

/// The outcome of a soak run.
struct SoakReport {
  int cycles = 0;  ///< cycles run
  int failed = 0;  ///< cycles that did not complete (the last one run)
  std::vector<SoakCycle> per_cycle;
};

/// The process's peak resident memory so far (MiB; Linux `VmHWM`), 0 where unknown.
double peak_rss_mb();

/// Executes `plan` then `reversed_plan(plan)` on `rig`, `settings.cycles` times. A cycle that
/// does not complete ends the run (the arm is no longer where the next cycle starts): `failed`
/// is then 1 and `cycles` the cycles run. @throws InvalidArgument for cycles < 1, and what
/// `execute` throws.
SoakReport soak(const Plan& plan, ExecutionRig& rig, const SoakSettings& settings);

/// The report as JSON (format "armkit_soak" version 1): `cycles`, `failed`, `peak_rss_mb` and
/// `place_error_mm` at the first, middle and last cycle, `place_error_slope_mm_per_cycle` (the
/// least-squares trend of the place error: drift), and every cycle's values.
std::string soak_report_to_json(const SoakReport& report);

}  // namespace armkit
