#include "armkit/control/hardware_interface.hpp"

#include <cmath>

#include "armkit/core/enum_names.hpp"
#include "armkit/core/error.hpp"

namespace armkit {

constexpr EnumName<HardwareState> kHardwareStateNames[] = {
    {HardwareState::kUnconfigured, "unconfigured"},
    {HardwareState::kInactive, "inactive"},
    {HardwareState::kActive, "active"},
    {HardwareState::kFinalized, "finalized"}};

const char* to_string(HardwareState state) {
  return enum_name(kHardwareStateNames, state, "?");
}

void HardwareInterface::require(HardwareState expected, const char* call) const {
  if (state_ != expected)
    throw InvalidArgument(std::string("HardwareInterface::") + call + ": hardware is " +
                          to_string(state_) + ", expected " + to_string(expected));
}

void HardwareInterface::configure() {
  require(HardwareState::kUnconfigured, "configure");
  on_configure();
  state_ = HardwareState::kInactive;
}

void HardwareInterface::activate() {
  require(HardwareState::kInactive, "activate");
  on_activate();
  state_ = HardwareState::kActive;
}

void HardwareInterface::deactivate() {
  require(HardwareState::kActive, "deactivate");
  on_deactivate();
  state_ = HardwareState::kInactive;
}

bool HardwareInterface::read(JointState& state) {
  require(HardwareState::kActive, "read");
  return on_read(state);
}

bool HardwareInterface::write(const JointCommand& command, double period_s) {
  require(HardwareState::kActive, "write");
  if (command.position.size() != dof())
    throw InvalidArgument("HardwareInterface::write: expected " + std::to_string(dof()) +
                          " joint commands, got " + std::to_string(command.position.size()));
  if (!command.position.allFinite())
    throw InvalidArgument("HardwareInterface::write: non-finite joint command");
  if (!(period_s > 0.0) || !std::isfinite(period_s))
    throw InvalidArgument("HardwareInterface::write: period must be positive and finite");
  return on_write(command, period_s);
}

bool HardwareInterface::set_gripper(bool closed, double mass_kg, const Vec3& p_tip_com) {
  require(HardwareState::kActive, "set_gripper");
  if (!(mass_kg >= 0.0) || !std::isfinite(mass_kg) || !p_tip_com.allFinite())
    throw InvalidArgument("HardwareInterface::set_gripper: mass must be ≥ 0 and finite");
  return on_set_gripper(closed, mass_kg, p_tip_com);
}

}  // namespace armkit
