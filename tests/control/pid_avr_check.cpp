// Firmware check: the PID core and the fixed-point type compile and link for an ATmega2560 with
// avr-gcc 5.4 as C++14, with avr-libc only (no C++ standard library). Built by the CTest test
// firmware.pid_avr_build; never part of the host build. The static_asserts run the controller in
// the target compiler's constant evaluator (AVR: 16-bit int, 32-bit double).

// pid.hpp first on purpose: Fixed's multiply_accumulate, declared later, must still be chosen.
#include "armkit/control/pid.hpp"

#include "armkit/control/fixed_point.hpp"

namespace {

using armkit::Pid;
using armkit::PidCoefficients;
using armkit::PidConfig;
using armkit::Q16;

// The coefficients are computed at compile time: no double arithmetic on the target.
constexpr PidConfig make_config() {
  PidConfig c;
  c.kp = 2.0;
  c.ki = 5.0;
  c.kd = 0.05;
  c.derivative_filter_s = 0.01;
  c.setpoint_weight = 0.8;
  c.out_min = -12.0;
  c.out_max = 12.0;
  c.dt_s = 0.001;
  c.antiwindup_gain = 50.0;
  return c;
}
static_assert(armkit::validate(make_config()) == nullptr, "the example config is valid");
constexpr PidCoefficients<Q16> kCoefficients = PidCoefficients<Q16>::from_config(make_config());
static_assert(kCoefficients.ki_dt.raw() == 328, "Ki·h = 0.005 rounds to 328 units");
static_assert(kCoefficients.out_max == Q16::from_int(12), "limits convert exactly");

// I-only, Ki·h = 66 units, e = 3 units: 200 steps sum to 0.60 of a unit, which the carried sum
// rounds to 1 and a plain rounded sum (0.003 per step) would leave at 0.
constexpr int32_t integral_after_200_steps() {
  PidConfig c;
  c.ki = 1.0;
  c.dt_s = 0.001;
  Pid<Q16> pid(c);
  pid.reset(Q16(0));
  for (int k = 0; k < 200; ++k) pid.step(Q16::from_raw(3), Q16(0));
  return pid.integral().raw();
}
static_assert(integral_after_200_steps() == 1, "the Q16 integral carries its remainder");

// Setpoint step: the first output is b·Kp·Δr (no derivative kick), 0.8·2 = 1.6 → 104858 units.
constexpr int32_t first_output_after_setpoint_step() {
  Pid<Q16> pid(kCoefficients);
  pid.reset(Q16(0));
  return pid.step(Q16(1), Q16(0)).raw();
}
static_assert(first_output_after_setpoint_step() == 104858, "no derivative kick");

volatile int32_t g_setpoint_raw = 65536;
volatile int32_t g_measurement_raw = 0;
volatile int32_t g_output_raw;

}  // namespace

int main() {
  Pid<Q16> pid(kCoefficients);
  pid.reset(Q16::from_raw(g_measurement_raw));
  Pid<float> pid_float(make_config());  // the float path converts at run time
  for (;;) {
    const Q16 u = pid.step(Q16::from_raw(g_setpoint_raw), Q16::from_raw(g_measurement_raw));
    const float uf = pid_float.step(1.0f, static_cast<float>(g_measurement_raw) / 65536.0f);
    g_output_raw = u.raw() + (pid.saturated() ? 1 : 0) + static_cast<int32_t>(uf);
  }
}
