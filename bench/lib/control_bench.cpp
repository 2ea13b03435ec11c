// The experiments, each on a simulated mega6 made by the arm factory (MuJoCo + the servo model),
// payload 0.85 kg at the tool unless the experiment varies it (docs/control.md gives the readings
// of the paper's definitions):
//  - step (Figure 3, Table 1's overshoot and recovery): joint 2 (shoulder) steps 30° up at full
//    extension (upper arm 5° above horizontal, forearm horizontal); overshoot past the target as %
//    of the step and the ±2 % settling time, which is the paper's recovery time; then armkit's own
//    disturbance figure: a push of half the servo's stall torque for 0.3 s, recovery timed from
//    the push's end until back within 0.5° for good;
//  - tracking (Figure 4): a multi-point joint-space path through 6 waypoints timed by armkit's
//    spline at half the joint limits; desired and actual angles, worst error per joint;
//  - repeatability (Figure 2): the shipped pick-and-place run `trials` times back to back on one
//    unit (each run starts where the last one's return left the arm, the sensor noise runs on);
//    the deviation of each place position from the runs' mean, per axis; the error against the
//    planned place (accuracy) separately; Table 1's average error is the accuracy;
//  - payload limit: holding at full extension with 0–2 kg, the oscillation of joints 4 and 5;
//  - uptime and thermal soak: the pick-and-place and its return cycle after cycle on one arm with
//    the safety monitor's thermal model, until the temperatures are steady or derating starts.

#include "armkit/bench/control_bench.hpp"
#include "control_bench_common.hpp"
#include "control_bench_hil.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>

#include "armkit/control/executor.hpp"
#include "armkit/control/safety.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/paths.hpp"
#include "armkit/execution/rig.hpp"
#include "armkit/execution/soak.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "armkit/model/load.hpp"
#include "armkit/sim/sim_arm.hpp"
#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"
#include "armkit/trajectory/spline_timing.hpp"

namespace armkit::bench {

using namespace control_detail;

Mega6Rig load_mega6_rig() {
  Mega6Rig r;
  const std::filesystem::path urdf = data_dir() / "robots" / "mega6" / "mega6.urdf";
  r.model = load_robot(urdf);
  r.servos = load_servo_table(urdf.parent_path() / "servos.yaml");
  r.chain = KinematicChain::extract(r.model, "base_link", r.tip);
  r.joints = r.chain->variable_names();
  return r;
}

Plan shipped_pick_place_plan() {
  const std::filesystem::path file = data_dir() / "scenarios" / "mega6" / "pick_place.yaml";
  const Scenario s = load_scenario(file);
  Plan plan = plan_scenario(s, {});
  if (!plan.success) throw Error(file.string() + " did not plan");
  plan.source = file.string();
  return plan;
}

BenchArmFactory nominal_arm_factory(const Mega6Rig& rig) {
  return [model = rig.model, servos = rig.servos](int index) {
    BenchUnit u;
    u.label = "nominal, servo draw " + std::to_string(index + 1);
    u.plant_model = model;
    u.controller_servos = servos;
    const auto unit_seed = static_cast<std::uint64_t>(index + 1);
    u.make_arm = [model, servos, unit_seed](const std::vector<std::string>& joints,
                                            const std::string& tip, std::uint64_t noise_seed) {
      SimSettings ss;
      ss.unit_seed = unit_seed;
      ss.noise_seed = noise_seed;
      return std::make_unique<SimArm>(model, servos, joints, tip, ss);
    };
    return u;
  };
}

BenchArmFactory as_built_arm_factory(const Mega6Rig& rig, const AsBuiltSpec& spec,
                                     std::uint64_t seed, CalibrationLevel level) {
  return [=](int k) {
    const AsBuiltArm a =
        as_built_arm(spec, rig.model, rig.servos, rig.joints, rig.tip, seed, k, level);
    BenchUnit u;
    u.calibration = to_string(level);
    u.label = "as built, unit " + std::to_string(k + 1) + " (calibration: " + u.calibration + ")";
    u.plant_model = a.plant_model;
    if (a.host_model != rig.model) u.host_model = a.host_model;
    u.controller_servos = rig.servos;
    u.make_arm = [model = rig.model, servos = rig.servos, ss = a.settings](
                     const std::vector<std::string>& joints, const std::string& tip,
                     std::uint64_t noise_seed) {
      SimSettings s = ss;
      s.noise_seed = noise_seed;
      return std::make_unique<SimArm>(model, servos, joints, tip, s);
    };
    return u;
  };
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kHoldSettleS = 1.5;  // payload hold: settling before the record (s)
constexpr double kHoldRecordS = 2.0;  // payload hold: recorded (s)
constexpr int kUptimeCycles = 10;     // the paper's count
// Back-to-back runs start where the last one left the arm: open loop under the payload stands a
// few degrees off the plan's end on an as-built unit (the servo's own droop and dead band at the
// wrist), so the start check allows 10° as the calibration study's does.
constexpr double kBackToBackStartRad = 10.0 * kRad;

// The shoulder angle that puts the upper arm (shoulder → elbow) horizontal, others at zero.
double upper_arm_horizontal(const Mega6Rig& rig) {
  TreeWorkspace ws(*rig.model);
  const int j1 = rig.chain->variable_joints()[1], j2 = rig.chain->variable_joints()[2];
  auto dz = [&](double a) {
    VecX q = rig.model->neutral_configuration();
    q[rig.chain->model_positions()[1]] = a;
    forward_kinematics(*rig.model, ws, q);
    return ws.X_RL[static_cast<size_t>(rig.model->joint(j2).child_link)].translation().z() -
           ws.X_RL[static_cast<size_t>(rig.model->joint(j1).child_link)].translation().z();
  };
  const auto& lim = rig.model->joint(j1).limits;
  double lo = lim.lower, hi = lim.upper;
  double best = 0.0, best_abs = 1e9;
  for (int k = 0; k <= 180; ++k) {
    const double a = lo + (hi - lo) * k / 180.0;
    if (std::abs(dz(a)) < best_abs) best_abs = std::abs(dz(a)), best = a;
  }
  lo = best - (hi - lo) / 180.0;
  hi = best + (hi - lo) / 180.0;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    if ((dz(lo) > 0) == (dz(mid) > 0))
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

// Full extension, off the end stops: the shoulder `kStopMarginDeg` inside its limits from the
// upper arm horizontal (`q_h`), the elbow `kStopMarginDeg` short of the angle that puts the tool
// farthest from the shoulder, the other joints at zero. On mega6 the upper arm points 5° above
// horizontal and the forearm is horizontal.
VecX extended_pose(const Mega6Rig& rig, double q_h) {
  constexpr double kStopMarginDeg = 5.0;
  const double margin = kStopMarginDeg * kRad;
  const KinematicChain& c = *rig.chain;
  VecX q = VecX::Zero(c.dof());
  q[1] = std::clamp(q_h, c.lower()[1] + margin, c.upper()[1] - margin);
  TreeWorkspace ws(*rig.model);
  const auto shoulder =
      static_cast<std::size_t>(rig.model->joint(c.variable_joints()[1]).child_link);
  const auto tool = static_cast<std::size_t>(rig.model->link_index(rig.tip));
  double best = 0.0, reach = -1.0;
  for (int k = 0; k <= 360; ++k) {
    q[2] = c.lower()[2] + (c.upper()[2] - c.lower()[2]) * k / 360.0;
    forward_kinematics(*rig.model, ws, c.to_model(q, rig.model->neutral_configuration()));
    const double d = (ws.X_RL[tool].translation() - ws.X_RL[shoulder].translation()).norm();
    if (d > reach + 1e-12) reach = d, best = q[2];
  }
  q[2] = std::clamp(best, c.lower()[2] + margin, c.upper()[2] - margin);
  return q;
}

// The controller's chain of `unit` from `base` to `tip`: on its fitted model, or the nominal one.
std::shared_ptr<const KinematicChain> host_chain(const Mega6Rig& rig, const BenchUnit& unit,
                                                 const std::string& base, const std::string& tip,
                                                 const Pose& X_tip_tcp = Pose::Identity()) {
  return KinematicChain::extract(unit.host_model ? unit.host_model : rig.model, base, tip,
                                 X_tip_tcp);
}

ControllerSettings controller_settings(ControllerKind kind) {
  ControllerSettings cs;
  cs.kind = kind;
  return cs;
}

// A simulated arm at rest at `q0` holding `payload` (kg) at the tip, under a controller given a
// raw reference (no trajectory), stepped by `run`.
class HeldArm {
 public:
  HeldArm(const Mega6Rig& rig, const BenchUnit& unit, ControllerKind kind, double payload,
          const VecX& q0)
      : arm_(unit.make_arm(rig.joints, rig.tip, 1)),
        ctl_(unit.host_model ? host_chain(rig, unit, rig.chain->base_link(), rig.tip) : rig.chain,
             unit.controller_servos, controller_settings(kind)),
        ref_(q0),
        zero_(VecX::Zero(q0.size())) {
    arm_->set_positions(q0);
    arm_->configure();
    arm_->activate();
    arm_->set_gripper(true, payload, rig.p_tip_payload);
    ctl_.set_payload(payload, rig.p_tip_payload);
    dt_ = 1.0 / ctl_.settings().rate_hz;
    arm_->read(js_);
    ctl_.reset(js_.position);
  }
  // Runs `duration` (s); `each(t, truth)` after every period, t from the call's start.
  template <class F>
  void run(double duration, F&& each) {
    for (double t = 0; t < duration - 1e-9; t += dt_) {
      arm_->read(js_);
      cmd_.position = ctl_.update(ref_, zero_, zero_, js_.position);
      arm_->write(cmd_, dt_);
      arm_->truth(truth_);
      each(t + dt_, truth_.position);
    }
    sim_s_ += duration;
  }
  SimArm& arm() { return *arm_; }
  VecX& reference() { return ref_; }
  [[nodiscard]] double sim_s() const { return sim_s_; }

 private:
  std::unique_ptr<SimArm> arm_;
  JointController ctl_;
  VecX ref_, zero_;
  JointState js_;
  JointCommand cmd_;
  TruthState truth_;
  double dt_ = 0.001, sim_s_ = 0;
};

// The hold / step / push experiment on joint 2 of one unit.
ControlStepResult step_experiment(const Mega6Rig& rig, const BenchUnit& unit, ControllerKind kind,
                                  double payload, double q_h, ControlBenchResult& res) {
  const auto wall0 = std::chrono::steady_clock::now();
  const VecX q0 = extended_pose(rig, q_h);
  HeldArm h(rig, unit, kind, payload, q0);
  ControlStepResult r =
      step_and_push(h, q0, [&](const VecX& torque) { h.arm().set_external_torque(torque); });
  res.sim_s += h.sim_s();
  res.wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

// The payload limit's hold: at full extension with `kg`, the oscillation of joints 4 and 5.
ControlPayloadPoint hold_at_extension(const Mega6Rig& rig, const BenchUnit& unit,
                                      ControllerKind kind, double kg, double q_h,
                                      ControlBenchResult& res) {
  const auto wall0 = std::chrono::steady_clock::now();
  const auto n = static_cast<Eigen::Index>(rig.joints.size());
  const VecX q0 = extended_pose(rig, q_h);
  HeldArm h(rig, unit, kind, kg, q0);
  h.run(kHoldSettleS, [](double, const VecX&) {});
  std::vector<double> t;
  std::vector<std::vector<double>> q(static_cast<std::size_t>(n));
  h.run(kHoldRecordS, [&](double tt, const VecX& qq) {
    t.push_back(tt);
    for (Eigen::Index j = 0; j < n; ++j) q[static_cast<std::size_t>(j)].push_back(qq[j]);
  });
  ControlPayloadPoint p;
  p.payload_kg = kg;
  for (std::size_t j : {std::size_t{3}, std::size_t{4}})
    p.oscillation_deg.push_back(oscillation_peak_to_peak(t, q[j]) * kDeg);
  for (Eigen::Index j = 0; j < n; ++j) {
    double m = 0;
    for (double v : q[static_cast<std::size_t>(j)]) m += v / static_cast<double>(t.size());
    p.droop_deg = std::max(p.droop_deg, std::abs(m - q0[j]) * kDeg);
  }
  res.sim_s += h.sim_s();
  res.wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return p;
}

// The true and the planned TCP where each object is released, on the plant's geometry.
class PlantPlaces final : public ExecutionObserver {
 public:
  explicit PlantPlaces(std::shared_ptr<const KinematicChain> plant)
      : plant_(std::move(plant)), ws_(*plant_) {}
  void on_gripper(const PeriodSample& s, const GripperEvent& event) override {
    if (event.type != GripperEvent::Type::kOpen) return;
    actual.push_back(tcp_pose(*plant_, ws_, s.actual).translation());
    target.push_back(s.p_reference);
  }
  std::vector<Vec3> actual, target;

 private:
  std::shared_ptr<const KinematicChain> plant_;
  ChainWorkspace ws_;
};

// A simulated arm kept across executions (cycles on one arm), with its controller.
struct ArmSession {
  ArmSession(const Mega6Rig& rig, const BenchUnit& unit, const Plan& plan, ControllerKind kind,
             std::uint64_t noise_seed)
      : chain(host_chain(rig, unit, plan.base_link, plan.tip_link, plan.X_tip_tcp)),
        plant(KinematicChain::extract(unit.plant_model, plan.base_link, plan.tip_link,
                                      plan.X_tip_tcp)),
        arm(unit.make_arm(plan.joint_names, plan.tip_link, noise_seed)),
        ctl(chain, unit.controller_servos, controller_settings(kind)) {
    arm->set_positions(plan.segments.front().trajectory.knot_position(0));
  }
  std::shared_ptr<const KinematicChain> chain, plant;
  std::unique_ptr<SimArm> arm;
  JointController ctl;
};

void account(ControlBenchResult& res, const ExecutionReport& r) {
  res.sim_s += r.duration_s;
  res.wall_s += r.wall_s;
}

// `runs` runs of the pick-and-place back to back on one arm of `unit`, each followed (but the
// last) by the plan's path played back to its start.
PickPlaceRuns pick_place_runs(const Mega6Rig& rig, const BenchUnit& unit, const Plan& pp,
                              const Plan& back, ControllerKind kind, double payload, int runs,
                              std::uint64_t noise_seed, ControlBenchResult& res) {
  ArmSession s(rig, unit, pp, kind, noise_seed);
  PickPlaceRuns out;
  for (int r = 0; r < runs; ++r) {
    PlantPlaces places(s.plant);
    ExecutorSettings es;
    es.payload_kg = payload;
    es.start_tolerance_rad = kBackToBackStartRad;
    es.observers.push_back(&places);
    const auto rep = execute_plan(pp, *s.chain, *s.arm, s.ctl, nullptr, es);
    account(res, rep);
    if (!rep.completed)
      throw Error("control-bench: pick-and-place run " + std::to_string(r + 1) + " on " +
                  unit.label + " stopped: " + rep.fault);
    for (std::size_t i = 0; i < places.actual.size(); ++i)
      out.error_mm.push_back(1e3 * (places.actual[i] - places.target[i]).norm());
    out.actual.push_back(places.actual);
    out.target.push_back(places.target);
    if (r + 1 == runs) break;
    ExecutorSettings bs;
    bs.preroll_s = 0.0;
    bs.start_tolerance_rad = kBackToBackStartRad;
    const auto ret = execute_plan(back, *s.chain, *s.arm, s.ctl, nullptr, bs);
    account(res, ret);
    if (!ret.completed)
      throw Error("control-bench: the return after run " + std::to_string(r + 1) + " on " +
                  unit.label + " stopped: " + ret.fault);
  }
  return out;
}

// Executes `path` on a fresh arm of `unit` that holds `payload` (kg) at the tool from the start.
ExecutionReport execute_holding(const Mega6Rig& rig, const BenchUnit& unit, const Plan& path,
                                ControllerKind kind, double payload, const ExecutorSettings& es) {
  const auto chain = host_chain(rig, unit, path.base_link, path.tip_link);
  auto arm = unit.make_arm(path.joint_names, path.tip_link, 1);
  arm->set_positions(path.segments.front().trajectory.knot_position(0));
  arm->configure();
  arm->activate();
  arm->set_gripper(true, payload, rig.p_tip_payload);
  JointController ctl(chain, unit.controller_servos, controller_settings(kind));
  ctl.set_payload(payload, rig.p_tip_payload);
  return execute_plan(path, *chain, *arm, ctl, nullptr, es);
}

// Figure 4 on unit 1: every controller's worst error; PID's and hybrid's angles.
void run_tracking(const Mega6Rig& rig, const BenchUnit& unit, const Plan& path, double payload,
                  ControlBenchResult& res) {
  res.tracking_duration_s = path.segments[0].trajectory.duration();
  const std::size_t n = rig.joints.size();
  for (auto k : kKinds) {
    TrackingRun& tr = res.tracking[k];
    tr.desired_deg.assign(n, {});
    tr.actual_deg.assign(n, {});
    ExecutorSettings es;
    es.preroll_s = 1.0;
    if (k != ControllerKind::kOpenLoop)
      es.on_period = [&tr, n](double t, const VecX& ref, const VecX&, const VecX& act) {
        tr.t.push_back(t);
        for (std::size_t i = 0; i < n; ++i) {
          tr.desired_deg[i].push_back(ref[static_cast<Eigen::Index>(i)] * kDeg);
          tr.actual_deg[i].push_back(act[static_cast<Eigen::Index>(i)] * kDeg);
        }
      };
    const auto r = execute_holding(rig, unit, path, k, payload, es);
    account(res, r);
    tr.max_error_rad = r.max_error_rad;
  }
}

// The payloads of the sweep (kg): every 0.1 kg to 1.2 kg around the paper's 0.85 kg, then every
// 0.2 kg to 3 kg (the wrist servo's stall torque at the tool); quick: 0, 0.5, 1.
std::vector<double> payload_steps(bool quick) {
  std::vector<double> kg;
  if (quick) return {0.0, 0.5, 1.0};
  for (int i = 0; i <= 12; ++i) kg.push_back(0.1 * i);
  for (int i = 1; i <= 9; ++i) kg.push_back(1.2 + 0.2 * i);
  return kg;
}

// The payload sweep at full extension (PID and hybrid) and each one's limit: the last payload
// before the first at which joint 4 or 5 oscillates beyond the threshold or a joint droops beyond
// the servo's proportional band.
void run_payload_sweep(const Mega6Rig& rig, const BenchUnit& unit, bool quick,
                       ControlBenchResult& res) {
  for (auto k : {ControllerKind::kPid, ControllerKind::kHybrid}) {
    double limit = kNaN;
    double prev = 0.0;
    auto& sweep = res.payload_sweep[k];
    for (double kg : payload_steps(quick)) {
      sweep.push_back(hold_at_extension(rig, unit, k, kg, res.shoulder_horizontal_rad, res));
      const auto& osc = sweep.back().oscillation_deg;
      const bool jitter = osc[0] > kOscillationThresholdDeg || osc[1] > kOscillationThresholdDeg;
      const bool sag = sweep.back().droop_deg > kDroopLimitDeg;
      if ((jitter || sag) && std::isnan(limit)) {
        limit = sweep.size() == 1 ? 0.0 : prev;
        res.payload_limit_reason[k] = jitter && sag ? "oscillation and droop"
                                      : jitter      ? "oscillation"
                                                    : "droop";
      }
      prev = kg;
    }
    // Within the criterion at every payload tried: the limit is beyond the sweep (NaN).
    res.payload_limit_kg[k] = limit;
  }
}

// Uptime over the first 10 cycles and the thermal soak: the pick-and-place and its return
// cycle after cycle on one arm (PID), one safety monitor with the thermal model across them.
void run_soak(const Mega6Rig& rig, const BenchUnit& unit, const Plan& pp, const Plan& back,
              const ControlBenchSettings& o, ControlBenchResult& res) {
  SafetyConfig sc = safety_config_for(*rig.model, rig.servos, rig.joints);
  for (auto& j : sc.joints) j.velocity_max *= 1.25;
  SafetyMonitor monitor(sc);
  ArmSession s(rig, unit, pp, ControllerKind::kPid, 100);
  res.soak_end = "cycle limit";
  double prev = 0, nominal = 0;
  const int max_cycles = o.quick ? 3 : 200;
  int derated = 0;  // the first cycle slowed by derating
  for (int c = 0; c < max_cycles; ++c) {
    ExecutorSettings es;
    es.preroll_s = 0.0;
    es.payload_kg = o.payload;
    auto r = execute_plan(pp, *s.chain, *s.arm, s.ctl, &monitor, es);
    account(res, r);
    double cycle_s = r.duration_s, scale = r.min_speed_scale;
    if (r.completed) {
      const auto ret = execute_plan(back, *s.chain, *s.arm, s.ctl, &monitor, es);
      account(res, ret);
      cycle_s += ret.duration_s;
      scale = std::min(scale, ret.min_speed_scale);
      if (!ret.completed) r.completed = false, r.fault = ret.fault;
    }
    if (c == 0) nominal = cycle_s;
    if (c < kUptimeCycles) {
      ++res.uptime_cycles;
      // A stopped cycle is lost and the arm stays down for the rest of the count; a derated one
      // loses the time it ran longer than the first (cold) cycle.
      if (!r.completed) {
        res.uptime_down_s += nominal * (kUptimeCycles - c);
        res.uptime_cycles = kUptimeCycles;
      } else {
        res.uptime_operating_s += nominal;
        res.uptime_down_s += std::max(0.0, cycle_s - nominal);
      }
    }
    double hot = 0;
    for (double v : monitor.temperatures_c()) hot = std::max(hot, v);
    res.soak_cycles.push_back(c + 1);
    res.soak_hottest_c.push_back(hot);
    if (scale < 1.0 && derated == 0) derated = c + 1;
    if (!r.completed) {  // the arm is not back at the start: the run ends
      res.soak_end = "stopped in cycle " + std::to_string(c + 1) + ": " + r.fault;
      break;
    }
    if (c + 1 >= std::min(kUptimeCycles, max_cycles)) {  // past the uptime count
      if (derated > 0) {
        res.soak_end = "derating from cycle " + std::to_string(derated);
        break;
      }
      if (hot - prev < 0.05) {
        res.soak_end = "steady";
        break;
      }
    }
    prev = hot;
  }
  for (std::size_t i = 0; i < rig.joints.size(); ++i)
    res.soak_temperatures_c.push_back(monitor.temperatures_c()[i]);
}

// The pick-and-place and its return as `unit`'s host runs them: the nominal plan, or on a fitted
// model its compensation (the configurations with the nominal plan's TCP poses).
struct UnitPlans {
  Plan pick_place, back;
};
UnitPlans unit_plans(const Mega6Rig& rig, const BenchUnit& unit, const Plan& pp, const Plan& back) {
  if (!unit.host_model) return {pp, back};
  const auto nominal = KinematicChain::extract(rig.model, pp.base_link, pp.tip_link, pp.X_tip_tcp);
  const auto host = host_chain(rig, unit, pp.base_link, pp.tip_link, pp.X_tip_tcp);
  UnitPlans u{compensate_plan(pp, *nominal, *host), {}};
  u.back = reversed_plan(u.pick_place);
  return u;
}

CalibrationLevel calibration_level(const std::string& name) {
  try {
    return calibration_level_from_string(name);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(std::string("control-bench: --") + e.what());
  }
}

}  // namespace

// Figure 4's path: six joint-space waypoints across the workspace, timed at half the limits.
Plan control_detail::tracking_plan(const Mega6Rig& rig) {
  const int n = static_cast<int>(rig.joints.size());
  MatX w(n, 6);
  w.col(0) << 0.0, 0.3, 0.6, 0.0, 0.5, 0.0;
  w.col(1) << 0.6, 0.7, 0.3, 0.4, 0.2, 0.5;
  w.col(2) << 0.9, 0.2, 0.9, -0.3, 0.6, -0.4;
  w.col(3) << 0.2, -0.1, 1.1, 0.2, -0.3, 0.3;
  w.col(4) << -0.6, 0.5, 0.5, -0.5, 0.4, -0.2;
  w.col(5) << 0.0, 0.3, 0.6, 0.0, 0.5, 0.0;
  const SplineTimeParameterizer timing;
  TimingSettings ts;
  ts.velocity_scaling = 0.5;
  ts.acceleration_scaling = 0.5;
  TrajectoryLimits lim = limits_from_chain(*rig.chain);
  const TimingResult tr = timing.compute(w, lim, ts);
  if (!tr.ok()) throw Error("control-bench: the tracking path could not be timed");
  return path_plan("control-bench tracking path", "base_link", rig.tip, rig.joints, tr.trajectory);
}

void check_control_bench_settings(const ControlBenchSettings& o) {
  if (!(o.payload >= 0 && o.payload <= 5))
    throw InvalidArgument("control-bench: --payload in 0..5 kg");
  if (o.trials < 1 || o.trials > 1000) throw InvalidArgument("control-bench: --trials in 1..1000");
  if (o.units < 1 || o.units > 100) throw InvalidArgument("control-bench: --units in 1..100");
  calibration_level(o.calibration);
  if (o.driver != "sim" && o.driver != "hil")
    throw InvalidArgument("control-bench: --driver: expected sim or hil, got '" + o.driver + "'");
  if (o.driver == "hil" && o.arm != "nominal")
    throw InvalidArgument(
        "control-bench: --driver hil runs on the nominal arm only (the emulator's simulated arm "
        "has no as-built unit); use --arm nominal");
  if (o.arm != "nominal" && o.arm != "as-built")
    throw InvalidArgument("control-bench: --arm: expected nominal or as-built, got '" + o.arm +
                          "'");
}

ControlBenchResult run_control_bench(const ControlBenchSettings& o) {
  check_control_bench_settings(o);
  const Mega6Rig rig = load_mega6_rig();
  if (o.arm == "nominal") {
    if (o.driver == "hil") {  // before the long simulated run: what the emulator needs
      RigSettings rs;
      rs.driver = RigDriver::kEmulator;
      rs.firmware = o.firmware;
      check_execution_needs(data_dir() / "robots" / "mega6" / "mega6.urdf", rs);
    }
    ControlBenchResult res = run_control_bench(o, nominal_arm_factory(rig));
    if (o.driver == "hil") run_hil_experiments(o, rig, res);
    return res;
  }
  const AsBuiltSpec spec =
      load_as_built_spec(data_dir() / "robots" / "mega6" / "as_built.yaml", rig.servos);
  return run_control_bench(
      o, as_built_arm_factory(rig, spec, o.seed, calibration_level(o.calibration)));
}

ControlBenchResult run_control_bench(const ControlBenchSettings& o,
                                     const BenchArmFactory& factory) {
  const Mega6Rig rig = load_mega6_rig();
  ControlBenchResult res;
  res.joints = rig.joints;
  res.shoulder_horizontal_rad = upper_arm_horizontal(rig);
  const VecX ext = extended_pose(rig, res.shoulder_horizontal_rad);
  for (Eigen::Index i = 0; i < ext.size(); ++i) res.extended_deg.push_back(ext[i] * kDeg);
  const Plan pp = shipped_pick_place_plan();
  const Plan back = reversed_plan(pp);
  res.pick_place_source = pp.source;
  std::vector<BenchUnit> units;
  for (int u = 0; u < o.units; ++u) units.push_back(factory(u));
  for (const auto& u : units) res.unit_labels.push_back(u.label);
  res.calibration = units.front().calibration;
  // Table 1 and Figures 2 and 3: every unit, every controller; unit 1's PID and hybrid runs are
  // Figure 2's.
  for (int u = 0; u < o.units; ++u) {
    const BenchUnit& unit = units[static_cast<std::size_t>(u)];
    const UnitPlans plans = unit_plans(rig, unit, pp, back);
    for (auto k : kKinds) {
      res.steps[k].push_back(
          step_experiment(rig, unit, k, o.payload, res.shoulder_horizontal_rad, res));
      const int runs =
          u == 0 && k != ControllerKind::kOpenLoop ? o.trials : std::min(o.trials, kTable1Runs);
      res.runs[k].push_back(pick_place_runs(rig, unit, plans.pick_place, plans.back, k, o.payload,
                                            runs, static_cast<std::uint64_t>(1 + 1000 * u), res));
    }
  }
  const Plan path = tracking_plan(rig);
  run_tracking(rig, units.front(), path, o.payload, res);
  run_payload_sweep(rig, units.front(), o.quick, res);
  const UnitPlans first = unit_plans(rig, units.front(), pp, back);
  run_soak(rig, units.front(), first.pick_place, first.back, o, res);
  return res;
}

}  // namespace armkit::bench
