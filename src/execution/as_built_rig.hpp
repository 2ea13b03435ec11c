#pragma once
// The simulated arm of a rig as one drawn as-built unit (`RigSettings::as_built`).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "armkit/drivers/device_calibration.hpp"
#include "armkit/execution/rig.hpp"
#include "armkit/sim/sim_arm.hpp"

namespace armkit {
class HilRig;
}  // namespace armkit

namespace armkit::detail {

/// What running on the unit of `settings` needs: the sim or the emulator driver (the emulator
/// without the kinematic calibration), servos.yaml and as_built.yaml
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

/// The emulator's simulated arm as the unit of `settings.as_built` (uncalibrated: the firmware
/// converts with its own calibration): sets the rig's truth chain, unit note and start tolerance
/// and returns `base` with the unit.
SimSettings as_built_emulator_settings(ExecutionRig& rig, const Plan& plan,
                                       const RigSettings& settings, const SimSettings& base);

/// `calibrate_device` on the firmware in `mcu` (lockstep) driving `arm`, with an angle gauge on
/// each link as the reference: the arm's true angle plus normal noise of `gauge_sd_deg` from
/// `gauge_seed`. Defined when armkit is built with armkit::hil.
std::vector<DeviceJointFit> calibrate_with_gauge(HilRig& mcu, SimArm& arm,
                                                 const std::vector<std::string>& joints,
                                                 DeviceCalibrationSettings sweep,
                                                 double gauge_sd_deg, std::uint64_t gauge_seed);

/// Moves the emulated arm to `q` under the firmware's PID (a ramp at 0.6 rad/s at most, then
/// 0.5 s held) and releases it there. Defined when armkit is built with armkit::hil.
void move_emulated_arm(HilRig& mcu, SimArm& arm, const std::vector<std::string>& joints,
                       const VecX& q);

}  // namespace armkit::detail
