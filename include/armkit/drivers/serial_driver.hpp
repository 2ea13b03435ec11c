#pragma once
/// @file
/// The serial driver: armkit's hardware interface over the firmware's protocol
/// (docs/protocol.md). A receive thread decodes telemetry and acknowledgements; a transmit thread
/// streams SETPOINT frames at a fixed rate from the latest command (latest wins): the reference
/// position, its velocity and, for the hybrid controller, the host's feedforward computed at the
/// stream rate. The firmware closes the loop with the controller the settings name (open loop, PID
/// or hybrid at 1 kHz on the pots) and drives the gripper. Works on a real board (/dev/ttyACM0)
/// and on the emulator's pseudo-terminal (`armkit hil`).

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "armkit/control/hardware_interface.hpp"
#include "armkit/drivers/device_driver.hpp"
#include "armkit/drivers/protocol.hpp"

namespace armkit {

/// A byte link: a serial port, a pty, or an in-process pipe.
class Transport {
 public:
  virtual ~Transport() = default;
  /// Writes all bytes; false when the link is gone.
  virtual bool write(const std::uint8_t* data, std::size_t n) = 0;
  /// Reads up to `cap` bytes, waiting at most `timeout_ms`; returns the count (0 on timeout), or
  /// −1 when the link is gone.
  virtual long read(std::uint8_t* data, std::size_t cap, int timeout_ms) = 0;
};

/// Opens the link, for the first connection and for every reconnection. Throws (e.g. FileError)
/// while the device is not there.
using TransportFactory = std::function<std::unique_ptr<Transport>()>;

/// A termios serial port in raw mode (8N1, no flow control). Opening a pty works the same way.
class SerialPort final : public Transport {
 public:
  /// @throws FileError naming the port when it cannot be opened or configured, InvalidArgument for
  /// a baud rate termios does not have.
  SerialPort(const std::string& path, int baud);
  ~SerialPort() override;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  bool write(const std::uint8_t* data, std::size_t n) override;
  long read(std::uint8_t* data, std::size_t cap, int timeout_ms) override;
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

/// Link statistics (host side).
struct LinkStats {
  std::uint64_t frames_sent = 0, frames_received = 0, frames_rejected = 0;
  std::uint64_t setpoints_sent = 0, states_received = 0;
  double setpoint_hz = 0.0, telemetry_hz = 0.0;  ///< measured over the run
  std::vector<double> ack_ms;                    ///< command → acknowledge latencies (ms)
  std::uint16_t device_rx_frames = 0, device_rx_errors = 0;  ///< the firmware's counters
  std::uint16_t loop_max_us = 0, loop_avg_us = 0;            ///< the firmware's loop timing
  std::uint16_t faults = 0;                                  ///< the firmware's fault bits
  std::uint8_t mode = 0;
  std::uint8_t control = 0;         ///< the firmware's controller (proto::ControlMode)
  double gripper_opening = 0.0;     ///< the firmware's slewed gripper opening (0 closed … 1 open)
  double supply_v[2] = {0.0, 0.0};  ///< the servo rails as the firmware senses them (V)
  std::uint32_t links_lost = 0;     ///< times the link went away (read error, port gone)
  std::uint32_t reconnects = 0;     ///< times it came back (port reopened, HELLO matched)
  /// The firmware reported a following error beyond a window whose reaction is a warning (fault
  /// bit 0x400, latched until CLEAR_FAULT) at some point since activate().
  bool following_warning = false;
};

/// The host's share of the hybrid controller running on the device: the feedforward of each joint
/// (rad of servo command) at a reference, with the payload held. Called from the driver's
/// transmit thread (compute) and from set_gripper (set_payload), never at the same time.
class DeviceFeedforward {
 public:
  virtual ~DeviceFeedforward() = default;
  /// The object held from now on: `mass_kg` (0: none) at `p_tip_com` (m, tip link frame).
  virtual void set_payload(double mass_kg, const Vec3& p_tip_com) = 0;
  /// The feedforward (rad per joint) into `ff` (sized dof()) at reference angle, velocity and
  /// acceleration (rad, rad/s, rad/s²).
  virtual void compute(const VecX& q, const VecX& qd, const VecX& qdd, VecX& ff) = 0;
};

/// The firmware's following-error check under one controller: the window, and whether exceeding
/// it for 50 ms is a fault (the servos detach, the execution stops) or a warning (STATE fault bit
/// 0x400, `LinkStats::following_warning`).
struct DeviceFollowingWindow {
  double window_rad = 10.0 * 3.14159265358979323846 / 180.0;  ///< (0, 10] rad
  bool warn_only = false;
};
/// The firmware's following-error check per controller (FOLLOWING_SET), as a servo drive keeps a
/// following window and its reaction with each gain set. The defaults are the firmware's: PID and
/// hybrid 10°, a fault; open loop 15°, a warning (open loop cannot correct the servo's own lag
/// and droop, so exceeding a window is no fault of the board).
struct DeviceFollowing {
  DeviceFollowingWindow open_loop{15.0 * 3.14159265358979323846 / 180.0, true};
  DeviceFollowingWindow pid{};
  DeviceFollowingWindow hybrid{};
};
/// The FOLLOWING_SET arguments of `f`. @throws InvalidArgument for a window outside (0, 10] rad.
proto::Following following_args(const DeviceFollowing& f);

/// The GRIPPER command's 16 argument bytes for an opening (0 closed … 1 open) reached at `speed`
/// (openings a second).
void gripper_args(double opening, double speed, std::uint8_t out[16]);

/// Driver settings.
struct SerialDriverSettings {
  std::string port;  ///< device path, e.g. /dev/ttyACM0 or the HIL pty
  int baud = 1000000;
  double setpoint_hz = 200.0;   ///< SETPOINT stream rate
  double stale_after_s = 0.1;   ///< telemetry older than this stops the execution
  double ack_timeout_s = 0.25;  ///< per command attempt
  int command_attempts = 3;
  double connect_timeout_s = 3.0;  ///< HELLO handshake at configure()
  bool real_time = true;           ///< write() waits for the wall clock (false: returns at once)
  /// When the link goes away (cable pulled, board reset), reopen the port every
  /// `reconnect_interval_s` and redo the HELLO handshake. The motion that was running stops
  /// anyway (read() fails: the firmware holds, then detaches); once `connected()` again,
  /// deactivate() and activate() resume from where the arm is.
  bool reconnect = true;
  double reconnect_interval_s = 0.2;  ///< (0, 60] s
  /// The controller the firmware runs (proto::ControlMode), set with SET_CONTROL at activate().
  std::uint8_t device_control = proto::kControlHybrid;
  /// The firmware's following check, sent to every joint at activate() (FOLLOWING_SET) before
  /// SET_CONTROL; unset leaves the firmware's own (its EEPROM image or its defaults).
  std::optional<DeviceFollowing> following;
  /// Hybrid: the host's feedforward, sent in every SETPOINT; null sends none (0).
  std::shared_ptr<DeviceFeedforward> feedforward;
  /// Gripper: the openings (0 closed … 1 open) for a closed and an open gripper, and its slew
  /// (travel per second, (0, 6.5]).
  double gripper_closed = 0.0;
  double gripper_open = 1.0;
  double gripper_speed = 5.0;
};

/// Checks the device-side settings (device_control, the gripper's openings and speed, the
/// following windows). @throws InvalidArgument naming `who` and the field.
void check_device_settings(const SerialDriverSettings& s, const std::string& who);

/// The serial hardware interface. Joint names come from the plan/model; the firmware must report
/// the same joint count.
class SerialDriver final : public DeviceDriver {
 public:
  /// `open`: how to open the link; empty opens `settings.port` as a SerialPort at `settings.baud`.
  SerialDriver(std::vector<std::string> joints, SerialDriverSettings settings,
               TransportFactory open = {});
  ~SerialDriver() override;
  [[nodiscard]] const std::vector<std::string>& joint_names() const override { return joints_; }

  /// Sends a COMMAND and waits for its ACK (retrying); returns the ACK data, or nullopt with
  /// last_error() set on NACK or timeout.
  std::optional<std::vector<std::uint8_t>> command(std::uint8_t command, std::uint8_t joint,
                                                   const std::uint8_t* args) override;
  using DeviceDriver::command;
  /// Sends HEARTBEATs only (no setpoints) — used to test the stream-loss behaviour.
  void pause_setpoints(bool paused) { paused_ = paused; }
  [[nodiscard]] LinkStats stats() const;
  /// The pulse width the firmware commands on joint j in the latest telemetry (0.5 µs ticks).
  [[nodiscard]] std::uint16_t last_pulse(int j) const override;
  [[nodiscard]] DeviceStatus device_status() const override;
  /// Latest telemetry age (s).
  [[nodiscard]] double telemetry_age_s() const;
  /// True while the link is up and the firmware has answered HELLO (false after a loss until a
  /// reconnection's HELLO matched).
  [[nodiscard]] bool connected() const;
  /// The firmware's version string from HELLO ("major.minor").
  [[nodiscard]] const std::string& firmware_version() const { return firmware_; }

 protected:
  void on_configure() override;
  void on_activate() override;
  void on_deactivate() override;
  bool on_read(JointState& state) override;
  bool on_write(const JointCommand& command, double period_s) override;
  bool on_set_gripper(bool closed, double mass_kg, const Vec3& p_tip_com) override;

 private:
  struct Impl;
  void rx_loop();
  void tx_loop();
  bool reopen();                         // rx thread: replaces the lost link; false when stopping
  bool send_frame(proto::Message& msg);  // assigns the sequence number
  std::vector<std::string> joints_;
  SerialDriverSettings settings_;
  TransportFactory open_;
  std::unique_ptr<Impl> impl_;
  std::atomic<bool> running_{false}, paused_{false};
  std::atomic<bool> streaming_{false};  // the tx thread runs (between activate and deactivate)
  std::thread rx_, tx_;
  std::string firmware_;
};

}  // namespace armkit
