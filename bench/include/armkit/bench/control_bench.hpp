#pragma once
/// @file
/// `control-bench`: the seed paper's control experiments (Table 1, Figures 2–4, payload sweep,
/// thermal soak) rerun on the simulated mega6, each printed beside the paper's figure.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "armkit/control/executor.hpp"
#include "armkit/model/servo.hpp"
#include "armkit/plan/plan.hpp"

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

/// What `run_control_bench` runs.
struct ControlBenchSettings {
  double payload = 0.85;  ///< payload at the tool (kg), 0..5
  int trials = 20;        ///< pick-and-place trials for repeatability, 1..1000
  bool quick = false;     ///< smoke mode: short sweep and soak
};

/// A hold / step / push experiment on joint 2.
struct ControlStepResult {
  double overshoot_pct = 0, settling_s = 0, recovery_s = 0, final_error_deg = 0;
  double push_deflection_deg = 0;
  std::vector<double> t, q;  ///< joint-2 response: time (s), angle from the start (deg)
};

/// One payload of the sweep on the tracking path.
struct ControlPayloadPoint {
  double payload_kg = 0, tracking_max_deg = 0, ee_max_mm = 0;
};

/// What `run_control_bench` measured.
struct ControlBenchResult {
  std::vector<std::string> joints;
  double shoulder_horizontal_rad = 0;  ///< start of the step: the upper arm horizontal
  std::map<ControllerKind, ControlStepResult> steps;
  double tracking_duration_s = 0;  ///< the multi-point path's duration (s)
  /// Worst tracking error per joint (rad), per controller.
  std::map<ControllerKind, VecX> tracking_max_rad;
  std::vector<double> track_t;                     ///< hybrid's tracking error series: time (s)
  std::vector<std::vector<double>> track_err_deg;  ///< per joint, actual − reference (deg)
  std::vector<std::vector<double>> track_ref_deg;  ///< per joint, the reference (deg)
  std::vector<std::vector<double>> track_act_deg;  ///< per joint, the actual angle (deg)
  std::string pick_place_source;
  std::map<ControllerKind, std::vector<double>> place_err_mm;  ///< per place
  std::vector<double> ex, ey, ez;  ///< hybrid's place errors per axis (mm)
  std::vector<ControlPayloadPoint> payload_sweep;
  double payload_breakdown_kg = 0;  ///< first payload tracking beyond 1° (NaN: none)
  std::vector<double> soak_cycles, soak_hottest_c;  ///< thermal soak, per cycle
  std::string soak_end;
  std::vector<double> soak_temperatures_c;  ///< per joint at the end
  double sim_s = 0, wall_s = 0;             ///< arm time and wall time of all the runs (s)
};

/// @throws InvalidArgument for a payload or a trial count out of range.
void check_control_bench_settings(const ControlBenchSettings& settings);

/// Runs every experiment. @throws InvalidArgument as `check_control_bench_settings`; Error when a
/// pick-and-place trial stops.
ControlBenchResult run_control_bench(const ControlBenchSettings& settings);

/// Prints the report beside the paper's figures to stdout.
void print_control_bench(const ControlBenchSettings& settings, const ControlBenchResult& result);

/// The results as JSON text.
std::string control_bench_json(const ControlBenchSettings& settings,
                               const ControlBenchResult& result);

/// The paper's figures and tables beside armkit's (Table 1, Figure 2 per axis, Figure 3 the
/// joint-2 step, Figure 4 desired against actual angles, payload sweep, thermal soak) as the data
/// of a figures page (JSON, format "armkit_figures"; `armkit::page_html` makes the page).
std::string control_bench_figures_json(const ControlBenchSettings& settings,
                                       const ControlBenchResult& result);

}  // namespace armkit::bench
