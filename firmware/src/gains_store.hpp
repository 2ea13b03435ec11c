#pragma once
/// @file
/// The controller's gains and mode in EEPROM, after the calibration's image:
///
/// | address | size | content |
/// |---|---|---|
/// | 128 | 1 | layout version (kGainsVersion) |
/// | 129 | 1 | control mode (proto::ControlMode) |
/// | 130 | 6 × 16 | joints 0..5, each packed as in GAINS_GET/GAINS_SET (pack_gains) |
/// | 226 | 6 × 16 | joints 0..5, the following windows as in FOLLOWING_GET (pack_following) |
/// | 322 | 2 | CRC-16/CCITT-FALSE of bytes 128..321, little-endian |
///
/// A version-1 image (no following windows, its CRC at 226) still gives its gains and mode, with
/// the default following windows (safety::default_following). Version 3 added kr (the PID's
/// reference half of Kd·de/dt) in the upper half of version 2's i32 kv: a version-1 or -2 image
/// gives its gains with the default kr. An erased or corrupt image
/// (version, CRC, a mode, gain or window out of range) gives the defaults (joint_control.hpp's
/// default_gains, hybrid) and fault 0x200 until a GAINS_SAVE succeeds. Saved one byte per write
/// cycle from the main loop by calibration.hpp's writer.

#include <stdint.h>

#include "armkit/drivers/protocol.hpp"
#include "board.hpp"

namespace armkit {
namespace firmware {
namespace gains_store {

/// EEPROM address and layout version of the image.
constexpr uint16_t kAddress = 128;
constexpr uint8_t kGainsVersion = 3;
/// Bytes of the image: version, mode, 6 joints × 16 gains, 6 joints × 16 following, CRC.
constexpr uint8_t kImageSize = 2 + kJoints * 32 + 2;

/// What the image holds.
struct Settings {
  proto::Gains gains[kJoints];
  proto::Following following[kJoints];
  uint8_t mode;
};

/// The image of `s`, CRC included, into image (kImageSize bytes).
void build_image(const Settings& s, uint8_t* image);
/// Parses an image (kImageSize bytes): true with `s` filled when version, CRC and every value are
/// valid (a version-1 image: its gains and mode, the default following windows); else the
/// defaults and false.
bool parse_image(const uint8_t* image, Settings& s);
/// Reads the EEPROM image (parse_image).
bool load(Settings& s);
/// Starts saving `s` (calibration::poll_save reports the end); false while a save runs.
bool start_save(const Settings& s);

}  // namespace gains_store
}  // namespace firmware
}  // namespace armkit
