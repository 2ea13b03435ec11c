// The serial protocol v2 (docs/protocol.md): CRC and COBS against references, exact byte layouts
// against hand-written frames (their CRCs computed independently with Python's binascii.crc_hqx),
// round trips of every message through the streaming decoder, and seeded corruption and garbage
// sweeps. Global operator new is counted: the protocol never allocates.

#include "armkit/drivers/protocol.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <random>
#include <vector>
#include "alloc_counter.hpp"

namespace armkit::proto {
namespace {

using Bytes = std::vector<uint8_t>;

const uint8_t kAllTypes[] = {kHelloRequest, kHello, kSetpoint, kHeartbeat,
                             kCommand,      kAck,   kNack,     kState};

// CRC-16/CCITT-FALSE one message bit at a time, the textbook shift register: an oracle written
// differently from the byte-wise implementation.
uint16_t crc16_bitwise_reference(const uint8_t* data, size_t n) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < n; ++i) {
    for (int bit = 7; bit >= 0; --bit) {
      const unsigned in = (data[i] >> bit) & 1u;
      const unsigned top = ((crc >> 15) & 1u) ^ in;
      crc = static_cast<uint16_t>(crc << 1);
      if (top) crc ^= 0x1021;
    }
  }
  return crc;
}

Bytes cobs_encode_vec(const Bytes& in) {
  Bytes out(in.size() + in.size() / 254 + 1);
  out.resize(cobs_encode(in.data(), in.size(), out.data()));
  return out;
}

Bytes cobs_decode_vec(const Bytes& in, size_t cap = 4096) {
  Bytes out(cap);
  out.resize(cobs_decode(in.data(), in.size(), out.data(), cap));
  return out;
}

// An int32 that is often 0 or small (so bodies contain zeros, as real ones do) or any value.
int32_t random_i32(std::mt19937& rng) {
  switch (rng() % 4) {
    case 0:
      return 0;
    case 1:
      return static_cast<int32_t>(rng() % 2001) - 1000;
    default:
      return static_cast<int32_t>(rng());
  }
}
uint16_t random_u16(std::mt19937& rng) {
  return static_cast<uint16_t>(rng() % 3 == 0 ? 0 : rng());
}
uint8_t random_u8(std::mt19937& rng) {
  return static_cast<uint8_t>(rng() % 3 == 0 ? 0 : rng());
}

Message random_message(std::mt19937& rng, uint8_t type) {
  Message m;
  std::memset(&m, 0, sizeof m);
  m.type = type;
  m.seq = static_cast<uint8_t>(rng());
  switch (type) {
    case kHello:
      m.body.hello =
          Hello{random_u8(rng), random_u8(rng), random_u8(rng), random_u8(rng), random_u16(rng)};
      break;
    case kSetpoint:
      for (int j = 0; j < kJoints; ++j) {
        m.body.setpoint.position[j] = random_i32(rng);
        m.body.setpoint.velocity[j] = random_i32(rng);
        m.body.setpoint.feedforward[j] = static_cast<int16_t>(random_u16(rng));
      }
      break;
    case kCommand:
      m.body.command.command = random_u8(rng);
      m.body.command.joint = random_u8(rng);
      for (uint8_t& b : m.body.command.args) b = random_u8(rng);
      break;
    case kAck:
      m.body.ack.acked_seq = random_u8(rng);
      m.body.ack.command = random_u8(rng);
      for (uint8_t& b : m.body.ack.data) b = random_u8(rng);
      break;
    case kNack:
      m.body.nack = Nack{random_u8(rng), random_u8(rng), random_u8(rng)};
      break;
    case kState: {
      State& s = m.body.state;
      s.time_ms = static_cast<uint32_t>(random_i32(rng));
      s.mode = random_u8(rng);
      s.faults = random_u16(rng);
      s.loop_max_us = random_u16(rng);
      s.loop_avg_us = random_u16(rng);
      s.rx_frames = random_u16(rng);
      s.rx_errors = random_u16(rng);
      s.last_seq = random_u8(rng);
      s.control = random_u8(rng);
      s.gripper = random_u16(rng);
      s.supply_mv[0] = random_u16(rng);
      s.supply_mv[1] = random_u16(rng);
      for (JointTelemetry& j : s.joints) {
        j.position = random_i32(rng);
        j.pulse = random_u16(rng);
      }
      break;
    }
    default:
      break;
  }
  return m;
}

Message random_message(std::mt19937& rng) {
  return random_message(rng, kAllTypes[rng() % 8]);
}

// Field by field (not by bytes: the union's padding and unused tail are not part of a message).
bool same(const Message& a, const Message& b) {
  if (a.type != b.type || a.seq != b.seq) return false;
  switch (a.type) {
    case kHelloRequest:
    case kHeartbeat:
      return true;
    case kHello: {
      const Hello &x = a.body.hello, &y = b.body.hello;
      return x.fw_major == y.fw_major && x.fw_minor == y.fw_minor && x.protocol == y.protocol &&
             x.joints == y.joints && x.loop_hz == y.loop_hz;
    }
    case kSetpoint:
      for (int j = 0; j < kJoints; ++j) {
        if (a.body.setpoint.position[j] != b.body.setpoint.position[j]) return false;
        if (a.body.setpoint.velocity[j] != b.body.setpoint.velocity[j]) return false;
        if (a.body.setpoint.feedforward[j] != b.body.setpoint.feedforward[j]) return false;
      }
      return true;
    case kCommand:
      return a.body.command.command == b.body.command.command &&
             a.body.command.joint == b.body.command.joint &&
             std::memcmp(a.body.command.args, b.body.command.args, 16) == 0;
    case kAck:
      return a.body.ack.acked_seq == b.body.ack.acked_seq &&
             a.body.ack.command == b.body.ack.command &&
             std::memcmp(a.body.ack.data, b.body.ack.data, 16) == 0;
    case kNack:
      return a.body.nack.acked_seq == b.body.nack.acked_seq &&
             a.body.nack.command == b.body.nack.command && a.body.nack.reason == b.body.nack.reason;
    case kState: {
      const State &x = a.body.state, &y = b.body.state;
      if (x.time_ms != y.time_ms || x.mode != y.mode || x.faults != y.faults ||
          x.loop_max_us != y.loop_max_us || x.loop_avg_us != y.loop_avg_us ||
          x.rx_frames != y.rx_frames || x.rx_errors != y.rx_errors || x.last_seq != y.last_seq ||
          x.control != y.control || x.gripper != y.gripper || x.supply_mv[0] != y.supply_mv[0] ||
          x.supply_mv[1] != y.supply_mv[1]) {
        return false;
      }
      for (int j = 0; j < kJoints; ++j) {
        if (x.joints[j].position != y.joints[j].position) return false;
        if (x.joints[j].pulse != y.joints[j].pulse) return false;
      }
      return true;
    }
    default:
      return false;
  }
}

Bytes encode_vec(const Message& m) {
  Bytes frame(kMaxFrame);
  frame.resize(encode(m, frame.data()));
  return frame;
}

// The packet inside a frame (without the delimiter).
Bytes packet_of(const Bytes& frame) {
  EXPECT_FALSE(frame.empty());
  return cobs_decode_vec(Bytes(frame.begin(), frame.end() - 1));
}

// ---------------------------------------------------------------------------------------- CRC

TEST(Crc16, CheckValueAndReference) {
  const char* check = "123456789";
  EXPECT_EQ(crc16(reinterpret_cast<const uint8_t*>(check), 9), 0x29B1);
  EXPECT_EQ(crc16(nullptr, 0), 0xFFFF);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 2000; ++trial) {
    Bytes b(rng() % 80);
    for (uint8_t& x : b) x = static_cast<uint8_t>(rng());
    const uint16_t dut = crc16(b.data(), b.size());
    ASSERT_EQ(dut, crc16_bitwise_reference(b.data(), b.size())) << "length " << b.size();
    // Continuing from a partial CRC equals the CRC of the whole.
    const size_t cut = b.empty() ? 0 : rng() % b.size();
    EXPECT_EQ(crc16(b.data() + cut, b.size() - cut, crc16(b.data(), cut)), dut);
  }
}

// --------------------------------------------------------------------------------------- COBS

TEST(Cobs, KnownEncodings) {
  // The examples of Cheshire & Baker's scheme (as commonly tabulated).
  EXPECT_EQ(cobs_encode_vec({0x00}), (Bytes{0x01, 0x01}));
  EXPECT_EQ(cobs_encode_vec({0x00, 0x00}), (Bytes{0x01, 0x01, 0x01}));
  EXPECT_EQ(cobs_encode_vec({0x11, 0x22, 0x00, 0x33}), (Bytes{0x03, 0x11, 0x22, 0x02, 0x33}));
  EXPECT_EQ(cobs_encode_vec({0x11, 0x22, 0x33, 0x44}), (Bytes{0x05, 0x11, 0x22, 0x33, 0x44}));
  EXPECT_EQ(cobs_encode_vec({0x11, 0x00, 0x00, 0x00}), (Bytes{0x02, 0x11, 0x01, 0x01, 0x01}));
  EXPECT_EQ(cobs_encode_vec({}), (Bytes{0x01}));
  // 254 non-zero bytes fill one block exactly; no extra 0x01 block follows at the end.
  Bytes run254(254);
  for (size_t i = 0; i < run254.size(); ++i) run254[i] = static_cast<uint8_t>(i + 1);
  Bytes expected{0xFF};
  expected.insert(expected.end(), run254.begin(), run254.end());
  EXPECT_EQ(cobs_encode_vec(run254), expected);
  // 255 non-zero bytes: a full block, then a block of one.
  Bytes run255 = run254;
  run255.push_back(0xFF);
  expected.insert(expected.end(), {0x02, 0xFF});
  EXPECT_EQ(cobs_encode_vec(run255), expected);
  // The encoding that ends a full block with an empty 0x01 block decodes the same.
  Bytes with_tail{0xFF};
  with_tail.insert(with_tail.end(), run254.begin(), run254.end());
  with_tail.push_back(0x01);
  EXPECT_EQ(cobs_decode_vec(with_tail), run254);
}

void expect_round_trip(const Bytes& in) {
  const Bytes enc = cobs_encode_vec(in);
  ASSERT_LE(enc.size(), in.size() + in.size() / 254 + 1);
  ASSERT_GE(enc.size(), 1u);
  for (uint8_t b : enc) ASSERT_NE(b, 0) << "a zero in the encoding of " << in.size() << " bytes";
  EXPECT_EQ(cobs_decode_vec(enc), in) << in.size() << " bytes";
  // Exactly enough room is enough; one byte less fails.
  Bytes out(in.size());
  EXPECT_EQ(cobs_decode(enc.data(), enc.size(), out.data(), out.size()), in.size());
  if (!in.empty()) {
    EXPECT_EQ(cobs_decode(enc.data(), enc.size(), out.data(), in.size() - 1), 0u);
  }
  // In place.
  Bytes buf = enc;
  ASSERT_EQ(cobs_decode(buf.data(), buf.size(), buf.data(), buf.size()), in.size());
  EXPECT_TRUE(std::equal(in.begin(), in.end(), buf.begin()));
}

TEST(Cobs, RandomRoundTrips) {
  std::mt19937 rng(5);
  for (size_t n = 0; n <= kMaxPacket; ++n) {
    for (int trial = 0; trial < 200; ++trial) {
      Bytes b(n);
      const unsigned zero_per_mille = rng() % 1001;  // from no zeros to all zeros
      for (uint8_t& x : b) {
        x = (rng() % 1000 < zero_per_mille) ? 0 : static_cast<uint8_t>(1 + rng() % 255);
      }
      expect_round_trip(b);
    }
    expect_round_trip(Bytes(n, 0x00));
    expect_round_trip(Bytes(n, 0xA5));
  }
}

TEST(Cobs, BlockBoundaries) {
  // Runs of non-zero bytes around the 254-byte block, alone, before and after zeros.
  for (size_t run : {253u, 254u, 255u, 256u, 507u, 508u, 509u, 510u, 762u}) {
    Bytes r(run, 0x42);
    expect_round_trip(r);
    Bytes z_r(run + 1, 0x42);
    z_r[0] = 0x00;
    expect_round_trip(z_r);
    Bytes r_z = r;
    r_z.push_back(0x00);
    expect_round_trip(r_z);
    Bytes r_z_r = r_z;
    r_z_r.insert(r_z_r.end(), r.begin(), r.end());
    expect_round_trip(r_z_r);
  }
  expect_round_trip(Bytes(600, 0x00));
}

TEST(Cobs, RejectsMalformed) {
  EXPECT_EQ(cobs_decode_vec({}).size(), 0u);
  EXPECT_EQ(cobs_decode_vec({0x00}).size(), 0u);                    // a zero code
  EXPECT_EQ(cobs_decode_vec({0x03, 0x11, 0x00}).size(), 0u);        // a zero data byte
  EXPECT_EQ(cobs_decode_vec({0x05, 0x11, 0x22}).size(), 0u);        // the block runs past the end
  EXPECT_EQ(cobs_decode_vec({0x02, 0x11, 0x04, 0x22}).size(), 0u);  // the second one too
  EXPECT_EQ(cobs_decode_vec({0x02, 0x11, 0x02, 0x22}).size(), 3u);  // (well formed: 11 00 22)
  // Overflow of the output by the implied zero alone.
  const Bytes enc{0x02, 0x11, 0x02, 0x22};
  uint8_t out[2];
  EXPECT_EQ(cobs_decode(enc.data(), enc.size(), out, 1), 0u);
  EXPECT_EQ(cobs_decode(enc.data(), enc.size(), out, 2), 0u);
}

// ----------------------------------------------------------------------- layouts and sizes

TEST(Protocol, BodySizes) {
  EXPECT_EQ(body_size(kHelloRequest), 0u);
  EXPECT_EQ(body_size(kHello), 6u);
  EXPECT_EQ(body_size(kSetpoint), 60u);
  EXPECT_EQ(body_size(kHeartbeat), 0u);
  EXPECT_EQ(body_size(kCommand), 18u);
  EXPECT_EQ(body_size(kAck), 18u);
  EXPECT_EQ(body_size(kNack), 3u);
  EXPECT_EQ(body_size(kState), 59u);
  int known = 0;
  for (int t = 0; t < 256; ++t) {
    const size_t s = body_size(static_cast<uint8_t>(t));
    if (s == kBadType) continue;
    ++known;
    EXPECT_LE(2 + s + 2, kMaxPacket);
  }
  EXPECT_EQ(known, 8);
  Message m{};
  m.type = 0x99;
  uint8_t frame[kMaxFrame];
  EXPECT_EQ(encode(m, frame), 0u) << "an unknown type is not encoded";
}

TEST(Protocol, SetpointByteLayout) {
  // Per joint: position i32, velocity i32, feedforward i16 (bytes and CRC from Python's struct
  // and binascii.crc_hqx; the packet is the largest, exactly kMaxPacket bytes).
  Message m{};
  m.type = kSetpoint;
  m.seq = 7;
  const int32_t pos[6] = {0x12345678, 1, -1000000, 0, -1, 2147483647};
  const int32_t vel[6] = {-2, -2147483647 - 1, 1000000, 0, 300, 0};
  const int16_t ff[6] = {0, -1, 32767, -32768, 1234, -500};
  for (int j = 0; j < 6; ++j) {
    m.body.setpoint.position[j] = pos[j];
    m.body.setpoint.velocity[j] = vel[j];
    m.body.setpoint.feedforward[j] = ff[j];
  }
  const Bytes packet{0x10, 0x07, 0x78, 0x56, 0x34, 0x12, 0xFE, 0xFF, 0xFF, 0xFF, 0x00, 0x00, 0x01,
                     0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0xFF, 0xFF, 0xC0, 0xBD, 0xF0, 0xFF,
                     0x40, 0x42, 0x0F, 0x00, 0xFF, 0x7F, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
                     0x00, 0x00, 0x80, 0xFF, 0xFF, 0xFF, 0xFF, 0x2C, 0x01, 0x00, 0x00, 0xD2, 0x04,
                     0xFF, 0xFF, 0xFF, 0x7F, 0x00, 0x00, 0x00, 0x00, 0x0C, 0xFE, 0xA2, 0x37};
  const Bytes frame{0x0B, 0x10, 0x07, 0x78, 0x56, 0x34, 0x12, 0xFE, 0xFF, 0xFF, 0xFF,
                    0x01, 0x02, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x0B, 0x80, 0xFF,
                    0xFF, 0xC0, 0xBD, 0xF0, 0xFF, 0x40, 0x42, 0x0F, 0x03, 0xFF, 0x7F,
                    0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x08, 0x80, 0xFF,
                    0xFF, 0xFF, 0xFF, 0x2C, 0x01, 0x01, 0x07, 0xD2, 0x04, 0xFF, 0xFF,
                    0xFF, 0x7F, 0x01, 0x01, 0x01, 0x05, 0x0C, 0xFE, 0xA2, 0x37, 0x00};
  EXPECT_EQ(packet.size(), kMaxPacket);
  EXPECT_EQ(frame.size(), kMaxFrame);
  const Bytes dut = encode_vec(m);
  EXPECT_EQ(dut, frame);
  EXPECT_EQ(packet_of(dut), packet);
  Message back;
  ASSERT_TRUE(decode_packet(packet.data(), packet.size(), back));
  EXPECT_TRUE(same(back, m));
}

TEST(Protocol, StateByteLayout) {
  Message m{};
  m.type = kState;
  m.seq = 0xFF;
  State& s = m.body.state;
  s.time_ms = 0xDEADBEEF;
  s.mode = kEnabled;
  s.faults = kFaultFollowing | kFaultCalibration | kFaultBrownout;
  s.loop_max_us = 1234;
  s.loop_avg_us = 456;
  s.rx_frames = 65535;
  s.rx_errors = 3;
  s.last_seq = 0x42;
  s.control = kControlHybrid;
  s.gripper = 7500;
  s.supply_mv[0] = 10012;
  s.supply_mv[1] = 6800;
  const int32_t pos[6] = {1570796, -1570796, 0, -1, 123456, 2147483647};
  const uint16_t pulse[6] = {3000, 2000, 4000, 0xFFFF, 1500, 0};
  for (int j = 0; j < 6; ++j) s.joints[j] = JointTelemetry{pos[j], pulse[j]};
  const Bytes packet{0x30, 0xFF, 0xEF, 0xBE, 0xAD, 0xDE, 0x01, 0x81, 0x01, 0xD2, 0x04, 0xC8, 0x01,
                     0xFF, 0xFF, 0x03, 0x00, 0x42, 0x02, 0x4C, 0x1D, 0x1C, 0x27, 0x90, 0x1A, 0xEC,
                     0xF7, 0x17, 0x00, 0xB8, 0x0B, 0x14, 0x08, 0xE8, 0xFF, 0xD0, 0x07, 0x00, 0x00,
                     0x00, 0x00, 0xA0, 0x0F, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x40, 0xE2, 0x01,
                     0x00, 0xDC, 0x05, 0xFF, 0xFF, 0xFF, 0x7F, 0x00, 0x00, 0x21, 0xF4};
  const Bytes frame{0x11, 0x30, 0xFF, 0xEF, 0xBE, 0xAD, 0xDE, 0x01, 0x81, 0x01, 0xD2, 0x04, 0xC8,
                    0x01, 0xFF, 0xFF, 0x03, 0x0C, 0x42, 0x02, 0x4C, 0x1D, 0x1C, 0x27, 0x90, 0x1A,
                    0xEC, 0xF7, 0x17, 0x09, 0xB8, 0x0B, 0x14, 0x08, 0xE8, 0xFF, 0xD0, 0x07, 0x01,
                    0x01, 0x01, 0x0C, 0xA0, 0x0F, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x40, 0xE2,
                    0x01, 0x07, 0xDC, 0x05, 0xFF, 0xFF, 0xFF, 0x7F, 0x01, 0x03, 0x21, 0xF4, 0x00};
  const Bytes dut = encode_vec(m);
  EXPECT_EQ(dut, frame);
  EXPECT_EQ(packet_of(dut), packet);
  Message back;
  ASSERT_TRUE(decode_packet(packet.data(), packet.size(), back));
  EXPECT_TRUE(same(back, m));
}

TEST(Protocol, EmptyAndSmallBodies) {
  // HEARTBEAT seq 0: 11 00 | CRC; NACK: 22 05 | 09 04 02 | CRC (layout per docs/protocol.md).
  Message hb{};
  hb.type = kHeartbeat;
  const Bytes p = packet_of(encode_vec(hb));
  ASSERT_EQ(p.size(), 4u);
  EXPECT_EQ(p[0], 0x11);
  EXPECT_EQ(p[1], 0x00);
  const uint16_t crc = crc16_bitwise_reference(p.data(), 2);
  EXPECT_EQ(p[2], crc & 0xFF);
  EXPECT_EQ(p[3], crc >> 8);
  Message nack{};
  nack.type = kNack;
  nack.seq = 5;
  nack.body.nack = Nack{9, kSetLimits, kBadArgument};
  const Bytes q = packet_of(encode_vec(nack));
  EXPECT_EQ(Bytes(q.begin(), q.end() - 2), (Bytes{0x22, 0x05, 0x09, 0x04, 0x03}));
  Message hello{};
  hello.type = kHello;
  hello.body.hello = Hello{1, 2, kProtocolVersion, kJoints, 1000};
  const Bytes h = packet_of(encode_vec(hello));
  EXPECT_EQ(Bytes(h.begin() + 2, h.end() - 2), (Bytes{0x01, 0x02, 0x02, 0x06, 0xE8, 0x03}));
}

TEST(Protocol, GainsAndGripperPacking) {
  const Gains g{19661, 6 * 65536, -1311, 655, 1311};
  uint8_t b[16];
  pack_gains(g, b);
  EXPECT_EQ(Bytes(b, b + 16), (Bytes{0xCD, 0x4C, 0x00, 0x00, 0x00, 0x00, 0x06, 0x00, 0xE1, 0xFA,
                                     0xFF, 0xFF, 0x8F, 0x02, 0x1F, 0x05}));
  const Gains back = unpack_gains(b);
  EXPECT_EQ(back.kp, g.kp);
  EXPECT_EQ(back.ki, g.ki);
  EXPECT_EQ(back.kd, g.kd);
  EXPECT_EQ(back.kv, g.kv);
  EXPECT_EQ(back.kr, g.kr);
  // kv and kr are 16 bits: beyond that they saturate, so an invalid gain stays invalid.
  pack_gains(Gains{0, 0, 0, 0x7FFFFFFF, -100000}, b);
  EXPECT_EQ(unpack_gains(b).kv, 32767);
  EXPECT_EQ(unpack_gains(b).kr, -32768);
  // The 4-field layout (kv an i32): a kv within its range reads the same, with kr 0.
  const Bytes old{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x8F, 0x02, 0x00, 0x00};
  EXPECT_EQ(unpack_gains(old.data()).kv, 655);
  EXPECT_EQ(unpack_gains(old.data()).kr, 0);
  std::memset(b, 0xAA, sizeof b);
  pack_gripper(GripperCommand{10000, 50000}, b);
  EXPECT_EQ(Bytes(b, b + 16), (Bytes{0x10, 0x27, 0x50, 0xC3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}))
      << "target, speed, then zeros";
  const GripperCommand gc = unpack_gripper(b);
  EXPECT_EQ(gc.target, 10000);
  EXPECT_EQ(gc.speed, 50000);
}

// FOLLOWING_SET/GET's 16 bytes: three windows (µrad) little-endian, the warn bits, three zeros.
TEST(Protocol, FollowingPacking) {
  const Following f{{261799, 174533, -2}, 0x05};
  uint8_t b[16];
  std::memset(b, 0xAA, sizeof b);
  pack_following(f, b);
  EXPECT_EQ(Bytes(b, b + 16), (Bytes{0xA7, 0xFE, 0x03, 0x00, 0xC5, 0xA9, 0x02, 0x00, 0xFE, 0xFF,
                                     0xFF, 0xFF, 0x05, 0, 0, 0}));
  const Following back = unpack_following(b);
  for (int m = 0; m < 3; ++m) EXPECT_EQ(back.window[m], f.window[m]);
  EXPECT_EQ(back.warn_only, 0x05);
}

// Version 1's SETPOINT (48-byte body) and STATE (52) are refused: the host and the firmware ship
// together and a mismatched pair must not half-work. So are one byte more or less than v2's.
TEST(Protocol, VersionOneAndOffByOneLengthsAreRejected) {
  for (uint8_t type : {kSetpoint, kState}) {
    const size_t v2 = body_size(type);
    for (size_t body : {type == kSetpoint ? size_t{48} : size_t{52}, v2 - 1, v2 + 1}) {
      Bytes p(2 + body + 2, 0x11);
      p[0] = type;
      const uint16_t crc = crc16(p.data(), 2 + body);
      p[2 + body] = static_cast<uint8_t>(crc & 0xFF);
      p[3 + body] = static_cast<uint8_t>(crc >> 8);
      Message out;
      EXPECT_FALSE(decode_packet(p.data(), p.size(), out)) << int(type) << " body " << body;
    }
  }
}

TEST(Protocol, CalibrationAndLimitsPacking) {
  const Calibration cal{-65536, 3000 << 16, 0x7FFFFFFF, 512 << 16};
  uint8_t b[16];
  pack_calibration(cal, b);
  const uint8_t expected_cal[16] = {0x00, 0x00, 0xFF, 0xFF, 0x00, 0x00, 0xB8, 0x0B,
                                    0xFF, 0xFF, 0xFF, 0x7F, 0x00, 0x00, 0x00, 0x02};
  EXPECT_EQ(std::memcmp(b, expected_cal, 16), 0);
  const Calibration c2 = unpack_calibration(b);
  EXPECT_EQ(c2.pwm_m, cal.pwm_m);
  EXPECT_EQ(c2.pwm_c, cal.pwm_c);
  EXPECT_EQ(c2.adc_k, cal.adc_k);
  EXPECT_EQ(c2.adc_d, cal.adc_d);
  const Limits lim{-2147483647 - 1, 1570796, 3000000, -7};
  pack_limits(lim, b);
  const uint8_t expected_lim[16] = {0x00, 0x00, 0x00, 0x80, 0xEC, 0xF7, 0x17, 0x00,
                                    0xC0, 0xC6, 0x2D, 0x00, 0xF9, 0xFF, 0xFF, 0xFF};
  EXPECT_EQ(std::memcmp(b, expected_lim, 16), 0);
  const Limits l2 = unpack_limits(b);
  EXPECT_EQ(l2.min, lim.min);
  EXPECT_EQ(l2.max, lim.max);
  EXPECT_EQ(l2.vmax, lim.vmax);
  EXPECT_EQ(l2.following, lim.following);
}

TEST(Protocol, DecodePacketRejects) {
  std::mt19937 rng(3);
  const Message m = random_message(rng, kState);
  const Bytes p = packet_of(encode_vec(m));
  Message out;
  ASSERT_TRUE(decode_packet(p.data(), p.size(), out));
  EXPECT_TRUE(same(out, m));
  EXPECT_FALSE(decode_packet(p.data(), p.size() - 1, out)) << "short";
  Bytes longer = p;
  longer.push_back(0);
  EXPECT_FALSE(decode_packet(longer.data(), longer.size(), out)) << "long";
  EXPECT_FALSE(decode_packet(p.data(), 3, out));
  EXPECT_FALSE(decode_packet(p.data(), 0, out));
  // An unknown type with a valid CRC.
  Bytes unknown{0x55, 0x01};
  const uint16_t crc = crc16(unknown.data(), 2);
  unknown.push_back(static_cast<uint8_t>(crc & 0xFF));
  unknown.push_back(static_cast<uint8_t>(crc >> 8));
  EXPECT_FALSE(decode_packet(unknown.data(), unknown.size(), out));
  // Every 1- and 2-bit error is caught (CRC-16/CCITT has Hamming distance 4 at this length),
  // including the type flips COMMAND 0x20 <-> ACK 0x21, which have the same body size.
  const size_t bits = p.size() * 8;
  long tried = 0;
  for (size_t i = 0; i < bits; ++i) {
    for (size_t k = i; k < bits; ++k) {
      Bytes c = p;
      c[i / 8] ^= static_cast<uint8_t>(1u << (i % 8));
      if (k != i) c[k / 8] ^= static_cast<uint8_t>(1u << (k % 8));
      ASSERT_FALSE(decode_packet(c.data(), c.size(), out)) << "bits " << i << ", " << k;
      ++tried;
    }
  }
  EXPECT_EQ(tried, static_cast<long>(bits * (bits + 1) / 2));
}

// ------------------------------------------------------------------------- streaming decoder

// Pushes a byte sequence; returns the messages delivered.
std::vector<Message> push_all(FrameDecoder& dut, const Bytes& stream) {
  std::vector<Message> got;
  for (uint8_t b : stream) {
    Message m;
    if (dut.push(b, m) == FrameDecoder::kMessage) got.push_back(m);
  }
  return got;
}

TEST(FrameDecoder, EveryTypeRoundTrips) {
  std::mt19937 rng(1);
  FrameDecoder dut;
  int sent = 0;
  for (int trial = 0; trial < 500; ++trial) {
    for (uint8_t type : kAllTypes) {
      const Message m = random_message(rng, type);
      const Bytes frame = encode_vec(m);
      ASSERT_FALSE(frame.empty());
      ASSERT_LE(frame.size(), kMaxFrame);
      ASSERT_EQ(frame.back(), 0);
      EXPECT_EQ(std::count(frame.begin(), frame.end(), 0), 1) << "only the delimiter is zero";
      // Byte by byte: nothing before the delimiter, the message at it.
      for (size_t i = 0; i + 1 < frame.size(); ++i) {
        Message out;
        ASSERT_EQ(dut.push(frame[i], out), FrameDecoder::kNone);
      }
      Message out;
      ASSERT_EQ(dut.push(0, out), FrameDecoder::kMessage) << "type " << int(type);
      EXPECT_TRUE(same(out, m)) << "type " << int(type);
      ++sent;
    }
  }
  EXPECT_EQ(dut.frames(), sent);
  EXPECT_EQ(dut.errors(), 0);
}

TEST(FrameDecoder, BackToBackWithLeadingGarbage) {
  std::mt19937 rng(2);
  std::vector<Message> sent;
  Bytes stream;
  // A receiver that starts mid-frame sees garbage up to the first delimiter.
  for (int i = 0; i < 37; ++i) stream.push_back(static_cast<uint8_t>(1 + rng() % 255));
  stream.push_back(0x00);
  stream.push_back(0x00);  // an empty frame is ignored
  for (int i = 0; i < 100; ++i) {
    sent.push_back(random_message(rng));
    const Bytes f = encode_vec(sent.back());
    stream.insert(stream.end(), f.begin(), f.end());
  }
  FrameDecoder dut;
  const std::vector<Message> got = push_all(dut, stream);
  ASSERT_EQ(got.size(), sent.size());
  for (size_t i = 0; i < got.size(); ++i) EXPECT_TRUE(same(got[i], sent[i])) << i;
  EXPECT_EQ(dut.frames(), 100);
  EXPECT_EQ(dut.errors(), 1) << "the garbage is one dropped frame";
  dut.reset();
  EXPECT_EQ(dut.frames(), 0);
  EXPECT_EQ(dut.errors(), 0);
}

TEST(FrameDecoder, OverflowIsDroppedAndRecovers) {
  std::mt19937 rng(4);
  FrameDecoder dut;
  Message out;
  for (int i = 0; i < 500; ++i) {
    ASSERT_EQ(dut.push(static_cast<uint8_t>(1 + rng() % 255), out), FrameDecoder::kNone);
  }
  EXPECT_EQ(dut.push(0, out), FrameDecoder::kError);
  EXPECT_EQ(dut.errors(), 1);
  // The longest valid frame right after, then a frame one byte too long (a valid frame with a
  // non-zero byte in front: 66 bytes before the delimiter).
  const Message m = random_message(rng, kState);
  const Bytes f = encode_vec(m);
  std::vector<Message> got = push_all(dut, f);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(same(got[0], m));
  Bytes too_long(kMaxFrame - f.size() + 1, 0x01);
  too_long.insert(too_long.end(), f.begin(), f.end());
  ASSERT_EQ(too_long.size(), kMaxFrame + 1);
  EXPECT_TRUE(push_all(dut, too_long).empty());
  EXPECT_EQ(dut.errors(), 2);
  got = push_all(dut, f);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(same(got[0], m));
  EXPECT_EQ(dut.frames(), 2);
}

TEST(FrameDecoder, CountersWrap) {
  FrameDecoder dut;
  Message hb{};
  hb.type = kHeartbeat;
  const Bytes f = encode_vec(hb);
  for (int i = 0; i < 65537; ++i) push_all(dut, f);
  EXPECT_EQ(dut.frames(), 1);
}

// Seeded: 200 000 random valid frames, each byte (delimiters too) replaced by another value
// with probability 1 %. No frame that differs from the one sent may be accepted.
TEST(FrameDecoder, CorruptedStreamNeverDeliversWrongContent) {
  std::mt19937 rng(20240607);
  const int kFrames = 200000;
  FrameDecoder dut;
  long accepted_ok = 0, accepted_wrong = 0, rejected = 0, corrupted_frames = 0;
  // A shadow of the receiver's buffer, to count the dropped frames that only the CRC caught.
  std::array<uint8_t, 512> shadow{};
  size_t shadow_len = 0;
  long crc_only_rejects = 0;
  for (int k = 0; k < kFrames; ++k) {
    const Message m = random_message(rng);
    Bytes f = encode_vec(m);
    bool corrupted = false;
    for (uint8_t& b : f) {
      if (rng() % 100 == 0) {
        b = static_cast<uint8_t>(b ^ (1 + rng() % 255));
        corrupted = true;
      }
    }
    corrupted_frames += corrupted ? 1 : 0;
    for (uint8_t b : f) {
      Message out;
      const FrameDecoder::Result r = dut.push(b, out);
      if (b != 0) {
        if (shadow_len < shadow.size()) shadow[shadow_len++] = b;
        continue;
      }
      if (r == FrameDecoder::kMessage) {
        // Whatever frame this delimiter ends, it can only be the one being sent.
        if (same(out, m)) {
          ++accepted_ok;
        } else {
          ++accepted_wrong;
        }
      } else if (r == FrameDecoder::kError) {
        ++rejected;
      }
      if (r == FrameDecoder::kError && shadow_len <= kMaxFrame - 1) {
        uint8_t p[kMaxPacket];
        const size_t n = cobs_decode(shadow.data(), shadow_len, p, sizeof p);
        if (n >= 4 && body_size(p[0]) != kBadType && n == body_size(p[0]) + 4) ++crc_only_rejects;
      }
      shadow_len = 0;
    }
  }
  std::printf(
      "[ corrupt  ] %d frames sent, %ld corrupted (%.1f %%); accepted %ld intact, %ld wrong; "
      "rejected %ld (%ld of them by the CRC alone: expected false accepts %.2f)\n",
      kFrames, corrupted_frames, 100.0 * corrupted_frames / kFrames, accepted_ok, accepted_wrong,
      rejected, crc_only_rejects, crc_only_rejects / 65536.0);
  EXPECT_EQ(accepted_wrong, 0);
  EXPECT_EQ(static_cast<uint16_t>(accepted_ok + accepted_wrong), dut.frames());
  EXPECT_EQ(static_cast<uint16_t>(rejected), dut.errors());
  // Almost every uncorrupted frame arrives (a corrupted delimiter also costs the next frame).
  EXPECT_GE(accepted_ok, kFrames - 2 * corrupted_frames);
  EXPECT_LE(accepted_ok, kFrames - corrupted_frames);
}

// Random bytes (with zeros at various densities, and valid-looking COBS runs) never crash the
// decoder and never deliver a message whose frame length differs from its type's body size.
TEST(FrameDecoder, GarbageNeverDeliversWrongSize) {
  std::mt19937 rng(99);
  FrameDecoder dut;
  Bytes shadow;
  shadow.reserve(4096);
  long delivered = 0, dropped = 0;
  for (int chunk = 0; chunk < 2000; ++chunk) {
    const unsigned zero_per_mille = rng() % 300;
    Bytes stream;
    if (chunk % 2 == 0) {
      for (int i = 0; i < 1000; ++i) {
        stream.push_back(rng() % 1000 < zero_per_mille ? 0 : static_cast<uint8_t>(rng()));
      }
    } else {
      // Well-formed COBS of random packets of the right length for a random type: only the
      // CRC stands between them and delivery.
      for (int i = 0; i < 20; ++i) {
        const uint8_t type = kAllTypes[rng() % 8];
        Bytes p(body_size(type) + 4);
        for (uint8_t& b : p) b = static_cast<uint8_t>(rng());
        p[0] = type;
        Bytes e = cobs_encode_vec(p);
        stream.insert(stream.end(), e.begin(), e.end());
        stream.push_back(0);
      }
    }
    for (uint8_t b : stream) {
      Message out;
      const FrameDecoder::Result r = dut.push(b, out);
      if (b != 0) {
        ASSERT_EQ(r, FrameDecoder::kNone);
        shadow.push_back(b);
        continue;
      }
      if (r == FrameDecoder::kMessage) {
        ++delivered;
        ASSERT_NE(body_size(out.type), kBadType);
        const Bytes packet = cobs_decode_vec(shadow);
        ASSERT_EQ(packet.size(), body_size(out.type) + 4);
        Message again;
        ASSERT_TRUE(decode_packet(packet.data(), packet.size(), again));
        EXPECT_TRUE(same(out, again));
      } else if (r == FrameDecoder::kError) {
        ++dropped;
      }
      shadow.clear();
    }
  }
  std::printf("[ garbage  ] %ld frames dropped, %ld delivered (each with its exact size and CRC)\n",
              dropped, delivered);
}

TEST(NoAllocation, EncodeAndDecode) {
  std::mt19937 rng(8);
  std::vector<Message> msgs;
  for (int i = 0; i < 64; ++i) msgs.push_back(random_message(rng));
  FrameDecoder dut;
  uint8_t frame[kMaxFrame];
  long delivered = 0;
  const long before = g_allocations.load();
  for (int round = 0; round < 100; ++round) {
    for (const Message& m : msgs) {
      const size_t n = encode(m, frame);
      for (size_t i = 0; i < n; ++i) {
        Message out;
        delivered += dut.push(frame[i], out) == FrameDecoder::kMessage ? 1 : 0;
      }
      uint8_t packet[kMaxPacket];
      Message out;
      delivered += decode_packet(packet, cobs_decode(frame, n - 1, packet, kMaxPacket), out);
    }
  }
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0) << "allocations in the protocol";
  EXPECT_EQ(delivered, 2 * 100 * 64);
  auto* v = new std::vector<int>(3);  // the counter works
  EXPECT_GT(g_allocations.load(), after);
  delete v;
}

}  // namespace
}  // namespace armkit::proto
