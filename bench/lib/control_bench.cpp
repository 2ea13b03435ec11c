// The experiments, all on the simulated mega6 (MuJoCo + the servo model), payload 0.85 kg at the
// tool unless the experiment varies it:
//  - step: joint 2 (shoulder) steps 30° up from the upper arm horizontal, elbow straight (full
//    extension, the largest gravity load), every controller; overshoot and 2 % settling;
//  - recovery: holding the stepped pose, a push of half the servo's stall torque on joint 2 for
//    0.3 s; time from the start of the push until the joint is back for good within 0.5° of where
//    it held before (during the push counts: a controller that rejects the push recovers early);
//  - tracking: a multi-point joint-space path through 6 waypoints timed by armkit's spline at half
//    the joint limits (the shipped scenarios' scaling); worst tracking error per joint;
//  - repeatability: the shipped pick-and-place scenario executed 20 times (sensor noise differs),
//    end-effector error at every place, mean per axis;
//  - Table 1: average end-effector error at the places (5 trials), step overshoot and recovery
//    time for open loop, PID and hybrid;
//  - payload sweep 0–1.2 kg on the tracking path; thermal soak: the pick-and-place repeated with
//    the thermal model running until the servo temperatures are steady or derating starts.

#include "armkit/bench/control_bench.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include "json.hpp"

#include "armkit/control/executor.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/paths.hpp"
#include "armkit/model/load.hpp"
#include "armkit/sim/sim_arm.hpp"
#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"
#include "armkit/trajectory/spline_timing.hpp"

namespace armkit::bench {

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

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
constexpr double kDeg = 57.29577951308232;
constexpr double kRad = 1.0 / kDeg;

const std::vector<ControllerKind> kKinds = {ControllerKind::kOpenLoop, ControllerKind::kPid,
                                            ControllerKind::kHybrid};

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
  // Bisection on the height difference over the joint's range.
  const auto& lim = rig.model->joint(j1).limits;
  double lo = lim.lower, hi = lim.upper;
  // Pick the bracket half where the sign changes, preferring the arm pointing forward (x > 0).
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

ControllerSettings controller_settings(ControllerKind kind) {
  ControllerSettings cs;
  cs.kind = kind;
  return cs;
}

// A hold / step / push experiment on joint 2 driven by a raw reference (no trajectory).
ControlStepResult step_experiment(const Mega6Rig& rig, ControllerKind kind, double payload,
                                  double q_h, double& sim_s, double& wall_s) {
  const int n = static_cast<int>(rig.joints.size());
  SimArm arm(rig.model, rig.servos, rig.joints, rig.tip, {});
  TruthState truth;
  auto shoulder = [&] {  // the true angle of joint 1 (rad)
    arm.truth(truth);
    return truth.position[1];
  };
  JointController ctl(rig.chain, rig.servos, controller_settings(kind));
  VecX q0 = VecX::Zero(n);
  q0[1] = q_h;
  arm.set_positions(q0);
  arm.configure();
  arm.activate();
  arm.set_gripper(true, payload, rig.p_tip_payload);
  ctl.set_payload(payload, rig.p_tip_payload);
  const double dt = 1.0 / ctl.settings().rate_hz;
  JointState js;
  JointCommand cmd;
  const VecX zero = VecX::Zero(n);
  VecX ref = q0;
  ControlStepResult r;
  auto wall0 = std::chrono::steady_clock::now();
  arm.read(js);
  ctl.reset(js.position);
  auto run = [&](double duration, auto&& each) {
    for (double t = 0; t < duration - 1e-9; t += dt) {
      arm.read(js);
      cmd.position = ctl.update(ref, zero, zero, js.position);
      arm.write(cmd, dt);
      each(t + dt, shoulder());
    }
  };
  run(1.0, [](double, double) {});  // settle under load
  const double start = shoulder();
  const double step = 30.0 * kRad;
  ref[1] = q0[1] + step;
  const double target = ref[1];
  double peak = -1e9, last_out = 0.0;
  const double band = 0.02 * step;
  run(2.5, [&](double t, double q) {
    r.t.push_back(t);
    r.q.push_back((q - q0[1]) * kDeg);
    peak = std::max(peak, q);
    if (std::abs(q - target) > band) last_out = t;
  });
  r.overshoot_pct = 100.0 * std::max(0.0, peak - target) / (target - start);
  r.settling_s = last_out;
  r.final_error_deg = (shoulder() - target) * kDeg;
  // Recovery from a push.
  const double held = shoulder();
  VecX push = VecX::Zero(n);
  push[1] = -0.5 * arm.units()[1].stall_torque;  // a push of half the servo's stall torque
  arm.set_external_torque(push);
  double pushed = 0.0, back = -1.0;
  run(0.3, [&](double t, double q) {
    pushed = std::max(pushed, std::abs(q - held));
    if (std::abs(q - held) > 0.5 * kRad) back = t;
  });
  r.push_deflection_deg = pushed * kDeg;
  arm.set_external_torque(zero);
  run(3.0, [&](double t, double q) {
    if (std::abs(q - held) > 0.5 * kRad) back = 0.3 + t;
  });
  r.recovery_s = std::max(0.0, back);
  sim_s += 6.8;
  wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

// Executes a plan on a fresh simulated arm.
ExecutionReport execute_on_sim(const Mega6Rig& rig, const Plan& plan, ControllerKind kind,
                               std::optional<double> payload, std::uint64_t seed,
                               SafetyMonitor* monitor, const ExecutorSettings& base = {}) {
  const auto chain =
      KinematicChain::extract(rig.model, plan.base_link, plan.tip_link, plan.X_tip_tcp);
  SimSettings ss;
  ss.noise_seed = seed;
  SimArm arm(rig.model, rig.servos, plan.joint_names, plan.tip_link, ss);
  arm.set_positions(plan.segments.front().trajectory.knot_position(0));
  JointController ctl(chain, rig.servos, controller_settings(kind));
  ExecutorSettings es = base;
  es.payload_kg = payload;
  return execute_plan(plan, *chain, arm, ctl, monitor, es);
}

// Executes `path` on a fresh simulated arm that holds `payload` (kg) at the tool from the start.
ExecutionReport execute_holding(const Mega6Rig& rig, const Plan& path, ControllerKind kind,
                                double payload, const ExecutorSettings& es) {
  const auto chain = KinematicChain::extract(rig.model, path.base_link, path.tip_link);
  SimArm arm(rig.model, rig.servos, path.joint_names, path.tip_link, {});
  arm.set_positions(path.segments.front().trajectory.knot_position(0));
  arm.configure();
  arm.activate();
  arm.set_gripper(true, payload, rig.p_tip_payload);
  JointController ctl(chain, rig.servos, controller_settings(kind));
  ctl.set_payload(payload, rig.p_tip_payload);
  return execute_plan(path, *chain, arm, ctl, nullptr, es);
}

// Figure 4's path: six joint-space waypoints across the workspace, timed at half the limits.
Plan tracking_plan(const Mega6Rig& rig) {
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
  Plan p;
  p.source = "control-bench tracking path";
  p.base_link = "base_link";
  p.tip_link = rig.tip;
  p.joint_names = rig.joints;
  p.success = true;
  PlanSegment s;
  s.kind = SegmentKind::kPath;
  s.trajectory =
      CubicTrajectory(rig.joints, tr.trajectory.knot_times(), tr.trajectory.coefficients());
  p.segments.push_back(std::move(s));
  return p;
}

// `v` with `digits` decimals, for the figures' tables.
std::string fixed(double v, int digits) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double mean_abs(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += std::abs(x);
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

/// Accumulates the arm time and wall time of the runs.
void account(ControlBenchResult& res, const ExecutionReport& r) {
  res.sim_s += r.duration_s;
  res.wall_s += r.wall_s;
}

// Figure 4: tracking on the multi-point path, every controller; hybrid's error series.
void run_tracking(const Mega6Rig& rig, const Plan& path, double payload, ControlBenchResult& res) {
  res.tracking_duration_s = path.segments[0].trajectory.duration();
  res.track_err_deg.assign(rig.joints.size(), {});
  res.track_ref_deg.assign(rig.joints.size(), {});
  res.track_act_deg.assign(rig.joints.size(), {});
  for (auto k : kKinds) {
    ExecutorSettings es;
    es.preroll_s = 1.0;
    if (k == ControllerKind::kHybrid)
      es.on_period = [&](double t, const VecX& ref, const VecX&, const VecX& act) {
        res.track_t.push_back(t);
        for (std::size_t i = 0; i < res.track_err_deg.size(); ++i) {
          const auto n = static_cast<Eigen::Index>(i);
          res.track_err_deg[i].push_back((act[n] - ref[n]) * kDeg);
          res.track_ref_deg[i].push_back(ref[n] * kDeg);
          res.track_act_deg[i].push_back(act[n] * kDeg);
        }
      };
    const auto r = execute_holding(rig, path, k, payload, es);
    account(res, r);
    res.tracking_max_rad[k] = r.max_error_rad;
  }
}

// Figure 2: repeatability over pick-and-place trials; Table 1's error column.
void run_repeatability(const Mega6Rig& rig, const Plan& pp, const ControlBenchSettings& o,
                       ControlBenchResult& res) {
  res.pick_place_source = pp.source;
  for (auto k : kKinds) {
    const int trials = k == ControllerKind::kHybrid ? o.trials : std::min(o.trials, 5);
    for (int trial = 0; trial < trials; ++trial) {
      const auto r =
          execute_on_sim(rig, pp, k, o.payload, static_cast<std::uint64_t>(trial + 1), nullptr);
      account(res, r);
      if (!r.completed) throw Error("control-bench: pick-and-place trial stopped: " + r.fault);
      for (const auto& p : r.places) {
        res.place_err_mm[k].push_back(1e3 * p.error_m.norm());
        if (k == ControllerKind::kHybrid) {
          res.ex.push_back(1e3 * p.error_m.x());
          res.ey.push_back(1e3 * p.error_m.y());
          res.ez.push_back(1e3 * p.error_m.z());
        }
      }
    }
  }
}

// Payload sweep on the tracking path.
void run_payload_sweep(const Mega6Rig& rig, const Plan& path, bool quick, ControlBenchResult& res) {
  res.payload_breakdown_kg = std::nan("");
  for (int i = 0; i <= (quick ? 3 : 12); ++i) {
    const double kg = quick ? 0.4 * i : 0.1 * i;
    ExecutorSettings es;
    es.preroll_s = 1.0;
    const auto r = execute_holding(rig, path, ControllerKind::kHybrid, kg, es);
    account(res, r);
    const double worst = r.max_error_rad.maxCoeff() * kDeg;
    if (std::isnan(res.payload_breakdown_kg) && worst > 1.0) res.payload_breakdown_kg = kg;
    res.payload_sweep.push_back({kg, worst, r.ee_max_mm});
  }
}

// Thermal soak: pick-and-place cycles, one monitor carried across them.
void run_thermal_soak(const Mega6Rig& rig, const Plan& pp, const ControlBenchSettings& o,
                      ControlBenchResult& res) {
  SafetyConfig sc = safety_config_for(*rig.model, rig.servos, rig.joints);
  for (auto& j : sc.joints) j.velocity_max *= 1.25;
  SafetyMonitor monitor(sc);
  res.soak_end = "cycle limit";
  double prev = 0;
  const int max_cycles = o.quick ? 3 : 200;
  for (int c = 0; c < max_cycles; ++c) {
    ExecutorSettings es;
    es.preroll_s = 0.0;
    const auto r = execute_on_sim(rig, pp, ControllerKind::kHybrid, o.payload,
                                  static_cast<std::uint64_t>(100 + c), &monitor, es);
    account(res, r);
    double hot = 0;
    for (double v : monitor.temperatures_c()) hot = std::max(hot, v);
    res.soak_cycles.push_back(c + 1);
    res.soak_hottest_c.push_back(hot);
    if (!r.completed) {
      res.soak_end = "stopped: " + r.fault;
      break;
    }
    if (r.min_speed_scale < 1.0) {
      res.soak_end = "derating";
      break;
    }
    if (c > 5 && hot - prev < 0.05) {
      res.soak_end = "steady";
      break;
    }
    prev = hot;
  }
  for (std::size_t i = 0; i < rig.joints.size(); ++i)
    res.soak_temperatures_c.push_back(monitor.temperatures_c()[i]);
}

/// Table 1's figures from the paper: average error (cm), overshoot (%), recovery (s).
const std::map<ControllerKind, std::array<double, 3>> kPaperTable1 = {
    {ControllerKind::kOpenLoop, {3.4, 12.6, 3.2}},
    {ControllerKind::kPid, {1.1, 4.8, 1.6}},
    {ControllerKind::kHybrid, {0.9, 3.3, 1.4}}};

double place_mean_mm(const ControlBenchResult& res, ControllerKind k) {
  const auto it = res.place_err_mm.find(k);
  return it == res.place_err_mm.end() ? 0.0 : mean(it->second);
}

void print_steps_and_tracking(const ControlBenchSettings& o, const ControlBenchResult& res) {
  std::printf(
      "Figure 3 — joint-2 step, 30° up from the upper arm horizontal (shoulder %.1f°), "
      "elbow straight, %.2f kg at the tool:\n",
      res.shoulder_horizontal_rad * kDeg, o.payload);
  std::printf("  %-10s %12s %12s %14s %12s %11s\n", "controller", "overshoot %", "settling s",
              "final err deg", "push defl°", "recovery s");
  for (auto k : kKinds) {
    const auto& s = res.steps.at(k);
    std::printf("  %-10s %12.2f %12.3f %14.3f %12.2f %11.3f\n", to_string(k), s.overshoot_pct,
                s.settling_s, s.final_error_deg, s.push_deflection_deg, s.recovery_s);
  }
  std::printf("  paper (PID): overshoot 4.8 %%, settling 1.6 s; target: ≤ 2 %%, ≤ 0.5 s\n");
  std::printf(
      "\nFigure 4 — multi-point path (6 waypoints, %.2f s, half the joint limits), "
      "worst tracking error per joint (deg):\n  %-10s",
      res.tracking_duration_s, "controller");
  for (const auto& j : res.joints) std::printf(" %11s", j.c_str());
  std::printf("\n");
  for (auto k : kKinds) {
    std::printf("  %-10s", to_string(k));
    const VecX& e = res.tracking_max_rad.at(k);
    for (Eigen::Index i = 0; i < e.size(); ++i) std::printf(" %11.3f", e[i] * kDeg);
    std::printf("\n");
  }
  std::printf("  paper: within 5° on all joints; target: ≤ 1°\n");
}

void print_places_and_table1(const ControlBenchSettings& o, const ControlBenchResult& res) {
  std::printf(
      "\nFigure 2 — %d pick-and-place trials (%s, %.2f kg), end-effector deviation at the "
      "%zu places: mean |x| %.2f mm, |y| %.2f mm, |z| %.2f mm, mean %.2f mm\n",
      o.trials, res.pick_place_source.c_str(), o.payload, res.ex.size(), mean_abs(res.ex),
      mean_abs(res.ey), mean_abs(res.ez), place_mean_mm(res, ControllerKind::kHybrid));
  std::printf("  paper: mean deviation < 12 mm; target: ≤ 3 mm\n");
  std::printf("\nTable 1 — %-10s %20s %16s %14s\n", "control", "avg error cm (paper)",
              "overshoot % (paper)", "recovery s (paper)");
  for (auto k : kKinds) {
    const auto& pa = kPaperTable1.at(k);
    std::printf("          %-10s %10.3f (%4.1f) %11.2f (%4.1f) %9.3f (%3.1f)\n", to_string(k),
                place_mean_mm(res, k) / 10.0, pa[0], res.steps.at(k).overshoot_pct, pa[1],
                res.steps.at(k).recovery_s, pa[2]);
  }
}

void print_sweep_and_soak(const ControlBenchSettings& o, const ControlBenchResult& res) {
  std::printf("\nPayload sweep (hybrid, tracking path):\n  %8s %14s %12s\n", "kg", "worst err deg",
              "ee max mm");
  for (const auto& p : res.payload_sweep)
    std::printf("  %8.2f %14.3f %12.2f\n", p.payload_kg, p.tracking_max_deg, p.ee_max_mm);
  if (std::isnan(res.payload_breakdown_kg))
    std::printf("  tracking stays within 1° at every payload tested");
  else
    std::printf("  tracking exceeds 1° from %.2f kg", res.payload_breakdown_kg);
  std::printf("; paper: vibration above 0.85–0.9 kg at full extension\n");
  std::printf("\nThermal soak (hybrid, %.2f kg): %zu cycles, hottest servo %.1f °C, ended: %s\n",
              o.payload, res.soak_cycles.size(), res.soak_hottest_c.back(), res.soak_end.c_str());
  const double rtf = res.wall_s > 0 ? res.sim_s / res.wall_s : 0;
  std::printf("\nSimulation: %.1f s of arm time in %.2f s wall, %.0f× real time (target ≥ 20×)\n",
              res.sim_s, res.wall_s, rtf);
}

}  // namespace

void check_control_bench_settings(const ControlBenchSettings& o) {
  if (!(o.payload >= 0 && o.payload <= 5))
    throw InvalidArgument("control-bench: --payload in 0..5 kg");
  if (o.trials < 1 || o.trials > 1000) throw InvalidArgument("control-bench: --trials in 1..1000");
}

ControlBenchResult run_control_bench(const ControlBenchSettings& o) {
  check_control_bench_settings(o);
  const Mega6Rig rig = load_mega6_rig();
  ControlBenchResult res;
  res.joints = rig.joints;
  // Figure 3 and the recovery column: joint-2 step.
  res.shoulder_horizontal_rad = upper_arm_horizontal(rig);
  for (auto k : kKinds)
    res.steps[k] =
        step_experiment(rig, k, o.payload, res.shoulder_horizontal_rad, res.sim_s, res.wall_s);
  const Plan path = tracking_plan(rig);
  run_tracking(rig, path, o.payload, res);
  const Plan pp = shipped_pick_place_plan();
  run_repeatability(rig, pp, o, res);
  run_payload_sweep(rig, path, o.quick, res);
  run_thermal_soak(rig, pp, o, res);
  return res;
}

void print_control_bench(const ControlBenchSettings& o, const ControlBenchResult& res) {
  print_steps_and_tracking(o, res);
  print_places_and_table1(o, res);
  print_sweep_and_soak(o, res);
}

std::string control_bench_json(const ControlBenchSettings& o, const ControlBenchResult& res) {
  json out;
  out["robot"] = "mega6";
  out["payload_kg"] = o.payload;
  const ControlStepResult& best = res.steps.at(ControllerKind::kHybrid);
  out["step"] = {{"joint", res.joints[1]},
                 {"step_deg", 30.0},
                 {"start_deg", res.shoulder_horizontal_rad * kDeg},
                 {"controller", "hybrid"},
                 {"overshoot_pct", best.overshoot_pct},
                 {"settling_s", best.settling_s},
                 {"paper", {{"overshoot_pct", 4.8}, {"settling_s", 1.6}}}};
  const VecX& th = res.tracking_max_rad.at(ControllerKind::kHybrid);
  out["tracking_max_deg"] = th.maxCoeff() * kDeg;
  json tj = json::object();
  for (std::size_t i = 0; i < res.joints.size(); ++i)
    tj[res.joints[i]] = th[static_cast<Eigen::Index>(i)] * kDeg;
  out["tracking_per_joint_deg"] = tj;
  out["repeatability_mean_mm"] = place_mean_mm(res, ControllerKind::kHybrid);
  out["repeatability_axis_mm"] = {
      {"x", mean_abs(res.ex)}, {"y", mean_abs(res.ey)}, {"z", mean_abs(res.ez)}};
  out["trials"] = o.trials;
  json t1 = json::array();
  for (auto k : kKinds) {
    const auto& pa = kPaperTable1.at(k);
    const auto& s = res.steps.at(k);
    t1.push_back(
        {{"controller", to_string(k)},
         {"avg_error_cm", place_mean_mm(res, k) / 10.0},
         {"overshoot_pct", s.overshoot_pct},
         {"recovery_s", s.recovery_s},
         {"paper", {{"avg_error_cm", pa[0]}, {"overshoot_pct", pa[1]}, {"recovery_s", pa[2]}}}});
  }
  out["table1"] = t1;
  json sweep = json::array();
  for (const auto& p : res.payload_sweep)
    sweep.push_back({{"payload_kg", p.payload_kg},
                     {"tracking_max_deg", p.tracking_max_deg},
                     {"ee_max_mm", p.ee_max_mm}});
  out["payload_sweep"] = sweep;
  out["payload_breakdown_kg"] =
      std::isnan(res.payload_breakdown_kg) ? json(nullptr) : json(res.payload_breakdown_kg);
  json temps = json::object();
  for (std::size_t i = 0; i < res.joints.size(); ++i)
    temps[res.joints[i]] = res.soak_temperatures_c[i];
  out["thermal"] = {{"cycles", res.soak_cycles.size()},
                    {"hottest_c", res.soak_hottest_c.back()},
                    {"end", res.soak_end},
                    {"temperatures_c", temps}};
  out["realtime_factor"] = res.wall_s > 0 ? res.sim_s / res.wall_s : 0;
  return out.dump(2) + "\n";
}

namespace {

// At most `n` samples of a series, evenly spaced (the figures' curves need no more).
std::vector<double> thin(const std::vector<double>& v, std::size_t n) {
  if (v.size() <= n) return v;
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(v[i * (v.size() - 1) / (n - 1)]);
  return out;
}

// A curve; curves of one `group` (a joint's desired and actual angles) share a colour.
json series(const std::string& label, const std::vector<double>& x, const std::vector<double>& y,
            bool dash = false, int group = -1) {
  json s{{"label", label}, {"x", thin(x, 1500)}, {"y", thin(y, 1500)}, {"dash", dash}};
  if (group >= 0) s["group"] = group;
  return s;
}

json points(const std::string& label, const std::vector<double>& y) {
  std::vector<double> x(y.size());
  for (std::size_t i = 0; i < y.size(); ++i) x[i] = static_cast<double>(i + 1);
  return {{"label", label}, {"x", x}, {"y", y}, {"points", true}};
}

json plot(const std::string& title, const std::string& x_label, const std::string& y_label,
          json series_list, json hlines = json::array(), json marks = json::array()) {
  return {{"title", title},        {"x_label", x_label}, {"y_label", y_label},
          {"series", series_list}, {"hlines", hlines},   {"marks", marks}};
}

json table1_section(const ControlBenchResult& res) {
  json rows = json::array();
  for (auto k : kKinds) {
    const auto& pa = kPaperTable1.at(k);
    const auto& st = res.steps.at(k);
    rows.push_back({to_string(k), fixed(place_mean_mm(res, k) / 10.0, 3), fixed(pa[0], 1),
                    fixed(st.overshoot_pct, 2), fixed(pa[1], 1), fixed(st.recovery_s, 3),
                    fixed(pa[2], 1)});
  }
  return {
      {"title", "Table 1 — controllers compared"},
      {"text",
       "Average end-effector error at the places, joint-2 step overshoot and recovery "
       "after a push; armkit's simulated mega6 beside the paper's arm."},
      {"tables",
       {{{"columns",
          {"controller", "avg error cm", "paper", "overshoot %", "paper", "recovery s", "paper"}},
         {"rows", rows}}}}};
}

json fig2_section(const ControlBenchSettings& o, const ControlBenchResult& res) {
  const json bound = {{{"y", 12.0}}, {{"y", -12.0}}};
  return {
      {"title", "Figure 2 — repeatability, per axis"},
      {"text", std::to_string(o.trials) + " pick-and-place trials (hybrid, " + fixed(o.payload, 2) +
                   " kg): end-effector error at every place. Paper: "
                   "mean deviation below 12 mm (dashed); target ≤ 3 mm."},
      {"tables",
       {{{"columns", {"axis", "mean |error| mm (armkit)", "paper"}},
         {"rows",
          {{"x", fixed(mean_abs(res.ex), 2), "< 12"},
           {"y", fixed(mean_abs(res.ey), 2), "< 12"},
           {"z", fixed(mean_abs(res.ez), 2), "< 12"},
           {"norm", fixed(place_mean_mm(res, ControllerKind::kHybrid), 2), "< 12"}}}}}},
      {"plots",
       {plot("Place error per axis (hybrid)", "place", "error (mm)",
             {points("x", res.ex), points("y", res.ey), points("z", res.ez)}, bound)}}};
}

json fig3_section(const ControlBenchResult& res) {
  json s = json::array();
  for (auto k : kKinds) s.push_back(series(to_string(k), res.steps.at(k).t, res.steps.at(k).q));
  json rows = json::array();
  for (auto k : kKinds)
    rows.push_back({to_string(k), fixed(res.steps.at(k).overshoot_pct, 2),
                    fixed(res.steps.at(k).settling_s, 3)});
  rows.push_back({"paper (PID)", "4.8", "1.6"});
  return {{"title", "Figure 3 — joint 2 step response"},
          {"text",
           "Joint 2 steps 30° up from the upper arm horizontal, elbow straight, 0.85 kg at "
           "the tool. Dashed: the target, the ±2 % band and the paper's 4.8 % overshoot."},
          {"tables", {{{"columns", {"controller", "overshoot %", "settling s"}}, {"rows", rows}}}},
          {"plots",
           {plot("Joint 2 from its start (deg)", "time (s)", "deg", s,
                 {{{"y", 30.0}},
                  {{"y", 30.0 * 0.98}},
                  {{"y", 30.0 * 1.02}},
                  {{"y", 30.0 * 1.048}, {"color", "#d62728"}}})}}};
}

json fig4_section(const ControlBenchResult& res) {
  json angles = json::array(), errors = json::array();
  for (std::size_t i = 0; i < res.joints.size(); ++i) {
    const int g = static_cast<int>(i);
    angles.push_back(
        series(res.joints[i] + " desired", res.track_t, res.track_ref_deg[i], true, g));
    angles.push_back(
        series(res.joints[i] + " actual", res.track_t, res.track_act_deg[i], false, g));
    errors.push_back(series(res.joints[i], res.track_t, res.track_err_deg[i]));
  }
  json columns = {"controller"};
  for (const auto& j : res.joints) columns.push_back(j + " °");
  json rows = json::array();
  for (auto k : kKinds) {
    json r = {to_string(k)};
    const VecX& e = res.tracking_max_rad.at(k);
    for (Eigen::Index i = 0; i < e.size(); ++i) r.push_back(fixed(e[i] * kDeg, 3));
    rows.push_back(r);
  }
  return {{"title", "Figure 4 — desired against actual joint angles"},
          {"text",
           "The multi-point path (hybrid). Worst error per joint for every controller; "
           "paper: within 5° on all joints, target ≤ 1°."},
          {"tables", {{{"columns", columns}, {"rows", rows}}}},
          {"plots",
           {plot("Desired (dashed) and actual angles, hybrid", "time (s)", "deg", angles),
            plot("Tracking error, actual − desired (hybrid)", "time (s)", "deg", errors,
                 {{{"y", 1.0}}, {{"y", -1.0}}})}}};
}

json sweep_and_thermal_sections(const ControlBenchSettings& o, const ControlBenchResult& res) {
  std::vector<double> kg, deg, mm;
  json rows = json::array();
  for (const auto& p : res.payload_sweep) {
    kg.push_back(p.payload_kg);
    deg.push_back(p.tracking_max_deg);
    mm.push_back(p.ee_max_mm);
    rows.push_back({fixed(p.payload_kg, 2), fixed(p.tracking_max_deg, 3), fixed(p.ee_max_mm, 2)});
  }
  json sweep = {
      {"title", "Payload sweep"},
      {"text",
       "The tracking path (hybrid) with payloads from 0 to 1.2 kg. Dashed: the 1° target; "
       "the mark: 0.85 kg, where the paper's arm starts to vibrate at full extension."},
      {"tables",
       {{{"columns", {"payload kg", "worst joint error °", "end effector max mm"}},
         {"rows", rows}}}},
      {"plots",
       {plot("Worst joint error against payload", "payload (kg)", "deg",
             {series("worst joint error", kg, deg)}, {{{"y", 1.0}}},
             {{{"x", 0.85}, {"label", "paper: vibration"}}})}}};
  json temps = json::array();
  for (std::size_t i = 0; i < res.joints.size(); ++i)
    temps.push_back({res.joints[i], fixed(res.soak_temperatures_c[i], 1)});
  json thermal = {
      {"title", "Thermal soak"},
      {"text", "The pick-and-place repeated (hybrid, " + fixed(o.payload, 2) +
                   " kg) with the servo thermal model; ended: " + res.soak_end + "."},
      {"tables", {{{"columns", {"servo", "temperature at the end °C"}}, {"rows", temps}}}},
      {"plots",
       {plot("Hottest servo per cycle", "cycle", "°C",
             {series("hottest servo", res.soak_cycles, res.soak_hottest_c)})}}};
  return {sweep, thermal};
}

}  // namespace

std::string control_bench_figures_json(const ControlBenchSettings& o,
                                       const ControlBenchResult& res) {
  json sections = {table1_section(res), fig2_section(o, res), fig3_section(res), fig4_section(res)};
  for (auto& s : sweep_and_thermal_sections(o, res)) sections.push_back(s);
  const double rtf = res.wall_s > 0 ? res.sim_s / res.wall_s : 0;
  return json{
      {"format", "armkit_figures"},
      {"version", 1},
      {"title",
       "armkit control-bench: the paper's control experiments on the simulated "
       "mega6"},
      {"text", "Payload " + fixed(o.payload, 2) + " kg, " + std::to_string(o.trials) + " trials" +
                   (o.quick ? " (quick mode)" : "") + "; " + fixed(res.sim_s, 1) +
                   " s of arm time, " + fixed(rtf, 0) + "× real time."},
      {"sections", sections}}
      .dump();
}

}  // namespace armkit::bench
