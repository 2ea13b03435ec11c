#pragma once
// `armkit control-bench`: the seed paper's control experiments (Table 1, Figures 2–4, payload,
// thermal soak) rerun on the simulated mega6, each printed beside the paper's figure.

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "armkit/control/executor.hpp"
#include "armkit/model/servo.hpp"

namespace armkit::cli {

/// The shipped mega6 with its servo data and its base → tool0 chain, for the benchmarks.
struct Mega6Rig {
  RobotModelPtr model;
  ServoTable servos;
  std::shared_ptr<const KinematicChain> chain;
  std::vector<std::string> joints;
  std::string tip = "tool0";
  Vec3 p_tip_payload = Vec3::Zero();  ///< payload centre of mass in the tip frame (m)
};
/// Loads it from the data folder. @throws what loading throws.
Mega6Rig load_mega6_rig();
/// The shipped scenario `scenarios/mega6/pick_place.yaml`, planned (its own seed).
/// @throws Error if it does not plan.
Plan shipped_pick_place_plan();

/// Registers `control-bench`; it sets `run` to its action.
void add_control_bench_command(CLI::App& app, std::function<int()>& run);

}  // namespace armkit::cli
