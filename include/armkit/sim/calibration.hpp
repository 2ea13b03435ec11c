#pragma once
/// @file
/// Calibration in the loop: the joint calibration a builder runs on a real mega6-class arm, run
/// against a simulated (as-built) arm, and the errors before and after it.
///
/// The procedure (`calibrate_joints`), per joint, the others held at their zero:
///  1. Send the servo `points` pulses across `range_fraction` of the joint's range, going up
///     and then down again (the two directions average out backlash and dead band).
///  2. At each stop wait `settle_s`, average `adc_samples` pot readings, and measure the link's
///     angle with an external reference: a digital angle gauge on the link (the ±0.2° class sold
///     for woodworking; shoulder, elbow, wrist pitch, and the rolls with the gauge on a flat of
///     the link) or, for the base, a printed protractor mat read at the tool; simulated as the
///     true link angle plus normal noise of `gauge_sd_deg`.
///  3. Fit the pot against the pulse (a line: both are the servo's own electrical quantities),
///     the measured angle against the pot (a line, the seed paper's PWM = m·θ + c through the
///     pot), and a cubic correction of the residual (the pot's linearity error).
/// It measures the horn's mounting offset, the pot's span and linearity and the ADC reference.
///
/// The kinematic calibration (`calibrate_kinematics`), after the joint calibration: the tool's
/// pointer is jogged onto `points` marks of known position (a printed 10 mm grid mat on the table
/// and printed height blocks; the marks known to ±0.5 mm with the tip aligned by eye) spread over
/// the workspace, and the joint readings recorded at each. A least-squares fit (Gauss–Newton,
/// with the as-built file's distributions as the prior) gives each joint's origin offset and
/// axis tilt. Simulated: poses drawn within the joints' ranges, held by PID, the true TCP plus
/// normal noise of `point_sd_mm` per axis as the mark. The host then commands, for a nominal
/// configuration q, the configuration of its calibrated model with the same TCP pose
/// (`compensate_pose`, `compensate_plan`).
///
/// The seam for benchmarks: `as_built_arm(...)` makes "unit k of the family drawn from seed S,
/// uncalibrated, joint-calibrated or joint- and kinematically calibrated": the simulated arm's
/// settings, the host's model (what the controller and the plan's chain use) and the plant's
/// model (for the actual TCP, `ExecutorSettings::truth_chain`).

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "armkit/control/controller.hpp"
#include "armkit/kinematics/chain.hpp"
#include "armkit/plan/plan.hpp"
#include "armkit/sim/as_built.hpp"
#include "armkit/sim/sim_arm.hpp"

namespace armkit {

/// The calibration procedure's settings (see the file comment).
struct CalibrationProcedure {
  int points = 9;               ///< stops per direction per joint
  double range_fraction = 0.8;  ///< of each joint's range, centred on its middle
  double settle_s = 0.8;        ///< wait at each stop before reading (s)
  int adc_samples = 32;         ///< pot readings averaged per stop, 2 ms apart
  double gauge_sd_deg = 0.2;    ///< the angle reference's measurement noise (deg, 1 sd)
  std::uint64_t seed = 1;       ///< the measurement noise's stream
};

/// Runs the procedure on `arm` (configured and activated here if needed) and returns the
/// calibration it measured; the arm is left holding the joints' zero pulses. @throws
/// InvalidArgument for settings out of range, Error when a joint did not move.
ArmCalibration calibrate_joints(SimArm& arm, const CalibrationProcedure& procedure = {});

/// The kinematic calibration's settings (see the file comment).
struct KinematicProcedure {
  int points = 40;           ///< tool points measured
  double fraction = 0.6;     ///< poses within this fraction of each joint's range
  double hold_s = 1.0;       ///< hold under PID before the point is taken (s)
  int adc_samples = 32;      ///< joint readings averaged per point
  double point_sd_mm = 0.5;  ///< the marks' position error per axis (mm, 1 sd)
  std::uint64_t seed = 2;    ///< poses and measurement noise
};

/// Fits each joint's origin offset and axis tilt (the joints of `spec`) from tool points taken on
/// `arm`, whose host calibration should already be the joint calibration. `nominal` is the
/// controller's chain. @throws InvalidArgument for settings out of range.
std::vector<JointGeometry> calibrate_kinematics(SimArm& arm,
                                                std::shared_ptr<const KinematicChain> nominal,
                                                const ServoTable& servos, const AsBuiltSpec& spec,
                                                const KinematicProcedure& procedure = {});

/// The configuration of `calibrated` whose TCP pose is `nominal`'s at q (Newton on the 6-D pose
/// error from q; both chains have the same joints).
VecX compensate_pose(const KinematicChain& nominal, const KinematicChain& calibrated,
                     const VecX& q);

/// `plan` with every knot moved by `compensate_pose` and its velocity mapped through the two
/// Jacobians, cubic Hermite between the knots. Execute it with `calibrated` as the chain.
Plan compensate_plan(const Plan& plan, const KinematicChain& nominal,
                     const KinematicChain& calibrated);

/// Static errors at test poses: each pose commanded through the arm's host calibration and held
/// `hold_s` under `kind`, then the true joint angles and the true TCP (the plant's kinematics)
/// against the commanded ones (the nominal kinematics).
struct PoseErrors {
  double joint_rms_deg = 0.0;  ///< RMS over poses and joints (deg)
  double joint_max_deg = 0.0;  ///< worst joint (deg)
  double tool_mean_mm = 0.0;   ///< mean TCP position error (mm)
  double tool_max_mm = 0.0;    ///< worst TCP position error (mm)
};

/// `n` poses uniform within `fraction` of each joint's range (seeded).
std::vector<VecX> test_poses(const KinematicChain& chain, int n, double fraction,
                             std::uint64_t seed);

/// Errors of `arm` at `poses` (chain variables of `nominal`, the model the poses were made on);
/// the controller is built from `servos` (nominal data only). With `host` (the host's calibrated
/// chain) each pose is commanded as `compensate_pose(nominal, host, q)`.
PoseErrors pose_errors(SimArm& arm, std::shared_ptr<const KinematicChain> nominal,
                       const ServoTable& servos, const std::vector<VecX>& poses,
                       ControllerKind kind, double hold_s = 1.5,
                       std::shared_ptr<const KinematicChain> host = nullptr);

/// How far a drawn unit is calibrated.
enum class CalibrationLevel {
  kNone,       ///< the host has the servo table's nominal calibration and the nominal model
  kJoints,     ///< `calibrate_joints`
  kKinematic,  ///< `calibrate_joints`, then `calibrate_kinematics`: the host's model is fitted
};
/// "none", "joints" or "kinematic".
const char* to_string(CalibrationLevel level);
/// The level named "kinematic", "joints" or "none". @throws InvalidArgument naming the accepted
/// values for any other name.
CalibrationLevel calibration_level_from_string(const std::string& name);

/// One as-built unit ready to run.
struct AsBuiltArm {
  SimSettings settings;       ///< for SimArm(model, servos, joints, tip, settings)
  RobotModelPtr host_model;   ///< the controller's model: the nominal one or the fitted one
  RobotModelPtr plant_model;  ///< the unit's own kinematics (as the SimArm's plant_model())
};

/// Unit k (0-based) of the family drawn from `seed`, calibrated to `level` by the procedures
/// run on a scratch copy of the same unit; everything else in the settings is `base`'s.
/// Running a plan made on the nominal model on it (b, t, X: the plan's base, tip and TCP):
///
///     auto u = as_built_arm(spec, model, servos, joints, t, S, k, CalibrationLevel::kKinematic);
///     SimArm arm(model, servos, joints, t, u.settings);
///     auto nominal = KinematicChain::extract(model, b, t, X);
///     auto host = KinematicChain::extract(u.host_model, b, t, X);
///     Plan run = u.host_model == model ? plan : compensate_plan(plan, *nominal, *host);
///     JointController ctl(host, servos, controller_settings);
///     ExecutorSettings es;
///     es.truth_chain = KinematicChain::extract(u.plant_model, b, t, X);
///     execute_plan(run, *host, arm, ctl, monitor, es);
AsBuiltArm as_built_arm(const AsBuiltSpec& spec, const RobotModelPtr& model,
                        const ServoTable& servos, const std::vector<std::string>& joints,
                        const std::string& tip_link, std::uint64_t seed, int k,
                        CalibrationLevel level, const SimSettings& base = {},
                        const CalibrationProcedure& procedure = {},
                        const KinematicProcedure& kinematic_procedure = {});

/// One unit's errors in the study.
struct CalibrationUnitResult {
  int unit = 0;
  std::uint64_t seed = 0;
  double max_mount_offset_deg = 0.0;  ///< the unit's largest horn offset (for the reader)
  PoseErrors open_before, open_after, pid_before, pid_after;
  PoseErrors open_kinematic, pid_kinematic;  ///< after the kinematic calibration too
  /// With a plan: the mean TCP error at its places (mm), open loop and PID, before, after the
  /// joint calibration and after the kinematic one too; NaN without a plan.
  double place_open_before_mm = NAN, place_open_joints_mm = NAN, place_open_kinematic_mm = NAN;
  double place_pid_before_mm = NAN, place_pid_joints_mm = NAN, place_pid_kinematic_mm = NAN;
};

/// The mean TCP error at the places of `plan` executed on `arm` (mm; NaN when the plan has no
/// place or the execution did not complete). `host` is the controller's chain (the plan's
/// base, tip and TCP on the host's model); the actual TCP is computed on the arm's plant model.
/// A plan made on the nominal model runs on a kinematically calibrated host as
/// `compensate_plan(plan, nominal, *host)`. The executor's start check allows 10° (an
/// uncalibrated unit reads a few degrees off where it stands).
double mean_place_error_mm(SimArm& arm, const Plan& plan,
                           std::shared_ptr<const KinematicChain> host, const ServoTable& servos,
                           ControllerKind kind);

/// The study `armkit calibrate --sim` runs: N units from a seed, each calibrated; errors at
/// `poses` test poses before and after, open loop and PID; the nominal arm beside them.
struct CalibrationStudy {
  std::string robot_file, spec_file;
  std::uint64_t seed = 1;
  int poses = 0;
  PoseErrors nominal_open, nominal_pid;
  std::string plan_file;  ///< the executed plan ("" without)
  double place_nominal_open_mm = NAN, place_nominal_pid_mm = NAN;
  std::vector<CalibrationUnitResult> units;
  /// A plain-text table of the results.
  [[nodiscard]] std::string table() const;
  /// The results as JSON ("armkit_calibration_study" version 1).
  [[nodiscard]] std::string json() const;
};

/// Runs the study on the robot at `robot_file` (its servos.yaml and as_built.yaml beside it);
/// with `save_dir` non-empty writes unit k's calibration to save_dir/unit_<k>.calibration.yaml;
/// with `plan_file` (a plan of this robot) executes it in every condition for the place errors.
/// @throws FileError / ParseError for missing or bad files.
CalibrationStudy calibration_study(const std::filesystem::path& robot_file, int units,
                                   std::uint64_t seed, int poses,
                                   const std::filesystem::path& save_dir = {},
                                   const CalibrationProcedure& procedure = {},
                                   const std::filesystem::path& plan_file = {});

}  // namespace armkit
