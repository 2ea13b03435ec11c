#pragma once
/// @file
/// The Arduino Mega 2560 board as the firmware uses it: clock, joint count and the pin map
/// (firmware/README.md has the same table for the wiring).
///
/// | joint | servo pulse            | pot   |
/// |-------|------------------------|-------|
/// | 0     | OC4A, PH3, Arduino D6  | ADC0 (A0) |
/// | 1     | OC4B, PH4, Arduino D7  | ADC1 (A1) |
/// | 2     | OC4C, PH5, Arduino D8  | ADC2 (A2) |
/// | 3     | OC5A, PL3, Arduino D46 | ADC3 (A3) |
/// | 4     | OC5B, PL4, Arduino D45 | ADC4 (A4) |
/// | 5     | OC5C, PL5, Arduino D44 | ADC5 (A5) |
///
/// E-stop: PE4 (INT4, Arduino D2), normally-closed contacts to GND, internal pull-up: low while
/// released; high (stop) when pressed, cut or unplugged. Host link: UART0 (PE0/PE1, the
/// USB serial of the board). Timers: 4 and 5 servo PWM, 1 the 1 kHz control tick, 3 free-running
/// 0.5 µs clock for loop timing.

#include <stdint.h>

namespace armkit {
namespace firmware {

/// Joints (servo + pot pairs).
constexpr uint8_t kJoints = 6;
/// Control loop rate (Hz) and period (ms).
constexpr uint16_t kLoopHz = 1000;
/// PID steps per 1 ms tick. 6 (the default): every joint's PID runs at 1 kHz. 3 or 2: the joints
/// take turns, each PID at 500 or 333 Hz (coefficients for h = 2 or 3 ms). Everything else (pots,
/// interpolation, rate limit, safety, link watchdog, e-stop) runs for every joint every tick.
/// Measured in simavr under a 200 Hz SETPOINT stream (Timer 3, reported in STATE): 6 PIDs per
/// tick take 395 µs on average and at most ~650 µs; 3 take 320 µs, at most ~610 µs. A PID step
/// (JointPid, joint_pid.hpp: the control layer's ConstantPid, Pid<Q16>::step specialised for
/// these coefficients) costs ~240–360 cycles on the 16 MHz AVR against ~870–1330 for
/// Pid<Q16>::step, with which six PIDs per tick took 840 µs on average, up to 1.3 ms, and starved
/// the main loop. Set with the CMake cache variable ARMKIT_FIRMWARE_PID_JOINTS_PER_TICK.
#ifndef ARMKIT_FW_PID_JOINTS_PER_TICK
#define ARMKIT_FW_PID_JOINTS_PER_TICK 6
#endif
constexpr uint8_t kPidJointsPerTick = ARMKIT_FW_PID_JOINTS_PER_TICK;
static_assert(kPidJointsPerTick == 6 || kPidJointsPerTick == 3 || kPidJointsPerTick == 2,
              "the PID turns must divide the six joints");

/// STATE messages are sent every this many control periods (100 Hz).
constexpr uint8_t kStateEveryTicks = 10;

/// Firmware version reported in HELLO.
constexpr uint8_t kFwMajor = 0;
constexpr uint8_t kFwMinor = 1;

}  // namespace firmware
}  // namespace armkit
