#pragma once
/// @file
/// The pick-and-place pipeline: for each task, grasp candidates → IK → transit (OMPL) to the
/// pre-grasp → straight approach → close (the object is attached, its mass becomes payload) →
/// straight lift → transit to the pre-place → straight place → open (the object stays at its new
/// pose) → straight retreat. Every segment is timed and its timed curve checked against the
/// world. A failing step stops the job with the reason; the plan so far is kept.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "armkit/plan/plan.hpp"
#include "armkit/task/scenario.hpp"

namespace armkit {

/// Overrides from the command line.
struct ScenarioPlanOptions {
  std::optional<std::uint64_t> seed;
  std::optional<std::string> planner;
  bool validate = true;  ///< run the independent check (the plan is not a success without it)
  /// Run `check_scenario`'s checks first: bad input (an object inside an obstacle, a place out
  /// of reach, ...) throws ScenarioError with the same messages before any planning.
  bool check = true;
  /// Where the warnings go (the scenario's, the checks', a grasp that closes on corners); null:
  /// dropped.
  std::vector<std::string>* warnings = nullptr;
};

/// Plans a scenario. The plan's metadata (robot file, chain, TCP, gripper widths) is the
/// scenario's. @throws ScenarioError for what `check_scenario` finds (with `options.check`), and
/// what loading the robot or the scene throws (bad input); a planning failure is
/// `success == false` with `failure` set.
Plan plan_scenario(const Scenario& scenario, const ScenarioPlanOptions& options = {});

/// The independent check: replays the plan in a fresh world (objects moved by its gripper
/// events), checks every trajectory with exact geometry at no more than the scenario's
/// resolution between samples, joint position limits at the same samples, velocity and
/// acceleration limits analytically (≤ 1e-9 normalised excess) and the joins
/// between segments. Returns "" when it passes, else what failed.
std::string validate_plan(const Scenario& scenario, const Plan& plan);

}  // namespace armkit
