#pragma once
/// @file
/// The seed paper's joint calibration run on the firmware: each joint is swept through setpoints
/// about where the arm stands, the pulse the firmware commands and the angle its pot reads are
/// recorded, and PWM = m·θ + c is fitted by least squares and written to the firmware. With an
/// external angle reference (an angle gauge on the link; in the emulator the simulated arm's
/// true angle with a gauge's noise) the pot's line θ = adc_k·(counts − adc_d) is fitted against
/// the reference too, and the pulse against the reference's angle: the calibration then measures
/// what the pot alone cannot see, the horn's mounting offset, the pot's span and the ADC
/// reference. It runs over any `DeviceDriver`: the serial driver to a board or a pty, or the
/// emulator's lockstep driver.

#include <functional>
#include <vector>

#include "armkit/drivers/device_driver.hpp"

namespace armkit {

/// How the sweep runs.
struct DeviceCalibrationSettings {
  double range_rad = 1.0471975511965976;  ///< sweep width per joint, centred where it stands (rad)
  int points = 7;                         ///< setpoints per joint, ≥ 3
  double settle_s = 0.6;                  ///< hold at each setpoint before reading (s)
  bool save = true;                       ///< save the fits to EEPROM (CAL_SAVE)
  /// The external reference: joint j's link angle (rad) as an instrument measures it where the
  /// arm stands now. Empty: the pot's reading stands for the angle and only the pulse is fitted.
  std::function<double(int joint)> reference;
};

/// One joint's fit: PWM = m·θ + c in timer ticks, and what the firmware had before.
struct DeviceJointFit {
  double m = 0.0;         ///< ticks/rad
  double c = 0.0;         ///< ticks
  double m_before = 0.0;  ///< ticks/rad
  double c_before = 0.0;  ///< ticks
  /// The pot's line θ = adc_k·(counts − adc_d): fitted with a reference, else as it was.
  double adc_k = 0.0;         ///< µrad per count
  double adc_d = 0.0;         ///< counts at θ = 0
  double adc_k_before = 0.0;  ///< µrad per count
  double adc_d_before = 0.0;  ///< counts
};

/// Runs the calibration on `driver` (six joints, not yet activated): sweeps each joint (the
/// setpoint moves between the stops at 0.5 rad/s at most, then holds `settle_s`), returns
/// the arm to where it was found, releases the servos (the firmware takes a calibration only
/// while they are released), writes the fits with CAL_SET and, when asked, saves them.
/// @throws InvalidArgument for settings out of range (range in (0, 170°], points 3..50, settle in
/// (0, 10] s); Error when the link fails, the firmware leaves the enabled mode, a joint does not
/// move or a fit is not one the firmware takes.
std::vector<DeviceJointFit> calibrate_device(DeviceDriver& driver,
                                             const DeviceCalibrationSettings& settings = {});

}  // namespace armkit
