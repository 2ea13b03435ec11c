#include "armkit/sim/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <sstream>

#include "armkit/control/executor.hpp"
#include "armkit/core/enum_names.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/random.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "armkit/model/load.hpp"
#include "armkit/plan/plan_io.hpp"
#include "json.hpp"

namespace armkit {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kAdcSampleS = 0.002;            // between averaged pot readings (s)
constexpr double kStartTolerance = 10.0 * kDeg;  // mean_place_error_mm's start check (rad)

double gaussian(SplitMix64& rng) {
  const double u1 = 1.0 - rng.uniform();
  const double u2 = rng.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

// Least-squares line y = k·x + b.
void fit_line(const std::vector<double>& x, const std::vector<double>& y, double& k, double& b) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  const double den = n * sxx - sx * sx;
  if (!(std::abs(den) > 1e-18)) throw Error("calibrate: a joint did not move");
  k = (n * sxy - sx * sy) / den;
  b = (sy - k * sx) / n;
}

// Least-squares cubic y = c0 + c1·x + c2·x² + c3·x³.
std::array<double, 4> fit_cubic(const std::vector<double>& x, const std::vector<double>& y) {
  Eigen::MatrixXd A(static_cast<Eigen::Index>(x.size()), 4);
  Eigen::VectorXd b(static_cast<Eigen::Index>(x.size()));
  for (size_t i = 0; i < x.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    A(r, 0) = 1.0;
    A(r, 1) = x[i];
    A(r, 2) = x[i] * x[i];
    A(r, 3) = x[i] * x[i] * x[i];
    b(r) = y[i];
  }
  const Eigen::Vector4d c = A.colPivHouseholderQr().solve(b);
  return {c[0], c[1], c[2], c[3]};
}

// The range of joint `name` of the arm's plant model (rad).
void joint_range(const SimArm& arm, const std::string& name, double& lo, double& hi) {
  const auto ji = arm.plant_model()->find_joint(name);
  const auto& lim = arm.plant_model()->joint(*ji).limits;
  lo = std::isfinite(lim.lower) ? lim.lower : -std::numbers::pi / 2;
  hi = std::isfinite(lim.upper) ? lim.upper : std::numbers::pi / 2;
}

}  // namespace

ArmCalibration calibrate_joints(SimArm& arm, const CalibrationProcedure& p) {
  if (p.points < 3 || p.points > 50 || !(p.range_fraction > 0 && p.range_fraction <= 1) ||
      !(p.settle_s > 0 && p.settle_s <= 10) || p.adc_samples < 1 || p.adc_samples > 1000 ||
      !(p.gauge_sd_deg >= 0))
    throw InvalidArgument(
        "calibrate: points in 3..50, range fraction in (0, 1], settle in (0, 10] s, 1..1000 ADC "
        "samples, gauge sd ≥ 0");
  if (arm.state() == HardwareState::kUnconfigured) arm.configure();
  if (arm.state() == HardwareState::kInactive) arm.activate();
  const int n = arm.dof();
  const ArmCalibration nominal = arm.host_calibration();
  SplitMix64 rng{p.seed * 0x2545f4914f6cdd1dull + 7};
  ArmCalibration out;
  char proc[256];
  std::snprintf(proc, sizeof proc,
                "per-joint sweep, %d stops up and down over %.0f%% of the range, %.1f s settle, "
                "%d pot readings per stop, angle reference sd %.2f deg",
                p.points, 100.0 * p.range_fraction, p.settle_s, p.adc_samples, p.gauge_sd_deg);
  out.procedure = proc;
  VecX home(n);
  for (int i = 0; i < n; ++i) home[i] = nominal.joints[static_cast<size_t>(i)].pulse(0.0);
  arm.set_positions(VecX::Zero(n));
  TruthState truth;
  const double full = static_cast<double>(nominal.joints[0].linear.adc_max) + 1.0;
  for (int j = 0; j < n; ++j) {
    const JointCalibration& nom = nominal.joints[static_cast<size_t>(j)];
    double lo = 0, hi = 0;
    joint_range(arm, arm.joint_names()[static_cast<size_t>(j)], lo, hi);
    const double mid = 0.5 * (lo + hi), half = 0.5 * p.range_fraction * (hi - lo);
    std::vector<double> pulses, counts, angles;
    for (int k = 0; k < 2 * p.points; ++k) {
      const int s = k < p.points ? k : 2 * p.points - 1 - k;  // up, then down
      const double target = mid - half + 2.0 * half * s / (p.points - 1);
      VecX cmd = home;
      cmd[j] = nom.pulse(target);
      arm.set_pulses(cmd);
      if (!arm.advance(p.settle_s)) throw Error("calibrate: " + arm.last_error());
      double sum = 0.0;
      for (int r = 0; r < p.adc_samples; ++r) {
        sum += std::round(arm.pot_voltages(5.0)[j] / 5.0 * full);
        if (!arm.advance(kAdcSampleS)) throw Error("calibrate: " + arm.last_error());
      }
      arm.truth(truth);
      pulses.push_back(cmd[j]);
      counts.push_back(sum / p.adc_samples);
      angles.push_back(truth.position[j] + p.gauge_sd_deg * kDeg * gaussian(rng));
    }
    // Pot against pulse (the servo's own line), angle against pot (through the reference).
    double A = 0, B = 0, alpha = 0, beta = 0;
    fit_line(pulses, counts, A, B);
    fit_line(counts, angles, alpha, beta);
    JointCalibration jc;
    jc.joint = nom.joint;
    jc.linear = nom.linear;
    jc.linear.a = 1.0 / alpha;
    jc.linear.d = -beta / alpha;
    jc.linear.m = jc.linear.a / A;
    jc.linear.c = (jc.linear.d - B) / A;
    std::vector<double> lin(counts.size()), resid(counts.size());
    for (size_t i = 0; i < counts.size(); ++i) {
      lin[i] = jc.linear.angle_from_adc(counts[i]);
      resid[i] = angles[i] - lin[i];
    }
    jc.correction = fit_cubic(lin, resid);
    out.joints.push_back(jc);
    arm.set_pulses(home);
    if (!arm.advance(p.settle_s)) throw Error("calibrate: " + arm.last_error());
  }
  return out;
}

std::vector<VecX> test_poses(const KinematicChain& chain, int n, double fraction,
                             std::uint64_t seed) {
  SplitMix64 rng{seed * 0x9e3779b97f4a7c15ull + 3};
  std::vector<VecX> poses;
  for (int k = 0; k < n; ++k) {
    VecX q(chain.dof());
    for (int i = 0; i < chain.dof(); ++i) {
      const auto& lim = chain.model().joint(chain.variable_joints()[static_cast<size_t>(i)]).limits;
      const double lo = std::isfinite(lim.lower) ? lim.lower : -1.0;
      const double hi = std::isfinite(lim.upper) ? lim.upper : 1.0;
      const double mid = 0.5 * (lo + hi), half = 0.5 * fraction * (hi - lo);
      q[i] = mid - half + 2.0 * half * rng.uniform();
    }
    poses.push_back(q);
  }
  return poses;
}

PoseErrors pose_errors(SimArm& arm, std::shared_ptr<const KinematicChain> nominal,
                       const ServoTable& servos, const std::vector<VecX>& poses,
                       ControllerKind kind, double hold_s,
                       std::shared_ptr<const KinematicChain> host) {
  if (poses.empty()) throw InvalidArgument("pose_errors: no poses");
  const auto plant = KinematicChain::extract(arm.plant_model(), nominal->base_link(),
                                             nominal->tip_link(), nominal->X_tip_tcp());
  ChainWorkspace ws_nom(*nominal), ws_plant(*plant);
  ControllerSettings cs;
  cs.kind = kind;
  JointController ctl(host ? host : nominal, servos, cs);
  if (arm.state() == HardwareState::kUnconfigured) arm.configure();
  if (arm.state() == HardwareState::kInactive) arm.activate();
  const double dt = 1.0 / ctl.settings().rate_hz;
  const int n = arm.dof();
  const VecX zero = VecX::Zero(n);
  JointState js;
  JointCommand cmd;
  TruthState truth;
  PoseErrors e;
  double sq = 0.0;
  for (const VecX& q_nominal : poses) {
    const VecX q = host ? compensate_pose(*nominal, *host, q_nominal) : q_nominal;
    arm.set_positions(q);
    if (!arm.read(js)) throw Error("pose_errors: " + arm.last_error());
    ctl.reset(js.position);
    for (double t = 0; t < hold_s - 1e-9; t += dt) {
      if (!arm.read(js)) throw Error("pose_errors: " + arm.last_error());
      cmd.position = ctl.update(q, zero, zero, js.position);
      if (!arm.write(cmd, dt)) throw Error("pose_errors: " + arm.last_error());
    }
    arm.truth(truth);
    const VecX err = truth.position - q;
    sq += err.squaredNorm();
    e.joint_max_deg = std::max(e.joint_max_deg, err.cwiseAbs().maxCoeff() / kDeg);
    const double tool = 1e3 * (tcp_pose(*plant, ws_plant, truth.position).translation() -
                               tcp_pose(*nominal, ws_nom, q_nominal).translation())
                                  .norm();
    e.tool_mean_mm += tool / static_cast<double>(poses.size());
    e.tool_max_mm = std::max(e.tool_max_mm, tool);
  }
  e.joint_rms_deg =
      std::sqrt(sq / static_cast<double>(poses.size() * static_cast<size_t>(n))) / kDeg;
  return e;
}

double mean_place_error_mm(SimArm& arm, const Plan& plan,
                           std::shared_ptr<const KinematicChain> host, const ServoTable& servos,
                           ControllerKind kind) {
  const auto truth =
      KinematicChain::extract(arm.plant_model(), plan.base_link, plan.tip_link, plan.X_tip_tcp);
  arm.set_positions(plan.segments.front().trajectory.knot_position(0));
  ControllerSettings cs;
  cs.kind = kind;
  JointController ctl(host, servos, cs);
  ExecutorSettings es;
  es.truth_chain = truth;
  // An uncalibrated unit's pots read a few degrees off where it stands (the ADC reference, the
  // pot's span): the start check allows 10°, so that it runs and its errors are measured.
  es.start_tolerance_rad = kStartTolerance;
  const ExecutionReport r = execute_plan(plan, *host, arm, ctl, nullptr, es);
  if (!r.completed || r.places.empty()) return NAN;
  double sum = 0.0;
  for (const auto& p : r.places) sum += 1e3 * p.error_m.norm();
  return sum / static_cast<double>(r.places.size());
}

constexpr EnumName<CalibrationLevel> kCalibrationLevelNames[] = {
    {CalibrationLevel::kKinematic, "kinematic"},
    {CalibrationLevel::kJoints, "joints"},
    {CalibrationLevel::kNone, "none"}};

const char* to_string(CalibrationLevel level) {
  return enum_name(kCalibrationLevelNames, level, "?");
}

CalibrationLevel calibration_level_from_string(const std::string& name) {
  if (const auto level = enum_from_name(kCalibrationLevelNames, name)) return *level;
  throw InvalidArgument("calibration: expected " + enum_names_text(kCalibrationLevelNames) +
                        ", got '" + name + "'");
}

AsBuiltArm as_built_arm(const AsBuiltSpec& spec, const RobotModelPtr& model,
                        const ServoTable& servos, const std::vector<std::string>& joints,
                        const std::string& tip_link, std::uint64_t seed, int k,
                        CalibrationLevel level, const SimSettings& base,
                        const CalibrationProcedure& procedure,
                        const KinematicProcedure& kinematic_procedure) {
  AsBuiltArm u;
  u.settings = base;
  u.settings.as_built = draw_unit(spec, unit_seed(seed, k));
  u.settings.calibration.reset();
  u.plant_model = as_built_model(*model, *u.settings.as_built);
  u.host_model = model;
  if (level == CalibrationLevel::kNone) return u;
  SimArm scratch(model, servos, joints, tip_link, u.settings);
  u.settings.calibration = calibrate_joints(scratch, procedure);
  if (level == CalibrationLevel::kKinematic) {
    scratch.set_host_calibration(*u.settings.calibration);
    const auto root = KinematicChain::extract_default(model);
    u.settings.calibration->geometry =
        calibrate_kinematics(scratch, KinematicChain::extract(model, root->base_link(), tip_link),
                             servos, spec, kinematic_procedure);
    u.host_model = calibrated_model(model, *u.settings.calibration);
  }
  return u;
}

std::string CalibrationStudy::table() const {
  std::ostringstream o;
  char buf[256];
  auto row = [&](const char* name, const PoseErrors& a, const PoseErrors& b) {
    std::snprintf(buf, sizeof buf, "  %-10s %7.2f %7.2f %8.1f %8.1f   %7.2f %7.2f %8.1f %8.1f\n",
                  name, a.joint_rms_deg, a.joint_max_deg, a.tool_mean_mm, a.tool_max_mm,
                  b.joint_rms_deg, b.joint_max_deg, b.tool_mean_mm, b.tool_max_mm);
    o << buf;
  };
  o << "calibration study: " << units.size() << " units of " << spec_file << " from seed " << seed
    << ", " << poses << " test poses\n"
    << "  errors at the test poses: joint RMS / max (deg), TCP mean / max (mm)\n"
    << "                       open loop                           PID\n";
  row("nominal", nominal_open, nominal_pid);
  if (!plan_file.empty()) {
    std::snprintf(buf, sizeof buf, "  place error (mm) of %s, open loop / PID: %.1f / %.1f\n",
                  plan_file.c_str(), place_nominal_open_mm, place_nominal_pid_mm);
    o << buf;
  }
  for (const auto& u : units) {
    std::snprintf(buf, sizeof buf, "unit %d (seed %llu, largest horn offset %.1f deg)\n", u.unit,
                  static_cast<unsigned long long>(u.seed), u.max_mount_offset_deg);
    o << buf;
    row("before", u.open_before, u.pid_before);
    row("joints", u.open_after, u.pid_after);
    row("+kinematic", u.open_kinematic, u.pid_kinematic);
    if (!plan_file.empty()) {
      std::snprintf(buf, sizeof buf,
                    "  place error (mm), open loop / PID: before %.1f / %.1f, joints %.1f / %.1f, "
                    "+kinematic %.1f / %.1f\n",
                    u.place_open_before_mm, u.place_pid_before_mm, u.place_open_joints_mm,
                    u.place_pid_joints_mm, u.place_open_kinematic_mm, u.place_pid_kinematic_mm);
      o << buf;
    }
  }
  return o.str();
}

std::string CalibrationStudy::json() const {
  using nlohmann::json;
  auto errs = [](const PoseErrors& e) {
    return json{{"joint_rms_deg", e.joint_rms_deg},
                {"joint_max_deg", e.joint_max_deg},
                {"tool_mean_mm", e.tool_mean_mm},
                {"tool_max_mm", e.tool_max_mm}};
  };
  json j;
  j["format"] = "armkit_calibration_study";
  j["version"] = 1;
  j["robot"] = robot_file;
  j["as_built"] = spec_file;
  j["seed"] = seed;
  j["poses"] = poses;
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  j["plan"] = plan_file;
  j["nominal"] = {
      {"open_loop", errs(nominal_open)},
      {"pid", errs(nominal_pid)},
      {"place_mm",
       {{"open_loop", num(place_nominal_open_mm)}, {"pid", num(place_nominal_pid_mm)}}}};
  json us = json::array();
  for (const auto& u : units)
    us.push_back({{"unit", u.unit},
                  {"seed", u.seed},
                  {"max_mount_offset_deg", u.max_mount_offset_deg},
                  {"open_loop",
                   {{"before", errs(u.open_before)},
                    {"after_joints", errs(u.open_after)},
                    {"after_kinematic", errs(u.open_kinematic)}}},
                  {"pid",
                   {{"before", errs(u.pid_before)},
                    {"after_joints", errs(u.pid_after)},
                    {"after_kinematic", errs(u.pid_kinematic)}}},
                  {"place_mm",
                   {{"open_loop",
                     {{"before", num(u.place_open_before_mm)},
                      {"after_joints", num(u.place_open_joints_mm)},
                      {"after_kinematic", num(u.place_open_kinematic_mm)}}},
                    {"pid",
                     {{"before", num(u.place_pid_before_mm)},
                      {"after_joints", num(u.place_pid_joints_mm)},
                      {"after_kinematic", num(u.place_pid_kinematic_mm)}}}}}});
  j["units"] = us;
  return j.dump(2) + "\n";
}

CalibrationStudy calibration_study(const std::filesystem::path& robot_file, int units,
                                   std::uint64_t seed, int poses,
                                   const std::filesystem::path& save_dir,
                                   const CalibrationProcedure& procedure,
                                   const std::filesystem::path& plan_file) {
  if (units < 1 || units > 1000 || poses < 1 || poses > 1000)
    throw InvalidArgument("calibrate: --units and --poses in 1..1000");
  const RobotModelPtr model = load_robot(robot_file);
  const auto dir = robot_file.parent_path();
  const ServoTable servos = load_servo_table(dir / "servos.yaml");
  const AsBuiltSpec spec = load_as_built_spec(dir / "as_built.yaml", servos);
  const auto chain = KinematicChain::extract_default(model);
  const std::vector<std::string> joints = chain->variable_names();
  const std::string tip = chain->tip_link();
  CalibrationStudy st;
  st.robot_file = robot_file.string();
  st.spec_file = spec.source_file;
  st.seed = seed;
  st.poses = poses;
  const std::vector<VecX> qs = test_poses(*chain, poses, 0.6, seed);
  std::optional<Plan> plan;
  std::shared_ptr<const KinematicChain> plan_chain;
  if (!plan_file.empty()) {
    plan = read_plan_file(plan_file);
    st.plan_file = plan_file.string();
    if (plan->joint_names != joints || plan->segments.empty())
      throw InvalidArgument(st.plan_file + ": not a plan of " + st.robot_file + "'s arm");
    plan_chain = KinematicChain::extract(model, plan->base_link, plan->tip_link, plan->X_tip_tcp);
  }
  // The places of the plan on the arm of `ss` (the host's chain from its calibration).
  auto places = [&](const SimSettings& ss, double& open, double& pid) {
    if (!plan) return;
    SimArm arm(model, servos, joints, tip, ss);
    std::shared_ptr<const KinematicChain> host = plan_chain;
    Plan run = *plan;
    if (ss.calibration && !ss.calibration->geometry.empty()) {
      host = KinematicChain::extract(calibrated_model(model, *ss.calibration), plan->base_link,
                                     plan->tip_link, plan->X_tip_tcp);
      run = compensate_plan(*plan, *plan_chain, *host);
    }
    open = mean_place_error_mm(arm, run, host, servos, ControllerKind::kOpenLoop);
    pid = mean_place_error_mm(arm, run, host, servos, ControllerKind::kPid);
  };
  auto measure = [&](const SimSettings& ss, PoseErrors& open, PoseErrors& pid) {
    SimArm arm(model, servos, joints, tip, ss);
    open = pose_errors(arm, chain, servos, qs, ControllerKind::kOpenLoop);
    pid = pose_errors(arm, chain, servos, qs, ControllerKind::kPid);
  };
  measure(SimSettings{}, st.nominal_open, st.nominal_pid);
  places(SimSettings{}, st.place_nominal_open_mm, st.place_nominal_pid_mm);
  for (int k = 0; k < units; ++k) {
    CalibrationUnitResult r;
    r.unit = k;
    r.seed = unit_seed(seed, k);
    SimSettings ss =
        as_built_arm(spec, model, servos, joints, tip, seed, k, CalibrationLevel::kNone).settings;
    for (const auto& j : ss.as_built->joints)
      r.max_mount_offset_deg = std::max(r.max_mount_offset_deg, std::abs(j.mount_offset) / kDeg);
    measure(ss, r.open_before, r.pid_before);
    places(ss, r.place_open_before_mm, r.place_pid_before_mm);
    {
      SimArm scratch(model, servos, joints, tip, ss);
      ss.calibration = calibrate_joints(scratch, procedure);
    }
    measure(ss, r.open_after, r.pid_after);
    places(ss, r.place_open_joints_mm, r.place_pid_joints_mm);
    {
      SimArm scratch(model, servos, joints, tip, ss);
      ss.calibration->geometry = calibrate_kinematics(scratch, chain, servos, spec);
    }
    {
      const auto host = KinematicChain::extract(calibrated_model(model, *ss.calibration),
                                                chain->base_link(), tip, chain->X_tip_tcp());
      SimArm arm(model, servos, joints, tip, ss);
      r.open_kinematic = pose_errors(arm, chain, servos, qs, ControllerKind::kOpenLoop, 1.5, host);
      r.pid_kinematic = pose_errors(arm, chain, servos, qs, ControllerKind::kPid, 1.5, host);
    }
    places(ss, r.place_open_kinematic_mm, r.place_pid_kinematic_mm);
    if (!save_dir.empty()) {
      std::filesystem::create_directories(save_dir);
      save_calibration(*ss.calibration,
                       save_dir / ("unit_" + std::to_string(k) + ".calibration.yaml"));
    }
    st.units.push_back(r);
  }
  return st;
}

}  // namespace armkit
