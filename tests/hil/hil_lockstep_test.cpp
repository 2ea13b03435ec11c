// The firmware in the emulator as the executor's hardware in lockstep (HilLockstepDriver, make_rig
// with emulator_realtime = false): the shipped pick-and-place with each controller on the device.

#include <gtest/gtest.h>

#include <filesystem>

#include "armkit/core/error.hpp"
#include "armkit/execution/rig.hpp"
#include "armkit/hil/hil_link.hpp"
#include "armkit/model/load.hpp"
#include "armkit/model/servo.hpp"
#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

#define REQUIRE_REAL_FW()                                \
  const std::filesystem::path elf = ARMKIT_FIRMWARE_ELF; \
  if (!std::filesystem::exists(elf))                     \
  GTEST_SKIP() << "skipped: " << elf << " not built (cmake --build build --target firmware)"

const Plan& pick_place() {
  static const Plan plan = [] {
    const auto file = test::source_dir() / "scenarios/mega6/pick_place.yaml";
    Plan p = plan_scenario(load_scenario(file), {});
    p.source = file.string();
    return p;
  }();
  return plan;
}

ExecutionReport run_on_device(const std::filesystem::path& elf, ControllerKind kind,
                              bool* warned = nullptr) {
  RigSettings rs;
  rs.driver = RigDriver::kEmulator;
  rs.emulator_realtime = false;
  rs.firmware = elf;
  rs.controller = kind;
  ExecutionRig rig = make_rig(pick_place(), rs);
  EXPECT_NE(dynamic_cast<HilLockstepDriver*>(rig.hardware.get()), nullptr);
  EXPECT_EQ(rig.controller_location, "device");
  const ExecutionReport r = execute(pick_place(), rig, {});
  if (warned) *warned = dynamic_cast<HilLockstepDriver&>(*rig.hardware).following_warning();
  return r;
}

// Open loop completes on the device: its following error is the firmware's to check, with open
// loop's wide window and a warning for a reaction (before, the host's 5° check stopped it on the
// wrist under the payload).
TEST(HilLockstep, OpenLoopOnTheDeviceCompletesThePickAndPlace) {
  REQUIRE_REAL_FW();
  ASSERT_TRUE(pick_place().success);
  bool warned = true;
  const ExecutionReport r = run_on_device(elf, ControllerKind::kOpenLoop, &warned);
  ASSERT_TRUE(r.completed) << r.fault;
  EXPECT_EQ(r.drops, 0);
  ASSERT_EQ(r.places.size(), 2u);
  for (const auto& p : r.places) EXPECT_LT(p.error_m.norm(), 0.03) << p.object;
  std::printf("open loop on the device: places %.2f, %.2f mm, worst TCP %.1f mm, warning %d\n",
              1e3 * r.places[0].error_m.norm(), 1e3 * r.places[1].error_m.norm(), r.ee_max_mm,
              warned ? 1 : 0);
}

// Hybrid on the device in lockstep places both objects within the 3 mm.
TEST(HilLockstep, HybridOnTheDevicePlacesWithin3mm) {
  REQUIRE_REAL_FW();
  const ExecutionReport r = run_on_device(elf, ControllerKind::kHybrid);
  ASSERT_TRUE(r.completed) << r.fault;
  EXPECT_EQ(r.drops, 0);
  ASSERT_EQ(r.places.size(), 2u);
  for (const auto& p : r.places) {
    EXPECT_LT(p.error_m.norm(), 3e-3) << p.object;
    EXPECT_EQ(p.grasp, "contact");
  }
}

TEST(HilLockstep, BadSettingsAreRefused) {
  REQUIRE_REAL_FW();
  auto model = load_robot(test::source_dir() / "robots/mega6/mega6.urdf");
  auto servos = load_servo_table(test::source_dir() / "robots/mega6/servos.yaml");
  const auto joints = KinematicChain::extract(model, "base_link", "tool0")->variable_names();
  SimArm arm(model, servos, joints, "tool0");
  arm.configure();
  arm.activate();
  HilRig mcu(elf, arm);
  HilLockstepSettings s;
  s.setpoint_hz = 0;
  EXPECT_THROW(HilLockstepDriver(joints, mcu, arm, s), InvalidArgument);
  s = {};
  s.following = DeviceFollowing{};
  s.following->pid.window_rad = 11.0;
  EXPECT_THROW(HilLockstepDriver(joints, mcu, arm, s), InvalidArgument);
  EXPECT_THROW(HilLockstepDriver({"a", "b"}, mcu, arm, {}), InvalidArgument);
}

}  // namespace
}  // namespace armkit
