#pragma once
/// @file
/// The rig a plan executes on, built in one call: the robot model named by the plan, its servo
/// table (servos.yaml beside the robot file; without one the simulated arm has industrial joint
/// drives from the URDF's limits), the plan's base → tip chain with its TCP, the
/// hardware (the simulated arm; the serial driver to a board or a pty; or the firmware in the
/// emulator on the simulated arm, reached over its pty), the joint controller and the safety
/// monitor. On the simulated arm the controller runs on the host; over serial and in the
/// emulator it runs on the device (the firmware's open-loop, PID or hybrid mode), the host
/// streaming the reference and, for hybrid, the model feedforward.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "armkit/control/controller.hpp"
#include "armkit/control/executor.hpp"
#include "armkit/control/hardware_interface.hpp"
#include "armkit/control/safety.hpp"
#include "armkit/drivers/serial_driver.hpp"
#include "armkit/model/servo.hpp"
#include "armkit/plan/plan.hpp"

namespace armkit {

class SimArm;

/// Which hardware executes the plan.
enum class RigDriver {
  kSim,     ///< the simulated arm (MuJoCo and the servo model), started where the plan starts
  kSerial,  ///< the serial protocol to a board, or to the pty of `armkit hil` (the emulator)
  /// The firmware in the emulator (simavr) on the simulated arm, in lockstep with the executor
  /// (`HilLockstepDriver`) or in real time through the serial driver over the emulator's pty
  /// (`RigSettings::emulator_realtime`); only when armkit is built with armkit::hil.
  kEmulator,
};
/// "sim", "serial" or "hil" (the emulator).
const char* to_string(RigDriver driver);
/// The driver named "sim", "serial", "hil" or "emulator" (the same as "hil"). @throws
/// InvalidArgument for any other name.
RigDriver rig_driver_from_string(const std::string& name);
/// Where the joint controller of `driver` runs: "host" (the simulated arm) or "device".
const char* controller_location(RigDriver driver);

/// The simulated arm as one drawn as-built unit instead of the nominal arm: unit `unit` of the
/// family drawn from `seed` out of the distributions in `as_built.yaml` beside the robot file
/// (`as_built_arm`), calibrated as `armkit control-bench --arm as-built` calibrates its units.
struct RigUnit {
  int unit = 1;            ///< which unit, from 1 (control-bench's "unit K"), 1..1000
  std::uint64_t seed = 1;  ///< the family's seed (control-bench's units are drawn from seed 1)
  /// What the host knows of the unit: "kinematic" (the joint calibration, then the kinematic
  /// one: the host has the fitted model and the plan runs as `compensate_plan` of itself),
  /// "joints" (the joint calibration only) or "none" (the datasheet calibration).
  std::string calibration = "kinematic";
};

/// How to build the rig.
struct RigSettings {
  RigDriver driver = RigDriver::kSim;
  std::string port;                ///< serial: the device, e.g. /dev/ttyACM0 or the emulator's pty
  int baud = 1000000;              ///< serial: baud rate
  std::filesystem::path firmware;  ///< emulator: the firmware's ELF (armkit_mega.elf)
  /// The joint controller: on the host for the simulated arm, on the device (SET_CONTROL) over
  /// serial and in the emulator.
  ControllerKind controller = ControllerKind::kHybrid;
  /// Serial and emulator: the firmware's following-error window and reaction per controller, sent
  /// at activation. The device checks it at 1 kHz on its own measurement, so the host's safety
  /// monitor leaves the following error to it (position, velocity and thermal stay on the host).
  DeviceFollowing device_following;
  /// Emulator: in lockstep (false, the default: `HilLockstepDriver`, each control period
  /// advances the MCU and the arm by exactly the period, so the result does not depend on how
  /// loaded the host is), or in real time behind a pty, reached by the serial driver (true: its
  /// threads and the pty in the loop too, the MCU falling behind the host's stream when the
  /// host cannot emulate it in real time). The serial driver over a pty is also what
  /// `armkit hil` and `--driver serial --port PTY` give.
  bool emulator_realtime = false;
  /// Sim and emulator: the simulated arm's sensor-noise seed (unset: the simulator's).
  std::optional<std::uint64_t> noise_seed;
  /// The safety monitor trips at this factor times the model's velocity limit (1.25: 25 % above
  /// the limit the planner timed against).
  double velocity_margin = 1.25;
  /// Sim and emulator: run on this as-built unit (needs servos.yaml and as_built.yaml beside the
  /// robot file); unset: the nominal arm. In the emulator the firmware converts with its own
  /// calibration: "none" leaves its nominal one, "joints" runs `calibrate_device` on the unit
  /// first (an angle gauge on each link as the reference, not saved to the EEPROM); "kinematic"
  /// needs the sim driver.
  std::optional<RigUnit> as_built;
};

/// Everything an execution needs, owned together. Move-only.
struct ExecutionRig {
  std::filesystem::path robot_file;  ///< the robot file found for the plan
  RobotModelPtr model;
  ServoTable servos;
  std::shared_ptr<const KinematicChain> chain;  ///< the plan's base → tip chain with its TCP
  /// What the hardware needs alive, destroyed after it (the emulator and its simulated arm).
  std::shared_ptr<void> backend;
  std::unique_ptr<HardwareInterface> hardware;
  /// The host's controller: the one asked for on the simulated arm; open loop (the reference
  /// streamed as it is) when the device runs the controller.
  std::unique_ptr<JointController> controller;
  std::unique_ptr<SafetyMonitor> monitor;
  RigDriver driver = RigDriver::kSim;                        ///< as built
  ControllerKind controller_kind = ControllerKind::kHybrid;  ///< the controller that runs
  std::string controller_location = "host";                  ///< where it runs: "host" or "device"
  /// What the rig stands in for, when it is not the robot's own servo data: without a servos.yaml
  /// the simulated arm has industrial joint drives (`DriveModel::kIndustrial`, open loop on the
  /// host); "" otherwise.
  std::string drive_note;
  /// The simulated arm (owned by `hardware` or `backend`) when the rig has one, else null.
  SimArm* simulated_arm = nullptr;
  /// What the simulated arm works among: the scenario's scene and objects and the gripper (its
  /// drive and where its numbers come from), or why there are none; "" without a simulated arm.
  std::string world_note;
  /// An as-built unit (`RigSettings::as_built`): the unit's own kinematics, on which the true TCP
  /// is computed (`ExecutorSettings::truth_chain`); null on the nominal arm.
  std::shared_ptr<const KinematicChain> truth_chain;
  /// An as-built unit calibrated kinematically: the nominal chain the plan was made on. `chain`
  /// is then the fitted model's, and `execute` runs `compensate_plan(plan, *plan_chain, *chain)`
  /// (the fitted model's configurations with the plan's TCP poses). Null otherwise.
  std::shared_ptr<const KinematicChain> plan_chain;
  /// Which unit the simulated arm is and how it was calibrated; "" on the nominal arm.
  std::string unit_note;
  /// The start check's tolerance when the rig needs a wider one than `ExecutorSettings`' (rad):
  /// an uncalibrated as-built unit reads a few degrees off where it stands (10°, as the
  /// calibration study allows); 0 otherwise.
  double start_tolerance_rad = 0.0;
};

/// The host's share of the hybrid controller on a device: the model feedforward of the host's
/// hybrid controller (`JointController::model_feedforward`) on `chain` with `servos`, the payload
/// from the grasp on.
std::shared_ptr<DeviceFeedforward> make_model_feedforward(
    std::shared_ptr<const KinematicChain> chain, const ServoTable& servos);

/// The robot file of `plan`: as written when it exists, else beside `plan.source` (the plan
/// file). @throws FileError when neither exists.
std::filesystem::path find_robot_file(const Plan& plan);

/// What executing on `robot_file` with `settings` needs, checked before any planning: the servo
/// data (servos.yaml beside the robot file) for the serial and emulator drivers, the firmware for
/// the emulator, a port for serial; for an as-built unit the sim or the emulator driver,
/// servos.yaml and as_built.yaml, a unit in 1..1000 and a known calibration (not kinematic in the
/// emulator). @throws FileError or InvalidArgument as `make_rig` would.
void check_execution_needs(const std::filesystem::path& robot_file, const RigSettings& settings);

/// Builds the rig for `plan`. The serial driver connects when the execution activates it.
/// The simulated arm of the sim driver works among the scene and objects of the
/// scenario the plan was made from (`Plan::scenario_file`, as written or beside the plan file),
/// the objects loose on the scene and held by the gripper's fingers by contact alone: the
/// scenario's palm and finger boxes, driven by the robot's gripper servo (the servo class of
/// servos.yaml that no joint uses, e.g. mega6's MG90S) or, without servo data,
/// `default_parallel_gripper`. Without the scenario the arm has no objects and a held payload
/// is a point mass at the tip. The emulator's simulated arm stays bare until the firmware's gripper
/// channel drives its fingers (issue 23).
/// @throws FileError when the robot file, the firmware or (for serial and emulator) its servos.yaml
/// is missing,
/// InvalidArgument for bad settings (a serial driver without a port, a margin ≤ 0, the emulator in
/// a build without armkit::hil) or a plan whose joints are not the chain base_link → tip_link of
/// the robot, and what loading the robot or starting the emulator throws.
ExecutionRig make_rig(const Plan& plan, const RigSettings& settings = {});

/// Executes `plan` on `rig` with its safety monitor; the report names the driver, the controller
/// and where it ran. On a simulated arm with a gripper a
/// `GraspMonitor` watches the grasps (a drop stops the execution; the report's places get the
/// objects' errors on the simulator and `drops` the count; `payload_kg` sets the objects' mass in
/// the simulator too), and every gripper dwell lasts at least twice the fingers' full stroke time
/// plus 0.1 s, so that they close before the arm moves on. @throws what `execute_plan` throws.
ExecutionReport execute(const Plan& plan, ExecutionRig& rig, const ExecutorSettings& settings = {});

}  // namespace armkit
