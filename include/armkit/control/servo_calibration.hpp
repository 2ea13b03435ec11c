#pragma once
/// @file
/// The seed paper's linear servo calibration, PWM = m·θ + c, and its inverse for the feedback
/// potentiometer, ADC = a·θ + d, for one joint. The nominal calibration comes from the servo data
/// file (the joint's zero at the middle of the servo's travel); `armkit calibrate` (the serial
/// driver issue) fits m and c on the real arm. Header-only, no allocation.

#include <cmath>

#include "armkit/model/servo.hpp"

namespace armkit {

/// Angle ↔ pulse width ↔ ADC counts for one joint.
struct ServoCalibration {
  double m = 0.0;          ///< pulse width per joint angle (s/rad)
  double c = 0.0;          ///< pulse width at joint angle 0 (s)
  double a = 0.0;          ///< ADC counts per joint angle (1/rad)
  double d = 0.0;          ///< ADC counts at joint angle 0
  double pulse_min = 0.0;  ///< shortest pulse the servo accepts (s)
  double pulse_max = 0.0;  ///< longest pulse (s)
  int adc_max = 1023;      ///< full-scale ADC count

  /// Nominal calibration from the datasheet: pulse_min..pulse_max and adc_at_min..adc_at_max
  /// span the servo's travel (divided by the gear ratio at the joint), centred on joint zero.
  static ServoCalibration nominal(const ServoJoint& servo) {
    ServoCalibration cal;
    const double travel = servo.servo.travel / servo.gear_ratio;  // joint rad over the travel
    cal.m = (servo.servo.pulse_max - servo.servo.pulse_min) / travel;
    cal.c = 0.5 * (servo.servo.pulse_max + servo.servo.pulse_min);
    cal.a = (servo.adc_at_max - servo.adc_at_min) / travel;
    cal.d = 0.5 * (servo.adc_at_max + servo.adc_at_min);
    cal.pulse_min = servo.servo.pulse_min;
    cal.pulse_max = servo.servo.pulse_max;
    cal.adc_max = (1 << servo.adc_bits) - 1;
    return cal;
  }
  /// Pulse width for joint angle θ (s), clamped to the servo's accepted range.
  [[nodiscard]] double pulse(double theta) const {
    const double p = m * theta + c;
    return p < pulse_min ? pulse_min : (p > pulse_max ? pulse_max : p);
  }
  /// Joint angle a pulse width commands (rad).
  [[nodiscard]] double angle_from_pulse(double pulse_s) const { return (pulse_s - c) / m; }
  /// Ideal (unrounded) ADC reading at joint angle θ.
  [[nodiscard]] double adc(double theta) const { return a * theta + d; }
  /// Joint angle of an ADC reading (rad).
  [[nodiscard]] double angle_from_adc(double counts) const { return (counts - d) / a; }
  /// Joint angle of one ADC count (rad).
  [[nodiscard]] double adc_resolution() const { return 1.0 / std::abs(a); }
};

}  // namespace armkit
