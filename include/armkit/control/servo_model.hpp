#pragma once
/// @file
/// The hobby-servo model shared by the simulator (its physics) and the hybrid controller (its
/// feedforward): the servo's own position loop, PD on its output potentiometer with a dead band,
/// driving a DC motor whose torque falls linearly with speed, τ = τ_stall·(duty − ω/ω_no-load),
/// duty = clamp((e − T_d·ω)/band, −1, 1). Datasheet values come from the servo data file; the
/// values datasheets do not publish are `ServoAssumptions`.

#include <cstdint>
#include <string>
#include <vector>

#include "armkit/control/servo_calibration.hpp"
#include "armkit/model/servo.hpp"

namespace armkit {

/// Servo properties that hobby-servo datasheets do not publish. Each default is a typical value
/// for the class of servo (not fitted to any target); docs/control.md gives the reasoning.
struct ServoAssumptions {
  /// Angle error at which the servo's drive reaches full duty (rad). Digital servos saturate
  /// within a few degrees; 2° here.
  double proportional_band_rad = 0.0349066;
  /// Mechanical time constant of motor + gear train, τ_m = J·ω_no-load/τ_stall (s); sets the
  /// rotor inertia reflected at the output. Small brushed DC motors: 10–20 ms.
  double rotor_time_constant_s = 0.015;
  /// Damping ratio the servo's internal PD gives its own unloaded output (dimensionless).
  double internal_damping_ratio = 1.0;
  /// Gear-train Coulomb friction as a fraction of the stall torque.
  double friction_fraction = 0.02;
  /// Servo frame: the period at which a hobby servo accepts a new pulse (s), 50 Hz.
  double frame_period_s = 0.020;
};

/// One servo unit as the model sees it.
struct ServoUnit {
  std::string joint;
  double stall_torque = 0.0;      ///< N·m at the joint
  double no_load_speed = 0.0;     ///< rad/s at the joint
  double band = 0.0;              ///< proportional band (rad)
  double derivative_time = 0.0;   ///< internal PD derivative time T_d (s)
  double deadband = 0.0;          ///< total dead band (rad)
  double armature = 0.0;          ///< reflected rotor inertia (kg·m²)
  double friction = 0.0;          ///< gear Coulomb friction (N·m)
  double backlash = 0.0;          ///< total play (rad)
  double pot_noise_counts = 0.0;  ///< feedback pot noise, standard deviation (ADC counts)
  ServoCalibration calibration;   ///< nominal pulse and pot mapping

  /// Angle error the servo needs to produce torque τ (N·m) while turning at ω (rad/s), from the
  /// servo loop above in its linear range: e = band·(τ/τ_stall + ω/ω_no-load) + T_d·ω.
  [[nodiscard]] double error_for(double torque, double omega) const {
    return band * (torque / stall_torque + omega / no_load_speed) + derivative_time * omega;
  }
};

/// The units driving `joints`. With `variation` > 0 each unit's stall torque, no-load speed and
/// band are drawn uniformly within ±variation of nominal (SplitMix64 seeded by `seed`): real units
/// differ from their datasheet, and the simulator should not hand the controller exact numbers.
/// @throws InvalidArgument naming a joint without a servo entry or with incomplete datasheet data,
/// or for assumptions out of range.
std::vector<ServoUnit> make_servo_units(const ServoTable& servos,
                                        const std::vector<std::string>& joints,
                                        const ServoAssumptions& assumptions, double variation = 0.0,
                                        std::uint64_t seed = 1);

}  // namespace armkit
