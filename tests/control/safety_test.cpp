// The servo thermal model against its closed forms, and the safety monitor's faults, latching,
// validation and allocation-free update. Global operator new is counted (as in no_alloc_test).

#include "armkit/control/safety.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "armkit/core/error.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kKgCm = 9.80665 / 100.0;  // N·m per kg·cm

/// Round numbers, so the closed forms below are easy to check by hand: τ = R_th·C = 200 s.
ThermalParams simple_params() {
  ThermalParams p;
  p.capacitance = 20.0;         // J/K
  p.thermal_resistance = 10.0;  // K/W
  p.winding_resistance = 2.0;   // Ω
  p.no_load_current = 0.2;      // A
  p.stall_current = 2.0;        // A
  p.stall_torque = 2.0;         // N·m
  p.ambient_c = 25.0;
  p.derate_start_c = 60.0;
  p.derate_stop_c = 80.0;
  return p;
}

/// The oracle for the heat: I = I0 + (I_s − I0)·min(|τ|/τ_s, 1), P = I²·R_w.
double oracle_power(const ThermalParams& p, double torque) {
  const double load = std::min(std::abs(torque) / p.stall_torque, 1.0);
  const double i = p.no_load_current + (p.stall_current - p.no_load_current) * load;
  return i * i * p.winding_resistance;
}

/// Step response from ambient: T_amb + P·R_th·(1 − e^(−t/(R_th·C))).
double oracle_temperature(const ThermalParams& p, double torque, double t) {
  const double tau = p.thermal_resistance * p.capacitance;
  return p.ambient_c + oracle_power(p, torque) * p.thermal_resistance * (1.0 - std::exp(-t / tau));
}

/// Time the step response from ambient takes to reach `temp` (inverse of oracle_temperature).
double oracle_time(const ThermalParams& p, double torque, double temp) {
  const double tau = p.thermal_resistance * p.capacitance;
  const double rise = oracle_power(p, torque) * p.thermal_resistance;
  return -tau * std::log(1.0 - (temp - p.ambient_c) / rise);
}

ServoClass ds3225mg() {  // robots/mega6/servos.yaml, converted to SI as load_servo_table does
  ServoClass c;
  c.name = "DS3225MG";
  c.voltage = 6.8;
  c.stall_torque = 24.5 * kKgCm;
  c.no_load_speed = 60.0 * kDeg / 0.13;
  c.stall_current = 2.3;
  c.mass = 0.060;
  return c;
}

ServoClass ds51150() {
  ServoClass c;
  c.name = "DS51150";
  c.voltage = 10.0;
  c.stall_torque = 150.0 * kKgCm;
  c.no_load_speed = 60.0 * kDeg / 0.24;
  c.stall_current = 7.4;
  c.mass = 0.175;
  return c;
}

ServoClass mg90s() {  // no stall current published
  ServoClass c;
  c.name = "MG90S";
  c.voltage = 6.0;
  c.stall_torque = 2.2 * kKgCm;
  c.no_load_speed = 60.0 * kDeg / 0.08;
  c.mass = 0.0134;
  return c;
}

// --- ThermalModel -----------------------------------------------------------------------------

TEST(ThermalModel, StepResponseMatchesClosedFormForAnyDtSplit) {
  const ThermalParams p = simple_params();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> small(1e-4, 0.05), medium(0.05, 20.0), large(20.0, 2000.0);
  std::uniform_int_distribution<int> kind(0, 2);
  for (const double torque : {0.0, 0.4, -1.3, 2.0, 3.5}) {
    for (int trial = 0; trial < 20; ++trial) {
      ThermalModel dut(p);
      double t = 0.0;
      for (int k = 0; k < 300; ++k) {
        const int c = kind(rng);
        const double dt = c == 0 ? small(rng) : c == 1 ? medium(rng) : large(rng);
        dut.step(torque, dt);
        t += dt;
        ASSERT_NEAR(dut.temperature(), oracle_temperature(p, torque, t), 1e-9)
            << "torque " << torque << " trial " << trial << " step " << k << " t " << t;
      }
    }
  }
  // One enormous step lands on the steady state instead of blowing up.
  ThermalModel dut(p);
  dut.step(1.0, 1e9);
  EXPECT_NEAR(dut.temperature(), p.ambient_c + oracle_power(p, 1.0) * p.thermal_resistance, 1e-9);
}

TEST(ThermalModel, WithoutCoolingIsTheSeedPaperIntegral) {
  ThermalParams p = simple_params();
  p.thermal_resistance = kInf;  // T(t) = T0 + ∫ P/C dτ
  ThermalModel dut(p);
  dut.reset(30.0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> torque(-2.5, 2.5), dt(1e-3, 0.5);
  double expected = 30.0;
  for (int k = 0; k < 1000; ++k) {
    const double tau = torque(rng), h = dt(rng);
    dut.step(tau, h);
    expected += oracle_power(p, tau) / p.capacitance * h;
  }
  EXPECT_NEAR(dut.temperature(), expected, 1e-9);
  EXPECT_EQ(dut.steady_state_temperature(1.0), kInf);
  EXPECT_EQ(dut.time_constant(), kInf);
  EXPECT_NEAR(dut.time_to_reach(expected + 5.0, 1.0), 5.0 * p.capacitance / oracle_power(p, 1.0),
              1e-12);
  EXPECT_EQ(dut.time_to_reach(expected - 1.0, 1.0), kInf);  // it never cools
}

TEST(ThermalModel, PiecewiseTorqueMatchesChainedClosedForms) {
  // Each piece starts where the last ended: T_k+1 = T_ss,k + (T_k − T_ss,k)·e^(−dt_k/τ).
  const ThermalParams p = simple_params();
  const double tau = p.thermal_resistance * p.capacitance;
  ThermalModel dut(p);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> torque(-2.5, 2.5), dt(1e-3, 100.0);
  double expected = p.ambient_c;
  for (int k = 0; k < 2000; ++k) {
    const double t = torque(rng), h = dt(rng);
    dut.step(t, h);
    const double t_ss = p.ambient_c + oracle_power(p, t) * p.thermal_resistance;
    expected = t_ss + (expected - t_ss) * std::exp(-h / tau);
    ASSERT_NEAR(dut.temperature(), expected, 1e-9) << "step " << k;
  }
}

TEST(ThermalModel, SteadyStateAndTimeToReachAgreeWithIntegration) {
  const ThermalParams p = simple_params();
  const double torque = 1.7;  // steady state 84.9 °C: every target below is reachable
  ThermalModel dut(p);
  const double t_ss = dut.steady_state_temperature(torque);
  EXPECT_NEAR(t_ss, p.ambient_c + oracle_power(p, torque) * p.thermal_resistance, 1e-12);
  EXPECT_NEAR(dut.time_constant(), 200.0, 1e-12);

  // Integrating for 50 time constants in small steps settles on the steady state.
  ThermalModel settled(p);
  for (int k = 0; k < 100000; ++k) settled.step(torque, 0.1);
  EXPECT_NEAR(settled.temperature(), t_ss, 1e-9);

  // time_to_reach, then stepping that long, lands on the target; integrating with a fine step
  // crosses the target within one step of it.
  for (const double target : {30.0, 60.0, 80.0, t_ss - 0.5}) {
    const double t = dut.time_to_reach(target, torque);
    EXPECT_NEAR(t, oracle_time(p, torque, target), 1e-9 * std::max(1.0, t)) << target;
    ThermalModel jump(p);
    jump.step(torque, t);
    EXPECT_NEAR(jump.temperature(), target, 1e-9) << target;
    ThermalModel fine(p);
    const double h = 0.01;
    double elapsed = 0.0;
    ASSERT_LT(target, t_ss);
    while (fine.temperature() < target && elapsed < 2.0 * t) {
      fine.step(torque, h);
      elapsed += h;
    }
    EXPECT_GE(elapsed, t - 1e-9);
    EXPECT_LT(elapsed, t + h + 1e-9);
  }
  EXPECT_EQ(dut.time_to_reach(dut.temperature(), torque), 0.0);
  EXPECT_EQ(dut.time_to_reach(t_ss, torque), kInf);               // approached, never reached
  EXPECT_EQ(dut.time_to_reach(t_ss + 1.0, torque), kInf);         // beyond the steady state
  EXPECT_EQ(dut.time_to_reach(p.ambient_c - 1.0, torque), kInf);  // it heats, never cools

  // Cooling: from 75 °C at zero torque to 40 °C.
  ThermalModel hot(p);
  hot.reset(75.0);
  const double zero_ss = hot.steady_state_temperature(0.0);
  const double tau = hot.time_constant();
  const double t_cool = hot.time_to_reach(40.0, 0.0);
  EXPECT_NEAR(t_cool, tau * std::log((75.0 - zero_ss) / (40.0 - zero_ss)), 1e-9);
  hot.step(0.0, t_cool);
  EXPECT_NEAR(hot.temperature(), 40.0, 1e-9);
  EXPECT_EQ(hot.time_to_reach(50.0, 0.0), kInf);  // it cools, never heats
}

TEST(ThermalModel, CurrentSaturatesAtStall) {
  const ThermalParams p = simple_params();
  const ThermalModel dut(p);
  EXPECT_DOUBLE_EQ(dut.current(0.0), 0.2);
  EXPECT_DOUBLE_EQ(dut.current(-1.0), 0.2 + 1.8 * 0.5);
  EXPECT_DOUBLE_EQ(dut.current(2.0), 2.0);
  EXPECT_DOUBLE_EQ(dut.current(10.0), 2.0);
  EXPECT_DOUBLE_EQ(dut.power(2.0), 4.0 * 2.0);
}

TEST(ThermalModel, DerateFactorRampsLinearly) {
  const ThermalModel dut(simple_params());  // 60 → 80 °C
  EXPECT_EQ(dut.derate_factor(), 1.0);      // at ambient
  EXPECT_EQ(dut.derate_factor(59.0), 1.0);
  EXPECT_EQ(dut.derate_factor(60.0), 1.0);
  EXPECT_NEAR(dut.derate_factor(65.0), 0.75, 1e-15);
  EXPECT_NEAR(dut.derate_factor(70.0), 0.5, 1e-15);
  EXPECT_EQ(dut.derate_factor(80.0), 0.0);
  EXPECT_EQ(dut.derate_factor(120.0), 0.0);
  EXPECT_EQ(dut.derate_factor(std::nan("")), 0.0);
}

TEST(ThermalModel, IgnoresNonFiniteStepsAndRejectsBadParams) {
  ThermalModel dut(simple_params());
  dut.step(std::nan(""), 1.0);
  dut.step(1.0, std::nan(""));
  dut.step(1.0, -1.0);
  EXPECT_EQ(dut.temperature(), 25.0);
  EXPECT_NE(test::message_of<InvalidArgument>([&] { dut.reset(kInf); }).find("finite"),
            std::string::npos);

  struct Case {
    void (*mutate)(ThermalParams&);
    const char* expected;
  };
  const Case cases[] = {
      {[](ThermalParams& p) { p.capacitance = 0.0; }, "ThermalModel: capacitance must be"},
      {[](ThermalParams& p) { p.thermal_resistance = -1.0; }, "thermal_resistance must be"},
      {[](ThermalParams& p) { p.winding_resistance = std::nan(""); }, "winding_resistance"},
      {[](ThermalParams& p) { p.no_load_current = -0.1; }, "no_load_current"},
      {[](ThermalParams& p) { p.stall_current = 0.1; },
       "stall_current must be finite, > 0 and >= "
       "no_load_current 0.2 (A), found 0.1"},
      {[](ThermalParams& p) { p.stall_torque = 0.0; }, "stall_torque"},
      {[](ThermalParams& p) { p.derate_stop_c = 50.0; },
       "derate_stop_c must be finite and above "
       "derate_start_c 60 (°C), found 50"},
      {[](ThermalParams& p) { p.ambient_c = 90.0; }, "ambient_c"},
  };
  for (const Case& c : cases) {
    ThermalParams p = simple_params();
    c.mutate(p);
    const std::string msg = test::message_of<InvalidArgument>([&] { ThermalModel bad(p); });
    EXPECT_NE(msg.find(c.expected), std::string::npos) << msg;
  }
}

// --- thermal_params_for -----------------------------------------------------------------------

TEST(ThermalParamsFor, DerivesParametersFromTheDatasheet) {
  for (const ServoClass& servo : {ds3225mg(), ds51150()}) {
    const ThermalParams p = thermal_params_for(servo);
    const ThermalAssumptions a;
    EXPECT_DOUBLE_EQ(p.winding_resistance, servo.voltage / servo.stall_current) << servo.name;
    EXPECT_DOUBLE_EQ(p.stall_current, servo.stall_current);
    EXPECT_DOUBLE_EQ(p.no_load_current, 0.1 * servo.stall_current);
    EXPECT_DOUBLE_EQ(p.stall_torque, servo.stall_torque);
    EXPECT_DOUBLE_EQ(p.capacitance, servo.mass * a.thermal_mass_fraction * a.specific_heat);
    const double side = std::cbrt(servo.mass / a.density);  // m, the equal-volume cube
    EXPECT_NEAR(p.thermal_resistance, 1.0 / (a.heat_transfer_coefficient * 6.0 * side * side),
                1e-12);
    // Physics check: at stall the winding dissipates the electrical input V·I_stall.
    const ThermalModel m(p);
    EXPECT_NEAR(m.power(servo.stall_torque), servo.voltage * servo.stall_current, 1e-12);
    EXPECT_EQ(p.ambient_c, 25.0);
    EXPECT_EQ(p.derate_start_c, 60.0);
    EXPECT_EQ(p.derate_stop_c, 80.0);
  }
  // The values quoted in the header's documentation of thermal_params_for.
  const ThermalParams small = thermal_params_for(ds3225mg());
  EXPECT_NEAR(small.capacitance, 22.5, 1e-12);
  EXPECT_NEAR(small.thermal_resistance, 16.388, 0.001);
  EXPECT_NEAR(small.winding_resistance, 2.9565, 0.0001);
  const ThermalParams big = thermal_params_for(ds51150());
  EXPECT_NEAR(big.capacitance, 65.625, 1e-12);
  EXPECT_NEAR(big.thermal_resistance, 8.028, 0.001);
  EXPECT_NEAR(big.winding_resistance, 1.3514, 0.0001);
}

TEST(ThermalParamsFor, RejectsMissingDatasheetValues) {
  std::string msg = test::message_of<InvalidArgument>([] { (void)thermal_params_for(mg90s()); });
  EXPECT_NE(msg.find("thermal_params_for: servo class 'MG90S': stall_current must be > 0 (A)"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("not published"), std::string::npos) << msg;
  ServoClass no_voltage = ds3225mg();
  no_voltage.voltage = 0.0;
  msg = test::message_of<InvalidArgument>([&] { (void)thermal_params_for(no_voltage); });
  EXPECT_NE(msg.find("'DS3225MG': voltage must be > 0 (V)"), std::string::npos) << msg;
  ThermalAssumptions bad;
  bad.thermal_mass_fraction = 1.5;
  msg = test::message_of<InvalidArgument>([&] { (void)thermal_params_for(ds3225mg(), bad); });
  EXPECT_NE(msg.find("thermal_mass_fraction must be in (0, 1], found 1.5"), std::string::npos)
      << msg;
}

// --- SafetyMonitor ----------------------------------------------------------------------------

SafetyConfig three_joints() {
  SafetyConfig c;
  for (const char* name : {"base", "shoulder", "elbow"}) {
    SafetyLimits l;
    l.name = name;
    l.position_min = -1.5;
    l.position_max = 1.5;
    l.velocity_max = 3.0;
    l.thermal = simple_params();
    c.joints.push_back(l);
  }
  return c;
}

struct Inputs {
  VecX q_ref = VecX::Zero(3), q_meas = VecX::Zero(3), qd_meas = VecX::Zero(3),
       torque = VecX::Zero(3);
};

SafetyStatus tick(SafetyMonitor& dut, const Inputs& in, double dt) {
  return dut.update(in.q_ref, in.q_meas, in.qd_meas, in.torque, dt);
}

TEST(SafetyMonitor, StartsOkAtAmbient) {
  SafetyMonitor dut(three_joints());
  const SafetyStatus s = dut.status();
  EXPECT_EQ(s.state, SafetyState::kOk);
  EXPECT_EQ(s.faults, 0u);
  EXPECT_EQ(s.first_fault, Fault::kNone);
  EXPECT_EQ(s.first_fault_joint, -1);
  EXPECT_STREQ(s.reason, "");
  EXPECT_EQ(s.speed_scale, 1.0);
  ASSERT_EQ(s.temperatures_c.size(), 3u);
  EXPECT_EQ(s.temperature_c(2), 25.0);
}

TEST(SafetyMonitor, DeratesAndStopsAtClosedFormTimes) {
  const ThermalParams p = simple_params();
  const double torque = 1.7;  // steady state far above the stop temperature
  const double t_start = oracle_time(p, torque, p.derate_start_c);
  const double t_stop = oracle_time(p, torque, p.derate_stop_c);
  for (const double dt : {0.0137, 0.1, 1.3}) {
    // The trip is at the first tick whose end time reaches t_stop; keep clear of ties.
    const double ticks = t_stop / dt;
    ASSERT_GT(std::abs(ticks - std::round(ticks)), 1e-6) << dt;
    const long stop_tick = static_cast<long>(std::ceil(ticks));  // 1-based tick count
    SafetyMonitor dut(three_joints());
    Inputs in;
    in.torque << 0.1, torque, 0.0;
    for (long k = 1; k <= stop_tick + 20; ++k) {
      const SafetyStatus s = tick(dut, in, dt);
      const double t = static_cast<double>(k) * dt;
      const double temp = oracle_temperature(p, torque, t);
      ASSERT_NEAR(s.temperature_c(1), temp, 1e-9) << "tick " << k;
      if (k < stop_tick) {
        ASSERT_EQ(s.faults, 0u) << "tick " << k << " t " << t;
        const double expected_scale =
            t <= t_start ? 1.0 : (p.derate_stop_c - temp) / (p.derate_stop_c - p.derate_start_c);
        ASSERT_NEAR(s.speed_scale, expected_scale, 1e-9) << "tick " << k;
        ASSERT_EQ(s.state, t < t_start - 1e-9 ? SafetyState::kOk : SafetyState::kDerating)
            << "tick " << k;
      } else {
        ASSERT_EQ(s.state, SafetyState::kStopped) << "tick " << k << " t " << t;
        ASSERT_EQ(s.faults, bit(Fault::kOverTemperature));
        EXPECT_EQ(s.first_fault, Fault::kOverTemperature);
        EXPECT_EQ(s.first_fault_joint, 1);
        EXPECT_EQ(s.speed_scale, 0.0);
      }
    }
    const std::string reason = dut.status().reason;
    EXPECT_EQ(reason.find("over_temperature: joint 1 ('shoulder'): modelled servo temperature"), 0u)
        << reason;
    EXPECT_NE(reason.find("reached derate_stop_c 80"), std::string::npos) << reason;
  }
}

TEST(SafetyMonitor, OverTemperatureStaysLatchedWhileCoolingUntilClear) {
  SafetyMonitor dut(three_joints());
  dut.reset_temperature(0, 85.0);
  Inputs in;
  EXPECT_EQ(tick(dut, in, 0.01).state, SafetyState::kStopped);
  // Cool (zero torque) until the servo is back in the derating band: still stopped.
  const double t_cool = dut.thermal(0).time_to_reach(70.0, 0.0);
  EXPECT_NEAR(tick(dut, in, t_cool).temperature_c(0), 70.0, 1e-9);
  EXPECT_EQ(dut.status().state, SafetyState::kStopped);
  EXPECT_TRUE(dut.status().has(Fault::kOverTemperature));
  dut.clear();
  const SafetyStatus s = dut.status();
  EXPECT_EQ(s.state, SafetyState::kDerating);
  EXPECT_EQ(s.faults, 0u);
  EXPECT_STREQ(s.reason, "");
  EXPECT_NEAR(s.speed_scale, 0.5, 1e-9);
}

TEST(SafetyMonitor, FollowingErrorTripsOnlyAfterPersistenceAndLatches) {
  for (const double dt : {0.01, 0.003, 0.05, 0.07}) {
    SafetyConfig config = three_joints();
    config.following_error_time_s = 0.05;
    SafetyMonitor dut(config);
    Inputs in;
    in.q_ref[2] = 0.3;
    in.q_meas[2] = 0.3 - 6.0 * kDeg;  // 6° behind, limit 5°
    // The error is first seen at tick 0; it must persist 0.05 s from there: tick ⌈0.05 / dt⌉.
    const long trip_tick = static_cast<long>(std::ceil(0.05 / dt - 1e-9));
    for (long k = 0; k <= trip_tick; ++k) {
      const SafetyStatus s = tick(dut, in, dt);
      if (k < trip_tick)
        ASSERT_EQ(s.faults, 0u) << "dt " << dt << " tick " << k;
      else
        ASSERT_EQ(s.faults, bit(Fault::kFollowingError)) << "dt " << dt << " tick " << k;
    }
    const SafetyStatus s = dut.status();
    EXPECT_EQ(s.first_fault_joint, 2);
    EXPECT_EQ(std::string(s.reason).find("following_error: joint 2 ('elbow'): |q_ref - q_meas| ="),
              0u)
        << s.reason;
    // The error goes away: the fault stays until clear().
    in.q_meas[2] = in.q_ref[2];
    for (int k = 0; k < 10; ++k) EXPECT_EQ(tick(dut, in, dt).state, SafetyState::kStopped);
    dut.clear();
    EXPECT_EQ(tick(dut, in, dt).state, SafetyState::kOk);
  }
}

TEST(SafetyMonitor, IntermittentFollowingErrorDoesNotTrip) {
  SafetyMonitor dut(three_joints());  // 0.05 s persistence
  Inputs in;
  const double dt = 0.01;
  for (int burst = 0; burst < 20; ++burst) {
    in.q_meas[0] = 0.1;  // 5.7° error, four ticks: 0.03 s since first seen
    for (int k = 0; k < 4; ++k) ASSERT_EQ(tick(dut, in, dt).faults, 0u);
    in.q_meas[0] = 0.0;  // one good tick restarts the timer
    ASSERT_EQ(tick(dut, in, dt).faults, 0u);
  }
  // An error exactly at the limit is not above it.
  in.q_ref[0] = 5.0 * kDeg;
  for (int k = 0; k < 20; ++k) ASSERT_EQ(tick(dut, in, dt).faults, 0u);
  // Zero persistence trips on the first tick that sees the error.
  SafetyConfig config = three_joints();
  config.following_error_time_s = 0.0;
  SafetyMonitor instant(config);
  in.q_ref[0] = 0.2;
  EXPECT_EQ(tick(instant, in, dt).faults, bit(Fault::kFollowingError));
}

TEST(SafetyMonitor, ALateReadingIsComparedWithTheReferenceOfItsMoment) {
  SafetyConfig config = three_joints();
  config.following_error_time_s = 0.0;
  SafetyMonitor dut(config);
  Inputs in;
  // The reference has moved 8° since the reading was taken, where the arm was on it.
  in.q_ref[0] = 8.0 * kDeg;
  const VecX at_reading = VecX::Zero(3);
  EXPECT_EQ(dut.update(in.q_ref, at_reading, in.q_meas, in.qd_meas, in.torque, 0.01).faults, 0u);
  EXPECT_EQ(tick(dut, in, 0.01).faults, bit(Fault::kFollowingError))
      << "taken as current, it trips";
  // The reference's limits are checked on the current reference.
  SafetyMonitor limits(config);
  in.q_ref[0] = 1.6;
  in.q_meas[0] = 1.4;
  const SafetyStatus s = limits.update(in.q_ref, in.q_meas, in.q_meas, in.qd_meas, in.torque, 0.01);
  EXPECT_EQ(s.faults, bit(Fault::kPositionLimit)) << s.reason;
  EXPECT_NE(std::string(s.reason).find("reference position 1.6 rad"), std::string::npos)
      << s.reason;
  VecX late = in.q_meas;
  late[0] = std::nan("");
  SafetyMonitor bad(config);
  const SafetyStatus b = bad.update(in.q_meas, late, in.q_meas, in.qd_meas, in.torque, 0.01);
  EXPECT_EQ(b.faults, bit(Fault::kNonFiniteInput));
  EXPECT_NE(std::string(b.reason).find("q_ref at the reading = nan"), std::string::npos)
      << b.reason;
}

TEST(SafetyMonitor, PositionLimitTripsBeyondTheTolerance) {
  const double tol = SafetyConfig{}.position_tolerance;
  {
    SafetyMonitor dut(three_joints());
    Inputs in;
    in.q_meas[1] = in.q_ref[1] = 1.5 + 0.9 * tol;  // within the slack
    in.q_meas[0] = in.q_ref[0] = -1.5 - 0.9 * tol;
    EXPECT_EQ(tick(dut, in, 0.01).faults, 0u);
    in.q_meas[1] = in.q_ref[1] = 1.5 + 1.1 * tol;
    const SafetyStatus s = tick(dut, in, 0.01);
    EXPECT_EQ(s.faults, bit(Fault::kPositionLimit));
    EXPECT_EQ(s.first_fault_joint, 1);
    EXPECT_NE(std::string(s.reason).find("measured position 1.522 rad is above position_max 1.5"),
              std::string::npos)
        << s.reason;
  }
  {
    SafetyMonitor dut(three_joints());
    Inputs in;
    in.q_meas[2] = in.q_ref[2] = -1.5 - 1.1 * tol;
    const SafetyStatus s = tick(dut, in, 0.01);
    EXPECT_TRUE(s.has(Fault::kPositionLimit));
    EXPECT_EQ(s.first_fault_joint, 2);
    EXPECT_NE(std::string(s.reason).find("below position_min -1.5"), std::string::npos);
  }
  {
    // A reference beyond the limit trips before the arm gets there.
    SafetyMonitor dut(three_joints());
    Inputs in;
    in.q_ref[0] = 1.6;
    in.q_meas[0] = 1.45;
    const SafetyStatus s = tick(dut, in, 0.01);
    EXPECT_TRUE(s.has(Fault::kPositionLimit));
    EXPECT_NE(std::string(s.reason).find("reference position 1.6 rad"), std::string::npos)
        << s.reason;
  }
}

TEST(SafetyMonitor, VelocityLimitTrips) {
  SafetyMonitor dut(three_joints());
  Inputs in;
  in.qd_meas << 3.0, -3.0, 0.0;  // at the limit
  EXPECT_EQ(tick(dut, in, 0.01).faults, 0u);
  in.qd_meas[1] = -3.03;
  const SafetyStatus s = tick(dut, in, 0.01);
  EXPECT_EQ(s.faults, bit(Fault::kVelocityLimit));
  EXPECT_EQ(s.first_fault_joint, 1);
  EXPECT_EQ(std::string(s.reason),
            "velocity_limit: joint 1 ('shoulder'): measured speed 3.03 rad/s is above "
            "velocity_max 3 rad/s");
  // Later faults are added to the mask; the first one keeps the reason.
  in.q_meas[2] = 2.0;
  const SafetyStatus later = tick(dut, in, 0.01);
  EXPECT_EQ(later.faults, bit(Fault::kVelocityLimit) | bit(Fault::kPositionLimit));
  EXPECT_EQ(later.first_fault, Fault::kVelocityLimit);
  EXPECT_EQ(later.first_fault_joint, 1);
}

TEST(SafetyMonitor, NonFiniteInputTrips) {
  const double nan = std::nan("");
  for (int which = 0; which < 4; ++which) {
    SafetyMonitor dut(three_joints());
    Inputs in;
    in.torque.setConstant(1.0);
    VecX* vectors[] = {&in.q_ref, &in.q_meas, &in.qd_meas, &in.torque};
    (*vectors[which])[1] = which == 3 ? kInf : nan;
    const SafetyStatus s = tick(dut, in, 0.5);
    EXPECT_EQ(s.faults, bit(Fault::kNonFiniteInput)) << which;
    EXPECT_EQ(s.first_fault_joint, 1);
    EXPECT_EQ(std::string(s.reason).find("non_finite_input: joint 1 ('shoulder'): non-finite"), 0u)
        << s.reason;
    EXPECT_EQ(s.temperature_c(1), 25.0) << "a joint with bad input keeps its temperature";
    EXPECT_GT(s.temperature_c(0), 25.0) << "the other joints still heat";
    EXPECT_TRUE(std::isfinite(s.temperature_c(1)));
  }
  for (const double dt : {nan, 0.0, -0.01, kInf}) {
    SafetyMonitor dut(three_joints());
    const SafetyStatus s = tick(dut, Inputs{}, dt);
    EXPECT_EQ(s.faults, bit(Fault::kNonFiniteInput)) << dt;
    EXPECT_EQ(s.first_fault_joint, -1);
    EXPECT_EQ(std::string(s.reason).find("non_finite_input: dt_s = "), 0u) << s.reason;
    EXPECT_EQ(s.temperature_c(0), 25.0);
  }
}

TEST(SafetyMonitor, BadConfigThrowsNamingTheJoint) {
  struct Case {
    void (*mutate)(SafetyConfig&);
    const char* expected;
  };
  const Case cases[] = {
      {[](SafetyConfig& c) { c.joints.clear(); }, "SafetyMonitor: the config has no joints"},
      {[](SafetyConfig& c) { c.joints[1].position_min = 2.0; },
       "SafetyMonitor: joint 1 ('shoulder'): position_min 2 rad and position_max 1.5 rad do not "
       "bound a range"},
      {[](SafetyConfig& c) { c.joints[2].position_max = std::nan(""); },
       "SafetyMonitor: joint 2 ('elbow'): position_min -1.5 rad and position_max nan rad"},
      {[](SafetyConfig& c) { c.joints[0].velocity_max = 0.0; },
       "SafetyMonitor: joint 0 ('base'): velocity_max must be > 0 (rad/s, +inf for none), found 0"},
      {[](SafetyConfig& c) { c.joints[2].following_error_max = -0.1; },
       "SafetyMonitor: joint 2 ('elbow'): following_error_max must be > 0"},
      {[](SafetyConfig& c) { c.joints[1].thermal.capacitance = 0.0; },
       "SafetyMonitor: joint 1 ('shoulder'): thermal: capacitance must be finite and > 0 (J/K), "
       "found 0"},
      {[](SafetyConfig& c) { c.joints[2].thermal = ThermalParams{}; },
       "SafetyMonitor: joint 2 ('elbow'): thermal: capacitance"},
      {[](SafetyConfig& c) {
         c.joints[1].name.clear();
         c.joints[1].thermal.derate_start_c = 90.0;
       },
       "SafetyMonitor: joint 1: thermal: derate_stop_c must be finite and above derate_start_c 90"},
      {[](SafetyConfig& c) { c.following_error_time_s = -1.0; },
       "SafetyMonitor: following_error_time_s must be finite and >= 0 (s), found -1"},
      {[](SafetyConfig& c) { c.position_tolerance = std::nan(""); },
       "SafetyMonitor: position_tolerance must be finite and >= 0 (rad), found nan"},
  };
  for (const Case& c : cases) {
    SafetyConfig config = three_joints();
    c.mutate(config);
    const std::string msg = test::message_of<InvalidArgument>([&] { SafetyMonitor bad(config); });
    EXPECT_NE(msg.find(c.expected), std::string::npos) << msg;
  }
  // Default limits are not a usable config: the velocity limit and the servo must be set.
  SafetyConfig defaults;
  defaults.joints.resize(1);
  EXPECT_NE(
      test::message_of<InvalidArgument>([&] { SafetyMonitor bad(defaults); }).find("velocity_max"),
      std::string::npos);
}

TEST(SafetyMonitor, WrongInputSizeThrows) {
  SafetyMonitor dut(three_joints());
  const VecX three = VecX::Zero(3), two = VecX::Zero(2);
  EXPECT_EQ(test::message_of<InvalidArgument>([&] { dut.update(three, two, three, three, 0.01); }),
            "SafetyMonitor::update: q_meas has 2 entries, expected 3 (one per joint)");
  EXPECT_NE(test::message_of<InvalidArgument>([&] {
              dut.update(three, three, three, two, 0.01);
            }).find("torque"),
            std::string::npos);
  EXPECT_NE(test::message_of<InvalidArgument>([&] {
              dut.reset_temperature(3, 30.0);
            }).find("joint index 3"),
            std::string::npos);
  EXPECT_NE(
      test::message_of<InvalidArgument>([&] { (void)dut.thermal(-1); }).find("joint index -1"),
      std::string::npos);
}

TEST(SafetyMonitor, UpdateAllocatesNothing) {
  SafetyMonitor dut(three_joints());
  Inputs in;
  in.torque << 0.5, 1.9, -1.0;
  std::mt19937_64 rng(5);  // inputs drawn before counting
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<double> samples(3000);
  for (double& s : samples) s = noise(rng);
  bool followed = false, cleared = false;
  const long before = g_allocations.load();
  double sink = 0.0;
  for (int k = 0; k < 1000; ++k) {
    in.q_ref.setConstant(0.01 * k / 1000.0);
    for (int j = 0; j < 3; ++j)
      in.q_meas[j] = in.q_ref[j] + samples[static_cast<size_t>(3 * k + j)];
    // A following error held for 0.1 s trips (the reason is formed), a clear, then a NaN.
    if (k >= 400 && k < 450) in.q_meas[1] = 1.0;
    if (k == 600) dut.clear();
    if (k == 700) in.qd_meas[2] = std::nan("");
    const SafetyStatus s = tick(dut, in, 0.002);
    if (k == 449) followed = s.has(Fault::kFollowingError) && s.first_fault_joint == 1;
    if (k == 650) cleared = s.faults == 0;
    sink += s.speed_scale + s.temperature_c(1) + static_cast<double>(s.reason[0]);
  }
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0) << "allocations in SafetyMonitor::update";
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_TRUE(followed);
  EXPECT_TRUE(cleared);
  EXPECT_EQ(dut.status().first_fault, Fault::kNonFiniteInput);
  // The counter works: a vector allocates.
  auto* v = new std::vector<double>(10);
  EXPECT_GT(g_allocations.load(), after);
  delete v;
}

TEST(SafetyMonitor, FaultNames) {
  EXPECT_STREQ(to_string(Fault::kNone), "none");
  EXPECT_STREQ(to_string(Fault::kFollowingError), "following_error");
  EXPECT_STREQ(to_string(Fault::kPositionLimit), "position_limit");
  EXPECT_STREQ(to_string(Fault::kVelocityLimit), "velocity_limit");
  EXPECT_STREQ(to_string(Fault::kOverTemperature), "over_temperature");
  EXPECT_STREQ(to_string(Fault::kNonFiniteInput), "non_finite_input");
  EXPECT_STREQ(to_string(SafetyState::kDerating), "derating");
  // Distinct bits.
  FaultMask all = 0;
  for (Fault f : {Fault::kFollowingError, Fault::kPositionLimit, Fault::kVelocityLimit,
                  Fault::kOverTemperature, Fault::kNonFiniteInput}) {
    EXPECT_EQ(all & bit(f), 0u);
    all |= bit(f);
  }
}

// --- safety_config_for ------------------------------------------------------------------------

ServoTable branchy_servos() {
  ServoTable t;
  t.source_file = "servos.yaml";
  ServoJoint a;
  a.joint = "j1";
  a.servo = ds3225mg();
  ServoJoint b;
  b.joint = "j2";
  b.servo = ds51150();
  b.gear_ratio = 2.0;
  ServoJoint c;
  c.joint = "spin";
  c.servo = mg90s();
  t.joints = {a, b, c};
  return t;
}

TEST(SafetyConfigFor, TakesLimitsFromTheModelAndServosFromTheTable) {
  const auto model = test::branchy();
  const ServoTable servos = branchy_servos();
  const SafetyConfig config = safety_config_for(*model, servos, {"j2", "j1"});
  ASSERT_EQ(config.joints.size(), 2u);
  const SafetyLimits& j2 = config.joints[0];
  EXPECT_EQ(j2.name, "j2");
  EXPECT_EQ(j2.position_min, -2.0);
  EXPECT_EQ(j2.position_max, 2.0);
  EXPECT_EQ(j2.velocity_max, 2.0);
  EXPECT_NEAR(j2.following_error_max, 5.0 * kDeg, 1e-15);
  EXPECT_NEAR(j2.thermal.stall_torque, 2.0 * 150.0 * kKgCm, 1e-12);  // at the joint
  EXPECT_NEAR(j2.thermal.winding_resistance, 10.0 / 7.4, 1e-12);
  EXPECT_EQ(config.joints[1].name, "j1");
  EXPECT_EQ(config.joints[1].position_min, -3.0);
  EXPECT_NEAR(config.joints[1].thermal.stall_torque, 24.5 * kKgCm, 1e-12);
  EXPECT_EQ(config.following_error_time_s, 0.05);
  SafetyMonitor dut(config);  // a valid config
  EXPECT_EQ(dut.num_joints(), 2);
  EXPECT_NEAR(safety_config_for(*model, servos, {"j1"}, 0.1).joints[0].following_error_max, 0.1,
              0.0);
}

TEST(SafetyConfigFor, NamesWhatIsMissing) {
  const auto model = test::branchy();
  const ServoTable servos = branchy_servos();
  const auto msg = [&](std::vector<std::string> names) {
    return test::message_of<InvalidArgument>(
        [&] { (void)safety_config_for(*model, servos, names); });
  };
  EXPECT_NE(msg({"tool_joint"}).find("joint 'tool_joint' is fixed"), std::string::npos);
  EXPECT_NE(msg({"finger_b_joint"}).find("joint 'finger_b_joint' is a mimic joint"),
            std::string::npos);
  EXPECT_NE(msg({"j3"}).find("safety_config_for: joint 'j3': the servo table servos.yaml has no "
                             "entry for it"),
            std::string::npos);
  EXPECT_NE(msg({"spin"}).find("safety_config_for: joint 'spin': thermal_params_for: servo class "
                               "'MG90S': stall_current must be > 0"),
            std::string::npos);
  EXPECT_NE(msg({"nope"}).find("nope"), std::string::npos);
  // No names: every position joint, so the first one without a servo is reported.
  EXPECT_NE(msg({}).find("joint 'j3'"), std::string::npos);
}

}  // namespace
}  // namespace armkit
