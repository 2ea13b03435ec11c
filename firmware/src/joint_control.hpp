#pragma once
/// @file
/// The device's joint controllers, in the 1 kHz loop's integer form: open loop (the reference
/// straight to the servo), PID (Kd·de/dt as the host's: the measurement half on the filtered
/// measurement, never a kick, the reference half from the host's velocity) and hybrid (PID + the
/// host's feedforward + kv·velocity). Gains are set at run time (GAINS_SET,
/// kept in EEPROM: gains_store.hpp), so every product is a 16×16-bit multiply on the AVR's MUL
/// (mul_u16) with the gains converted once, in the main loop, into the loop's fixed-point forms.
/// Pure C++14 on <stdint.h>: the host tests run it (tests/firmware/joint_control_test.cpp).
///
/// Per joint and millisecond, with r the rate-limited reference, y the filtered pot angle, v the
/// host's reference velocity and ff the host's feedforward (all rad, Q16.16):
///   e = r − (y + kLagMs·v)   the pot filter's and the ADC round's lag compensated along v,
///                            as the host controller does
///   P = kp·e                 |e| saturated at 0.5 rad for the product
///   I += ki·h·e              only while |e| ≤ kIntegrationZone; |I| ≤ kIntegralLimit
///   D = −kd·dy/dt            filtered with τ = 16 ms (y is already the pot's IIR output);
///                            |D| within 0.5 rad, skipped for kd = 0
///   R = kr·v (PID), kd·v (hybrid)
///                            the reference half of Kd·de/dt, de/dt = v − dy/dt, exact (the
///                            host's plan), unfiltered
///   u = clamp(P + I + D + R, ±kCorrectionLimit)   (+ ff + kv·v in hybrid, outside the clamp)
/// As the host controller (src/control/controller.cpp, docs/control.md): the PID's reference
/// half acts on every joint (kr, default Kd 0.02 s everywhere), for a hobby servo's own loop
/// trails a moving command; the hybrid's model feedforward ff already carries that lag, so there
/// it acts only where the measurement half does (kd), and cancels the latter's braking while the
/// joint follows the reference: D + R = kd·de/dt. Every velocity term of the hybrid compensates
/// something else: kLagMs·v the pot filter's lag in the error, kd·v the measurement half's
/// braking, ff the servo's lag and torque, kv·v half the servo frame its pulse is held for.
/// The limits are the host controller's defaults (include/armkit/control/controller.hpp).

#include <stdint.h>

#include "armkit/control/constant_pid.hpp"
#include "armkit/drivers/protocol.hpp"
#include "joint_pid.hpp"

namespace armkit {
namespace firmware {

/// |PID output| limit (Q16 rad): 0.26 rad, 15°.
constexpr int32_t kCorrectionLimit = 17039;
/// |integral term| limit (Q16 rad): 0.07 rad.
constexpr int32_t kIntegralLimit = 4588;
/// Integrate only while |e| ≤ this (Q16 rad): 0.035 rad.
constexpr int32_t kIntegrationZone = 2294;
/// Lag of the filtered pot reading behind the shaft (ms): the IIR's 3.5 ms and half an ADC round.
constexpr int32_t kLagMs = 4;
/// The derivative's low-pass: d += (D − d)/2^kDerivativeShift per ms (τ ≈ 16 ms).
constexpr uint8_t kDerivativeShift = 4;

/// The gains in the loop's form (gains_to_loop).
struct LoopGains {
  uint16_t kp = 0;     ///< kp·2^16 (kp < 1)
  uint16_t ki_dt = 0;  ///< ki·1 ms·2^16: the integral's gain per millisecond
  uint16_t kd_h = 0;   ///< kd/1 ms·2^8 (Q8.8)
  uint16_t kv_ms = 0;  ///< kv in ms·2^8 (Q8.8)
  uint16_t kr_ms = 0;  ///< kr in ms·2^8 (Q8.8)
};

/// One joint's controller state.
struct JointControl {
  int32_t integral = 0;    ///< I·2^16 (Q16 rad·2^16: the integral keeps 16 more bits)
  int32_t previous = 0;    ///< y of the previous millisecond (Q16 rad)
  int16_t derivative = 0;  ///< the filtered D term (Q16 rad; |D| < 0.5 rad)
};

/// Whether GAINS_SET may set g: 0 ≤ kp < 1, 0 ≤ ki ≤ 50/s, 0 ≤ kd, kv, kr ≤ 0.1 s (Q16.16
/// each).
constexpr bool gains_valid(const proto::Gains& g) {
  return g.kp >= 0 && g.kp < 65536 && g.ki >= 0 && g.ki <= 50 * 65536 && g.kd >= 0 &&
         g.kd <= 6554 && g.kv >= 0 && g.kv <= 6554 && g.kr >= 0 && g.kr <= 6554;
}

/// g (valid) in the loop's form, rounded to nearest.
constexpr LoopGains gains_to_loop(const proto::Gains& g) {
  LoopGains l;
  l.kp = static_cast<uint16_t>(g.kp);
  l.ki_dt = static_cast<uint16_t>((g.ki + 500) / 1000);  // per ms
  l.kd_h = static_cast<uint16_t>((static_cast<int64_t>(g.kd) * 1000 + 128) >> 8);
  l.kv_ms = static_cast<uint16_t>((static_cast<int64_t>(g.kv) * 1000 + 128) >> 8);
  l.kr_ms = static_cast<uint16_t>((static_cast<int64_t>(g.kr) * 1000 + 128) >> 8);
  return l;
}

/// v (a constant) in Q16.16, rounded.
constexpr int32_t constant_q16(double v) {
  return static_cast<int32_t>(v * 65536.0 + 0.5);
}

/// The host controller's Kd (s; include/armkit/control/controller.hpp).
constexpr double kDefaultKd = 0.02;

/// The default gains of joint j: the host controller's (joint_pid_config: kp 0.3, ki 6/s), kd
/// 0.02 s on the heavy shoulder and elbow servos only (as the host's derivative_min_armature rule
/// gives for mega6), kv 10 ms (the host's preview of half a servo frame), kr 0.02 s on every
/// joint (the host PID's reference half of Kd·de/dt).
constexpr proto::Gains default_gains(uint8_t joint) {
  return proto::Gains{constant_q16(joint_pid_config(1).kp), constant_q16(joint_pid_config(1).ki),
                      (joint == 1 || joint == 2) ? constant_q16(kDefaultKd) : 0,
                      constant_q16(0.010), constant_q16(kDefaultKd)};
}

namespace control_detail {
constexpr int32_t clamp(int32_t v, int32_t lo, int32_t hi) {
  return v < lo ? lo : (v > hi ? hi : v);
}
/// a·b for a signed 16-bit a and an unsigned 16-bit b: two's complement of the MUL product.
inline int32_t mul_s16_u16(int16_t a, uint16_t b) {
  const uint16_t m =
      a < 0 ? static_cast<uint16_t>(0u - static_cast<uint16_t>(a)) : static_cast<uint16_t>(a);
  const uint32_t p = ::armkit::constant_pid_detail::mul_u16(m, b);
  return a < 0 ? -static_cast<int32_t>(p) : static_cast<int32_t>(p);
}
inline int16_t saturate16(int32_t v) {
  return static_cast<int16_t>(clamp(v, -32767, 32767));
}
}  // namespace control_detail

/// Restarts the controller at the measurement y (Q16 rad): no integral, no derivative.
inline void reset_control(JointControl& c, int32_t y) {
  c.integral = 0;
  c.previous = y;
  c.derivative = 0;
}

/// One millisecond: the correction (Q16 rad) the loop adds to the reference r for `mode`
/// (proto::ControlMode), with y the filtered measurement, v_q16 the reference velocity (Q16 rad
/// per ms; 0 while the reference does not move along it) and ff the host's feedforward (Q16 rad).
/// Open loop returns 0 and keeps the state tracking y, so that a switch to PID starts without a
/// derivative kick.
inline int32_t control_step(JointControl& c, const LoopGains& g, uint8_t mode, int32_t r, int32_t y,
                            int16_t v_q16, int32_t ff) {
  namespace cd = control_detail;
  const int32_t dy = y - c.previous;
  c.previous = y;
  if (mode == proto::kControlOpenLoop) return 0;
  const int32_t e = r - y - kLagMs * static_cast<int32_t>(v_q16);
  const int16_t e16 = cd::saturate16(e);
  const int32_t p = cd::mul_s16_u16(e16, g.kp) >> 16;
  if (e <= kIntegrationZone && e >= -kIntegrationZone) {
    c.integral = cd::clamp(c.integral + cd::mul_s16_u16(e16, g.ki_dt), -kIntegralLimit * 65536,
                           kIntegralLimit * 65536);
  }
  if (g.kd_h != 0) {  // 16-bit arithmetic: a 32-bit shift is a loop on the AVR
    const int16_t d_now = cd::saturate16(-(cd::mul_s16_u16(cd::saturate16(dy), g.kd_h) >> 8));
    c.derivative = static_cast<int16_t>(
        c.derivative +
        static_cast<int16_t>(static_cast<int16_t>(d_now - c.derivative) >> kDerivativeShift));
  }
  // The reference half of Kd·de/dt: kr·v in PID, kd·v (where the measurement half acts) in hybrid.
  const bool hybrid = mode == proto::kControlHybrid;
  const uint16_t k_ref = hybrid ? g.kd_h : g.kr_ms;
  const int32_t ref = k_ref != 0 ? cd::mul_s16_u16(v_q16, k_ref) >> 8 : 0;
  int32_t u =
      cd::clamp(p + (c.integral >> 16) + c.derivative + ref, -kCorrectionLimit, kCorrectionLimit);
  if (hybrid) u += ff + (cd::mul_s16_u16(v_q16, g.kv_ms) >> 8);
  return u;
}

}  // namespace firmware
}  // namespace armkit
