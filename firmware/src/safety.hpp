#pragma once
/// @file
/// Joint limits and the per-joint fault monitors of the control loop. Pure integer logic with no
/// register access (the e-stop pin and the hardware watchdog live in control.cpp and main.cpp), so
/// the host tests run it too (tests/firmware/safety_test.cpp).
///
/// Fault bits (STATE.faults, docs/protocol.md) and what sets them here:
/// - 0x01 following error: |setpoint − measured| > following for 50 consecutive ms (the window of
///   the controller in use; control.cpp turns it into the warning 0x400 where that controller's
///   reaction is a warning).
/// - 0x02 position limit: measured beyond [min − 0.1 rad, max + 0.1 rad] for 20 consecutive ms.
/// - 0x04 velocity limit: the pot's travel over 10 ms windows faster than
///   vmax + max(vmax/2, 0.5 rad/s) in 3 consecutive windows (one ADC count in 10 ms is already
///   0.37 rad/s, hence the margin).
/// - 0x20 pot open/short: the raw reading < 8 or > 1015 counts for 20 consecutive ms.
/// The first three are checked only while the servos are driven.

#include <stdint.h>

#include "armkit/drivers/protocol.hpp"

namespace armkit {
namespace firmware {

/// STATE.faults bits (proto::FaultBit) as uint16_t constants.
constexpr uint16_t kFaultFollowing = proto::kFaultFollowing;
constexpr uint16_t kFaultPositionLimit = proto::kFaultPosition;
constexpr uint16_t kFaultVelocityLimit = proto::kFaultVelocity;
constexpr uint16_t kFaultLinkLost = proto::kFaultLinkLost;
constexpr uint16_t kFaultEstop = proto::kFaultEstop;
constexpr uint16_t kFaultPot = proto::kFaultPot;
constexpr uint16_t kFaultWatchdogReset = proto::kFaultWatchdogReset;
constexpr uint16_t kFaultCalibration = proto::kFaultCalibration;
constexpr uint16_t kFaultBrownout = proto::kFaultBrownout;
constexpr uint16_t kFaultGains = proto::kFaultGains;
constexpr uint16_t kFaultFollowingWarning = proto::kFaultFollowingWarning;
/// Faults that detach the servos and put the device in mode 3 (fault) until CLEAR_FAULT. Link
/// lost detaches too but leaves mode 0 (disabled); watchdog reset, calibration and gains are
/// reports; a brown-out holds (control.hpp).
constexpr uint16_t kBlockingFaults =
    kFaultFollowing | kFaultPositionLimit | kFaultVelocityLimit | kFaultEstop | kFaultPot;

namespace safety {

/// Margin beyond the soft position limits before a measured position is a fault (µrad).
constexpr int32_t kPositionTolerance = 100000;
/// Consecutive milliseconds a condition must hold before it is a fault.
constexpr uint8_t kPositionFaultMs = 20;
constexpr uint8_t kFollowingFaultMs = 50;
constexpr uint8_t kPotFaultMs = 20;
/// The measured speed is taken over windows of this many milliseconds ...
constexpr uint8_t kVelocityWindowMs = 10;
/// ... and must exceed the limit in this many consecutive windows.
constexpr uint8_t kVelocityFaultWindows = 3;
/// Raw pot readings outside [kPotMin, kPotMax] counts mean an open or shorted pot.
constexpr uint16_t kPotMin = 8;
constexpr uint16_t kPotMax = 1015;

/// One joint's limits as SET_LIMITS gave them, and in the loop's units. The fields the 1 kHz
/// loop reads come first (see control.cpp's Joint: the AVR reaches 64 bytes past a pointer).
struct JointLimits {
  int32_t min_q24 = 0;  ///< setpoint clamp (Q8.24 rad)
  int32_t max_q24 = 0;
  int32_t step_q24 = 0;       ///< largest setpoint change per millisecond (Q8.24 rad), >= 1
  int32_t following_q16 = 0;  ///< largest |setpoint − measured| (Q16 rad)
  int32_t low_q16 = 0;        ///< min − tolerance: a measured position below is a fault (Q16 rad)
  int32_t high_q16 = 0;       ///< max + tolerance
  int32_t window_travel_q16 = 0;  ///< measured travel in a window above which it is too fast
  int32_t velocity_q24 = 0;       ///< vmax per millisecond (Q8.24 rad), clamps host velocities
  proto::Limits given{};          ///< µrad, µrad/s, as set
};

/// The limits used until the host sets its own: ±90° (the nominal calibration's range), 6 rad/s
/// (above every joint of robots/mega6), following 0: the controllers' windows (default_following).
proto::Limits default_limits();
/// Whether SET_LIMITS may set l: −10 rad <= min < max <= 10 rad, 0 < vmax <= kVelocityMax,
/// 0 <= following <= 10 rad (0: the controllers' windows stay as FOLLOWING_SET gave them).
bool limits_valid(const proto::Limits& l);
/// l in the loop's units (l must be valid; a following of 0 leaves following_q16 0 for the caller
/// to fill from the controller's window). 64-bit conversions: main loop only.
JointLimits make_limits(const proto::Limits& l);

/// The following check until the host sets its own (FOLLOWING_SET) or the EEPROM has one: PID and
/// hybrid 10°, a fault; open loop 15°, a warning: open loop cannot correct what the servo's own
/// loop leaves (its lag in motion and its droop under load are the servo's, not a fault of the
/// board), so a wide window that only reports it.
proto::Following default_following();
/// Whether FOLLOWING_SET may set f: each window in (0, 10 rad], warn_only within bits 0..2.
bool following_valid(const proto::Following& f);

/// One joint's fault counters.
struct JointMonitor {
  uint8_t pot_bad_ms = 0;
  uint8_t position_ms = 0;
  uint8_t following_ms = 0;
  uint8_t window_ms = 0;
  uint8_t fast_windows = 0;
  int32_t window_start_q16 = 0;  ///< measured position at the start of the speed window
};

namespace detail {
constexpr int32_t abs32(int32_t v) {
  return v < 0 ? -v : v;
}
// Counts consecutive milliseconds of a condition; true once it has held for `limit`.
inline bool persist(uint8_t& counter, bool condition, uint8_t limit) {
  if (!condition) {
    counter = 0;
    return false;
  }
  if (counter < limit) ++counter;
  return counter >= limit;
}
}  // namespace detail

// The per-millisecond checks are inline: the loop calls them twelve times per millisecond.

/// One millisecond of the pot check with the latest raw reading (counts): kFaultPot once it has
/// been out of range for kPotFaultMs, else 0.
inline uint16_t check_pot(JointMonitor& m, uint16_t raw) {
  return detail::persist(m.pot_bad_ms, raw < kPotMin || raw > kPotMax, kPotFaultMs) ? kFaultPot : 0;
}

/// Restarts the tracking checks (when the servos are attached) from a measured position (Q16).
inline void reset_tracking(JointMonitor& m, int32_t measured_q16) {
  m.position_ms = 0;
  m.following_ms = 0;
  m.window_ms = 0;
  m.fast_windows = 0;
  m.window_start_q16 = measured_q16;
}

/// One millisecond of the tracking checks while the servos are driven: setpoint and measured
/// position (Q16 rad). Returns the fault bits detected (following, position, velocity), else 0.
inline uint16_t check_tracking(JointMonitor& m, const JointLimits& limits, int32_t setpoint_q16,
                               int32_t measured_q16) {
  uint16_t faults = 0;
  // Differences in int32: angles are a few rad, a few 10^5 Q16 units.
  if (detail::persist(m.following_ms,
                      detail::abs32(setpoint_q16 - measured_q16) > limits.following_q16,
                      kFollowingFaultMs)) {
    faults |= kFaultFollowing;
  }
  const bool outside = measured_q16 < limits.low_q16 || measured_q16 > limits.high_q16;
  if (detail::persist(m.position_ms, outside, kPositionFaultMs)) faults |= kFaultPositionLimit;
  if (++m.window_ms >= kVelocityWindowMs) {
    const bool fast = detail::abs32(measured_q16 - m.window_start_q16) > limits.window_travel_q16;
    m.window_ms = 0;
    m.window_start_q16 = measured_q16;
    if (detail::persist(m.fast_windows, fast, kVelocityFaultWindows)) faults |= kFaultVelocityLimit;
  }
  return faults;
}

}  // namespace safety
}  // namespace firmware
}  // namespace armkit
