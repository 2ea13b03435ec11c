// The PID core and the fixed-point type against closed-form oracles: exact discrete responses of
// first-order and integrator plants, the derivative filter's exponential, anti-windup trajectories
// while saturated, integer oracles for the fixed-point arithmetic and a bound derived from the
// quantisation for the Q16 controller. The hot path (step) is checked to allocate nothing.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "armkit/control/fixed_point.hpp"
#include "armkit/control/pid.hpp"

namespace armkit {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kLsb = 1.0 / 65536.0;  // one Q16 raw unit

// ẏ = (−y + u)/τ with u held constant over each period h (zero-order hold), discretised exactly:
// y_{k+1} = φ·y_k + (1 − φ)·u_k, φ = e^(−h/τ).
struct FirstOrderPlant {
  FirstOrderPlant(double tau_s, double dt_s, double y0) : phi(std::exp(-dt_s / tau_s)), y(y0) {}
  double step(double u) { return y = phi * y + (1.0 - phi) * u; }
  double phi;
  double y;
};

// ẏ = u + d with u, d held over each period, discretised exactly: y_{k+1} = y_k + h·(u_k + d).
struct IntegratorPlant {
  double h;
  double y = 0.0;
  double step(double u, double d = 0.0) { return y += h * (u + d); }
};

// ---------------------------------------------------------------------------------------------
// Configuration checks.

TEST(PidConfig, ValidateNamesTheField) {
  PidConfig c;
  ASSERT_NE(validate(c), nullptr);
  EXPECT_STREQ(validate(c), "PidConfig: dt_s must be finite and > 0");  // no default period
  c.dt_s = 0.001;
  EXPECT_EQ(validate(c), nullptr);  // everything else has a usable default
  PidConfig bad = c;
  bad.kp = -1.0;
  EXPECT_STREQ(validate(bad), "PidConfig: kp must be finite and >= 0");
  bad = c;
  bad.ki = std::nan("");
  EXPECT_STREQ(validate(bad), "PidConfig: ki must be finite and >= 0");
  bad = c;
  bad.kd = kInf;
  EXPECT_STREQ(validate(bad), "PidConfig: kd must be finite and >= 0");
  bad = c;
  bad.derivative_filter_s = -0.1;
  EXPECT_STREQ(validate(bad), "PidConfig: derivative_filter_s must be finite and >= 0");
  bad = c;
  bad.setpoint_weight = std::nan("");
  EXPECT_STREQ(validate(bad), "PidConfig: setpoint_weight must be finite and >= 0");
  bad = c;
  bad.out_min = 1.0;
  bad.out_max = 1.0;
  EXPECT_STREQ(validate(bad), "PidConfig: out_min must be < out_max (and neither NaN)");
  bad = c;
  bad.out_max = std::nan("");
  EXPECT_STREQ(validate(bad), "PidConfig: out_min must be < out_max (and neither NaN)");
  bad = c;
  bad.integral_limit = -1.0;
  EXPECT_STREQ(validate(bad), "PidConfig: integral_limit must be >= 0 (infinity: none)");
  bad = c;
  bad.antiwindup_gain = 1001.0;  // Kt·h > 1
  EXPECT_STREQ(validate(bad), "PidConfig: antiwindup_gain must be >= 0 and at most 1/dt_s");
  bad.antiwindup_gain = 1000.0;  // Kt·h = 1: allowed
  EXPECT_EQ(validate(bad), nullptr);
  bad = c;
  bad.dt_s = kInf;
  EXPECT_STREQ(validate(bad), "PidConfig: dt_s must be finite and > 0");
}

TEST(PidConfig, InvalidConfigGivesAControllerThatOutputsZero) {
  PidConfig c{.kp = 5.0, .ki = 1.0};  // dt_s missing
  Pid<double> dut(c);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(dut.step(1.0, 0.0, 2.0), 0.0);
  EXPECT_EQ(dut.integral(), 0.0);
}

TEST(PidConfig, CoefficientsAreTheProductsTheStepNeeds) {
  const PidConfig c{.kp = 2.0,
                    .ki = 3.0,
                    .kd = 0.5,
                    .derivative_filter_s = 0.04,
                    .setpoint_weight = 0.25,
                    .out_min = -4.0,
                    .out_max = 5.0,
                    .integral_limit = 3.5,
                    .dt_s = 0.01,
                    .antiwindup_gain = 20.0};
  const auto k = PidCoefficients<double>::from_config(c);
  const double a = std::exp(-0.01 / 0.04);
  EXPECT_DOUBLE_EQ(k.kp, 2.0);
  EXPECT_DOUBLE_EQ(k.b_kp, 0.5);
  EXPECT_DOUBLE_EQ(k.ki_dt, 0.03);
  EXPECT_NEAR(k.d_pole, a, 1e-15);
  EXPECT_NEAR(k.d_gain, 0.5 * (1.0 - a) / 0.01, 1e-13);
  EXPECT_DOUBLE_EQ(k.kt_dt, 0.2);
  EXPECT_EQ(k.out_min, -4.0);
  EXPECT_EQ(k.out_max, 5.0);
  EXPECT_EQ(k.integral_min, -3.5);
  EXPECT_EQ(k.integral_max, 3.5);
  EXPECT_TRUE(k.back_calculation);
  // Computable at compile time (firmware puts them in flash).
  constexpr auto kq = PidCoefficients<Q16>::from_config(PidConfig{.kp = 1.5, .dt_s = 0.01});
  static_assert(kq.b_kp.raw() == 98304 && kq.out_max == Q16::max() && !kq.back_calculation);
}

TEST(PidConfig, SeriesExponentialsMatchLibm) {
  // The header cannot use <cmath> (AVR): its e^(−x) and 1 − e^(−x) against libm, within 1e-15
  // relative (a few ulp; the largest error found is printed).
  double worst = 0.0;
  for (double x = 0.0; x < 50.0; x = x * 1.07 + 1e-9) {
    const double e = std::exp(-x), om = -std::expm1(-x);
    EXPECT_NEAR(detail::exp_neg(x), e, 1e-15 * e) << x;
    EXPECT_NEAR(detail::one_minus_exp_neg(x), om, 1e-15 * om) << x;
    worst = std::max({worst, std::abs(detail::exp_neg(x) - e) / e,
                      x > 0.0 ? std::abs(detail::one_minus_exp_neg(x) - om) / om : 0.0});
  }
  std::printf("series exponentials: worst relative error %.2g\n", worst);
  EXPECT_EQ(detail::exp_neg(800.0), 0.0);
  EXPECT_EQ(detail::one_minus_exp_neg(800.0), 1.0);
}

// ---------------------------------------------------------------------------------------------
// Closed-loop responses against closed forms.

TEST(Pid, ProportionalOnFirstOrderPlantMatchesTheDiscreteClosedForm) {
  // u_k = Kp·(r − y_k), y_{k+1} = φ·y_k + (1 − φ)·u_k  ⇒  y_{k+1} = λ·y_k + (1 − φ)·Kp·r with
  // λ = φ − (1 − φ)·Kp, so y_k = y∞ + (y0 − y∞)·λ^k and y∞ = Kp/(1 + Kp)·r.
  const double kp = 3.0, tau = 0.2, h = 0.01, r = 1.5, y0 = 0.25;
  Pid<double> dut(PidConfig{.kp = kp, .dt_s = h});
  FirstOrderPlant plant(tau, h, y0);
  dut.reset(y0);
  const double lambda = plant.phi - (1.0 - plant.phi) * kp;
  const double y_inf = kp / (1.0 + kp) * r;
  for (int k = 0; k <= 600; ++k) {
    const double expected = y_inf + (y0 - y_inf) * std::pow(lambda, k);
    ASSERT_NEAR(plant.y, expected, 1e-12) << "k = " << k;
    const double u = dut.step(r, plant.y);
    ASSERT_NEAR(u, kp * (r - plant.y), 1e-15);
    plant.step(u);
  }
  EXPECT_NEAR(plant.y, y_inf, 1e-12);  // the P-only offset: r − y∞ = r/(1 + Kp)
  EXPECT_EQ(dut.derivative(), 0.0);
  EXPECT_FALSE(dut.saturated());
}

// PI on ẏ = u: the error e = r − y and the integral obey x_{k+1} = A·x_k with
// A = [[1 − h·Kp, −h], [Ki·h, 1]], characteristic polynomial z² − (2 − h·Kp)·z + (1 − h·Kp +
// Ki·h²), so e_k = c1·z1^k + c2·z2^k with c1 + c2 = e0 and c1·z1 + c2·z2 = e1 = (1 − h·Kp)·e0.
void expect_pi_integrator_closed_form(double kp, double ki, double h) {
  SCOPED_TRACE(testing::Message() << "kp " << kp << " ki " << ki);
  using C = std::complex<double>;
  const double r = 1.0;
  const C trace(2.0 - h * kp), det(1.0 - h * kp + ki * h * h);
  const C root = std::sqrt(trace * trace - 4.0 * det);
  const C z1 = (trace + root) / 2.0, z2 = (trace - root) / 2.0;
  ASSERT_LT(std::max(std::abs(z1), std::abs(z2)), 1.0);  // the discrete loop is stable
  const C e0(r), e1((1.0 - h * kp) * r);
  const C c1 = (e1 - z2 * e0) / (z1 - z2), c2 = e0 - c1;
  Pid<double> dut(PidConfig{.kp = kp, .ki = ki, .dt_s = h});
  IntegratorPlant plant{h};
  dut.reset(0.0);
  for (int k = 0; k <= 4000; ++k) {
    const double e = (c1 * std::pow(z1, k) + c2 * std::pow(z2, k)).real();
    ASSERT_NEAR(plant.y, r - e, 1e-12) << "k = " << k;
    plant.step(dut.step(r, plant.y));
  }
  EXPECT_NEAR(plant.y, r, 1e-9);  // zero steady-state error
}

TEST(Pid, ProportionalIntegralOnIntegratorMatchesTheDiscreteClosedForm) {
  expect_pi_integrator_closed_form(4.0, 3.0, 0.01);   // two real poles, 0.99 and 0.97
  expect_pi_integrator_closed_form(2.0, 50.0, 0.01);  // complex poles, damping about 0.14
}

TEST(Pid, IntegralRejectsAConstantLoadDisturbance) {
  // ẏ = u + d: in steady state u = −d, and with e = 0 the whole output is the integral term.
  const double d = 0.7;
  Pid<double> dut(PidConfig{.kp = 4.0, .ki = 3.0, .dt_s = 0.01});
  IntegratorPlant plant{0.01};
  dut.reset(0.0);
  for (int k = 0; k < 6000; ++k) plant.step(dut.step(0.0, plant.y), d);
  EXPECT_NEAR(plant.y, 0.0, 1e-9);
  EXPECT_NEAR(dut.integral(), -d, 1e-9);
  EXPECT_NEAR(dut.last_output(), -d, 1e-9);
}

// ---------------------------------------------------------------------------------------------
// Derivative on the measurement.

TEST(Pid, SetpointStepGivesNoDerivativeKick) {
  const double kp = 2.0, kd = 0.5, b = 0.6;
  Pid<double> dut(PidConfig{
      .kp = kp, .kd = kd, .derivative_filter_s = 0.02, .setpoint_weight = b, .dt_s = 0.001});
  dut.reset(0.0);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(dut.step(0.0, 0.0), 0.0);
  EXPECT_EQ(dut.step(1.0, 0.0), b * kp);  // the jump is b·Kp·Δr and nothing else
  EXPECT_EQ(dut.derivative(), 0.0);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(dut.step(1.0, 0.0), b * kp);
}

TEST(Pid, MeasurementStepKickDecaysWithTheFilterPole) {
  // A measurement step Δy at k = 0: D_k = −Kd·(1 − a)/h·Δy·a^k, a = e^(−h/Tf).
  const double kd = 0.5, tf = 0.02, h = 0.001, dy = 0.3;
  Pid<double> dut(PidConfig{.kd = kd, .derivative_filter_s = tf, .dt_s = h});
  dut.reset(0.0);
  const double a = std::exp(-h / tf);
  for (int k = 0; k < 200; ++k) {
    const double u = dut.step(0.0, dy);
    ASSERT_NEAR(u, -kd * (1.0 - a) / h * dy * std::pow(a, k), 1e-12) << k;
    ASSERT_EQ(u, dut.derivative());
  }
}

TEST(Pid, RampMeasurementGivesTheFilteredDerivativeWithItsTimeConstant) {
  // y = s·t: the filtered derivative term is −Kd·s·(1 − e^(−t/Tf)) at every sample (the
  // continuous first-order filter's ramp response), converging to −Kd·s.
  const double kd = 0.3, tf = 0.05, h = 0.001, slope = 2.0;
  Pid<double> dut(PidConfig{.kd = kd, .derivative_filter_s = tf, .dt_s = h});
  dut.reset(0.0);
  for (int k = 1; k <= 1000; ++k) {
    const double t = k * h;
    dut.step(0.0, slope * t);
    ASSERT_NEAR(dut.derivative(), -kd * slope * (1.0 - std::exp(-t / tf)), 1e-12) << k;
    if (k == 50) {  // t = Tf: 1 − 1/e of the way
      EXPECT_NEAR(dut.derivative() / (-kd * slope), 1.0 - std::exp(-1.0), 1e-12);
    }
  }
  EXPECT_NEAR(dut.derivative(), -kd * slope, 1e-8 * kd * slope);  // 20 time constants
  // Without the filter (Tf = 0) the backward difference is exact for a ramp from the first step.
  Pid<double> raw(PidConfig{.kd = kd, .dt_s = h});
  raw.reset(0.0);
  for (int k = 1; k <= 10; ++k) {
    raw.step(0.0, slope * k * h);
    EXPECT_NEAR(raw.derivative(), -kd * slope, 1e-12);
  }
}

TEST(Pid, FirstStepWithoutResetHasNoDerivativeKick) {
  Pid<double> dut(PidConfig{.kd = 1.0, .dt_s = 0.01});
  EXPECT_EQ(dut.step(0.0, 5.0), 0.0);
  EXPECT_NEAR(dut.step(0.0, 5.1), -1.0 * 0.1 / 0.01, 1e-9);
}

// ---------------------------------------------------------------------------------------------
// Output limits, feedforward, setpoint weighting.

TEST(Pid, OutputLimitsAndFeedforward) {
  Pid<double> dut(PidConfig{.kp = 1.0, .out_min = -2.0, .out_max = 3.0, .dt_s = 0.01});
  EXPECT_EQ(dut.step(10.0, 0.0), 3.0);
  EXPECT_TRUE(dut.saturated());
  EXPECT_EQ(dut.last_output(), 3.0);
  EXPECT_EQ(dut.step(-10.0, 0.0), -2.0);
  EXPECT_TRUE(dut.saturated());
  EXPECT_EQ(dut.step(1.0, 0.0), 1.0);
  EXPECT_FALSE(dut.saturated());
  EXPECT_EQ(dut.step(1.0, 0.5, 0.25), 0.75);  // P + feedforward
  EXPECT_EQ(dut.step(1.0, 0.0, 5.0), 3.0);    // the feedforward is inside the limits
  EXPECT_TRUE(dut.saturated());
  EXPECT_EQ(dut.step(1.0, 0.0, -1.0), 0.0);
  EXPECT_EQ(dut.step(0.0, 0.0, -7.0), -2.0);
  EXPECT_TRUE(dut.saturated());
  EXPECT_EQ(dut.step(3.0, 0.0), 3.0);  // exactly at the limit is not saturated
  EXPECT_FALSE(dut.saturated());
}

TEST(Pid, FeedforwardIsNotIntegratedAndFreezesTheIntegralWhenItSaturates) {
  Pid<double> dut(PidConfig{.ki = 10.0, .out_min = -1.0, .out_max = 1.0, .dt_s = 0.01});
  dut.reset(0.0);
  for (int k = 0; k < 100; ++k) dut.step(0.5, 0.5, 0.8);  // e = 0: only the feedforward
  EXPECT_EQ(dut.integral(), 0.0);
  EXPECT_EQ(dut.last_output(), 0.8);
  for (int k = 0; k < 100; ++k) dut.step(1.0, 0.5, 5.0);  // e > 0 but ff saturates upwards
  EXPECT_EQ(dut.integral(), 0.0);
  EXPECT_EQ(dut.step(1.0, 0.5, -5.0), -1.0);  // saturated downwards: e > 0 pulls back, integrate
  EXPECT_NEAR(dut.integral(), 10.0 * 0.01 * 0.5, 1e-15);
}

TEST(Pid, IntegralLimitClampsTheIntegralTerm) {
  Pid<double> dut(PidConfig{.ki = 10.0, .integral_limit = 0.4, .dt_s = 0.01});
  dut.reset(0.0, 5.0);
  EXPECT_EQ(dut.integral(), 0.4);
  for (int k = 0; k < 1000; ++k) dut.step(1.0, 0.0);
  EXPECT_EQ(dut.integral(), 0.4);
  EXPECT_EQ(dut.last_output(), 0.4);
  for (int k = 0; k < 1000; ++k) dut.step(-1.0, 0.0);
  EXPECT_EQ(dut.integral(), -0.4);
}

TEST(Pid, SetpointWeightShapesTheStepButNotTheSteadyState) {
  // First-order plant with unit gain, PI: in steady state y = r, u = r, so the integral term is
  // I∞ = u − (b·Kp·r − Kp·r) = r·(1 + (1 − b)·Kp) for every b. The first output is b·Kp·r.
  const double kp = 2.0, ki = 8.0, tau = 0.1, h = 0.001, r = 1.0;
  std::vector<double> overshoot;
  for (double b : {0.0, 0.5, 1.0}) {
    SCOPED_TRACE(b);
    Pid<double> dut(PidConfig{.kp = kp, .ki = ki, .setpoint_weight = b, .dt_s = h});
    FirstOrderPlant plant(tau, h, 0.0);
    dut.reset(0.0);
    EXPECT_NEAR(dut.step(r, plant.y), b * kp * r, 1e-15);
    plant.step(dut.last_output());
    double y_max = 0.0;
    for (int k = 0; k < 20000; ++k) {
      plant.step(dut.step(r, plant.y));
      y_max = std::max(y_max, plant.y);
    }
    EXPECT_NEAR(plant.y, r, 1e-9);
    EXPECT_NEAR(dut.integral(), r * (1.0 + (1.0 - b) * kp), 1e-9);
    overshoot.push_back(y_max - r);
  }
  EXPECT_LT(overshoot[0], overshoot[1]);  // b reduces the overshoot
  EXPECT_LT(overshoot[1], overshoot[2]);
}

// ---------------------------------------------------------------------------------------------
// Anti-windup: ẏ = u with |u| <= 1 (the actuator clamps), PI with Kp = 2, Ki = 1 (Ti = 2 s), a
// setpoint step to r from 0 that keeps the output saturated for about r seconds.

struct WindupRun {
  double overshoot = 0.0;         // max y − r
  double max_abs_integral = 0.0;  // over the whole run
  std::vector<double> integral;   // I_{k+1} after each step
  std::vector<bool> saturated;    // the controller's output was clamped (by it or the actuator)
};

WindupRun run_windup(PidConfig config, double r, bool expect_settled = true) {
  config.kp = 2.0;
  config.ki = 1.0;
  config.dt_s = 0.01;
  Pid<double> dut(config);
  IntegratorPlant plant{config.dt_s};
  dut.reset(0.0);
  WindupRun run;
  for (int k = 0; k < 10000; ++k) {  // 100 s
    const double v = dut.step(r, plant.y);
    const double u = std::clamp(v, -1.0, 1.0);  // the actuator
    plant.step(u);
    run.overshoot = std::max(run.overshoot, plant.y - r);
    run.max_abs_integral = std::max(run.max_abs_integral, std::abs(dut.integral()));
    run.integral.push_back(dut.integral());
    run.saturated.push_back(v != u || dut.saturated());
  }
  if (expect_settled) {
    EXPECT_NEAR(plant.y, r, 1e-6) << "settled after 100 s";
  }
  return run;
}

TEST(Pid, AntiWindupKeepsTheIntegralBoundedAndTheOvershootSmall) {
  const PidConfig naive{.dt_s = 0.01};  // no limits in the controller: it cannot know
  const PidConfig clamping{.out_min = -1.0, .out_max = 1.0, .dt_s = 0.01};
  // Kt = Ki/Kp = 1/Ti: while saturated the integral then tracks out_max − (terms ∝ e) exactly:
  // I_{k+1} = I_k + Ki·h·e + Kt·h·(1 − Kp·e − I_k) = I_k + Kt·h·(1 − I_k) ⇒ I_k = 1 − (1 − Kt·h)^k.
  const double kt = 0.5;
  const PidConfig back_calc{.out_min = -1.0, .out_max = 1.0, .dt_s = 0.01, .antiwindup_gain = kt};
  for (double r : {10.0, 20.0}) {
    SCOPED_TRACE(testing::Message() << "r = " << r);
    const WindupRun wound = run_windup(naive, r, /*expect_settled=*/false);
    const WindupRun cond = run_windup(clamping, r);
    const WindupRun back = run_windup(back_calc, r);
    // Conditional integration: frozen at 0 for as long as the output is saturated upwards.
    for (size_t k = 0; k < cond.integral.size() && cond.saturated[k]; ++k) {
      ASSERT_EQ(cond.integral[k], 0.0) << k;
    }
    // Back-calculation: the closed form above while saturated.
    size_t saturated_steps = 0;
    for (size_t k = 0; k < back.integral.size() && back.saturated[k]; ++k, ++saturated_steps) {
      ASSERT_NEAR(back.integral[k], 1.0 - std::pow(1.0 - kt * 0.01, k + 1.0), 1e-12) << k;
    }
    EXPECT_GT(saturated_steps, (r - 2.0) / 0.01);  // a long saturation: about r seconds
    // Bounded by the output limit whatever the saturation's length; the naive one winds up with
    // the length (Ki·∫e grows like r²/2).
    EXPECT_LE(cond.max_abs_integral, 1.0);
    EXPECT_LE(back.max_abs_integral, 1.0);
    EXPECT_GT(wound.max_abs_integral, 2.0 * r);
    // The overshoot after the limit releases, measured (printed below): r = 10: naive 8.17,
    // conditional 0.067, back-calculation 0.367; r = 20: 18.09, 0.068, 0.370. The naive one grows
    // with the saturation's length, the others do not.
    EXPECT_LT(cond.overshoot, 0.02 * wound.overshoot);
    EXPECT_LT(back.overshoot, 0.1 * wound.overshoot);
    std::printf(
        "r = %4.1f  overshoot: naive %.4f  conditional %.4f  back-calculation %.4f;  "
        "max |I|: naive %.2f  conditional %.3f  back-calculation %.3f\n",
        r, wound.overshoot, cond.overshoot, back.overshoot, wound.max_abs_integral,
        cond.max_abs_integral, back.max_abs_integral);
  }
}

// ---------------------------------------------------------------------------------------------
// Fixed point.

// Integer oracles, written independently of the implementation (division and remainder rather
// than magnitudes and shifts): round to nearest, ties away from zero, then saturate.
int64_t oracle_round_div(int64_t n, int64_t d) {
  int64_t q = n / d;
  const int64_t rem = n % d;
  if (2 * std::abs(rem) >= std::abs(d)) q += ((n < 0) == (d < 0)) ? 1 : -1;
  return q;
}
int32_t oracle_saturate(int64_t v) {
  return static_cast<int32_t>(std::clamp<int64_t>(v, INT32_MIN, INT32_MAX));
}

TEST(Fixed, ConversionsRoundToNearestAndSaturate) {
  static_assert(Q16(1.5).raw() == 98304 && Q16::from_int(-2).raw() == -131072);
  EXPECT_EQ(Q16(1.0).raw(), 65536);
  EXPECT_EQ(Q16(0.25f).raw(), 16384);
  EXPECT_EQ(Q16(0.49 * kLsb).raw(), 0);
  EXPECT_EQ(Q16(0.51 * kLsb).raw(), 1);
  EXPECT_EQ(Q16(0.5 * kLsb).raw(), 1);  // ties away from zero
  EXPECT_EQ(Q16(-0.5 * kLsb).raw(), -1);
  EXPECT_EQ(Q16(1.5 * kLsb).raw(), 2);
  EXPECT_EQ(Q16(-1.5 * kLsb).raw(), -2);
  EXPECT_EQ(Q16(-2.75 * kLsb).raw(), -3);
  EXPECT_EQ(Q16(-2.25 * kLsb).raw(), -2);
  EXPECT_EQ(Q16(0.49999999999999994).raw(), 32768);  // no "x + 0.5" double rounding
  EXPECT_EQ(Q16(std::nan("")).raw(), 0);
  EXPECT_EQ(Q16(kInf), Q16::max());
  EXPECT_EQ(Q16(-kInf), Q16::min());
  EXPECT_EQ(Q16(1e10), Q16::max());
  EXPECT_EQ(Q16(32768.0), Q16::max());
  EXPECT_EQ(Q16(-32768.0).raw(), INT32_MIN);  // exactly representable
  EXPECT_EQ(Q16(-32769.0), Q16::min());
  EXPECT_EQ(Q16(32767.99999).raw(), INT32_MAX);
  EXPECT_EQ(Q16::from_int(5).raw(), 5 * 65536);
  EXPECT_EQ(Q16::from_int(40000), Q16::max());
  EXPECT_EQ(Q16::from_int(-32768), Q16::min());
  EXPECT_EQ(Q16::from_int(-32769), Q16::min());
  EXPECT_EQ(Q16(0), Q16());
  EXPECT_EQ(Q16(3), Q16::from_int(3));
  EXPECT_EQ(Q16(int64_t{1} << 40), Q16::max());  // a 64-bit long cannot overflow the scaling
  EXPECT_EQ(Q16::from_raw(-3).to_double(), -3.0 * kLsb);
  EXPECT_EQ(static_cast<double>(Q16::max()), 32768.0 - kLsb);
  EXPECT_EQ(static_cast<float>(Q16(-1.25)), -1.25f);
  EXPECT_EQ(Q16::epsilon().raw(), 1);
  EXPECT_EQ(Fixed<8>(1.0).raw(), 256);
  EXPECT_EQ(Fixed<30>(1.0).raw(), 1 << 30);
  EXPECT_EQ(Fixed<30>(2.0), Fixed<30>::max());
  // Round trip of every sampled raw value through double.
  std::mt19937 rng(7);
  for (int i = 0; i < 10000; ++i) {
    const auto raw = static_cast<int32_t>(rng());
    EXPECT_EQ(Q16(Q16::from_raw(raw).to_double()).raw(), raw);
  }
}

TEST(Fixed, AdditionSubtractionAndNegationSaturate) {
  const Q16 eps = Q16::epsilon();
  EXPECT_EQ(Q16::max() + eps, Q16::max());
  EXPECT_EQ(Q16::min() - eps, Q16::min());
  EXPECT_EQ(Q16::max() - Q16::min(), Q16::max());
  EXPECT_EQ(Q16::min() - Q16::max(), Q16::min());
  EXPECT_EQ(-Q16::min(), Q16::max());
  EXPECT_EQ((-Q16::max()).raw(), -INT32_MAX);
  EXPECT_EQ(Q16(-1.5) + Q16(0.25), Q16(-1.25));
  EXPECT_EQ(Q16(-1.5) - Q16(-0.25), Q16(-1.25));
  EXPECT_EQ(+Q16(2.0), Q16(2.0));
  std::mt19937 rng(1);
  for (int i = 0; i < 100000; ++i) {
    const auto a = static_cast<int32_t>(rng()), b = static_cast<int32_t>(rng());
    const Q16 x = Q16::from_raw(a), y = Q16::from_raw(b);
    ASSERT_EQ((x + y).raw(), oracle_saturate(int64_t{a} + b));
    ASSERT_EQ((x - y).raw(), oracle_saturate(int64_t{a} - b));
    Q16 z = x;
    z += y;
    ASSERT_EQ(z, x + y);
    z = x;
    z -= y;
    ASSERT_EQ(z, x - y);
  }
}

TEST(Fixed, MultiplicationRoundsToNearestAndSaturates) {
  const Q16 eps = Q16::epsilon();
  EXPECT_EQ(eps * Q16(0.5), eps);  // half a unit: away from zero
  EXPECT_EQ((-eps) * Q16(0.5), -eps);
  EXPECT_EQ(eps * Q16(0.25), Q16());
  EXPECT_EQ(eps * Q16(-0.75), -eps);
  EXPECT_EQ(Q16(1.5) * Q16(-2.0), Q16(-3.0));
  EXPECT_EQ(Q16(-0.5) * Q16(-0.5), Q16(0.25));
  EXPECT_EQ(Q16(200.0) * Q16(200.0), Q16::max());
  EXPECT_EQ(Q16(-200.0) * Q16(200.0), Q16::min());
  EXPECT_EQ(Q16(-200.0) * Q16(-200.0), Q16::max());
  EXPECT_EQ(Q16::min() * Q16(-1.0), Q16::max());
  EXPECT_EQ(Q16::min() * Q16(1.0), Q16::min());
  std::mt19937 rng(2);
  std::uniform_int_distribution<int32_t> small(-(1 << 20), 1 << 20);  // |x| < 16: no saturation
  for (int i = 0; i < 200000; ++i) {
    const bool wide = i % 2 == 0;
    const int32_t a = wide ? static_cast<int32_t>(rng()) : small(rng);
    const int32_t b = wide ? static_cast<int32_t>(rng()) : small(rng);
    const Q16 x = Q16::from_raw(a), y = Q16::from_raw(b);
    const int32_t expected = oracle_saturate(oracle_round_div(int64_t{a} * b, 65536));
    ASSERT_EQ((x * y).raw(), expected) << a << " * " << b;
    if (!wide) {
      ASSERT_EQ((-x) * y, -(x * y)) << "symmetric rounding";
    }
    Q16 z = x;
    z *= y;
    ASSERT_EQ(z, x * y);
  }
}

TEST(Fixed, DivisionRoundsToNearestAndSaturatesAlsoByZero) {
  EXPECT_EQ(Q16(1.0) / Q16(3.0), Q16::from_raw(21845));  // 21845.33
  EXPECT_EQ(Q16(2.0) / Q16(3.0), Q16::from_raw(43691));  // 43690.67
  EXPECT_EQ(Q16(-2.0) / Q16(3.0), Q16::from_raw(-43691));
  EXPECT_EQ(Q16(2.0) / Q16(-3.0), Q16::from_raw(-43691));
  EXPECT_EQ(Q16(-2.0) / Q16(-3.0), Q16::from_raw(43691));
  EXPECT_EQ(Q16::from_raw(1) / Q16(2.0), Q16::from_raw(1));  // 0.5 unit: away from zero
  EXPECT_EQ(Q16::from_raw(-1) / Q16(2.0), Q16::from_raw(-1));
  EXPECT_EQ(Q16(5.0) / Q16(), Q16::max());
  EXPECT_EQ(Q16::epsilon() / Q16(), Q16::max());
  EXPECT_EQ(Q16(-5.0) / Q16(), Q16::min());
  EXPECT_EQ(Q16() / Q16(), Q16());
  EXPECT_EQ(Q16(30000.0) / Q16(0.5), Q16::max());
  EXPECT_EQ(Q16(-30000.0) / Q16(0.5), Q16::min());
  EXPECT_EQ(Q16::min() / Q16(-1.0), Q16::max());  // the int32 overflow case
  EXPECT_EQ(Q16::min() / Q16(1.0), Q16::min());
  std::mt19937 rng(3);
  std::uniform_int_distribution<int32_t> small(-(1 << 22), 1 << 22);
  for (int i = 0; i < 200000; ++i) {
    const int32_t a = i % 2 ? static_cast<int32_t>(rng()) : small(rng);
    const int32_t b = i % 3 ? small(rng) : static_cast<int32_t>(rng());
    if (b == 0) continue;
    const Q16 x = Q16::from_raw(a), y = Q16::from_raw(b);
    const int32_t expected = oracle_saturate(oracle_round_div(int64_t{a} * 65536, b));
    ASSERT_EQ((x / y).raw(), expected) << a << " / " << b;
    Q16 z = x;
    z /= y;
    ASSERT_EQ(z, x / y);
  }
}

TEST(Fixed, Comparisons) {
  const Q16 a(-1.0), b(0.5);
  EXPECT_TRUE(a < b && a <= b && b > a && b >= a && a != b && a == Q16(-1.0));
  EXPECT_FALSE(a > b || a >= b || b < a || b <= a || a == b);
  EXPECT_TRUE(a <= a && a >= a);
  EXPECT_TRUE(Q16::min() < Q16(-32767.0) && Q16::max() > Q16(32767.0));
}

// ---------------------------------------------------------------------------------------------
// Q16 against double: the same PID on the same plant.

// The linear loop (first-order plant, PID without limits, r = 0) driven by a unit impulse at step 0
// into the measurement or into the controller's output. Returns the ℓ1 norms Σ_k |u_k| and
// Σ_k |y_k| of the responses of the output and of the plant: the gains from any sequence bounded by
// 1 injected there to u and to y.
enum class Inject { kMeasurement, kOutput };
struct ImpulseL1 {
  double to_u = 0.0;
  double to_y = 0.0;
};
ImpulseL1 impulse_l1(const PidCoefficients<double>& c, double phi, Inject at) {
  double y = 0.0, previous = 0.0, d = 0.0, integral = 0.0, u = 0.0;
  ImpulseL1 l1;
  for (int k = 0; k < 400000; ++k) {
    const double w = k == 0 ? 1.0 : 0.0;
    const double measured = y + (at == Inject::kMeasurement ? w : 0.0);
    d = c.d_pole * d - c.d_gain * (measured - previous);
    previous = measured;
    u = -c.kp * measured + integral + d + (at == Inject::kOutput ? w : 0.0);
    integral += c.ki_dt * -measured;
    l1.to_u += std::abs(u);
    l1.to_y += std::abs(y);
    y = phi * y + (1.0 - phi) * u;
  }
  EXPECT_LT(std::abs(u) + std::abs(y), 1e-15) << "the impulse response has died out";
  return l1;
}

TEST(Fixed, Q16PidTracksTheDoublePidWithinTheQuantisationBound) {
  const PidConfig config{
      .kp = 2.0, .ki = 5.0, .kd = 0.02, .derivative_filter_s = 0.01, .dt_s = 0.001};
  const auto cq = PidCoefficients<Q16>::from_config(config);
  // The double reference uses the Q16 coefficients' values, so that only the arithmetic differs
  // (the coefficients' own rounding, e.g. Ki·h = 0.005 → 328 units, changes the loop itself).
  PidCoefficients<double> cd;
  cd.kp = cq.kp.to_double();
  cd.b_kp = cq.b_kp.to_double();
  cd.ki_dt = cq.ki_dt.to_double();
  cd.d_pole = cq.d_pole.to_double();
  cd.d_gain = cq.d_gain.to_double();
  cd.out_min = cd.integral_min = -kInf;
  cd.out_max = cd.integral_max = kInf;
  ASSERT_EQ(cq.ki_dt.raw(), 328);
  const double tau = 0.1, r = 1.0;  // r = 1 is exact in Q16
  FirstOrderPlant plant_d(tau, config.dt_s, 0.0), plant_q(tau, config.dt_s, 0.0);
  // The bound, in units (LSB). Compare the Q16 controller with the exact (real-arithmetic) linear
  // controller fed the same rounded measurement ŷ = y + w_y, |w_y| <= 1/2:
  //  - P: two rounded products, <= 1 (b·Kp·r is exact here, counted anyway);
  //  - I: multiply_accumulate keeps I + carry equal to the exact sum, so |I − I*| = |carry| <= 1/2;
  //  - D: D + carry follows the exact filter up to η_k = a·η_{k−1} + (1 − a)·carry_{k−1}, |η| <=
  //  1/2,
  //    so |D − D*| <= 1/2 + 1/2 = 1;
  //  - sums and differences are exact (no saturation).
  // So the Q16 loop is the double loop with |w_y| <= 1/2 injected into the measurement and
  // |w_u| <= 5/2 into the output; the error loop is linear, so |Δu_k| <= 1/2·‖h_y→u‖₁ +
  // 5/2·‖h_u→u‖₁ and likewise for the plant output y. (Without the carries the integral's rounding
  // would accumulate: a dead zone of 1/(2·Ki·h) = 100 units.)
  const ImpulseL1 from_y = impulse_l1(cd, plant_d.phi, Inject::kMeasurement);
  const ImpulseL1 from_u = impulse_l1(cd, plant_d.phi, Inject::kOutput);
  const double slack = 1e-12;  // the double reference's own rounding
  const double bound_u = kLsb * (0.5 * from_y.to_u + 2.5 * from_u.to_u) + slack;
  const double bound_y = kLsb * (0.5 * from_y.to_y + 2.5 * from_u.to_y) + slack;
  Pid<Q16> pid_q(cq);
  Pid<double> pid_d(cd);
  pid_q.reset(Q16(0.0));
  pid_d.reset(0.0);
  double max_du = 0.0, max_dy = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const double ud = pid_d.step(r, plant_d.y);
    const double uq = pid_q.step(Q16(r), Q16(plant_q.y)).to_double();
    max_du = std::max(max_du, std::abs(uq - ud));
    plant_d.step(ud);
    plant_q.step(uq);
    max_dy = std::max(max_dy, std::abs(plant_q.y - plant_d.y));
  }
  std::printf(
      "Q16 vs double: max |du| = %.2f units (bound %.2f), max |dy| = %.2f units (bound %.2f)\n",
      max_du / kLsb, bound_u / kLsb, max_dy / kLsb, bound_y / kLsb);
  EXPECT_LE(max_du, bound_u);
  EXPECT_LE(max_dy, bound_y);
  EXPECT_LT(bound_u, 16 * kLsb) << "the bound is a few units, not vacuous";
  EXPECT_NEAR(plant_d.y, r, 1e-12);
  EXPECT_NEAR(plant_q.y, r, bound_y);  // no steady-state error beyond the quantisation
  // Against the double controller with the exact coefficients: the coefficients' rounding changes
  // the transient, not the steady state (integral action).
  Pid<double> exact(config);
  FirstOrderPlant plant_e(tau, config.dt_s, 0.0);
  exact.reset(0.0);
  for (int k = 0; k < 20000; ++k) plant_e.step(exact.step(r, plant_e.y));
  EXPECT_NEAR(plant_q.y, plant_e.y, bound_y);
}

TEST(Fixed, Q16IntegralHasNoDeadZone) {
  // Ki·h = 0.001 (66 units) times e = 3 units is 0.003 of a unit per step: a plain rounded sum
  // would stay at 0 forever; the carried one is the exact sum, rounded.
  Pid<Q16> dut(PidConfig{.ki = 1.0, .dt_s = 0.001});
  ASSERT_EQ(dut.coefficients().ki_dt.raw(), 66);
  dut.reset(Q16(0.0));
  const Q16 e = Q16::from_raw(3);
  for (int k = 1; k <= 100000; ++k) {
    dut.step(e, Q16(0.0));
    ASSERT_EQ(dut.integral().raw(), oracle_round_div(int64_t{66} * 3 * k, 65536)) << k;
  }
  EXPECT_EQ(dut.integral().raw(), 302);
}

TEST(Fixed, MultiplyAccumulateCarriesTheRemainderExactly) {
  std::mt19937 rng(4);
  std::uniform_int_distribution<int32_t> small(-(1 << 18), 1 << 18);
  Q16 acc, carry;
  int64_t exact = 0;  // the true sum in units of 2^-32
  for (int i = 0; i < 100000; ++i) {
    const int32_t k = small(rng), x = small(rng);
    acc = multiply_accumulate(acc, Q16::from_raw(k), Q16::from_raw(x), carry);
    exact += int64_t{k} * x;
    ASSERT_EQ(int64_t{acc.raw()} * 65536 + carry.raw(), exact) << i;
    ASSERT_LE(std::abs(carry.raw()), 32768);
    ASSERT_EQ(acc.raw(), oracle_round_div(exact, 65536));
  }
  // Saturation: the result is max()/min() and the carry is dropped.
  carry = Q16::from_raw(100);
  EXPECT_EQ(multiply_accumulate(Q16::max(), Q16(1.0), Q16(1.0), carry), Q16::max());
  EXPECT_EQ(carry, Q16());
  EXPECT_EQ(multiply_accumulate(Q16(-30000.0), Q16(100.0), Q16(-100.0), carry), Q16::min());
  // The generic version (double) is the plain sum and leaves the carry alone.
  double dc = 0.0;
  EXPECT_EQ(multiply_accumulate(1.0, 2.0, 3.0, dc), 7.0);
  EXPECT_EQ(dc, 0.0);
}

TEST(Pid, FloatInstantiationFollowsTheDoubleOne) {
  const PidConfig config{.kp = 3.0,
                         .ki = 20.0,
                         .kd = 0.01,
                         .derivative_filter_s = 0.005,
                         .out_min = -5.0,
                         .out_max = 5.0,
                         .dt_s = 0.001,
                         .antiwindup_gain = 10.0};
  Pid<float> pf(config);
  Pid<double> pd(config);
  FirstOrderPlant plant_f(0.05, 0.001, 0.0), plant_d(0.05, 0.001, 0.0);
  for (int k = 0; k < 10000; ++k) {  // 10 s; the slow closed-loop pole is about −5/s
    plant_f.step(pf.step(1.0f, static_cast<float>(plant_f.y)));
    plant_d.step(pd.step(1.0, plant_d.y));
  }
  EXPECT_NEAR(plant_f.y, plant_d.y, 1e-5);
  EXPECT_NEAR(plant_d.y, 1.0, 1e-9);
}

// ---------------------------------------------------------------------------------------------

TEST(NoAllocation, PidStep) {
  const PidConfig config{.kp = 2.0,
                         .ki = 5.0,
                         .kd = 0.02,
                         .derivative_filter_s = 0.01,
                         .out_min = -1.0,
                         .out_max = 1.0,
                         .dt_s = 0.001,
                         .antiwindup_gain = 5.0};
  Pid<double> pd(config);
  Pid<float> pf(config);
  Pid<Q16> pq(config);
  const long before = g_allocations.load();
  double sink = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const double y = 0.001 * k;
    sink += pd.step(0.5, y, 0.1) + pf.step(0.5f, static_cast<float>(y)) +
            pq.step(Q16(0.5), Q16(y)).to_double();
    if (k == 500) {
      pd.reset(y, 0.2);
      pq.set_coefficients(PidCoefficients<Q16>::from_config(config));
    }
  }
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0) << "allocations in Pid::step";
  EXPECT_TRUE(std::isfinite(sink));
  const std::vector<double> probe(10);  // the counter works
  EXPECT_GT(g_allocations.load(), after);
  EXPECT_EQ(probe.size(), 10u);
}

}  // namespace
}  // namespace armkit

namespace armkit {
namespace {

TEST(Pid, IntegratesOnlyInsideTheIntegrationZone) {
  PidConfig c;
  c.ki = 10.0;
  c.dt_s = 0.01;
  c.integration_zone = 0.1;
  Pid<double> dut(c);
  dut.reset(0.0);
  for (int k = 0; k < 10; ++k) dut.step(1.0, 0.0);  // |e| = 1 > zone: the integral holds
  EXPECT_EQ(dut.integral(), 0.0);
  for (int k = 0; k < 10; ++k) dut.step(0.05, 0.0);  // inside: Ki·h·e per step
  EXPECT_NEAR(dut.integral(), 10 * 10.0 * 0.01 * 0.05, 1e-12);
  c.integration_zone = 0.0;
  EXPECT_NE(validate(c), nullptr);
}

}  // namespace
}  // namespace armkit
