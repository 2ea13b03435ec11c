#pragma once
/// @file
/// The joints' PID: Pid<Q16>::step (include/armkit/control/pid.hpp) for the firmware's one set of
/// coefficients, specialised at compile time. Pure C++14 on <stdint.h> and Fixed, no assembly, so
/// the host tests run the same code against Pid<Q16> (tests/firmware/joint_math_test.cpp) and the
/// simulated chip runs it against its own Pid<Q16> (tests/firmware/joint_math_avr_check.cpp).
///
/// Pid<Q16>::step costs ~1300 cycles on the AVR whatever the coefficients: every product is a
/// general saturating Q16 multiply, the integral a general multiply_accumulate, and the
/// coefficients are loaded from RAM. With the firmware's coefficients most of that is known in
/// advance, and the static_asserts below check what JointPid relies on:
/// - no derivative (d_pole = d_gain = 0): D stays 0, as in Pid (which skips it the same way);
/// - b·Kp = Kp < 2^15 raw (< 0.5): Kp·v is two 16×16-bit products and never saturates, and
///   Kp·r − Kp·y cannot overflow;
/// - the integral stays within ±integral_limit (Pid clamps it after every change), so P + I
///   cannot overflow either;
/// - inside the integration zone |e| <= zone < 2^15 raw, so Ki·h·e is one 16×16-bit product and
///   the exact sum I·2^16 + carry + Ki·h·e is below 2^30 (no 64-bit arithmetic, no saturation);
/// - inside the zone the output is not saturated (|P + I| <= Kp·zone + 1 + integral_limit <
///   out_max): the back-calculation term Kt·h·(u − v) has u − v = 0, and multiply_accumulate
///   with a zero product returns its accumulator and carry unchanged (the pair is always one that
///   a rounding produced, or has a zero carry), so it is skipped.
/// Every value (output, integral and its carry) is then the same as Pid<Q16>'s for every input.

#include <stdint.h>

#include "armkit/control/fixed_point.hpp"
#include "armkit/control/pid.hpp"
#include "joint_math.hpp"

namespace armkit {
namespace firmware {

/// The host controller's PID gains (include/armkit/control/controller.hpp) for a control period
/// of period_ms, without the derivative (the 10-bit pot's derivative is mostly quantisation).
constexpr ::armkit::control::PidConfig joint_pid_config(uint8_t period_ms) {
  ::armkit::control::PidConfig c;
  c.kp = 0.3;         // rad of correction per rad of error
  c.ki = 6.0;         // 1/s
  c.out_min = -0.26;  // rad: |correction| <= 15°
  c.out_max = 0.26;
  c.integral_limit = 0.07;     // rad: 4°, covers gravity droop
  c.integration_zone = 0.035;  // rad: integrate only near the setpoint
  c.antiwindup_gain = 20.0;    // 1/s, back-calculation
  c.dt_s = period_ms / 1000.0;
  return c;
}

/// Its Q16 coefficients, computed by the compiler (no floating point on the target).
constexpr ::armkit::control::PidCoefficients<::armkit::control::Q16> joint_pid_coefficients(
    uint8_t period_ms) {
  return ::armkit::control::PidCoefficients<::armkit::control::Q16>::from_config(
      joint_pid_config(period_ms));
}

namespace pid_detail {
/// (k·m + 2^15) / 2^16 for 0 <= k < 2^15 and m <= 2^31 (< 2^30): the rounded magnitude of
/// Fixed<16>'s product k·v for |v| = m. m = mh·2^16 + ml gives k·mh + (k·ml + 2^15) / 2^16, both
/// products 16×16 → 32 bits (k·mh <= 2^30).
constexpr uint32_t mul_small_magnitude(uint16_t k, uint32_t m) {
  namespace fd = ::armkit::control::fixed_detail;
  return fd::mul16(k, fd::hi16(m)) + ((fd::mul16(k, fd::lo16(m)) + 0x8000u) >> 16);
}
#if defined(__AVR__)
/// As mul_small_magnitude, on the AVR multiplier: the 48-bit product k·m by byte columns (8 MUL
/// instructions) with the rounding 2^15 added in, bytes 2..5 kept; ~45 cycles against ~130 for
/// the two library 16×16-bit products. Each product's carry runs one byte past it: after the
/// products of column c the partial sum is below 2^(8c+18), within bytes 0..c+2, so no carry is
/// lost (tests/firmware/joint_math_avr_check.cpp compares it with the portable version).
inline uint32_t mul_small_magnitude_avr(uint16_t k, uint32_t m) {
  uint32_t r;
  uint8_t b1;  // byte 1 of the sum: only its carry into byte 2 matters
  uint8_t z;
  uint8_t t;
  asm(""  // MUL leaves its product in r1:r0; r1 (__zero_reg__) is cleared again at the end.
      "clr %[z]\n\t"
      "clr %A[r]\n\t"
      "clr %B[r]\n\t"
      "clr %C[r]\n\t"
      "clr %D[r]\n\t"
      "mul %A[k], %A[m]\n\t"  // k0·m0: bytes 0, 1 (byte 0 is dropped)
      "mov %[b1], r1\n\t"
      "ldi %[t], 0x80\n\t"  // + 2^15
      "add %[b1], %[t]\n\t"
      "adc %A[r], %[z]\n\t"
      "mul %A[k], %B[m]\n\t"  // k0·m1: bytes 1, 2
      "add %[b1], r0\n\t"
      "adc %A[r], r1\n\t"
      "adc %B[r], %[z]\n\t"
      "mul %B[k], %A[m]\n\t"  // k1·m0: bytes 1, 2
      "add %[b1], r0\n\t"
      "adc %A[r], r1\n\t"
      "adc %B[r], %[z]\n\t"
      "mul %A[k], %C[m]\n\t"  // k0·m2: bytes 2, 3
      "add %A[r], r0\n\t"
      "adc %B[r], r1\n\t"
      "adc %C[r], %[z]\n\t"
      "mul %B[k], %B[m]\n\t"  // k1·m1: bytes 2, 3
      "add %A[r], r0\n\t"
      "adc %B[r], r1\n\t"
      "adc %C[r], %[z]\n\t"
      "mul %A[k], %D[m]\n\t"  // k0·m3: bytes 3, 4
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "mul %B[k], %C[m]\n\t"  // k1·m2: bytes 3, 4
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "mul %B[k], %D[m]\n\t"  // k1·m3: bytes 4, 5 (the sum is below 2^46)
      "add %C[r], r0\n\t"
      "adc %D[r], r1\n\t"
      "clr __zero_reg__"
      : [r] "=&r"(r), [b1] "=&r"(b1), [z] "=&r"(z), [t] "=&d"(t)
      : [k] "r"(k), [m] "r"(m));
  return r;
}
#endif

/// Fixed<16>'s product k·v, rounded to nearest with ties away from zero, for 0 <= k < 2^15: it
/// cannot saturate (|k·v| < 2^30 raw).
inline int32_t mul_small_q16(uint16_t k, int32_t v) {
  const uint32_t m = ::armkit::control::fixed_detail::magnitude32(v);
#if defined(__AVR__)
  const uint32_t p = mul_small_magnitude_avr(k, m);
#else
  const uint32_t p = mul_small_magnitude(k, m);
#endif
  return v < 0 ? -static_cast<int32_t>(p) : static_cast<int32_t>(p);
}
}  // namespace pid_detail

/// Pid<Q16>(joint_pid_coefficients(PeriodMs)) with its reset(measurement) and step(r, y), at a
/// fraction of the cost (see the file comment). Holds the integral and its carry only: without a
/// derivative, Pid's other state does not change the output.
template <uint8_t PeriodMs>
class JointPid {
 public:
  using Q16 = ::armkit::control::Q16;

  /// Restarts with a zero integral (Pid<Q16>::reset(measurement) with integral 0).
  void reset() {
    integral_ = 0;
    carry_ = 0;
  }

  /// The correction (Q16 rad) for setpoint r and measurement y (Q16 rad), as Pid<Q16>::step(r, y).
  Q16 step(Q16 r, Q16 y) {
    const int32_t error = (r - y).raw();  // saturating, as in Pid
    // |Kp·r|, |Kp·y| < 2^30: exact in int32, and so is P + I.
    const int32_t proportional =
        pid_detail::mul_small_q16(kKp, r.raw()) - pid_detail::mul_small_q16(kKp, y.raw());
    const int32_t unclamped = proportional + integral_;
    const int32_t output =
        unclamped < kOutMin ? kOutMin : (unclamped > kOutMax ? kOutMax : unclamped);
    if (error <= kZone && error >= -kZone) {
      // multiply_accumulate(I, Ki·h, e, carry): the exact sum, rounded ties away from zero, with
      // the remainder carried (its sign is the sum's).
      const uint32_t ki_e = mul_u16(kKiDt, static_cast<uint16_t>(error < 0 ? -error : error));
      const int32_t sum = integral_ * 65536 + carry_ +
                          (error < 0 ? -static_cast<int32_t>(ki_e) : static_cast<int32_t>(ki_e));
      const uint32_t m = ::armkit::control::fixed_detail::magnitude32(sum);
      const uint32_t q = (m + 0x8000u) >> 16;
      const int32_t remainder = static_cast<int32_t>(m - (q << 16));
      integral_ = sum < 0 ? -static_cast<int32_t>(q) : static_cast<int32_t>(q);
      carry_ = sum < 0 ? -remainder : remainder;
      // Kt·h·(u − v) is 0 here (u = v): nothing to add. Then Pid's clamp_integral.
      if (integral_ > kIntegralMax) {
        integral_ = kIntegralMax;
        carry_ = 0;
      } else if (integral_ < kIntegralMin) {
        integral_ = kIntegralMin;
        carry_ = 0;
      }
    }
    return Q16::from_raw(output);
  }

  /// The integral term for the next step (Q16 rad), as Pid<Q16>::integral().
  Q16 integral() const { return Q16::from_raw(integral_); }
  /// The integral's carried remainder (units of 2^-32 rad).
  int32_t carry() const { return carry_; }

 private:
  static constexpr int32_t kKpRaw = joint_pid_coefficients(PeriodMs).kp.raw();
  static constexpr uint16_t kKp = static_cast<uint16_t>(kKpRaw);
  static constexpr int32_t kKiDtRaw = joint_pid_coefficients(PeriodMs).ki_dt.raw();
  static constexpr uint16_t kKiDt = static_cast<uint16_t>(kKiDtRaw);
  static constexpr int32_t kZone = joint_pid_coefficients(PeriodMs).zone.raw();
  static constexpr int32_t kOutMin = joint_pid_coefficients(PeriodMs).out_min.raw();
  static constexpr int32_t kOutMax = joint_pid_coefficients(PeriodMs).out_max.raw();
  static constexpr int32_t kIntegralMin = joint_pid_coefficients(PeriodMs).integral_min.raw();
  static constexpr int32_t kIntegralMax = joint_pid_coefficients(PeriodMs).integral_max.raw();

  static_assert(joint_pid_coefficients(PeriodMs).d_pole.raw() == 0 &&
                    joint_pid_coefficients(PeriodMs).d_gain.raw() == 0,
                "JointPid: no derivative");
  static_assert(joint_pid_coefficients(PeriodMs).b_kp.raw() == kKpRaw,
                "JointPid: setpoint weight 1");
  static_assert(kKpRaw >= 0 && kKpRaw < 0x8000, "JointPid: Kp below 0.5");
  static_assert(joint_pid_coefficients(PeriodMs).back_calculation,
                "JointPid: back-calculation anti-windup");
  static_assert(kKiDtRaw > 0 && kKiDtRaw < 0x8000 && kZone > 0 && kZone < 0x8000,
                "JointPid: Ki·h and the zone fit 16 bits");
  static_assert(kIntegralMin == -kIntegralMax && kIntegralMax > 0 && kIntegralMax < 0x4000,
                "JointPid: a small symmetric integral limit (I·2^16 + carry + Ki·h·e < 2^30)");
  // Inside the zone |P| <= Kp·zone + 1 (each product rounded by at most 1/2): never saturated.
  static_assert(static_cast<int32_t>((static_cast<int64_t>(kKpRaw) * kZone) >> 16) + 1 +
                            kIntegralMax <
                        kOutMax &&
                    kOutMin == -kOutMax,
                "JointPid: unsaturated inside the integration zone");

  int32_t integral_ = 0;  // I (Q16 rad), within ±integral_limit
  int32_t carry_ = 0;     // multiply_accumulate's remainder of the integral
};

#if __cplusplus < 201703L
// Before C++17 an odr-used static constexpr member needs a definition outside the class.
template <uint8_t PeriodMs>
constexpr int32_t JointPid<PeriodMs>::kKpRaw;
template <uint8_t PeriodMs>
constexpr uint16_t JointPid<PeriodMs>::kKp;
template <uint8_t PeriodMs>
constexpr int32_t JointPid<PeriodMs>::kKiDtRaw;
template <uint8_t PeriodMs>
constexpr uint16_t JointPid<PeriodMs>::kKiDt;
template <uint8_t PeriodMs>
constexpr int32_t JointPid<PeriodMs>::kZone;
template <uint8_t PeriodMs>
constexpr int32_t JointPid<PeriodMs>::kOutMin;
template <uint8_t PeriodMs>
constexpr int32_t JointPid<PeriodMs>::kOutMax;
template <uint8_t PeriodMs>
constexpr int32_t JointPid<PeriodMs>::kIntegralMin;
template <uint8_t PeriodMs>
constexpr int32_t JointPid<PeriodMs>::kIntegralMax;
#endif

}  // namespace firmware
}  // namespace armkit
