#pragma once
/// @file
/// The 1 kHz control loop and the device's mode machine.
///
/// Timer 1 (CTC, clock/8, OCR1A = 1999) interrupts every 1 ms. Its handler masks itself,
/// re-enables interrupts (so the UART and ADC interrupts keep running underneath, and a slow
/// EEPROM write in the main loop never delays it) and runs tick(): e-stop; per joint the filtered
/// pot angle and pot check; the link watchdog; per joint the host setpoint extrapolated along its
/// velocity (Δt clamped at 50 ms), clamped to the soft limits and rate limited to vmax, the
/// controller of the selected mode (joint_control.hpp: open loop, PID or hybrid, every joint every
/// tick) on the pot angle, command = setpoint + correction, pulse = pwm_m·command + pwm_c
/// (computed in the tick before the timers latch it), the tracking checks; the gripper slewed
/// towards its target; the supply rails (brown-out); then faults → mode, outputs, the STATE
/// snapshot every 10 ms and the hardware watchdog. Timer 3's counter (0.5 µs, modulo 20 ms) times
/// each tick for STATE (loop_max_us, loop_avg_us over the 10 ticks since the previous STATE; the
/// time spent in nested UART and ADC interrupts included).
///
/// Brown-out (a rail below its threshold for 5 ms, board.hpp): fault 0x100, latched. The servos
/// keep their last pulses (they hold the arm and the object with what torque the rail still gives;
/// detaching would drop both), the setpoints stop, the controller freezes (no integral wind-up
/// against a weak servo) and the tracking checks pause (a sagging arm is not a fault). Once the
/// rails are back for 50 ms the setpoints are re-seated at the measured angles and the controller
/// restarts there, so the servos do not snap back to where they were; the device holds there until
/// CLEAR_FAULT (refused while a rail is low) and the next SETPOINT.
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

/// Sets up the loop (mode disabled) with the calibration, the gains and control mode and the
/// faults found at boot (watchdog reset, invalid EEPROM calibration or gains); configures the
/// e-stop input. Interrupts disabled.
void init(const proto::Calibration (&cal)[kJoints], const proto::Gains (&gains)[kJoints],
          const proto::Following (&following)[kJoints], uint8_t control_mode, uint16_t boot_faults);
/// Starts Timer 1: the loop runs from the next millisecond.
void start();

/// A SETPOINT from the host: positions clamped to the limits, velocities to ±vmax, the
/// feedforward kept for hybrid; refreshes the link watchdog and resumes tracking from hold
/// (not while a brown-out is latched).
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
/// SET_LIMITS for joint (0..5, 0xFF all): kBadJoint, kBadArgument (safety::limits_valid). A
/// following > 0 becomes every controller's window of the joint; 0 keeps them.
Status set_limits(uint8_t joint, const proto::Limits& limits);
/// CAL_GET of joint (0..5): kBadJoint otherwise.
Status get_calibration(uint8_t joint, proto::Calibration& cal);
/// CAL_SET for joint (0..5, 0xFF all): kBadJoint, kBadArgument (not plausible), kNotAllowed while
/// the servos are driven.
Status set_calibration(uint8_t joint, const proto::Calibration& cal);
/// The calibration of all joints (for CAL_SAVE).
void calibration(proto::Calibration (&cal)[kJoints]);
/// Clears report bits (0x80 after a successful CAL_SAVE, 0x200 after GAINS_SAVE).
void clear_fault_bits(uint16_t bits);
/// SET_CONTROL: the controller mode (proto::ControlMode); kBadArgument beyond hybrid. Every
/// joint's controller restarts at its measurement.
Status set_control(uint8_t mode);
/// The controller mode in use.
uint8_t control_mode();
/// FOLLOWING_SET for joint (0..5, 0xFF all): the following window and reaction per controller;
/// the one in use applies at once. kBadJoint, kBadArgument (safety::following_valid).
Status set_following(uint8_t joint, const proto::Following& f);
/// FOLLOWING_GET of joint (0..5): kBadJoint otherwise.
Status get_following(uint8_t joint, proto::Following& f);
/// The following windows of all joints (for GAINS_SAVE).
void following(proto::Following (&out)[kJoints]);
/// GAINS_SET for joint (0..5, 0xFF all): kBadJoint, kBadArgument (gains_valid).
Status set_gains(uint8_t joint, const proto::Gains& gains);
/// GAINS_GET of joint (0..5): kBadJoint otherwise.
Status get_gains(uint8_t joint, proto::Gains& gains);
/// The gains of all joints (for GAINS_SAVE).
void gains(proto::Gains (&gains)[kJoints]);
/// GRIPPER: slew the gripper to target (0..10000) at speed (per second, 0: at once);
/// kBadArgument for a target beyond 10000.
Status set_gripper(const proto::GripperCommand& g);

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
