// The firmware's pure logic on the host: the joint arithmetic (firmware/src/joint_math.hpp)
// against double-precision oracles with error bounds derived from its roundings, and the fault
// monitors (firmware/src/safety.hpp) against the times docs/protocol.md and the brief give. The
// same sources are compiled for the ATmega2560 by the `firmware` target.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "joint_math.hpp"
#include "safety.hpp"

namespace armkit::firmware {
namespace {

constexpr double kQ16 = 65536.0;

// θ (Q16 rad) of a filtered reading (counts·32) for a calibration, in double.
double oracle_pot_q16(uint16_t filtered, int32_t adc_k, int32_t adc_d) {
  const double urad = adc_k / kQ16 * (filtered / 32.0 - adc_d / kQ16);
  return urad * 1e-6 * kQ16;
}

TEST(JointMath, PotAngleIsWithinTwoQ16UnitsOfTheExactMap) {
  std::mt19937 rng(21);
  std::uniform_int_distribution<int32_t> k_dist(120000000, 500000000);  // 1800..7600 µrad/count
  std::uniform_int_distribution<int32_t> d_dist(0, 1023 * 65536);
  for (int c = 0; c < 200; ++c) {
    int32_t adc_k = c == 0 ? kNominalAdcK : k_dist(rng);
    if (c % 3 == 2) adc_k = -adc_k;  // a pot wired the other way round
    const int32_t adc_d = c == 0 ? kNominalAdcD : d_dist(rng);
    const PotScale dut = make_pot_scale(adc_k, adc_d);
    for (uint32_t f = 0; f <= 32736; f += (c == 0 ? 1 : 7)) {
      const double exact = oracle_pot_q16(static_cast<uint16_t>(f), adc_k, adc_d);
      // Rounding: the gain to 2^-16 per unit (<= 0.25 over 32736 units), the fraction product
      // (0.5) and the offset (0.5).
      ASSERT_NEAR(pot_to_q16(static_cast<uint16_t>(f), dut), exact, 1.5)
          << "adc_k " << adc_k << " adc_d " << adc_d << " filtered " << f;
    }
  }
  // The nominal pot: 82 and 921 counts are ∓90°.
  const PotScale nominal = make_pot_scale(kNominalAdcK, kNominalAdcD);
  EXPECT_NEAR(pot_to_q16(82 * 32, nominal) / kQ16, -M_PI / 2, 1e-4);
  EXPECT_NEAR(pot_to_q16(921 * 32, nominal) / kQ16, M_PI / 2, 1e-4);
}

TEST(JointMath, PulseIsTheRoundedLinearMapClampedTo500To2500us) {
  std::mt19937 rng(22);
  std::uniform_int_distribution<int32_t> theta(-3 * 65536, 3 * 65536);
  std::uniform_int_distribution<int32_t> m_dist(40000000, 120000000);
  std::uniform_int_distribution<int32_t> c_dist(2000 * 65536, 4000 * 65536);
  int exact = 0;
  for (int i = 0; i < 200000; ++i) {
    const int32_t m = i < 1000 ? kNominalPwmM : m_dist(rng);
    const int32_t c = i < 1000 ? kNominalPwmC : c_dist(rng);
    const int32_t t = theta(rng);
    const double ticks = std::clamp(m / kQ16 * (t / kQ16) + c / kQ16, 1000.0, 5000.0);
    const uint16_t dut = pulse_ticks(t, m, c);
    ASSERT_LE(std::fabs(dut - ticks), 0.5 + 1.0 / 65536) << m << " " << c << " " << t;
    exact += dut == static_cast<uint16_t>(std::lround(ticks));
  }
  EXPECT_GT(exact, 199000);  // only near-ties round differently (the product is rounded first)
  EXPECT_EQ(pulse_ticks(0, kNominalPwmM, kNominalPwmC), 3000);
  EXPECT_EQ(pulse_ticks(static_cast<int32_t>(M_PI / 2 * kQ16), kNominalPwmM, kNominalPwmC), 5000);
  EXPECT_EQ(pulse_ticks(-static_cast<int32_t>(M_PI / 2 * kQ16), kNominalPwmM, kNominalPwmC), 1000);
  EXPECT_EQ(pulse_ticks(2147483647, kNominalPwmM, kNominalPwmC), kPulseMaxTicks);  // saturates
}

TEST(JointMath, UnitConversionsRoundToTheNearestUnit) {
  std::mt19937 rng(23);
  std::uniform_int_distribution<int32_t> urad(-10000000, 10000000);
  std::uniform_int_distribution<int32_t> velocity(-kVelocityMax, kVelocityMax);
  for (int i = 0; i < 200000; ++i) {
    const int32_t x = urad(rng);
    // Half a unit plus the multiplier's rounding: 2^50/10^6 = 1125899906.84 is used as
    // 1125899907, 1.4e-10 relative (0.024 Q24 units at 10 rad).
    const double slack = 1.5e-10 * std::fabs(x * 1e-6 * 16777216.0);
    ASSERT_NEAR(urad_to_q24(x), x * 1e-6 * 16777216.0, 0.5 + slack) << x;
    ASSERT_NEAR(urad_to_q16(x), x * 1e-6 * kQ16, 0.5 + slack) << x;
    const int32_t v = velocity(rng);
    // 2^60/10^9 = 1152921504.61 is used as 1152921505: 3.4e-10 relative.
    ASSERT_NEAR(urad_per_s_to_q24_per_ms(v), v * 1e-9 * 16777216.0,
                0.5 + 3.5e-10 * std::fabs(v * 1e-9 * 16777216.0))
        << v;
    const int32_t q = urad_to_q16(x);
    // Exact: the integer form of q·10^6/2^16, rounded.
    ASSERT_EQ(q16_to_urad(q), (int64_t{q} * 15625 + 512) >> 10) << q;
    const int32_t q24 = urad_to_q24(x);
    ASSERT_EQ(q24_to_q16(q24), static_cast<int32_t>(std::floor(q24 / 256.0 + 0.5))) << q24;
  }
  EXPECT_EQ(q16_to_urad(2147483647), 122070313);  // saturated far beyond any pot
}

// The SETPOINT path's one-product conversions against the exact ones, over their whole range.
TEST(JointMath, SmallProductConversionsStayWithinTheirBounds) {
  std::mt19937 rng(29);
  std::uniform_int_distribution<int32_t> urad(-10000000, 10000000);
  std::uniform_int_distribution<int32_t> velocity(-kVelocityMax, kVelocityMax);
  int32_t worst_q = 0, worst_v = 0;
  for (int i = 0; i < 200000; ++i) {
    const int32_t x = i < 3 ? (i - 1) * 10000000 : urad(rng);
    const int32_t dq = urad_to_q24_small(x) - urad_to_q24(x);
    ASSERT_LE(std::abs(dq), 2 + std::abs(x) * 57 / 10000000) << x;
    worst_q = std::max(worst_q, std::abs(dq));
    const int32_t v = i < 3 ? (i - 1) * kVelocityMax : velocity(rng);
    const int32_t dv = urad_per_s_to_q24_per_ms_small(v) - urad_per_s_to_q24_per_ms(v);
    ASSERT_LE(std::abs(dv), 2 + static_cast<int32_t>(1.1e-5 * std::abs(v) * 0.016777216)) << v;
    worst_v = std::max(worst_v, std::abs(dv));
  }
  EXPECT_LE(worst_q, 58);  // 3.4 µrad at 10 rad
  EXPECT_LE(worst_v, 12);
}

TEST(JointMath, RateLimiterMovesAtMostOneStepAndLandsOnTheTarget) {
  EXPECT_EQ(step_towards(0, 100, 30), 30);
  EXPECT_EQ(step_towards(0, -100, 30), -30);
  EXPECT_EQ(step_towards(90, 100, 30), 100);
  EXPECT_EQ(step_towards(-90, -100, 30), -100);
  int32_t x = 0;
  int steps = 0;
  while (x != 1000001) {
    x = step_towards(x, 1000001, 1000);
    ++steps;
  }
  EXPECT_EQ(steps, 1001);
}

// ---------------------------------------------------------------------------------------------

TEST(Safety, PotFaultAfterTwentyConsecutiveMilliseconds) {
  safety::JointMonitor dut;
  for (int ms = 1; ms < 20; ++ms) ASSERT_EQ(safety::check_pot(dut, 3), 0) << ms;
  EXPECT_EQ(safety::check_pot(dut, 3), kFaultPot);  // the 20th
  safety::JointMonitor again;
  for (int ms = 0; ms < 19; ++ms) safety::check_pot(again, 1020);
  EXPECT_EQ(safety::check_pot(again, 500), 0);  // one good reading restarts the count
  for (int ms = 1; ms < 20; ++ms) ASSERT_EQ(safety::check_pot(again, 1016), 0);
  EXPECT_EQ(safety::check_pot(again, 1016), kFaultPot);
  for (uint16_t ok : {8, 1015}) {  // the thresholds themselves are good readings
    safety::JointMonitor edge;
    for (int ms = 0; ms < 100; ++ms) ASSERT_EQ(safety::check_pot(edge, ok), 0);
  }
}

TEST(Safety, LimitsConvertToTheLoopUnits) {
  const proto::Limits given{-1000000, 1500000, 2000000, 200000};
  ASSERT_TRUE(safety::limits_valid(given));
  const safety::JointLimits dut = safety::make_limits(given);
  EXPECT_NEAR(dut.min_q24, -1.0 * 16777216, 1);
  EXPECT_NEAR(dut.max_q24, 1.5 * 16777216, 1);
  EXPECT_NEAR(dut.step_q24, 0.002 * 16777216, 1);  // 2 rad/s for 1 ms
  EXPECT_NEAR(dut.following_q16, 0.2 * kQ16, 1);
  EXPECT_NEAR(dut.low_q16, -1.1 * kQ16, 1);
  EXPECT_NEAR(dut.high_q16, 1.6 * kQ16, 1);
  EXPECT_NEAR(dut.window_travel_q16, 3.0 * 0.01 * kQ16, 1);  // (2 + max(1, 0.5)) rad/s · 10 ms
  proto::Limits bad = given;
  bad.max = bad.min;
  EXPECT_FALSE(safety::limits_valid(bad));
  bad = given;
  bad.vmax = 0;
  EXPECT_FALSE(safety::limits_valid(bad));
  bad.vmax = kVelocityMax + 1;
  EXPECT_FALSE(safety::limits_valid(bad));
  bad = given;
  bad.following = -1;
  EXPECT_FALSE(safety::limits_valid(bad));
  bad.following = 0;  // 0: the controllers' windows stay (FOLLOWING_SET)
  EXPECT_TRUE(safety::limits_valid(bad));
  EXPECT_EQ(safety::make_limits(bad).following_q16, 0) << "left for the caller to fill";
  bad = given;
  bad.min = -10000001;
  EXPECT_FALSE(safety::limits_valid(bad));
  EXPECT_TRUE(safety::limits_valid(safety::default_limits()));
}

// The following windows per controller (FOLLOWING_SET): each in (0, 10 rad], three warn bits.
TEST(Safety, FollowingWindowsAreCheckedAndDefaultToAWarningInOpenLoop) {
  const proto::Following d = safety::default_following();
  EXPECT_TRUE(safety::following_valid(d));
  EXPECT_EQ(d.window[proto::kControlOpenLoop], 261799);
  EXPECT_EQ(d.window[proto::kControlPid], 174533);
  EXPECT_EQ(d.window[proto::kControlHybrid], 174533);
  EXPECT_EQ(d.warn_only, 1 << proto::kControlOpenLoop);
  proto::Following bad = d;
  bad.window[1] = 0;
  EXPECT_FALSE(safety::following_valid(bad));
  bad = d;
  bad.window[2] = 10000001;
  EXPECT_FALSE(safety::following_valid(bad));
  bad = d;
  bad.warn_only = 8;
  EXPECT_FALSE(safety::following_valid(bad));
  bad.warn_only = 7;
  EXPECT_TRUE(safety::following_valid(bad));
}

TEST(Safety, TrackingFaultsAfterTheirPersistenceTimes) {
  const safety::JointLimits limits = safety::make_limits({-1000000, 1000000, 2000000, 200000});
  const int32_t q = static_cast<int32_t>(kQ16);
  {  // following error: 0.25 rad > 0.2 rad for 50 ms
    safety::JointMonitor dut;
    safety::reset_tracking(dut, 0);
    for (int ms = 1; ms < 50; ++ms) {
      ASSERT_EQ(safety::check_tracking(dut, limits, q / 4, 0) & kFaultFollowing, 0) << ms;
    }
    EXPECT_EQ(safety::check_tracking(dut, limits, q / 4, 0) & kFaultFollowing, kFaultFollowing);
  }
  {  // position: measured 1.2 rad > max + 0.1 rad for 20 ms (setpoint there: no following error)
    safety::JointMonitor dut;
    const int32_t beyond = q * 6 / 5;
    safety::reset_tracking(dut, beyond);
    for (int ms = 1; ms < 20; ++ms) {
      ASSERT_EQ(safety::check_tracking(dut, limits, beyond, beyond), 0) << ms;
    }
    EXPECT_EQ(safety::check_tracking(dut, limits, beyond, beyond), kFaultPositionLimit);
    safety::JointMonitor inside;  // 1.05 rad is within the tolerance
    for (int ms = 0; ms < 100; ++ms) {
      ASSERT_EQ(safety::check_tracking(inside, limits, q * 21 / 20, q * 21 / 20), 0);
    }
  }
  {  // speed: 4 rad/s (> 2 + 1 rad/s) for three 10 ms windows
    safety::JointMonitor dut;
    safety::reset_tracking(dut, 0);
    uint16_t faults = 0;
    int ms = 0;
    while (!(faults & kFaultVelocityLimit) && ms < 100) {
      ++ms;
      const int32_t y = static_cast<int32_t>(4.0 * ms * 1e-3 * kQ16);
      faults = safety::check_tracking(dut, limits, y, y);
    }
    EXPECT_EQ(ms, 30);
    safety::JointMonitor slow;  // 2.5 rad/s: within vmax + margin
    safety::reset_tracking(slow, 0);
    for (int t = 1; t <= 200; ++t) {
      const int32_t y = static_cast<int32_t>(2.5 * t * 1e-3 * kQ16);
      ASSERT_EQ(safety::check_tracking(slow, limits, y, y), 0) << t;
    }
  }
}

}  // namespace
}  // namespace armkit::firmware
