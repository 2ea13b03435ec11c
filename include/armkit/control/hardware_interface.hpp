#pragma once
/// @file
/// The hardware interface every driver implements, shaped like ros2_control's SystemInterface:
/// a lifecycle (configure → activate → read/write … → deactivate) and a read/write pair called
/// once per control period. The simulated arm (`armkit::sim`) and the serial driver implement it;
/// the executor only talks to this interface.

#include <string>
#include <vector>

#include "armkit/core/types.hpp"

namespace armkit {

/// Lifecycle states (ros2_control's primary states).
enum class HardwareState { kUnconfigured, kInactive, kActive, kFinalized };
const char* to_string(HardwareState state);

/// What the hardware measures, per joint (rows in the order of `joint_names()`).
struct JointState {
  double time_s = 0.0;  ///< hardware time of the reading (s)
  /// How long before the read() that returned it the reading was taken (s), as far as the driver
  /// can tell: 0 for a driver that reads the joints when asked; for telemetry, the time the frame
  /// waited and travelled. A reference compared with the reading is the one of that moment.
  double age_s = 0.0;
  VecX position;  ///< measured joint angle (rad), e.g. from the potentiometer's ADC
};

/// What the controller sends, per joint.
struct JointCommand {
  VecX position;  ///< commanded servo angle (rad); the driver turns it into a pulse width
};

/// Ground truth that only a simulator knows (see `HardwareInterface::truth`).
struct TruthState {
  VecX position;  ///< true output-shaft angle (rad)
  VecX velocity;  ///< rad/s
  VecX torque;    ///< torque each servo produces at its output (N·m)
};

/// A driver. Calls out of order (read before activate, …) throw `InvalidArgument`; so does a
/// command of the wrong size or with non-finite values. Failures of the hardware itself (a lost
/// link) are reported by `read`/`write` returning false with `last_error()` set.
class HardwareInterface {
 public:
  virtual ~HardwareInterface() = default;

  /// Joints this hardware drives, in command order.
  [[nodiscard]] virtual const std::vector<std::string>& joint_names() const = 0;
  [[nodiscard]] int dof() const { return static_cast<int>(joint_names().size()); }
  [[nodiscard]] HardwareState state() const { return state_; }
  [[nodiscard]] const std::string& last_error() const { return error_; }

  /// Unconfigured → inactive: open the port, build the model, check versions.
  void configure();
  /// Inactive → active: the first read is valid after this; outputs hold the current position.
  void activate();
  /// Active → inactive: outputs stop (servos hold or detach, per driver).
  void deactivate();

  /// Reads the joint state measured at the start of the period.
  bool read(JointState& state);
  /// Sends the command for the period and lets `period_s` of hardware time pass (the simulator
  /// steps its physics; a real driver waits for its next tick).
  bool write(const JointCommand& command, double period_s);
  /// Gripper: close on an object of `mass_kg` whose centre of mass is at `p_tip_com` in the tip
  /// link frame (m), or open (mass 0). Returns false if the hardware has no gripper.
  bool set_gripper(bool closed, double mass_kg, const Vec3& p_tip_com);
  /// Ground truth when the hardware is simulated: fills `out` (each vector sized dof(); one that
  /// already has that size is not reallocated, so a caller that keeps its TruthState allocates
  /// nothing per period) and returns true. Returns false, leaving `out` as it is, when the hardware
  /// has no ground truth (every real arm).
  virtual bool truth(TruthState& out) const {
    (void)out;
    return false;
  }

 protected:
  virtual void on_configure() = 0;
  virtual void on_activate() = 0;
  virtual void on_deactivate() = 0;
  virtual bool on_read(JointState& state) = 0;
  virtual bool on_write(const JointCommand& command, double period_s) = 0;
  virtual bool on_set_gripper(bool closed, double mass_kg, const Vec3& p_tip_com) = 0;
  void set_error(std::string message) { error_ = std::move(message); }

 private:
  void require(HardwareState expected, const char* call) const;
  HardwareState state_ = HardwareState::kUnconfigured;
  std::string error_;
};

}  // namespace armkit
