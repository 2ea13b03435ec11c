// The serial protocol's receiving side (docs/protocol.md) on arbitrary bytes: the streaming frame
// decoder, the packet parser and COBS decoding. Every message the decoder delivers must encode to
// a frame that a fresh decoder delivers again, and that frame must encode the same way.
#include <cstring>

#include "armkit/drivers/protocol.hpp"
#include "fuzz_support.hpp"

namespace {

namespace proto = armkit::proto;

void check_round_trip(const proto::Message& msg) {
  std::uint8_t frame[proto::kMaxFrame];
  const std::size_t n = proto::encode(msg, frame);
  if (n == 0 || n > proto::kMaxFrame || frame[n - 1] != 0) __builtin_trap();
  proto::FrameDecoder again;
  proto::Message back{};
  proto::FrameDecoder::Result last = proto::FrameDecoder::kNone;
  for (std::size_t i = 0; i < n; ++i) last = again.push(frame[i], back);
  if (last != proto::FrameDecoder::kMessage) __builtin_trap();
  std::uint8_t frame2[proto::kMaxFrame];
  if (proto::encode(back, frame2) != n || std::memcmp(frame, frame2, n) != 0) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  proto::FrameDecoder decoder;
  proto::Message msg{};
  for (std::size_t i = 0; i < size; ++i)
    if (decoder.push(data[i], msg) == proto::FrameDecoder::kMessage) check_round_trip(msg);

  proto::Message packet{};
  if (proto::decode_packet(data, size, packet)) check_round_trip(packet);

  std::uint8_t out[proto::kMaxFrame];
  const std::size_t cap = size == 0 ? 0 : data[0] % (proto::kMaxFrame + 1);
  if (proto::cobs_decode(data, size, out, cap) > cap) __builtin_trap();
  return 0;
}
