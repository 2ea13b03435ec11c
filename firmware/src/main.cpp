// armkit firmware for the Arduino Mega 2560: six servos and pots, a gripper servo, the supply
// sense, a 1 kHz loop with three controllers and the serial
// protocol of docs/protocol.md. See firmware/README.md for the pin map and the build.

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>
#include <string.h>

#include "adc.hpp"
#include "armkit/drivers/protocol.hpp"
#include "board.hpp"
#include "calibration.hpp"
#include "control.hpp"
#include "gains_store.hpp"
#include "safety.hpp"
#include "servo_pwm.hpp"
#include "uart.hpp"

namespace proto = armkit::proto;
namespace fw = armkit::firmware;

// MCUSR as found at reset, saved before anything can clear it (avr-libc's recommended pattern:
// the watchdog stays enabled after a watchdog reset, so it is disabled this early too).
uint8_t g_reset_flags __attribute__((section(".noinit")));
extern "C" void save_reset_flags() __attribute__((naked, used, section(".init3")));
extern "C" void save_reset_flags() {
  g_reset_flags = MCUSR;
  MCUSR = 0;
  wdt_disable();
}

namespace {

proto::FrameDecoder g_decoder;
uint8_t g_seq;       // our sequence counter
uint8_t g_last_seq;  // the host's latest
bool g_save_pending;
uint8_t g_save_seq;      // the CAL_SAVE or GAINS_SAVE to answer when the EEPROM write finishes
uint8_t g_save_command;  // which of the two
// The latest SETPOINT of the current batch of input: latest wins, so when frames queued up (a
// burst from the host or its USB bridge), only the last one's conversions run.
proto::Setpoint g_setpoint;
bool g_setpoint_pending;

void send(proto::Message& m) {
  m.seq = g_seq++;
  uint8_t frame[proto::kMaxFrame];
  const size_t n = proto::encode(m, frame);
  fw::uart::write(frame, static_cast<uint8_t>(n));  // a full TX buffer drops the frame
}

void send_ack(uint8_t seq, uint8_t command, const uint8_t* data) {
  proto::Message m;
  memset(&m, 0, sizeof m);
  m.type = proto::kAck;
  m.body.ack.acked_seq = seq;
  m.body.ack.command = command;
  if (data) memcpy(m.body.ack.data, data, sizeof m.body.ack.data);
  send(m);
}

void send_nack(uint8_t seq, uint8_t command, uint8_t reason) {
  proto::Message m;
  memset(&m, 0, sizeof m);
  m.type = proto::kNack;
  m.body.nack.acked_seq = seq;
  m.body.nack.command = command;
  m.body.nack.reason = reason;
  send(m);
}

void reply(uint8_t seq, uint8_t command, fw::control::Status status,
           const uint8_t* data = nullptr) {
  if (status == fw::control::kOk) {
    send_ack(seq, command, data);
  } else {
    send_nack(seq, command, status);
  }
}

void send_hello() {
  proto::Message m;
  memset(&m, 0, sizeof m);
  m.type = proto::kHello;
  m.body.hello.fw_major = fw::kFwMajor;
  m.body.hello.fw_minor = fw::kFwMinor;
  m.body.hello.protocol = proto::kProtocolVersion;
  m.body.hello.joints = fw::kJoints;
  m.body.hello.loop_hz = fw::kLoopHz;
  send(m);
}

void handle_command(uint8_t seq, const proto::Command& c) {
  const uint8_t id = c.command;
  switch (id) {
    case proto::kEnable:
      reply(seq, id, fw::control::enable());
      return;
    case proto::kDisable:
      reply(seq, id, fw::control::disable());
      return;
    case proto::kClearFault:
      reply(seq, id, fw::control::clear_faults());
      return;
    case proto::kSetLimits: {
      reply(seq, id, fw::control::set_limits(c.joint, proto::unpack_limits(c.args)));
      return;
    }
    case proto::kCalGet: {
      proto::Calibration cal;
      uint8_t data[16] = {};
      const fw::control::Status s = fw::control::get_calibration(c.joint, cal);
      if (s == fw::control::kOk) proto::pack_calibration(cal, data);
      reply(seq, id, s, data);
      return;
    }
    case proto::kCalSet: {
      reply(seq, id, fw::control::set_calibration(c.joint, proto::unpack_calibration(c.args)));
      return;
    }
    case proto::kCalSave: {
      proto::Calibration cal[fw::kJoints];
      fw::control::calibration(cal);
      if (g_save_pending || !fw::calibration::start_save(cal)) {
        send_nack(seq, id, fw::control::kNotAllowed);
        return;
      }
      g_save_pending = true;
      g_save_seq = seq;
      g_save_command = id;
      return;  // answered when the write has finished (poll_save)
    }
    case proto::kSetControl:
      reply(seq, id, fw::control::set_control(c.args[0]));
      return;
    case proto::kGainsSet:
      reply(seq, id, fw::control::set_gains(c.joint, proto::unpack_gains(c.args)));
      return;
    case proto::kGainsGet: {
      proto::Gains g;
      uint8_t data[16] = {};
      const fw::control::Status s = fw::control::get_gains(c.joint, g);
      if (s == fw::control::kOk) proto::pack_gains(g, data);
      reply(seq, id, s, data);
      return;
    }
    case proto::kGainsSave: {
      fw::gains_store::Settings g;
      fw::control::gains(g.gains);
      fw::control::following(g.following);
      g.mode = fw::control::control_mode();
      if (g_save_pending || !fw::gains_store::start_save(g)) {
        send_nack(seq, id, fw::control::kNotAllowed);
        return;
      }
      g_save_pending = true;
      g_save_seq = seq;
      g_save_command = id;
      return;
    }
    case proto::kGripper:
      reply(seq, id, fw::control::set_gripper(proto::unpack_gripper(c.args)));
      return;
    case proto::kFollowingSet:
      reply(seq, id, fw::control::set_following(c.joint, proto::unpack_following(c.args)));
      return;
    case proto::kFollowingGet: {
      proto::Following f;
      uint8_t data[16] = {};
      const fw::control::Status s = fw::control::get_following(c.joint, f);
      if (s == fw::control::kOk) proto::pack_following(f, data);
      reply(seq, id, s, data);
      return;
    }
  }
  send_nack(seq, id, proto::kUnknownCommand);
}

// The batch's latest SETPOINT to the loop, before a COMMAND is handled (so that a command sees
// the setpoints sent before it) and at the end of the batch.
void apply_setpoint() {
  if (!g_setpoint_pending) return;
  g_setpoint_pending = false;
  fw::control::on_setpoint(g_setpoint);
}

void handle(const proto::Message& m) {
  g_last_seq = m.seq;
  switch (m.type) {
    case proto::kHelloRequest:
      send_hello();
      break;
    case proto::kSetpoint:
      g_setpoint = m.body.setpoint;  // applied after the batch (apply_setpoint)
      g_setpoint_pending = true;
      break;
    case proto::kHeartbeat:
      fw::control::on_heartbeat();
      break;
    case proto::kCommand:
      apply_setpoint();
      handle_command(m.seq, m.body.command);
      break;
    default:
      break;  // device → host types: ignored
  }
}

void poll_save() {
  const fw::calibration::SaveStatus s = fw::calibration::poll_save();
  if (!g_save_pending) return;
  const uint8_t id = g_save_command;
  if (s == fw::calibration::SaveStatus::kDone) {
    g_save_pending = false;
    fw::control::clear_fault_bits(id == proto::kCalSave ? fw::kFaultCalibration : fw::kFaultGains);
    send_ack(g_save_seq, id, nullptr);
  } else if (s == fw::calibration::SaveStatus::kFailed) {
    g_save_pending = false;
    send_nack(g_save_seq, id, proto::kEepromFailure);
  }
}

void send_state() {
  proto::Message m;
  memset(&m, 0, sizeof m);
  if (!fw::control::take_state(m.body.state)) return;
  m.type = proto::kState;
  m.body.state.rx_frames = static_cast<uint16_t>(g_decoder.frames());
  m.body.state.rx_errors = static_cast<uint16_t>(g_decoder.errors() + fw::uart::rx_dropped());
  m.body.state.last_seq = g_last_seq;
  send(m);
}

}  // namespace

int main() {
  cli();
  uint16_t boot_faults = 0;
  if (g_reset_flags & _BV(WDRF)) boot_faults |= fw::kFaultWatchdogReset;
  proto::Calibration cal[fw::kJoints];
  if (!fw::calibration::load(cal)) boot_faults |= fw::kFaultCalibration;
  fw::gains_store::Settings gains;
  if (!fw::gains_store::load(gains)) boot_faults |= fw::kFaultGains;

  fw::servo_pwm::init();
  fw::adc::init();
  fw::uart::init();
  fw::control::init(cal, gains.gains, gains.following, gains.mode, boot_faults);
  wdt_enable(WDTO_60MS);
  fw::control::start();
  sei();

  for (;;) {
    fw::control::main_loop_alive();
    uint8_t b;
    // A bounded batch, so STATE and the EEPROM are served even under a flood of input.
    for (uint8_t i = 0; i < 64 && fw::uart::read(b); ++i) {
      proto::Message m;
      if (g_decoder.push(b, m) == proto::FrameDecoder::kMessage) handle(m);
    }
    apply_setpoint();
    send_state();
    poll_save();
  }
}
