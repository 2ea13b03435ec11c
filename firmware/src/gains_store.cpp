#include "gains_store.hpp"

#include <avr/eeprom.h>

#include "calibration.hpp"
#include "joint_control.hpp"
#include "safety.hpp"

namespace armkit {
namespace firmware {
namespace gains_store {
namespace {

constexpr uint8_t kCrcOffset = kImageSize - 2;
constexpr uint8_t kFollowingOffset = 2 + kJoints * 16;
constexpr uint8_t kV1CrcOffset = kFollowingOffset;  // version 1 ended after the gains
static_assert(kImageSize <= calibration::kMaxImage, "the gains image fits the writer's buffer");
static_assert(kAddress >= calibration::kImageSize, "after the calibration image");

void defaults(Settings& s) {
  for (uint8_t j = 0; j < kJoints; ++j) {
    s.gains[j] = default_gains(j);
    s.following[j] = safety::default_following();
  }
  s.mode = proto::kControlHybrid;
}

bool crc_matches(const uint8_t* image, uint8_t offset) {
  return proto::crc16(image, offset) ==
         static_cast<uint16_t>(image[offset] | (image[offset + 1] << 8));
}

}  // namespace

void build_image(const Settings& s, uint8_t* image) {
  image[0] = kGainsVersion;
  image[1] = s.mode;
  for (uint8_t j = 0; j < kJoints; ++j) {
    proto::pack_gains(s.gains[j], &image[2 + 16 * j]);
    proto::pack_following(s.following[j], &image[kFollowingOffset + 16 * j]);
  }
  const uint16_t crc = proto::crc16(image, kCrcOffset);
  image[kCrcOffset] = static_cast<uint8_t>(crc);
  image[kCrcOffset + 1] = static_cast<uint8_t>(crc >> 8);
}

bool parse_image(const uint8_t* image, Settings& s) {
  const bool v1 = image[0] == 1 && crc_matches(image, kV1CrcOffset);
  // Versions 1 and 2 kept kv as an i32, whose upper half (kr's place now) was 0.
  const bool v2 = image[0] == 2 && crc_matches(image, kCrcOffset);
  bool ok = (v1 || v2 || (image[0] == kGainsVersion && crc_matches(image, kCrcOffset))) &&
            image[1] <= proto::kControlHybrid;
  for (uint8_t j = 0; ok && j < kJoints; ++j) {
    s.gains[j] = proto::unpack_gains(&image[2 + 16 * j]);
    if (v1 || v2) s.gains[j].kr = default_gains(j).kr;
    s.following[j] = v1 ? safety::default_following()
                        : proto::unpack_following(&image[kFollowingOffset + 16 * j]);
    ok = gains_valid(s.gains[j]) && safety::following_valid(s.following[j]);
  }
  if (ok) {
    s.mode = image[1];
  } else {
    defaults(s);
  }
  return ok;
}

bool load(Settings& s) {
  uint8_t image[kImageSize];
  eeprom_read_block(image, reinterpret_cast<const void*>(kAddress), kImageSize);
  return parse_image(image, s);
}

bool start_save(const Settings& s) {
  uint8_t image[kImageSize];
  build_image(s, image);
  return calibration::start_image_save(image, kImageSize, kAddress);
}

}  // namespace gains_store
}  // namespace firmware
}  // namespace armkit
