// The serial protocol v2 (docs/protocol.md). Built for the host and, unchanged, for the
// ATmega2560 with avr-gcc 5.4 as C++14 without a C++ library: see protocol.hpp. `int` is 16 bits
// there, so every shift is done on a value already widened to its final unsigned type.

#include "armkit/drivers/protocol.hpp"

#if defined(__AVR__)
#include <avr/pgmspace.h>
#endif

#include <string.h>

namespace armkit {
namespace proto {

namespace {

// Bytes around the body: type, seq before; CRC after.
const size_t kHeader = 2;
const size_t kCrcSize = 2;

// Body sizes on the wire (docs/protocol.md, Messages).
const size_t kHelloSize = 6;
const size_t kSetpointSize = 10 * kJoints;  // 60
const size_t kCommandSize = 18;
const size_t kAckSize = 18;
const size_t kNackSize = 3;
const size_t kStateSize = 23 + 6 * kJoints;  // 59

// The largest COBS output of a packet: one code byte per started 254-byte block.
const size_t kMaxEncoded = kMaxPacket + 1;
static_assert(kMaxEncoded + 1 == kMaxFrame, "a frame is COBS(packet) + 0x00");
static_assert(kHeader + kStateSize + kCrcSize <= kMaxPacket, "the largest message fits a packet");
static_assert(kHeader + kSetpointSize + kCrcSize <= kMaxPacket, "a SETPOINT fits a packet");

void put_u8(uint8_t*& p, uint8_t v) {
  *p++ = v;
}
void put_u16(uint8_t*& p, uint16_t v) {
  *p++ = static_cast<uint8_t>(v & 0xFFu);
  *p++ = static_cast<uint8_t>(v >> 8);
}
void put_u32(uint8_t*& p, uint32_t v) {
  *p++ = static_cast<uint8_t>(v & 0xFFu);
  *p++ = static_cast<uint8_t>((v >> 8) & 0xFFu);
  *p++ = static_cast<uint8_t>((v >> 16) & 0xFFu);
  *p++ = static_cast<uint8_t>(v >> 24);
}
void put_i32(uint8_t*& p, int32_t v) {
  put_u32(p, static_cast<uint32_t>(v));  // two's complement, modulo 2^32
}
void put_i16(uint8_t*& p, int16_t v) {
  put_u16(p, static_cast<uint16_t>(v));
}
void put_bytes(uint8_t*& p, const uint8_t* v, size_t n) {
  memcpy(p, v, n);
  p += n;
}

uint8_t get_u8(const uint8_t*& p) {
  return *p++;
}
uint16_t get_u16(const uint8_t*& p) {
  const uint16_t v = static_cast<uint16_t>(static_cast<uint16_t>(p[0]) |
                                           static_cast<uint16_t>(static_cast<uint16_t>(p[1]) << 8));
  p += 2;
  return v;
}
uint32_t get_u32(const uint8_t*& p) {
  const uint32_t v = static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
                     (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
  p += 4;
  return v;
}
int32_t get_i32(const uint8_t*& p) {
  const uint32_t u = get_u32(p);
  // Two's complement without relying on the implementation-defined unsigned → signed conversion.
  if (u <= 0x7FFFFFFFul) return static_cast<int32_t>(u);
  return static_cast<int32_t>(static_cast<int32_t>(u - 0x80000000ul) - 0x7FFFFFFFl - 1);
}
int16_t get_i16(const uint8_t*& p) {
  const uint16_t u = get_u16(p);
  if (u <= 0x7FFFu) return static_cast<int16_t>(u);
  return static_cast<int16_t>(static_cast<int16_t>(u - 0x8000u) - 0x7FFF - 1);
}
void get_bytes(const uint8_t*& p, uint8_t* v, size_t n) {
  memcpy(v, p, n);
  p += n;
}

// Writes the body of msg at p (body_size(msg.type) bytes; the type is known).
void write_body(const Message& msg, uint8_t* p) {
  switch (msg.type) {
    case kHello: {
      const Hello& b = msg.body.hello;
      put_u8(p, b.fw_major);
      put_u8(p, b.fw_minor);
      put_u8(p, b.protocol);
      put_u8(p, b.joints);
      put_u16(p, b.loop_hz);
      break;
    }
    case kSetpoint: {
      const Setpoint& b = msg.body.setpoint;
      for (uint8_t j = 0; j < kJoints; ++j) {
        put_i32(p, b.position[j]);
        put_i32(p, b.velocity[j]);
        put_i16(p, b.feedforward[j]);
      }
      break;
    }
    case kCommand: {
      const Command& b = msg.body.command;
      put_u8(p, b.command);
      put_u8(p, b.joint);
      put_bytes(p, b.args, sizeof b.args);
      break;
    }
    case kAck: {
      const Ack& b = msg.body.ack;
      put_u8(p, b.acked_seq);
      put_u8(p, b.command);
      put_bytes(p, b.data, sizeof b.data);
      break;
    }
    case kNack: {
      const Nack& b = msg.body.nack;
      put_u8(p, b.acked_seq);
      put_u8(p, b.command);
      put_u8(p, b.reason);
      break;
    }
    case kState: {
      const State& b = msg.body.state;
      put_u32(p, b.time_ms);
      put_u8(p, b.mode);
      put_u16(p, b.faults);
      put_u16(p, b.loop_max_us);
      put_u16(p, b.loop_avg_us);
      put_u16(p, b.rx_frames);
      put_u16(p, b.rx_errors);
      put_u8(p, b.last_seq);
      put_u8(p, b.control);
      put_u16(p, b.gripper);
      put_u16(p, b.supply_mv[0]);
      put_u16(p, b.supply_mv[1]);
      for (uint8_t j = 0; j < kJoints; ++j) {
        put_i32(p, b.joints[j].position);
        put_u16(p, b.joints[j].pulse);
      }
      break;
    }
    default:  // HELLO_REQUEST, HEARTBEAT: empty
      break;
  }
}

// Reads the body of msg.type from p into msg.body.
void read_body(const uint8_t* p, Message& msg) {
  switch (msg.type) {
    case kHello: {
      Hello& b = msg.body.hello;
      b.fw_major = get_u8(p);
      b.fw_minor = get_u8(p);
      b.protocol = get_u8(p);
      b.joints = get_u8(p);
      b.loop_hz = get_u16(p);
      break;
    }
    case kSetpoint: {
      Setpoint& b = msg.body.setpoint;
      for (uint8_t j = 0; j < kJoints; ++j) {
        b.position[j] = get_i32(p);
        b.velocity[j] = get_i32(p);
        b.feedforward[j] = get_i16(p);
      }
      break;
    }
    case kCommand: {
      Command& b = msg.body.command;
      b.command = get_u8(p);
      b.joint = get_u8(p);
      get_bytes(p, b.args, sizeof b.args);
      break;
    }
    case kAck: {
      Ack& b = msg.body.ack;
      b.acked_seq = get_u8(p);
      b.command = get_u8(p);
      get_bytes(p, b.data, sizeof b.data);
      break;
    }
    case kNack: {
      Nack& b = msg.body.nack;
      b.acked_seq = get_u8(p);
      b.command = get_u8(p);
      b.reason = get_u8(p);
      break;
    }
    case kState: {
      State& b = msg.body.state;
      b.time_ms = get_u32(p);
      b.mode = get_u8(p);
      b.faults = get_u16(p);
      b.loop_max_us = get_u16(p);
      b.loop_avg_us = get_u16(p);
      b.rx_frames = get_u16(p);
      b.rx_errors = get_u16(p);
      b.last_seq = get_u8(p);
      b.control = get_u8(p);
      b.gripper = get_u16(p);
      b.supply_mv[0] = get_u16(p);
      b.supply_mv[1] = get_u16(p);
      for (uint8_t j = 0; j < kJoints; ++j) {
        b.joints[j].position = get_i32(p);
        b.joints[j].pulse = get_u16(p);
      }
      break;
    }
    default:
      break;
  }
}

}  // namespace

#if defined(__AVR__)
namespace {
// The CRC of each byte value, MSB first (poly 0x1021): crc_table[b] = the bitwise loop below run
// on crc = b << 8. Computed by the compiler, kept in flash (512 bytes).
struct CrcTable {
  uint16_t v[256];
};
constexpr uint16_t crc_of_byte(uint16_t crc, uint8_t bits) {
  return bits == 0 ? crc
                   : crc_of_byte(static_cast<uint16_t>((crc & 0x8000u) ? ((crc << 1) ^ 0x1021u)
                                                                       : (crc << 1)),
                                 static_cast<uint8_t>(bits - 1));
}
template <int... I>
struct Seq {};
template <int N, int... I>
struct MakeSeq : MakeSeq<N - 1, N - 1, I...> {};
template <int... I>
struct MakeSeq<0, I...> {
  using type = Seq<I...>;
};
template <int... I>
constexpr CrcTable make_crc_table(Seq<I...>) {
  return CrcTable{{crc_of_byte(static_cast<uint16_t>(static_cast<uint16_t>(I) << 8), 8)...}};
}
const CrcTable kCrcTable PROGMEM = make_crc_table(MakeSeq<256>::type());
static_assert(crc_of_byte(0x0100u, 8) == 0x1021u, "the table's entry for 0x01 is the polynomial");
}  // namespace
#endif

uint16_t crc16(const uint8_t* data, size_t n, uint16_t crc) {
#if defined(__AVR__)
  // Table-driven, a byte per step: ~25 cycles a byte against ~33 for avr-libc's
  // _crc_xmodem_update (itself about 5× faster than the loop below). The same CRC-16/CCITT-FALSE
  // update (poly 0x1021, MSB first), checked against the loop by firmware.protocol_avr_run.
  for (size_t i = 0; i < n; ++i) {
    const uint8_t index = static_cast<uint8_t>((crc >> 8) ^ data[i]);
    crc =
        static_cast<uint16_t>(static_cast<uint16_t>(crc << 8) ^ pgm_read_word(&kCrcTable.v[index]));
  }
  return crc;
#else
  for (size_t i = 0; i < n; ++i) {
    crc = static_cast<uint16_t>(crc ^ static_cast<uint16_t>(static_cast<uint16_t>(data[i]) << 8));
    for (uint8_t bit = 0; bit < 8; ++bit) {
      if (crc & 0x8000u) {
        crc = static_cast<uint16_t>(static_cast<uint16_t>(crc << 1) ^ 0x1021u);
      } else {
        crc = static_cast<uint16_t>(crc << 1);
      }
    }
  }
  return crc;
#endif
}

size_t cobs_encode(const uint8_t* in, size_t n, uint8_t* out) {
  size_t code_at = 0;  // where the current block's code byte goes
  size_t o = 1;
  uint8_t code = 1;  // 1 + data bytes in the current block
  for (size_t i = 0; i < n; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = o++;
      code = 1;
      continue;
    }
    out[o++] = in[i];
    ++code;
    // A full block (254 data bytes, no zero implied) ends here; start the next one only if
    // there is more input, so that a run ending the input needs no extra 0x01 block.
    if (code == 0xFF && i + 1 < n) {
      out[code_at] = code;
      code_at = o++;
      code = 1;
    }
  }
  out[code_at] = code;
  return o;
}

size_t cobs_decode(const uint8_t* in, size_t n, uint8_t* out, size_t cap) {
  if (n == 0) return 0;
  size_t i = 0;
  size_t o = 0;
  while (i < n) {
    const uint8_t code = in[i++];
    if (code == 0) return 0;
    const size_t data = static_cast<size_t>(code - 1);
    if (data > n - i || data > cap - o) return 0;
    for (size_t k = 0; k < data; ++k) {
      const uint8_t b = in[i++];  // read before the write: in and out may be the same buffer
      if (b == 0) return 0;
      out[o++] = b;
    }
    // Every block but the last and the full ones ends in an implied zero.
    if (code != 0xFF && i < n) {
      if (o >= cap) return 0;
      out[o++] = 0;
    }
  }
  return o;
}

namespace {

// The 16-byte records (Calibration, Limits) are four i32 fields each, on the wire in the order of
// the record's field table; one table serves both directions.
int32_t Calibration::*const kCalibrationFields[4] = {&Calibration::pwm_m, &Calibration::pwm_c,
                                                     &Calibration::adc_k, &Calibration::adc_d};
int32_t Limits::*const kLimitsFields[4] = {&Limits::min, &Limits::max, &Limits::vmax,
                                           &Limits::following};

template <class Record>
void pack_i32x4(const Record& record, int32_t Record::*const (&fields)[4], uint8_t out[16]) {
  uint8_t* p = out;
  for (size_t i = 0; i < 4; ++i) put_i32(p, record.*fields[i]);
}

template <class Record>
Record unpack_i32x4(const uint8_t in[16], int32_t Record::*const (&fields)[4]) {
  const uint8_t* p = in;
  Record record;
  for (size_t i = 0; i < 4; ++i) record.*fields[i] = get_i32(p);
  return record;
}

}  // namespace

void pack_calibration(const Calibration& cal, uint8_t out[16]) {
  pack_i32x4(cal, kCalibrationFields, out);
}

Calibration unpack_calibration(const uint8_t in[16]) {
  return unpack_i32x4(in, kCalibrationFields);
}

void pack_limits(const Limits& limits, uint8_t out[16]) {
  pack_i32x4(limits, kLimitsFields, out);
}

Limits unpack_limits(const uint8_t in[16]) {
  return unpack_i32x4(in, kLimitsFields);
}

namespace {
int16_t saturate_i16(int32_t v) {
  return static_cast<int16_t>(v < -32768 ? -32768 : (v > 32767 ? 32767 : v));
}
}  // namespace

void pack_gains(const Gains& gains, uint8_t out[16]) {
  uint8_t* p = out;
  put_i32(p, gains.kp);
  put_i32(p, gains.ki);
  put_i32(p, gains.kd);
  put_i16(p, saturate_i16(gains.kv));
  put_i16(p, saturate_i16(gains.kr));
}

Gains unpack_gains(const uint8_t in[16]) {
  const uint8_t* p = in;
  Gains g;
  g.kp = get_i32(p);
  g.ki = get_i32(p);
  g.kd = get_i32(p);
  g.kv = get_i16(p);
  g.kr = get_i16(p);
  return g;
}

void pack_following(const Following& f, uint8_t out[16]) {
  memset(out, 0, 16);
  uint8_t* p = out;
  for (uint8_t m = 0; m < 3; ++m) put_i32(p, f.window[m]);
  *p = f.warn_only;
}

Following unpack_following(const uint8_t in[16]) {
  const uint8_t* p = in;
  Following f;
  for (uint8_t m = 0; m < 3; ++m) f.window[m] = get_i32(p);
  f.warn_only = *p;
  return f;
}

void pack_gripper(const GripperCommand& g, uint8_t out[16]) {
  memset(out, 0, 16);
  uint8_t* p = out;
  put_u16(p, g.target);
  put_u16(p, g.speed);
}

GripperCommand unpack_gripper(const uint8_t in[16]) {
  const uint8_t* p = in;
  GripperCommand g;
  g.target = get_u16(p);
  g.speed = get_u16(p);
  return g;
}

size_t body_size(uint8_t type) {
  switch (type) {
    case kHelloRequest:
    case kHeartbeat:
      return 0;
    case kHello:
      return kHelloSize;
    case kSetpoint:
      return kSetpointSize;
    case kCommand:
      return kCommandSize;
    case kAck:
      return kAckSize;
    case kNack:
      return kNackSize;
    case kState:
      return kStateSize;
    default:
      return kBadType;
  }
}

size_t encode(const Message& msg, uint8_t* frame) {
  const size_t body = body_size(msg.type);
  if (body == kBadType) return 0;
  uint8_t packet[kMaxPacket];
  packet[0] = msg.type;
  packet[1] = msg.seq;
  write_body(msg, packet + kHeader);
  const size_t crc_at = kHeader + body;
  uint8_t* p = packet + crc_at;
  put_u16(p, crc16(packet, crc_at));
  const size_t n = cobs_encode(packet, crc_at + kCrcSize, frame);
  frame[n] = 0;
  return n + 1;
}

bool decode_packet(const uint8_t* packet, size_t n, Message& out) {
  if (n < kHeader + kCrcSize || n > kMaxPacket) return false;
  const size_t body = body_size(packet[0]);
  if (body == kBadType || n != kHeader + body + kCrcSize) return false;
  const uint8_t* p = packet + kHeader + body;
  if (get_u16(p) != crc16(packet, kHeader + body)) return false;
  memset(&out, 0, sizeof out);
  out.type = packet[0];
  out.seq = packet[1];
  read_body(packet + kHeader, out);
  return true;
}

FrameDecoder::Result FrameDecoder::push(uint8_t byte, Message& out) {
  if (byte != 0) {
    if (len_ < kMaxEncoded) {
      buf_[len_++] = byte;
    } else {
      overflow_ = true;
    }
    return kNone;
  }
  return end_frame(out);
}

// Out of line on AVR: its Message on the stack would make every push set up a stack frame.
#if defined(__AVR__)
__attribute__((noinline))
#endif
FrameDecoder::Result
FrameDecoder::end_frame(Message& out) {
  // The delimiter: the frame in buf_ is complete.
  const size_t len = len_;
  const bool overflow = overflow_;
  len_ = 0;
  overflow_ = false;
  if (len == 0 && !overflow) return kNone;
  if (!overflow) {
    const size_t n = cobs_decode(buf_, len, buf_, kMaxPacket);
    Message msg;
    if (n != 0 && decode_packet(buf_, n, msg)) {
      out = msg;
      ++frames_;
      return kMessage;
    }
  }
  ++errors_;
  return kError;
}

void FrameDecoder::reset() {
  len_ = 0;
  overflow_ = false;
  frames_ = 0;
  errors_ = 0;
}

}  // namespace proto
}  // namespace armkit
