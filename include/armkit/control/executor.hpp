#pragma once
/// @file
/// Executing a plan on a hardware interface: the plan file (format "armkit_plan") is read into an
/// `ExecutionPlan`; the executor samples each timed segment at the control rate, runs the
/// controller and the safety monitor, dwells at every stop (and operates the gripper there), and
/// measures tracking: per-joint error, end-effector error at every place, overshoot and settling
/// at each stop. On a simulated arm errors are measured on the true shaft angles; on a real arm on
/// the potentiometer readings.

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "armkit/control/controller.hpp"
#include "armkit/control/hardware_interface.hpp"
#include "armkit/control/safety.hpp"
#include "armkit/trajectory/cubic_trajectory.hpp"

namespace armkit::control {

/// A gripper action at the end of a segment.
struct PlanEvent {
  enum class Type { kNone, kClose, kOpen } type = Type::kNone;
  std::string object;
  std::string link;                ///< close: the link holding the object
  double mass = 0.0;               ///< close: object mass (kg)
  Vec3 p_link_com = Vec3::Zero();  ///< close: object origin in `link`'s frame (m)
};

/// One timed segment of a plan.
struct PlanStep {
  std::string kind;  ///< "transit", "approach", … as in the plan file
  int task = -1;
  CubicTrajectory trajectory;  ///< over ExecutionPlan::joints
  PlanEvent event;             ///< after the segment
};

/// What the executor needs from a plan file.
struct ExecutionPlan {
  std::string source;      ///< file name, for messages
  std::string robot_file;  ///< as written in the plan
  std::string base_link, tip_link;
  std::vector<std::string> joints;
  Pose X_tip_tcp = Pose::Identity();
  std::vector<PlanStep> steps;
};

/// Reads an "armkit_plan" JSON text. @throws ParseError (`source`:line for JSON syntax, the
/// segment index and field for content) for anything that is not a complete, consistent plan.
ExecutionPlan plan_from_json(const std::string& text, const std::string& source);
/// Reads a plan file. @throws FileError if unreadable, ParseError as above.
ExecutionPlan read_plan_file(const std::filesystem::path& file);

/// Progress of an execution, for a live line.
struct ExecutionProgress {
  double time_s = 0.0, duration_s = 0.0;  ///< hardware time and planned total (s)
  int step = 0, steps = 0;
  const char* kind = "";
  double max_error_rad = 0.0;  ///< worst joint error so far
};

/// Executor settings.
struct ExecutorSettings {
  double preroll_s = 0.5;            ///< hold at the start before moving (s)
  double stop_dwell_s = 0.3;         ///< hold at the end of every segment (s)
  double gripper_s = 0.4;            ///< hold while the gripper closes or opens (s), ≥ stop dwell
  double final_dwell_s = 0.5;        ///< hold after the last segment (s)
  std::optional<double> payload_kg;  ///< overrides every held object's mass (kg)
  double start_tolerance_rad = 0.035;  ///< the arm must start this close to the plan (rad, 2°)
  double settle_fraction = 0.02;       ///< settling band: this fraction of the move …
  double settle_floor_rad = 0.0035;    ///< … but never narrower than this (rad, 0.2°)
  double progress_interval_s = 0.1;    ///< hardware time between progress calls (s)
  std::function<void(const ExecutionProgress&)> progress;  ///< optional
  std::ostream* log = nullptr;  ///< CSV of every control period, optional
  /// Called every control period with the time (s), the reference, the measured and the actual
  /// (true when simulated, else measured) joint angles (rad); optional.
  std::function<void(double, const VecX&, const VecX&, const VecX&)> on_period;
};

/// Overshoot and settling of the joints at one stop.
struct StopMetrics {
  int step = 0;
  std::string kind;
  double time_s = 0.0;       ///< when the reference stopped (s)
  VecX move_rad;             ///< size of the move into this stop per joint (rad)
  VecX overshoot_pct;        ///< past the target, % of the move (0 for moves < 1°)
  VecX settling_s;           ///< into the band for good, after the reference stopped (s)
  double ee_error_mm = 0.0;  ///< TCP error at the end of the dwell (mm)
};

/// End-effector error where an object is released.
struct PlaceMetrics {
  int step = 0;
  std::string object;
  double time_s = 0.0;
  Vec3 error_m = Vec3::Zero();  ///< actual − planned TCP position, base frame (m)
};

/// The outcome of an execution.
struct ExecutionReport {
  bool completed = false;
  std::string fault;  ///< "" or why execution stopped
  /// Errors measured on simulated ground truth; otherwise on the readings, each against the
  /// reference of the moment it was taken (`JointState::age_s` before the period).
  bool truth = false;
  double reading_age_mean_s = 0.0;  ///< how old the readings were when read, on average (s)
  double reading_age_max_s = 0.0;   ///< and at most (s)
  double duration_s = 0.0;          ///< hardware time (s)
  double wall_s = 0.0;              ///< wall-clock time (s)
  double realtime_factor = 0.0;     ///< duration / wall time
  int periods = 0;
  VecX rms_error_rad, max_error_rad;        ///< per joint, over the motion
  double ee_rms_mm = 0.0, ee_max_mm = 0.0;  ///< TCP position error over the motion (mm)
  std::vector<StopMetrics> stops;
  std::vector<PlaceMetrics> places;
  VecX max_temperature_c;        ///< per servo (thermal model)
  double min_speed_scale = 1.0;  ///< lowest derating applied
  std::vector<std::string> joints;
};

/// Executes `plan` on `hw` (activated here if it is inactive). `chain` is the plan's base → tip
/// chain with the plan's TCP; `controller` drives the same joints; `monitor` may be null.
/// Execution stops at the first safety fault or hardware failure (report.fault says which).
/// @throws InvalidArgument when the plan, chain, controller and hardware disagree on the joints.
ExecutionReport execute_plan(const ExecutionPlan& plan, const KinematicChain& chain,
                             HardwareInterface& hw, JointController& controller,
                             SafetyMonitor* monitor, const ExecutorSettings& settings = {});

/// The report as JSON (format "armkit_execution" version 1), angles in degrees, lengths in mm.
std::string report_to_json(const ExecutionReport& report);

}  // namespace armkit::control
