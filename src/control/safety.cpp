#include "armkit/control/safety.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <utility>

#include "armkit/core/enum_names.hpp"
#include "armkit/core/error.hpp"

namespace armkit {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Shortest text that reads back as `v` ("0.1", "inf", "nan").
std::string num(double v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

bool finite_positive(double v) {
  return std::isfinite(v) && v > 0.0;
}

/// "joint 2 ('elbow')" or "joint 2".
std::string joint_label(int i, const std::string& name) {
  std::string s = "joint " + std::to_string(i);
  if (!name.empty()) s += " ('" + name + "')";
  return s;
}

}  // namespace

ThermalParams thermal_params_for(const ServoClass& servo, const ThermalAssumptions& a) {
  const std::string ctx = "thermal_params_for: servo class '" + servo.name + "'";
  if (!finite_positive(servo.stall_current))
    throw InvalidArgument(ctx +
                          ": stall_current must be > 0 (A) to derive the winding resistance "
                          "(voltage / stall current), found " +
                          num(servo.stall_current) +
                          (servo.stall_current == 0.0 ? " (not published)" : ""));
  if (!finite_positive(servo.voltage))
    throw InvalidArgument(ctx +
                          ": voltage must be > 0 (V) to derive the winding resistance "
                          "(voltage / stall current), found " +
                          num(servo.voltage));
  if (!finite_positive(servo.stall_torque))
    throw InvalidArgument(ctx + ": stall_torque must be > 0 (N·m), found " +
                          num(servo.stall_torque));
  if (!finite_positive(servo.mass))
    throw InvalidArgument(ctx +
                          ": mass must be > 0 (kg) to derive the thermal capacitance, found " +
                          num(servo.mass));
  const auto check = [&](bool ok, const char* field, double v, const char* expected) {
    if (!ok)
      throw InvalidArgument(ctx + ": assumption " + field + " must be " + expected + ", found " +
                            num(v));
  };
  check(finite_positive(a.specific_heat), "specific_heat", a.specific_heat, "> 0 (J/(kg·K))");
  check(a.thermal_mass_fraction > 0.0 && a.thermal_mass_fraction <= 1.0, "thermal_mass_fraction",
        a.thermal_mass_fraction, "in (0, 1]");
  check(finite_positive(a.heat_transfer_coefficient), "heat_transfer_coefficient",
        a.heat_transfer_coefficient, "> 0 (W/(m²·K))");
  check(finite_positive(a.density), "density", a.density, "> 0 (kg/m³)");
  check(a.no_load_current_fraction >= 0.0 && a.no_load_current_fraction < 1.0,
        "no_load_current_fraction", a.no_load_current_fraction, "in [0, 1)");

  ThermalParams p;
  p.winding_resistance = servo.voltage / servo.stall_current;
  p.stall_current = servo.stall_current;
  p.no_load_current = a.no_load_current_fraction * servo.stall_current;
  p.stall_torque = servo.stall_torque;
  p.capacitance = servo.mass * a.thermal_mass_fraction * a.specific_heat;
  const double area = 6.0 * std::pow(servo.mass / a.density, 2.0 / 3.0);  // m², equal-volume cube
  p.thermal_resistance = 1.0 / (a.heat_transfer_coefficient * area);
  p.ambient_c = a.ambient_c;
  p.derate_start_c = a.derate_start_c;
  p.derate_stop_c = a.derate_stop_c;
  validate(p, ctx);
  return p;
}

void validate(const ThermalParams& p, const std::string& context) {
  const auto fail = [&](const char* field, double v, const std::string& expected) {
    throw InvalidArgument(context + ": " + field + " must be " + expected + ", found " + num(v));
  };
  if (!finite_positive(p.capacitance)) fail("capacitance", p.capacitance, "finite and > 0 (J/K)");
  if (!(p.thermal_resistance > 0.0))
    fail("thermal_resistance", p.thermal_resistance, "> 0 (K/W; +inf for no cooling)");
  if (!finite_positive(p.winding_resistance))
    fail("winding_resistance", p.winding_resistance, "finite and > 0 (Ω)");
  if (!(std::isfinite(p.no_load_current) && p.no_load_current >= 0.0))
    fail("no_load_current", p.no_load_current, "finite and >= 0 (A)");
  if (!(finite_positive(p.stall_current) && p.stall_current >= p.no_load_current))
    fail("stall_current", p.stall_current,
         "finite, > 0 and >= no_load_current " + num(p.no_load_current) + " (A)");
  if (!finite_positive(p.stall_torque))
    fail("stall_torque", p.stall_torque, "finite and > 0 (N·m)");
  if (!std::isfinite(p.ambient_c)) fail("ambient_c", p.ambient_c, "finite (°C)");
  if (!std::isfinite(p.derate_start_c)) fail("derate_start_c", p.derate_start_c, "finite (°C)");
  if (!(std::isfinite(p.derate_stop_c) && p.derate_stop_c > p.derate_start_c))
    fail("derate_stop_c", p.derate_stop_c,
         "finite and above derate_start_c " + num(p.derate_start_c) + " (°C)");
  if (!(p.ambient_c < p.derate_stop_c))
    fail("ambient_c", p.ambient_c,
         "below derate_stop_c " + num(p.derate_stop_c) + " (°C), or the servo could never run");
}

// --- ThermalModel ---------------------------------------------------------------------------

ThermalModel::ThermalModel(const ThermalParams& params) : params_(params) {
  validate(params_, "ThermalModel");
  temperature_c_ = params_.ambient_c;
}

void ThermalModel::reset(double temperature_c) {
  if (!std::isfinite(temperature_c))
    throw InvalidArgument("ThermalModel::reset: temperature must be finite (°C), found " +
                          num(temperature_c));
  temperature_c_ = temperature_c;
}

double ThermalModel::current(double torque_nm) const {
  const double load = std::min(std::abs(torque_nm) / params_.stall_torque, 1.0);
  return params_.no_load_current + (params_.stall_current - params_.no_load_current) * load;
}

double ThermalModel::power(double torque_nm) const {
  const double i = current(torque_nm);
  return i * i * params_.winding_resistance;
}

double ThermalModel::time_constant() const {
  return params_.thermal_resistance * params_.capacitance;
}

double ThermalModel::steady_state_temperature(double torque_nm) const {
  const double p = power(torque_nm);
  if (std::isinf(params_.thermal_resistance)) return p > 0.0 ? kInf : temperature_c_;
  return params_.ambient_c + p * params_.thermal_resistance;
}

void ThermalModel::step(double torque_nm, double dt_s) {
  if (!(std::isfinite(torque_nm) && std::isfinite(dt_s) && dt_s >= 0.0)) return;
  const double p = power(torque_nm);
  if (std::isinf(params_.thermal_resistance)) {  // the seed paper's integrator: no cooling
    temperature_c_ += p / params_.capacitance * dt_s;
    return;
  }
  // Exact solution for P held over the step: T_ss + (T − T_ss)·e^(−dt/τ), written with expm1 so
  // that short steps keep their digits.
  const double t_ss = params_.ambient_c + p * params_.thermal_resistance;
  temperature_c_ += (t_ss - temperature_c_) * -std::expm1(-dt_s / time_constant());
}

double ThermalModel::time_to_reach(double temperature_c, double torque_nm) const {
  if (temperature_c == temperature_c_) return 0.0;
  const double p = power(torque_nm);
  if (std::isinf(params_.thermal_resistance))
    return p > 0.0 && temperature_c > temperature_c_
               ? (temperature_c - temperature_c_) * params_.capacitance / p
               : kInf;
  // T(t) − T_ss = (T − T_ss)·e^(−t/τ): the target is reached when the ratio
  // r = (target − T_ss) / (T − T_ss) = 1 + (target − T) / (T − T_ss) lies in (0, 1).
  const double t_ss = params_.ambient_c + p * params_.thermal_resistance;
  const double from_ss = temperature_c_ - t_ss;
  if (from_ss == 0.0) return kInf;
  const double x = (temperature_c - temperature_c_) / from_ss;  // r − 1
  if (!(x < 0.0 && x > -1.0)) return kInf;
  return -time_constant() * std::log1p(x);
}

double ThermalModel::derate_factor(double temperature_c) const {
  if (temperature_c <= params_.derate_start_c) return 1.0;
  if (!(temperature_c < params_.derate_stop_c)) return 0.0;  // also NaN
  return (params_.derate_stop_c - temperature_c) / (params_.derate_stop_c - params_.derate_start_c);
}

// --- names ----------------------------------------------------------------------------------

constexpr EnumName<Fault> kFaultNames[] = {{Fault::kNone, "none"},
                                           {Fault::kFollowingError, "following_error"},
                                           {Fault::kPositionLimit, "position_limit"},
                                           {Fault::kVelocityLimit, "velocity_limit"},
                                           {Fault::kOverTemperature, "over_temperature"},
                                           {Fault::kNonFiniteInput, "non_finite_input"}};

const char* to_string(Fault fault) {
  return enum_name(kFaultNames, fault, "unknown");
}

constexpr EnumName<SafetyState> kSafetyStateNames[] = {{SafetyState::kOk, "ok"},
                                                       {SafetyState::kDerating, "derating"},
                                                       {SafetyState::kStopped, "stopped"}};

const char* to_string(SafetyState state) {
  return enum_name(kSafetyStateNames, state, "unknown");
}

// --- configuration --------------------------------------------------------------------------

SafetyConfig safety_config_for(const RobotModel& model, const ServoTable& servos,
                               const std::vector<std::string>& joint_names,
                               double following_error_max, const ThermalAssumptions& assumptions) {
  const std::string fn = "safety_config_for";
  if (!(following_error_max > 0.0))
    throw InvalidArgument(fn + ": following_error_max must be > 0 (rad), found " +
                          num(following_error_max));
  std::vector<std::string> names = joint_names;
  if (names.empty())
    for (int j : model.position_joints()) names.push_back(model.joint(j).name);
  SafetyConfig config;
  config.joints.reserve(names.size());
  for (const std::string& name : names) {
    const Joint& joint = model.joint(model.joint_index(name));
    const std::string ctx = fn + ": joint '" + name + "'";
    if (!joint.is_movable() || joint.is_mimic())
      throw InvalidArgument(ctx + " is " + (joint.is_mimic() ? "a mimic joint" : "fixed") +
                            "; only independent joints are driven by a servo");
    const ServoJoint* servo = servos.find(name);
    if (!servo)
      throw InvalidArgument(ctx + ": the servo table" +
                            (servos.source_file.empty() ? "" : " " + servos.source_file) +
                            " has no entry for it");
    if (!finite_positive(servo->gear_ratio))
      throw InvalidArgument(ctx + ": gear_ratio must be > 0, found " + num(servo->gear_ratio));
    SafetyLimits limits;
    limits.name = name;
    limits.position_min = joint.limits.lower;
    limits.position_max = joint.limits.upper;
    // Joint torque = ratio · servo torque, so joint speed = servo speed / ratio.
    limits.velocity_max = joint.limits.velocity > 0.0
                              ? joint.limits.velocity
                              : servo->servo.no_load_speed / servo->gear_ratio;
    if (!(limits.velocity_max > 0.0))
      throw InvalidArgument(ctx +
                            ": no velocity limit in the model and no no-load speed for "
                            "servo class '" +
                            servo->servo.name + "'");
    limits.following_error_max = following_error_max;
    try {
      limits.thermal = thermal_params_for(servo->servo, assumptions);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(ctx + ": " + e.what());
    }
    limits.thermal.stall_torque = servo->joint_stall_torque();
    config.joints.push_back(std::move(limits));
  }
  return config;
}

// --- SafetyMonitor --------------------------------------------------------------------------

SafetyMonitor::SafetyMonitor(SafetyConfig config) : config_(std::move(config)) {
  const std::string fn = "SafetyMonitor";
  if (config_.joints.empty()) throw InvalidArgument(fn + ": the config has no joints");
  if (!(std::isfinite(config_.following_error_time_s) && config_.following_error_time_s >= 0.0))
    throw InvalidArgument(fn + ": following_error_time_s must be finite and >= 0 (s), found " +
                          num(config_.following_error_time_s));
  if (!(std::isfinite(config_.position_tolerance) && config_.position_tolerance >= 0.0))
    throw InvalidArgument(fn + ": position_tolerance must be finite and >= 0 (rad), found " +
                          num(config_.position_tolerance));
  const int n = num_joints();
  thermal_.reserve(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const SafetyLimits& l = config_.joints[static_cast<size_t>(i)];
    const std::string ctx = fn + ": " + joint_label(i, l.name);
    if (std::isnan(l.position_min) || std::isnan(l.position_max) || l.position_min == kInf ||
        l.position_max == -kInf || l.position_min > l.position_max)
      throw InvalidArgument(ctx + ": position_min " + num(l.position_min) +
                            " rad and position_max " + num(l.position_max) +
                            " rad do not bound a range (expected position_min <= position_max, "
                            "-inf/+inf for none)");
    if (!(l.velocity_max > 0.0))
      throw InvalidArgument(ctx + ": velocity_max must be > 0 (rad/s, +inf for none), found " +
                            num(l.velocity_max));
    if (!(l.following_error_max > 0.0))
      throw InvalidArgument(ctx + ": following_error_max must be > 0 (rad, +inf for none), found " +
                            num(l.following_error_max));
    validate(l.thermal, ctx + ": thermal");
    thermal_.emplace_back(l.thermal);
  }
  temperatures_c_.resize(static_cast<size_t>(n));
  following_time_s_.assign(static_cast<size_t>(n), 0.0);
  following_seen_.assign(static_cast<size_t>(n), 0);
  for (int i = 0; i < n; ++i)
    temperatures_c_[static_cast<size_t>(i)] = thermal_[static_cast<size_t>(i)].temperature();
  refresh_state();
}

const ThermalModel& SafetyMonitor::thermal(int joint) const {
  if (joint < 0 || joint >= num_joints())
    throw InvalidArgument("SafetyMonitor::thermal: joint index " + std::to_string(joint) +
                          " is outside [0, " + std::to_string(num_joints()) + ")");
  return thermal_[static_cast<size_t>(joint)];
}

void SafetyMonitor::reset_temperature(int joint, double temperature_c) {
  if (joint < 0 || joint >= num_joints())
    throw InvalidArgument("SafetyMonitor::reset_temperature: joint index " + std::to_string(joint) +
                          " is outside [0, " + std::to_string(num_joints()) + ")");
  thermal_[static_cast<size_t>(joint)].reset(temperature_c);
  temperatures_c_[static_cast<size_t>(joint)] = temperature_c;
  refresh_state();
}

void SafetyMonitor::clear() {
  faults_ = 0;
  first_fault_ = Fault::kNone;
  first_fault_joint_ = -1;
  reason_[0] = '\0';
  std::fill(following_time_s_.begin(), following_time_s_.end(), 0.0);
  std::fill(following_seen_.begin(), following_seen_.end(), 0);
  refresh_state();
}

SafetyStatus SafetyMonitor::status() const {
  SafetyStatus s;
  s.state = state_;
  s.faults = faults_;
  s.first_fault = first_fault_;
  s.first_fault_joint = first_fault_joint_;
  s.reason = reason_.data();
  s.speed_scale = faults_ != 0 ? 0.0 : speed_scale_;
  s.temperatures_c = temperatures_c_;
  return s;
}

void SafetyMonitor::trip(Fault fault, int joint, const char* format, double a, double b, double c,
                         double d) {
  faults_ |= bit(fault);
  if (first_fault_ != Fault::kNone) return;
  first_fault_ = fault;
  first_fault_joint_ = joint;
  // snprintf into the fixed buffer: the reason is formed once, when the first fault trips, and
  // never allocates.
  char* out = reason_.data();
  const size_t size = reason_.size();
  int used = 0;
  if (joint >= 0) {
    const std::string& name = config_.joints[static_cast<size_t>(joint)].name;
    used = name.empty() ? std::snprintf(out, size, "%s: joint %d: ", to_string(fault), joint)
                        : std::snprintf(out, size, "%s: joint %d ('%s'): ", to_string(fault), joint,
                                        name.c_str());
  } else {
    used = std::snprintf(out, size, "%s: ", to_string(fault));
  }
  if (used < 0 || static_cast<size_t>(used) >= size) return;
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
  std::snprintf(out + used, size - static_cast<size_t>(used), format, a, b, c, d);
#pragma GCC diagnostic pop
}

void SafetyMonitor::refresh_state() {
  double scale = 1.0;
  for (const ThermalModel& m : thermal_) scale = std::min(scale, m.derate_factor());
  speed_scale_ = scale;
  state_ = faults_ != 0  ? SafetyState::kStopped
           : scale < 1.0 ? SafetyState::kDerating
                         : SafetyState::kOk;
}

SafetyStatus SafetyMonitor::update(const Eigen::Ref<const VecX>& q_ref,
                                   const Eigen::Ref<const VecX>& q_meas,
                                   const Eigen::Ref<const VecX>& qd_meas,
                                   const Eigen::Ref<const VecX>& torque, double dt_s) {
  return update(q_ref, q_ref, q_meas, qd_meas, torque, dt_s);
}

SafetyStatus SafetyMonitor::update(const Eigen::Ref<const VecX>& q_ref,
                                   const Eigen::Ref<const VecX>& q_ref_at_reading,
                                   const Eigen::Ref<const VecX>& q_meas,
                                   const Eigen::Ref<const VecX>& qd_meas,
                                   const Eigen::Ref<const VecX>& torque, double dt_s) {
  const int n = num_joints();
  const auto check_size = [n](const Eigen::Ref<const VecX>& v, const char* what) {
    if (v.size() != n)
      throw InvalidArgument(std::string("SafetyMonitor::update: ") + what + " has " +
                            std::to_string(v.size()) + " entries, expected " + std::to_string(n) +
                            " (one per joint)");
  };
  check_size(q_ref, "q_ref");
  check_size(q_ref_at_reading, "q_ref_at_reading");
  check_size(q_meas, "q_meas");
  check_size(qd_meas, "qd_meas");
  check_size(torque, "torque");

  if (!(std::isfinite(dt_s) && dt_s > 0.0)) {
    trip(Fault::kNonFiniteInput, -1, "dt_s = %g s, expected finite and > 0", dt_s);
    refresh_state();
    return status();
  }
  const double tol = config_.position_tolerance;
  // Floating-point sums of dt may land a hair below the persistence time they should equal.
  const double persist = config_.following_error_time_s - 1e-9 * dt_s;
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<size_t>(i);
    const SafetyLimits& l = config_.joints[k];
    const double qr = q_ref[i], qa = q_ref_at_reading[i], qm = q_meas[i], qd = qd_meas[i],
                 tau = torque[i];
    if (!(std::isfinite(qr) && std::isfinite(qm) && std::isfinite(qd) && std::isfinite(tau))) {
      trip(Fault::kNonFiniteInput, i,
           "non-finite input: q_ref = %g rad, q_meas = %g rad, qd_meas = %g rad/s, torque = %g N·m",
           qr, qm, qd, tau);
      continue;
    }
    if (!std::isfinite(qa)) {
      trip(Fault::kNonFiniteInput, i, "non-finite input: q_ref at the reading = %g rad", qa);
      continue;
    }
    ThermalModel& thermal = thermal_[k];
    thermal.step(tau, dt_s);
    temperatures_c_[k] = thermal.temperature();

    if (qm < l.position_min - tol)
      trip(Fault::kPositionLimit, i,
           "measured position %g rad is below position_min %g rad by more than %g rad", qm,
           l.position_min, tol);
    else if (qm > l.position_max + tol)
      trip(Fault::kPositionLimit, i,
           "measured position %g rad is above position_max %g rad by more than %g rad", qm,
           l.position_max, tol);
    if (qr < l.position_min - tol)
      trip(Fault::kPositionLimit, i,
           "reference position %g rad is below position_min %g rad by more than %g rad", qr,
           l.position_min, tol);
    else if (qr > l.position_max + tol)
      trip(Fault::kPositionLimit, i,
           "reference position %g rad is above position_max %g rad by more than %g rad", qr,
           l.position_max, tol);

    if (std::abs(qd) > l.velocity_max)
      trip(Fault::kVelocityLimit, i, "measured speed %g rad/s is above velocity_max %g rad/s",
           std::abs(qd), l.velocity_max);

    const double error = std::abs(qa - qm);
    if (error > l.following_error_max) {
      if (following_seen_[k])
        following_time_s_[k] += dt_s;
      else
        following_seen_[k] = 1;
      if (following_time_s_[k] >= persist)
        trip(Fault::kFollowingError, i,
             "|q_ref - q_meas| = %g rad has been above following_error_max %g rad for %g s", error,
             l.following_error_max, following_time_s_[k]);
    } else {
      following_seen_[k] = 0;
      following_time_s_[k] = 0.0;
    }

    if (thermal.temperature() >= l.thermal.derate_stop_c)
      trip(Fault::kOverTemperature, i,
           "modelled servo temperature %g °C reached derate_stop_c %g °C", thermal.temperature(),
           l.thermal.derate_stop_c);
  }
  refresh_state();
  return status();
}

}  // namespace armkit
