// Calibration in the loop on the emulator (calibrate_on_emulator): the firmware in simavr on a
// drawn as-built unit, `calibrate_device` over the lockstep driver with the simulated gauge, and
// the errors at test poses before and after.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "armkit/core/error.hpp"
#include "armkit/execution/emulator_calibration.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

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
