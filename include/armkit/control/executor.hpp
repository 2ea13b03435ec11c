#pragma once
/// @file
/// Executing a plan on a hardware interface. A stepping loop samples each timed segment at the
/// control rate, reads the arm, runs the controller and writes the command, dwells at every stop
/// (and operates the gripper there); it allocates nothing per period once started. What is
/// measured is the work of observers called every period, at stops and at gripper events:
/// tracking (per-joint error, end-effector error, overshoot and settling at each stop), the place
/// error, the CSV log, the safety monitor and progress, and any observer the caller adds. On a
/// simulated arm errors are measured on the true shaft angles; on a real arm on the potentiometer
/// readings.

#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armkit/control/controller.hpp"
#include "armkit/control/hardware_interface.hpp"
#include "armkit/control/safety.hpp"
#include "armkit/plan/plan.hpp"

namespace armkit {

/// Progress of an execution, for a live line.
struct ExecutionProgress {
  double time_s = 0.0, duration_s = 0.0;  ///< hardware time and planned total (s)
  int step = 0, steps = 0;
  const char* kind = "";
  double max_error_rad = 0.0;  ///< worst joint error so far
};

/// Overshoot and settling of the joints at one stop.
struct StopMetrics {
  int step = 0;  ///< the segment stopped after
  std::string kind;
  double time_s = 0.0;       ///< when the reference stopped (s)
  VecX move_rad;             ///< size of the move into this stop per joint (rad)
  VecX overshoot_pct;        ///< past the target, % of the move (0 for moves < 1°)
  VecX settling_s;           ///< into the band for good, after the reference stopped (s)
  double ee_error_mm = 0.0;  ///< TCP error at the end of the dwell (mm)
};

/// End-effector error where an object is released and, on a simulated arm with objects, where
/// the object ends up.
struct PlaceMetrics {
  int step = 0;
  std::string object;
  double time_s = 0.0;
  Vec3 error_m = Vec3::Zero();  ///< actual − planned TCP position, base frame (m)
  /// The object's position at the end of the execution, simulator truth, less where the plan put
  /// it down (its pose in the TCP at the grasp carried to the planned TCP at the release), base
  /// frame (m); absent when nothing measures the object.
  std::optional<Vec3> object_error_m;
  /// How the object was held: "contact" (the simulated fingers, by friction alone), "payload"
  /// (a point mass added at the tip), "" when not known (a real arm).
  std::string grasp;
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
  /// Objects that slipped out of the fingers or were not held when the gripper closed (a
  /// simulated arm with objects; the execution stops at the first).
  int drops = 0;
  VecX max_temperature_c;        ///< per servo (thermal model)
  double min_speed_scale = 1.0;  ///< lowest derating applied
  std::vector<std::string> joints;
  /// Filled by the caller that built the hardware (`armkit::execute` on a rig); "" leaves them
  /// out of the JSON: the driver ("sim", "serial", "hil"), the joint controller that ran
  /// ("open-loop", "pid", "hybrid") and where it ran ("host" or "device").
  std::string driver, controller, controller_location;
};

/// What the executor knows in one control period. The vectors are the executor's own buffers,
/// sized to the plan's joints (rows in `Plan::joint_names` order), valid during the call.
struct PeriodSample {
  double time_s = 0.0;               ///< hardware time at the start of the period (s)
  double period_s = 0.0;             ///< control period (s)
  int segment = -1;                  ///< the segment moving or dwelt after; -1 in the preroll
  const char* phase = "";            ///< the segment's kind while moving, else "hold" or "dwell"
  bool moving = false;               ///< the reference follows a segment's trajectory
  bool at_stop = false;              ///< in the dwell after a segment
  const VecX& reference;             ///< reference of this period (rad)
  const VecX& measured;              ///< the reading (rad)
  const VecX& reference_at_reading;  ///< the reference of the moment the reading was taken (rad)
  const VecX& actual;                ///< true angles when simulated, else the reading (rad)
  const VecX& compared;      ///< the reference `actual` is compared with: this period's when
                             ///< simulated, else the one of the reading's moment (rad)
  const VecX& velocity;      ///< measured joint velocity, low-pass filtered (rad/s)
  const VecX& command;       ///< the controller's command (rad)
  const VecX& model_torque;  ///< the controller's model torque (N·m per joint)
  const Vec3& p_reference;   ///< TCP at `compared`, base frame (m)
  const Vec3& p_actual;      ///< TCP at `actual`, base frame (m)
  double reading_age_s = 0;  ///< how old the reading was (s)
};

/// What observers may change in the period: stop the execution, or slow the reference.
struct PeriodControl {
  bool stop = false;         ///< end the execution after this observer; `fault` says why
  std::string fault;         ///< e.g. "safety: following error …"
  double speed_scale = 1.0;  ///< the reference's speed from the next period on (1: as planned)
};

/// A stop: the dwell after a segment, when it begins and when it ends.
struct StopSample {
  int segment = 0;
  double time_s = 0.0;  ///< when the reference stopped (s)
  const VecX& target;   ///< where the segment ends (rad)
  /// At the end: the true angles now when simulated, else the last reading; at the beginning:
  /// `PeriodSample::actual` of the last period (rad).
  const VecX& actual;
};

/// Watches an execution. Every call happens in the control loop: `on_period` must not allocate
/// for the loop to stay allocation-free (reserve in `on_start`).
class ExecutionObserver {
 public:
  virtual ~ExecutionObserver() = default;
  /// Before the first period, with the plan and its TCP chain.
  virtual void on_start(const Plan& plan, const KinematicChain& chain) {
    (void)plan;
    (void)chain;
  }
  /// Every control period, after the controller and before the command is written.
  virtual void on_period(const PeriodSample& sample, PeriodControl& control) {
    (void)sample;
    (void)control;
  }
  /// When the dwell after a segment begins and when it ends (not when execution stopped in it).
  virtual void on_stop_begin(const StopSample& stop) { (void)stop; }
  virtual void on_stop_end(const StopSample& stop) { (void)stop; }
  /// When the gripper closes or opens (the middle of a dwell), with that period's sample.
  virtual void on_gripper(const PeriodSample& sample, const GripperEvent& event) {
    (void)sample;
    (void)event;
  }
  /// After the last period: add what was measured to the report.
  virtual void on_finish(ExecutionReport& report) { (void)report; }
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
  /// Further observers, called every period after the built-in ones, in this order; not owned.
  std::vector<ExecutionObserver*> observers;
  /// The kinematics the actual TCP is computed with from the hardware's true joint angles: an
  /// as-built simulated arm's own (`SimArm::plant_model()`, the plan's base, tip and TCP);
  /// optional, default the plan's chain.
  std::shared_ptr<const KinematicChain> truth_chain;
};

/// Executes `plan` on `hw` (activated here if it is inactive). `chain` is the plan's base → tip
/// chain with the plan's TCP; `controller` drives the same joints; `monitor` may be null.
/// Execution stops at the first safety fault, observer stop or hardware failure (report.fault
/// says which). @throws InvalidArgument when the plan is not executable (`check_plan`) or the
/// plan, chain, controller and hardware disagree on the joints.
ExecutionReport execute_plan(const Plan& plan, const KinematicChain& chain, HardwareInterface& hw,
                             JointController& controller, SafetyMonitor* monitor,
                             const ExecutorSettings& settings = {});

/// The report as JSON (format "armkit_execution" version 1), angles in degrees, lengths in mm.
/// Each place's `error_mm` is the object's error when measured (`object_error_m`), else the TCP's;
/// `tcp_error_mm` is always the TCP's, `error_measured_on` says which, `grasp` how it was held.
std::string report_to_json(const ExecutionReport& report);
/// The report as the lines `armkit execute` and `armkit run` print: the outcome, each joint's
/// RMS and worst error (and hottest servo), the TCP error, each place's error, the drops, the
/// stops' worst overshoot and settling, the derating.
std::string report_summary(const ExecutionReport& report);

}  // namespace armkit
