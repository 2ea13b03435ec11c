#pragma once
/// @file
/// Calibration in the loop on the emulator (`armkit calibrate --hil ROBOT --unit K`): the real
/// firmware in simavr drives a simulated arm that is one drawn as-built unit (unit K of the family
/// drawn from seed S out of the robot's `as_built.yaml`, as `--arm as-built --unit K` draws it),
/// and `calibrate_device` runs on it over the lockstep driver. The firmware starts with its
/// nominal calibration; the sweep's angle reference is a digital angle gauge on each link (the
/// simulated arm's true angle plus normal noise of `gauge_sd_deg`), so that the fit corrects the
/// pot's line (horn mounting offset, span, ADC reference) as well as the pulse's. The errors are
/// measured at test poses before and after, with the firmware running open loop and PID: each
/// pose reached by a ramp, held, then the true joint angles and the true TCP (the unit's own
/// kinematics) against the commanded angles and their TCP on the nominal model.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "armkit/drivers/device_calibration.hpp"

namespace armkit {

/// How to run it.
struct EmulatorCalibrationSettings {
  std::filesystem::path robot_file;  ///< the robot (servos.yaml and as_built.yaml beside it)
  std::filesystem::path firmware;    ///< the firmware's ELF (armkit_mega.elf)
  int unit = 1;                      ///< which unit, from 1, 1..1000
  std::uint64_t seed = 1;            ///< the family's seed
  int poses = 5;                     ///< test poses, 1..100
  double pose_fraction = 0.6;        ///< the poses lie within this fraction of each joint's range
  double hold_s = 1.5;               ///< hold at each test pose before it is measured (s)
  /// The sweep (its `reference` is the gauge; `save` writes the emulated EEPROM).
  DeviceCalibrationSettings sweep;
  double gauge_sd_deg = 0.2;  ///< the gauge's noise (deg, 1 sd)
  std::uint64_t gauge_seed = 1;
};

/// Errors at the test poses.
struct DevicePoseErrors {
  double joint_rms_deg = 0.0;  ///< RMS over poses and joints (deg)
  double joint_max_deg = 0.0;  ///< worst joint (deg)
  double tool_mean_mm = 0.0;   ///< mean TCP position error (mm)
  double tool_max_mm = 0.0;    ///< worst TCP position error (mm)
};

/// The outcome.
struct EmulatorCalibration {
  std::string robot_file, spec_file, firmware;
  int unit = 1;
  std::uint64_t seed = 1;       ///< the family's seed
  std::uint64_t unit_seed = 0;  ///< the seed the unit is drawn from
  int poses = 0;
  double max_mount_offset_deg = 0.0;  ///< the unit's largest horn offset (for the reader)
  std::vector<std::string> joints;
  std::vector<DeviceJointFit> fits;  ///< per joint, what the firmware had and what it has now
  DevicePoseErrors open_before, open_after, pid_before, pid_after;
  double mcu_time_s = 0.0;   ///< emulated time of the whole run (s)
  double wall_time_s = 0.0;  ///< wall-clock time spent emulating (s)
  /// A plain-text report.
  [[nodiscard]] std::string table() const;
  /// The results as JSON ("armkit_emulator_calibration" version 1).
  [[nodiscard]] std::string json() const;
};

/// What `armkit calibrate` is asked: the board's calibration over a port, the calibration study
/// on simulated units (`sim`, calibration_study in sim/calibration.hpp) or the calibration of one
/// drawn unit on the firmware in the emulator (`hil`, `calibrate_on_emulator`).
struct CalibrationRequest {
  std::string port;                      ///< the board's port or a pty
  int baud = 1000000;                    ///< with `port`
  double range_deg = 60.0;               ///< the sweep's width per joint (port and hil)
  int points = 7;                        ///< the sweep's stops per joint
  double settle_s = 0.6;                 ///< hold at each stop (s)
  bool save = true;                      ///< CAL_SAVE after CAL_SET (port and hil)
  std::filesystem::path sim;             ///< the robot whose units the study draws
  std::filesystem::path hil;             ///< the robot whose unit the emulator's arm is
  std::filesystem::path firmware;        ///< hil: the firmware's ELF
  std::filesystem::path save_dir, plan;  ///< sim: the calibration files' folder, a plan to run
  int units = 5, poses = 10, unit = 1;   ///< sim: units; sim and hil: test poses; hil: the unit
  std::uint64_t seed = 1;                ///< sim and hil: the family's seed
};

/// What a calibration printed and, for sim and hil, its JSON ("" over a port).
struct CalibrationReport {
  std::string text, json;
};

/// Runs `request`: over the port the fits (each joint's pulse line, new and as it was) are the
/// text. @throws InvalidArgument without a port, sim or hil, and what the calibration throws.
CalibrationReport run_calibration(const CalibrationRequest& request);

/// Draws the unit, boots the firmware on it in the emulator (lockstep), measures the errors,
/// calibrates (`calibrate_device` with the gauge) and measures them again.
/// @throws InvalidArgument for settings out of range or a build without armkit::hil; FileError
/// or ParseError for a missing or bad robot, servo, as-built or firmware file; Error when the
/// firmware faults or the emulation stops.
EmulatorCalibration calibrate_on_emulator(const EmulatorCalibrationSettings& settings);

}  // namespace armkit
