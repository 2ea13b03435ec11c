#include "armkit/drivers/serial_driver.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "armkit/core/error.hpp"
#include "armkit/drivers/device_clock.hpp"
#include "armkit/drivers/protocol.hpp"

namespace armkit {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_of(Clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

speed_t baud_constant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    case 2000000:
      return B2000000;
    default:
      break;
  }
  throw InvalidArgument("serial: baud rate " + std::to_string(baud) +
                        " is not supported (9600 … 2000000, e.g. 1000000)");
}

std::int32_t to_urad(double rad) {
  const double u = std::round(rad * 1e6);
  return static_cast<std::int32_t>(std::clamp(u, -2.0e9, 2.0e9));
}

// rad → SETPOINT feedforward units (10 µrad), saturated to int16.
std::int16_t to_feedforward(double rad) {
  const double u = std::round(rad * 1e6 / proto::kFeedforwardUnitUrad);
  return static_cast<std::int16_t>(std::clamp(u, -32767.0, 32767.0));
}

// " (following error, e-stop)": the names of the blocking fault bits set in `faults`.
std::string fault_names(unsigned faults) {
  static const std::pair<unsigned, const char*> kNames[] = {
      {proto::kFaultFollowing, "following error"},
      {proto::kFaultPosition, "position limit"},
      {proto::kFaultVelocity, "velocity limit"},
      {proto::kFaultEstop, "e-stop"},
      {proto::kFaultPot, "pot open or short"}};
  std::string out;
  for (const auto& [bit, name] : kNames)
    if (faults & bit) out += (out.empty() ? " (" : ", ") + std::string(name);
  return out.empty() ? out : out + ")";
}

std::string hex4(unsigned v) {
  char b[8];
  std::snprintf(b, sizeof b, "%04x", v & 0xFFFFu);
  return b;
}

}  // namespace

SerialPort::SerialPort(const std::string& path, int baud) : path_(path) {
  const speed_t speed = baud_constant(baud);
  fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (fd_ < 0) throw FileError(path + ": cannot open the serial port: " + std::strerror(errno));
  termios t{};
  if (::tcgetattr(fd_, &t) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    throw FileError(path + ": not a serial port (" + why + ")");
  }
  ::cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  ::cfsetispeed(&t, speed);
  ::cfsetospeed(&t, speed);
  if (::tcsetattr(fd_, TCSANOW, &t) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    throw FileError(path + ": cannot configure the serial port: " + why);
  }
  ::tcflush(fd_, TCIOFLUSH);
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

bool SerialPort::write(const std::uint8_t* data, std::size_t n) {
  std::size_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(fd_, data + done, n - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
    } else if (w < 0 && (errno == EAGAIN || errno == EINTR)) {
      pollfd p{fd_, POLLOUT, 0};
      ::poll(&p, 1, 50);
    } else {
      return false;
    }
  }
  return true;
}

long SerialPort::read(std::uint8_t* data, std::size_t cap, int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms);
  if (r < 0) return errno == EINTR ? 0 : -1;
  if (r == 0) return 0;
  if ((p.revents & (POLLERR | POLLNVAL)) != 0) return -1;
  const ssize_t n = ::read(fd_, data, cap);
  if (n < 0) return (errno == EAGAIN || errno == EINTR) ? 0 : -1;
  if (n == 0 && (p.revents & POLLHUP) != 0) return -1;
  return static_cast<long>(n);
}

struct SerialDriver::Impl {
  std::unique_ptr<Transport> link;
  std::mutex write_mutex;  // one frame at a time on the wire
  mutable std::mutex m;
  std::condition_variable cv;
  bool have_hello = false;
  proto::Hello hello{};
  bool have_state = false;
  proto::State state{};
  Clock::time_point state_time{};
  DeviceClock device_clock;  // the STATE stamps on the host's clock
  // The command being acknowledged.
  int waiting_seq = -1;
  bool acked = false, nacked = false;
  std::uint8_t nack_reason = 0;
  std::uint8_t ack_data[16] = {};
  // The latest setpoint: reference angle, velocity and acceleration (from the commands).
  VecX position, velocity, acceleration;
  bool have_command = false;
  // The transmit thread's copies and the feedforward it computes (ff_mutex: set_payload).
  VecX tx_q, tx_qd, tx_qdd, tx_ff;
  std::mutex ff_mutex;
  std::atomic<std::uint8_t> seq{0};
  bool link_lost = false;
  std::string lost_reason;  // why the link is down (reconnection refused, …)
  LinkStats stats;
  Clock::time_point started{}, next_tick{};
  Clock::time_point first_state{}, last_state{};
};

void check_device_settings(const SerialDriverSettings& s, const std::string& who) {
  if (s.device_control > proto::kControlHybrid)
    throw InvalidArgument(who +
                          ": device_control must be 0 (open loop), 1 (PID) or 2 (hybrid), got " +
                          std::to_string(s.device_control));
  if (!(s.gripper_closed >= 0 && s.gripper_closed <= 1) ||
      !(s.gripper_open >= 0 && s.gripper_open <= 1) ||
      !(s.gripper_speed > 0 && s.gripper_speed <= 6.5))
    throw InvalidArgument(who +
                          ": gripper openings must be within [0, 1] and its speed within (0, 6.5] "
                          "travels per second");
  if (s.following) (void)following_args(*s.following);
}

void gripper_args(double opening, double speed, std::uint8_t out[16]) {
  proto::GripperCommand g{};
  g.target = static_cast<std::uint16_t>(std::lround(opening * proto::kGripperFull));
  g.speed = static_cast<std::uint16_t>(std::lround(speed * proto::kGripperFull));
  proto::pack_gripper(g, out);
}

proto::Following following_args(const DeviceFollowing& f) {
  proto::Following out{};
  const DeviceFollowingWindow* w[3] = {&f.open_loop, &f.pid, &f.hybrid};
  for (int m = 0; m < 3; ++m) {
    if (!(w[m]->window_rad > 0 && w[m]->window_rad <= 10))
      throw InvalidArgument("serial driver: following windows must be within (0, 10] rad, got " +
                            std::to_string(w[m]->window_rad));
    out.window[m] = static_cast<std::int32_t>(std::lround(w[m]->window_rad * 1e6));
    if (w[m]->warn_only) out.warn_only = static_cast<std::uint8_t>(out.warn_only | (1u << m));
  }
  return out;
}

SerialDriver::SerialDriver(std::vector<std::string> joints, SerialDriverSettings settings,
                           TransportFactory open)
    : joints_(std::move(joints)),
      settings_(std::move(settings)),
      open_(std::move(open)),
      impl_(std::make_unique<Impl>()) {
  if (joints_.size() != proto::kJoints)
    throw InvalidArgument("serial driver: the firmware drives " + std::to_string(proto::kJoints) +
                          " joints, the plan has " + std::to_string(joints_.size()));
  if (!(settings_.setpoint_hz > 0 && settings_.setpoint_hz <= 2000) ||
      !(settings_.stale_after_s > 0) || !(settings_.ack_timeout_s > 0) ||
      settings_.command_attempts < 1 || !(settings_.connect_timeout_s > 0) ||
      !(settings_.reconnect_interval_s > 0 && settings_.reconnect_interval_s <= 60))
    throw InvalidArgument(
        "serial driver: rates, timeouts and attempts must be positive, reconnect_interval_s in "
        "(0, 60] s");
  check_device_settings(settings_, "serial driver");
  if (!open_)
    open_ = [port = settings_.port, baud = settings_.baud]() -> std::unique_ptr<Transport> {
      return std::make_unique<SerialPort>(port, baud);
    };
  impl_->position = VecX::Zero(dof());
  impl_->velocity = VecX::Zero(dof());
  impl_->acceleration = VecX::Zero(dof());
  impl_->tx_q = impl_->tx_qd = impl_->tx_qdd = impl_->tx_ff = VecX::Zero(dof());
}

SerialDriver::~SerialDriver() {
  running_ = false;
  if (tx_.joinable()) tx_.join();
  if (rx_.joinable()) rx_.join();
}

bool SerialDriver::send_frame(proto::Message& msg) {
  msg.seq = impl_->seq++;
  std::uint8_t frame[proto::kMaxFrame];
  const std::size_t n = proto::encode(msg, frame);
  bool ok = false;
  {
    std::lock_guard<std::mutex> lock(impl_->write_mutex);
    ok = impl_->link && impl_->link->write(frame, n);
  }
  if (ok) {
    std::lock_guard<std::mutex> lock(impl_->m);  // the stats are read under m
    ++impl_->stats.frames_sent;
  }
  return ok;
}

// Reopens the link until it opens or the driver stops, then asks for HELLO; the rx loop
// declares the link back when a matching HELLO arrives.
bool SerialDriver::reopen() {
  const auto interval = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(settings_.reconnect_interval_s));
  {
    // Close the lost link first: a real board re-enumerates under the same name.
    std::lock_guard<std::mutex> wl(impl_->write_mutex);
    impl_->link.reset();
  }
  while (running_) {
    // In slices, so that stopping the driver never waits a whole interval.
    const auto until = Clock::now() + interval;
    while (running_ && Clock::now() < until)
      std::this_thread::sleep_for(
          std::min<Clock::duration>(until - Clock::now(), std::chrono::milliseconds(20)));
    if (!running_) break;
    std::unique_ptr<Transport> t;
    try {
      t = open_();
    } catch (...) {  // not back yet (whatever the factory throws)
      continue;
    }
    if (!t) continue;
    std::lock_guard<std::mutex> wl(impl_->write_mutex);
    impl_->link = std::move(t);
    return true;
  }
  return false;
}

void SerialDriver::rx_loop() {
  proto::FrameDecoder decoder;
  std::uint8_t buf[512];
  auto next_hello = Clock::now();
  while (running_) {
    bool lost = false;
    {
      std::lock_guard<std::mutex> lock(impl_->m);
      lost = impl_->link_lost;
    }
    if (lost && Clock::now() >= next_hello) {  // reconnecting: ask until the firmware answers
      proto::Message hello{};
      hello.type = proto::kHelloRequest;
      send_frame(hello);
      next_hello = Clock::now() + std::chrono::milliseconds(100);
    }
    // No link: a deactivate() stopped this thread while it was reopening one.
    const long n = impl_->link ? impl_->link->read(buf, sizeof buf, 20) : -1;
    if (n < 0) {
      {
        std::lock_guard<std::mutex> lock(impl_->m);
        if (!impl_->link_lost) ++impl_->stats.links_lost;
        impl_->link_lost = true;
        impl_->have_command = false;  // no setpoints on the new link until activate()
        impl_->have_state = false;    // nor the old link's telemetry
        impl_->device_clock.reset();
        impl_->cv.notify_all();
      }
      if (!settings_.reconnect || !reopen()) return;
      decoder.reset();
      next_hello = Clock::now();
      continue;
    }
    for (long i = 0; i < n; ++i) {
      proto::Message msg{};
      const auto r = decoder.push(buf[i], msg);
      if (r == proto::FrameDecoder::kError) {
        std::lock_guard<std::mutex> lock(impl_->m);
        ++impl_->stats.frames_rejected;
        continue;
      }
      if (r != proto::FrameDecoder::kMessage) continue;
      const auto now = Clock::now();
      std::lock_guard<std::mutex> lock(impl_->m);
      ++impl_->stats.frames_received;
      switch (msg.type) {
        case proto::kHello:
          impl_->hello = msg.body.hello;
          impl_->have_hello = true;
          if (impl_->link_lost) {
            const proto::Hello& h = msg.body.hello;
            if (h.protocol == proto::kProtocolVersion && h.joints == dof()) {
              impl_->link_lost = false;
              impl_->lost_reason.clear();
              ++impl_->stats.reconnects;
            } else {
              impl_->lost_reason = "reconnected to firmware speaking protocol " +
                                   std::to_string(h.protocol) + " with " +
                                   std::to_string(h.joints) + " joints; refused";
            }
          }
          break;
        case proto::kState:
          impl_->state = msg.body.state;
          impl_->device_clock.observe(1e-3 * impl_->state.time_ms, seconds_of(now));
          if (!impl_->have_state) impl_->first_state = now;
          impl_->have_state = true;
          impl_->state_time = now;
          impl_->last_state = now;
          ++impl_->stats.states_received;
          break;
        case proto::kAck:
          if (msg.body.ack.acked_seq == impl_->waiting_seq) {
            impl_->acked = true;
            std::memcpy(impl_->ack_data, msg.body.ack.data, 16);
          }
          break;
        case proto::kNack:
          if (msg.body.nack.acked_seq == impl_->waiting_seq) {
            impl_->nacked = true;
            impl_->nack_reason = msg.body.nack.reason;
          }
          break;
        default:
          break;
      }
      impl_->cv.notify_all();
    }
  }
}

void SerialDriver::tx_loop() {
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / settings_.setpoint_hz));
  auto next = Clock::now();
  while (running_ && streaming_) {
    next += period;
    proto::Message msg{};
    msg.type = proto::kHeartbeat;
    bool up = true;
    {
      std::lock_guard<std::mutex> lock(impl_->m);
      up = !impl_->link_lost;  // while the rx thread reconnects, nothing goes out
      if (up && !paused_ && impl_->have_command) {
        msg.type = proto::kSetpoint;
        impl_->tx_q = impl_->position;
        impl_->tx_qd = impl_->velocity;
        impl_->tx_qdd = impl_->acceleration;
        ++impl_->stats.setpoints_sent;
      }
    }
    if (msg.type == proto::kSetpoint) {
      // The feedforward of this reference, at the stream rate, outside the state lock.
      impl_->tx_ff.setZero();
      if (settings_.feedforward) {
        std::lock_guard<std::mutex> fl(impl_->ff_mutex);
        settings_.feedforward->compute(impl_->tx_q, impl_->tx_qd, impl_->tx_qdd, impl_->tx_ff);
      }
      for (int i = 0; i < dof(); ++i) {
        msg.body.setpoint.position[i] = to_urad(impl_->tx_q[i]);
        msg.body.setpoint.velocity[i] = to_urad(impl_->tx_qd[i]);
        msg.body.setpoint.feedforward[i] = to_feedforward(impl_->tx_ff[i]);
      }
    }
    if (up) send_frame(msg);
    // Late (the host was descheduled): go on from now, without a burst of the periods missed;
    // their frames would carry the same latest reference, back to back at the full line rate.
    const auto now = Clock::now();
    if (next < now) next = now;
    std::this_thread::sleep_until(next);
  }
}

std::optional<std::vector<std::uint8_t>> SerialDriver::command(std::uint8_t cmd, std::uint8_t joint,
                                                               const std::uint8_t* args) {
  proto::Command c{};
  c.command = cmd;
  c.joint = joint;
  if (args != nullptr) std::memcpy(c.args, args, 16);
  for (int attempt = 0; attempt < settings_.command_attempts; ++attempt) {
    proto::Message msg{};
    msg.type = proto::kCommand;
    msg.seq = impl_->seq++;
    msg.body.command = c;
    std::uint8_t frame[proto::kMaxFrame];
    const std::size_t n = proto::encode(msg, frame);
    std::unique_lock<std::mutex> lock(impl_->m);
    if (impl_->link_lost) {
      set_error("serial: link lost");
      return std::nullopt;
    }
    impl_->waiting_seq = msg.seq;
    impl_->acked = impl_->nacked = false;
    lock.unlock();
    const auto t0 = Clock::now();
    {
      std::lock_guard<std::mutex> wl(impl_->write_mutex);
      bool lost = false;
      {
        // A link reopened since the check above is not used before its HELLO matched.
        std::lock_guard<std::mutex> ml(impl_->m);
        lost = impl_->link_lost;
      }
      if (lost || !impl_->link || !impl_->link->write(frame, n)) {
        set_error(lost ? "serial: link lost" : "serial: the link is gone");
        return std::nullopt;
      }
    }
    lock.lock();
    ++impl_->stats.frames_sent;
    const bool done =
        impl_->cv.wait_for(lock, std::chrono::duration<double>(settings_.ack_timeout_s),
                           [&] { return impl_->acked || impl_->nacked || impl_->link_lost; });
    impl_->waiting_seq = -1;
    if (done && impl_->acked) {
      impl_->stats.ack_ms.push_back(
          std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      return std::vector<std::uint8_t>(impl_->ack_data, impl_->ack_data + 16);
    }
    if (done && impl_->nacked) {
      set_error("serial: command " + std::to_string(cmd) + " refused (NACK reason " +
                std::to_string(impl_->nack_reason) + ")");
      return std::nullopt;
    }
    if (impl_->link_lost) break;
  }
  set_error("serial: command " + std::to_string(cmd) + " not acknowledged after " +
            std::to_string(settings_.command_attempts) + " attempts");
  return std::nullopt;
}

void SerialDriver::on_configure() {
  if (!impl_->link) impl_->link = open_();
  running_ = true;
  rx_ = std::thread([this] { rx_loop(); });
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(settings_.connect_timeout_s));
  std::unique_lock<std::mutex> lock(impl_->m);
  while (!impl_->have_hello && Clock::now() < deadline && !impl_->link_lost) {
    lock.unlock();
    proto::Message msg{};
    msg.type = proto::kHelloRequest;
    send_frame(msg);
    lock.lock();
    impl_->cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return impl_->have_hello; });
  }
  if (!impl_->have_hello)
    throw Error("serial: no HELLO from " + (settings_.port.empty() ? "the link" : settings_.port) +
                " within " + std::to_string(settings_.connect_timeout_s) + " s");
  const proto::Hello h = impl_->hello;
  firmware_ = std::to_string(h.fw_major) + "." + std::to_string(h.fw_minor);
  if (h.protocol != proto::kProtocolVersion || h.joints != dof())
    throw Error("serial: firmware " + firmware_ + " speaks protocol " + std::to_string(h.protocol) +
                " with " + std::to_string(h.joints) + " joints; armkit speaks protocol " +
                std::to_string(proto::kProtocolVersion) + " with " + std::to_string(dof()));
}

void SerialDriver::on_activate() {
  {
    std::unique_lock<std::mutex> lock(impl_->m);
    impl_->cv.wait_for(lock, std::chrono::milliseconds(500), [&] { return impl_->have_state; });
    if (!impl_->have_state) throw Error("serial: no telemetry from the firmware");
    for (int i = 0; i < dof(); ++i) impl_->position[i] = 1e-6 * impl_->state.joints[i].position;
    impl_->velocity.setZero();
    impl_->acceleration.setZero();
    impl_->have_command = true;
  }
  if (tx_.joinable()) tx_.join();  // a previous activate() that failed
  streaming_ = true;
  tx_ = std::thread([this] { tx_loop(); });
  std::uint8_t control[16] = {settings_.device_control};
  std::uint8_t following[16] = {};
  if (settings_.following) proto::pack_following(following_args(*settings_.following), following);
  if ((settings_.following && !command(proto::kFollowingSet, 0xFF, following)) ||
      !command(proto::kSetControl, 0xFF, control) || !command(proto::kEnable, 0xFF)) {
    streaming_ = false;  // inactive again: activate() may be retried
    tx_.join();
    {
      std::lock_guard<std::mutex> lock(impl_->m);
      impl_->have_command = false;
    }
    throw Error(last_error());
  }
  impl_->started = impl_->next_tick = Clock::now();
}

void SerialDriver::on_deactivate() {
  command(proto::kDisable, 0xFF);
  streaming_ = false;
  running_ = false;
  if (tx_.joinable()) tx_.join();
  if (rx_.joinable()) rx_.join();
  running_ = true;
  rx_ = std::thread([this] { rx_loop(); });
}

bool SerialDriver::on_read(JointState& state) {
  std::lock_guard<std::mutex> lock(impl_->m);
  if (impl_->link_lost) {
    std::string why = "serial: link lost";
    if (!impl_->lost_reason.empty())
      why += " (" + impl_->lost_reason + ")";
    else if (settings_.reconnect)
      why += " (reconnecting" + (settings_.port.empty() ? "" : " to " + settings_.port) + ")";
    set_error(why);
    return false;
  }
  const double age = std::chrono::duration<double>(Clock::now() - impl_->state_time).count();
  if (!impl_->have_state || age > settings_.stale_after_s) {
    set_error("serial: telemetry stale (last STATE " + std::to_string(age * 1e3) + " ms ago)");
    return false;
  }
  if (impl_->state.faults & proto::kFaultBrownout) {
    char b[160];
    std::snprintf(b, sizeof b,
                  "serial: brown-out: servo supply at %.2f V (10 V rail) and %.2f V (6.8 V rail), "
                  "the firmware holds (fault 0x",
                  1e-3 * impl_->state.supply_mv[0], 1e-3 * impl_->state.supply_mv[1]);
    set_error(b + hex4(impl_->state.faults) + ")");
    return false;
  }
  if (impl_->state.faults & proto::kFaultFollowingWarning) impl_->stats.following_warning = true;
  if (impl_->state.mode == proto::kFault) {
    set_error("serial: firmware fault 0x" + hex4(impl_->state.faults) +
              fault_names(impl_->state.faults));
    return false;
  }
  state.time_s = 1e-3 * impl_->state.time_ms;
  state.age_s =
      std::max(0.0, seconds_of(Clock::now()) - impl_->device_clock.host_time(state.time_s));
  state.position.resize(dof());
  for (int i = 0; i < dof(); ++i) state.position[i] = 1e-6 * impl_->state.joints[i].position;
  return true;
}

bool SerialDriver::on_write(const JointCommand& command, double period_s) {
  {
    std::lock_guard<std::mutex> lock(impl_->m);
    if (impl_->link_lost) {
      set_error("serial: link lost");
      return false;
    }
    // The reference's velocity and acceleration from the commands (the host streams the
    // reference: its controller is open loop when the device runs the loop).
    const VecX& q = command.position;
    for (int i = 0; i < dof(); ++i) {
      const double v = (q[i] - impl_->position[i]) / period_s;
      impl_->acceleration[i] = (v - impl_->velocity[i]) / period_s;
      impl_->velocity[i] = v;
    }
    impl_->position = q;
  }
  if (settings_.real_time) {
    impl_->next_tick +=
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_s));
    std::this_thread::sleep_until(impl_->next_tick);
  }
  return true;
}

bool SerialDriver::on_set_gripper(bool closed, double mass_kg, const Vec3& p_tip_com) {
  std::uint8_t args[16];
  gripper_args(closed ? settings_.gripper_closed : settings_.gripper_open, settings_.gripper_speed,
               args);
  if (!command(proto::kGripper, 0xFF, args)) return false;
  if (settings_.feedforward) {
    std::lock_guard<std::mutex> fl(impl_->ff_mutex);
    settings_.feedforward->set_payload(closed ? mass_kg : 0.0, p_tip_com);
  }
  return true;
}

LinkStats SerialDriver::stats() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  LinkStats s = impl_->stats;
  const double span = std::chrono::duration<double>(impl_->last_state - impl_->first_state).count();
  if (span > 0) s.telemetry_hz = static_cast<double>(s.states_received - 1) / span;
  const double run = std::chrono::duration<double>(Clock::now() - impl_->started).count();
  if (run > 0 && impl_->started != Clock::time_point{})
    s.setpoint_hz = static_cast<double>(s.setpoints_sent) / run;
  s.device_rx_frames = impl_->state.rx_frames;
  s.device_rx_errors = impl_->state.rx_errors;
  s.loop_max_us = impl_->state.loop_max_us;
  s.loop_avg_us = impl_->state.loop_avg_us;
  s.faults = impl_->state.faults;
  s.mode = impl_->state.mode;
  s.control = impl_->state.control;
  s.gripper_opening = static_cast<double>(impl_->state.gripper) / proto::kGripperFull;
  s.supply_v[0] = 1e-3 * impl_->state.supply_mv[0];
  s.supply_v[1] = 1e-3 * impl_->state.supply_mv[1];
  return s;
}

std::uint16_t SerialDriver::last_pulse(int j) const {
  if (j < 0 || j >= dof()) throw InvalidArgument("SerialDriver::last_pulse: bad joint index");
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->state.joints[j].pulse;
}

DeviceStatus SerialDriver::device_status() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  return {impl_->state.mode, impl_->state.faults};
}

bool SerialDriver::connected() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->have_hello && !impl_->link_lost;
}

double SerialDriver::telemetry_age_s() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->have_state ? std::chrono::duration<double>(Clock::now() - impl_->state_time).count()
                           : INFINITY;
}

}  // namespace armkit
