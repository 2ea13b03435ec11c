// Calibration in the loop on the emulator (emulator_calibration.hpp).

#include "armkit/execution/emulator_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <system_error>

#include "armkit/core/error.hpp"
#include "armkit/drivers/serial_driver.hpp"
#include "armkit/sim/calibration.hpp"
#include "as_built_rig.hpp"
#include "json.hpp"
#ifdef ARMKIT_EXECUTION_WITH_HIL
#include "armkit/core/random.hpp"
#include "armkit/hil/avr_hil.hpp"
#include "armkit/hil/hil_link.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "armkit/model/load.hpp"
#endif

namespace armkit {

namespace fs = std::filesystem;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

void check_settings(const EmulatorCalibrationSettings& s) {
  if (s.unit < 1 || s.unit > 1000)
    throw InvalidArgument("calibrate --unit: expected 1..1000, got " + std::to_string(s.unit));
  if (s.poses < 1 || s.poses > 100)
    throw InvalidArgument("calibrate --poses: expected 1..100 with --hil, got " +
                          std::to_string(s.poses));
  if (!(s.pose_fraction > 0 && s.pose_fraction <= 1) || !(s.hold_s > 0 && s.hold_s <= 10) ||
      !(s.gauge_sd_deg >= 0 && s.gauge_sd_deg <= 10))
    throw InvalidArgument(
        "calibrate --hil: the pose fraction in (0, 1], the hold in (0, 10] s, the gauge's noise "
        "in [0, 10] deg");
  std::error_code ec;
  if (!fs::is_regular_file(s.firmware, ec))
    throw FileError(s.firmware.string() + ": no firmware image; run `armkit firmware build` first");
  for (const char* need : {"servos.yaml", "as_built.yaml"})
    if (!fs::is_regular_file(s.robot_file.parent_path() / need, ec))
      throw FileError(s.robot_file.string() + ": no " + need +
                      " beside it; an as-built unit is drawn from the robot's as_built.yaml "
                      "and its servo data");
}

#ifdef ARMKIT_EXECUTION_WITH_HIL

// Normal noise from a SplitMix64 stream (Box–Muller), the same on every platform.
double normal(SplitMix64& rng) {
  const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

// Ramps the setpoint from `from` to `q` (smoothstep at 0.6 rad/s at most, at least 0.5 s) and
// holds `q` for `hold_s`; `what` names the move in an error.
void ramp_and_hold(HilLockstepDriver& drv, const VecX& from, const VecX& q, double hold_s,
                   const std::string& what) {
  constexpr double dt = 0.01;
  const double ramp_s = std::max(0.5, (q - from).cwiseAbs().maxCoeff() / 0.6);
  JointState js;
  JointCommand cmd;
  for (double t = dt; t < ramp_s + hold_s; t += dt) {
    const double s = std::min(1.0, t / ramp_s);
    cmd.position = from + (s * s * (3.0 - 2.0 * s)) * (q - from);
    if (!drv.read(js) || !drv.write(cmd, dt)) throw Error(what + ": " + drv.last_error());
  }
}

}  // namespace

std::vector<DeviceJointFit> detail::calibrate_with_gauge(HilRig& mcu, SimArm& arm,
                                                         const std::vector<std::string>& joints,
                                                         DeviceCalibrationSettings sweep,
                                                         double gauge_sd_deg,
                                                         std::uint64_t gauge_seed) {
  HilLockstepDriver drv(joints, mcu, arm);
  SplitMix64 rng{gauge_seed * 0x9e3779b97f4a7c15ull + 11};
  TruthState truth;
  sweep.reference = [&](int j) {
    arm.truth(truth);
    return truth.position[j] + gauge_sd_deg * kDeg * normal(rng);
  };
  return calibrate_device(drv, sweep);
}

void detail::move_emulated_arm(HilRig& mcu, SimArm& arm, const std::vector<std::string>& joints,
                               const VecX& q) {
  HilLockstepSettings ds;
  ds.device_control = proto::kControlPid;
  HilLockstepDriver drv(joints, mcu, arm, ds);
  drv.configure();
  drv.activate();
  JointState js;
  if (!drv.read(js)) throw Error("hil: " + drv.last_error());
  ramp_and_hold(drv, js.position, q, 0.5, "moving to the start");
  drv.deactivate();
}

namespace {

// The arm, the firmware and the chains the errors are computed on.
struct Bench {
  std::vector<std::string> joints;
  std::shared_ptr<const KinematicChain> nominal, plant;
  std::vector<VecX> poses;
  double hold_s = 1.5;
};

// The errors at the bench's poses with the firmware running `control`: each pose reached by a
// smoothstep ramp at no more than 0.6 rad/s, held, then the truth against the command.
DevicePoseErrors measure(HilRig& mcu, SimArm& arm, const Bench& b, std::uint8_t control) {
  HilLockstepSettings ds;
  ds.device_control = control;
  HilLockstepDriver drv(b.joints, mcu, arm, ds);
  drv.configure();
  drv.activate();
  JointState js;
  if (!drv.read(js)) throw Error("calibrate --hil: " + drv.last_error());
  VecX from = js.position;
  TruthState truth;
  ChainWorkspace ws_nom(*b.nominal), ws_plant(*b.plant);
  DevicePoseErrors e;
  double sq = 0.0;
  for (const VecX& q : b.poses) {
    const std::string what = "calibrate --hil: test pose " +
                             std::to_string(&q - b.poses.data() + 1) + " under " +
                             (control == proto::kControlPid ? "PID" : "open loop");
    ramp_and_hold(drv, from, q, b.hold_s, what);
    arm.truth(truth);
    const VecX err = truth.position - q;
    sq += err.squaredNorm();
    e.joint_max_deg = std::max(e.joint_max_deg, err.cwiseAbs().maxCoeff() / kDeg);
    const double tool = 1e3 * (tcp_pose(*b.plant, ws_plant, truth.position).translation() -
                               tcp_pose(*b.nominal, ws_nom, q).translation())
                                  .norm();
    e.tool_mean_mm += tool / static_cast<double>(b.poses.size());
    e.tool_max_mm = std::max(e.tool_max_mm, tool);
    from = q;
  }
  drv.deactivate();
  e.joint_rms_deg = std::sqrt(sq / static_cast<double>(b.poses.size() * b.joints.size())) / kDeg;
  return e;
}

EmulatorCalibration run(const EmulatorCalibrationSettings& s) {
  const RobotModelPtr model = load_robot(s.robot_file);
  const fs::path dir = s.robot_file.parent_path();
  const ServoTable servos = load_servo_table(dir / "servos.yaml");
  const AsBuiltSpec spec = load_as_built_spec(dir / "as_built.yaml", servos);
  Bench b;
  b.nominal = KinematicChain::extract_default(model);
  b.joints = b.nominal->variable_names();
  b.hold_s = s.hold_s;
  const AsBuiltArm unit = as_built_arm(spec, model, servos, b.joints, b.nominal->tip_link(), s.seed,
                                       s.unit - 1, CalibrationLevel::kNone);
  b.plant = KinematicChain::extract(unit.plant_model, b.nominal->base_link(), b.nominal->tip_link(),
                                    b.nominal->X_tip_tcp());
  b.poses = test_poses(*b.nominal, s.poses, s.pose_fraction, s.seed);
  EmulatorCalibration r;
  r.robot_file = s.robot_file.string();
  r.spec_file = spec.source_file;
  r.firmware = s.firmware.string();
  r.unit = s.unit;
  r.seed = s.seed;
  r.unit_seed = unit.settings.as_built->seed;
  r.poses = s.poses;
  r.joints = b.joints;
  for (const auto& j : unit.settings.as_built->joints)
    r.max_mount_offset_deg = std::max(r.max_mount_offset_deg, std::abs(j.mount_offset) / kDeg);
  SimArm arm(model, servos, b.joints, b.nominal->tip_link(), unit.settings);
  arm.configure();
  arm.activate();
  HilRig mcu(s.firmware, arm);
  r.open_before = measure(mcu, arm, b, proto::kControlOpenLoop);
  r.pid_before = measure(mcu, arm, b, proto::kControlPid);
  try {
    r.fits =
        detail::calibrate_with_gauge(mcu, arm, b.joints, s.sweep, s.gauge_sd_deg, s.gauge_seed);
  } catch (const InvalidArgument&) {
    throw;
  } catch (const Error& e) {
    throw Error(std::string("calibrate --hil: the sweep: ") + e.what());
  }
  r.open_after = measure(mcu, arm, b, proto::kControlOpenLoop);
  r.pid_after = measure(mcu, arm, b, proto::kControlPid);
  const HilStats st = mcu.stats();
  r.mcu_time_s = st.mcu_time_s;
  r.wall_time_s = st.wall_time_s;
  return r;
}

#endif

}  // namespace

EmulatorCalibration calibrate_on_emulator(const EmulatorCalibrationSettings& settings) {
#ifdef ARMKIT_EXECUTION_WITH_HIL
  check_settings(settings);
  return run(settings);
#else
  check_settings(settings);
  throw InvalidArgument("calibrate --hil: this armkit is built without armkit::hil");
#endif
}

CalibrationReport run_calibration(const CalibrationRequest& q) {
  const DeviceCalibrationSettings cs{q.range_deg * kDeg, q.points, q.settle_s, q.save, {}};
  CalibrationReport out;
  if (!q.hil.empty()) {
    EmulatorCalibrationSettings es;
    es.robot_file = q.hil;
    es.firmware = q.firmware;
    es.unit = q.unit;
    es.seed = q.seed;
    es.poses = q.poses;
    es.sweep = cs;
    const EmulatorCalibration r = calibrate_on_emulator(es);
    return {r.table(), r.json()};
  }
  if (!q.sim.empty()) {
    const CalibrationStudy st =
        calibration_study(q.sim, q.units, q.seed, q.poses, q.save_dir, {}, q.plan);
    return {st.table(), st.json()};
  }
  if (q.port.empty())
    throw InvalidArgument("calibrate: give the port, --port /dev/ttyACM0, --sim or --hil ROBOT");
  SerialDriverSettings ds;
  ds.port = q.port;
  ds.baud = q.baud;
  SerialDriver drv({"j0", "j1", "j2", "j3", "j4", "j5"}, ds);
  const std::vector<DeviceJointFit> fits = calibrate_device(drv, cs);
  char buf[160];
  for (std::size_t j = 0; j < fits.size(); ++j) {
    std::snprintf(buf, sizeof buf,
                  "joint %zu: pulse = %.2f ticks/rad · θ + %.2f ticks (was %.2f, %.2f)\n", j,
                  fits[j].m, fits[j].c, fits[j].m_before, fits[j].c_before);
    out.text += buf;
  }
  out.text += std::string("calibrated 6 joints") + (q.save ? ", saved to EEPROM" : " (not saved)") +
              "; servos released\n";
  return out;
}

std::string EmulatorCalibration::table() const {
  std::ostringstream o;
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "emulator calibration: unit %d of %s (seed %llu, unit seed %llu, largest horn "
                "offset %.1f deg) on the firmware %s\n",
                unit, spec_file.c_str(), static_cast<unsigned long long>(seed),
                static_cast<unsigned long long>(unit_seed), max_mount_offset_deg, firmware.c_str());
  o << buf
    << "  fits, before -> after: pulse = m·θ + c (ticks/rad, ticks), pot θ = k·(counts − d) "
       "(µrad/count, counts)\n";
  for (std::size_t j = 0; j < fits.size(); ++j) {
    const DeviceJointFit& f = fits[j];
    std::snprintf(
        buf, sizeof buf,
        "  %-12s m %8.2f -> %8.2f  c %7.1f -> %7.1f  k %7.1f -> %7.1f  d %6.1f -> %6.1f\n",
        j < joints.size() ? joints[j].c_str() : "?", f.m_before, f.m, f.c_before, f.c,
        f.adc_k_before, f.adc_k, f.adc_d_before, f.adc_d);
    o << buf;
  }
  o << "  errors at " << poses
    << " test poses (simulator truth): joint RMS / max (deg), TCP mean / max (mm)\n"
    << "                 open loop                          PID\n";
  auto row = [&](const char* name, const DevicePoseErrors& a, const DevicePoseErrors& p) {
    std::snprintf(buf, sizeof buf, "  %-8s %7.2f %7.2f %8.1f %8.1f   %7.2f %7.2f %8.1f %8.1f\n",
                  name, a.joint_rms_deg, a.joint_max_deg, a.tool_mean_mm, a.tool_max_mm,
                  p.joint_rms_deg, p.joint_max_deg, p.tool_mean_mm, p.tool_max_mm);
    o << buf;
  };
  row("before", open_before, pid_before);
  row("after", open_after, pid_after);
  std::snprintf(buf, sizeof buf, "  %.1f s of MCU time in %.1f s wall\n", mcu_time_s, wall_time_s);
  o << buf;
  return o.str();
}

std::string EmulatorCalibration::json() const {
  using nlohmann::json;
  auto errs = [](const DevicePoseErrors& e) {
    return json{{"joint_rms_deg", e.joint_rms_deg},
                {"joint_max_deg", e.joint_max_deg},
                {"tool_mean_mm", e.tool_mean_mm},
                {"tool_max_mm", e.tool_max_mm}};
  };
  json fs_ = json::array();
  for (std::size_t j = 0; j < fits.size(); ++j) {
    const DeviceJointFit& f = fits[j];
    fs_.push_back({{"joint", j < joints.size() ? joints[j] : std::string()},
                   {"pwm_m", f.m},
                   {"pwm_c", f.c},
                   {"adc_k_urad", f.adc_k},
                   {"adc_d", f.adc_d},
                   {"before",
                    {{"pwm_m", f.m_before},
                     {"pwm_c", f.c_before},
                     {"adc_k_urad", f.adc_k_before},
                     {"adc_d", f.adc_d_before}}}});
  }
  json j;
  j["format"] = "armkit_emulator_calibration";
  j["version"] = 1;
  j["robot"] = robot_file;
  j["as_built"] = spec_file;
  j["firmware"] = firmware;
  j["unit"] = unit;
  j["seed"] = seed;
  j["unit_seed"] = unit_seed;
  j["poses"] = poses;
  j["max_mount_offset_deg"] = max_mount_offset_deg;
  j["fits"] = fs_;
  j["open_loop"] = {{"before", errs(open_before)}, {"after", errs(open_after)}};
  j["pid"] = {{"before", errs(pid_before)}, {"after", errs(pid_after)}};
  j["mcu_time_s"] = mcu_time_s;
  j["wall_time_s"] = wall_time_s;
  return j.dump(2) + "\n";
}

}  // namespace armkit
