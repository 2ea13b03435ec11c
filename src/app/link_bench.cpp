// `armkit hil --port-link PATH`: the real firmware in simavr driving the simulated mega6, its
// UART0 on a pty, in real time, for `armkit execute --driver serial --port PATH`.
// `armkit link-bench --hil`: the link and the firmware measured in the emulator, in lockstep (MCU
// time), through the real protocol bytes:
//  - clean stream: 200 Hz SETPOINTs for 2 s; STATE rate, frame errors on both sides;
//  - command → ACK latency over 50 CAL_GET commands;
//  - loop timing from STATE (the firmware measures its 1 kHz loop);
//  - corruption: N frames at 1000 frames/s (the 200 Hz SETPOINT stream and HEARTBEATs between),
//    with 1 % of bytes corrupted on the wire (a random bit flipped
//    per corrupted byte, seeded); frames accepted by the firmware (its rx counter) against the
//    frames that arrived intact: any excess is a corrupted frame accepted;
//  - stream loss: setpoints stop; time until STATE reports hold;
//  - e-stop: the input pressed while enabled; time until every servo output is off;
//  - the shipped pick-and-place plan through the HIL (the firmware's PID) against the pure
//    simulation with the host PID: ratio of the worst joint tracking errors.
// `armkit link-bench --port PATH`: steps 1–4 in real time on a board, or on `armkit hil`'s pty
// (the e-stop and the tracking need the emulator's pins and truth).

#include "link_bench.hpp"

#include "control_bench.hpp"
#include "firmware_cli.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "armkit/control/executor.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/paths.hpp"
#include "armkit/core/random.hpp"
#include "armkit/drivers/protocol.hpp"
#include "armkit/drivers/serial_driver.hpp"
#include "armkit/hil/avr_hil.hpp"
#include "armkit/model/load.hpp"
#include "armkit/plan/plan_io.hpp"
#include "armkit/sim/sim_arm.hpp"
#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"
#include "cli_checks.hpp"
#include "output_file.hpp"
#include "robot_cli.hpp"
#include "stats.hpp"

namespace armkit::cli {
namespace {

namespace fs = std::filesystem;
namespace proto = armkit::drivers::proto;
using nlohmann::json;

// The bytes to and from the firmware and the clock they are timed on: the emulator in lockstep
// (MCU time) or a serial port (wall clock).
class Wire {
 public:
  virtual ~Wire() = default;
  [[nodiscard]] virtual double now() const = 0;
  /// Lets `step` seconds pass; false when the link or the emulator stopped.
  virtual bool advance(double step) = 0;
  virtual void send(const std::uint8_t* f, std::size_t n) = 0;
  /// Appends what has arrived since the last call.
  virtual void receive(std::vector<std::uint8_t>& out) = 0;
};

class HilWire final : public Wire {
 public:
  explicit HilWire(hil::HilRig& rig) : rig_(rig) {}
  [[nodiscard]] double now() const override { return rig_.stats().mcu_time_s; }
  bool advance(double step) override { return rig_.run_for(step); }
  void send(const std::uint8_t* f, std::size_t n) override { rig_.send(f, n); }
  void receive(std::vector<std::uint8_t>& out) override { rig_.receive(out); }

 private:
  hil::HilRig& rig_;
};

// A real board (or `armkit hil`'s pty) in real time.
class PortWire final : public Wire {
 public:
  PortWire(const std::string& path, int baud) : port_(path, baud) {}
  [[nodiscard]] double now() const override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }
  bool advance(double step) override {
    const double until = now() + step;
    std::uint8_t buf[512];
    do {
      const double left_ms = 1e3 * (until - now());
      const long n = port_.read(buf, sizeof buf, left_ms >= 1.0 ? static_cast<int>(left_ms) : 0);
      if (n < 0) return false;
      pending_.insert(pending_.end(), buf, buf + n);
      if (n == 0 && left_ms < 1.0 && left_ms > 0)
        std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(left_ms));
    } while (now() < until);
    return true;
  }
  void send(const std::uint8_t* f, std::size_t n) override {
    if (!port_.write(f, n)) throw Error("link-bench: " + port_.path() + ": the link is gone");
  }
  void receive(std::vector<std::uint8_t>& out) override {
    out.insert(out.end(), pending_.begin(), pending_.end());
    pending_.clear();
  }

 private:
  drivers::SerialPort port_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  std::vector<std::uint8_t> pending_;
};

// The host side of the link: frames out (optionally corrupted), frames in, on the wire's clock.
class BenchLink {
 public:
  explicit BenchLink(Wire& wire) : wire_(wire) {}
  double now() const { return wire_.now(); }
  void send(proto::Message& m, double corrupt = 0.0, bool* intact = nullptr) {
    m.seq = seq_++;
    std::uint8_t f[proto::kMaxFrame];
    const std::size_t n = proto::encode(m, f);
    bool ok = true;
    for (std::size_t i = 0; i < n; ++i)
      if (corrupt > 0 && rng_.uniform() < corrupt) {
        f[i] ^= static_cast<std::uint8_t>(1u << (rng_.next() % 8));
        ok = false;
        if (i + 1 == n) delimiter_ok_ = false;
      }
    // A frame arrives intact when none of its bytes was hit and the delimiter that ends the
    // frame before it arrived (else the two run together and both are lost).
    if (intact) *intact = ok && previous_delimiter_ok_;
    previous_delimiter_ok_ = delimiter_ok_;
    delimiter_ok_ = true;
    wire_.send(f, n);
    ++sent_;
  }
  // Lets `seconds` pass in steps of `step`, decoding what the firmware sends.
  bool run(double seconds, double step = 1e-4) {
    for (double t = 0; t < seconds - 1e-12; t += step) {
      if (!wire_.advance(step)) return false;
      poll();
    }
    return true;
  }
  void poll() {
    bytes_.clear();
    wire_.receive(bytes_);
    for (std::uint8_t b : bytes_) {
      proto::Message m{};
      const auto r = dec_.push(b, m);
      if (r == proto::FrameDecoder::kError) ++host_errors_;
      if (r != proto::FrameDecoder::kMessage) continue;
      if (m.type == proto::kState) {
        state_ = m.body.state;
        have_state_ = true;
        state_times_.push_back(now());
        state_stamps_ms_.push_back(state_.time_ms);
        // The firmware's 16-bit counters, unwrapped.
        if (have_counters_) {
          rx_frames_total_ += static_cast<std::uint16_t>(state_.rx_frames - last_rx_frames_);
          rx_errors_total_ += static_cast<std::uint16_t>(state_.rx_errors - last_rx_errors_);
        }
        last_rx_frames_ = state_.rx_frames;
        last_rx_errors_ = state_.rx_errors;
        have_counters_ = true;
      } else if (m.type == proto::kHello) {
        hello_ = true;
      } else if (m.type == proto::kAck || m.type == proto::kNack) {
        last_ack_seq_ = m.type == proto::kAck ? m.body.ack.acked_seq : m.body.nack.acked_seq;
        acked_ = true;
        nacked_ = m.type == proto::kNack;
      }
    }
  }
  // Sends a command and runs until it is acknowledged; returns the latency (s) or NaN.
  double command(std::uint8_t cmd, std::uint8_t joint = 0xFF) {
    proto::Message m{};
    m.type = proto::kCommand;
    m.body.command.command = cmd;
    m.body.command.joint = joint;
    const std::uint8_t want = seq_;
    acked_ = false;
    const double t0 = now();
    send(m);
    while (now() - t0 < 0.5) {
      if (!run(1e-4)) break;
      if (acked_ && last_ack_seq_ == want) return nacked_ ? std::nan("") : now() - t0;
    }
    return std::nan("");
  }
  void setpoint(const VecX& q, const VecX& qd, double corrupt = 0.0, bool* intact = nullptr) {
    proto::Message m{};
    m.type = proto::kSetpoint;
    for (int i = 0; i < 6; ++i) {
      m.body.setpoint.position[i] = static_cast<std::int32_t>(std::lround(q[i] * 1e6));
      m.body.setpoint.velocity[i] = static_cast<std::int32_t>(std::lround(qd[i] * 1e6));
    }
    send(m, corrupt, intact);
  }

  Wire& wire_;
  proto::FrameDecoder dec_;
  std::vector<std::uint8_t> bytes_;
  std::uint8_t seq_ = 0;
  SplitMix64 rng_{12345};
  std::uint64_t sent_ = 0, host_errors_ = 0;
  proto::State state_{};
  bool have_state_ = false, hello_ = false, acked_ = false, nacked_ = false;
  bool delimiter_ok_ = true, previous_delimiter_ok_ = true;
  std::uint8_t last_ack_seq_ = 0;
  std::vector<double> state_times_;
  std::vector<std::uint32_t> state_stamps_ms_;  // the firmware's own time of each STATE
  bool have_counters_ = false;
  std::uint16_t last_rx_frames_ = 0, last_rx_errors_ = 0;
  std::uint64_t rx_frames_total_ = 0, rx_errors_total_ = 0;
};

// A lockstep hardware interface over the rig: the firmware closes the loop; SETPOINTs go out at
// `setpoint_hz` of MCU time.
class HilLockstepDriver final : public control::HardwareInterface {
 public:
  HilLockstepDriver(hil::HilRig& rig, sim::SimArm& arm, std::vector<std::string> joints,
                    double setpoint_hz)
      : wire_(rig),
        link_(wire_),
        rig_(rig),
        arm_(arm),
        joints_(std::move(joints)),
        period_(1.0 / setpoint_hz) {}
  [[nodiscard]] const std::vector<std::string>& joint_names() const override { return joints_; }
  [[nodiscard]] control::TruthState truth() const override { return rig_.truth(); }

 protected:
  void on_configure() override {
    for (int k = 0; k < 50 && !link_.hello_; ++k) {
      proto::Message m{};
      m.type = proto::kHelloRequest;
      link_.send(m);
      link_.run(0.02);
    }
    if (!link_.hello_) throw Error("hil: the firmware does not answer HELLO_REQUEST");
  }
  void on_activate() override {
    link_.run(0.05);
    if (!link_.have_state_) throw Error("hil: no STATE from the firmware");
    q_ = VecX(6);
    for (int i = 0; i < 6; ++i) q_[i] = 1e-6 * link_.state_.joints[i].position;
    qd_ = VecX::Zero(6);
    if (std::isnan(link_.command(proto::kEnable))) throw Error("hil: ENABLE not acknowledged");
  }
  void on_deactivate() override { link_.command(proto::kDisable); }
  bool on_read(control::JointState& s) override {
    if (link_.state_.mode == proto::kFault) {
      set_error("hil: firmware fault bits " + std::to_string(link_.state_.faults));
      return false;
    }
    s.time_s = link_.now();
    s.position.resize(6);
    for (int i = 0; i < 6; ++i) s.position[i] = 1e-6 * link_.state_.joints[i].position;
    return true;
  }
  bool on_write(const control::JointCommand& c, double period_s) override {
    const double t = link_.now();
    if (t >= next_) {
      qd_ = next_ > 0 ? VecX((c.position - q_) / (t - last_sent_)) : VecX::Zero(6);
      q_ = c.position;
      link_.setpoint(q_, qd_);
      last_sent_ = t;
      next_ = t + period_;
    }
    return link_.run(period_s, period_s);
  }
  bool on_set_gripper(bool closed, double mass, const Vec3& p) override {
    return arm_.set_gripper(closed, mass, p);
  }

 private:
  HilWire wire_;
  BenchLink link_;
  hil::HilRig& rig_;
  sim::SimArm& arm_;
  std::vector<std::string> joints_;
  double period_ = 0.005, next_ = 0.0, last_sent_ = 0.0;
  VecX q_, qd_;
};

struct LinkOptions {
  bool hil = false;
  std::string port, elf, json;
  int baud = 1000000;
  long frames = 100000;
  double corrupt = 0.01;
  bool quick = false;
};

// The shipped plan through the firmware in the emulator (the firmware's PID) and in the pure
// simulation (the host's PID): each run's worst joint tracking error (rad), or the HIL's fault.
void track_plan_hil_vs_sim(const Mega6Rig& m, const fs::path& elf, double& hil_err, double& sim_err,
                           std::string& hil_fault) {
  const Plan plan = shipped_pick_place_plan();
  const auto chain =
      KinematicChain::extract(m.model, plan.base_link, plan.tip_link, plan.X_tip_tcp);
  {
    sim::SimArm a2(m.model, m.servos, plan.joint_names, plan.tip_link);
    a2.set_positions(plan.segments.front().trajectory.knot_position(0));
    a2.configure();
    a2.activate();
    hil::HilRig r2(elf, a2);
    r2.run_for(0.3);
    HilLockstepDriver drv(r2, a2, plan.joint_names, 200.0);
    control::ControllerSettings cs;
    cs.kind = control::ControllerKind::kOpenLoop;  // the firmware closes the loop
    control::JointController ctl(chain, m.servos, cs);
    control::ExecutorSettings es;
    const auto rep = control::execute_plan(plan, *chain, drv, ctl, nullptr, es);
    if (rep.completed)
      hil_err = rep.max_error_rad.maxCoeff();
    else
      hil_fault = rep.fault;
  }
  {
    sim::SimArm a3(m.model, m.servos, plan.joint_names, plan.tip_link);
    a3.set_positions(plan.segments.front().trajectory.knot_position(0));
    control::ControllerSettings cs;
    cs.kind = control::ControllerKind::kPid;
    control::JointController ctl(chain, m.servos, cs);
    const auto rep = control::execute_plan(plan, *chain, a3, ctl, nullptr, {});
    if (rep.completed) sim_err = rep.max_error_rad.maxCoeff();
  }
}

int link_bench(const LinkOptions& o) {
  if (o.hil == !o.port.empty())
    throw InvalidArgument(
        "link-bench: give either --hil (the firmware in the emulator, lockstep) or --port PATH (a "
        "board, or the pty of `armkit hil`, in real time)");
  if (o.frames < 100 || o.frames > 10000000)
    throw InvalidArgument("link-bench: --frames in 100..1e7");
  if (!(o.corrupt >= 0 && o.corrupt <= 0.2))
    throw InvalidArgument("link-bench: --corrupt in 0..0.2");
  auto wall0 = std::chrono::steady_clock::now();
  json out;
  // In the emulator: the simulated mega6 driven by the firmware, in lockstep. On a port: the
  // wall clock, and no access to the pins (no e-stop test, no tracking truth).
  fs::path elf;
  std::unique_ptr<Mega6Rig> m;
  std::unique_ptr<sim::SimArm> arm;
  std::unique_ptr<hil::HilRig> rig;
  std::unique_ptr<Wire> wire;
  if (o.hil) {
    elf = built_firmware(o.elf, ".elf");
    m = std::make_unique<Mega6Rig>(load_mega6_rig());
    arm = std::make_unique<sim::SimArm>(m->model, m->servos, m->joints, "tool0");
    VecX q0 = VecX::Zero(6);
    q0[1] = -0.5;
    q0[2] = 0.8;
    arm->set_positions(q0);
    arm->configure();
    arm->activate();
    rig = std::make_unique<hil::HilRig>(elf, *arm);
    wire = std::make_unique<HilWire>(*rig);
  } else {
    wire = std::make_unique<PortWire>(o.port, o.baud);
  }
  BenchLink link(*wire);
  link.run(0.3);  // boot
  for (int k = 0; k < 50 && !link.hello_; ++k) {
    proto::Message h{};
    h.type = proto::kHelloRequest;
    link.send(h);
    link.run(0.01);
  }
  if (!link.hello_) throw Error("link-bench: the firmware does not answer HELLO_REQUEST");
  const double t_enable = link.command(proto::kEnable);
  if (std::isnan(t_enable)) throw Error("link-bench: ENABLE not acknowledged");
  const VecX zero = VecX::Zero(6);
  VecX hold(6);
  for (int i = 0; i < 6; ++i) hold[i] = 1e-6 * link.state_.joints[i].position;

  // 1. Clean stream: 200 Hz setpoints for 2 s.
  const double clean_s = o.quick ? 0.5 : 2.0;
  const std::uint64_t err0 = link.rx_errors_total_, host_err0 = link.host_errors_;
  const std::size_t states0 = link.state_times_.size();
  const double t_clean0 = link.now();
  std::uint64_t sp_sent = 0;
  double next = t_clean0, first_send = 0, last_send = 0;
  while (link.now() - t_clean0 < clean_s) {
    // Up to the send time itself: on the 0.1 ms grid a send would be up to one step late.
    const double wait = next - link.now();
    if (wait > 1e-7) link.run(std::min(wait, 1e-4), std::min(wait, 1e-4));
    if (link.now() >= next - 1e-7) {
      link.setpoint(hold, zero);
      if (sp_sent == 0) first_send = link.now();
      last_send = link.now();
      ++sp_sent;
      next += 0.005;
    }
  }
  // Rates from the first to the last event of each stream, to 0.01 Hz: the send times are known
  // to the emulator's instruction (< 1 µs) or the host's clock, over a 2 s span.
  const double setpoint_hz =
      sp_sent > 1 ? std::round(100.0 * (sp_sent - 1) / (last_send - first_send)) / 100.0 : 0.0;
  const std::size_t states = link.state_times_.size() - states0;
  // Telemetry: STATE frames per second of the firmware's clock (its stamps), so that when a
  // frame waits behind another on the wire does not bias the rate.
  const double stamp_span = states > 1 ? 1e-3 * static_cast<double>(link.state_stamps_ms_.back() -
                                                                    link.state_stamps_ms_[states0])
                                       : 0.0;
  const double telemetry_hz = stamp_span > 0 ? (states - 1) / stamp_span : 0.0;
  const std::uint64_t clean_errors =
      (link.rx_errors_total_ - err0) + (link.host_errors_ - host_err0);
  const double loop_max_us = link.state_.loop_max_us, loop_avg_us = link.state_.loop_avg_us;

  // 2. Command → acknowledge latency.
  std::vector<double> acks;
  for (int k = 0; k < (o.quick ? 10 : 50); ++k) {
    link.setpoint(hold, zero);
    const double dt = link.command(proto::kCalGet, static_cast<std::uint8_t>(k % 6));
    if (!std::isnan(dt)) acks.push_back(1e3 * dt);
  }

  // 3. Corruption.
  const long frames = o.quick ? std::min(o.frames, 5000L) : o.frames;
  link.run(0.02);
  const std::uint64_t acc0 = link.rx_frames_total_, rej0 = link.rx_errors_total_;
  std::uint64_t intact = 0;
  for (long k = 0; k < frames; ++k) {
    bool ok = true;
    if (k % 5 == 0) {  // the 200 Hz SETPOINT stream, with HEARTBEATs in between: 1000 frames/s
      VecX q = hold;
      q[5] += 1e-6 * static_cast<double>(k % 1000);  // distinct content
      link.setpoint(q, zero, o.corrupt, &ok);
    } else {
      proto::Message hb{};
      hb.type = proto::kHeartbeat;
      link.send(hb, o.corrupt, &ok);
    }
    if (ok) ++intact;
    link.run(0.001, 0.001);
  }
  link.setpoint(hold, zero);
  link.run(0.05);
  const std::uint64_t accepted = link.rx_frames_total_ - acc0 - 1;  // minus the final clean one
  const std::uint64_t rejected = link.rx_errors_total_ - rej0;
  const long long corrupted_accepted =
      std::max<long long>(0, static_cast<long long>(accepted) - static_cast<long long>(intact));

  // 4. Stream loss → hold (from enabled, with the stream running).
  link.command(proto::kClearFault);
  link.command(proto::kEnable);
  for (int k = 0; k < 20; ++k) {
    link.setpoint(hold, zero);
    link.run(0.005);
  }
  const double t_loss = link.now();
  double hold_ms = std::nan("");
  while (link.now() - t_loss < 0.5) {
    link.run(1e-4);
    if (link.state_.mode == proto::kHold) {
      hold_ms = 1e3 * (link.now() - t_loss);
      break;
    }
  }
  // Back to enabled.
  link.command(proto::kClearFault);
  link.command(proto::kEnable);
  for (int k = 0; k < 40; ++k) {
    link.setpoint(hold, zero);
    link.run(0.005);
  }

  // 5. E-stop → outputs off (the emulator's input pin and timer outputs).
  double estop_ms = std::nan("");
  hil::HilStats hs;
  if (rig) {
    const double t_stop = link.now();
    rig->set_estop(true);
    while (link.now() - t_stop < 0.1) {
      link.run(2e-5, 2e-5);
      const auto p = rig->read_pulses_now();
      if (std::none_of(p.attached.begin(), p.attached.end(), [](bool a) { return a; })) {
        estop_ms = 1e3 * (link.now() - t_stop);
        break;
      }
    }
    rig->set_estop(false);
    hs = rig->stats();
  }
  link.command(proto::kDisable);  // servos released, as they were found

  // 6. HIL tracking of the shipped plan against the pure simulation (both: joint PID).
  double hil_err = std::nan(""), sim_err = std::nan("");
  std::string hil_fault;
  if (rig) track_plan_hil_vs_sim(*m, elf, hil_err, sim_err, hil_fault);
  const double ratio = hil_err / sim_err;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  const double cpu = loop_avg_us / 1000.0 * 100.0;
  if (rig)
    std::printf(
        "link-bench in the emulator (firmware %s, lockstep, %.1f s MCU time, %.1f s wall)\n",
        elf.filename().c_str(), hs.mcu_time_s, wall);
  else
    std::printf("link-bench on %s at %d baud (real time, %.1f s)\n", o.port.c_str(), o.baud, wall);
  std::printf(
      "  control loop       worst %.0f µs, average %.0f µs per 1 ms period → %.1f %% of the "
      "MCU (target ≤ 50 %%)\n",
      loop_max_us, loop_avg_us, cpu);
  std::printf(
      "  clean stream       setpoints %.1f Hz, telemetry %.1f Hz, frame errors %llu "
      "(targets ≥ 200, ≥ 100, 0)\n",
      setpoint_hz, telemetry_hz, static_cast<unsigned long long>(clean_errors));
  std::printf("  command → ack      median %.2f ms, max %.2f ms over %zu (target median ≤ 5 ms)\n",
              acks.empty() ? NAN : percentile(acks, 0.5),
              acks.empty() ? NAN : *std::max_element(acks.begin(), acks.end()), acks.size());
  std::printf(
      "  corruption         %ld frames, %.1f %% of bytes corrupted: %llu accepted, %llu "
      "arrived intact, %llu rejected, corrupted accepted %lld (target 0)\n",
      frames, 100 * o.corrupt, static_cast<unsigned long long>(accepted),
      static_cast<unsigned long long>(intact), static_cast<unsigned long long>(rejected),
      corrupted_accepted);
  std::printf("  stream loss        hold after %.1f ms (target ≤ 150 ms)\n", hold_ms);
  if (rig) {
    std::printf("  e-stop             servo outputs off after %.3f ms (target ≤ one 1 ms period)\n",
                estop_ms);
    std::printf(
        "  HIL tracking       worst joint error %.3f° through the firmware vs %.3f° in the "
        "pure simulation (host PID): ratio %.2f (target ≤ 1.5)%s\n",
        hil_err * 57.29577951308232, sim_err * 57.29577951308232, ratio,
        hil_fault.empty() ? "" : (" — " + hil_fault).c_str());
  } else {
    std::printf(
        "  e-stop, tracking   not measured on a port (they need the board's pins: press the "
        "e-stop during `armkit execute`, and compare with --hil)\n");
  }
  if (hs.mcu_resets > 0)
    std::printf(
        "  WARNING: the MCU reset %llu times during the run (watchdog): counters above "
        "are not trustworthy\n",
        static_cast<unsigned long long>(hs.mcu_resets));
  std::printf(
      "  anchors: AR4 60 Hz ASCII without CRC or watchdog; LeRobot SO-100 60 Hz; PAROL6 "
      "250 Hz host loop, constant-byte \"CRC\"; Firmata ~19 ms sampling\n");
  out = {{"loop_max_us", loop_max_us},
         {"loop_avg_us", loop_avg_us},
         {"cpu_load_pct", cpu},
         {"setpoint_hz", setpoint_hz},
         {"telemetry_hz", telemetry_hz},
         {"clean_frame_errors", clean_errors},
         {"ack_median_ms", acks.empty() ? json(nullptr) : json(percentile(acks, 0.5))},
         {"ack_max_ms",
          acks.empty() ? json(nullptr) : json(*std::max_element(acks.begin(), acks.end()))},
         {"frames", frames},
         {"corrupt_fraction", o.corrupt},
         {"frames_accepted", accepted},
         {"frames_intact", intact},
         {"corrupted_accepted", corrupted_accepted},
         {"frames_rejected", rejected},
         {"hold_after_loss_ms", std::isnan(hold_ms) ? json(nullptr) : json(hold_ms)},
         {"estop_stop_ms", std::isnan(estop_ms) ? json(nullptr) : json(estop_ms)},
         {"hil_tracking_ratio", std::isfinite(ratio) ? json(ratio) : json(nullptr)},
         {"hil_max_error_deg",
          std::isfinite(hil_err) ? json(hil_err * 57.29577951308232) : json(nullptr)},
         {"sim_max_error_deg",
          std::isfinite(sim_err) ? json(sim_err * 57.29577951308232) : json(nullptr)},
         {"mcu_time_s", rig ? json(hs.mcu_time_s) : json(nullptr)},
         {"mcu_resets", rig ? json(hs.mcu_resets) : json(nullptr)},
         {"port", o.hil ? json(nullptr) : json(o.port)},
         {"wall_s", wall}};
  if (!o.json.empty()) {
    write_file(o.json, out.dump(2) + "\n");
  }
  return kOk;
}

struct HilOptions {
  std::string link, elf, plan;
  double seconds = 0;
};

volatile sig_atomic_t g_stop = 0;

int hil_command(const HilOptions& o) {
  const fs::path elf = built_firmware(o.elf, ".elf");
  std::error_code ec;
  const Mega6Rig m = load_mega6_rig();
  sim::SimArm arm(m.model, m.servos, m.joints, "tool0");
  if (!o.plan.empty()) {
    // Start the simulated arm where the plan starts, as one would put the real arm there.
    const Plan plan = read_plan_file(o.plan);
    if (plan.joint_names != m.joints)
      throw InvalidArgument(o.plan + ": not a plan for mega6's joints");
    arm.set_positions(plan.segments.front().trajectory.knot_position(0));
  }
  arm.configure();
  arm.activate();
  hil::HilRig rig(elf, arm);
  const std::string pty = rig.start_realtime();
  if (!o.link.empty()) {
    fs::remove(o.link, ec);
    fs::create_symlink(pty, o.link, ec);
    if (ec) throw FileError(o.link + ": cannot create the link to " + pty + ": " + ec.message());
  }
  std::printf("%s\n", o.link.empty() ? pty.c_str() : o.link.c_str());
  std::fflush(stdout);
  std::fprintf(stderr,
               "armkit hil: firmware %s on the simulated mega6, UART0 at %s%s%s; Ctrl-C stops\n",
               elf.filename().c_str(), pty.c_str(), o.link.empty() ? "" : " → ", o.link.c_str());
  ::signal(SIGINT, [](int) { g_stop = 1; });
  ::signal(SIGTERM, [](int) { g_stop = 1; });
  const auto t0 = std::chrono::steady_clock::now();
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (o.seconds > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > o.seconds)
      break;
  }
  if (!o.link.empty()) fs::remove(o.link, ec);
  std::fflush(nullptr);
  ::_exit(0);  // uart_pty cannot be stopped cleanly (simavr 1.6): leave with the process
}

}  // namespace

void add_link_commands(CLI::App& app, std::function<int()>& run) {
  auto l = std::make_shared<LinkOptions>();
  CLI::App* b = app.add_subcommand("link-bench", "measure the serial link and the firmware");
  b->add_flag("--hil", l->hil, "in the emulator (simavr), in lockstep");
  b->add_option("--port", l->port, "a board (or the pty of `armkit hil`), in real time");
  b->add_option("--baud", l->baud, "baud rate with --port (1000000)");
  b->add_option("--frames", l->frames, "frames for the corruption test (default 100000)");
  b->add_option("--corrupt", l->corrupt, "fraction of bytes corrupted (default 0.01)");
  b->add_option("--elf", l->elf, "firmware ELF (default: the built one)");
  b->add_option("--json", l->json, "results (JSON)")->check(file_name());
  b->add_flag("--quick", l->quick, "smoke mode: short runs");
  b->callback([l, &run] { run = [l] { return link_bench(*l); }; });

  auto h = std::make_shared<HilOptions>();
  CLI::App* c =
      app.add_subcommand("hil", "run the firmware in the emulator behind a pty, in real time");
  c->add_option("--port-link", h->link, "symlink to create to the pty (e.g. /tmp/armkit-hil)");
  c->add_option("--elf", h->elf, "firmware ELF (default: the built one)");
  c->add_option("--plan", h->plan, "start the simulated arm where this plan starts");
  c->add_option("--seconds", h->seconds, "stop after this long (default: until Ctrl-C)");
  c->callback([h, &run] { run = [h] { return hil_command(*h); }; });
}

}  // namespace armkit::cli
