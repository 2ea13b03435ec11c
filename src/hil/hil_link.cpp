#include "armkit/hil/hil_link.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "armkit/core/error.hpp"

namespace armkit {

namespace {

std::int32_t urad(double rad) {
  return static_cast<std::int32_t>(std::clamp(std::round(rad * 1e6), -2.0e9, 2.0e9));
}

std::int16_t ff_units(double rad) {
  return static_cast<std::int16_t>(
      std::clamp(std::round(rad * 1e6 / proto::kFeedforwardUnitUrad), -32767.0, 32767.0));
}

}  // namespace

void HilLink::send(proto::Message& m) {
  m.seq = seq_++;
  std::uint8_t frame[proto::kMaxFrame];
  rig_.send(frame, proto::encode(m, frame));
}

bool HilLink::run(double seconds) {
  double left = seconds;
  while (left > 1e-12) {
    const double dt = std::min(left, 1e-3);
    if (!rig_.run_for(dt)) return false;
    left -= dt;
    bytes_.clear();
    rig_.receive(bytes_);
    for (std::uint8_t b : bytes_) {
      proto::Message m;
      if (dec_.push(b, m) != proto::FrameDecoder::kMessage) continue;
      if (m.type == proto::kState) {
        state_ = m.body.state;
        have_state_ = true;
      } else if (m.type == proto::kAck && m.body.ack.acked_seq == waiting_) {
        answered_ = acked_ = true;
        std::memcpy(ack_data_, m.body.ack.data, 16);
      } else if (m.type == proto::kNack && m.body.nack.acked_seq == waiting_) {
        answered_ = true;
        acked_ = false;
        nack_ = m.body.nack.reason;
      }
    }
  }
  return true;
}

bool HilLink::command(std::uint8_t id, std::uint8_t joint, const std::uint8_t* args,
                      std::uint8_t* ack_data, double timeout_s) {
  proto::Message m{};
  m.type = proto::kCommand;
  m.body.command.command = id;
  m.body.command.joint = joint;
  if (args != nullptr) std::memcpy(m.body.command.args, args, 16);
  waiting_ = seq_;
  answered_ = acked_ = false;
  nack_ = 0;
  send(m);
  for (double t = 0; t < timeout_s && !answered_; t += 1e-3)
    if (!run(1e-3)) break;
  waiting_ = -1;
  if (acked_ && ack_data != nullptr) std::memcpy(ack_data, ack_data_, 16);
  return acked_;
}

void HilLink::setpoint(const VecX& q, const VecX& qd, const VecX& ff) {
  proto::Message m{};
  m.type = proto::kSetpoint;
  for (int j = 0; j < proto::kJoints; ++j) {
    m.body.setpoint.position[j] = urad(q[j]);
    m.body.setpoint.velocity[j] = urad(qd[j]);
    m.body.setpoint.feedforward[j] = ff_units(ff[j]);
  }
  send(m);
}

void HilLink::heartbeat() {
  proto::Message m{};
  m.type = proto::kHeartbeat;
  send(m);
}

HilLockstepDriver::HilLockstepDriver(std::vector<std::string> joints, HilRig& rig, SimArm& arm,
                                     HilLockstepSettings settings)
    : joints_(std::move(joints)), rig_(rig), arm_(arm), settings_(std::move(settings)), link_(rig) {
  if (joints_.size() != proto::kJoints)
    throw InvalidArgument("HilLockstepDriver: the firmware drives 6 joints, got " +
                          std::to_string(joints_.size()));
  if (!(settings_.setpoint_hz > 0 && settings_.setpoint_hz <= 1000))
    throw InvalidArgument("HilLockstepDriver: setpoint_hz in (0, 1000]");
  check_device_settings(settings_, "HilLockstepDriver");
  q_ = qd_ = qdd_ = ff_ = VecX::Zero(proto::kJoints);
}

void HilLockstepDriver::on_configure() {
  for (int k = 0; k < 100 && !link_.have_state(); ++k)
    if (!link_.run(0.01)) break;
  if (!link_.have_state()) throw Error("HilLockstepDriver: no STATE from the firmware");
}

void HilLockstepDriver::on_activate() {
  for (int j = 0; j < proto::kJoints; ++j) q_[j] = 1e-6 * link_.state().joints[j].position;
  qd_.setZero();
  qdd_.setZero();
  std::uint8_t args[16] = {};
  if (settings_.following) {
    proto::pack_following(following_args(*settings_.following), args);
    if (!link_.command(proto::kFollowingSet, 0xFF, args))
      throw Error("HilLockstepDriver: FOLLOWING_SET refused (NACK " +
                  std::to_string(link_.last_nack()) + ")");
  }
  std::memset(args, 0, sizeof args);
  args[0] = settings_.device_control;
  if (!link_.command(proto::kSetControl, 0xFF, args) || !link_.command(proto::kEnable, 0xFF))
    throw Error("HilLockstepDriver: SET_CONTROL or ENABLE refused (NACK " +
                std::to_string(link_.last_nack()) + ")");
  following_warning_ = false;
  since_setpoint_s_ = 1.0;  // the first write() streams at once
}

void HilLockstepDriver::on_deactivate() {
  link_.command(proto::kDisable, 0xFF);
}

bool HilLockstepDriver::on_read(JointState& state) {
  const proto::State& s = link_.state();
  if (s.faults & proto::kFaultFollowingWarning) following_warning_ = true;
  if (s.mode == proto::kFault || (s.faults & proto::kFaultBrownout)) {
    char b[64];
    std::snprintf(b, sizeof b, "hil: firmware fault 0x%04x", static_cast<unsigned>(s.faults));
    set_error(b);
    return false;
  }
  state.time_s = 1e-3 * s.time_ms;
  state.age_s = std::max(0.0, rig_.stats().mcu_time_s - state.time_s);
  state.position.resize(proto::kJoints);
  for (int j = 0; j < proto::kJoints; ++j) state.position[j] = 1e-6 * s.joints[j].position;
  return true;
}

bool HilLockstepDriver::on_write(const JointCommand& command, double period_s) {
  const VecX& q = command.position;
  for (int j = 0; j < proto::kJoints; ++j) {
    const double v = (q[j] - q_[j]) / period_s;
    qdd_[j] = (v - qd_[j]) / period_s;
    qd_[j] = v;
  }
  q_ = q;
  since_setpoint_s_ += period_s;
  if (since_setpoint_s_ >= 1.0 / settings_.setpoint_hz - 1e-9) {
    since_setpoint_s_ = 0.0;
    ff_.setZero();
    if (settings_.feedforward) settings_.feedforward->compute(q_, qd_, qdd_, ff_);
    link_.setpoint(q_, qd_, ff_);
  }
  if (!link_.run(period_s)) {
    set_error("hil: the emulation stopped (" + rig_.stats().cpu_state + ")");
    return false;
  }
  return true;
}

std::optional<std::vector<std::uint8_t>> HilLockstepDriver::command(std::uint8_t id,
                                                                    std::uint8_t joint,
                                                                    const std::uint8_t* args) {
  std::vector<std::uint8_t> data(16);
  if (link_.command(id, joint, args, data.data(),
                    settings_.ack_timeout_s * settings_.command_attempts))
    return data;
  set_error("hil: COMMAND " + std::to_string(id) + " " +
            (link_.last_nack() != 0 ? "refused (NACK " + std::to_string(link_.last_nack()) + ")"
                                    : std::string("not answered")));
  return std::nullopt;
}

std::uint16_t HilLockstepDriver::last_pulse(int j) const {
  if (j < 0 || j >= proto::kJoints)
    throw InvalidArgument("HilLockstepDriver::last_pulse: bad joint index");
  return link_.state().joints[j].pulse;
}

DeviceStatus HilLockstepDriver::device_status() const {
  return {link_.state().mode, link_.state().faults};
}

bool HilLockstepDriver::on_set_gripper(bool closed, double mass_kg, const Vec3& p_tip_com) {
  std::uint8_t args[16];
  gripper_args(closed ? settings_.gripper_closed : settings_.gripper_open, settings_.gripper_speed,
               args);
  if (!link_.command(proto::kGripper, 0xFF, args)) {
    set_error("hil: GRIPPER not answered within 0.1 s (NACK " + std::to_string(link_.last_nack()) +
              ")");
    return false;
  }
  if (settings_.feedforward) settings_.feedforward->set_payload(closed ? mass_kg : 0.0, p_tip_com);
  return true;
}

}  // namespace armkit
