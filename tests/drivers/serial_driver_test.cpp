// The serial driver against a scripted device on a pseudo-terminal pair.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "armkit/core/error.hpp"
#include "armkit/drivers/protocol.hpp"
#include "armkit/drivers/serial_driver.hpp"

namespace armkit {
namespace {

const std::vector<std::string> kJoints = {"j0", "j1", "j2", "j3", "j4", "j5"};

// A device that speaks the protocol on the master side of a pty.
struct FakeDevice {
  int master = -1, slave = -1;
  std::string path;
  std::atomic<bool> run{true}, send_state{true};
  std::atomic<int> setpoints{0}, commands{0};
  std::atomic<std::uint8_t> protocol{proto::kProtocolVersion};
  std::atomic<std::uint8_t> mode{proto::kDisabled};
  std::atomic<bool> nack_calsave{true}, nack_enable{false}, brownout{false};
  std::atomic<int> control{-1}, gripper_target{-1}, gripper_speed{-1};
  std::int32_t last_position[6] = {};
  std::atomic<int> last_feedforward[6] = {};
  std::mutex times_mutex;
  std::vector<std::chrono::steady_clock::time_point> setpoint_times;  // when each arrived
  std::thread thread;

  FakeDevice() {
    char name[128];
    if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) return;
    path = name;
    termios t{};
    ::tcgetattr(master, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(master, TCSANOW, &t);
    thread = std::thread([this] { loop(); });
  }
  ~FakeDevice() {
    run = false;
    if (thread.joinable()) thread.join();
    ::close(master);
    ::close(slave);
  }
  void send(proto::Message& m) {
    std::uint8_t f[proto::kMaxFrame];
    const std::size_t n = proto::encode(m, f);
    if (::write(master, f, n) < 0) return;
  }
  void loop() {
    proto::FrameDecoder dec;
    auto next_state = std::chrono::steady_clock::now();
    std::uint32_t t_ms = 0;
    ::fcntl(master, F_SETFL, O_NONBLOCK);
    while (run) {
      std::uint8_t buf[256];
      const ssize_t n = ::read(master, buf, sizeof buf);
      for (ssize_t i = 0; i < n; ++i) {
        proto::Message m{};
        if (dec.push(buf[i], m) != proto::FrameDecoder::kMessage) continue;
        proto::Message r{};
        if (m.type == proto::kHelloRequest) {
          r.type = proto::kHello;
          r.body.hello = {0, 1, protocol.load(), 6, 1000};
          send(r);
        } else if (m.type == proto::kSetpoint) {
          ++setpoints;
          {
            std::lock_guard<std::mutex> lock(times_mutex);
            setpoint_times.push_back(std::chrono::steady_clock::now());
          }
          for (int j = 0; j < 6; ++j) {
            last_position[j] = m.body.setpoint.position[j];
            last_feedforward[j] = m.body.setpoint.feedforward[j];
          }
        } else if (m.type == proto::kCommand) {
          ++commands;
          if ((m.body.command.command == proto::kCalSave && nack_calsave) ||
              (m.body.command.command == proto::kEnable && nack_enable)) {
            r.type = proto::kNack;
            r.body.nack = {m.seq, m.body.command.command, proto::kEepromFailure};
          } else {
            if (m.body.command.command == proto::kEnable) mode = proto::kEnabled;
            if (m.body.command.command == proto::kSetControl) control = m.body.command.args[0];
            if (m.body.command.command == proto::kGripper) {
              const proto::GripperCommand g = proto::unpack_gripper(m.body.command.args);
              gripper_target = g.target;
              gripper_speed = g.speed;
            }
            r.type = proto::kAck;
            r.body.ack.acked_seq = m.seq;
            r.body.ack.command = m.body.command.command;
          }
          send(r);
        }
      }
      if (send_state && std::chrono::steady_clock::now() >= next_state) {
        next_state += std::chrono::milliseconds(10);
        t_ms += 10;
        proto::Message s{};
        s.type = proto::kState;
        s.body.state.time_ms = t_ms;
        s.body.state.mode = mode;
        if (brownout) {
          s.body.state.faults = proto::kFaultBrownout;
          s.body.state.supply_mv[0] = 7600;
          s.body.state.supply_mv[1] = 6800;
        }
        for (int j = 0; j < 6; ++j) s.body.state.joints[j].position = 1000 * (j + 1);
        send(s);
      }
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  }
};

// The host's share of a device-side hybrid controller, for the test: ff = 1 mrad·(j + 1) plus
// 10 mrad per kg held, so that what arrives in SETPOINT shows both the joint and the payload.
struct FakeFeedforward final : DeviceFeedforward {
  std::atomic<double> mass{0.0};
  void set_payload(double mass_kg, const Vec3&) override { mass = mass_kg; }
  void compute(const VecX&, const VecX&, const VecX&, VecX& ff) override {
    for (int j = 0; j < 6; ++j) ff[j] = 1e-3 * (j + 1) + 1e-2 * mass.load();
  }
};

TEST(SerialDriver, DeviceControllerFeedforwardAndGripperGoOverTheLink) {
  FakeDevice dev;
  ASSERT_FALSE(dev.path.empty()) << "skipped: no pty";
  SerialDriverSettings s;
  s.port = dev.path;
  s.device_control = proto::kControlPid;
  auto ff = std::make_shared<FakeFeedforward>();
  s.feedforward = ff;
  SerialDriver dut(kJoints, s);
  dut.configure();
  dut.activate();
  EXPECT_EQ(dev.control.load(), proto::kControlPid) << "SET_CONTROL before ENABLE";
  JointCommand c;
  c.position = VecX::Constant(6, 0.1);
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(dut.write(c, 0.005));
  EXPECT_EQ(dev.last_feedforward[0].load(), 100) << "1 mrad in 10 µrad units";
  EXPECT_EQ(dev.last_feedforward[5].load(), 600);
  ASSERT_TRUE(dut.set_gripper(true, 0.5, Vec3(0, 0, 0.05))) << dut.last_error();
  EXPECT_EQ(dev.gripper_target.load(), 0) << "closed";
  EXPECT_EQ(dev.gripper_speed.load(), 50000) << "5 travels per second";
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(dut.write(c, 0.005));
  EXPECT_EQ(dev.last_feedforward[0].load(), 100 + 500) << "the payload is in the feedforward";
  ASSERT_TRUE(dut.set_gripper(false, 0.0, Vec3::Zero()));
  EXPECT_EQ(dev.gripper_target.load(), 10000) << "open";
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(dut.write(c, 0.005));
  EXPECT_EQ(dev.last_feedforward[0].load(), 100);
  dut.deactivate();
}

// A feedforward whose 20th computation stalls the transmit thread for 40 ms (the host descheduled).
struct StallingFeedforward final : DeviceFeedforward {
  std::atomic<int> calls{0};
  void set_payload(double, const Vec3&) override {}
  void compute(const VecX&, const VecX&, const VecX&, VecX& ff) override {
    if (++calls == 20) std::this_thread::sleep_for(std::chrono::milliseconds(40));
    ff.setZero();
  }
};

// After a stall the stream goes on at its rate: no burst of the stale frames it missed (latest
// wins, and a burst at the full line rate is more than the firmware's receiver keeps up with).
TEST(SerialDriver, AStalledStreamDoesNotCatchUpInABurst) {
  FakeDevice dev;
  ASSERT_FALSE(dev.path.empty()) << "skipped: no pty";
  SerialDriverSettings s;
  s.port = dev.path;
  s.real_time = false;
  auto ff = std::make_shared<StallingFeedforward>();
  s.feedforward = ff;
  SerialDriver dut(kJoints, s);
  dut.configure();
  dut.activate();
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  dut.deactivate();
  std::lock_guard<std::mutex> lock(dev.times_mutex);
  ASSERT_GT(dev.setpoint_times.size(), 40u);
  // The most SETPOINTs read within any 2 ms: one every 5 ms at 200 Hz, a few when the fake
  // device's own thread was late on a loaded machine; the catch-up sent 8 at once.
  std::size_t most = 0;
  for (std::size_t i = 0; i < dev.setpoint_times.size(); ++i) {
    std::size_t k = i;
    while (k < dev.setpoint_times.size() &&
           dev.setpoint_times[k] - dev.setpoint_times[i] < std::chrono::milliseconds(2))
      ++k;
    most = std::max(most, k - i);
  }
  EXPECT_LE(most, 4u);
}

TEST(SerialDriver, BrownOutStopsTheExecutionWithItsReason) {
  FakeDevice dev;
  ASSERT_FALSE(dev.path.empty()) << "skipped: no pty";
  SerialDriverSettings s;
  s.port = dev.path;
  SerialDriver dut(kJoints, s);
  dut.configure();
  dut.activate();
  JointState js;
  ASSERT_TRUE(dut.read(js)) << dut.last_error();
  dev.brownout = true;
  bool failed = false;
  for (int k = 0; k < 100 && !failed; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    failed = !dut.read(js);
  }
  ASSERT_TRUE(failed);
  EXPECT_NE(dut.last_error().find("brown-out"), std::string::npos) << dut.last_error();
  EXPECT_NE(dut.last_error().find("7.60 V"), std::string::npos) << dut.last_error();
  EXPECT_EQ(dut.stats().faults & proto::kFaultBrownout, proto::kFaultBrownout);
}

TEST(SerialDriver, HandshakeStreamsAndCommands) {
  FakeDevice dev;
  ASSERT_FALSE(dev.path.empty()) << "skipped: no pty";
  SerialDriverSettings s;
  s.port = dev.path;
  SerialDriver dut(kJoints, s);
  dut.configure();
  EXPECT_EQ(dut.firmware_version(), "0.1");
  dut.activate();
  JointState js;
  ASSERT_TRUE(dut.read(js)) << dut.last_error();
  EXPECT_NEAR(js.position[2], 3000e-6, 1e-12);
  JointCommand c;
  c.position = VecX::Constant(6, 0.25);
  double age_max = 0.0, age_sum = 0.0;
  for (int k = 0; k < 100; ++k) {  // 0.5 s in real time
    ASSERT_TRUE(dut.write(c, 0.005));
    ASSERT_TRUE(dut.read(js)) << dut.last_error();
    age_max = std::max(age_max, js.age_s);
    age_sum += js.age_s;
  }
  // STATE every 10 ms: a reading is 0 to 10 ms old when read, plus the link's jitter.
  EXPECT_GT(age_sum / 100, 0.001);
  EXPECT_LT(age_max, 0.1);
  EXPECT_EQ(dev.last_position[0], 250000);
  const LinkStats st = dut.stats();
  EXPECT_GT(st.setpoint_hz, 150.0);
  EXPECT_GT(st.telemetry_hz, 80.0);
  EXPECT_FALSE(st.ack_ms.empty());  // ENABLE
  EXPECT_FALSE(dut.command(proto::kCalSave, 0xFF).has_value());
  EXPECT_NE(dut.last_error().find("NACK"), std::string::npos);
  dev.send_state = false;  // telemetry stops: the driver must notice within its stale time
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_FALSE(dut.read(js));
  EXPECT_NE(dut.last_error().find("stale"), std::string::npos);
}

// A pulled cable: the first device goes away mid-stream, another one appears. The driver
// reports the loss at once, stops streaming, reopens the port on its own, redoes HELLO, and
// after deactivate()/activate() streams to the new device. A device that answers HELLO with
// another protocol is refused, and the reason is in the error.
TEST(SerialDriver, ReconnectsAfterTheLinkIsLost) {
  auto first = std::make_unique<FakeDevice>();
  ASSERT_FALSE(first->path.empty()) << "skipped: no pty";
  auto path_mutex = std::make_shared<std::mutex>();
  auto path = std::make_shared<std::string>(first->path);
  SerialDriverSettings s;
  s.port = first->path;
  s.reconnect_interval_s = 0.05;
  std::atomic<int> opened{0};
  SerialDriver dut(kJoints, s, [&, path, path_mutex]() -> std::unique_ptr<Transport> {
    std::lock_guard<std::mutex> lock(*path_mutex);
    ++opened;
    return std::make_unique<SerialPort>(*path, 1000000);
  });
  dut.configure();
  dut.activate();
  JointState js;
  ASSERT_TRUE(dut.read(js)) << dut.last_error();
  EXPECT_TRUE(dut.connected());

  FakeDevice second;
  second.protocol = 9;  // at first the new device speaks another protocol
  {
    std::lock_guard<std::mutex> lock(*path_mutex);
    *path = second.path;
  }
  first.reset();  // cable pulled
  auto wait_for = [](auto done) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    while (!done() && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return done();
  };
  ASSERT_TRUE(wait_for([&] { return dut.stats().links_lost == 1; }));
  EXPECT_FALSE(dut.read(js));
  EXPECT_NE(dut.last_error().find("link lost"), std::string::npos) << dut.last_error();
  ASSERT_TRUE(wait_for([&] {
    return !dut.read(js) && dut.last_error().find("protocol 9") != std::string::npos;
  })) << dut.last_error();
  EXPECT_FALSE(dut.connected());
  EXPECT_EQ(second.setpoints.load(), 0);  // nothing is streamed to a refused device

  second.protocol = proto::kProtocolVersion;  // the right firmware answers the next HELLO
  ASSERT_TRUE(wait_for([&] { return dut.connected(); })) << dut.last_error();
  EXPECT_EQ(dut.stats().reconnects, 1u);
  EXPECT_GE(opened.load(), 2);
  EXPECT_EQ(second.setpoints.load(), 0);  // not before the host activates again
  dut.deactivate();
  dut.activate();
  ASSERT_TRUE(dut.read(js)) << dut.last_error();
  JointCommand c;
  c.position = VecX::Constant(6, -0.5);
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(dut.write(c, 0.005));
  EXPECT_GT(second.setpoints.load(), 0);
  EXPECT_EQ(second.last_position[3], -500000);
}

// A refused ENABLE leaves the driver inactive with its stream stopped, so that activate() can
// simply be tried again (e.g. once the arm is back within its limits).
TEST(SerialDriver, ActivateCanBeRetriedAfterARefusedEnable) {
  FakeDevice dev;
  ASSERT_FALSE(dev.path.empty()) << "skipped: no pty";
  dev.nack_enable = true;
  SerialDriverSettings s;
  s.port = dev.path;
  SerialDriver dut(kJoints, s);
  dut.configure();
  EXPECT_THROW(dut.activate(), Error);
  EXPECT_EQ(dut.state(), HardwareState::kInactive);
  const int before = dev.setpoints.load();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(dev.setpoints.load(), before);  // no stream while inactive
  dev.nack_enable = false;
  dut.activate();
  JointState js;
  EXPECT_TRUE(dut.read(js)) << dut.last_error();
}

TEST(SerialDriver, RefusesAnotherProtocolAndMissingPorts) {
  FakeDevice dev;
  ASSERT_FALSE(dev.path.empty()) << "skipped: no pty";
  dev.protocol = 9;
  SerialDriverSettings s;
  s.port = dev.path;
  SerialDriver dut(kJoints, s);
  try {
    dut.configure();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("protocol 9"), std::string::npos) << e.what();
  }
  SerialDriverSettings bad;
  bad.port = "/nonexistent/ttyACM9";
  SerialDriver nope(kJoints, bad);
  try {
    nope.configure();
    FAIL();
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("ttyACM9"), std::string::npos);
  }
  EXPECT_THROW(SerialDriver({"a", "b"}, s), InvalidArgument);
  s.baud = 12345;
  SerialDriver odd(kJoints, s);
  EXPECT_THROW(odd.configure(), InvalidArgument);
}

}  // namespace
}  // namespace armkit
