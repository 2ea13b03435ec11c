#pragma once
/// @file
/// Servo thermal model and the joint safety monitor of the control layer.
///
/// The seed paper (docs/seed-paper.md, "thermal load") models a servo's temperature as
/// T(t) = T0 + ∫ P/C dτ. That integrator never cools, so a servo that worked for an hour would read
/// hot forever. `ThermalModel` adds the cooling path of a first-order (single-node) model:
///
///   C · dT/dt = P − (T − T_amb) / R_th,   P = I² · R_w,   I = I0 + (I_stall − I0) · |τ| / τ_stall,
///
/// and integrates it exactly for a torque held over a step, so any step length is stable. With
/// R_th = +inf it is the seed paper's integrator again.
///
/// `SafetyMonitor` runs every control tick: following error (with a persistence time), position
/// and velocity limits, over-temperature and non-finite input. Faults latch until `clear()`. Its
/// `update` allocates nothing and throws nothing once its inputs have the right size.

#include <array>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "armkit/core/types.hpp"
#include "armkit/model/robot_model.hpp"
#include "armkit/model/servo.hpp"

namespace armkit {

/// Thermal and electrical parameters of one servo. Temperatures in °C, differences in K.
struct ThermalParams {
  double capacitance = 0.0;         ///< thermal capacitance C of the lumped body (J/K), > 0
  double thermal_resistance = 0.0;  ///< body-to-ambient R_th (K/W), > 0; +inf: no cooling
  double winding_resistance = 0.0;  ///< motor winding resistance R_w (Ω), > 0
  double no_load_current = 0.0;     ///< current I0 at zero torque (A), ≥ 0
  double stall_current = 0.0;       ///< current I_stall at stall torque (A), ≥ no_load_current
  /// Torque τ_stall at which the current reaches stall_current (N·m), > 0. Measured where the
  /// torque passed to `ThermalModel::step` is measured (the joint, for `safety_config_for`).
  double stall_torque = 0.0;
  double ambient_c = 25.0;       ///< ambient temperature T_amb (°C)
  double derate_start_c = 60.0;  ///< temperature where the speed derating begins (°C)
  double derate_stop_c = 80.0;   ///< temperature where the servo must be stopped (°C), > start
};

/// The assumptions `thermal_params_for` turns datasheet values into thermal parameters with. The
/// servo datasheets publish no thermal data; each default says where its value comes from.
struct ThermalAssumptions {
  /// Mean specific heat of the servo body (J/(kg·K)). ≈ 750 is a mass-weighted mix of textbook
  /// values for its materials: aluminium case ≈ 900, steel gears and copper windings ≈ 400–500,
  /// plastic covers ≈ 1200–1700.
  double specific_heat = 750.0;
  /// Share of the servo mass that follows the motor's temperature (dimensionless, (0, 1]). 0.5:
  /// the motor and the aluminium case around it; the gear train, horn, board and covers lag
  /// behind. Counting less mass makes the model heat faster, which is the safe side.
  double thermal_mass_fraction = 0.5;
  /// Heat transfer coefficient from the body surface to still air (W/(m²·K)). 10 is the low end
  /// of natural convection plus radiation for a small body at room temperature (convection
  /// ≈ 5–10, radiation ≈ 5): less cooling than in moving air or through a metal bracket.
  double heat_transfer_coefficient = 10.0;
  /// Mean density of the servo body (kg/m³), for its surface area from its mass: the servos of
  /// mega6 weigh ≈ 1850 kg/m³ of their outer box (DS3225MG: 60 g in the 40 × 20 × 40.5 mm its
  /// listings give). The area is taken as that of a cube of the same volume, A = 6 · (m / ρ)^(2/3),
  /// which is less than the area of the real, flatter box (≈ 6 % less for the DS3225MG): again less
  /// cooling.
  double density = 1850.0;
  /// No-load current as a share of the stall current (dimensionless). 0.1 is typical of small
  /// brushed DC motors (5–15 %); the servos' sheets give none. It heats the model at rest too,
  /// which a holding servo does but an idle one does not: the safe side.
  double no_load_current_fraction = 0.1;
  double ambient_c = 25.0;  ///< ambient temperature (°C): a laboratory
  /// Body temperature where derating begins (°C): 20 K before the stop.
  double derate_start_c = 60.0;
  /// Body temperature where the servo is stopped (°C). 80 is the usual limit of servos that
  /// protect themselves (for example the default temperature limit of ROBOTIS Dynamixel X servos)
  /// and below the 85 °C rating of industrial-grade electronics on the servo's board.
  double derate_stop_c = 80.0;
};

/// Thermal parameters of a servo class from its datasheet values and `assumptions`:
/// R_w = voltage / stall_current, I0 = no_load_current_fraction · stall_current,
/// C = mass · thermal_mass_fraction · specific_heat, R_th = 1 / (h · 6 · (mass / density)^(2/3)).
/// The stall torque is the servo's (scale it by a gear ratio for the joint side).
/// With the default assumptions (25 °C ambient): DS3225MG (6.8 V, 2.3 A, 60 g): R_w = 2.957 Ω,
/// C = 22.5 J/K, R_th = 16.39 K/W, τ = 369 s, stopped at 80 °C after 89 s of stall; DS51150
/// (10 V, 7.4 A, 175 g): R_w = 1.351 Ω, C = 65.6 J/K, R_th = 8.03 K/W, τ = 527 s, 51 s of stall.
/// The model is one lumped body: it tracks the motor-and-case temperature, not the winding hot
/// spot, which a stall heats within seconds. It guards against sustained overload; short stalls
/// must be bounded by a current or torque limit elsewhere.
/// @throws InvalidArgument naming the class when its stall current, voltage, stall torque or mass
/// is not finite and > 0, or when an assumption is out of range.
ThermalParams thermal_params_for(const ServoClass& servo,
                                 const ThermalAssumptions& assumptions = {});

/// Checks thermal parameters; `context` starts the message ("SafetyMonitor: joint 2").
/// @throws InvalidArgument saying which field is wrong and its value.
void validate(const ThermalParams& params, const std::string& context);

/// First-order thermal model of one servo. Cheap to copy; `step` allocates nothing.
class ThermalModel {
 public:
  /// Starts at the ambient temperature. @throws InvalidArgument (see `validate`).
  explicit ThermalModel(const ThermalParams& params);

  /// Advances the temperature by `dt_s` (s, ≥ 0) with `torque_nm` (N·m) held over the step, by the
  /// exact solution T ← T_ss + (T − T_ss) · e^(−dt / (R_th · C)). Non-finite or negative input
  /// leaves the temperature unchanged (the monitor reports such input as a fault).
  void step(double torque_nm, double dt_s);

  /// Current temperature (°C).
  [[nodiscard]] double temperature() const { return temperature_c_; }
  /// Sets the temperature (°C), e.g. from a sensor or at power-up. @throws InvalidArgument if not
  /// finite.
  void reset(double temperature_c);
  /// Sets the temperature back to ambient.
  void reset() { temperature_c_ = params_.ambient_c; }

  /// Speed scale for the current temperature: 1 at or below derate_start_c, falling linearly to 0
  /// at derate_stop_c and 0 above (dimensionless).
  [[nodiscard]] double derate_factor() const { return derate_factor(temperature_c_); }
  /// The same for a given temperature (°C).
  [[nodiscard]] double derate_factor(double temperature_c) const;

  /// Current (A) drawn at `torque_nm` (N·m): I0 + (I_stall − I0) · |τ| / τ_stall, at most I_stall
  /// (beyond the stall torque the motor is stalled and draws the stall current).
  [[nodiscard]] double current(double torque_nm) const;
  /// Heat (W) dissipated in the winding at `torque_nm` (N·m): I² · R_w.
  [[nodiscard]] double power(double torque_nm) const;
  /// Temperature (°C) the servo settles at when `torque_nm` (N·m) is held: T_amb + P · R_th;
  /// without cooling +inf when P > 0 (the current temperature when P = 0).
  [[nodiscard]] double steady_state_temperature(double torque_nm) const;
  /// Time (s) from now until the temperature reaches `temperature_c` (°C) with `torque_nm` (N·m)
  /// held: 0 if it is there already, +inf if it never gets there (beyond the steady state, or on
  /// the other side of the current temperature from the steady state).
  [[nodiscard]] double time_to_reach(double temperature_c, double torque_nm) const;
  /// Thermal time constant R_th · C (s); +inf without cooling.
  [[nodiscard]] double time_constant() const;

  [[nodiscard]] const ThermalParams& params() const { return params_; }

 private:
  ThermalParams params_;
  double temperature_c_ = 0.0;
};

/// Limits of one joint for the safety monitor (rad, rad/s for revolute joints).
struct SafetyLimits {
  std::string name;  ///< joint name, used in messages ("" allowed)
  double position_min = -std::numeric_limits<double>::infinity();  ///< rad; -inf: none
  double position_max = std::numeric_limits<double>::infinity();   ///< rad; +inf: none
  double velocity_max = 0.0;  ///< largest |q̇| measured (rad/s), > 0 (+inf: none); must be set
  /// Largest |q_ref − q_meas| (rad) before the following-error timer runs, > 0. Default 5°.
  double following_error_max = 5.0 * std::numbers::pi / 180.0;
  ThermalParams thermal;  ///< the servo driving the joint; must be set
};

/// Configuration of a `SafetyMonitor`: one `SafetyLimits` per joint, in the order of the vectors
/// passed to `update`.
struct SafetyConfig {
  std::vector<SafetyLimits> joints;
  /// How long (s, ≥ 0) a following error must persist, measured from the first tick that sees it,
  /// before it is a fault.
  double following_error_time_s = 0.05;
  /// Slack beyond the position limits before a position fault (rad, ≥ 0): a few counts of pot
  /// noise and the gear backlash (mega6: 3.7 mrad per count, 3.5–5 mrad backlash).
  double position_tolerance = 0.02;
};

/// Joint safety settings from a robot model and its servo table, one entry per joint named in
/// `joint_names` (empty: every position joint of the model, in configuration order). Position
/// and velocity limits come from the model (a velocity of 0, "not given", becomes the servo's
/// no-load speed at the joint); thermal parameters from `thermal_params_for` with the stall
/// torque taken at the joint (servo stall torque · gear ratio).
/// @throws InvalidArgument when a name is not a joint of the model, a joint is fixed or a mimic,
/// the table has no servo for it, or its servo class lacks the data (see `thermal_params_for`).
SafetyConfig safety_config_for(const RobotModel& model, const ServoTable& servos,
                               const std::vector<std::string>& joint_names = {},
                               double following_error_max = 5.0 * std::numbers::pi / 180.0,
                               const ThermalAssumptions& assumptions = {});

/// What the monitor lets the executor do.
enum class SafetyState {
  kOk,        ///< run at full speed
  kDerating,  ///< a servo is warm: scale the trajectory's speed by `speed_scale`
  kStopped,   ///< a fault is latched: stop
};

/// One fault kind; each is a bit of `SafetyStatus::faults`.
enum class Fault : std::uint32_t {
  kNone = 0,
  kFollowingError = 1u << 0,   ///< |q_ref − q_meas| above the limit for the persistence time
  kPositionLimit = 1u << 1,    ///< q_meas or q_ref beyond a position limit plus the tolerance
  kVelocityLimit = 1u << 2,    ///< |q̇_meas| above the velocity limit
  kOverTemperature = 1u << 3,  ///< a modelled servo temperature reached derate_stop_c
  kNonFiniteInput = 1u << 4,   ///< NaN or inf among the inputs, or dt not finite and > 0
};

/// Bit set of `Fault`s.
using FaultMask = std::uint32_t;

/// The bit of a fault.
constexpr FaultMask bit(Fault fault) {
  return static_cast<FaultMask>(fault);
}

/// Name of a fault ("following_error", "position_limit", "velocity_limit", "over_temperature",
/// "non_finite_input", "none").
const char* to_string(Fault fault);
/// Name of a state ("ok", "derating", "stopped").
const char* to_string(SafetyState state);

/// Result of one `SafetyMonitor::update`. Trivially copyable: `reason` and `temperatures_c` view
/// the monitor's storage, valid while the monitor lives (the temperatures change with each update,
/// the reason with `clear`).
struct SafetyStatus {
  SafetyState state = SafetyState::kOk;
  FaultMask faults = 0;              ///< every fault latched since the last `clear`
  Fault first_fault = Fault::kNone;  ///< the fault that tripped first since the last `clear`
  int first_fault_joint = -1;        ///< its joint index; -1 if none or not joint-specific
  const char* reason = "";           ///< human-readable account of the first fault ("" if none)
  /// Speed scale for the executor (dimensionless, [0, 1]): the smallest thermal derate factor,
  /// 0 when stopped.
  double speed_scale = 1.0;
  std::span<const double> temperatures_c;  ///< modelled servo temperature per joint (°C)

  /// True when `fault` is latched.
  [[nodiscard]] bool has(Fault fault) const { return (faults & bit(fault)) != 0; }
  /// Temperature of joint `i` (°C). Unchecked index.
  [[nodiscard]] double temperature_c(int i) const { return temperatures_c[static_cast<size_t>(i)]; }
};

/// Per-tick safety checks of a joint set. Not thread-safe: one monitor per control loop.
class SafetyMonitor {
 public:
  /// @throws InvalidArgument naming the joint index (and name) and the field when the config has
  /// no joints, a position_min above position_max or NaN, a velocity or following-error limit not
  /// > 0, invalid thermal parameters, or a negative or non-finite time or tolerance.
  explicit SafetyMonitor(SafetyConfig config);

  /// One control tick: integrates the thermal models with `torque` over `dt_s`, then checks every
  /// joint. Vectors have one entry per joint: q_ref and q_meas (rad), qd_meas (rad/s; filter it
  /// first, a noisy derivative trips the velocity limit), torque (N·m, at the joint). A joint with
  /// non-finite input is not checked further and its temperature is held. Allocates nothing when
  /// the arguments are `VecX` (an expression bound to `Eigen::Ref` is evaluated into a temporary).
  /// @throws InvalidArgument when a vector's size is not `num_joints()` (a wiring bug).
  SafetyStatus update(const Eigen::Ref<const VecX>& q_ref, const Eigen::Ref<const VecX>& q_meas,
                      const Eigen::Ref<const VecX>& qd_meas, const Eigen::Ref<const VecX>& torque,
                      double dt_s);
  /// The same for a reading taken before the tick (telemetry that waited and travelled): the
  /// following error compares q_meas with `q_ref_at_reading`, the reference of the moment the
  /// reading was taken; the reference's limits are checked on `q_ref`, the one of this tick.
  SafetyStatus update(const Eigen::Ref<const VecX>& q_ref,
                      const Eigen::Ref<const VecX>& q_ref_at_reading,
                      const Eigen::Ref<const VecX>& q_meas, const Eigen::Ref<const VecX>& qd_meas,
                      const Eigen::Ref<const VecX>& torque, double dt_s);

  /// The status of the last update (or of construction or `clear`).
  [[nodiscard]] SafetyStatus status() const;
  /// Unlatches every fault and restarts the following-error timers. Temperatures are kept; a
  /// condition still present trips again at the next update.
  void clear();
  /// Sets the modelled temperature of a joint (°C), e.g. from a sensor.
  /// @throws InvalidArgument for a bad index or a non-finite temperature.
  void reset_temperature(int joint, double temperature_c);

  [[nodiscard]] int num_joints() const { return static_cast<int>(config_.joints.size()); }
  [[nodiscard]] const SafetyConfig& config() const { return config_; }
  [[nodiscard]] const ThermalModel& thermal(int joint) const;
  /// Modelled temperature per joint (°C).
  [[nodiscard]] std::span<const double> temperatures_c() const { return temperatures_c_; }

 private:
  /// Latches `fault`; the first fault since `clear` also records `joint` and formats the reason
  /// from `format` (printf, up to four doubles) into `reason_`, without allocating.
  void trip(Fault fault, int joint, const char* format, double a = 0.0, double b = 0.0,
            double c = 0.0, double d = 0.0);
  /// Recomputes the state and speed scale from the faults and temperatures.
  void refresh_state();

  SafetyConfig config_;
  std::vector<ThermalModel> thermal_;
  std::vector<double> temperatures_c_;
  std::vector<double> following_time_s_;  ///< how long each joint's error has been seen (s)
  std::vector<char> following_seen_;      ///< 1 while a joint's error is above its limit
  FaultMask faults_ = 0;
  Fault first_fault_ = Fault::kNone;
  int first_fault_joint_ = -1;
  double speed_scale_ = 1.0;
  SafetyState state_ = SafetyState::kOk;
  std::array<char, 256> reason_{};
};

}  // namespace armkit
