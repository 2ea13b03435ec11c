// Calibration in the loop on the emulator (calibrate_on_emulator): the firmware in simavr on a
// drawn as-built unit, `calibrate_device` over the lockstep driver with the simulated gauge, and
// the errors at test poses before and after.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "armkit/core/error.hpp"
#include "armkit/execution/emulator_calibration.hpp"
#include "armkit/execution/rig.hpp"
#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

constexpr double kPi = 3.14159265358979323846;

#define REQUIRE_REAL_FW()                                \
  const std::filesystem::path elf = ARMKIT_FIRMWARE_ELF; \
  if (!std::filesystem::exists(elf))                     \
  GTEST_SKIP() << "skipped: " << elf << " not built (cmake --build build --target firmware)"

EmulatorCalibrationSettings quick(const std::filesystem::path& elf, int unit) {
  EmulatorCalibrationSettings s;
  s.robot_file = test::source_dir() / "robots/mega6/mega6.urdf";
  s.firmware = elf;
  s.unit = unit;
  s.poses = 3;
  s.hold_s = 1.0;
  s.sweep.points = 5;
  s.sweep.settle_s = 0.4;
  s.sweep.save = false;
  return s;
}

// Unit 1 has horn offsets of several degrees: the firmware's nominal calibration leaves joint
// errors of a few degrees; the fit the sweep writes (the pulse's line and the pot's, against the
// gauge) takes them to a fraction, open loop and PID. Without CAL_SET the after row would equal
// the before row.
TEST(HilCalibration, TheFitOnTheFirmwareCutsTheDrawnUnitsJointError) {
  REQUIRE_REAL_FW();
  const EmulatorCalibration r = calibrate_on_emulator(quick(elf, 1));
  std::fputs(r.table().c_str(), stdout);
  ASSERT_EQ(r.fits.size(), 6u);
  EXPECT_GT(r.max_mount_offset_deg, 3.0);
  EXPECT_GT(r.open_before.joint_rms_deg, 2.0);
  EXPECT_GT(r.pid_before.joint_rms_deg, 2.0);
  EXPECT_LT(r.open_after.joint_rms_deg, 0.35 * r.open_before.joint_rms_deg);
  EXPECT_LT(r.pid_after.joint_rms_deg, 0.35 * r.pid_before.joint_rms_deg);
  EXPECT_LT(r.pid_after.tool_mean_mm, r.pid_before.tool_mean_mm);
  int pot_lines_moved = 0;
  for (const DeviceJointFit& f : r.fits)
    if (std::abs(f.adc_d - f.adc_d_before) > 2.0) ++pot_lines_moved;
  EXPECT_GE(pot_lines_moved, 3);  // the horn offsets move the pots' zeros
  EXPECT_NE(r.json().find("\"armkit_emulator_calibration\""), std::string::npos);
}

// make_rig on the emulator with a drawn unit, calibrated on the firmware (--calibration joints):
// the unit first stands where the nominal pulses put it (several degrees off the plan's start);
// after the sweep the rig moves it back, so that the execution's start check passes and the
// firmware's reading agrees with the truth.
TEST(HilCalibration, TheEmulatorsArmIsTheDrawnUnitCalibratedAtThePlansStart) {
  REQUIRE_REAL_FW();
  const auto file = test::source_dir() / "scenarios/mega6/pick_place.yaml";
  Plan plan = plan_scenario(load_scenario(file), {});
  plan.source = file.string();
  RigSettings rs;
  rs.driver = RigDriver::kEmulator;
  rs.firmware = elf;
  rs.controller = ControllerKind::kPid;
  rs.as_built = RigUnit{2, 1, "joints"};
  ExecutionRig rig = make_rig(plan, rs);
  EXPECT_NE(rig.unit_note.find("as-built unit 2"), std::string::npos) << rig.unit_note;
  ASSERT_TRUE(rig.truth_chain);
  ASSERT_NE(rig.simulated_arm, nullptr);
  rig.hardware->configure();
  rig.hardware->activate();
  JointState js;
  ASSERT_TRUE(rig.hardware->read(js)) << rig.hardware->last_error();
  TruthState truth;
  ASSERT_TRUE(rig.hardware->truth(truth));
  const VecX start = plan.segments.front().trajectory.knot_position(0);
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(truth.position[j], start[j], 1.5 * kPi / 180) << "joint " << j;
    EXPECT_NEAR(js.position[j], truth.position[j], 1.5 * kPi / 180) << "joint " << j;
  }
  rig.hardware->deactivate();
  RigSettings kinematic = rs;
  kinematic.as_built->calibration = "kinematic";
  EXPECT_THROW(make_rig(plan, kinematic), InvalidArgument);
}

TEST(HilCalibration, BadSettingsAreRefused) {
  REQUIRE_REAL_FW();
  EmulatorCalibrationSettings s = quick(elf, 0);
  EXPECT_THROW(calibrate_on_emulator(s), InvalidArgument);
  s = quick(elf, 1);
  s.poses = 0;
  EXPECT_THROW(calibrate_on_emulator(s), InvalidArgument);
  s = quick(elf, 1);
  s.firmware = elf.parent_path() / "no_such_firmware.elf";
  EXPECT_THROW(calibrate_on_emulator(s), FileError);
}

}  // namespace
}  // namespace armkit
