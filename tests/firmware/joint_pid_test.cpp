// The firmware's specialised PID (firmware/src/joint_pid.hpp) against the host's Pid<Q16> with the
// same coefficients: the same output, integral and saturation on every step of long random runs
// (errors inside and outside the integration zone, the integral charged to its limit, output
// saturation, extreme inputs, resets), for each period the firmware can be built with. The AVR
// build's assembly multiply is checked against the portable one in simavr
// (tests/firmware/joint_math_avr_check.cpp, CTest firmware.joint_math_avr_run).

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <random>

#include "armkit/control/fixed_point.hpp"
#include "armkit/control/pid.hpp"
#include "joint_pid.hpp"

namespace armkit::firmware {
namespace {

using armkit::Pid;
using armkit::Q16;

TEST(JointPid, SmallProductIsFixedsRoundedProduct) {
  std::mt19937 rng(31);
  std::uniform_int_distribution<int32_t> any(std::numeric_limits<int32_t>::min(),
                                             std::numeric_limits<int32_t>::max());
  std::uniform_int_distribution<int> bits(0, 31);
  const int32_t edges[] = {0,      1,       -1,       0x7FFF,     0x8000,      -0x8000,
                           0xFFFF, 0x10000, -0x10000, 0x7FFFFFFF, -0x7FFFFFFF, INT32_MIN};
  for (int i = 0; i < 2000000; ++i) {
    const auto k = static_cast<uint16_t>(i < 144 ? edges[i % 12] & 0x7FFF : any(rng) & 0x7FFF);
    int32_t v = i < 144 ? edges[i / 12] : any(rng);
    if (i >= 144 && i % 2) v >>= bits(rng);  // every magnitude
    const int32_t expected = (Q16::from_raw(k) * Q16::from_raw(v)).raw();
    ASSERT_EQ(pid_detail::mul_small_q16(k, v), expected) << k << " · " << v;
  }
}

// One run of `steps` steps of both controllers on the same inputs; `zone` scales how far the
// measurement strays from the setpoint (in Q16 units), so that runs stay inside the integration
// zone, cross it, or saturate the output.
template <uint8_t PeriodMs>
void compare_run(uint32_t seed, int steps, int32_t spread) {
  std::mt19937 rng(seed);
  Pid<Q16> ref(joint_pid_coefficients(PeriodMs));
  ref.reset(Q16());
  JointPid<PeriodMs> dut;
  dut.reset();
  std::uniform_int_distribution<int32_t> position(-10 * 65536, 10 * 65536);
  std::uniform_int_distribution<int32_t> offset(-spread, spread);
  std::uniform_int_distribution<int32_t> any(std::numeric_limits<int32_t>::min(),
                                             std::numeric_limits<int32_t>::max());
  std::uniform_int_distribution<int> event(0, 999);
  int32_t r = position(rng);
  int32_t bias = offset(rng);  // a steady error: charges the integral towards its limit
  for (int k = 0; k < steps; ++k) {
    const int e = event(rng);
    if (e < 5) {
      r = position(rng);
    } else if (e < 10) {
      bias = offset(rng);
    } else if (e == 10) {
      const int32_t y0 = position(rng);
      ref.reset(Q16::from_raw(y0));
      dut.reset();
    }
    r += offset(rng) / 16;
    int32_t y = r - bias + offset(rng) / 8;
    if (e == 11) y = any(rng);  // extreme inputs: saturating differences
    if (e == 12) r = any(rng);
    const Q16 out_ref = ref.step(Q16::from_raw(r), Q16::from_raw(y));
    const Q16 out_dut = dut.step(Q16::from_raw(r), Q16::from_raw(y));
    ASSERT_EQ(out_dut.raw(), out_ref.raw()) << "step " << k << " r " << r << " y " << y;
    ASSERT_EQ(dut.integral().raw(), ref.integral().raw()) << "step " << k;
  }
}

TEST(JointPid, StepIsPidQ16sStepAtOneMillisecond) {
  for (uint32_t seed = 0; seed < 40; ++seed) {
    compare_run<1>(seed, 50000, 1200);    // inside the zone (2294) most of the time
    compare_run<1>(seed, 50000, 6000);    // crossing it
    compare_run<1>(seed, 20000, 200000);  // far outside, saturated output
  }
}

TEST(JointPid, StepIsPidQ16sStepAtTwoAndThreeMilliseconds) {
  for (uint32_t seed = 0; seed < 20; ++seed) {
    compare_run<2>(seed, 50000, 1200);
    compare_run<2>(seed, 50000, 6000);
    compare_run<3>(seed, 50000, 1200);
    compare_run<3>(seed, 50000, 200000);
  }
}

TEST(JointPid, IntegralReachesItsLimitAndHoldsTheCarry) {
  // A steady error of 0.03 rad (inside the 0.035 rad zone) charges the integral to 0.07 rad.
  Pid<Q16> ref(joint_pid_coefficients(1));
  ref.reset(Q16());
  JointPid<1> dut;
  dut.reset();
  const Q16 r = Q16::from_raw(1966);
  for (int k = 0; k < 2000; ++k) {
    ASSERT_EQ(dut.step(r, Q16()).raw(), ref.step(r, Q16()).raw()) << k;
    ASSERT_EQ(dut.integral().raw(), ref.integral().raw()) << k;
  }
  EXPECT_EQ(dut.integral().raw(), joint_pid_coefficients(1).integral_max.raw());
  // A tiny error accumulates through the carry only: 393·3 per step, one unit per ~55 steps.
  dut.reset();
  ref.reset(Q16());
  const Q16 tiny = Q16::from_raw(3);
  for (int k = 0; k < 1000; ++k) {
    ASSERT_EQ(dut.step(tiny, Q16()).raw(), ref.step(tiny, Q16()).raw()) << k;
  }
  EXPECT_EQ(dut.integral().raw(), ref.integral().raw());
  EXPECT_GT(dut.integral().raw(), 15);
}

}  // namespace
}  // namespace armkit::firmware
