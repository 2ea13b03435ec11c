#pragma once
// The simulated arm of a rig as one drawn as-built unit (`RigSettings::as_built`).

#include <filesystem>

#include "armkit/execution/rig.hpp"
#include "armkit/sim/sim_arm.hpp"

namespace armkit::detail {

/// What running on the unit of `settings` needs: the sim driver, servos.yaml and as_built.yaml
/// beside `robot_file`, a unit in 1..1000 and a known calibration. @throws InvalidArgument or
/// FileError naming what is wrong.
void check_rig_unit(const std::filesystem::path& robot_file, const RigSettings& settings);

/// Draws and calibrates the unit of `settings.as_built` for `plan` on `rig` (its model, servos
/// and nominal chain already made): sets the rig's chain to the host's (the fitted model's after
/// a kinematic calibration, with `plan_chain` the nominal one), its truth chain and unit note,
/// and returns the simulated arm's settings (`base` with the unit and its calibration) and in
/// `start` where the arm starts (the plan's start as the host commands it).
SimSettings as_built_sim_settings(ExecutionRig& rig, const Plan& plan, const RigSettings& settings,
                                  const SimSettings& base, VecX& start);

}  // namespace armkit::detail
