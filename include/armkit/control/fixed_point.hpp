#pragma once
/// @file
/// A signed 32-bit fixed-point number for controllers on small microcontrollers (no FPU).
///
/// Header-only and firmware-portable: it includes only <stdint.h> and compiles as C++14 without a
/// C++ standard library (avr-gcc 5.4, ATmega2560), as well as with the project's C++20 compilers.
/// Every operation is defined for every input: overflow saturates to max()/min() and never wraps,
/// so a controller running on it cannot flip sign on an overflow.

#include <stdint.h>

/// 1: + − and Q16's * and multiply_accumulate use 32-bit operations only (16×16-bit partial
/// products), the default on AVR, where avr-gcc's 64-bit arithmetic is a library call per
/// operation (a Q16 product cost ~470 cycles, a PID step up to ~3700). The results are the same
/// bits as the 64-bit reference (tests/control/fixed_narrow_test.cpp runs the whole Fixed and PID
/// test suite with it forced on); 0: the 64-bit reference everywhere. Define it before including.
#ifndef ARMKIT_FIXED_NARROW_ARITHMETIC
#if defined(__AVR__)
#define ARMKIT_FIXED_NARROW_ARITHMETIC 1
#else
#define ARMKIT_FIXED_NARROW_ARITHMETIC 0
#endif
#endif

// The saturating + and − are a dozen instructions on AVR: inlined there (at -Os avr-gcc calls
// them, and the call costs as much as the operation).
#if defined(__AVR__)
#define ARMKIT_FIXED_INLINE __attribute__((always_inline))
#else
#define ARMKIT_FIXED_INLINE
#endif

namespace armkit {

namespace fixed_detail {
// The 32-bit building blocks of ARMKIT_FIXED_NARROW_ARITHMETIC, on raw values. Compiled on every
// platform so that the host tests compare them with the 64-bit reference.
constexpr int32_t kRaw32Max = 2147483647;
constexpr int32_t kRaw32Min = -kRaw32Max - 1;
// Typed: on AVR (16-bit int) the literal 0x8000 is an unsigned int, so -0x8000 would be +32768.
constexpr int32_t kHalf16 = 0x8000;

/// a + b, saturating.
ARMKIT_FIXED_INLINE constexpr int32_t add_sat(int32_t a, int32_t b) {
  return (b > 0 && a > kRaw32Max - b) ? kRaw32Max
                                      : ((b < 0 && a < kRaw32Min - b) ? kRaw32Min : a + b);
}
/// a − b, saturating.
ARMKIT_FIXED_INLINE constexpr int32_t sub_sat(int32_t a, int32_t b) {
  return (b < 0 && a > kRaw32Max + b) ? kRaw32Max
                                      : ((b > 0 && a < kRaw32Min + b) ? kRaw32Min : a - b);
}
/// |v| (2^31 for the minimum).
constexpr uint32_t magnitude32(int32_t v) {
  return v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v);
}
/// A product of two 16-bit halves, 32 bits wide. Not inlined on AVR: inlined, avr-gcc 5.4 loses
/// track of the operands' width and calls its 32×32-bit multiply (~90 cycles) instead of the
/// 16×16 → 32-bit one (~20).
#if defined(__AVR__)
__attribute__((noinline))
#endif
constexpr uint32_t
mul16(uint16_t a, uint16_t b) {
  return static_cast<uint32_t>(a) * b;
}
constexpr uint16_t hi16(uint32_t v) {
  return static_cast<uint16_t>(v >> 16);
}
constexpr uint16_t lo16(uint32_t v) {
  return static_cast<uint16_t>(v & 0xFFFFu);
}

/// Q16 a·b rounded to nearest, ties away from zero, saturating: the same bits as Fixed<16>'s
/// 64-bit operator*. |a|·|b| = hh·2^32 + (hl + lh)·2^16 + ll, so the rounded quotient by 2^16 is
/// hh·2^16 + hl + lh + (ll + 2^15)/2^16.
constexpr int32_t mul_q16(int32_t a, int32_t b) {
  const bool negative = (a < 0) != (b < 0);
  const uint32_t ua = magnitude32(a);
  const uint32_t ub = magnitude32(b);
  const uint16_t ah = hi16(ua);
  const uint16_t bh = hi16(ub);
  // Partial products of a zero half are skipped: a gain below 1.0 has a zero upper half.
  const uint32_t hh = ah != 0 && bh != 0 ? mul16(ah, bh) : 0;  // <= 2^30
  // hl, lh < 2^31 and (ll + 2^15)/2^16 < 2^16 − 1: their sum fits 32 bits.
  const uint32_t low = (ah != 0 ? mul16(ah, lo16(ub)) : 0) + (bh != 0 ? mul16(lo16(ua), bh) : 0) +
                       ((mul16(lo16(ua), lo16(ub)) + 0x8000u) >> 16);
  // Beyond the range when hh·2^16 + low >= 2^31 (negative: −2^31 itself is the minimum).
  const bool over = hh >= 0x8000u || low >= 0x80000000u || (hh << 16) + low >= 0x80000000u;
  if (negative) {
    return over ? kRaw32Min : -static_cast<int32_t>((hh << 16) + low);
  }
  return over ? kRaw32Max : static_cast<int32_t>((hh << 16) + low);
}

/// multiply_accumulate's raw result and carry; ok false when a function does not apply.
struct MacResult {
  int32_t result;
  int32_t carry;
  bool ok;
};

/// Fixed<16> multiply_accumulate without 64-bit arithmetic, for the operands a controller uses
/// (one factor below 2^16 raw, |k·x| < 2^46, |carry| <= 2^16): then true with the same result and
/// carry bits as the 64-bit version; ok false (nothing computed) for other operands.
constexpr MacResult mac_q16(int32_t acc, int32_t k, int32_t x, int32_t carry) {
  if ((k == 0 || x == 0) && carry < kHalf16 && carry > -kHalf16 && acc != kRaw32Min) {
    // acc·2^16 + carry rounds to acc and leaves carry (the Kt term of an unsaturated PID); the
    // minimum is excluded: the reference treats a magnitude of 2^31 as saturated.
    return MacResult{acc, carry, true};
  }
  const uint32_t uk = magnitude32(k);
  const uint32_t ux = magnitude32(x);
  const uint16_t kh = hi16(uk);
  const uint16_t xh = hi16(ux);
  if ((kh != 0 && xh != 0) || carry > 0x10000 || carry < -0x10000) return MacResult{};
  const uint32_t ll = mul16(lo16(uk), lo16(ux));
  // One of the two is 0, the other < 2^31: |k·x| = ph·2^16 + pl.
  const uint32_t ph =
      (kh != 0 ? mul16(kh, lo16(ux)) : 0) + (xh != 0 ? mul16(lo16(uk), xh) : 0) + (ll >> 16);
  const int32_t pl = static_cast<int32_t>(ll & 0xFFFFu);
  if (ph > 0x40000000u) return MacResult{};
  const bool kx_negative = (k < 0) != (x < 0);
  const int32_t sph = kx_negative ? -static_cast<int32_t>(ph) : static_cast<int32_t>(ph);
  if ((sph > 0 && acc > kRaw32Max - sph) || (sph < 0 && acc < kRaw32Min - sph)) return MacResult{};
  // The exact sum acc·2^16 + carry + k·x = h·2^16 + l, then l brought into [0, 2^16).
  int32_t h = acc + sph;
  int32_t l = carry + (kx_negative ? -pl : pl);  // |l| < 2^17
  const int32_t h_step =
      l >> 16;  // floor(l / 2^16): GCC and Clang shift signed values arithmetically
  if ((h_step > 0 && h > kRaw32Max - h_step) || (h_step < 0 && h < kRaw32Min - h_step)) {
    return MacResult{};
  }
  h += h_step;
  l -= h_step * 65536;
  // Round |sum| to a multiple of 2^16, ties away from zero; the carry keeps the sum's sign.
  uint32_t mh = 0;  // |sum| = mh·2^16 + ml
  int32_t ml = 0;
  if (h >= 0) {
    mh = static_cast<uint32_t>(h);
    ml = l;
  } else if (l == 0) {
    mh = 0u - static_cast<uint32_t>(h);
  } else {
    mh = static_cast<uint32_t>(-(h + 1));
    ml = 0x10000 - l;
  }
  const bool up = ml >= kHalf16;
  const uint32_t q = mh + (up ? 1u : 0u);
  if (q > 0x7FFFFFFFu) return MacResult{h >= 0 ? kRaw32Max : kRaw32Min, 0, true};
  const int32_t remainder = up ? ml - 0x10000 : ml;
  return h >= 0 ? MacResult{static_cast<int32_t>(q), remainder, true}
                : MacResult{-static_cast<int32_t>(q), -remainder, true};
}
#if defined(__AVR__) && ARMKIT_FIXED_NARROW_ARITHMETIC
// On AVR the Q16 product and multiply_accumulate run on a hand-written 32×32 → 64-bit multiply
// (16 MUL instructions, ~90 cycles; libgcc's takes ~230 and the 16-bit-halves C version ~400
// with its sign handling) whenever they are not evaluated by the compiler: constant evaluation
// cannot run assembly, so it takes the portable functions above, which the host tests check
// against the 64-bit reference; the AVR functions are checked against those in the simulator
// (tests/control/fixed_avr_check.cpp, CTest firmware.fixed_avr_run).
#define ARMKIT_FIXED_AVR_MULTIPLY 1
#if __GNUC__ >= 9
#define ARMKIT_FIXED_CONSTANT_EVALUATED(a, b) __builtin_is_constant_evaluated()
#else
// GCC before 9 has no is_constant_evaluated; in a constant evaluation both operands are known.
#define ARMKIT_FIXED_CONSTANT_EVALUATED(a, b) (__builtin_constant_p(a) && __builtin_constant_p(b))
#endif

/// a·b = hi·2^32 + lo, unsigned. Schoolbook by columns: each byte product is added into its
/// column with a three-byte carry chain, which cannot overflow as the columns are taken in order.
__attribute__((always_inline)) inline void mul_u32_wide(uint32_t a, uint32_t b, uint32_t& lo_out,
                                                        uint32_t& hi_out) {
  uint32_t lo;
  uint32_t hi;
  uint8_t zero;
  asm(""  // MUL leaves its product in r1:r0; r1 (__zero_reg__) is cleared again at the end.
      "clr %[z]\n\t"
      "clr %A[lo]\n\t"
      "clr %B[lo]\n\t"
      "clr %C[lo]\n\t"
      "clr %D[lo]\n\t"
      "clr %A[hi]\n\t"
      "clr %B[hi]\n\t"
      "clr %C[hi]\n\t"
      "clr %D[hi]\n\t"
      "mul %A[a], %A[b]\n\t"
      "add %A[lo], r0\n\t"
      "adc %B[lo], r1\n\t"
      "adc %C[lo], %[z]\n\t"
      "mul %A[a], %B[b]\n\t"
      "add %B[lo], r0\n\t"
      "adc %C[lo], r1\n\t"
      "adc %D[lo], %[z]\n\t"
      "mul %B[a], %A[b]\n\t"
      "add %B[lo], r0\n\t"
      "adc %C[lo], r1\n\t"
      "adc %D[lo], %[z]\n\t"
      "mul %A[a], %C[b]\n\t"
      "add %C[lo], r0\n\t"
      "adc %D[lo], r1\n\t"
      "adc %A[hi], %[z]\n\t"
      "mul %B[a], %B[b]\n\t"
      "add %C[lo], r0\n\t"
      "adc %D[lo], r1\n\t"
      "adc %A[hi], %[z]\n\t"
      "mul %C[a], %A[b]\n\t"
      "add %C[lo], r0\n\t"
      "adc %D[lo], r1\n\t"
      "adc %A[hi], %[z]\n\t"
      "mul %A[a], %D[b]\n\t"
      "add %D[lo], r0\n\t"
      "adc %A[hi], r1\n\t"
      "adc %B[hi], %[z]\n\t"
      "mul %B[a], %C[b]\n\t"
      "add %D[lo], r0\n\t"
      "adc %A[hi], r1\n\t"
      "adc %B[hi], %[z]\n\t"
      "mul %C[a], %B[b]\n\t"
      "add %D[lo], r0\n\t"
      "adc %A[hi], r1\n\t"
      "adc %B[hi], %[z]\n\t"
      "mul %D[a], %A[b]\n\t"
      "add %D[lo], r0\n\t"
      "adc %A[hi], r1\n\t"
      "adc %B[hi], %[z]\n\t"
      "mul %B[a], %D[b]\n\t"
      "add %A[hi], r0\n\t"
      "adc %B[hi], r1\n\t"
      "adc %C[hi], %[z]\n\t"
      "mul %C[a], %C[b]\n\t"
      "add %A[hi], r0\n\t"
      "adc %B[hi], r1\n\t"
      "adc %C[hi], %[z]\n\t"
      "mul %D[a], %B[b]\n\t"
      "add %A[hi], r0\n\t"
      "adc %B[hi], r1\n\t"
      "adc %C[hi], %[z]\n\t"
      "mul %C[a], %D[b]\n\t"
      "add %B[hi], r0\n\t"
      "adc %C[hi], r1\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %D[a], %C[b]\n\t"
      "add %B[hi], r0\n\t"
      "adc %C[hi], r1\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %D[a], %D[b]\n\t"
      "add %C[hi], r0\n\t"
      "adc %D[hi], r1\n\t"
      "clr __zero_reg__"
      : [lo] "=&r"(lo), [hi] "=&r"(hi), [z] "=&r"(zero)
      : [a] "r"(a), [b] "r"(b));
  lo_out = lo;
  hi_out = hi;
}

/// hi·2^32 + lo += a·b (mod 2^64), unsigned: each byte product is added with its carry
/// propagated to the top byte (the sum may use every bit, so no shorter chain is safe).
__attribute__((always_inline)) inline void mul_add_u32_wide(uint32_t a, uint32_t b, uint32_t& lo,
                                                            uint32_t& hi) {
  uint8_t zero;
  asm(""  // MUL leaves its product in r1:r0; r1 (__zero_reg__) is cleared again at the end.
      "clr %[z]\n\t"
      "mul %A[a], %A[b]\n\t"
      "add %A[lo], r0\n\t"
      "adc %B[lo], r1\n\t"
      "adc %C[lo], %[z]\n\t"
      "adc %D[lo], %[z]\n\t"
      "adc %A[hi], %[z]\n\t"
      "adc %B[hi], %[z]\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %A[a], %B[b]\n\t"
      "add %B[lo], r0\n\t"
      "adc %C[lo], r1\n\t"
      "adc %D[lo], %[z]\n\t"
      "adc %A[hi], %[z]\n\t"
      "adc %B[hi], %[z]\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %B[a], %A[b]\n\t"
      "add %B[lo], r0\n\t"
      "adc %C[lo], r1\n\t"
      "adc %D[lo], %[z]\n\t"
      "adc %A[hi], %[z]\n\t"
      "adc %B[hi], %[z]\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %A[a], %C[b]\n\t"
      "add %C[lo], r0\n\t"
      "adc %D[lo], r1\n\t"
      "adc %A[hi], %[z]\n\t"
      "adc %B[hi], %[z]\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %B[a], %B[b]\n\t"
      "add %C[lo], r0\n\t"
      "adc %D[lo], r1\n\t"
      "adc %A[hi], %[z]\n\t"
      "adc %B[hi], %[z]\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %C[a], %A[b]\n\t"
      "add %C[lo], r0\n\t"
      "adc %D[lo], r1\n\t"
      "adc %A[hi], %[z]\n\t"
      "adc %B[hi], %[z]\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %A[a], %D[b]\n\t"
      "add %D[lo], r0\n\t"
      "adc %A[hi], r1\n\t"
      "adc %B[hi], %[z]\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %B[a], %C[b]\n\t"
      "add %D[lo], r0\n\t"
      "adc %A[hi], r1\n\t"
      "adc %B[hi], %[z]\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %C[a], %B[b]\n\t"
      "add %D[lo], r0\n\t"
      "adc %A[hi], r1\n\t"
      "adc %B[hi], %[z]\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %D[a], %A[b]\n\t"
      "add %D[lo], r0\n\t"
      "adc %A[hi], r1\n\t"
      "adc %B[hi], %[z]\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %B[a], %D[b]\n\t"
      "add %A[hi], r0\n\t"
      "adc %B[hi], r1\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %C[a], %C[b]\n\t"
      "add %A[hi], r0\n\t"
      "adc %B[hi], r1\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %D[a], %B[b]\n\t"
      "add %A[hi], r0\n\t"
      "adc %B[hi], r1\n\t"
      "adc %C[hi], %[z]\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %C[a], %D[b]\n\t"
      "add %B[hi], r0\n\t"
      "adc %C[hi], r1\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %D[a], %C[b]\n\t"
      "add %B[hi], r0\n\t"
      "adc %C[hi], r1\n\t"
      "adc %D[hi], %[z]\n\t"
      "mul %D[a], %D[b]\n\t"
      "add %C[hi], r0\n\t"
      "adc %D[hi], r1\n\t"
      "clr __zero_reg__"
      : [lo] "+&r"(lo), [hi] "+&r"(hi), [z] "=&r"(zero)
      : [a] "r"(a), [b] "r"(b));
}

/// a·b = hi·2^32 + lo, signed (two's complement over the 64 bits).
__attribute__((always_inline)) inline void mul_s32_wide(int32_t a, int32_t b, uint32_t& lo,
                                                        uint32_t& hi) {
  mul_u32_wide(static_cast<uint32_t>(a), static_cast<uint32_t>(b), lo, hi);
  if (a < 0) hi -= static_cast<uint32_t>(b);  // a = a_u − 2^32 for a negative a
  if (b < 0) hi -= static_cast<uint32_t>(a);
}

/// The 64-bit value hi·2^32 + lo plus the rounding bias of a division by 2^16 with ties away from
/// zero: floor((v + 2^15 − [v < 0]) / 2^16) is round(v / 2^16). Returns the bias added.
__attribute__((always_inline)) inline int32_t add_rounding_bias(uint32_t& lo, uint32_t& hi) {
  const uint32_t bias = static_cast<int32_t>(hi) < 0 ? 0x7FFFu : 0x8000u;
  lo += bias;
  if (lo < bias) ++hi;
  return static_cast<int32_t>(bias);
}

/// As mul_q16, on the AVR multiply.
inline int32_t mul_q16_avr(int32_t a, int32_t b) {
  uint32_t lo = 0;
  uint32_t hi = 0;
  mul_s32_wide(a, b, lo, hi);
  add_rounding_bias(lo, hi);
  // The quotient (hi·2^32 + lo) / 2^16 fits 32 bits when hi is within ±2^15.
  const int32_t top = static_cast<int32_t>(hi);
  if (top >= kHalf16) return kRaw32Max;
  if (top < -kHalf16) return kRaw32Min;
  return static_cast<int32_t>((hi << 16) | (lo >> 16));
}

/// As mac_q16, on the AVR multiply, for every operand (always ok).
inline MacResult mac_q16_avr(int32_t acc, int32_t k, int32_t x, int32_t carry) {
  if ((k == 0 || x == 0) && carry < kHalf16 && carry > -kHalf16 && acc != kRaw32Min) {
    return MacResult{acc, carry, true};  // as in mac_q16
  }
  // The addend acc·2^16 + carry as 64 bits (hi·2^32 + lo, two's complement) ...
  uint32_t lo = static_cast<uint32_t>(acc) << 16;
  uint32_t hi = static_cast<uint32_t>(acc >> 16);
  const uint32_t c = static_cast<uint32_t>(carry);
  lo += c;
  hi += (lo < c ? 1u : 0u) + (carry < 0 ? 0xFFFFFFFFu : 0u);
  // ... with the signed product's correction (see mul_s32_wide), then + the unsigned product.
  // |k·x| <= 2^62 and |acc·2^16 + carry| < 2^48: the exact sum fits the 64 bits.
  if (k < 0) hi -= static_cast<uint32_t>(x);
  if (x < 0) hi -= static_cast<uint32_t>(k);
  mul_add_u32_wide(static_cast<uint32_t>(k), static_cast<uint32_t>(x), lo, hi);
  const int32_t bias = add_rounding_bias(lo, hi);
  const int32_t top = static_cast<int32_t>(hi);
  const int32_t q = static_cast<int32_t>((hi << 16) | (lo >> 16));
  // As the reference: a rounded magnitude of 2^31 or more saturates and drops the carry.
  if (top >= kHalf16 || top < -kHalf16 || q == kRaw32Min) {
    return MacResult{top < 0 ? kRaw32Min : kRaw32Max, 0, true};
  }
  return MacResult{q, static_cast<int32_t>(lo & 0xFFFFu) - bias, true};
}

/// a + b saturating, as add_sat: ADD/ADC and, on overflow (V), the limit of b's sign. ~6 cycles
/// against ~35 for the C version.
__attribute__((always_inline)) inline int32_t add_sat_avr(int32_t a, int32_t b) {
  uint8_t t;
  asm("add %A[a], %A[b]\n\t"
      "adc %B[a], %B[b]\n\t"
      "adc %C[a], %C[b]\n\t"
      "adc %D[a], %D[b]\n\t"
      "brvc 1f\n\t"
      "mov %A[a], %D[b]\n\t"  // overflow: a and b had b's sign; low bytes 0x00 (b < 0) or 0xFF
      "lsl %A[a]\n\t"
      "sbc %A[a], %A[a]\n\t"
      "com %A[a]\n\t"
      "mov %B[a], %A[a]\n\t"
      "mov %C[a], %A[a]\n\t"
      "mov %D[a], %A[a]\n\t"
      "ldi %[t], 0x80\n\t"  // top byte 0x80 (minimum) or 0x7F (maximum)
      "eor %D[a], %[t]\n\t"
      "1:"
      : [a] "+&r"(a), [t] "=&d"(t)
      : [b] "r"(b));
  return a;
}

/// a − b saturating, as sub_sat: on overflow a had the sign opposite to b's.
__attribute__((always_inline)) inline int32_t sub_sat_avr(int32_t a, int32_t b) {
  uint8_t t;
  asm("sub %A[a], %A[b]\n\t"
      "sbc %B[a], %B[b]\n\t"
      "sbc %C[a], %C[b]\n\t"
      "sbc %D[a], %D[b]\n\t"
      "brvc 1f\n\t"
      "mov %A[a], %D[b]\n\t"  // overflow: low bytes 0xFF (b < 0, a >= 0: maximum) or 0x00
      "lsl %A[a]\n\t"
      "sbc %A[a], %A[a]\n\t"
      "mov %B[a], %A[a]\n\t"
      "mov %C[a], %A[a]\n\t"
      "mov %D[a], %A[a]\n\t"
      "ldi %[t], 0x80\n\t"
      "eor %D[a], %[t]\n\t"
      "1:"
      : [a] "+&r"(a), [t] "=&d"(t)
      : [b] "r"(b));
  return a;
}

// The operators' entry points: the AVR multiply at run time, the portable version in a constant
// evaluation (GCC 5 accepts the non-constexpr call only in a conditional expression).
constexpr int32_t mul_q16_fast(int32_t a, int32_t b) {
  return ARMKIT_FIXED_CONSTANT_EVALUATED(a, b) ? mul_q16(a, b) : mul_q16_avr(a, b);
}
ARMKIT_FIXED_INLINE constexpr int32_t add_sat_fast(int32_t a, int32_t b) {
  return ARMKIT_FIXED_CONSTANT_EVALUATED(a, b) ? add_sat(a, b) : add_sat_avr(a, b);
}
ARMKIT_FIXED_INLINE constexpr int32_t sub_sat_fast(int32_t a, int32_t b) {
  return ARMKIT_FIXED_CONSTANT_EVALUATED(a, b) ? sub_sat(a, b) : sub_sat_avr(a, b);
}
constexpr MacResult mac_q16_fast(int32_t acc, int32_t k, int32_t x, int32_t carry) {
  return ARMKIT_FIXED_CONSTANT_EVALUATED(k, x) ? mac_q16(acc, k, x, carry)
                                               : mac_q16_avr(acc, k, x, carry);
}
#else
#define ARMKIT_FIXED_AVR_MULTIPLY 0
constexpr int32_t mul_q16_fast(int32_t a, int32_t b) {
  return mul_q16(a, b);
}
constexpr int32_t add_sat_fast(int32_t a, int32_t b) {
  return add_sat(a, b);
}
constexpr int32_t sub_sat_fast(int32_t a, int32_t b) {
  return sub_sat(a, b);
}
constexpr MacResult mac_q16_fast(int32_t acc, int32_t k, int32_t x, int32_t carry) {
  return mac_q16(acc, k, x, carry);
}
#endif  // __AVR__ && ARMKIT_FIXED_NARROW_ARITHMETIC
}  // namespace fixed_detail

/// A signed fixed-point number with FracBits fractional bits: the value is raw() / 2^FracBits.
/// Range [-2^(31-FracBits), 2^(31-FracBits) - 2^-FracBits], resolution epsilon() = 2^-FracBits.
/// The raw value is an int32_t; products and quotients use int64_t intermediates.
/// Conversions from floating point and int, + - * / and unary minus saturate on overflow; * and /
/// round to nearest (ties away from zero, so (-a)·b == -(a·b)).
template <int FracBits>
class Fixed {
  static_assert(FracBits >= 1 && FracBits <= 30, "Fixed: FracBits must be in [1, 30]");

 public:
  /// The number of fractional bits.
  static constexpr int kFracBits = FracBits;

  /// Zero.
  constexpr Fixed() : raw_(0) {}
  /// v rounded to the nearest representable value (ties away from zero); saturates outside the
  /// range (±infinity included); NaN gives 0.
  explicit constexpr Fixed(double v) : raw_(raw_from_double(v)) {}
  /// As Fixed(double).
  explicit constexpr Fixed(float v) : raw_(raw_from_double(static_cast<double>(v))) {}
  /// The integer v (exact), saturating outside the range. So that T(0) works for every T.
  explicit constexpr Fixed(int v) : raw_(raw_from_integer(v)) {}
  /// As Fixed(int); int32_t is long on AVR.
  explicit constexpr Fixed(long v) : raw_(raw_from_integer(v)) {}

  /// The number whose raw value is raw (value raw·2^-FracBits).
  static constexpr Fixed from_raw(int32_t raw) { return Fixed(RawTag(), raw); }
  /// The integer v, saturating outside the range.
  static constexpr Fixed from_int(int32_t v) { return Fixed(RawTag(), raw_from_integer(v)); }
  /// The smallest positive value, 2^-FracBits (one raw unit).
  static constexpr Fixed epsilon() { return Fixed(RawTag(), 1); }
  // The names are parenthesised so that Arduino's function-like min/max macros do not expand
  // here; under Arduino call them as (Fixed::max)().
  /// The largest value, (2^31 - 1)·2^-FracBits.
  static constexpr Fixed(max)() { return Fixed(RawTag(), kRawMax); }
  /// The smallest (most negative) value, -2^(31-FracBits).
  static constexpr Fixed(min)() { return Fixed(RawTag(), kRawMin); }

  /// The raw two's-complement value.
  constexpr int32_t raw() const { return raw_; }
  /// The value as a double (exact on hosts with a 64-bit double; rounded on AVR's 32-bit one).
  constexpr double to_double() const { return static_cast<double>(raw_) / kScale; }
  /// As to_double().
  explicit constexpr operator double() const { return to_double(); }
  /// The value rounded to the nearest float.
  explicit constexpr operator float() const { return static_cast<float>(to_double()); }

  /// Saturating negation (-min() gives max()).
  constexpr Fixed operator-() const { return Fixed(RawTag(), raw_ == kRawMin ? kRawMax : -raw_); }
  /// Identity.
  constexpr Fixed operator+() const { return *this; }

  /// Saturating sum.
  ARMKIT_FIXED_INLINE friend constexpr Fixed operator+(Fixed a, Fixed b) {
#if ARMKIT_FIXED_NARROW_ARITHMETIC
    return Fixed(RawTag(), fixed_detail::add_sat_fast(a.raw_, b.raw_));
#else
    return Fixed(RawTag(), saturate(static_cast<int64_t>(a.raw_) + b.raw_));
#endif
  }
  /// Saturating difference.
  ARMKIT_FIXED_INLINE friend constexpr Fixed operator-(Fixed a, Fixed b) {
#if ARMKIT_FIXED_NARROW_ARITHMETIC
    return Fixed(RawTag(), fixed_detail::sub_sat_fast(a.raw_, b.raw_));
#else
    return Fixed(RawTag(), saturate(static_cast<int64_t>(a.raw_) - b.raw_));
#endif
  }
  /// Product rounded to nearest (ties away from zero), saturating.
  friend constexpr Fixed operator*(Fixed a, Fixed b) {
#if ARMKIT_FIXED_NARROW_ARITHMETIC
    if (FracBits == 16) return Fixed(RawTag(), fixed_detail::mul_q16_fast(a.raw_, b.raw_));
#endif
    const int64_t p = static_cast<int64_t>(a.raw_) * b.raw_;  // |p| <= 2^62: no overflow
    const bool negative = p < 0;
    const uint64_t m = negative ? static_cast<uint64_t>(-p) : static_cast<uint64_t>(p);
    return Fixed(RawTag(), from_magnitude(negative, (m + kHalf) >> FracBits));
  }
  /// Quotient rounded to nearest (ties away from zero), saturating. Division by zero gives max()
  /// for a > 0, min() for a < 0 and 0 for 0/0.
  friend constexpr Fixed operator/(Fixed a, Fixed b) {
    if (b.raw_ == 0) {
      return Fixed(RawTag(), a.raw_ > 0 ? kRawMax : (a.raw_ < 0 ? kRawMin : 0));
    }
    const bool negative = (a.raw_ < 0) != (b.raw_ < 0);
    const uint64_t n = magnitude(a.raw_) << FracBits;  // <= 2^61: no overflow
    const uint64_t d = magnitude(b.raw_);
    return Fixed(RawTag(), from_magnitude(negative, (n + d / 2) / d));
  }

  /// Saturating compound assignments, as the binary operators.
  constexpr Fixed& operator+=(Fixed b) {
    return *this = *this + b;
  }
  constexpr Fixed& operator-=(Fixed b) {
    return *this = *this - b;
  }
  constexpr Fixed& operator*=(Fixed b) {
    return *this = *this * b;
  }
  constexpr Fixed& operator/=(Fixed b) {
    return *this = *this / b;
  }

  /// Comparisons of the values.
  friend constexpr bool operator==(Fixed a, Fixed b) {
    return a.raw_ == b.raw_;
  }
  friend constexpr bool operator!=(Fixed a, Fixed b) {
    return a.raw_ != b.raw_;
  }
  friend constexpr bool operator<(Fixed a, Fixed b) {
    return a.raw_ < b.raw_;
  }
  friend constexpr bool operator<=(Fixed a, Fixed b) {
    return a.raw_ <= b.raw_;
  }
  friend constexpr bool operator>(Fixed a, Fixed b) {
    return a.raw_ > b.raw_;
  }
  friend constexpr bool operator>=(Fixed a, Fixed b) {
    return a.raw_ >= b.raw_;
  }

 private:
  // Written out rather than INT32_MAX: avr-libc's <stdint.h> hides the limit macros from C++.
  static constexpr int32_t kRawMax = 2147483647;
  static constexpr int32_t kRawMin = -kRawMax - 1;
  static constexpr int64_t kOne = static_cast<int64_t>(1) << FracBits;
  static constexpr uint64_t kHalf = static_cast<uint64_t>(1) << (FracBits - 1);
  static constexpr double kScale = static_cast<double>(kOne);

  struct RawTag {};
  constexpr Fixed(RawTag, int32_t raw) : raw_(raw) {}

  static constexpr int32_t saturate(int64_t v) {
    return v > kRawMax ? kRawMax : (v < kRawMin ? kRawMin : static_cast<int32_t>(v));
  }
  static constexpr uint64_t magnitude(int32_t v) {
    return v < 0 ? static_cast<uint64_t>(-static_cast<int64_t>(v)) : static_cast<uint64_t>(v);
  }
  // The value with sign `negative` and magnitude m (m may exceed the range: saturates).
  static constexpr int32_t from_magnitude(bool negative, uint64_t m) {
    if (negative)
      return m >= static_cast<uint64_t>(kRawMax) + 1 ? kRawMin : -static_cast<int32_t>(m);
    return m >= static_cast<uint64_t>(kRawMax) ? kRawMax : static_cast<int32_t>(m);
  }
  static constexpr int32_t raw_from_integer(int64_t v) {
    // Compared before scaling so that a 64-bit long cannot overflow the product.
    return v > kRawMax / kOne ? kRawMax
                              : (v < kRawMin / kOne ? kRawMin : static_cast<int32_t>(v * kOne));
  }
  static constexpr int32_t raw_from_double(double v) {
    const double s = v * kScale;  // exact (power of two) unless it overflows to infinity
    if (!(s == s)) return 0;      // NaN
    if (s >= 2147483647.0) return kRawMax;
    if (s <= -2147483648.0) return kRawMin;
    // Truncate, then round the exact remainder: no "s + 0.5" double rounding.
    int64_t t = static_cast<int64_t>(s);
    const double frac = s - static_cast<double>(t);
    if (frac >= 0.5) ++t;
    if (frac <= -0.5) --t;
    return saturate(t);
  }

  int32_t raw_;
};

#if __cplusplus < 201703L
// Before C++17 an odr-used static constexpr member needs a definition outside the class.
template <int FracBits>
constexpr int Fixed<FracBits>::kFracBits;
template <int FracBits>
constexpr int32_t Fixed<FracBits>::kRawMax;
template <int FracBits>
constexpr int32_t Fixed<FracBits>::kRawMin;
template <int FracBits>
constexpr int64_t Fixed<FracBits>::kOne;
template <int FracBits>
constexpr uint64_t Fixed<FracBits>::kHalf;
template <int FracBits>
constexpr double Fixed<FracBits>::kScale;
#endif

/// acc + k·x rounded to nearest, with the bits of the sum below one unit carried from call to call:
/// on return result + carry·2^-FracBits equals acc + k·x + carry_in·2^-FracBits exactly (carry is
/// the remainder in units of epsilon(), in [−1/2, 1/2]; start it at 0). A running sum of many
/// small products, such as the PID integral Σ Ki·h·e, then loses nothing to rounding: plain
/// acc += k * x would drop every product below half a unit. Saturates like +, then carry is 0.
/// Overloads the generic multiply_accumulate of pid.hpp.
namespace fixed_detail {
/// multiply_accumulate in 64-bit arithmetic on raw values: the reference (see below). Kept out of
/// line on AVR, where the 32-bit path nearly always applies, so that its register-hungry body
/// does not make every call pay for saving registers.
template <int FracBits>
#if defined(__AVR__)
__attribute__((noinline))
#endif
constexpr MacResult
multiply_accumulate_wide(int32_t acc, int32_t k, int32_t x, int32_t carry) {
  // In units of 2^(−2·FracBits): |acc| <= 2^(31+F), |k·x| <= 2^62, |carry| <= 2^(F−1) < 2^63.
  constexpr int64_t kOne = static_cast<int64_t>(1) << FracBits;
  const int64_t exact = static_cast<int64_t>(acc) * kOne + carry + static_cast<int64_t>(k) * x;
  const bool negative = exact < 0;
  const uint64_t m = negative ? static_cast<uint64_t>(-exact) : static_cast<uint64_t>(exact);
  const uint64_t q = (m + (static_cast<uint64_t>(kOne) >> 1)) >> FracBits;  // ties away from 0
  if (q > 2147483647u) {  // beyond the range (−2^31 itself is min(): saturated, carry dropped)
    return MacResult{negative ? kRaw32Min : kRaw32Max, 0, true};
  }
  const int64_t remainder = static_cast<int64_t>(m) - static_cast<int64_t>(q) * kOne;
  const int32_t result = static_cast<int32_t>(q);
  return MacResult{negative ? -result : result,
                   static_cast<int32_t>(negative ? -remainder : remainder), true};
}
}  // namespace fixed_detail

template <int FracBits>
constexpr Fixed<FracBits> multiply_accumulate(Fixed<FracBits> acc, Fixed<FracBits> k,
                                              Fixed<FracBits> x, Fixed<FracBits>& carry) {
#if ARMKIT_FIXED_NARROW_ARITHMETIC
  // A zero product leaves acc and the carry as they are (mac_q16's first case), tested here so
  // that a PID's idle terms (Kt·(u − v) while unsaturated, a zero gain) cost no call.
  if (FracBits == 16 && (k.raw() == 0 || x.raw() == 0) && carry.raw() < fixed_detail::kHalf16 &&
      carry.raw() > -fixed_detail::kHalf16 && acc.raw() != fixed_detail::kRaw32Min) {
    return acc;
  }
  const fixed_detail::MacResult narrow =
      FracBits == 16 ? fixed_detail::mac_q16_fast(acc.raw(), k.raw(), x.raw(), carry.raw())
                     : fixed_detail::MacResult{};
#else
  const fixed_detail::MacResult narrow{};
#endif
  const fixed_detail::MacResult r = narrow.ok ? narrow
                                              : fixed_detail::multiply_accumulate_wide<FracBits>(
                                                    acc.raw(), k.raw(), x.raw(), carry.raw());
  carry = Fixed<FracBits>::from_raw(r.carry);
  return Fixed<FracBits>::from_raw(r.result);
}

/// Q15.16: 16 integer bits (with the sign), 16 fractional bits; range about ±32768, step 1.5e-5.
using Q16 = Fixed<16>;

}  // namespace armkit
