#pragma once
/// @file
/// `control-bench`: the seed paper's control experiments (Table 1, Figures 2–4, the payload limit,
/// uptime and the thermal soak) rerun on the simulated mega6 with the paper's definitions, each
/// printed beside the paper's figure. PID is the headline where the paper used PID (Figures 2–4,
/// the payload limit, uptime), hybrid beside it. Every experiment runs on an arm made by a
/// factory (`BenchArmFactory`): the nominal arm, or the units of another arm model.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "armkit/bench/control_metrics.hpp"
#include "armkit/control/executor.hpp"
#include "armkit/model/servo.hpp"
#include "armkit/plan/plan.hpp"
#include "armkit/sim/as_built.hpp"
#include "armkit/sim/calibration.hpp"
#include "armkit/sim/sim_arm.hpp"

namespace armkit::bench {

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
/// The shipped scenario `scenarios/mega6/pick_place.yaml`, planned (its own seed) and read back as
/// an execution plan. @throws Error if it does not plan.
Plan shipped_pick_place_plan();

/// One arm the experiments run on: what the simulator builds (the plant) and what the controller
/// is told: the nominal kinematics (`Mega6Rig::chain`) or, after a kinematic calibration, the
/// fitted model (`host_model`), on which the pick-and-place runs as `compensate_plan` of the
/// nominal plan.
struct BenchUnit {
  std::string label;  ///< e.g. "nominal, servo draw 1"
  /// How the host knows the unit: "none" (the nominal data), "joints" (`calibrate_joints`) or
  /// "kinematic" (joints, then `calibrate_kinematics`).
  std::string calibration = "none";
  /// The controller's model; null: the nominal one (`Mega6Rig::model`).
  RobotModelPtr host_model;
  /// The plant's geometry: the true tool position is its forward kinematics of the true angles.
  RobotModelPtr plant_model;
  /// Builds the simulated arm (the plant) for `joints` with payloads at `tip_link`, its ADC noise
  /// drawn from `noise_seed`.
  std::function<std::unique_ptr<SimArm>(const std::vector<std::string>& joints,
                                        const std::string& tip_link, std::uint64_t noise_seed)>
      make_arm;
  /// The servo data the controller knows (nominal, or what calibration measured).
  ServoTable controller_servos;
};
/// Makes unit `index` (0-based) of the arm under test. Called once per unit.
using BenchArmFactory = std::function<BenchUnit(int index)>;

/// The nominal arm: the shipped model and servo data; unit i is the simulator's servo spread
/// drawn with unit seed i + 1 (`SimSettings::unit_seed`), the controller told the nominal data.
BenchArmFactory nominal_arm_factory(const Mega6Rig& rig);

/// The as-built arm: unit k is `as_built_arm(spec, ..., seed, k, level)`, drawn from the
/// distributions of `spec` and calibrated to `level` (the calibration runs here, a few seconds of
/// wall time per unit); the simulated arm has the unit's plant and the measured calibration.
BenchArmFactory as_built_arm_factory(const Mega6Rig& rig, const AsBuiltSpec& spec,
                                     std::uint64_t seed, CalibrationLevel level);

/// What `run_control_bench` runs.
struct ControlBenchSettings {
  double payload = 0.85;        ///< payload at the tool (kg), 0..5
  int trials = 20;              ///< Figure 2: runs of the pick-and-place on unit 1, 2..1000
  std::string arm = "nominal";  ///< "nominal" or "as-built"
  int units = 1;                ///< units of the arm for Table 1, 1..100
  /// As-built: how each unit is calibrated before the runs, "kinematic" or "joints" (or "none").
  std::string calibration = "kinematic";
  std::uint64_t seed = 1;  ///< as-built: the seed of the family the units are drawn from
  /// "sim", or "hil": Table 1 and Figures 2–4 also measured with the firmware's own controllers
  /// in the emulator (the nominal arm only; `firmware` the ELF).
  std::string driver = "sim";
  std::filesystem::path firmware;
  bool quick = false;  ///< smoke mode: short payload sweep and soak
};

/// Runs of the pick-and-place on Table 1's other units and for open loop.
inline constexpr int kTable1Runs = 3;
/// `--driver hil`: runs of the pick-and-place per controller on the device (up to 40 places). Under
/// PID and hybrid a place's error spreads with the sensor noise by about as much as the
/// controllers' means differ: 3 runs (6 places) do not order them (docs/benchmark-log.md,
/// 2026-12-24, issue 23).
inline constexpr int kHilTable1Runs = 20;
/// The payload limit's criterion: holding at full extension, joints 4 and 5 (wrist_roll,
/// wrist_pitch) oscillate by more than this peak to peak (deg) …
inline constexpr double kOscillationThresholdDeg = 0.5;
/// … or the arm no longer balances the torque: a joint's mean error in the hold beyond the
/// servo's proportional band (deg), where the servo is at full drive.
inline constexpr double kDroopLimitDeg = 2.0;

/// A hold / step / push experiment on joint 2 of one unit.
struct ControlStepResult {
  StepMetrics step;  ///< Figure 3 and Table 1: overshoot and ±2 % settling of the 30° step
  double final_error_deg = 0;
  double push_deflection_deg = 0;  ///< the push: how far joint 2 is pushed from where it held
  double push_recovery_s = 0;      ///< from the push's end until back within 0.5° for good
  std::vector<double> t, q;        ///< joint-2 response: time from the step (s), angle (deg)
};

/// The pick-and-place runs of one controller on one unit.
struct PickPlaceRuns {
  std::vector<std::vector<Vec3>> actual, target;  ///< per run, per place: true and planned TCP (m)
  std::vector<double> error_mm;                   ///< |actual − target| of every place (mm)
};

/// Figure 4 on one controller: the multi-point path's desired and actual angles.
struct TrackingRun {
  VecX max_error_rad;  ///< worst error per joint
  std::vector<double> t;
  std::vector<std::vector<double>> desired_deg, actual_deg;  ///< per joint
};

/// One payload of the sweep: holding at full extension.
struct ControlPayloadPoint {
  double payload_kg = 0;
  std::vector<double> oscillation_deg;  ///< joints 4 and 5: peak to peak about the trend (deg)
  double droop_deg = 0;                 ///< worst |mean error| of any joint in the hold (deg)
};

/// `--driver hil`: the shipped pick-and-place on the firmware in the emulator (in lockstep with
/// the nominal simulated arm, which works among the scenario's objects, the gripper driven by the
/// firmware's gripper pin, not the 0.85 kg point mass of the simulated runs), the controller on
/// the device; `min(trials, kHilTable1Runs)` runs, each on a fresh emulator with its own noise
/// seed.
struct HilPickPlace {
  bool completed = false;        ///< every run completed
  std::string fault;             ///< why a run stopped, "" when all completed
  std::vector<double> error_mm;  ///< |actual − planned TCP| at each place (mm), simulator truth
  /// Per completed run, per place: actual − planned TCP (m), for Figure 2's spread.
  std::vector<std::vector<Vec3>> place_error_m;
  double max_tcp_error_mm = 0.0;   ///< worst TCP error in motion (mm)
  bool following_warning = false;  ///< the firmware warned of a following error (0x400)
  double wall_s = 0.0, sim_s = 0.0;
};

/// What `run_control_bench` measured.
struct ControlBenchResult {
  std::vector<std::string> joints;
  std::vector<std::string> unit_labels;
  std::string calibration;             ///< unit 1's `BenchUnit::calibration`
  double shoulder_horizontal_rad = 0;  ///< the shoulder angle with the upper arm horizontal
  /// Full extension off the end stops, where the step starts and the payload is held (deg).
  std::vector<double> extended_deg;
  /// Table 1 and Figure 3: per controller, per unit.
  std::map<ControllerKind, std::vector<ControlStepResult>> steps;
  std::map<ControllerKind, std::vector<PickPlaceRuns>> runs;  ///< per controller, per unit
  std::string pick_place_source;
  double tracking_duration_s = 0;                  ///< the multi-point path's duration (s)
  std::map<ControllerKind, TrackingRun> tracking;  ///< Figure 4 on unit 1
  std::map<ControllerKind, std::vector<ControlPayloadPoint>> payload_sweep;  ///< PID and hybrid
  std::map<ControllerKind, double> payload_limit_kg;  ///< last payload within the criterion
  /// What ended it: "oscillation", "droop", both, or "" (NaN limit: within it over the sweep).
  std::map<ControllerKind, std::string> payload_limit_reason;
  int uptime_cycles = 0;  ///< cycles counted (the paper: 10)
  double uptime_operating_s = 0, uptime_down_s = 0;
  std::vector<double> soak_cycles, soak_hottest_c;  ///< thermal soak, per cycle
  std::string soak_end;
  std::vector<double> soak_temperatures_c;  ///< per joint at the end
  double sim_s = 0, wall_s = 0;             ///< arm time and wall time of all the runs (s)
  /// `--driver hil`: per controller (open loop, PID, hybrid on the device); empty with "sim".
  std::map<ControllerKind, HilPickPlace> hil;
  std::string hil_payload;  ///< what the HIL arm carries
  /// `--driver hil`: Table 1's step and push (Figure 3) and Figure 4 on the firmware, the
  /// simulated experiments' sequences streamed to the device, per controller.
  std::map<ControllerKind, ControlStepResult> hil_steps;
  std::map<ControllerKind, TrackingRun> hil_tracking;
};

/// @throws InvalidArgument for a payload, trial or unit count out of range, an unknown arm or
/// calibration.
void check_control_bench_settings(const ControlBenchSettings& settings);

/// Runs every experiment on the arm `settings.arm` names. @throws InvalidArgument as
/// `check_control_bench_settings`; Error when a pick-and-place run stops.
ControlBenchResult run_control_bench(const ControlBenchSettings& settings);
/// The same on the units `factory` makes (`settings.arm` is only the name reported).
ControlBenchResult run_control_bench(const ControlBenchSettings& settings,
                                     const BenchArmFactory& factory);

/// Table 1's cells of one controller: the means over the units, and the worst unit. A unit whose
/// step has not settled makes the recovery's mean and worst NaN (`units_not_settled` says how
/// many).
struct Table1Row {
  int units_not_settled = 0;
  double error_cm = 0, overshoot_pct = 0, recovery_s = 0;
  double error_cm_worst = 0, overshoot_pct_worst = 0, recovery_s_worst = 0;
  double push_recovery_s = 0;      ///< armkit's own: recovery from the end of a push (s)
  double push_deflection_deg = 0;  ///< how far the push moved joint 2 (deg)
};
Table1Row table1_row(const ControlBenchResult& result, ControllerKind kind);

/// Prints the report beside the paper's figures to stdout.
void print_control_bench(const ControlBenchSettings& settings, const ControlBenchResult& result);

/// The results as JSON text.
std::string control_bench_json(const ControlBenchSettings& settings,
                               const ControlBenchResult& result);

/// The paper's figures and tables beside armkit's (Table 1, Figure 2 per axis X, Y and Z, Figure 3
/// the joint-2 step, Figure 4 desired and actual angles, payload sweep, uptime and thermal soak)
/// as the data of a figures page (JSON, format "armkit_figures"; `armkit::page_html` makes it).
std::string control_bench_figures_json(const ControlBenchSettings& settings,
                                       const ControlBenchResult& result);

}  // namespace armkit::bench
