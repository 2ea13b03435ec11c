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
/// | gripper | OC3A, PE3, Arduino D5 | – |
///
/// Supply sense: ADC6 (A6) the 10 V rail, ADC7 (A7) the 6.8 V rail, each through a 33 kΩ / 10 kΩ
/// divider.
/// E-stop: PE4 (INT4, Arduino D2), normally-closed contacts to GND, internal pull-up: low while
/// released; high (stop) when pressed, cut or unplugged. Host link: UART0 (PE0/PE1, the
/// USB serial of the board). Timers: 3, 4 and 5 servo PWM (Timer 3's counter, 0.5 µs ticks modulo
/// 20 ms, also times the loop), 1 the 1 kHz control tick.

#include <stdint.h>

namespace armkit {
namespace firmware {

/// Joints (servo + pot pairs).
constexpr uint8_t kJoints = 6;
/// Control loop rate (Hz) and period (ms).
constexpr uint16_t kLoopHz = 1000;
/// The gripper servo (OC3A, PE3, Arduino D5; an MG90S): its pulse at the closed and the open end
/// of the travel (ticks of 0.5 µs: 1000 µs and 2000 µs, the MG90S's range).
constexpr uint16_t kGripperClosedTicks = 2000;
constexpr uint16_t kGripperOpenTicks = 4000;

/// Servo supply sense: each rail through a 33 kΩ / 10 kΩ divider into ADC6 (the 10 V rail of the
/// shoulder and elbow servos) and ADC7 (the 6.8 V rail of the others and the gripper), against
/// AVcc = 5 V: 1 count = 5 V·43/10/1024 = 21.0 mV of rail, full scale 21.5 V.
constexpr uint32_t kSupplyMicrovoltsPerCount = 20996;
/// Brown-out below these counts (8.0 V and 5.5 V: 80 % of nominal, where the servos lose about a
/// third of their torque) for kBrownoutMs; recovered above the upper ones (8.5 V, 5.9 V) for
/// kSupplyRecoverMs.
constexpr uint16_t kBrownoutCounts[2] = {381, 262};
constexpr uint16_t kRecoverCounts[2] = {405, 281};
constexpr uint8_t kBrownoutMs = 5;
constexpr uint8_t kSupplyRecoverMs = 50;

/// STATE messages are sent every this many control periods (100 Hz).
constexpr uint8_t kStateEveryTicks = 10;

/// Firmware version reported in HELLO.
constexpr uint8_t kFwMajor = 0;
constexpr uint8_t kFwMinor = 3;

}  // namespace firmware
}  // namespace armkit
