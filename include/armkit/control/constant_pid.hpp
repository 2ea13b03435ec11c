#pragma once
/// @file
/// The PID core for coefficients known at compile time: Pid<Q16>::step (pid.hpp) specialised for
/// one coefficient set, for the firmware's 1 kHz loop. Pure C++14 on <stdint.h> and Fixed (plus
/// inline AVR multiplies under ARMKIT_FIXED_AVR_MULTIPLY), so the host tests run the same code
/// against Pid<Q16> (tests/firmware/joint_pid_test.cpp) and the simulated chip runs it against its
/// own Pid<Q16> (tests/firmware/joint_math_avr_check.cpp).
///
/// Pid<Q16>::step costs ~1300 cycles on the AVR whatever the coefficients: every product is a
/// general saturating Q16 multiply, the integral a general multiply_accumulate, and the
/// coefficients are loaded from RAM. With coefficients fixed at compile time most of that is known
/// in advance, and the static_asserts below check what ConstantPid relies on:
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

namespace armkit {

namespace constant_pid_detail {

#if ARMKIT_FIXED_AVR_MULTIPLY
/// a·b, 16×16 → 32 bits unsigned, in four MUL instructions inline: avr-gcc calls __umulhisi3
/// (~30 cycles with the call) for the C product (tests/firmware/joint_math_avr_check.cpp).
inline uint32_t mul_u16_avr(uint16_t a, uint16_t b) {
  uint32_t r;
  uint8_t zero;
  asm(""  // MUL leaves its product in r1:r0; r1 (__zero_reg__) is cleared again at the end.
      "mul %A[a], %A[b]\n\t"
      "movw %A[r], r0\n\t"
      "mul %B[a], %B[b]\n\t"
      "movw %C[r], r0\n\t"
      "clr %[z]\n\t"
      "mul %A[a], %B[b]\n\t"
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "mul %B[a], %A[b]\n\t"
      "add %B[r], r0\n\t"
      "adc %C[r], r1\n\t"
      "adc %D[r], %[z]\n\t"
      "clr __zero_reg__"
      : [r] "=&r"(r), [z] "=&r"(zero)
      : [a] "r"(a), [b] "r"(b));
  return r;
}
#endif

/// a·b, 16×16 → 32 bits unsigned: the AVR's inline multiply at run time on the AVR.
constexpr uint32_t mul_u16(uint16_t a, uint16_t b) {
#if ARMKIT_FIXED_AVR_MULTIPLY
  return ARMKIT_FIXED_CONSTANT_EVALUATED(a, b) ? static_cast<uint32_t>(a) * b : mul_u16_avr(a, b);
#else
  return static_cast<uint32_t>(a) * b;
#endif
}

/// (k·m + 2^15) / 2^16 for 0 <= k < 2^15 and m <= 2^31 (< 2^30): the rounded magnitude of
/// Fixed<16>'s product k·v for |v| = m. m = mh·2^16 + ml gives k·mh + (k·ml + 2^15) / 2^16, both
/// products 16×16 → 32 bits (k·mh <= 2^30).
constexpr uint32_t mul_small_magnitude(uint16_t k, uint32_t m) {
  namespace fd = fixed_detail;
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
  const uint32_t m = fixed_detail::magnitude32(v);
#if defined(__AVR__)
  const uint32_t p = mul_small_magnitude_avr(k, m);
#else
  const uint32_t p = mul_small_magnitude(k, m);
#endif
  return v < 0 ? -static_cast<int32_t>(p) : static_cast<int32_t>(p);
}
}  // namespace constant_pid_detail

/// Pid<Q16>(C::value()) with its reset(measurement) and step(r, y), at a fraction of the cost
/// (see the file comment). C is a type with `static constexpr PidCoefficients<Q16> value()`. Holds
/// the integral and its carry only: without a derivative, Pid's other state does not change the
/// output.
template <class C>
class ConstantPid {
 public:
  /// Restarts with a zero integral (Pid<Q16>::reset(measurement) with integral 0).
  void reset() {
    integral_ = 0;
    carry_ = 0;
  }

  /// The correction (Q16 rad) for setpoint r and measurement y (Q16 rad), as Pid<Q16>::step(r, y).
  Q16 step(Q16 r, Q16 y) {
    const int32_t error = (r - y).raw();  // saturating, as in Pid
    // |Kp·r|, |Kp·y| < 2^30: exact in int32, and so is P + I.
    const int32_t proportional = constant_pid_detail::mul_small_q16(kKp, r.raw()) -
                                 constant_pid_detail::mul_small_q16(kKp, y.raw());
    const int32_t unclamped = proportional + integral_;
    const int32_t output =
        unclamped < kOutMin ? kOutMin : (unclamped > kOutMax ? kOutMax : unclamped);
    if (error <= kZone && error >= -kZone) {
      // multiply_accumulate(I, Ki·h, e, carry): the exact sum, rounded ties away from zero, with
      // the remainder carried (its sign is the sum's).
      const uint32_t ki_e =
          constant_pid_detail::mul_u16(kKiDt, static_cast<uint16_t>(error < 0 ? -error : error));
      const int32_t sum = integral_ * 65536 + carry_ +
                          (error < 0 ? -static_cast<int32_t>(ki_e) : static_cast<int32_t>(ki_e));
      const uint32_t m = fixed_detail::magnitude32(sum);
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
  static constexpr int32_t kKpRaw = C::value().kp.raw();
  static constexpr uint16_t kKp = static_cast<uint16_t>(kKpRaw);
  static constexpr int32_t kKiDtRaw = C::value().ki_dt.raw();
  static constexpr uint16_t kKiDt = static_cast<uint16_t>(kKiDtRaw);
  static constexpr int32_t kZone = C::value().zone.raw();
  static constexpr int32_t kOutMin = C::value().out_min.raw();
  static constexpr int32_t kOutMax = C::value().out_max.raw();
  static constexpr int32_t kIntegralMin = C::value().integral_min.raw();
  static constexpr int32_t kIntegralMax = C::value().integral_max.raw();

  static_assert(C::value().d_pole.raw() == 0 && C::value().d_gain.raw() == 0,
                "ConstantPid: no derivative");
  static_assert(C::value().b_kp.raw() == kKpRaw, "ConstantPid: setpoint weight 1");
  static_assert(kKpRaw >= 0 && kKpRaw < 0x8000, "ConstantPid: Kp below 0.5");
  static_assert(C::value().back_calculation, "ConstantPid: back-calculation anti-windup");
  static_assert(kKiDtRaw > 0 && kKiDtRaw < 0x8000 && kZone > 0 && kZone < 0x8000,
                "ConstantPid: Ki·h and the zone fit 16 bits");
  static_assert(kIntegralMin == -kIntegralMax && kIntegralMax > 0 && kIntegralMax < 0x4000,
                "ConstantPid: a small symmetric integral limit (I·2^16 + carry + Ki·h·e < 2^30)");
  // Inside the zone |P| <= Kp·zone + 1 (each product rounded by at most 1/2): never saturated.
  static_assert(static_cast<int32_t>((static_cast<int64_t>(kKpRaw) * kZone) >> 16) + 1 +
                            kIntegralMax <
                        kOutMax &&
                    kOutMin == -kOutMax,
                "ConstantPid: unsaturated inside the integration zone");

  int32_t integral_ = 0;  // I (Q16 rad), within ±integral_limit
  int32_t carry_ = 0;     // multiply_accumulate's remainder of the integral
};

#if __cplusplus < 201703L
// Before C++17 an odr-used static constexpr member needs a definition outside the class.
template <class C>
constexpr int32_t ConstantPid<C>::kKpRaw;
template <class C>
constexpr uint16_t ConstantPid<C>::kKp;
template <class C>
constexpr int32_t ConstantPid<C>::kKiDtRaw;
template <class C>
constexpr uint16_t ConstantPid<C>::kKiDt;
template <class C>
constexpr int32_t ConstantPid<C>::kZone;
template <class C>
constexpr int32_t ConstantPid<C>::kOutMin;
template <class C>
constexpr int32_t ConstantPid<C>::kOutMax;
template <class C>
constexpr int32_t ConstantPid<C>::kIntegralMin;
template <class C>
constexpr int32_t ConstantPid<C>::kIntegralMax;
#endif

}  // namespace armkit
