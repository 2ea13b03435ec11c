#pragma once
/// @file
/// The 1 kHz control loop and the device's mode machine.
///
/// Timer 1 (CTC, clock/8, OCR1A = 1999) interrupts every 1 ms. Its handler masks itself,
/// re-enables interrupts (so the UART and ADC interrupts keep running underneath, and a slow
/// EEPROM write in the main loop never delays it) and runs tick(): e-stop; per joint the filtered
/// pot angle and pot check; the link watchdog; per joint the host setpoint extrapolated along its
/// velocity (Δt clamped at 50 ms), clamped to the soft limits and rate limited to vmax, the Q16
/// PID (rad, joint_pid.hpp) on the pot angle (kPidJointsPerTick of the six per tick: board.hpp),
/// command = setpoint + correction, pulse = pwm_m·command + pwm_c (computed in the tick before
/// the timers latch it), the tracking checks; then faults → mode, outputs, the STATE snapshot
/// every 10 ms and the hardware watchdog. Timer 3 runs free at clock/8 (0.5 µs) to time each
/// tick for STATE (loop_max_us, loop_avg_us over the 10 ticks since the previous STATE; the time
/// spent in nested UART and ADC interrupts included).
///
/// Concurrency: the main loop only runs while tick() does not (tick() preempts it and never
/// nests), so the functions below, which run in the main loop with interrupts disabled for a few
/// µs, see and leave the loop's state consistent.

#include <stdint.h>

#include "armkit/drivers/protocol.hpp"
#include "board.hpp"

namespace armkit {
namespace firmware {
namespace control {

/// STATE.mode values (proto::Mode).
constexpr uint8_t kModeDisabled = proto::kDisabled;
constexpr uint8_t kModeEnabled = proto::kEnabled;
constexpr uint8_t kModeHold = proto::kHold;
constexpr uint8_t kModeFault = proto::kFault;
/// Link watchdog: no SETPOINT or HEARTBEAT for this long → hold (ms) ...
constexpr uint16_t kLinkHoldMs = 100;
/// ... and for this long → detach, fault 0x08 (ms).
constexpr uint16_t kLinkDetachMs = 1000;

/// Result of a command: kOk, else the NACK reason (proto::NackReason).
using Status = uint8_t;
constexpr Status kOk = 0;
constexpr Status kBadJoint = proto::kBadJoint;
constexpr Status kBadArgument = proto::kBadArgument;
constexpr Status kNotAllowed = proto::kNotAllowed;

/// Sets up the loop (mode disabled) with the calibration and the faults found at boot (watchdog
/// reset, invalid EEPROM calibration); configures the e-stop input. Interrupts disabled.
void init(const proto::Calibration (&cal)[kJoints], uint16_t boot_faults);
/// Starts Timers 1 and 3: the loop runs from the next millisecond.
void start();

/// A SETPOINT from the host: positions clamped to the limits, velocities to ±vmax; refreshes the
/// link watchdog and resumes tracking from hold.
void on_setpoint(const proto::Setpoint& sp);
/// A HEARTBEAT: refreshes the link watchdog (hold stays hold until the next SETPOINT).
void on_heartbeat();

/// ENABLE: starts tracking from the measured positions (setpoint = measured, PID reset, link
/// watchdog restarted). kNotAllowed while a blocking fault is latched or a joint is outside its
/// limits by more than the tolerance.
Status enable();
/// DISABLE: detaches at once (mode disabled; a fault mode stays fault).
Status disable();
/// CLEAR_FAULT: clears every latched fault but 0x80 (calibration), the e-stop latch only when the
/// input is released (else kNotAllowed, the rest cleared); mode fault → disabled.
Status clear_faults();
/// SET_LIMITS for joint (0..5, 0xFF all): kBadJoint, kBadArgument (safety::limits_valid).
Status set_limits(uint8_t joint, const proto::Limits& limits);
/// CAL_GET of joint (0..5): kBadJoint otherwise.
Status get_calibration(uint8_t joint, proto::Calibration& cal);
/// CAL_SET for joint (0..5, 0xFF all): kBadJoint, kBadArgument (not plausible), kNotAllowed while
/// the servos are driven.
Status set_calibration(uint8_t joint, const proto::Calibration& cal);
/// The calibration of all joints (for CAL_SAVE).
void calibration(proto::Calibration (&cal)[kJoints]);
/// Clears report bits (0x80 after a successful CAL_SAVE).
void clear_fault_bits(uint16_t bits);

/// The latest STATE snapshot (taken every 10 ms by the loop; the rx_* and last_seq fields are
/// left 0 for the caller): true once per snapshot.
bool take_state(proto::State& state);
/// Milliseconds since start() (wraps after 49 days).
uint32_t now_ms();
/// Called by the main loop on every pass: the loop resets the hardware watchdog only when the
/// main loop has checked in since the previous tick, so a stuck main loop resets the chip too.
void main_loop_alive();

}  // namespace control
}  // namespace firmware
}  // namespace armkit
