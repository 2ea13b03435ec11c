// The 32-bit arithmetic of Fixed (ARMKIT_FIXED_NARROW_ARITHMETIC, the default on AVR) against the
// 64-bit reference, bit for bit: seeded random sweeps over operands of every magnitude plus the
// edges (0, ±1, ±2^15, ±2^16, ±2^31, the saturation thresholds). The reference is written out
// here in 64-bit arithmetic (the definition: round to nearest, ties away from zero, saturate), so
// it does not depend on which path fixed_point.hpp compiled. pid_test.cpp also runs with the
// narrow path forced on (CTest armkit_control_narrow_tests).

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "armkit/control/fixed_point.hpp"

namespace armkit {
namespace {

constexpr int64_t kMax = 2147483647;
constexpr int64_t kMin = -kMax - 1;

int32_t ref_saturate(int64_t v) {
  return static_cast<int32_t>(v > kMax ? kMax : (v < kMin ? kMin : v));
}

// round(p / 2^16), ties away from zero, saturated.
int32_t ref_mul(int32_t a, int32_t b) {
  const int64_t p = int64_t{a} * b;
  const uint64_t m = p < 0 ? static_cast<uint64_t>(-p) : static_cast<uint64_t>(p);
  const uint64_t q = (m + 0x8000u) >> 16;
  if (p < 0) return q >= uint64_t{1} << 31 ? static_cast<int32_t>(kMin) : -static_cast<int32_t>(q);
  return q >= static_cast<uint64_t>(kMax) ? static_cast<int32_t>(kMax) : static_cast<int32_t>(q);
}

struct Mac {
  int32_t result;
  int32_t carry;
};
// acc·2^16 + carry + k·x rounded to a multiple of 2^16 (ties away), remainder carried; beyond
// the range: saturated with the carry dropped.
Mac ref_mac(int32_t acc, int32_t k, int32_t x, int32_t carry) {
  const int64_t exact = int64_t{acc} * 65536 + carry + int64_t{k} * x;
  const uint64_t m = exact < 0 ? static_cast<uint64_t>(-exact) : static_cast<uint64_t>(exact);
  const uint64_t q = (m + 0x8000u) >> 16;
  if (q > static_cast<uint64_t>(kMax)) {
    return {static_cast<int32_t>(exact < 0 ? kMin : kMax), 0};
  }
  const int64_t rem = static_cast<int64_t>(m) - static_cast<int64_t>(q) * 65536;
  const int32_t r = static_cast<int32_t>(q);
  return exact < 0 ? Mac{-r, static_cast<int32_t>(-rem)} : Mac{r, static_cast<int32_t>(rem)};
}

// Operands spread over every magnitude: a random bit length, then random bits and sign, with the
// edge values mixed in.
class Operands {
 public:
  explicit Operands(uint32_t seed) : rng_(seed) {}
  int32_t next() {
    static const int64_t kEdges[] = {0,        1,        -1,         0x7FFF,      0x8000, -0x8000,
                                     0xFFFF,   0x10000,  -0x10000,   0x10001,     kMax,   kMin,
                                     kMax - 1, kMin + 1, 0x40000000, -0x40000000, 0xB504, 0xB505};
    if (rng_() % 8 == 0) return static_cast<int32_t>(kEdges[rng_() % std::size(kEdges)]);
    const int bits = static_cast<int>(rng_() % 32);
    const uint32_t mask = bits == 0 ? 0u : (0xFFFFFFFFu >> (32 - bits));
    const int64_t v = static_cast<int64_t>(rng_() & mask) * ((rng_() & 1) ? -1 : 1);
    return ref_saturate(v);
  }
  uint32_t raw() { return rng_(); }

 private:
  std::mt19937 rng_;
};

TEST(FixedNarrow, AddAndSubtractSaturateLikeTheReference) {
  Operands dut(11);
  for (int i = 0; i < 1000000; ++i) {
    const int32_t a = dut.next(), b = dut.next();
    ASSERT_EQ(fixed_detail::add_sat(a, b), ref_saturate(int64_t{a} + b)) << a << " + " << b;
    ASSERT_EQ(fixed_detail::sub_sat(a, b), ref_saturate(int64_t{a} - b)) << a << " - " << b;
  }
}

TEST(FixedNarrow, Q16ProductIsBitExact) {
  Operands dut(12);
  for (int i = 0; i < 2000000; ++i) {
    const int32_t a = dut.next(), b = dut.next();
    ASSERT_EQ(fixed_detail::mul_q16(a, b), ref_mul(a, b)) << a << " * " << b;
  }
  // Products at the saturation threshold and at exact ties.
  EXPECT_EQ(fixed_detail::mul_q16(0x8000, 0x8000 * 2), ref_mul(0x8000, 0x10000));
  EXPECT_EQ(fixed_detail::mul_q16(-0x8000 * 2, 0x10000 * 0x4000 / 0x4000),
            ref_mul(-0x10000, 0x10000));
  EXPECT_EQ(fixed_detail::mul_q16(static_cast<int32_t>(kMin), 0x10000), static_cast<int32_t>(kMin));
  EXPECT_EQ(fixed_detail::mul_q16(static_cast<int32_t>(kMin), -0x10000),
            static_cast<int32_t>(kMax));
  EXPECT_EQ(fixed_detail::mul_q16(1, 0x8000), 1);  // 0.5 ulp: away from zero
  EXPECT_EQ(fixed_detail::mul_q16(-1, 0x8000), -1);
  EXPECT_EQ(fixed_detail::mul_q16(1, 0x7FFF), 0);
}

TEST(FixedNarrow, Q16MultiplyAccumulateIsBitExactWhereItApplies) {
  Operands dut(13);
  int applied = 0;
  for (int i = 0; i < 2000000; ++i) {
    const int32_t acc = dut.next(), k = dut.next(), x = dut.next();
    // Carries as multiply_accumulate leaves them (|c| <= 2^15), now and then beyond.
    const int32_t carry =
        static_cast<int32_t>(dut.raw() % 65537) - 32768 +
        (dut.raw() % 16 == 0 ? static_cast<int32_t>(dut.raw() % 70000) - 35000 : 0);
    const fixed_detail::MacResult m = fixed_detail::mac_q16(acc, k, x, carry);
    if (!m.ok) continue;
    const int32_t r = m.result, c = m.carry;
    ++applied;
    const Mac ref = ref_mac(acc, k, x, carry);
    ASSERT_EQ(r, ref.result) << acc << " + " << k << " * " << x << " carry " << carry;
    ASSERT_EQ(c, ref.carry) << acc << " + " << k << " * " << x << " carry " << carry;
  }
  EXPECT_GT(applied, 500000);  // the fast path covers most operands
  // A controller's operands always qualify: Ki·h = 393 (Ki = 6/s at 1 kHz) times any error.
  Operands errors(14);
  for (int i = 0; i < 200000; ++i) {
    const int32_t acc = errors.next() / 2, x = errors.next();
    const int32_t carry = static_cast<int32_t>(errors.raw() % 65537) - 32768;
    const fixed_detail::MacResult m = fixed_detail::mac_q16(acc, 393, x, carry);
    ASSERT_TRUE(m.ok) << acc << " " << x;
    const Mac ref = ref_mac(acc, 393, x, carry);
    ASSERT_EQ(m.result, ref.result);
    ASSERT_EQ(m.carry, ref.carry);
  }
}

TEST(FixedNarrow, FixedUsesTheSelectedPath) {
  // Whichever path is compiled, the operators agree with the reference.
  Operands dut(15);
  for (int i = 0; i < 200000; ++i) {
    const int32_t a = dut.next(), b = dut.next(), acc = dut.next();
    ASSERT_EQ((Q16::from_raw(a) * Q16::from_raw(b)).raw(), ref_mul(a, b));
    ASSERT_EQ((Q16::from_raw(a) + Q16::from_raw(b)).raw(), ref_saturate(int64_t{a} + b));
    Q16 carry = Q16::from_raw(static_cast<int32_t>(dut.raw() % 65537) - 32768);
    const Mac ref = ref_mac(acc, a, b, carry.raw());
    const Q16 r =
        multiply_accumulate(Q16::from_raw(acc), Q16::from_raw(a), Q16::from_raw(b), carry);
    ASSERT_EQ(r.raw(), ref.result);
    ASSERT_EQ(carry.raw(), ref.carry);
  }
}

}  // namespace
}  // namespace armkit
