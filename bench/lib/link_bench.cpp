// `link-bench`: the link and the firmware measured in the emulator, in lockstep (MCU time),
// through the real protocol bytes:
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
// On a port: steps 1–4 in real time on a board, or on `armkit hil`'s pty (the e-stop and the
// tracking need the emulator's pins and truth).

#include "armkit/bench/link_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>
#include "json.hpp"

#include "armkit/bench/control_bench.hpp"
#include "armkit/bench/stats.hpp"
#include "armkit/control/executor.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/random.hpp"
#include "armkit/drivers/protocol.hpp"
#include "armkit/drivers/serial_driver.hpp"
#include "armkit/hil/avr_hil.hpp"
#include "armkit/sim/sim_arm.hpp"

namespace armkit::bench {
namespace {

namespace fs = std::filesystem;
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
  explicit HilWire(HilRig& rig) : rig_(rig) {}
  [[nodiscard]] double now() const override { return rig_.stats().mcu_time_s; }
  bool advance(double step) override { return rig_.run_for(step); }
  void send(const std::uint8_t* f, std::size_t n) override { rig_.send(f, n); }
  void receive(std::vector<std::uint8_t>& out) override { rig_.receive(out); }

 private:
  HilRig& rig_;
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
  SerialPort port_;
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
  // Sends a command (its first argument byte `arg0`) and runs until it is acknowledged; returns
  // the latency (s) or NaN.
  double command(std::uint8_t cmd, std::uint8_t joint = 0xFF, std::uint8_t arg0 = 0) {
    proto::Message m{};
    m.type = proto::kCommand;
    m.body.command.command = cmd;
    m.body.command.joint = joint;
    m.body.command.args[0] = arg0;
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

// A lockstep hardware interface over the rig: the firmware closes the loop with its PID (the
// host's law, compared with the host's PID on the simulated arm); SETPOINTs go out at
// `setpoint_hz` of MCU time.
class HilLockstepDriver final : public HardwareInterface {
 public:
  HilLockstepDriver(HilRig& rig, SimArm& arm, std::vector<std::string> joints, double setpoint_hz)
      : wire_(rig),
        link_(wire_),
        rig_(rig),
        arm_(arm),
        joints_(std::move(joints)),
        period_(1.0 / setpoint_hz) {}
  [[nodiscard]] const std::vector<std::string>& joint_names() const override { return joints_; }
  bool truth(TruthState& out) const override { return rig_.truth(out); }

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
    // Not the firmware's default (hybrid), whose feedforward this driver does not send.
    if (std::isnan(link_.command(proto::kSetControl, 0xFF, proto::kControlPid)))
      throw Error("hil: SET_CONTROL not acknowledged");
    if (std::isnan(link_.command(proto::kEnable))) throw Error("hil: ENABLE not acknowledged");
  }
  void on_deactivate() override { link_.command(proto::kDisable); }
  bool on_read(JointState& s) override {
    if (link_.state_.mode == proto::kFault) {
      set_error("hil: firmware fault bits " + std::to_string(link_.state_.faults));
      return false;
    }
    s.time_s = link_.now();
    s.position.resize(6);
    for (int i = 0; i < 6; ++i) s.position[i] = 1e-6 * link_.state_.joints[i].position;
    return true;
  }
  bool on_write(const JointCommand& c, double period_s) override {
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
  HilRig& rig_;
  SimArm& arm_;
  std::vector<std::string> joints_;
  double period_ = 0.005, next_ = 0.0, last_sent_ = 0.0;
  VecX q_, qd_;
};

// The shipped plan through the firmware in the emulator (the firmware's PID) and in the pure
// simulation (the host's PID): each run's worst joint tracking error (rad), or the HIL's fault.
void track_plan_hil_vs_sim(const Mega6Rig& m, const fs::path& elf, double& hil_err, double& sim_err,
                           std::string& hil_fault) {
  const Plan plan = shipped_pick_place_plan();
  const auto chain =
      KinematicChain::extract(m.model, plan.base_link, plan.tip_link, plan.X_tip_tcp);
  {
    SimArm a2(m.model, m.servos, plan.joint_names, plan.tip_link);
    a2.set_positions(plan.segments.front().trajectory.knot_position(0));
    a2.configure();
    a2.activate();
    HilRig r2(elf, a2);
    r2.run_for(0.3);
    HilLockstepDriver drv(r2, a2, plan.joint_names, 200.0);
    ControllerSettings cs;
    cs.kind = ControllerKind::kOpenLoop;  // the firmware closes the loop
    JointController ctl(chain, m.servos, cs);
    ExecutorSettings es;
    const auto rep = execute_plan(plan, *chain, drv, ctl, nullptr, es);
    if (rep.completed)
      hil_err = rep.max_error_rad.maxCoeff();
    else
      hil_fault = rep.fault;
  }
  {
    SimArm a3(m.model, m.servos, plan.joint_names, plan.tip_link);
    a3.set_positions(plan.segments.front().trajectory.knot_position(0));
    ControllerSettings cs;
    cs.kind = ControllerKind::kPid;
    JointController ctl(chain, m.servos, cs);
    const auto rep = execute_plan(plan, *chain, a3, ctl, nullptr, {});
    if (rep.completed) sim_err = rep.max_error_rad.maxCoeff();
  }
}

/// What a run holds: the emulated arm and firmware (or none, on a port) and the link to them.
struct LinkSession {
  std::unique_ptr<Mega6Rig> m;
  std::unique_ptr<SimArm> arm;
  std::unique_ptr<HilRig> rig;
  std::unique_ptr<Wire> wire;
  std::unique_ptr<BenchLink> link;
};

// In the emulator: the simulated mega6 driven by the firmware, in lockstep. On a port: the
// wall clock, and no access to the pins (no e-stop test, no tracking truth). The firmware is
// booted, answers HELLO and is enabled.
void open_session(const LinkBenchSettings& o, LinkSession& s) {
  if (o.hil) {
    s.m = std::make_unique<Mega6Rig>(load_mega6_rig());
    s.arm = std::make_unique<SimArm>(s.m->model, s.m->servos, s.m->joints, "tool0");
    VecX q0 = VecX::Zero(6);
    q0[1] = -0.5;
    q0[2] = 0.8;
    s.arm->set_positions(q0);
    s.arm->configure();
    s.arm->activate();
    s.rig = std::make_unique<HilRig>(o.elf, *s.arm);
    s.wire = std::make_unique<HilWire>(*s.rig);
  } else {
    s.wire = std::make_unique<PortWire>(o.port, o.baud);
  }
  s.link = std::make_unique<BenchLink>(*s.wire);
  BenchLink& link = *s.link;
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
}

// 1. Clean stream: 200 Hz setpoints for 2 s; then the loop timing the firmware reports.
void clean_stream(BenchLink& link, const VecX& hold, bool quick, LinkBenchResult& res) {
  const VecX zero = VecX::Zero(6);
  const double clean_s = quick ? 0.5 : 2.0;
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
  res.setpoint_hz =
      sp_sent > 1 ? std::round(100.0 * (sp_sent - 1) / (last_send - first_send)) / 100.0 : 0.0;
  const std::size_t states = link.state_times_.size() - states0;
  // Telemetry: STATE frames per second of the firmware's clock (its stamps), so that when a
  // frame waits behind another on the wire does not bias the rate.
  const double stamp_span = states > 1 ? 1e-3 * static_cast<double>(link.state_stamps_ms_.back() -
                                                                    link.state_stamps_ms_[states0])
                                       : 0.0;
  res.telemetry_hz = stamp_span > 0 ? (states - 1) / stamp_span : 0.0;
  res.clean_errors = (link.rx_errors_total_ - err0) + (link.host_errors_ - host_err0);
  res.loop_max_us = link.state_.loop_max_us;
  res.loop_avg_us = link.state_.loop_avg_us;
}

// 3. Corruption: frames at 1000 frames/s with bytes corrupted on the wire.
void corruption(BenchLink& link, const VecX& hold, const LinkBenchSettings& o,
                LinkBenchResult& res) {
  const VecX zero = VecX::Zero(6);
  res.frames = o.quick ? std::min(o.frames, 5000L) : o.frames;
  link.run(0.02);
  const std::uint64_t acc0 = link.rx_frames_total_, rej0 = link.rx_errors_total_;
  std::uint64_t intact = 0;
  for (long k = 0; k < res.frames; ++k) {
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
  res.accepted = link.rx_frames_total_ - acc0 - 1;  // minus the final clean one
  res.rejected = link.rx_errors_total_ - rej0;
  res.intact = intact;
  res.corrupted_accepted =
      std::max<long long>(0, static_cast<long long>(res.accepted) - static_cast<long long>(intact));
}

// 4. Stream loss → hold (from enabled, with the stream running); then back to enabled.
double stream_loss_hold_ms(BenchLink& link, const VecX& hold) {
  const VecX zero = VecX::Zero(6);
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
  link.command(proto::kClearFault);
  link.command(proto::kEnable);
  for (int k = 0; k < 40; ++k) {
    link.setpoint(hold, zero);
    link.run(0.005);
  }
  return hold_ms;
}

// 5. E-stop → outputs off (the emulator's input pin and timer outputs).
double estop_ms(BenchLink& link, HilRig& rig) {
  double ms = std::nan("");
  const double t_stop = link.now();
  rig.set_estop(true);
  while (link.now() - t_stop < 0.1) {
    link.run(2e-5, 2e-5);
    const auto p = rig.read_pulses_now();
    if (std::none_of(p.attached.begin(), p.attached.end(), [](bool a) { return a; })) {
      ms = 1e3 * (link.now() - t_stop);
      break;
    }
  }
  rig.set_estop(false);
  return ms;
}

json nan_null(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

}  // namespace

void check_link_bench_settings(const LinkBenchSettings& o) {
  if (o.hil == !o.port.empty())
    throw InvalidArgument(
        "link-bench: give either --hil (the firmware in the emulator, lockstep) or --port PATH (a "
        "board, or the pty of `armkit hil`, in real time)");
  if (o.frames < 100 || o.frames > 10000000)
    throw InvalidArgument("link-bench: --frames in 100..1e7");
  if (!(o.corrupt >= 0 && o.corrupt <= 0.2))
    throw InvalidArgument("link-bench: --corrupt in 0..0.2");
}

LinkBenchResult run_link_bench(const LinkBenchSettings& o) {
  check_link_bench_settings(o);
  auto wall0 = std::chrono::steady_clock::now();
  LinkSession s;
  open_session(o, s);
  BenchLink& link = *s.link;
  LinkBenchResult res;
  res.emulator = s.rig != nullptr;
  VecX hold(6);
  for (int i = 0; i < 6; ++i) hold[i] = 1e-6 * link.state_.joints[i].position;
  clean_stream(link, hold, o.quick, res);
  // 2. Command → acknowledge latency.
  for (int k = 0; k < (o.quick ? 10 : 50); ++k) {
    link.setpoint(hold, VecX::Zero(6));
    const double dt = link.command(proto::kCalGet, static_cast<std::uint8_t>(k % 6));
    if (!std::isnan(dt)) res.acks_ms.push_back(1e3 * dt);
  }
  corruption(link, hold, o, res);
  res.hold_ms = stream_loss_hold_ms(link, hold);
  res.estop_ms = std::nan("");
  HilStats hs;
  if (s.rig) {
    res.estop_ms = estop_ms(link, *s.rig);
    hs = s.rig->stats();
  }
  link.command(proto::kDisable);  // servos released, as they were found
  // 6. HIL tracking of the shipped plan against the pure simulation (both: joint PID).
  res.hil_err = std::nan("");
  res.sim_err = std::nan("");
  if (s.rig) track_plan_hil_vs_sim(*s.m, o.elf, res.hil_err, res.sim_err, res.hil_fault);
  res.mcu_time_s = hs.mcu_time_s;
  res.mcu_resets = hs.mcu_resets;
  res.cpu_load_pct = res.loop_avg_us / 1000.0 * 100.0;
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

void print_link_bench(const LinkBenchSettings& o, const LinkBenchResult& r) {
  const auto& acks = r.acks_ms;
  if (r.emulator)
    std::printf(
        "link-bench in the emulator (firmware %s, lockstep, %.1f s MCU time, %.1f s wall)\n",
        o.elf.filename().c_str(), r.mcu_time_s, r.wall_s);
  else
    std::printf("link-bench on %s at %d baud (real time, %.1f s)\n", o.port.c_str(), o.baud,
                r.wall_s);
  std::printf(
      "  control loop       worst %.0f µs, average %.0f µs per 1 ms period → %.1f %% of the "
      "MCU (target ≤ 50 %%)\n",
      r.loop_max_us, r.loop_avg_us, r.cpu_load_pct);
  std::printf(
      "  clean stream       setpoints %.1f Hz, telemetry %.1f Hz, frame errors %llu "
      "(targets ≥ 200, ≥ 100, 0)\n",
      r.setpoint_hz, r.telemetry_hz, static_cast<unsigned long long>(r.clean_errors));
  std::printf("  command → ack      median %.2f ms, max %.2f ms over %zu (target median ≤ 5 ms)\n",
              acks.empty() ? NAN : percentile(acks, 0.5),
              acks.empty() ? NAN : *std::max_element(acks.begin(), acks.end()), acks.size());
  std::printf(
      "  corruption         %ld frames, %.1f %% of bytes corrupted: %llu accepted, %llu "
      "arrived intact, %llu rejected, corrupted accepted %lld (target 0)\n",
      r.frames, 100 * o.corrupt, static_cast<unsigned long long>(r.accepted),
      static_cast<unsigned long long>(r.intact), static_cast<unsigned long long>(r.rejected),
      r.corrupted_accepted);
  std::printf("  stream loss        hold after %.1f ms (target ≤ 150 ms)\n", r.hold_ms);
  if (r.emulator) {
    std::printf("  e-stop             servo outputs off after %.3f ms (target ≤ one 1 ms period)\n",
                r.estop_ms);
    std::printf(
        "  HIL tracking       worst joint error %.3f° through the firmware vs %.3f° in the "
        "pure simulation (host PID): ratio %.2f (target ≤ 1.5)%s\n",
        r.hil_err * 57.29577951308232, r.sim_err * 57.29577951308232, r.hil_err / r.sim_err,
        r.hil_fault.empty() ? "" : (" — " + r.hil_fault).c_str());
  } else {
    std::printf(
        "  e-stop, tracking   not measured on a port (they need the board's pins: press the "
        "e-stop during `armkit execute`, and compare with --hil)\n");
  }
  if (r.mcu_resets > 0)
    std::printf(
        "  WARNING: the MCU reset %llu times during the run (watchdog): counters above "
        "are not trustworthy\n",
        static_cast<unsigned long long>(r.mcu_resets));
  std::printf(
      "  anchors: AR4 60 Hz ASCII without CRC or watchdog; LeRobot SO-100 60 Hz; PAROL6 "
      "250 Hz host loop, constant-byte \"CRC\"; Firmata ~19 ms sampling\n");
}

std::string link_bench_json(const LinkBenchSettings& o, const LinkBenchResult& r) {
  const auto& acks = r.acks_ms;
  const double ratio = r.hil_err / r.sim_err;
  const json out = {
      {"loop_max_us", r.loop_max_us},
      {"loop_avg_us", r.loop_avg_us},
      {"cpu_load_pct", r.cpu_load_pct},
      {"setpoint_hz", r.setpoint_hz},
      {"telemetry_hz", r.telemetry_hz},
      {"clean_frame_errors", r.clean_errors},
      {"ack_median_ms", acks.empty() ? json(nullptr) : json(percentile(acks, 0.5))},
      {"ack_max_ms",
       acks.empty() ? json(nullptr) : json(*std::max_element(acks.begin(), acks.end()))},
      {"frames", r.frames},
      {"corrupt_fraction", o.corrupt},
      {"frames_accepted", r.accepted},
      {"frames_intact", r.intact},
      {"corrupted_accepted", r.corrupted_accepted},
      {"frames_rejected", r.rejected},
      {"hold_after_loss_ms", std::isnan(r.hold_ms) ? json(nullptr) : json(r.hold_ms)},
      {"estop_stop_ms", std::isnan(r.estop_ms) ? json(nullptr) : json(r.estop_ms)},
      {"hil_tracking_ratio", nan_null(ratio)},
      {"hil_max_error_deg",
       std::isfinite(r.hil_err) ? json(r.hil_err * 57.29577951308232) : json(nullptr)},
      {"sim_max_error_deg",
       std::isfinite(r.sim_err) ? json(r.sim_err * 57.29577951308232) : json(nullptr)},
      {"mcu_time_s", r.emulator ? json(r.mcu_time_s) : json(nullptr)},
      {"mcu_resets", r.emulator ? json(r.mcu_resets) : json(nullptr)},
      {"port", o.hil ? json(nullptr) : json(o.port)},
      {"wall_s", r.wall_s}};
  return out.dump(2) + "\n";
}

}  // namespace armkit::bench
