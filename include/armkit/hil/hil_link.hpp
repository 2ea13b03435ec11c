#pragma once
/// @file
/// The host's end of the serial protocol (docs/protocol.md) in lockstep with a `HilRig`: no pty,
/// no threads, no wall clock. The caller advances the emulated MCU (`HilLink::run`) and the link
/// decodes what the firmware sends. `HilLockstepDriver` makes it a hardware interface that the
/// executor drives period by period, so that a whole execution on the firmware takes the same
/// MCU time (and gives the same result) however loaded the host is.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "armkit/control/hardware_interface.hpp"
#include "armkit/drivers/device_driver.hpp"
#include "armkit/drivers/protocol.hpp"
#include "armkit/drivers/serial_driver.hpp"
#include "armkit/hil/avr_hil.hpp"

namespace armkit {

/// The protocol over a lockstep `HilRig` (borrowed: it must outlive the link).
class HilLink {
 public:
  explicit HilLink(HilRig& rig) : rig_(rig) {}

  /// Runs the MCU for `seconds` in steps of 1 ms or less, decoding STATE, ACK and NACK frames.
  /// False when the emulation stopped (`HilRig::run_for`).
  bool run(double seconds);
  /// Sends COMMAND `id` for `joint` with 16 argument bytes (null: zeros) and runs until it is
  /// answered or `timeout_s` of MCU time passed. True on ACK (its data in `ack_data` when given);
  /// false on NACK (`last_nack()`), on timeout (`last_nack()` 0) or when the emulation stopped.
  bool command(std::uint8_t id, std::uint8_t joint, const std::uint8_t* args = nullptr,
               std::uint8_t* ack_data = nullptr, double timeout_s = 0.1);
  /// Queues a SETPOINT: positions (rad), velocities (rad/s) and feedforward (rad), 6 each.
  void setpoint(const VecX& q, const VecX& qd, const VecX& ff);
  /// Queues a HEARTBEAT.
  void heartbeat();

  /// The latest STATE (zero before the first), and whether one has arrived.
  [[nodiscard]] const proto::State& state() const { return state_; }
  [[nodiscard]] bool have_state() const { return have_state_; }
  /// The NACK reason of the last refused command, 0 after a timeout or an ACK.
  [[nodiscard]] std::uint8_t last_nack() const { return nack_; }
  /// Frames from the device that failed to decode.
  [[nodiscard]] std::uint16_t rx_errors() const { return dec_.errors(); }
  [[nodiscard]] HilRig& rig() { return rig_; }

 private:
  void send(proto::Message& m);
  HilRig& rig_;
  proto::FrameDecoder dec_;
  std::vector<std::uint8_t> bytes_;
  std::uint8_t seq_ = 0;
  proto::State state_{};
  bool have_state_ = false;
  int waiting_ = -1;  // the command's sequence number, -1: none
  bool answered_ = false, acked_ = false;
  std::uint8_t nack_ = 0;
  std::uint8_t ack_data_[16] = {};
};

/// Settings of `HilLockstepDriver`: the serial driver's device-side fields (setpoint_hz in MCU
/// time, at most 1000 Hz; device_control, feedforward, following, the gripper's openings and
/// speed). Its link fields (port, timeouts, reconnection, real time) are not used.
using HilLockstepSettings = SerialDriverSettings;

/// The firmware in the emulator as the executor's hardware, in lockstep: every write() streams
/// the reference (a SETPOINT at `setpoint_hz`, the velocity and acceleration from the commands as
/// `SerialDriver` has them) and advances the MCU and the simulated arm by the period; read()
/// gives the latest STATE's positions; truth() the simulated arm's. The rig and the arm are
/// borrowed.
class HilLockstepDriver final : public DeviceDriver {
 public:
  /// @throws InvalidArgument unless `joints` has 6 names and the settings are in range.
  HilLockstepDriver(std::vector<std::string> joints, HilRig& rig, SimArm& arm,
                    HilLockstepSettings settings = {});
  [[nodiscard]] const std::vector<std::string>& joint_names() const override { return joints_; }
  bool truth(TruthState& out) const override { return arm_.truth(out); }
  [[nodiscard]] HilLink& link() { return link_; }
  /// COMMAND over the link, answered within `ack_timeout_s · command_attempts` of MCU time
  /// (one attempt: the lockstep wire loses nothing unless `HilRig::set_link_faults` says so).
  std::optional<std::vector<std::uint8_t>> command(std::uint8_t command, std::uint8_t joint,
                                                   const std::uint8_t* args) override;
  using DeviceDriver::command;
  [[nodiscard]] std::uint16_t last_pulse(int j) const override;
  [[nodiscard]] DeviceStatus device_status() const override;
  /// The firmware reported a following warning (0x400) since activate().
  [[nodiscard]] bool following_warning() const { return following_warning_; }

 protected:
  void on_configure() override;
  void on_activate() override;
  void on_deactivate() override;
  bool on_read(JointState& state) override;
  bool on_write(const JointCommand& command, double period_s) override;
  bool on_set_gripper(bool closed, double mass_kg, const Vec3& p_tip_com) override;

 private:
  std::vector<std::string> joints_;
  HilRig& rig_;
  SimArm& arm_;
  HilLockstepSettings settings_;
  HilLink link_;
  VecX q_, qd_, qdd_, ff_;
  double since_setpoint_s_ = 0.0;
  bool following_warning_ = false;
};

}  // namespace armkit
