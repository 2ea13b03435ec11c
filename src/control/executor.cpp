#include "armkit/control/executor.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <ostream>

#include "armkit/core/error.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "json.hpp"

namespace armkit {
namespace {

using nlohmann::json;

// The reference of the latest periods, so that a reading taken some time before the period is
// compared with the reference of its moment.
class ReferenceHistory {
 public:
  ReferenceHistory(int n, double dt_s, double span_s)
      : dt_(dt_s), ring_(n, static_cast<Eigen::Index>(std::ceil(span_s / dt_s)) + 2), out_(n) {}

  void push(const VecX& q) {
    newest_ = (newest_ + 1) % ring_.cols();
    ring_.col(newest_) = q;
    count_ = std::min<Eigen::Index>(count_ + 1, ring_.cols());
  }
  /// The reference `age_s` before the newest, linear between periods; the oldest kept for an
  /// older age.
  const VecX& at_age(double age_s) {
    const double x = std::clamp(age_s / dt_, 0.0, static_cast<double>(count_ - 1));
    const auto k = static_cast<Eigen::Index>(std::floor(x));
    const double f = x - static_cast<double>(k);
    const auto col = [&](Eigen::Index back) {
      return ring_.col((newest_ - back + ring_.cols()) % ring_.cols());
    };
    out_ = col(k);
    if (f > 0.0) out_ += f * (col(k + 1) - out_);
    return out_;
  }

 private:
  double dt_;
  Eigen::MatrixXd ring_;
  Eigen::Index newest_ = -1, count_ = 0;
  VecX out_;
};

// A piece of the reference: a timed segment, or a hold at a configuration.
struct Phase {
  const CubicTrajectory* trajectory = nullptr;  // null: hold
  VecX hold;
  double duration = 0.0;
  int step = -1;         // plan segment of a motion, or the segment a dwell follows (-1: preroll)
  bool is_stop = false;  // a dwell after a motion: measure overshoot and settling
  const GripperEvent* event = nullptr;  // gripper action at the middle of a dwell
  const char* kind = "hold";
};

std::vector<Phase> build_phases(const Plan& plan, const ExecutorSettings& settings) {
  std::vector<Phase> phases;
  const VecX q_start = plan.segments.front().trajectory.knot_position(0);
  phases.push_back({nullptr, q_start, settings.preroll_s, -1, false, nullptr, "hold"});
  for (std::size_t k = 0; k < plan.segments.size(); ++k) {
    const PlanSegment& s = plan.segments[k];
    const int sk = static_cast<int>(k);
    phases.push_back(
        {&s.trajectory, VecX(), s.trajectory.duration(), sk, false, nullptr, to_string(s.kind)});
    const bool last = k + 1 == plan.segments.size();
    const bool acts = s.event.type != GripperEvent::Type::kNone;
    double dwell =
        acts ? std::max(settings.gripper_s, settings.stop_dwell_s) : settings.stop_dwell_s;
    if (last) dwell = std::max(dwell, settings.final_dwell_s);
    phases.push_back({nullptr, s.trajectory.knot_position(s.trajectory.num_knots() - 1), dwell, sk,
                      true, acts ? &s.event : nullptr, "dwell"});
  }
  return phases;
}

// Per-joint and end-effector tracking over the motion; overshoot and settling at every stop.
class TrackingObserver final : public ExecutionObserver {
 public:
  TrackingObserver(double settle_fraction, double settle_floor_rad,
                   const KinematicChain* truth_chain)
      : settle_fraction_(settle_fraction),
        settle_floor_(settle_floor_rad),
        truth_chain_(truth_chain) {}

  void on_start(const Plan& plan, const KinematicChain& chain) override {
    plan_ = &plan;
    chain_ = &chain;
    if (truth_chain_ == nullptr) truth_chain_ = &chain;
    ws_ref_.emplace(chain);
    ws_act_.emplace(*truth_chain_);
    const auto n = static_cast<Eigen::Index>(plan.joint_names.size());
    sum_sq_ = VecX::Zero(n);
    max_ = VecX::Zero(n);
    err_ = VecX::Zero(n);
    target_ = move_ = peak_ = last_out_ = VecX::Zero(n);
    stops_.reserve(plan.segments.size());
  }
  void on_period(const PeriodSample& s, PeriodControl&) override {
    err_ = s.actual - s.compared;
    const double ee = (s.p_actual - s.p_reference).norm();
    if (s.moving) {
      sum_sq_ += err_.cwiseAbs2();
      max_ = max_.cwiseMax(err_.cwiseAbs());
      ee_sq_ += ee * ee;
      ee_max_mm_ = std::max(ee_max_mm_, 1e3 * ee);
      ++ticks_;
    }
    if (s.at_stop) {
      for (Eigen::Index i = 0; i < err_.size(); ++i) {
        const double mv = move_[i];
        const double past = mv >= 0 ? s.actual[i] - target_[i] : target_[i] - s.actual[i];
        peak_[i] = std::max(peak_[i], past);
        const double band = std::max(settle_fraction_ * std::abs(mv), settle_floor_);
        if (std::abs(s.actual[i] - target_[i]) > band)
          last_out_[i] = s.time_s + s.period_s - t_stop_;
      }
    }
  }
  void on_stop_begin(const StopSample& stop) override {
    target_ = stop.target;
    move_ = stop.target -
            plan_->segments[static_cast<std::size_t>(stop.segment)].trajectory.knot_position(0);
    peak_.setZero();
    last_out_.setConstant(-1.0);
    t_stop_ = stop.time_s;
  }
  void on_stop_end(const StopSample& stop) override {
    const auto n = target_.size();
    StopMetrics sm;
    sm.step = stop.segment;
    sm.kind = to_string(plan_->segments[static_cast<std::size_t>(stop.segment)].kind);
    sm.time_s = t_stop_;
    sm.move_rad = move_;
    sm.overshoot_pct = VecX::Zero(n);
    sm.settling_s = VecX::Zero(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double mv = std::abs(move_[i]);
      sm.overshoot_pct[i] = mv >= 0.0174533 ? 100.0 * std::max(0.0, peak_[i]) / mv : 0.0;
      sm.settling_s[i] = std::max(0.0, last_out_[i]);
    }
    sm.ee_error_mm = 1e3 * (tcp_pose(*truth_chain_, *ws_act_, stop.actual).translation() -
                            tcp_pose(*chain_, *ws_ref_, target_).translation())
                               .norm();
    stops_.push_back(std::move(sm));
  }
  void on_finish(ExecutionReport& rep) override {
    rep.rms_error_rad = sum_sq_;
    rep.max_error_rad = max_;
    rep.ee_max_mm = ee_max_mm_;
    if (ticks_ > 0) {
      rep.rms_error_rad = (sum_sq_ / static_cast<double>(ticks_)).cwiseSqrt();
      rep.ee_rms_mm = 1e3 * std::sqrt(ee_sq_ / static_cast<double>(ticks_));
    }
    rep.stops = std::move(stops_);
  }
  /// The worst joint error so far (rad).
  [[nodiscard]] double max_error() const { return max_.size() ? max_.maxCoeff() : 0.0; }

 private:
  double settle_fraction_, settle_floor_;
  const Plan* plan_ = nullptr;
  const KinematicChain* chain_ = nullptr;
  const KinematicChain* truth_chain_;  // the actual TCP's kinematics
  std::optional<ChainWorkspace> ws_ref_, ws_act_;
  VecX sum_sq_, max_, err_;
  double ee_sq_ = 0.0, ee_max_mm_ = 0.0;
  long ticks_ = 0;
  VecX target_, move_, peak_;  // peak excursion past the target, along the move (rad)
  VecX last_out_;              // last time each joint was outside its band (s), −1: never
  double t_stop_ = 0.0;
  std::vector<StopMetrics> stops_;
};

// The TCP error where an object is released, taken as the gripper opens.
class PlaceObserver final : public ExecutionObserver {
 public:
  void on_start(const Plan& plan, const KinematicChain&) override {
    places_.reserve(plan.segments.size());
  }
  void on_gripper(const PeriodSample& s, const GripperEvent& event) override {
    if (event.type != GripperEvent::Type::kOpen) return;
    PlaceMetrics pm;
    pm.step = s.segment;
    pm.object = event.object;
    pm.time_s = s.time_s;
    pm.error_m = s.p_actual - s.p_reference;
    places_.push_back(std::move(pm));
  }
  void on_finish(ExecutionReport& rep) override { rep.places = std::move(places_); }

 private:
  std::vector<PlaceMetrics> places_;
};

// The safety monitor: stops on a fault, derates the speed, records the servo temperatures.
class SafetyObserver final : public ExecutionObserver {
 public:
  explicit SafetyObserver(SafetyMonitor& monitor) : monitor_(monitor) {}
  void on_start(const Plan& plan, const KinematicChain&) override {
    max_temperature_ =
        VecX::Constant(static_cast<Eigen::Index>(plan.joint_names.size()), std::nan(""));
  }
  void on_period(const PeriodSample& s, PeriodControl& control) override {
    const SafetyStatus st = monitor_.update(s.reference, s.reference_at_reading, s.measured,
                                            s.velocity, s.model_torque, s.period_s);
    for (Eigen::Index i = 0; i < max_temperature_.size(); ++i) {
      const int j = static_cast<int>(i);
      max_temperature_[i] = std::isnan(max_temperature_[i])
                                ? st.temperature_c(j)
                                : std::max(max_temperature_[i], st.temperature_c(j));
    }
    if (st.state == SafetyState::kStopped) {
      control.stop = true;
      control.fault = std::string("safety: ") + st.reason;
      return;
    }
    control.speed_scale = st.speed_scale;
    min_speed_scale_ = std::min(min_speed_scale_, st.speed_scale);
  }
  void on_finish(ExecutionReport& rep) override {
    rep.max_temperature_c = max_temperature_;
    rep.min_speed_scale = min_speed_scale_;
  }

 private:
  SafetyMonitor& monitor_;
  VecX max_temperature_;
  double min_speed_scale_ = 1.0;
};

// One CSV row per control period.
class LogObserver final : public ExecutionObserver {
 public:
  explicit LogObserver(std::ostream& out) : out_(out) {}
  void on_start(const Plan& plan, const KinematicChain&) override { plan_ = &plan; }
  void on_period(const PeriodSample& s, PeriodControl&) override {
    if (plan_) {  // the header, with the first row
      out_ << "t,phase";
      for (const auto& name : plan_->joint_names)
        out_ << ",ref_" << name << ",meas_" << name << ",actual_" << name << ",cmd_" << name;
      out_ << ",ee_error_mm\n";
      plan_ = nullptr;
    }
    out_ << s.time_s << ',' << s.phase;
    for (Eigen::Index i = 0; i < s.reference.size(); ++i)
      out_ << ',' << s.reference[i] << ',' << s.measured[i] << ',' << s.actual[i] << ','
           << s.command[i];
    out_ << ',' << 1e3 * (s.p_actual - s.p_reference).norm() << '\n';
  }

 private:
  std::ostream& out_;
  const Plan* plan_ = nullptr;
};

// ExecutorSettings::on_period.
class CallbackObserver final : public ExecutionObserver {
 public:
  explicit CallbackObserver(const ExecutorSettings& settings) : settings_(settings) {}
  void on_period(const PeriodSample& s, PeriodControl&) override {
    settings_.on_period(s.time_s, s.reference, s.measured, s.actual);
  }

 private:
  const ExecutorSettings& settings_;
};

// ExecutorSettings::progress, every progress_interval_s of hardware time.
class ProgressObserver final : public ExecutionObserver {
 public:
  ProgressObserver(const ExecutorSettings& settings, const TrackingObserver& tracking,
                   double planned_s, int steps)
      : settings_(settings), tracking_(tracking), planned_(planned_s), steps_(steps) {}
  void on_period(const PeriodSample& s, PeriodControl&) override {
    const double t = s.time_s + s.period_s;
    if (t < next_) return;
    next_ = t + settings_.progress_interval_s;
    settings_.progress(
        {t, planned_, std::max(s.segment, 0) + 1, steps_, s.phase, tracking_.max_error()});
  }

 private:
  const ExecutorSettings& settings_;
  const TrackingObserver& tracking_;
  double planned_;
  int steps_;
  double next_ = 0.0;
};

// The stepping loop: per period it samples the reference, reads the arm, runs the controller,
// shows the period to the observers, operates the gripper in the middle of a dwell that has an
// event, and writes the command. Every buffer is made here, so a period allocates nothing.
class Stepper {
 public:
  Stepper(const Plan& plan, const KinematicChain& chain, HardwareInterface& hw,
          JointController& controller, const ExecutorSettings& settings,
          const std::vector<ExecutionObserver*>& observers)
      : plan_(plan),
        hw_(hw),
        controller_(controller),
        settings_(settings),
        observers_(observers),
        n_(static_cast<Eigen::Index>(plan.joint_names.size())),
        dt_(1.0 / controller.settings().rate_hz),
        alpha_(dt_ / (kVelocityFilter + dt_)),
        history_(static_cast<int>(n_), dt_, kReadingAgeSpan),
        chain_(chain),
        truth_chain_(settings.truth_chain ? *settings.truth_chain : chain),
        ws_ref_(chain),
        ws_act_(truth_chain_),
        q_(n_),
        qd_(n_),
        qdd_(n_),
        q_prev_(n_),
        qd_meas_(VecX::Zero(n_)),
        at_reading_(n_),
        actual_(n_),
        compared_(n_),
        sample_{0.0,
                dt_,
                -1,
                "",
                false,
                false,
                q_,
                js_.position,
                at_reading_,
                actual_,
                compared_,
                qd_meas_,
                cmd_.position,
                controller.model_torque(),
                p_ref_,
                p_act_,
                0.0} {
    cmd_.position = VecX::Zero(n_);
    truth_state_.position = VecX::Zero(n_);
    truth_state_.velocity = VecX::Zero(n_);
    truth_state_.torque = VecX::Zero(n_);
  }

  /// Reads the arm and checks that it stands at `q_start`; false with `fault()` set if not.
  bool start(const VecX& q_start) {
    if (!hw_.read(js_)) return fail("hardware: " + hw_.last_error());
    if (js_.position.size() != n_ || !js_.position.allFinite())
      return fail("hardware: no valid joint reading");
    const double off = (js_.position - q_start).cwiseAbs().maxCoeff();
    if (off > settings_.start_tolerance_rad) {
      Eigen::Index j = 0;
      (js_.position - q_start).cwiseAbs().maxCoeff(&j);
      return fail("the arm is " + std::to_string(off * 180.0 / 3.14159265358979323846) +
                  "° from the plan's start at joint '" + plan_.joint_names[static_cast<size_t>(j)] +
                  "'; move it to the start first");
    }
    controller_.reset(js_.position);
    controller_.set_payload(0.0, Vec3::Zero());
    q_prev_ = js_.position;
    return true;
  }

  /// Runs the phases; false with `fault()` set when the hardware or an observer stopped it.
  bool run(const std::vector<Phase>& phases) {
    for (const Phase& ph : phases) {
      if (ph.is_stop) {
        t_stop_ = t_;
        for (auto* o : observers_) o->on_stop_begin({ph.step, t_stop_, ph.hold, actual_});
      }
      bool event_done = ph.event == nullptr;
      double tau = 0.0;  // phase-local time, slowed by derating
      double scale = 1.0;
      while (tau < ph.duration - 1e-12)
        if (!period(ph, tau, scale, event_done)) return false;
      if (ph.is_stop) {
        actual_ = hw_.truth(truth_state_) ? truth_state_.position : js_.position;
        for (auto* o : observers_) o->on_stop_end({ph.step, t_stop_, ph.hold, actual_});
      }
    }
    return true;
  }

  [[nodiscard]] const std::string& fault() const { return fault_; }
  [[nodiscard]] double time() const { return t_; }
  [[nodiscard]] int periods() const { return periods_; }
  [[nodiscard]] bool truth() const { return truth_; }
  [[nodiscard]] double age_max() const { return age_max_; }
  [[nodiscard]] double age_mean() const {
    return ages_ > 0 ? age_sum_ / static_cast<double>(ages_) : 0.0;
  }

 private:
  static constexpr double kVelocityFilter = 0.02;  // measured-velocity low-pass (s)
  // Readings older than this are compared with the oldest reference kept (s).
  static constexpr double kReadingAgeSpan = 0.25;

  bool fail(std::string why) {
    fault_ = std::move(why);
    return false;
  }

  bool period(const Phase& ph, double& tau, double& scale, bool& event_done) {
    if (ph.trajectory) {
      ph.trajectory->evaluate(tau, q_, qd_, qdd_);
      qd_ *= scale;
      qdd_ *= scale * scale;
    } else {
      q_ = ph.hold;
      qd_.setZero();
      qdd_.setZero();
    }
    if (!hw_.read(js_)) return fail("hardware: " + hw_.last_error());
    qd_meas_ += alpha_ * ((js_.position - q_prev_) / dt_ - qd_meas_);
    q_prev_ = js_.position;
    history_.push(q_);
    const double age = std::isfinite(js_.age_s) ? std::max(0.0, js_.age_s) : 0.0;
    at_reading_ = history_.at_age(age);
    age_max_ = std::max(age_max_, age);
    age_sum_ += age;
    ++ages_;
    cmd_.position = controller_.update(q_, qd_, qdd_, js_.position, at_reading_);
    // Errors: on ground truth when the hardware has it.
    const bool has_truth = hw_.truth(truth_state_);
    actual_ = has_truth ? truth_state_.position : js_.position;
    compared_ = has_truth ? q_ : at_reading_;  // the reference of that moment
    p_ref_ = tcp_pose(chain_, ws_ref_, compared_).translation();
    p_act_ = tcp_pose(truth_chain_, ws_act_, actual_).translation();
    sample_.time_s = t_;
    sample_.segment = ph.step;
    sample_.phase = ph.kind;
    sample_.moving = ph.trajectory != nullptr;
    sample_.at_stop = ph.is_stop;
    sample_.reading_age_s = age;
    control_.stop = false;
    control_.speed_scale = scale;
    for (auto* o : observers_) {
      o->on_period(sample_, control_);
      if (control_.stop) return fail(control_.fault);
    }
    scale = control_.speed_scale;
    truth_ = has_truth;
    if (!event_done && tau >= 0.5 * ph.duration) {
      gripper(*ph.event);
      event_done = true;
    }
    if (!hw_.write(cmd_, dt_)) return fail("hardware: " + hw_.last_error());
    ++periods_;
    t_ += dt_;
    tau += dt_ * scale;
    return true;
  }

  // The gripper acts in the middle of the dwell; observers see the period it acts in.
  void gripper(const GripperEvent& ev) {
    if (ev.type == GripperEvent::Type::kClose) {
      const double mass = settings_.payload_kg ? *settings_.payload_kg : ev.mass;
      // The planner's object frame in the tip link (check_plan: close events are on the tip).
      const Vec3 p_tip = ev.X_LO.translation();
      hw_.set_gripper(true, mass, p_tip);
      controller_.set_payload(mass, p_tip);
      for (auto* o : observers_) o->on_gripper(sample_, ev);
    } else {
      for (auto* o : observers_) o->on_gripper(sample_, ev);
      hw_.set_gripper(false, 0.0, Vec3::Zero());
      controller_.set_payload(0.0, Vec3::Zero());
    }
  }

  const Plan& plan_;
  HardwareInterface& hw_;
  JointController& controller_;
  const ExecutorSettings& settings_;
  const std::vector<ExecutionObserver*>& observers_;
  Eigen::Index n_;
  double dt_, alpha_;
  ReferenceHistory history_;
  const KinematicChain& chain_;
  const KinematicChain& truth_chain_;  // the actual TCP's kinematics (the plant's)
  ChainWorkspace ws_ref_, ws_act_;
  JointState js_;
  JointCommand cmd_;
  TruthState truth_state_;  // sized once, filled each period when the hardware has ground truth
  VecX q_, qd_, qdd_, q_prev_, qd_meas_, at_reading_, actual_, compared_;
  Vec3 p_ref_ = Vec3::Zero(), p_act_ = Vec3::Zero();
  PeriodSample sample_;
  PeriodControl control_;
  double t_ = 0.0, t_stop_ = 0.0;
  int periods_ = 0;
  bool truth_ = false;
  double age_max_ = 0.0, age_sum_ = 0.0;
  long ages_ = 0;
  std::string fault_;
};

void check_inputs(const Plan& plan, const KinematicChain& chain, const HardwareInterface& hw,
                  const JointController& controller, const SafetyMonitor* monitor,
                  const ExecutorSettings& settings) {
  try {
    check_plan(plan);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument("execute_plan: " + std::string(e.what()));
  }
  const int n = static_cast<int>(plan.joint_names.size());
  if (hw.joint_names() != plan.joint_names)
    throw InvalidArgument("execute_plan: the hardware's joints differ from the plan's");
  if (chain.variable_names() != plan.joint_names || controller.dof() != n)
    throw InvalidArgument("execute_plan: the chain or controller joints differ from the plan's");
  if (settings.truth_chain && settings.truth_chain->variable_names() != plan.joint_names)
    throw InvalidArgument("execute_plan: the truth chain's joints differ from the plan's");
  if (monitor && monitor->num_joints() != n)
    throw InvalidArgument("execute_plan: the safety monitor has the wrong number of joints");
  if (!(settings.preroll_s >= 0) || !(settings.stop_dwell_s >= 0) || !(settings.gripper_s >= 0) ||
      !(settings.final_dwell_s >= 0) || !(settings.settle_fraction > 0) ||
      !(settings.settle_floor_rad >= 0))
    throw InvalidArgument("execute_plan: durations must be ≥ 0 and the settle band > 0");
  if (settings.payload_kg && !(*settings.payload_kg >= 0))
    throw InvalidArgument("execute_plan: payload must be ≥ 0 kg");
  for (const auto* o : settings.observers)
    if (!o) throw InvalidArgument("execute_plan: an observer is null");
}

}  // namespace

ExecutionReport execute_plan(const Plan& plan, const KinematicChain& chain, HardwareInterface& hw,
                             JointController& controller, SafetyMonitor* monitor,
                             const ExecutorSettings& settings) {
  check_inputs(plan, chain, hw, controller, monitor, settings);
  const auto n = static_cast<Eigen::Index>(plan.joint_names.size());
  const std::vector<Phase> phases = build_phases(plan, settings);
  double planned = 0.0;
  for (const auto& p : phases) planned += p.duration;

  ExecutionReport rep;
  rep.joints = plan.joint_names;
  rep.rms_error_rad = VecX::Zero(n);
  rep.max_error_rad = VecX::Zero(n);
  rep.max_temperature_c = VecX::Constant(n, std::nan(""));
  if (hw.state() == HardwareState::kUnconfigured) hw.configure();
  if (hw.state() == HardwareState::kInactive) hw.activate();

  // The built-in observers, then the caller's; progress last, when the period is accounted.
  TrackingObserver tracking(settings.settle_fraction, settings.settle_floor_rad,
                            settings.truth_chain.get());
  PlaceObserver places;
  std::optional<SafetyObserver> safety;
  std::optional<LogObserver> log;
  std::optional<CallbackObserver> callback;
  std::optional<ProgressObserver> progress;
  std::vector<ExecutionObserver*> observers;
  if (monitor) observers.push_back(&safety.emplace(*monitor));
  observers.push_back(&tracking);
  observers.push_back(&places);
  if (settings.on_period) observers.push_back(&callback.emplace(settings));
  if (settings.log) observers.push_back(&log.emplace(*settings.log));
  observers.insert(observers.end(), settings.observers.begin(), settings.observers.end());
  if (settings.progress)
    observers.push_back(
        &progress.emplace(settings, tracking, planned, static_cast<int>(plan.segments.size())));

  Stepper stepper(plan, chain, hw, controller, settings, observers);
  if (!stepper.start(phases.front().hold)) {
    rep.fault = stepper.fault();
    return rep;
  }
  for (auto* o : observers) o->on_start(plan, chain);
  const auto wall0 = std::chrono::steady_clock::now();
  rep.completed = stepper.run(phases);
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  rep.fault = stepper.fault();
  rep.truth = stepper.truth();
  rep.periods = stepper.periods();
  rep.duration_s = stepper.time();
  rep.realtime_factor = rep.wall_s > 0 ? rep.duration_s / rep.wall_s : 0.0;
  rep.reading_age_max_s = stepper.age_max();
  rep.reading_age_mean_s = stepper.age_mean();
  for (auto* o : observers) o->on_finish(rep);
  return rep;
}

std::string report_to_json(const ExecutionReport& r) {
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  json j;
  j["format"] = "armkit_execution";
  j["version"] = 1;
  j["completed"] = r.completed;
  j["fault"] = r.fault;
  if (!r.driver.empty()) j["driver"] = r.driver;
  if (!r.controller.empty()) j["controller"] = r.controller;
  if (!r.controller_location.empty()) j["controller_location"] = r.controller_location;
  j["errors_measured_on"] =
      r.truth ? "simulated shaft angles"
              : "potentiometer readings, each against the reference of the moment it was taken";
  j["reading_age_ms"] = {{"mean", 1e3 * r.reading_age_mean_s}, {"max", 1e3 * r.reading_age_max_s}};
  j["duration_s"] = r.duration_s;
  j["wall_s"] = r.wall_s;
  j["realtime_factor"] = r.realtime_factor;
  j["control_periods"] = r.periods;
  json joints = json::array();
  for (std::size_t i = 0; i < r.joints.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    json e{{"joint", r.joints[i]},
           {"rms_error_deg", kDeg * r.rms_error_rad[k]},
           {"max_error_deg", kDeg * r.max_error_rad[k]}};
    if (r.max_temperature_c.size() == static_cast<Eigen::Index>(r.joints.size()) &&
        std::isfinite(r.max_temperature_c[k]))
      e["max_temperature_c"] = r.max_temperature_c[k];
    joints.push_back(e);
  }
  j["joints"] = joints;
  j["ee_rms_mm"] = r.ee_rms_mm;
  j["ee_max_mm"] = r.ee_max_mm;
  json places = json::array();
  for (const auto& p : r.places) {
    const Vec3 e = p.object_error_m.value_or(p.error_m);
    places.push_back({{"step", p.step},
                      {"object", p.object},
                      {"time_s", p.time_s},
                      {"error_mm", 1e3 * e.norm()},
                      {"error_xyz_mm", {1e3 * e.x(), 1e3 * e.y(), 1e3 * e.z()}},
                      {"error_measured_on", p.object_error_m ? "object (simulator)" : "tcp"},
                      {"tcp_error_mm", 1e3 * p.error_m.norm()},
                      {"grasp", p.grasp.empty() ? "unknown" : p.grasp}});
  }
  j["places"] = places;
  j["drops"] = r.drops;
  json stops = json::array();
  for (const auto& s : r.stops) {
    json os = json::array(), st = json::array();
    for (Eigen::Index i = 0; i < s.overshoot_pct.size(); ++i) {
      os.push_back(s.overshoot_pct[i]);
      st.push_back(s.settling_s[i]);
    }
    stops.push_back({{"step", s.step},
                     {"kind", s.kind},
                     {"time_s", s.time_s},
                     {"overshoot_pct", os},
                     {"settling_s", st},
                     {"ee_error_mm", s.ee_error_mm}});
  }
  j["stops"] = stops;
  j["min_speed_scale"] = r.min_speed_scale;
  return j.dump(2) + "\n";
}

namespace {
// printf into `out`.
[[gnu::format(printf, 2, 3)]] void appendf(std::string& out, const char* format, ...) {
  char line[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(line, sizeof line, format, args);
  va_end(args);
  out += line;
}
}  // namespace

std::string report_summary(const ExecutionReport& r) {
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  std::string o;
  appendf(o, "%s in %.2f s of arm time (%.3f s wall, %.0fx real time), %zu stops, %zu places\n",
          r.completed ? "executed" : "STOPPED", r.duration_s, r.wall_s, r.realtime_factor,
          r.stops.size(), r.places.size());
  if (!r.completed) o += "  fault: " + r.fault + "\n";
  appendf(o, "  tracking error (%s):\n", r.truth ? "true shaft angles" : "potentiometers");
  for (std::size_t i = 0; i < r.joints.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    appendf(o, "    %-14s rms %6.3f deg  max %6.3f deg", r.joints[i].c_str(),
            kDeg * r.rms_error_rad[k], kDeg * r.max_error_rad[k]);
    if (r.max_temperature_c.size() > k && std::isfinite(r.max_temperature_c[k]))
      appendf(o, "  servo %.1f °C", r.max_temperature_c[k]);
    o += "\n";
  }
  appendf(o, "  end effector: rms %.2f mm, max %.2f mm during motion\n", r.ee_rms_mm, r.ee_max_mm);
  for (const auto& p : r.places) {
    appendf(o, "  place '%s' at %.2f s: TCP error %.2f mm (x %.2f, y %.2f, z %.2f)",
            p.object.c_str(), p.time_s, 1e3 * p.error_m.norm(), 1e3 * p.error_m.x(),
            1e3 * p.error_m.y(), 1e3 * p.error_m.z());
    if (p.object_error_m)
      appendf(o, "; the object (%s) %.2f mm from its place (x %.2f, y %.2f, z %.2f)",
              p.grasp.c_str(), 1e3 * p.object_error_m->norm(), 1e3 * p.object_error_m->x(),
              1e3 * p.object_error_m->y(), 1e3 * p.object_error_m->z());
    o += "\n";
  }
  if (r.drops > 0) appendf(o, "  %d object(s) dropped\n", r.drops);
  double worst_os = 0, worst_settle = 0;
  for (const auto& s : r.stops) {
    worst_os = std::max(worst_os, s.overshoot_pct.maxCoeff());
    worst_settle = std::max(worst_settle, s.settling_s.maxCoeff());
  }
  appendf(o, "  stops: worst overshoot %.2f %%, worst settling %.3f s\n", worst_os, worst_settle);
  if (r.min_speed_scale < 1.0)
    appendf(o, "  thermal derating slowed the motion to %.0f %%\n", 100 * r.min_speed_scale);
  return o;
}

}  // namespace armkit
