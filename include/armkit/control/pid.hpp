#pragma once
/// @file
/// The PID core of the control layer: u = Kp·(b·r − y) + Ki·∫(r − y)dt − Kd·ẏ_filtered + u_ff,
/// clamped to the output limits, with anti-windup.
///
/// Header-only and firmware-portable: it includes only <stdint.h> and compiles as C++14 without a
/// C++ standard library (avr-gcc 5.4, ATmega2560; tests/control/pid_avr_check.cpp proves it), so
/// there is no heap, no exception, no virtual and no STL here. The number type T is double, float
/// or armkit::Fixed<N> (fixed_point.hpp); the coefficients are computed once in double
/// (32-bit on AVR) and converted to T, so the step does only T's + − *, comparisons and
/// multiply_accumulate (for Fixed, exact running sums with the remainder carried).
///
/// Discretisation, for the control period h = dt_s (the step is called every h seconds):
///   P_k = b·Kp·r_k − Kp·y_k
///   D_k = a·D_{k−1} − Kd·(1 − a)/h·(y_k − y_{k−1}),  a = e^(−h/Tf)  (a = 0 when Tf = 0)
///   v_k = P_k + I_k + D_k + ff_k,  u_k = clamp(v_k, out_min, out_max)
///   I_{k+1} = clamp(I_k + Ki·h·(r_k − y_k) + Kt·h·(u_k − v_k), −integral_limit, integral_limit)
/// with back-calculation (Kt > 0); with conditional integration (Kt = 0) the term Kt·h·(u_k − v_k)
/// is absent and I_{k+1} = I_k while v_k is beyond a limit and the error pushes it further out.
/// The derivative acts on the measurement only, so a setpoint step gives no derivative kick. The
/// filter is exact for a measurement that is piecewise linear between samples: a ramp of slope s
/// gives D_k = −Kd·s·(1 − e^(−k·h/Tf)), the continuous filter's response sampled.

#include <stdint.h>

namespace armkit {

namespace detail {
// <limits> and <cmath> are not available on AVR: the compiler's own constants (GCC and Clang
// built-ins) and a short series.
constexpr double kInfinity = __builtin_huge_val();
constexpr double kDoubleMax = __DBL_MAX__;

// False for ±infinity and NaN.
constexpr bool is_finite(double x) {
  return x >= -kDoubleMax && x <= kDoubleMax;
}

// e^(−x) for x >= 0, within a few ulp: e^(−x) = 2^(−n)·e^(−r) with x = n·ln 2 + r, r in [0, ln 2)
// (ln 2 split in two so that n·ln2_hi is exact), then the Taylor series of e^(−r).
constexpr double exp_neg(double x) {
  if (!(x < 700.0)) return 0.0;  // below 1e-304: 0 for a filter pole
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kInvLn2 = 1.44269504088896338700e+00;
  const int n = static_cast<int>(x * kInvLn2);
  const double r = (x - n * kLn2Hi) - n * kLn2Lo;
  double sum = 1.0;
  double term = 1.0;
  for (int i = 1; i <= 20; ++i) {  // |r| < 0.7: the 21st term is below 1e-22
    term *= -r / i;
    sum += term;
  }
  for (int i = 0; i < n; ++i) sum *= 0.5;
  return sum;
}

// 1 − e^(−x) for x >= 0 without the cancellation of 1 − exp_neg(x) for small x.
constexpr double one_minus_exp_neg(double x) {
  if (x >= 0.5) return 1.0 - exp_neg(x);
  double sum = x;
  double term = x;
  for (int i = 2; i <= 20; ++i) {  // x < 0.5: the 21st term is below 1e-25
    term *= -x / i;
    sum += term;
  }
  return sum;
}

template <class T>
constexpr T clamp(T v, T lo, T hi) {
  return v < lo ? lo : (hi < v ? hi : v);
}
}  // namespace detail

/// PID settings: plain doubles in SI units (the measurement's unit is written [y], the output's
/// [u]). Check with validate() before use.
struct PidConfig {
  /// Proportional gain Kp ([u]/[y]).
  double kp = 0.0;
  /// Integral gain Ki ([u]/([y]·s); 1/s when [u] = [y]).
  double ki = 0.0;
  /// Derivative gain Kd ([u]·s/[y]; s when [u] = [y]).
  double kd = 0.0;
  /// Time constant Tf of the first-order low-pass on the derivative (s); 0: unfiltered backward
  /// difference. A common choice is Kd/Kp/N with N in 5..20.
  double derivative_filter_s = 0.0;
  /// Setpoint weight b (dimensionless, >= 0): the proportional term acts on b·r − y. b < 1 reduces
  /// the overshoot after a setpoint step without changing the response to a disturbance.
  double setpoint_weight = 1.0;
  /// Lower output limit ([u]); −infinity: none.
  double out_min = -detail::kInfinity;
  /// Upper output limit ([u]), > out_min; +infinity: none.
  double out_max = detail::kInfinity;
  /// Clamp on the integral term's contribution |Ki·∫e dt| ([u], >= 0). Infinity (the default): no
  /// separate clamp, the integral is bounded by the anti-windup acting on the output limits only.
  double integral_limit = detail::kInfinity;
  /// Integration zone ([y], > 0): the integral only accumulates while |e| ≤ this ("integral
  /// separation"), so a large transient error (a setpoint step) does not charge it. Infinity (the
  /// default): always integrate.
  double integration_zone = detail::kInfinity;

  /// Control period h (s, > 0): the time between two step() calls. No default: it must be set.
  double dt_s = 0.0;
  /// Back-calculation gain Kt = 1/Tt (1/s, 0 <= Kt·dt_s <= 1): while saturated, the integral is
  /// driven towards the value that makes the output equal the limit with this rate. 0: conditional
  /// integration instead (the integral is frozen while the output is saturated and the error
  /// would push it further out).
  double antiwindup_gain = 0.0;
};

/// Why a PidConfig is unusable, or nullptr when it is valid. The message names the field, says
/// what is expected; it is a string literal (static storage).
constexpr const char* validate(const PidConfig& c) {
  if (!detail::is_finite(c.dt_s) || !(c.dt_s > 0.0)) {
    return "PidConfig: dt_s must be finite and > 0";
  }
  if (!detail::is_finite(c.kp) || c.kp < 0.0) return "PidConfig: kp must be finite and >= 0";
  if (!detail::is_finite(c.ki) || c.ki < 0.0) return "PidConfig: ki must be finite and >= 0";
  if (!detail::is_finite(c.kd) || c.kd < 0.0) return "PidConfig: kd must be finite and >= 0";
  if (!detail::is_finite(c.derivative_filter_s) || c.derivative_filter_s < 0.0) {
    return "PidConfig: derivative_filter_s must be finite and >= 0";
  }
  if (!detail::is_finite(c.setpoint_weight) || c.setpoint_weight < 0.0) {
    return "PidConfig: setpoint_weight must be finite and >= 0";
  }
  if (!(c.out_min < c.out_max)) return "PidConfig: out_min must be < out_max (and neither NaN)";
  if (!(c.integral_limit >= 0.0)) return "PidConfig: integral_limit must be >= 0 (infinity: none)";
  if (!(c.integration_zone > 0.0))
    return "PidConfig: integration_zone must be > 0 (infinity: none)";
  if (!detail::is_finite(c.antiwindup_gain) || c.antiwindup_gain < 0.0 ||
      c.antiwindup_gain * c.dt_s > 1.0) {
    return "PidConfig: antiwindup_gain must be >= 0 and at most 1/dt_s";
  }
  return nullptr;
}

/// Converts a coefficient computed in double to the number type T. Works for float, double and
/// Fixed<N> (explicit constructor from double, rounding to nearest, saturating); specialise it for
/// another number type.
template <class T>
constexpr T from_double(double v) {
  return static_cast<T>(v);
}

/// acc + k·x, the PID's running sums (integral, derivative filter). This generic version rounds as
/// T does and leaves carry alone (0); Fixed<N> overloads it (fixed_point.hpp, found by argument-
/// dependent lookup) to carry the bits below one unit into the next call, so that the integral
/// of small errors is not lost: without it a Q16 integral ignores every |e| < 1/(2·Ki·h) units.
template <class T>
constexpr T multiply_accumulate(T acc, T k, T x, T& /*carry*/) {
  return acc + k * x;
}

/// Everything Pid<T>::step multiplies by or compares with, precomputed in double and converted to T
/// (see the discretisation in the file comment). Units: [u] output, [y] measurement.
template <typename T>
struct PidCoefficients {
  /// Kp ([u]/[y]), multiplies the measurement.
  T kp{};
  /// b·Kp ([u]/[y]), multiplies the setpoint.
  T b_kp{};
  /// Ki·h ([u]/[y]), multiplies the error once per step.
  T ki_dt{};
  /// The derivative filter's pole a = e^(−h/Tf) (dimensionless, in [0, 1)).
  T d_pole{};
  /// Kd·(1 − a)/h ([u]/[y]), multiplies the measurement's change over one step.
  T d_gain{};
  /// Kt·h (dimensionless, in [0, 1]), multiplies u − v in back-calculation.
  T kt_dt{};
  /// Output limits ([u]).
  T out_min{};
  T out_max{};
  /// Limits of the integral term ([u]): ∓integral_limit.
  T integral_min{};
  T integral_max{};
  T zone = from_double<T>(detail::kInfinity);  ///< integration zone ([y]); default: everywhere
  /// Back-calculation (antiwindup_gain > 0) rather than conditional integration.
  bool back_calculation = false;

  /// The coefficients of config, computed in double and converted with from_double<T>. For an
  /// invalid config (validate(config) != nullptr) the all-zero coefficients: a controller whose
  /// output is always 0. For Fixed, check that small products such as ki_dt did not round to 0
  /// and large ones did not saturate.
  static constexpr PidCoefficients from_config(const PidConfig& config) {
    PidCoefficients k{};
    if (validate(config) != nullptr) return k;
    const double h = config.dt_s;
    const double tf = config.derivative_filter_s;
    const double pole = tf > 0.0 ? detail::exp_neg(h / tf) : 0.0;
    const double one_minus_pole = tf > 0.0 ? detail::one_minus_exp_neg(h / tf) : 1.0;
    k.kp = from_double<T>(config.kp);
    k.b_kp = from_double<T>(config.setpoint_weight * config.kp);
    k.ki_dt = from_double<T>(config.ki * h);
    k.d_pole = from_double<T>(pole);
    k.d_gain = from_double<T>(config.kd * one_minus_pole / h);
    k.kt_dt = from_double<T>(config.antiwindup_gain * h);
    k.out_min = from_double<T>(config.out_min);
    k.out_max = from_double<T>(config.out_max);
    k.integral_min = from_double<T>(-config.integral_limit);
    k.integral_max = from_double<T>(config.integral_limit);
    k.zone = from_double<T>(config.integration_zone);
    k.back_calculation = config.antiwindup_gain > 0.0;
    return k;
  }
};

/// A discrete PID controller with derivative filter, setpoint weighting, output limits,
/// feedforward and anti-windup (see the file comment for the equations). One object per loop;
/// step() is O(1), allocates nothing and throws nothing. Not thread-safe: one caller at a time.
/// Everything is constexpr, so a response can be checked at compile time (on the target's
/// compiler).
template <typename T>
class Pid {
 public:
  /// A controller with zero coefficients: it outputs 0 until given coefficients.
  constexpr Pid() = default;
  /// A controller with the given coefficients, state zero.
  explicit constexpr Pid(const PidCoefficients<T>& coefficients) : coefficients_(coefficients) {}
  /// As Pid(PidCoefficients<T>::from_config(config)); validate(config) first.
  explicit constexpr Pid(const PidConfig& config)
      : coefficients_(PidCoefficients<T>::from_config(config)) {}

  /// Restarts from a measurement ([y]) with the given integral term ([u], clamped to the integral
  /// limits): the next step has no derivative kick. For a bumpless switch from manual output u_m,
  /// pass integral = u_m − (b·Kp·r − Kp·y) − feedforward.
  constexpr void reset(T measurement, T integral = T(0)) {
    integral_ = integral;
    integral_carry_ = T(0);
    clamp_integral();
    derivative_ = T(0);
    derivative_carry_ = T(0);
    previous_measurement_ = measurement;
    last_output_ = T(0);
    has_previous_ = true;
    saturated_ = false;
  }

  /// One control period: the output ([u]) for setpoint and measurement ([y]) and feedforward ([u],
  /// added before the limits and not integrated). The first step after construction, like the
  /// first after reset(), has no derivative kick. A NaN input (double, float) gives a NaN output
  /// and state until reset().
  constexpr T step(T setpoint, T measurement, T feedforward = T(0)) {
    const PidCoefficients<T>& c = coefficients_;
    if (!has_previous_) {
      previous_measurement_ = measurement;
      has_previous_ = true;
    }
    const T error = setpoint - measurement;
    const T proportional = c.b_kp * setpoint - c.kp * measurement;
    // D_k = a·D_{k−1} + Kd·(1 − a)/h·(y_{k−1} − y_k), both products summed with one carry.
    // Without a derivative (a = 0 and Kd = 0) a zero D stays 0 with a zero carry: skipped, which
    // saves two multiply-accumulates per step on a microcontroller. (A NaN measurement then
    // leaves derivative() at 0; the output and integral are NaN all the same.)
    if (c.d_pole != T(0) || c.d_gain != T(0) || derivative_ != T(0) || derivative_carry_ != T(0)) {
      const T decayed = multiply_accumulate(T(0), c.d_pole, derivative_, derivative_carry_);
      derivative_ = multiply_accumulate(decayed, c.d_gain, previous_measurement_ - measurement,
                                        derivative_carry_);
    }
    previous_measurement_ = measurement;
    const T unclamped = proportional + integral_ + derivative_ + feedforward;
    const T output = detail::clamp(unclamped, c.out_min, c.out_max);
    saturated_ = unclamped < c.out_min || c.out_max < unclamped;
    // The integral used by this step was accumulated up to the previous one (forward Euler).
    // Ki·h >= 0, so the increment has the sign of the error.
    const bool in_zone = !(c.zone < error) && !(error < -c.zone);
    if (!in_zone) {
      // Outside the integration zone the integral holds.
    } else if (c.back_calculation) {
      integral_ = multiply_accumulate(integral_, c.ki_dt, error, integral_carry_);
      integral_ = multiply_accumulate(integral_, c.kt_dt, output - unclamped, integral_carry_);
    } else if (!(c.out_max < unclamped && T(0) < error) &&
               !(unclamped < c.out_min && error < T(0))) {
      integral_ = multiply_accumulate(integral_, c.ki_dt, error, integral_carry_);
    }
    clamp_integral();
    last_output_ = output;
    return output;
  }

  /// The coefficients in use.
  constexpr const PidCoefficients<T>& coefficients() const { return coefficients_; }
  /// Replaces the coefficients, keeping the state: since the integral is stored as its
  /// contribution Ki·∫e dt, a gain change does not make the output jump through the integral.
  constexpr void set_coefficients(const PidCoefficients<T>& coefficients) {
    coefficients_ = coefficients;
    clamp_integral();
  }

  /// The integral term I_{k+1}, to be used by the next step ([u]).
  constexpr T integral() const { return integral_; }
  /// The filtered derivative term D_k of the last step ([u]; −Kd·ẏ in steady state).
  constexpr T derivative() const { return derivative_; }
  /// Whether the last step's output was clamped to a limit.
  constexpr bool saturated() const { return saturated_; }
  /// The last step's output ([u]); 0 before the first step and after reset().
  constexpr T last_output() const { return last_output_; }

 private:
  constexpr void clamp_integral() {
    const T clamped =
        detail::clamp(integral_, coefficients_.integral_min, coefficients_.integral_max);
    if (clamped != integral_) {
      integral_ = clamped;
      integral_carry_ = T(0);  // the remainder belonged to the value beyond the limit
    }
  }

  PidCoefficients<T> coefficients_{};
  T integral_{};
  T integral_carry_{};  // multiply_accumulate's remainder of the integral (Fixed only)
  T derivative_{};
  T derivative_carry_{};  // and of the derivative filter
  T previous_measurement_{};
  T last_output_{};
  bool has_previous_ = false;
  bool saturated_ = false;
};

}  // namespace armkit
