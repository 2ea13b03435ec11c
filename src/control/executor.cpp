#include "armkit/control/executor.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

#include "armkit/core/error.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "armkit/trajectory/trajectory_io.hpp"

namespace armkit::control {
namespace {

using nlohmann::json;

// The reference of the latest periods, so that a reading taken some time before the period is
// compared with the reference of its moment.
class ReferenceHistory {
 public:
  ReferenceHistory(int n, double dt_s, double span_s)
      : dt_(dt_s), ring_(n, static_cast<Eigen::Index>(std::ceil(span_s / dt_s)) + 2) {}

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

Vec3 vec3_of(const json& j, const std::string& what) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw InvalidArgument(what + ": expected an array of 3 numbers");
  return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}

}  // namespace

ExecutionPlan plan_from_json(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw ParseError({source, line_at(text, e.byte), 0}, e.what());
  }
  auto fail = [&](const std::string& msg) -> ParseError { return ParseError({source, 0, 0}, msg); };
  if (!j.is_object() || j.value("format", "") != "armkit_plan")
    throw fail("not an armkit plan (expected \"format\": \"armkit_plan\")");
  if (j.value("version", 0) != 1)
    throw fail("plan version " + j.value("version", json(0)).dump() + " is not supported (1)");
  ExecutionPlan plan;
  plan.source = source;
  try {
    if (!j.value("success", false))
      throw InvalidArgument("the plan did not succeed (\"success\": false); nothing to execute");
    const json& robot = j.at("robot");
    plan.robot_file = robot.at("file").get<std::string>();
    plan.base_link = robot.at("base_link").get<std::string>();
    plan.tip_link = robot.at("tip_link").get<std::string>();
    plan.joints = robot.at("joint_names").get<std::vector<std::string>>();
    if (plan.joints.empty()) throw InvalidArgument("robot.joint_names: empty");
    if (j.contains("tool")) {
      const Vec3 xyz = vec3_of(j["tool"].at("tcp_xyz"), "tool.tcp_xyz");
      const Vec3 rpy = vec3_of(j["tool"].at("tcp_rpy"), "tool.tcp_rpy");
      plan.X_tip_tcp = Pose::Identity();
      plan.X_tip_tcp.linear() =
          (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
           Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
              .toRotationMatrix();
      plan.X_tip_tcp.translation() = xyz;
    }
    const json& segs = j.at("segments");
    if (!segs.is_array() || segs.empty())
      throw InvalidArgument("segments: expected a non-empty array");
    for (std::size_t k = 0; k < segs.size(); ++k) {
      const std::string where = "segment " + std::to_string(k);
      const json& s = segs[k];
      PlanStep step;
      step.kind = s.value("kind", "");
      step.task = s.value("task", -1);
      try {
        step.trajectory = trajectory_from_json(s.at("trajectory").dump(), source).trajectory;
      } catch (const ParseError& e) {
        throw InvalidArgument(where + ": trajectory: " + e.detail());
      }
      if (step.trajectory.joint_names() != plan.joints)
        throw InvalidArgument(where + ": trajectory joints differ from robot.joint_names");
      if (k > 0) {
        const auto& prev = plan.steps.back().trajectory;
        const VecX gap =
            step.trajectory.knot_position(0) - prev.knot_position(prev.num_knots() - 1);
        if (gap.cwiseAbs().maxCoeff() > 1e-6)
          throw InvalidArgument(where + ": starts " + std::to_string(gap.cwiseAbs().maxCoeff()) +
                                " rad away from where segment " + std::to_string(k - 1) + " ends");
      }
      if (s.contains("gripper_event")) {
        const json& ev = s["gripper_event"];
        const std::string type = ev.at("type").get<std::string>();
        if (type == "close") {
          step.event.type = PlanEvent::Type::kClose;
          step.event.link = ev.at("link").get<std::string>();
          step.event.mass = ev.at("mass_kg").get<double>();
          if (!(step.event.mass >= 0) || !std::isfinite(step.event.mass))
            throw InvalidArgument(where + ": gripper_event.mass_kg must be ≥ 0");
          step.event.p_link_com = vec3_of(ev.at("xyz"), where + ": gripper_event.xyz");
        } else if (type == "open") {
          step.event.type = PlanEvent::Type::kOpen;
        } else {
          throw InvalidArgument(where + ": gripper_event.type '" + type +
                                "': expected close or open");
        }
        step.event.object = ev.value("object", "");
      }
      plan.steps.push_back(std::move(step));
    }
  } catch (const json::exception& e) {
    throw fail(std::string("unexpected content: ") + e.what());
  } catch (const InvalidArgument& e) {
    throw fail(e.what());
  }
  return plan;
}

ExecutionPlan read_plan_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FileError(file.string() + ": cannot open the plan file");
  std::ostringstream os;
  os << in.rdbuf();
  return plan_from_json(os.str(), file.string());
}

namespace {

// A piece of the reference: a timed segment, or a hold at a configuration.
struct Phase {
  const CubicTrajectory* trajectory = nullptr;  // null: hold
  VecX hold;
  double duration = 0.0;
  int step = -1;         // plan step of a motion, or the step a dwell follows (-1: preroll)
  bool is_stop = false;  // a dwell after a motion: measure overshoot and settling
  const PlanEvent* event = nullptr;  // gripper action at the middle of a dwell
  const char* kind = "hold";
};

// Overshoot and settling being measured during one dwell.
struct StopTracker {
  VecX target, move, peak;  // peak excursion past the target, along the move (rad)
  VecX last_out;            // last time each joint was outside its band (s), −1: never
  double t_stop = 0.0;
};

}  // namespace

ExecutionReport execute_plan(const ExecutionPlan& plan, const KinematicChain& chain,
                             HardwareInterface& hw, JointController& controller,
                             SafetyMonitor* monitor, const ExecutorSettings& settings) {
  const int n = static_cast<int>(plan.joints.size());
  if (hw.joint_names() != plan.joints)
    throw InvalidArgument("execute_plan: the hardware's joints differ from the plan's");
  if (chain.variable_names() != plan.joints || controller.dof() != n)
    throw InvalidArgument("execute_plan: the chain or controller joints differ from the plan's");
  if (monitor && monitor->num_joints() != n)
    throw InvalidArgument("execute_plan: the safety monitor has the wrong number of joints");
  if (!(settings.preroll_s >= 0) || !(settings.stop_dwell_s >= 0) || !(settings.gripper_s >= 0) ||
      !(settings.final_dwell_s >= 0) || !(settings.settle_fraction > 0) ||
      !(settings.settle_floor_rad >= 0))
    throw InvalidArgument("execute_plan: durations must be ≥ 0 and the settle band > 0");
  if (settings.payload_kg && !(*settings.payload_kg >= 0))
    throw InvalidArgument("execute_plan: payload must be ≥ 0 kg");

  // The reference timeline.
  std::vector<Phase> phases;
  const VecX q_start = plan.steps.front().trajectory.knot_position(0);
  phases.push_back({nullptr, q_start, settings.preroll_s, -1, false, nullptr, "hold"});
  for (std::size_t k = 0; k < plan.steps.size(); ++k) {
    const PlanStep& s = plan.steps[k];
    const int sk = static_cast<int>(k);
    phases.push_back(
        {&s.trajectory, VecX(), s.trajectory.duration(), sk, false, nullptr, s.kind.c_str()});
    const bool last = k + 1 == plan.steps.size();
    double dwell = s.event.type != PlanEvent::Type::kNone
                       ? std::max(settings.gripper_s, settings.stop_dwell_s)
                       : settings.stop_dwell_s;
    if (last) dwell = std::max(dwell, settings.final_dwell_s);
    phases.push_back({nullptr, s.trajectory.knot_position(s.trajectory.num_knots() - 1), dwell, sk,
                      true, s.event.type != PlanEvent::Type::kNone ? &s.event : nullptr, "dwell"});
  }
  double planned = 0.0;
  for (const auto& p : phases) planned += p.duration;

  const double dt = 1.0 / controller.settings().rate_hz;
  ExecutionReport rep;
  rep.joints = plan.joints;
  rep.rms_error_rad = VecX::Zero(n);
  rep.max_error_rad = VecX::Zero(n);
  rep.max_temperature_c = VecX::Constant(n, std::nan(""));
  if (hw.state() == HardwareState::kUnconfigured) hw.configure();
  if (hw.state() == HardwareState::kInactive) hw.activate();

  JointState js;
  JointCommand cmd;
  cmd.position = VecX::Zero(n);
  VecX q(n), qd(n), qdd(n), q_prev(n), qd_meas = VecX::Zero(n), err(n);
  ChainWorkspace ws_ref(chain), ws_act(chain);
  if (!hw.read(js)) {
    rep.fault = "hardware: " + hw.last_error();
    return rep;
  }
  if (js.position.size() != n || !js.position.allFinite()) {
    rep.fault = "hardware: no valid joint reading";
    return rep;
  }
  {
    const double off = (js.position - q_start).cwiseAbs().maxCoeff();
    if (off > settings.start_tolerance_rad) {
      Eigen::Index j = 0;
      (js.position - q_start).cwiseAbs().maxCoeff(&j);
      rep.fault = "the arm is " + std::to_string(off * 180.0 / 3.14159265358979323846) +
                  "° from the plan's start at joint '" + plan.joints[static_cast<size_t>(j)] +
                  "'; move it to the start first";
      return rep;
    }
  }
  controller.reset(js.position);
  controller.set_payload(0.0, Vec3::Zero());
  q_prev = js.position;
  const double velocity_filter_s = 0.02;
  const double alpha = dt / (velocity_filter_s + dt);
  const double tol_floor = settings.settle_floor_rad;
  // Readings older than this are compared with the oldest reference kept (s).
  constexpr double kReadingAgeSpan = 0.25;
  ReferenceHistory history(n, dt, kReadingAgeSpan);
  double age_sum = 0.0;
  long ages = 0;

  auto wall0 = std::chrono::steady_clock::now();
  double t = 0.0, next_progress = 0.0, ee_sq = 0.0;
  long motion_ticks = 0;
  bool failed = false;
  StopTracker stop;
  for (std::size_t pi = 0; pi < phases.size() && !failed; ++pi) {
    const Phase& ph = phases[pi];
    if (ph.is_stop) {
      stop.target = ph.hold;
      const auto& tr = plan.steps[static_cast<size_t>(ph.step)].trajectory;
      stop.move = ph.hold - tr.knot_position(0);
      stop.peak = VecX::Zero(n);
      stop.last_out = VecX::Constant(n, -1.0);
      stop.t_stop = t;
    }
    bool event_done = ph.event == nullptr;
    double tau = 0.0;  // phase-local time, slowed by thermal derating
    double scale = 1.0;
    while (tau < ph.duration - 1e-12) {
      if (ph.trajectory) {
        ph.trajectory->evaluate(tau, q, qd, qdd);
        qd *= scale;
        qdd *= scale * scale;
      } else {
        q = ph.hold;
        qd.setZero();
        qdd.setZero();
      }
      if (!hw.read(js)) {
        rep.fault = "hardware: " + hw.last_error();
        failed = true;
        break;
      }
      qd_meas += alpha * ((js.position - q_prev) / dt - qd_meas);
      q_prev = js.position;
      history.push(q);
      const double age = std::isfinite(js.age_s) ? std::max(0.0, js.age_s) : 0.0;
      const VecX& q_at_reading = history.at_age(age);
      rep.reading_age_max_s = std::max(rep.reading_age_max_s, age);
      age_sum += age;
      ++ages;
      const VecX& c = controller.update(q, qd, qdd, js.position, q_at_reading);
      cmd.position = c;
      if (monitor) {
        const SafetyStatus st =
            monitor->update(q, q_at_reading, js.position, qd_meas, controller.model_torque(), dt);
        for (int i = 0; i < n; ++i)
          rep.max_temperature_c[i] = std::isnan(rep.max_temperature_c[i])
                                         ? st.temperature_c(i)
                                         : std::max(rep.max_temperature_c[i], st.temperature_c(i));
        if (st.state == SafetyState::kStopped) {
          rep.fault = std::string("safety: ") + st.reason;
          failed = true;
          break;
        }
        scale = st.speed_scale;
        rep.min_speed_scale = std::min(rep.min_speed_scale, scale);
      }
      // Errors: on ground truth when the hardware has it.
      const TruthState truth = hw.truth();
      rep.truth = truth.valid;
      const VecX& actual = truth.valid ? truth.position : js.position;
      const VecX& q_actual = truth.valid ? q : q_at_reading;  // the reference of that moment
      err = actual - q_actual;
      const Vec3 p_ref = tcp_pose(chain, ws_ref, q_actual).translation();
      const Vec3 p_act = tcp_pose(chain, ws_act, actual).translation();
      const double ee = (p_act - p_ref).norm();
      if (ph.trajectory) {
        rep.rms_error_rad += err.cwiseAbs2();
        rep.max_error_rad = rep.max_error_rad.cwiseMax(err.cwiseAbs());
        ee_sq += ee * ee;
        rep.ee_max_mm = std::max(rep.ee_max_mm, 1e3 * ee);
        ++motion_ticks;
      }
      if (ph.is_stop) {
        for (int i = 0; i < n; ++i) {
          const double mv = stop.move[i];
          const double past = mv >= 0 ? actual[i] - stop.target[i] : stop.target[i] - actual[i];
          stop.peak[i] = std::max(stop.peak[i], past);
          const double band = std::max(settings.settle_fraction * std::abs(mv), tol_floor);
          if (std::abs(actual[i] - stop.target[i]) > band) stop.last_out[i] = t + dt - stop.t_stop;
        }
      }
      if (!event_done && tau >= 0.5 * ph.duration) {
        // The gripper acts in the middle of the dwell; the place error is taken as it opens.
        const PlanEvent& ev = *ph.event;
        if (ev.type == PlanEvent::Type::kClose) {
          const double mass = settings.payload_kg ? *settings.payload_kg : ev.mass;
          Vec3 p_tip = ev.p_link_com;
          if (ev.link != plan.tip_link) {
            const RobotModel& model = chain.model();
            TreeWorkspace tws(model);
            VecX qf = model.neutral_configuration();
            for (int i = 0; i < n; ++i)
              qf[model.joint(chain.variable_joints()[static_cast<size_t>(i)]).position_index] =
                  q[i];
            forward_kinematics(model, tws, qf);
            const Pose X_RL = tws.X_RL[static_cast<size_t>(model.link_index(ev.link))];
            const Pose X_RT = tws.X_RL[static_cast<size_t>(model.link_index(plan.tip_link))];
            p_tip = X_RT.inverse() * (X_RL * ev.p_link_com);
          }
          hw.set_gripper(true, mass, p_tip);
          controller.set_payload(mass, p_tip);
        } else {
          PlaceMetrics pm;
          pm.step = ph.step;
          pm.object = plan.steps[static_cast<size_t>(ph.step)].event.object;
          pm.time_s = t;
          pm.error_m = p_act - p_ref;
          rep.places.push_back(pm);
          hw.set_gripper(false, 0.0, Vec3::Zero());
          controller.set_payload(0.0, Vec3::Zero());
        }
        event_done = true;
      }
      if (settings.on_period) settings.on_period(t, q, js.position, actual);
      if (settings.log) {
        std::ostream& o = *settings.log;
        if (rep.periods == 0) {
          o << "t,phase";
          for (const auto& name : plan.joints)
            o << ",ref_" << name << ",meas_" << name << ",actual_" << name << ",cmd_" << name;
          o << ",ee_error_mm\n";
        }
        o << t << ',' << ph.kind;
        for (int i = 0; i < n; ++i)
          o << ',' << q[i] << ',' << js.position[i] << ',' << actual[i] << ',' << c[i];
        o << ',' << 1e3 * ee << '\n';
      }
      if (!hw.write(cmd, dt)) {
        rep.fault = "hardware: " + hw.last_error();
        failed = true;
        break;
      }
      ++rep.periods;
      t += dt;
      tau += dt * scale;
      if (settings.progress && t >= next_progress) {
        next_progress = t + settings.progress_interval_s;
        settings.progress({t, planned, std::max(ph.step, 0) + 1,
                           static_cast<int>(plan.steps.size()), ph.kind,
                           rep.max_error_rad.size() ? rep.max_error_rad.maxCoeff() : 0.0});
      }
    }
    if (ph.is_stop && !failed) {
      StopMetrics sm;
      sm.step = ph.step;
      sm.kind = plan.steps[static_cast<size_t>(ph.step)].kind;
      sm.time_s = stop.t_stop;
      sm.move_rad = stop.move;
      sm.overshoot_pct = VecX::Zero(n);
      sm.settling_s = VecX::Zero(n);
      for (int i = 0; i < n; ++i) {
        const double mv = std::abs(stop.move[i]);
        sm.overshoot_pct[i] = mv >= 0.0174533 ? 100.0 * std::max(0.0, stop.peak[i]) / mv : 0.0;
        sm.settling_s[i] = std::max(0.0, stop.last_out[i]);
      }
      const TruthState truth = hw.truth();
      const VecX actual = truth.valid ? truth.position : js.position;
      sm.ee_error_mm = 1e3 * (tcp_pose(chain, ws_act, actual).translation() -
                              tcp_pose(chain, ws_ref, stop.target).translation())
                                 .norm();
      rep.stops.push_back(sm);
    }
  }
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  rep.duration_s = t;
  rep.realtime_factor = rep.wall_s > 0 ? t / rep.wall_s : 0.0;
  if (ages > 0) rep.reading_age_mean_s = age_sum / static_cast<double>(ages);
  if (motion_ticks > 0) {
    rep.rms_error_rad = (rep.rms_error_rad / static_cast<double>(motion_ticks)).cwiseSqrt();
    rep.ee_rms_mm = 1e3 * std::sqrt(ee_sq / static_cast<double>(motion_ticks));
  }
  rep.completed = !failed;
  return rep;
}

std::string report_to_json(const ExecutionReport& r) {
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  json j;
  j["format"] = "armkit_execution";
  j["version"] = 1;
  j["completed"] = r.completed;
  j["fault"] = r.fault;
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
  for (const auto& p : r.places)
    places.push_back(
        {{"step", p.step},
         {"object", p.object},
         {"time_s", p.time_s},
         {"error_mm", 1e3 * p.error_m.norm()},
         {"error_xyz_mm", {1e3 * p.error_m.x(), 1e3 * p.error_m.y(), 1e3 * p.error_m.z()}}});
  j["places"] = places;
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

}  // namespace armkit::control
