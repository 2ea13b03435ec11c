#pragma once
/// @file
/// Per-joint calibration (docs/protocol.md: PWM = pwm_m·θ + pwm_c, θ = adc_k·(counts − adc_d),
/// all Q16.16) and its EEPROM image:
///
/// | address | size | content |
/// |---|---|---|
/// | 0 | 1 | layout version (kEepromVersion) |
/// | 1 | 6 × 16 | joints 0..5, each packed as in CAL_GET/CAL_SET (pack_calibration) |
/// | 97 | 2 | CRC-16/CCITT-FALSE of bytes 0..96, little-endian (the protocol's crc16) |
///
/// An erased (0xFF) or corrupt image fails the version or CRC check and the nominal calibration
/// is used instead. Saving is incremental (one byte per EEPROM write cycle, ~3.4 ms each, ~340 ms
/// in all) from the main loop, so neither the control loop nor the watchdog waits for it.

#include <stdint.h>

#include "armkit/drivers/protocol.hpp"
#include "board.hpp"

namespace armkit {
namespace firmware {
namespace calibration {

/// EEPROM layout version.
constexpr uint8_t kEepromVersion = 1;
/// Bytes of the image: version, 6 joints × 16, CRC.
constexpr uint8_t kImageSize = 1 + kJoints * 16 + 2;

/// The nominal calibration (joint_math.hpp: 500–2500 µs and pot counts 82–921 over ±90°).
proto::Calibration nominal();
/// Whether c is usable: pwm_m ≠ 0, adc_k ≠ 0, pwm_c within 1000..5000 ticks, adc_d within
/// 0..1023 counts.
bool plausible(const proto::Calibration& c);
/// Reads the EEPROM image into cal; true when version and CRC match and every joint is
/// plausible, else cal is all nominal and the result false.
bool load(proto::Calibration (&cal)[kJoints]);

/// Progress of an EEPROM save.
enum class SaveStatus : uint8_t {
  kIdle,    ///< no save running
  kBusy,    ///< writing
  kDone,    ///< finished and read back equal (reported once, then kIdle)
  kFailed,  ///< read back differs (reported once, then kIdle)
};
/// Starts saving cal; false (nothing started) when a save is already running.
bool start_save(const proto::Calibration (&cal)[kJoints]);
/// Starts writing `size` bytes (at most kMaxImage) of `image` at EEPROM `address` the same way
/// (the gains' image, gains_store.hpp); false when a save is already running.
bool start_image_save(const uint8_t* image, uint8_t size, uint16_t address);
/// The largest image start_image_save takes.
constexpr uint8_t kMaxImage = 196;
/// Advances a running save by at most one byte, never waiting for the EEPROM. Main loop only.
SaveStatus poll_save();

}  // namespace calibration
}  // namespace firmware
}  // namespace armkit
