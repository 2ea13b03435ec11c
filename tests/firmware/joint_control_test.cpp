// The firmware's run-time-gain controllers (firmware/src/joint_control.hpp) on the host: each mode
// against a double-precision model of the same formulas (docs/protocol.md, GAINS_SET), the gain
// conversions, the derivative on the measurement (no kick on a reference step), the integral's
// zone and limit, the output clamp, the reference half of Kd·de/dt (kr·v in PID, kd·v in
// hybrid) and the feedforward outside the clamp.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "joint_control.hpp"

namespace armkit::firmware {
namespace {

constexpr double kQ16 = 65536.0;

int32_t q16(double rad) {
  return static_cast<int32_t>(std::lround(rad * kQ16));
}

// The same controller in doubles: P + I + D + R clamped, + ff + kv·v in hybrid.
struct Model {
  double kp, ki, kd, kv, kr;
  double integral = 0.0, previous = 0.0, derivative = 0.0;
  double step(uint8_t mode, double r, double y, double v_per_ms, double ff) {
    const double dy = y - previous;
    previous = y;
    if (mode == proto::kControlOpenLoop) return 0.0;
    const double e = r - y - kLagMs * v_per_ms;
    if (std::abs(e) <= kIntegrationZone / kQ16)
      integral =
          std::clamp(integral + ki * 1e-3 * e, -kIntegralLimit / kQ16, kIntegralLimit / kQ16);
    derivative += (-kd / 1e-3 * dy - derivative) / 16.0;
    const double reference_half = (mode == proto::kControlHybrid ? kd : kr) / 1e-3 * v_per_ms;
    double u = std::clamp(kp * std::clamp(e, -0.5, 0.5) + integral + derivative + reference_half,
                          -kCorrectionLimit / kQ16, kCorrectionLimit / kQ16);
    if (mode == proto::kControlHybrid) u += ff + kv / 1e-3 * v_per_ms;
    return u;
  }
};

TEST(JointControl, GainConversionsAndLimits) {
  const proto::Gains d = default_gains(1);
  EXPECT_TRUE(gains_valid(d));
  const LoopGains l = gains_to_loop(d);
  EXPECT_EQ(l.kp, 19661);    // 0.3·2^16
  EXPECT_EQ(l.ki_dt, 393);   // 6/s · 1 ms · 2^16
  EXPECT_EQ(l.kd_h, 5121);   // 0.02 s / 1 ms · 2^8
  EXPECT_EQ(l.kv_ms, 2559);  // 10 ms · 2^8
  EXPECT_EQ(l.kr_ms, 5121);  // 20 ms · 2^8
  EXPECT_EQ(default_gains(0).kd, 0) << "no measured derivative on the light servos";
  EXPECT_EQ(default_gains(2).kd, 1311);
  for (uint8_t j = 0; j < 6; ++j)
    EXPECT_EQ(default_gains(j).kr, 1311) << "the PID's reference half on every joint: " << int(j);
  EXPECT_FALSE(gains_valid({0, 0, 0, 0, 6555})) << "kr ≤ 0.1 s";
  EXPECT_FALSE(gains_valid({0, 0, 0, 0, -1})) << "kr ≥ 0";
  EXPECT_FALSE(gains_valid({65536, 0, 0, 0, 0})) << "kp < 1";
  EXPECT_FALSE(gains_valid({0, 51 * 65536, 0, 0, 0})) << "ki ≤ 50/s";
  EXPECT_FALSE(gains_valid({0, 0, 6555, 0, 0})) << "kd ≤ 0.1 s";
  EXPECT_FALSE(gains_valid({0, 0, 0, -1, 0})) << "kv ≥ 0";
  EXPECT_TRUE(gains_valid({65535, 50 * 65536, 6554, 6554, 6554}));
}

// Long random runs of each mode, within the fixed-point rounding of the double model.
TEST(JointControl, EachModeFollowsTheFormulas) {
  for (const uint8_t mode : {proto::kControlOpenLoop, proto::kControlPid, proto::kControlHybrid}) {
    const proto::Gains g{q16(0.3), q16(6.0), q16(0.02), q16(0.01), q16(0.03)};
    const LoopGains lg = gains_to_loop(g);
    Model ref{0.3, 6.0, 0.02, 0.01, 0.03};
    JointControl dut;
    std::mt19937 rng(7 + mode);
    std::normal_distribution<double> noise(0.0, 0.002);
    double y = 0.1;
    reset_control(dut, q16(y));
    ref.previous = q16(y) / kQ16;
    double worst = 0.0;
    for (int k = 0; k < 20000; ++k) {
      const double t = 1e-3 * k;
      const double r = 0.1 + 0.3 * std::sin(0.7 * t);
      const double v = 0.3 * 0.7 * std::cos(0.7 * t) * 1e-3;  // rad per ms
      y += 0.05 * (r - y) + noise(rng);                       // a lagging, noisy joint
      const double ff = 0.01 * std::sin(1.3 * t);
      const int32_t rq = q16(r), yq = q16(y);
      const auto vq = static_cast<int16_t>(std::lround(v * kQ16));
      const int32_t u = control_step(dut, lg, mode, rq, yq, vq, q16(ff));
      const double expected = ref.step(mode, rq / kQ16, yq / kQ16, vq / kQ16, q16(ff) / kQ16);
      worst = std::max(worst, std::abs(u / kQ16 - expected));
      if (mode == proto::kControlOpenLoop) {
        ASSERT_EQ(u, 0);
      }
    }
    // The gains rounded to their fixed-point forms and the 16-bit derivative filter: within 20
    // Q16 units (0.3 mrad) of the double model.
    EXPECT_LT(worst, 3e-4) << "mode " << int(mode);
  }
}

// A reference step: the derivative acts on the measurement, so the correction does not jump.
TEST(JointControl, NoDerivativeKickOnAReferenceStep) {
  const LoopGains lg = gains_to_loop({0, 0, q16(0.05), 0, 0});
  JointControl c;
  reset_control(c, 0);
  EXPECT_EQ(control_step(c, lg, proto::kControlPid, 0, 0, 0, 0), 0);
  EXPECT_EQ(control_step(c, lg, proto::kControlPid, q16(0.3), 0, 0, 0), 0) << "r steps, y does not";
  // y moves up: the derivative brakes (negative).
  EXPECT_LT(control_step(c, lg, proto::kControlPid, q16(0.3), q16(0.01), 0, 0), 0);
}

// The PID's reference half of Kd·de/dt on a joint without the measured derivative (a light
// servo's default gains): a joint that follows a moving reference exactly (its filtered reading
// kLagMs behind) still gets kr·v, which the servo's own lag behind a moving command needs.
TEST(JointControl, ThePidFeedsTheReferenceHalfOfItsDerivativeOnEveryJoint) {
  const LoopGains lg = gains_to_loop(default_gains(0));
  ASSERT_EQ(lg.kd_h, 0);
  JointControl c;
  const int16_t v = 131;  // Q16 rad per ms: 2 rad/s
  reset_control(c, -kLagMs * v);
  int32_t u = 0;
  for (int k = 1; k <= 50; ++k) {
    const int32_t r = k * v;
    u = control_step(c, lg, proto::kControlPid, r, r - kLagMs * v, v, 0);
  }
  // kr·v = 20 ms · 131 = 2620 Q16 (0.04 rad); e = 0, so no P and no integral.
  EXPECT_NEAR(u, 2620, 2);
  // The reference half goes with the motion: 0 once the reference stops.
  EXPECT_EQ(control_step(c, lg, proto::kControlPid, 50 * v, 50 * v, 0, 0), 0);
}

// In hybrid the reference half acts where the measurement half does (kd) and cancels its braking
// on a joint that follows the reference: D + R = kd·de/dt → 0, leaving ff + kv·v. On a joint
// without the measured derivative there is none (the host's feedforward carries the servo's lag),
// whatever kr.
TEST(JointControl, TheHybridsDerivativeActsOnTheErrorRateNotOnTheMotion) {
  const int16_t v = 131;
  const int32_t ff = 500;
  for (const uint8_t joint : {uint8_t{1}, uint8_t{0}}) {
    const LoopGains lg = gains_to_loop(default_gains(joint));
    JointControl c;
    reset_control(c, -kLagMs * v);
    int32_t u = 0;
    for (int k = 1; k <= 300; ++k) {
      const int32_t r = k * v;
      u = control_step(c, lg, proto::kControlHybrid, r, r - kLagMs * v, v, ff);
    }
    const int32_t kv_v = (v * lg.kv_ms) >> 8;
    // The measurement half, filtered with 16 ms, has settled at −kd·v after 300 ms.
    EXPECT_NEAR(u, ff + kv_v, 4) << "joint " << int(joint);
  }
}

// The integral runs only inside the zone and stays within its limit; the output is clamped, the
// hybrid's feedforward and velocity term are added outside the clamp.
TEST(JointControl, IntegralZoneLimitAndClamp) {
  const LoopGains lg = gains_to_loop({0, q16(50.0), 0, q16(0.1), 0});
  JointControl c;
  reset_control(c, 0);
  for (int k = 0; k < 100; ++k) control_step(c, lg, proto::kControlPid, q16(0.2), 0, 0, 0);
  EXPECT_EQ(c.integral, 0) << "|e| = 0.2 rad is outside the 0.035 rad zone";
  for (int k = 0; k < 5000; ++k) control_step(c, lg, proto::kControlPid, q16(0.03), 0, 0, 0);
  EXPECT_EQ(c.integral >> 16, kIntegralLimit);
  const LoopGains big = gains_to_loop({65535, 0, 0, q16(0.1), 0});
  JointControl d;
  reset_control(d, 0);
  EXPECT_EQ(control_step(d, big, proto::kControlPid, q16(0.45), 0, 0, 0), kCorrectionLimit);
  reset_control(d, 0);
  const int32_t u = control_step(d, big, proto::kControlHybrid, q16(0.45), 0, 100, q16(0.05));
  // The clamped PID, then ff and kv·v = 100 ms · 100 Q16 units per ms outside the clamp.
  EXPECT_NEAR(u, kCorrectionLimit + q16(0.05) + 10000, 2);
}

}  // namespace
}  // namespace armkit::firmware
