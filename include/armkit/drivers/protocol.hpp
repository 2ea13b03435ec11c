#pragma once
/// @file
/// The serial protocol between the host and the Arduino Mega firmware, version 2: framing (COBS
/// with a 0x00 delimiter, CRC-16/CCITT-FALSE), the messages and their byte layouts. The contract
/// is docs/protocol.md; this file implements it exactly.
///
/// One source for both ends: this header and src/drivers/protocol.cpp compile as C++20 on the
/// host and as C++14 with avr-gcc 5.4 for the ATmega2560 without a C++ standard library (only
/// <stdint.h>, <stddef.h>, <string.h>; the CTest test firmware.protocol_avr_build proves it). So:
/// no std::, no exception, no heap, plain (not scoped) enums that are stored in uint8_t/uint16_t
/// fields, and nested namespaces written out. Every integer is serialised byte by byte,
/// little-endian, never by copying a struct (padding and `int` differ between AVR and x86).
/// Nothing here allocates or throws; failures are return values.

#include <stddef.h>
#include <stdint.h>

namespace armkit {
namespace proto {

const uint8_t kProtocolVersion = 2;  ///< HELLO.protocol of this implementation
const uint8_t kJoints = 6;           ///< joints in SETPOINT and STATE
const size_t kMaxPacket = 64;        ///< bytes: type + seq + body + CRC
const size_t kMaxFrame = 66;         ///< bytes on the wire: COBS(packet) (≤ 65) + the 0x00
/// body_size() of an unknown type (0xFFFF on AVR, where size_t is 16 bits).
const size_t kBadType = static_cast<size_t>(-1);

/// Packet byte 0.
enum MsgType : uint8_t {
  kHelloRequest = 0x01,  ///< host → device, empty body
  kHello = 0x02,         ///< device → host, Hello
  kSetpoint = 0x10,      ///< host → device, Setpoint; refreshes the link watchdog
  kHeartbeat = 0x11,     ///< host → device, empty body; refreshes the link watchdog
  kCommand = 0x20,       ///< host → device, Command
  kAck = 0x21,           ///< device → host, Ack
  kNack = 0x22,          ///< device → host, Nack
  kState = 0x30          ///< device → host, State (100 Hz)
};

/// Command::command; the meaning of Command::args and Ack::data is in docs/protocol.md.
enum CommandId : uint8_t {
  kEnable = 1,
  kDisable = 2,
  kClearFault = 3,
  kSetLimits = 4,  ///< args: Limits (pack_limits)
  kCalGet = 5,     ///< ACK data: Calibration (pack_calibration)
  kCalSet = 6,     ///< args: Calibration (pack_calibration)
  kCalSave = 7,
  kSetControl = 8,     ///< args[0]: ControlMode
  kGainsSet = 9,       ///< args: Gains (pack_gains)
  kGainsGet = 10,      ///< ACK data: Gains (pack_gains)
  kGainsSave = 11,     ///< writes the gains and the control mode to EEPROM
  kGripper = 12,       ///< args: GripperCommand (pack_gripper)
  kFollowingSet = 13,  ///< args: Following (pack_following)
  kFollowingGet = 14   ///< ACK data: Following (pack_following)
};

/// The device's joint controller (SET_CONTROL, State::control).
enum ControlMode : uint8_t {
  kControlOpenLoop = 0,  ///< command = reference
  kControlPid = 1,       ///< command = reference + PID (derivative on the filtered measurement)
  kControlHybrid = 2     ///< command = reference + host feedforward + kv·velocity + PID
};

/// Nack::reason.
enum NackReason : uint8_t {
  kUnknownCommand = 1,
  kBadJoint = 2,
  kBadArgument = 3,
  kNotAllowed = 4,  ///< not allowed in the current mode
  kEepromFailure = 5
};

/// State::mode.
enum Mode : uint8_t {
  kDisabled = 0,  ///< servos detached
  kEnabled = 1,   ///< tracking setpoints
  kHold = 2,      ///< link lost: holding the last position
  kFault = 3      ///< latched fault
};

/// Bits of State::faults.
enum FaultBit : uint16_t {
  kFaultFollowing = 0x01,      ///< following error
  kFaultPosition = 0x02,       ///< position limit
  kFaultVelocity = 0x04,       ///< velocity limit
  kFaultLinkLost = 0x08,       ///< link lost, detached after hold
  kFaultEstop = 0x10,          ///< e-stop input
  kFaultPot = 0x20,            ///< potentiometer open or short
  kFaultWatchdogReset = 0x40,  ///< the MCU was reset by its watchdog
  kFaultCalibration = 0x80,    ///< EEPROM calibration invalid, defaults in use
  kFaultBrownout = 0x100,      ///< a servo supply rail sagged below its threshold
  kFaultGains = 0x200,         ///< EEPROM gains invalid, defaults in use
  /// Following error beyond the window of a controller whose reaction is a warning (not
  /// blocking; latched until CLEAR_FAULT)
  kFaultFollowingWarning = 0x400
};

/// SETPOINT feedforward unit (µrad): Setpoint::feedforward counts 10 µrad (±0.327 rad).
const int32_t kFeedforwardUnitUrad = 10;
/// Gripper opening and speed units: 1/10000 of the travel (0 closed, 10000 open), per second.
const uint16_t kGripperFull = 10000;

/// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor) of n bytes,
/// continuing from `crc`: crc16("123456789", 9) == 0x29B1.
uint16_t crc16(const uint8_t* data, size_t n, uint16_t crc = 0xFFFF);

/// COBS-encodes n bytes into out, which holds at least n + n/254 + 1 bytes. Writes no
/// delimiter. Returns the encoded length (≥ 1; the output contains no 0x00).
size_t cobs_encode(const uint8_t* in, size_t n, uint8_t* out);

/// Decodes n COBS bytes (without the delimiter) into out (cap bytes). Returns the decoded length,
/// or 0 when the input is empty, contains a 0x00, ends inside a block, or the output exceeds cap
/// (the valid encoding of an empty buffer also gives 0: no packet is empty). `out` may be `in`:
/// decoding never writes ahead of where it reads.
size_t cobs_decode(const uint8_t* in, size_t n, uint8_t* out, size_t cap);

/// HELLO body (6 bytes).
struct Hello {
  uint8_t fw_major;  ///< firmware version, major
  uint8_t fw_minor;  ///< firmware version, minor
  uint8_t protocol;  ///< kProtocolVersion of the firmware
  uint8_t joints;    ///< joint count of the firmware
  uint16_t loop_hz;  ///< control loop rate (Hz)
};

/// SETPOINT body (60 bytes on the wire, per joint position, velocity, feedforward).
struct Setpoint {
  int32_t position[6];     ///< reference joint angle (µrad)
  int32_t velocity[6];     ///< reference joint velocity (µrad/s)
  int16_t feedforward[6];  ///< hybrid: servo command added to the reference (10 µrad units)
};

/// COMMAND body (18 bytes).
struct Command {
  uint8_t command;   ///< CommandId
  uint8_t joint;     ///< joint index, 0xFF: all
  uint8_t args[16];  ///< per command, zero when unused
};

/// ACK body (18 bytes).
struct Ack {
  uint8_t acked_seq;  ///< seq of the COMMAND acknowledged
  uint8_t command;    ///< its CommandId
  uint8_t data[16];   ///< per command, zero when unused
};

/// NACK body (3 bytes).
struct Nack {
  uint8_t acked_seq;  ///< seq of the COMMAND refused
  uint8_t command;    ///< its CommandId
  uint8_t reason;     ///< NackReason
};

/// One joint in STATE (6 bytes on the wire).
struct JointTelemetry {
  int32_t position;  ///< measured joint angle (µrad)
  uint16_t pulse;    ///< commanded pulse width (timer ticks of 0.5 µs)
};

/// STATE body (59 bytes).
struct State {
  uint32_t time_ms;       ///< device time (ms, wraps)
  uint8_t mode;           ///< Mode
  uint16_t faults;        ///< FaultBit set
  uint16_t loop_max_us;   ///< longest control loop iteration since the last STATE (µs)
  uint16_t loop_avg_us;   ///< mean control loop iteration (µs)
  uint16_t rx_frames;     ///< frames received (wraps)
  uint16_t rx_errors;     ///< frames dropped (wraps)
  uint8_t last_seq;       ///< seq of the last frame received from the host
  uint8_t control;        ///< ControlMode in use
  uint16_t gripper;       ///< commanded gripper opening, slewed (1/10000 of the travel)
  uint16_t supply_mv[2];  ///< servo rails as sensed: [0] the 10 V rail, [1] the 6.8 V rail (mV)
  JointTelemetry joints[6];
};

/// Calibration of one joint (16 bytes in Command::args / Ack::data), all Q16.16.
struct Calibration {
  int32_t pwm_m;  ///< timer ticks per rad
  int32_t pwm_c;  ///< timer ticks at θ = 0
  int32_t adc_k;  ///< µrad per ADC count
  int32_t adc_d;  ///< ADC count at θ = 0
};

/// Limits of one joint (16 bytes in Command::args of SET_LIMITS).
struct Limits {
  int32_t min;        ///< lowest angle (µrad)
  int32_t max;        ///< highest angle (µrad)
  int32_t vmax;       ///< speed limit (µrad/s)
  int32_t following;  ///< every controller's following window (µrad); 0 keeps FOLLOWING_SET's
};

/// Controller gains of one joint (16 bytes in Command::args / Ack::data), all Q16.16.
struct Gains {
  int32_t kp;  ///< rad of command per rad of error, [0, 1)
  int32_t ki;  ///< 1/s, [0, 50]
  /// s, [0, 0.1]: Kd·de/dt's measurement half on the filtered measurement (PID and hybrid), and
  /// its reference half kd·velocity in hybrid
  int32_t kd;
  int32_t kv;  ///< s, hybrid velocity feedforward: kv·velocity added to the command, [0, 0.1]
  int32_t kr;  ///< s, PID: Kd·de/dt's reference half, kr·velocity, [0, 0.1]
};

/// The following-error check of one joint (16 bytes in Command::args / Ack::data of
/// FOLLOWING_SET / FOLLOWING_GET): a window per controller, as a servo drive keeps one per gain
/// set, and per controller whether exceeding it for 50 ms is a fault (detach) or a warning.
struct Following {
  int32_t window[3];  ///< largest |setpoint − measured| (µrad), per ControlMode, (0, 10 rad]
  uint8_t warn_only;  ///< bit m set: in ControlMode m the check warns (0x400) instead of faulting
};

/// GRIPPER arguments (the first 4 of the 16 bytes).
struct GripperCommand {
  uint16_t target;  ///< opening to reach (1/10000 of the travel: 0 closed, 10000 open)
  uint16_t speed;   ///< slew rate (1/10000 of the travel per second); 0: at once
};

/// Calibration ↔ 16 bytes: pwm_m, pwm_c, adc_k, adc_d, each i32 little-endian.
void pack_calibration(const Calibration& cal, uint8_t out[16]);
Calibration unpack_calibration(const uint8_t in[16]);

/// Limits ↔ 16 bytes: min, max, vmax, following, each i32 little-endian.
void pack_limits(const Limits& limits, uint8_t out[16]);
Limits unpack_limits(const uint8_t in[16]);

/// Gains ↔ 16 bytes: kp, ki, kd i32 little-endian, then kv, kr i16 little-endian (saturated:
/// a value beyond the range stays beyond it). A valid kv of the 4-field layout (kv i32) reads
/// the same, with kr 0.
void pack_gains(const Gains& gains, uint8_t out[16]);
Gains unpack_gains(const uint8_t in[16]);

/// Following ↔ 16 bytes: window[0..2] i32 little-endian, warn_only u8, then 3 zero bytes.
void pack_following(const Following& f, uint8_t out[16]);
Following unpack_following(const uint8_t in[16]);

/// GripperCommand ↔ 16 bytes: target u16, speed u16, then 12 zero bytes.
void pack_gripper(const GripperCommand& g, uint8_t out[16]);
GripperCommand unpack_gripper(const uint8_t in[16]);

/// One message: the type selects the member of `body` (none for HELLO_REQUEST and HEARTBEAT).
struct Message {
  uint8_t type;  ///< MsgType
  uint8_t seq;   ///< sender's counter (wraps at 255)
  union {
    Hello hello;
    Setpoint setpoint;
    Command command;
    Ack ack;
    Nack nack;
    State state;
  } body;
};

/// The exact body size of a type on the wire (bytes), kBadType for an unknown type.
size_t body_size(uint8_t type);

/// Writes the whole frame of msg (type, seq, body, CRC; COBS; the 0x00) into frame, which holds
/// kMaxFrame bytes. Returns the frame length, or 0 when msg.type is unknown.
size_t encode(const Message& msg, uint8_t* frame);

/// Parses a packet (after COBS decoding): true and `out` filled (unused body bytes zero) when
/// the type is known, n == 2 + body_size(type) + 2 and the CRC matches; false otherwise, with
/// `out` unspecified.
bool decode_packet(const uint8_t* packet, size_t n, Message& out);

/// The streaming receiver: push every received byte. A frame is dropped (kError) when its COBS
/// is malformed, it decodes to an invalid packet (decode_packet), or it grows beyond kMaxFrame
/// (then everything up to the next 0x00 is discarded). Empty frames (0x00 0x00, a common
/// resynchronisation prefix) are ignored. No heap: the frame is decoded in place in buf_.
class FrameDecoder {
 public:
  enum Result : uint8_t {
    kNone = 0,     ///< byte consumed, no frame completed
    kMessage = 1,  ///< a valid frame completed into `out`
    kError = 2     ///< a frame was dropped
  };

  FrameDecoder() { reset(); }

  /// Consumes one byte; `out` is written only when the result is kMessage.
  Result push(uint8_t byte, Message& out);
  /// Valid frames delivered (kMessage results) since reset (wraps).
  uint16_t frames() const { return frames_; }
  /// Frames dropped (kError results) since reset (wraps).
  uint16_t errors() const { return errors_; }
  /// Forgets the partial frame and zeroes the counters.
  void reset();

 private:
  Result end_frame(Message& out);  // push's delimiter: decodes the frame in buf_

  uint8_t buf_[kMaxFrame];  // the COBS bytes of the current frame, decoded in place
  size_t len_;              // bytes in buf_
  bool overflow_;           // the current frame outgrew buf_: discard until the next 0x00
  uint16_t frames_;
  uint16_t errors_;
};

}  // namespace proto
}  // namespace armkit
