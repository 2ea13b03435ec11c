#include "as_built_rig.hpp"

#include <cstdio>
#include <numbers>
#include <system_error>

#include "armkit/core/error.hpp"
#include "armkit/sim/as_built.hpp"
#include "armkit/sim/calibration.hpp"

namespace armkit::detail {

namespace fs = std::filesystem;

void check_rig_unit(const fs::path& robot_file, const RigSettings& settings) {
  if (!settings.as_built) return;
  const RigUnit& u = *settings.as_built;
  if (settings.driver == RigDriver::kSerial)
    throw InvalidArgument(
        "execute --arm as-built: the serial driver has no as-built unit; use --driver sim or hil");
  if (u.unit < 1 || u.unit > 1000)
    throw InvalidArgument("execute --unit: expected 1..1000, got " + std::to_string(u.unit));
  CalibrationLevel level = CalibrationLevel::kNone;
  try {
    level = calibration_level_from_string(u.calibration);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(std::string("execute --") + e.what());
  }
  if (settings.driver == RigDriver::kEmulator && level == CalibrationLevel::kKinematic)
    throw InvalidArgument(
        "execute --arm as-built --driver hil: --calibration joints (the firmware's sweep, "
        "calibrate_device) or none; the kinematic calibration needs --driver sim");
  std::error_code ec;
  for (const char* need : {"servos.yaml", "as_built.yaml"})
    if (!fs::is_regular_file(robot_file.parent_path() / need, ec))
      throw FileError(robot_file.string() + ": no " + need +
                      " beside it; an as-built unit is drawn from the robot's as_built.yaml "
                      "and its servo data");
}

SimSettings as_built_sim_settings(ExecutionRig& rig, const Plan& plan, const RigSettings& settings,
                                  const SimSettings& base, VecX& start) {
  check_rig_unit(rig.robot_file, settings);
  const RigUnit& u = *settings.as_built;
  const CalibrationLevel level = calibration_level_from_string(u.calibration);
  const fs::path spec_file = rig.robot_file.parent_path() / "as_built.yaml";
  const AsBuiltSpec spec = load_as_built_spec(spec_file, rig.servos);
  const AsBuiltArm a = as_built_arm(spec, rig.model, rig.servos, plan.joint_names, plan.tip_link,
                                    u.seed, u.unit - 1, level, base);
  rig.truth_chain =
      KinematicChain::extract(a.plant_model, plan.base_link, plan.tip_link, plan.X_tip_tcp);
  start = plan.segments.front().trajectory.knot_position(0);
  if (a.host_model != rig.model) {
    rig.plan_chain = rig.chain;
    rig.chain =
        KinematicChain::extract(a.host_model, plan.base_link, plan.tip_link, plan.X_tip_tcp);
    start = compensate_pose(*rig.plan_chain, *rig.chain, start);
  }
  if (level == CalibrationLevel::kNone) rig.start_tolerance_rad = 10.0 * std::numbers::pi / 180.0;
  char note[512];
  std::snprintf(note, sizeof note,
                "the simulated arm is as-built unit %d of %s (seed %llu), calibration: %s%s",
                u.unit, spec_file.string().c_str(), static_cast<unsigned long long>(u.seed),
                to_string(level),
                level == CalibrationLevel::kKinematic
                    ? " (the host runs the plan on its fitted model, compensated)"
                    : "");
  rig.unit_note = note;
  return a.settings;
}

SimSettings as_built_emulator_settings(ExecutionRig& rig, const Plan& plan,
                                       const RigSettings& settings, const SimSettings& base) {
  check_rig_unit(rig.robot_file, settings);
  const RigUnit& u = *settings.as_built;
  const fs::path spec_file = rig.robot_file.parent_path() / "as_built.yaml";
  const AsBuiltSpec spec = load_as_built_spec(spec_file, rig.servos);
  const AsBuiltArm a = as_built_arm(spec, rig.model, rig.servos, plan.joint_names, plan.tip_link,
                                    u.seed, u.unit - 1, CalibrationLevel::kNone, base);
  rig.truth_chain =
      KinematicChain::extract(a.plant_model, plan.base_link, plan.tip_link, plan.X_tip_tcp);
  const bool joints = calibration_level_from_string(u.calibration) == CalibrationLevel::kJoints;
  if (!joints) rig.start_tolerance_rad = 10.0 * std::numbers::pi / 180.0;
  char note[512];
  std::snprintf(note, sizeof note,
                "the emulator's simulated arm is as-built unit %d of %s (seed %llu), calibration: "
                "%s",
                u.unit, spec_file.string().c_str(), static_cast<unsigned long long>(u.seed),
                joints ? "joints (the firmware's sweep with an angle gauge, written with CAL_SET)"
                       : "none (the firmware's nominal calibration)");
  rig.unit_note = note;
  return a.settings;
}

}  // namespace armkit::detail
