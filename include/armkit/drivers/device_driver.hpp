#pragma once
/// @file
/// The hardware interface of an arm whose firmware speaks the serial protocol (docs/protocol.md):
/// besides reading and writing joints, it sends COMMANDs and reports what the firmware's latest
/// STATE says of itself. The serial driver (a board or a pty) and the emulator's lockstep driver
/// both implement it, so that procedures on the firmware (the joint calibration,
/// `calibrate_device`) run over either.

#include <cstdint>
#include <optional>
#include <vector>

#include "armkit/control/hardware_interface.hpp"

namespace armkit {

/// The firmware's own state in its latest STATE frame.
struct DeviceStatus {
  std::uint8_t mode = 0;     ///< proto::Mode
  std::uint16_t faults = 0;  ///< proto::FaultBit set
};

/// A hardware interface to the firmware.
class DeviceDriver : public HardwareInterface {
 public:
  /// Sends COMMAND `command` for `joint` with 16 argument bytes (null: zeros) and waits for its
  /// answer; returns the ACK's 16 data bytes, or nullopt with last_error() set on NACK or when it
  /// is not answered.
  virtual std::optional<std::vector<std::uint8_t>> command(std::uint8_t command, std::uint8_t joint,
                                                           const std::uint8_t* args) = 0;
  /// The same without arguments.
  std::optional<std::vector<std::uint8_t>> command(std::uint8_t command, std::uint8_t joint) {
    return this->command(command, joint, nullptr);
  }
  /// The pulse width the firmware commands on joint j in the latest STATE (0.5 µs ticks).
  /// @throws InvalidArgument for a joint out of range.
  [[nodiscard]] virtual std::uint16_t last_pulse(int j) const = 0;
  /// The firmware's mode and fault bits in the latest STATE.
  [[nodiscard]] virtual DeviceStatus device_status() const = 0;
};

}  // namespace armkit
