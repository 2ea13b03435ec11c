// Hardware in the loop (labels: firmware, hil): the simavr harness against a test program that
// programs known timer values, echoes UART bytes and reports ADC counts and the e-stop pin
// (tests/hil/test_firmware/hil_test_fw.c), and against the real firmware when its ELF is built.

#include <fcntl.h>
#include <gtest/gtest.h>

#include <termios.h>
#include <unistd.h>
#include <cstring>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

#include "armkit/core/error.hpp"
#include "armkit/drivers/device_calibration.hpp"
#include "armkit/drivers/protocol.hpp"
#include "armkit/drivers/serial_driver.hpp"
#include "armkit/hil/avr_hil.hpp"
#include "armkit/kinematics/chain.hpp"
#include "armkit/model/load.hpp"
#include "armkit/sim/sim_arm.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kTick = 0.5e-6;  // Timer4/5 at /8 on 16 MHz (s)

// The simulated arm's ground truth now (of a SimArm or a HilRig).
template <class WithTruth>
TruthState truth_of(const WithTruth& x) {
  TruthState t;
  EXPECT_TRUE(x.truth(t));
  return t;
}

struct Mega6 {
  RobotModelPtr model = load_robot(test::source_dir() / "robots/mega6/mega6.urdf");
  ServoTable servos = load_servo_table(test::source_dir() / "robots/mega6/servos.yaml");
  std::vector<std::string> joints =
      KinematicChain::extract(model, "base_link", "tool0")->variable_names();
};

const Mega6& mega6() {
  static const Mega6 m;
  return m;
}

std::unique_ptr<SimArm> make_arm(bool pot_noise = false) {
  const auto& m = mega6();
  SimSettings s;
  s.pot_noise = pot_noise;
  auto arm = std::make_unique<SimArm>(m.model, m.servos, m.joints, "tool0", s);
  arm->configure();
  arm->activate();
  return arm;
}

// The test firmware's ELF, or skip.
#define REQUIRE_TEST_FW()                              \
  const std::filesystem::path fw = ARMKIT_HIL_TEST_FW; \
  if (!std::filesystem::exists(fw)) GTEST_SKIP() << "skipped: " << fw << " not built (avr-gcc)"

// Sends `bytes` and runs until `n` bytes came back or `timeout_s` of MCU time passed.
std::vector<std::uint8_t> transact(HilRig& rig, const std::vector<std::uint8_t>& bytes,
                                   std::size_t n, double timeout_s = 0.05) {
  rig.send(bytes);
  std::vector<std::uint8_t> got;
  for (double t = 0; t < timeout_s && got.size() < n; t += 1e-4) {
    EXPECT_TRUE(rig.run_for(1e-4));
    rig.receive(got);
  }
  return got;
}

std::uint16_t initial_ocr(int k) {
  return static_cast<std::uint16_t>(3000 + 200 * k);
}

TEST(HilRig, PulseWidthsAreTheProgrammedOcrValues) {
  REQUIRE_TEST_FW();
  auto arm = make_arm();
  HilRig dut(fw, *arm);
  ASSERT_TRUE(dut.run_for(0.005));
  const auto r = dut.pulses();
  for (int k = 0; k < 6; ++k) {
    EXPECT_TRUE(r.attached[static_cast<std::size_t>(k)]) << k;
    // Fast PWM, non-inverting: high for OCR + 1 timer ticks.
    EXPECT_DOUBLE_EQ(r.pulse_s[k], (initial_ocr(k) + 1) * kTick) << k;
  }
  EXPECT_DOUBLE_EQ(r.frame_period_timer4_s, 0.020);
  EXPECT_DOUBLE_EQ(r.frame_period_timer5_s, 0.020);
  // ...and they are what the servos are sent.
  const VecX sent = arm->commanded_pulses();
  for (int k = 0; k < 6; ++k) EXPECT_DOUBLE_EQ(sent[k], r.pulse_s[k]) << k;

  // A new OCR value over the UART.
  const std::uint16_t ocr = 3456;
  const auto reply = transact(dut, {0x82, ocr & 0xFF, ocr >> 8}, 1);
  ASSERT_EQ(reply.size(), 1u);
  EXPECT_EQ(reply[0], 0x82);
  ASSERT_TRUE(dut.run_for(0.002));
  EXPECT_DOUBLE_EQ(dut.pulses().pulse_s[2], (ocr + 1) * kTick);
  EXPECT_DOUBLE_EQ(arm->commanded_pulses()[2], (ocr + 1) * kTick);
  EXPECT_DOUBLE_EQ(dut.read_pulses_now().pulse_s[5], (initial_ocr(5) + 1) * kTick);
}

TEST(HilRig, DetachedOutputSendsNoPulseAndTheServoHolds) {
  REQUIRE_TEST_FW();
  auto arm = make_arm();
  HilRig dut(fw, *arm);
  ASSERT_TRUE(dut.run_for(0.005));
  ASSERT_EQ(transact(dut, {0x8C}, 1), std::vector<std::uint8_t>{0x8C});  // detach channel 4
  ASSERT_EQ(transact(dut, {0x84, 0x10, 0x0E}, 1), std::vector<std::uint8_t>{0x84});  // 3600
  ASSERT_TRUE(dut.run_for(0.003));
  const auto r = dut.pulses();
  EXPECT_FALSE(r.attached[4]);
  EXPECT_EQ(r.pulse_s[4], 0.0);
  EXPECT_DOUBLE_EQ(arm->commanded_pulses()[4], (initial_ocr(4) + 1) * kTick);  // the last one
  ASSERT_EQ(transact(dut, {0xAC}, 1), std::vector<std::uint8_t>{0xAC});        // attach again
  ASSERT_TRUE(dut.run_for(0.003));
  EXPECT_TRUE(dut.pulses().attached[4]);
  EXPECT_DOUBLE_EQ(arm->commanded_pulses()[4], 3601 * kTick);
}

TEST(HilRig, TheArmFollowsTheFirmwaresPulses) {
  REQUIRE_TEST_FW();
  auto arm = make_arm();
  HilRig dut(fw, *arm);
  const auto& cal = arm->units()[0].calibration;
  // Base yaw (no gravity load) to +20°: OCR = ticks − 1.
  const auto ticks = static_cast<int>(std::lround(cal.pulse(20 * kDeg) / kTick));
  const auto ocr = static_cast<std::uint16_t>(ticks - 1);
  ASSERT_TRUE(dut.run_for(0.002));
  ASSERT_EQ(
      transact(dut,
               {0x80, static_cast<std::uint8_t>(ocr & 0xFF), static_cast<std::uint8_t>(ocr >> 8)},
               1)
          .size(),
      1u);
  ASSERT_TRUE(dut.run_for(1.5));
  const auto& u = arm->units()[0];
  EXPECT_NEAR(truth_of(dut).position[0], cal.angle_from_pulse(ticks * kTick),
              0.5 * u.deadband + 0.5 * u.backlash + 0.2 * kDeg);
  EXPECT_NEAR(arm->time(), 1.5 + 0.002 + 0.0005, 0.003);
}

TEST(HilRig, InjectedPotVoltageComesBackAsTheAdcCount) {
  REQUIRE_TEST_FW();
  auto arm = make_arm();
  HilRig dut(fw, *arm);
  ASSERT_TRUE(dut.run_for(0.002));
  auto adc = [&](int k) {
    const auto r = transact(dut, {static_cast<std::uint8_t>(0x90 | k)}, 2);
    EXPECT_EQ(r.size(), 2u);
    return r.size() == 2 ? r[0] | (r[1] << 8) : -1;
  };
  const double volts[] = {0.0, 0.004, 1.234, 2.5, 3.3, 4.99, 5.0};
  for (int k = 0; k < 6; ++k) {
    for (double v : volts) {
      dut.force_pot(k, v);
      ASSERT_TRUE(dut.run_for(0.0011));  // one exchange injects it
      EXPECT_NEAR(adc(k), ideal_adc_count(v, 5.0), 1) << "ADC" << k << " at " << v << " V";
    }
    dut.release_pot(k);
  }
  // The arm's own pot: noise off, the arm at rest near q = 0 while the test pulses move it
  // slowly; the count read back matches the voltage injected in the same millisecond (±1).
  for (int k = 0; k < 6; ++k) {
    ASSERT_TRUE(dut.run_for(0.0011));
    const int expected = ideal_adc_count(dut.injected_pot_voltages()[k], 5.0);
    EXPECT_NEAR(adc(k), expected, 1 + 0) << "ADC" << k;
  }
  EXPECT_THROW(dut.force_pot(6, 1.0), InvalidArgument);
  EXPECT_THROW(dut.force_pot(0, 5.5), InvalidArgument);
}

TEST(HilRig, FrozenPotHoldsItsVoltageWhileTheJointMoves) {
  REQUIRE_TEST_FW();
  auto arm = make_arm(true);  // with noise: a frozen pot does not even flicker
  HilRig dut(fw, *arm);
  ASSERT_TRUE(dut.run_for(0.002));
  dut.freeze_pot(0, true);
  const double held = dut.injected_pot_voltages()[0];
  const double q0 = truth_of(dut).position[0];
  const auto ticks =
      static_cast<int>(std::lround(arm->units()[0].calibration.pulse(30 * kDeg) / kTick));
  const auto ocr = static_cast<std::uint16_t>(ticks - 1);
  transact(dut, {0x80, static_cast<std::uint8_t>(ocr & 0xFF), static_cast<std::uint8_t>(ocr >> 8)},
           1);
  ASSERT_TRUE(dut.run_for(0.5));
  EXPECT_EQ(dut.injected_pot_voltages()[0], held);
  EXPECT_GT(std::abs(truth_of(dut).position[0] - q0), 10 * kDeg);
  dut.freeze_pot(0, false);
  ASSERT_TRUE(dut.run_for(0.002));
  EXPECT_NE(dut.injected_pot_voltages()[0], held);
}

TEST(HilRig, StalledJointIgnoresNewPulses) {
  REQUIRE_TEST_FW();
  auto arm = make_arm();
  HilRig dut(fw, *arm);
  ASSERT_TRUE(dut.run_for(0.003));
  dut.stall_joint(3, true);
  ASSERT_EQ(transact(dut, {0x83, 0xA0, 0x0F}, 1).size(), 1u);  // OCR 4000
  ASSERT_TRUE(dut.run_for(0.003));
  EXPECT_DOUBLE_EQ(dut.pulses().pulse_s[3], 4001 * kTick);                     // on the pin
  EXPECT_DOUBLE_EQ(arm->commanded_pulses()[3], (initial_ocr(3) + 1) * kTick);  // not at the servo
  dut.stall_joint(3, false);
  ASSERT_TRUE(dut.run_for(0.002));
  EXPECT_DOUBLE_EQ(arm->commanded_pulses()[3], 4001 * kTick);
}

TEST(HilRig, UartEchoIsPacedAtTheByteTime) {
  REQUIRE_TEST_FW();
  auto arm = make_arm();
  HilRig dut(fw, *arm);
  ASSERT_TRUE(dut.run_for(0.002));
  std::vector<std::uint8_t> bytes(100);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i);
  const auto before = dut.stats().bytes_to_device;
  dut.send(bytes);
  EXPECT_EQ(dut.pending_to_device(), 100u);
  ASSERT_TRUE(dut.run_for(0.0005));  // 50 byte times at 1 Mbaud
  const auto delivered = dut.stats().bytes_to_device - before;
  EXPECT_GE(delivered, 49u);
  EXPECT_LE(delivered, 51u);
  std::vector<std::uint8_t> echo;
  dut.receive(echo);
  EXPECT_LE(echo.size(), delivered);
  ASSERT_TRUE(dut.run_for(0.002));
  dut.receive(echo);
  EXPECT_EQ(echo, bytes);
  EXPECT_EQ(dut.pending_to_device(), 0u);
  EXPECT_EQ(dut.stats().rx_fifo_full_waits, 0u);
  // The firmware's own count: 100 bytes echoed + this command.
  const auto n = transact(dut, {0xB0}, 2);
  ASSERT_EQ(n.size(), 2u);
  EXPECT_EQ(n[0] | (n[1] << 8), 101);
}

TEST(HilRig, EstopPinLevelReachesTheFirmware) {
  REQUIRE_TEST_FW();
  auto arm = make_arm();
  HilRig dut(fw, *arm);
  ASSERT_TRUE(dut.run_for(0.002));
  auto pe4 = [&] {
    const auto r = transact(dut, {0xA0}, 1);
    EXPECT_EQ(r.size(), 1u);
    return r.empty() ? -1 : (r[0] >> 4) & 1;
  };
  EXPECT_EQ(pe4(), 0);  // released: the normally-closed contacts hold it low
  dut.set_estop(true);
  EXPECT_EQ(pe4(), 1);  // pressed (or cut): the pull-up reads high
  dut.set_estop(false);
  EXPECT_EQ(pe4(), 0);
}

// Raw echo of `n` bytes through link faults; returns what came back.
std::vector<std::uint8_t> faulty_echo(const std::filesystem::path& fw, const LinkFaults& f,
                                      const std::vector<std::uint8_t>& bytes, HilStats* stats) {
  auto arm = make_arm();
  HilRig dut(fw, *arm);
  EXPECT_TRUE(dut.run_for(0.002));
  dut.send({0xC0});  // raw echo mode
  EXPECT_TRUE(dut.run_for(0.001));
  dut.set_link_faults(f);
  std::vector<std::uint8_t> got;
  dut.send(bytes);
  for (int i = 0; i < 400 && (dut.pending_to_device() > 0 || i < 5); ++i) {
    EXPECT_TRUE(dut.run_for(0.001));
    dut.receive(got);
  }
  EXPECT_TRUE(dut.run_for(0.002));
  dut.receive(got);
  *stats = dut.stats();
  return got;
}

TEST(HilRig, LinkFaultHooksCorruptDropAndDuplicateWithTheirProbabilities) {
  REQUIRE_TEST_FW();
  const std::size_t n = 3000;
  std::vector<std::uint8_t> bytes(n);
  for (std::size_t i = 0; i < n; ++i) bytes[i] = static_cast<std::uint8_t>((i * 37) & 0xFF);
  // Binomial(n, p) within 4.5 σ.
  auto near_np = [&](std::uint64_t k, double p) {
    const double mean = n * p, sd = std::sqrt(n * p * (1 - p));
    EXPECT_NEAR(static_cast<double>(k), mean, 4.5 * sd) << "p = " << p;
  };

  HilStats s;
  LinkFaults corrupt;
  corrupt.corrupt_probability = 0.1;
  corrupt.seed = 7;
  auto got = faulty_echo(fw, corrupt, bytes, &s);
  ASSERT_EQ(got.size(), n);
  std::uint64_t differing = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int x = got[i] ^ bytes[i];
    if (x) {
      ++differing;
      EXPECT_EQ(x & (x - 1), 0) << "one flipped bit at " << i;
    }
  }
  EXPECT_EQ(differing, s.bytes_corrupted);
  near_np(s.bytes_corrupted, 0.1);
  EXPECT_EQ(s.bytes_dropped + s.bytes_duplicated, 0u);
  // simavr's UART takes 11 µs a byte (it counts a parity bit): a long burst at 10 µs fills its
  // 64-byte FIFO and the feeder waits, as a host with flow control would.
  std::printf("corrupted %llu of %zu; FIFO-full waits %llu\n",
              static_cast<unsigned long long>(s.bytes_corrupted), n,
              static_cast<unsigned long long>(s.rx_fifo_full_waits));

  LinkFaults drop;
  drop.drop_probability = 0.05;
  got = faulty_echo(fw, drop, bytes, &s);
  EXPECT_EQ(got.size() + s.bytes_dropped, n);
  near_np(s.bytes_dropped, 0.05);
  // What arrives is the sent stream with bytes missing.
  std::size_t j = 0;
  for (std::size_t i = 0; i < n && j < got.size(); ++i)
    if (bytes[i] == got[j]) ++j;
  EXPECT_EQ(j, got.size());

  LinkFaults dup;
  dup.duplicate_probability = 0.02;
  got = faulty_echo(fw, dup, bytes, &s);
  EXPECT_EQ(got.size(), n + s.bytes_duplicated);
  near_np(s.bytes_duplicated, 0.02);

  // The same seed, the same faults.
  LinkFaults all;
  all.corrupt_probability = all.drop_probability = all.duplicate_probability = 0.03;
  all.seed = 99;
  HilStats s1, s2;
  const auto a = faulty_echo(fw, all, bytes, &s1);
  const auto b = faulty_echo(fw, all, bytes, &s2);
  EXPECT_EQ(a, b);
  EXPECT_EQ(s1.bytes_corrupted, s2.bytes_corrupted);
  EXPECT_EQ(s1.bytes_dropped, s2.bytes_dropped);
  EXPECT_EQ(s1.bytes_duplicated, s2.bytes_duplicated);

  auto arm = make_arm();
  HilRig dut(fw, *arm);
  LinkFaults bad;
  bad.drop_probability = 1.5;
  EXPECT_THROW(dut.set_link_faults(bad), InvalidArgument);
}

TEST(HilRig, WatchdogResetRestartsTheFirmware) {
  REQUIRE_TEST_FW();
  auto arm = make_arm();
  HilRig dut(fw, *arm);
  ASSERT_TRUE(dut.run_for(0.002));
  ASSERT_EQ(transact(dut, {0xD0}, 1), std::vector<std::uint8_t>{0xD0});
  ASSERT_TRUE(dut.run_for(0.05));  // 15 ms watchdog
  const auto s = dut.stats();
  EXPECT_EQ(s.mcu_resets, 1u);
  EXPECT_GT(s.mcu_time_s, 0.05);
  const auto cause = transact(dut, {0xA1}, 1);
  ASSERT_EQ(cause.size(), 1u);
  EXPECT_TRUE(cause[0] & 0x08) << "WDRF";
  EXPECT_EQ(transact(dut, {0xA0}, 1).at(0) >> 4 & 1, 0);  // e-stop released (low) after the reset
  ASSERT_TRUE(dut.run_for(0.01));
  EXPECT_TRUE(dut.pulses().attached[0]);  // the program set its timers up again
  EXPECT_GE(dut.stats().exchanges, s.exchanges + 10);
  EXPECT_EQ(dut.stats().exchanges, static_cast<std::uint64_t>(dut.stats().mcu_time_s * 1000));
}

TEST(HilRig, StatisticsReportMcuAndWallTime) {
  REQUIRE_TEST_FW();
  auto arm = make_arm();
  HilRig dut(fw, *arm);
  ASSERT_TRUE(dut.run_for(0.25));
  const auto s = dut.stats();
  EXPECT_NEAR(s.mcu_time_s, 0.25, 1e-5);
  EXPECT_NEAR(static_cast<double>(s.cycles), 0.25 * 16e6, 200);
  EXPECT_EQ(s.exchanges, 250u);
  EXPECT_GT(s.wall_time_s, 0.0);
  EXPECT_NEAR(s.speed_factor, s.mcu_time_s / s.wall_time_s, 1e-9);
  EXPECT_TRUE(s.cpu_running);
  EXPECT_TRUE(s.arm_ok);
  std::printf("lockstep: %.3f s MCU in %.3f s wall: %.2fx real time (cpu %s)\n", s.mcu_time_s,
              s.wall_time_s, s.speed_factor, s.cpu_state.c_str());
}

TEST(HilRig, BadInputIsReported) {
  auto arm = make_arm();
  try {
    HilRig dut("/nonexistent/fw.elf", *arm);
    FAIL() << "no throw";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/fw.elf"), std::string::npos) << e.what();
  }
  REQUIRE_TEST_FW();
  HilRig dut(fw, *arm);
  EXPECT_THROW(dut.run_for(-1.0), InvalidArgument);
  EXPECT_THROW(dut.run_for(NAN), InvalidArgument);
  EXPECT_THROW(dut.stall_joint(-1, true), InvalidArgument);
  EXPECT_THROW(dut.set_external_torque(VecX::Zero(3)), InvalidArgument);
  const auto& m = mega6();
  SimArm inactive(m.model, m.servos, m.joints, "tool0");
  try {
    HilRig r(fw, inactive);
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("activated"), std::string::npos) << e.what();
  }
}

TEST(HilRig, RealTimeModeTalksOverAPty) {
  REQUIRE_TEST_FW();
  auto arm = make_arm();
  HilRig dut(fw, *arm);
  ASSERT_TRUE(dut.run_for(0.002));
  const std::string path = dut.start_realtime();
  ASSERT_TRUE(dut.realtime());
  EXPECT_EQ(path.rfind("/dev/", 0), 0u) << path;
  EXPECT_THROW(dut.run_for(0.001), InvalidArgument);
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(fd, 0) << path;
  termios tio{};
  ASSERT_EQ(::tcgetattr(fd, &tio), 0);
  ::cfmakeraw(&tio);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 1;  // 0.1 s read timeout
  ASSERT_EQ(::tcsetattr(fd, TCSANOW, &tio), 0);
  const auto t0 = std::chrono::steady_clock::now();
  const double mcu0 = dut.stats().mcu_time_s;
  const std::string msg = "hello, pty";
  ASSERT_EQ(::write(fd, msg.data(), msg.size()), static_cast<ssize_t>(msg.size()));
  std::string echo;
  char buf[64];
  while (echo.size() < msg.size() &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3)) {
    const ssize_t r = ::read(fd, buf, sizeof buf);
    if (r > 0) echo.append(buf, static_cast<std::size_t>(r));
  }
  EXPECT_EQ(echo, msg);
  // The emulation follows the wall clock: MCU time advanced by about the wall time.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double mcu = dut.stats().mcu_time_s - mcu0;
  EXPECT_NEAR(mcu, wall, 0.05 + 0.1 * wall);
  // The in-process queues work alongside.
  std::vector<std::uint8_t> got;
  dut.receive(got);  // the pty echo above went here too
  got.clear();
  dut.send({0x41});
  for (int i = 0; i < 100 && got.empty(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    dut.receive(got);
  }
  EXPECT_EQ(got, std::vector<std::uint8_t>{0x41});
  dut.stop_realtime();
  EXPECT_FALSE(dut.realtime());
  ::close(fd);
  const auto s = dut.stats();
  std::printf("real time: %.3f s MCU, %.3f s busy wall (the emulator alone: %.2fx)\n", s.mcu_time_s,
              s.wall_time_s, s.speed_factor);
}

// --- The real firmware (firmware/, built into the build tree) ---

#define REQUIRE_REAL_FW()                                \
  const std::filesystem::path elf = ARMKIT_FIRMWARE_ELF; \
  if (!std::filesystem::exists(elf))                     \
  GTEST_SKIP() << "skipped: " << elf << " not built (cmake --build build --target firmware)"

// Runs until a message of `type` arrives (others, e.g. the 100 Hz STATE stream, are counted in
// `seen`) or `timeout_s` of MCU time passed.
bool await_message(HilRig& rig, proto::FrameDecoder& dec, std::uint8_t type, proto::Message& out,
                   double timeout_s, int* seen = nullptr) {
  std::vector<std::uint8_t> bytes;
  for (double t = 0; t < timeout_s; t += 1e-3) {
    if (!rig.run_for(1e-3)) return false;
    bytes.clear();
    rig.receive(bytes);
    for (std::uint8_t b : bytes) {
      proto::Message m;
      if (dec.push(b, m) != proto::FrameDecoder::kMessage) continue;
      if (m.type == type) {
        out = m;
        return true;
      }
      if (seen) ++*seen;
    }
  }
  return false;
}

TEST(HilRealFirmware, HelloRequestIsAnsweredWithHello) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  ASSERT_TRUE(dut.run_for(0.02));  // boot
  proto::Message req{};
  req.type = proto::kHelloRequest;
  req.seq = 1;
  std::uint8_t frame[proto::kMaxFrame];
  const std::size_t n = proto::encode(req, frame);
  ASSERT_GT(n, 0u);
  dut.send(frame, n);
  proto::FrameDecoder dec;
  proto::Message hello{};
  int other = 0;
  ASSERT_TRUE(await_message(dut, dec, proto::kHello, hello, 0.2, &other))
      << "no HELLO; " << dut.stats().bytes_from_device << " bytes from the device, " << dec.errors()
      << " bad frames, cpu " << dut.stats().cpu_state;
  EXPECT_EQ(hello.body.hello.protocol, proto::kProtocolVersion);
  EXPECT_EQ(hello.body.hello.joints, proto::kJoints);
  EXPECT_EQ(hello.body.hello.loop_hz, 1000);
  EXPECT_EQ(dec.errors(), 0u);
  const auto s = dut.stats();
  EXPECT_TRUE(s.cpu_running);
  std::printf(
      "real firmware: HELLO v%d.%d (protocol %d, %d joints, %d Hz) after %.1f ms MCU, "
      "%d other frames; %.2fx real time\n",
      hello.body.hello.fw_major, hello.body.hello.fw_minor, hello.body.hello.protocol,
      hello.body.hello.joints, hello.body.hello.loop_hz, s.mcu_time_s * 1e3, other, s.speed_factor);
}

TEST(HilRealFirmware, StreamsStateAt100HzDetachedWhileDisabledAndLatchesTheEstop) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  ASSERT_TRUE(dut.run_for(0.02));
  proto::FrameDecoder dec;
  std::vector<proto::State> states;
  std::vector<std::uint8_t> bytes;
  auto collect = [&](double seconds) {
    for (double t = 0; t < seconds; t += 1e-3) {
      ASSERT_TRUE(dut.run_for(1e-3));
      bytes.clear();
      dut.receive(bytes);
      for (std::uint8_t b : bytes) {
        proto::Message m;
        if (dec.push(b, m) == proto::FrameDecoder::kMessage && m.type == proto::kState)
          states.push_back(m.body.state);
      }
    }
  };
  collect(0.5);
  EXPECT_NEAR(static_cast<double>(states.size()), 50.0, 2.0);  // 100 Hz
  ASSERT_FALSE(states.empty());
  EXPECT_EQ(states.back().mode, proto::kDisabled);
  EXPECT_EQ(states.back().faults & proto::kFaultEstop, 0);
  for (int k = 0; k < 6; ++k)  // disabled: the servo outputs are detached
    EXPECT_FALSE(dut.pulses().attached[static_cast<std::size_t>(k)]) << k;
  std::printf("STATE: t = %u ms, mode %d, faults 0x%02x, loop max %u us avg %u us\n",
              states.back().time_ms, states.back().mode, states.back().faults,
              states.back().loop_max_us, states.back().loop_avg_us);

  dut.set_estop(true);
  states.clear();
  collect(0.03);
  ASSERT_FALSE(states.empty());
  EXPECT_NE(states.back().faults & proto::kFaultEstop, 0) << "e-stop fault latched";
  dut.set_estop(false);
  states.clear();
  collect(0.03);
  ASSERT_FALSE(states.empty());
  EXPECT_NE(states.back().faults & proto::kFaultEstop, 0) << "latched until CLEAR_FAULT";
}

// A host for the firmware tests below: frames out, STATE and ACK/NACK in, on the MCU clock.
struct FirmwareHost {
  explicit FirmwareHost(HilRig& r) : rig(r) {}
  HilRig& rig;
  proto::FrameDecoder dec;
  std::uint8_t seq = 0;
  proto::State state{};
  bool have_state = false;
  proto::Message reply{};
  bool have_reply = false;
  void send(proto::Message m) {
    m.seq = seq++;
    std::uint8_t f[proto::kMaxFrame];
    rig.send(f, proto::encode(m, f));
  }
  bool run(double seconds) {
    std::vector<std::uint8_t> bytes;
    for (double t = 0; t < seconds - 1e-12; t += 1e-3) {
      if (!rig.run_for(1e-3)) return false;
      bytes.clear();
      rig.receive(bytes);
      for (std::uint8_t b : bytes) {
        proto::Message m;
        if (dec.push(b, m) != proto::FrameDecoder::kMessage) continue;
        if (m.type == proto::kState) {
          state = m.body.state;
          have_state = true;
        } else if (m.type == proto::kAck || m.type == proto::kNack) {
          reply = m;
          have_reply = true;
        }
      }
    }
    return true;
  }
  // Sends a command; returns the ACK or NACK that answers it (type 0 when none within 0.2 s).
  proto::Message command(std::uint8_t id, std::uint8_t joint, const std::uint8_t* args = nullptr) {
    proto::Message m{};
    m.type = proto::kCommand;
    m.body.command.command = id;
    m.body.command.joint = joint;
    if (args) std::memcpy(m.body.command.args, args, 16);
    const std::uint8_t want = seq;
    have_reply = false;
    send(m);
    for (int k = 0; k < 200; ++k) {
      run(1e-3);
      if (have_reply && (reply.type == proto::kAck ? reply.body.ack.acked_seq
                                                   : reply.body.nack.acked_seq) == want)
        return reply;
    }
    return proto::Message{};
  }
  void setpoint(const std::int32_t (&position)[6], std::int16_t feedforward = 0) {
    proto::Message m{};
    m.type = proto::kSetpoint;
    for (int j = 0; j < 6; ++j) {
      m.body.setpoint.position[j] = position[j];
      m.body.setpoint.feedforward[j] = feedforward;
    }
    send(m);
  }
  // `periods` setpoints of `position` at 200 Hz, the emulation run 5 ms after each.
  void stream(const std::int32_t (&position)[6], int periods, std::int16_t feedforward = 0) {
    for (int k = 0; k < periods; ++k) {
      setpoint(position, feedforward);
      run(0.005);
    }
  }
  // A command with 16 argument bytes packed by `pack`.
  template <class Pack>
  proto::Message command_with(std::uint8_t id, std::uint8_t joint, Pack pack) {
    std::uint8_t args[16] = {};
    pack(args);
    return command(id, joint, args);
  }
};

// The e-stop is fail-safe (normally-closed contacts): an open circuit, as with the button
// unplugged at power-up or a cut wire, reads as pressed. ENABLE is refused until the contacts
// close and the fault is cleared; opening them while enabled detaches every servo at once.
TEST(HilRealFirmware, AnOpenEstopCircuitStopsTheArm) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  dut.set_estop(true);  // nothing connected: the pull-up reads high from the start
  FirmwareHost host(dut);
  ASSERT_TRUE(host.run(0.05));
  ASSERT_TRUE(host.have_state);
  EXPECT_NE(host.state.faults & proto::kFaultEstop, 0);
  EXPECT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kNack);
  dut.set_estop(false);  // the button plugged in, released
  ASSERT_EQ(host.command(proto::kClearFault, 0xFF).type, proto::kAck);
  ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
  ASSERT_TRUE(host.run(0.05));
  for (int k = 0; k < 6; ++k) EXPECT_TRUE(dut.pulses().attached[static_cast<std::size_t>(k)]) << k;
  dut.set_estop(true);  // the wire cut while driving
  ASSERT_TRUE(dut.run_for(0.002));
  for (int k = 0; k < 6; ++k) EXPECT_FALSE(dut.pulses().attached[static_cast<std::size_t>(k)]) << k;
  ASSERT_TRUE(host.run(0.03));
  EXPECT_NE(host.state.faults & proto::kFaultEstop, 0);
}

TEST(HilRealFirmware, CalibrationRoundTripAndEepromSave) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  FirmwareHost host(dut);
  ASSERT_TRUE(host.run(0.05));
  ASSERT_TRUE(host.have_state);
  EXPECT_NE(host.state.faults & proto::kFaultCalibration, 0) << "blank EEPROM: defaults in use";
  proto::Message r = host.command(proto::kCalGet, 2);
  ASSERT_EQ(r.type, proto::kAck);
  proto::Calibration cal = proto::unpack_calibration(r.body.ack.data);
  EXPECT_NEAR(cal.pwm_c / 65536.0, 3000.0, 1.0);  // 1500 µs at joint zero
  cal.pwm_c += 65536 * 12;                        // 6 µs of trim
  std::uint8_t args[16];
  proto::pack_calibration(cal, args);
  ASSERT_EQ(host.command(proto::kCalSet, 2, args).type, proto::kAck);
  r = host.command(proto::kCalGet, 2);
  ASSERT_EQ(r.type, proto::kAck);
  const proto::Calibration back = proto::unpack_calibration(r.body.ack.data);
  EXPECT_EQ(back.pwm_c, cal.pwm_c);
  EXPECT_EQ(back.pwm_m, cal.pwm_m);
  EXPECT_EQ(host.command(proto::kCalGet, 9).type, proto::kNack);  // no joint 9
  r = host.command(proto::kCalSave, 0xFF);
  for (int k = 0; k < 20 && r.type == 0; ++k) {  // answered when the EEPROM write is done
    host.run(0.01);
    if (host.have_reply) r = host.reply;
  }
  ASSERT_EQ(r.type, proto::kAck);
  host.run(0.03);
  EXPECT_EQ(host.state.faults & proto::kFaultCalibration, 0) << "a valid calibration is stored";
}

TEST(HilRealFirmware, LimitsClampSetpointsAndTheLinkWatchdogHoldsThenDetaches) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  FirmwareHost host(dut);
  ASSERT_TRUE(host.run(0.05));
  // Joint 0 limited to ±0.2 rad; then a setpoint of 0.6 rad must stop at the limit.
  proto::Limits lim{-200000, 200000, 3000000, 87266};
  std::uint8_t args[16];
  proto::pack_limits(lim, args);
  ASSERT_EQ(host.command(proto::kSetLimits, 0, args).type, proto::kAck);
  ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
  const std::int32_t far[6] = {600000, 0, 0, 0, 0, 0};
  host.stream(far, 300);  // 1.5 s of a 200 Hz stream
  EXPECT_EQ(host.state.mode, proto::kEnabled);
  EXPECT_LT(truth_of(*arm).position[0], 0.2 + 0.02) << "the setpoint is clamped to the limit";
  EXPECT_GT(truth_of(*arm).position[0], 0.2 - 0.03) << "and reached";
  // The stream stops: hold after 100 ms, detach with the link-lost fault after 1 s.
  host.run(0.13);
  EXPECT_EQ(host.state.mode, proto::kHold);
  host.run(1.0);
  EXPECT_EQ(host.state.mode, proto::kDisabled);
  EXPECT_NE(host.state.faults & proto::kFaultLinkLost, 0);
  for (int k = 0; k < 6; ++k) EXPECT_FALSE(dut.pulses().attached[static_cast<std::size_t>(k)]);
}

TEST(HilRealFirmware, StalledJointTripsTheFollowingError) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  FirmwareHost host(dut);
  ASSERT_TRUE(host.run(0.05));
  ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
  dut.stall_joint(1, true);  // the shoulder no longer follows its pulses
  std::int32_t target[6] = {0, 0, 0, 0, 0, 0};
  for (int k = 0; k < 200 && host.state.mode != proto::kFault; ++k) {
    target[1] = std::min(400000, target[1] + 5000);  // a ramp the stalled joint cannot follow
    host.setpoint(target);
    host.run(0.005);
  }
  EXPECT_EQ(host.state.mode, proto::kFault);
  EXPECT_NE(host.state.faults & proto::kFaultFollowing, 0);
  for (int k = 0; k < 6; ++k) EXPECT_FALSE(dut.pulses().attached[static_cast<std::size_t>(k)]);
}

proto::Gains gains_of(double kp, double ki, double kd, double kv);

// Runs a ramp on the stalled shoulder under `control` until the device faults or 1 s passed.
void ramp_the_stalled_shoulder(HilRig& dut, FirmwareHost& host, std::uint8_t control) {
  ASSERT_EQ(
      host.command_with(proto::kSetControl, 0xFF, [&](std::uint8_t* a) { a[0] = control; }).type,
      proto::kAck);
  ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
  dut.stall_joint(1, true);
  std::int32_t target[6] = {0, 0, 0, 0, 0, 0};
  for (int k = 0; k < 200 && host.state.mode != proto::kFault; ++k) {
    target[1] = std::min(400000, target[1] + 5000);
    host.setpoint(target);
    host.run(0.005);
  }
  dut.stall_joint(1, false);
}

// Writes an EEPROM gains image at the firmware's offset (128) with its CRC in the last two bytes
// (little-endian, over the bytes before them), as the firmware seals it.
void write_sealed_image(HilRig& dut, std::vector<std::uint8_t> image) {
  const std::size_t n = image.size() - 2;
  const std::uint16_t crc = proto::crc16(image.data(), n);
  image[n] = static_cast<std::uint8_t>(crc);
  image[n + 1] = static_cast<std::uint8_t>(crc >> 8);
  dut.write_eeprom(128, image);
}

// FOLLOWING_SET/GET: a window and a reaction per controller. By default open loop only warns
// (0x400, the servos stay driven) where PID faults; a wider PID window lets the same ramp pass;
// GAINS_SAVE keeps the windows and a version-1 image (gains only) still loads its gains.
TEST(HilRealFirmware, TheFollowingWindowAndItsReactionArePerController) {
  REQUIRE_REAL_FW();
  std::vector<std::uint8_t> image;
  {
    auto arm = make_arm();
    HilRig dut(elf, *arm);
    FirmwareHost host(dut);
    ASSERT_TRUE(host.run(0.05));
    proto::Message r = host.command(proto::kFollowingGet, 1);
    ASSERT_EQ(r.type, proto::kAck);
    proto::Following f = proto::unpack_following(r.body.ack.data);
    EXPECT_EQ(f.window[proto::kControlOpenLoop], 261799) << "15°";
    EXPECT_EQ(f.window[proto::kControlPid], 174533) << "10°";
    EXPECT_EQ(f.window[proto::kControlHybrid], 174533);
    EXPECT_EQ(f.warn_only, 1u << proto::kControlOpenLoop);
    EXPECT_EQ(host.command(proto::kFollowingGet, 6).type, proto::kNack);
    EXPECT_EQ(host.command_with(proto::kFollowingSet, 0xFF,
                                [](std::uint8_t* a) {
                                  proto::pack_following({{0, 1000, 1000}, 0}, a);
                                })
                  .type,
              proto::kNack)
        << "a window of 0";
    // Open loop: the ramp the stalled shoulder cannot follow only warns.
    ramp_the_stalled_shoulder(dut, host, proto::kControlOpenLoop);
    host.run(0.02);
    EXPECT_EQ(host.state.mode, proto::kEnabled);
    EXPECT_NE(host.state.faults & proto::kFaultFollowingWarning, 0);
    EXPECT_EQ(host.state.faults & proto::kFaultFollowing, 0);
    EXPECT_TRUE(dut.pulses().attached[1]);
    ASSERT_EQ(host.command(proto::kClearFault, 0xFF).type, proto::kAck);
    host.run(0.02);
    EXPECT_EQ(host.state.faults & proto::kFaultFollowingWarning, 0) << "CLEAR_FAULT clears it";
    ASSERT_EQ(host.command(proto::kDisable, 0xFF).type, proto::kAck);
    const std::int32_t home[6] = {0, 0, 0, 0, 0, 0};
    host.stream(home, 10);
    // A PID window of 0.6 rad, saved: the same ramp under PID passes.
    ASSERT_EQ(host.command_with(proto::kFollowingSet, 1,
                                [](std::uint8_t* a) {
                                  proto::pack_following({{261799, 600000, 174533}, 1}, a);
                                })
                  .type,
              proto::kAck);
    ramp_the_stalled_shoulder(dut, host, proto::kControlPid);
    host.run(0.02);
    EXPECT_EQ(host.state.mode, proto::kEnabled);
    EXPECT_EQ(host.state.faults & (proto::kFaultFollowing | proto::kFaultFollowingWarning), 0);
    r = host.command(proto::kGainsSave, 0xFF);
    for (int k = 0; k < 60 && r.type == 0; ++k) {
      host.run(0.01);
      if (host.have_reply) r = host.reply;
    }
    ASSERT_EQ(r.type, proto::kAck);
    image = dut.eeprom(128, 196);
  }
  {
    auto arm = make_arm();
    HilRig dut(elf, *arm);
    dut.write_eeprom(128, image);
    FirmwareHost host(dut);
    ASSERT_TRUE(host.run(0.05));
    const proto::Message r = host.command(proto::kFollowingGet, 1);
    ASSERT_EQ(r.type, proto::kAck);
    EXPECT_EQ(proto::unpack_following(r.body.ack.data).window[proto::kControlPid], 600000);
    EXPECT_EQ(host.state.faults & proto::kFaultGains, 0);
    // Back to the default 10° PID window: the stalled shoulder faults and detaches.
    ASSERT_EQ(host.command_with(proto::kFollowingSet, 0xFF,
                                [](std::uint8_t* a) {
                                  proto::pack_following({{261799, 174533, 174533}, 1}, a);
                                })
                  .type,
              proto::kAck);
    ramp_the_stalled_shoulder(dut, host, proto::kControlPid);
    EXPECT_EQ(host.state.mode, proto::kFault);
    EXPECT_NE(host.state.faults & proto::kFaultFollowing, 0);
    EXPECT_FALSE(dut.pulses().attached[1]);
  }
  {
    // A version-1 image: version, mode, the gains, CRC; its gains load, the windows default.
    std::vector<std::uint8_t> v1(100, 0);
    v1[0] = 1;
    v1[1] = proto::kControlPid;
    for (int j = 0; j < 6; ++j) proto::pack_gains(gains_of(0.2, 3.0, 0.0, 0.01), &v1[2 + 16 * j]);
    auto arm = make_arm();
    HilRig dut(elf, *arm);
    write_sealed_image(dut, v1);
    FirmwareHost host(dut);
    ASSERT_TRUE(host.run(0.05));
    EXPECT_EQ(host.state.faults & proto::kFaultGains, 0);
    EXPECT_EQ(host.state.control, proto::kControlPid);
    proto::Message r = host.command(proto::kGainsGet, 2);
    ASSERT_EQ(r.type, proto::kAck);
    EXPECT_EQ(proto::unpack_gains(r.body.ack.data).kp, gains_of(0.2, 3.0, 0.0, 0.01).kp);
    r = host.command(proto::kFollowingGet, 2);
    ASSERT_EQ(r.type, proto::kAck);
    EXPECT_EQ(proto::unpack_following(r.body.ack.data).window[proto::kControlPid], 174533);
  }
  {
    // A version-2 image (kv an i32, no kr): its gains load with the default kr, the PID's
    // reference half of Kd·de/dt.
    std::vector<std::uint8_t> v2(196, 0);
    v2[0] = 2;
    v2[1] = proto::kControlPid;
    for (int j = 0; j < 6; ++j) {
      proto::pack_gains(gains_of(0.2, 3.0, 0.0, 0.01), &v2[2 + 16 * j]);
      proto::pack_following({{261799, 174533, 174533}, 1}, &v2[98 + 16 * j]);
    }
    auto arm = make_arm();
    HilRig dut(elf, *arm);
    write_sealed_image(dut, v2);
    FirmwareHost host(dut);
    ASSERT_TRUE(host.run(0.05));
    EXPECT_EQ(host.state.faults & proto::kFaultGains, 0);
    EXPECT_EQ(host.state.control, proto::kControlPid);
    const proto::Message r = host.command(proto::kGainsGet, 4);
    ASSERT_EQ(r.type, proto::kAck);
    const proto::Gains g = proto::unpack_gains(r.body.ack.data);
    EXPECT_EQ(g.kp, gains_of(0.2, 3.0, 0.0, 0.01).kp);
    EXPECT_EQ(g.kv, gains_of(0.2, 3.0, 0.0, 0.01).kv);
    EXPECT_EQ(g.kr, 1311) << "0.02 s";
  }
}

// --- Faults of the pots and the link with the real firmware (docs/reliability.md) ---

void expect_all_detached(const HilRig& dut) {
  for (int k = 0; k < 6; ++k) EXPECT_FALSE(dut.pulses().attached[static_cast<std::size_t>(k)]);
}

// An open (0 V) or shorted (AVcc) potentiometer latches the pot fault and detaches every servo.
TEST(HilRealFirmware, AnOpenOrShortedPotLatchesThePotFaultAndDetaches) {
  REQUIRE_REAL_FW();
  for (const double volts : {0.0, 5.0}) {
    auto arm = make_arm();
    HilRig dut(elf, *arm);
    FirmwareHost host(dut);
    ASSERT_TRUE(host.run(0.05));
    ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
    const std::int32_t hold[6] = {0, 0, 0, 0, 0, 0};
    host.stream(hold, 20);
    ASSERT_EQ(host.state.mode, proto::kEnabled);
    dut.force_pot(2, volts);
    for (int k = 0; k < 40 && host.state.mode != proto::kFault; ++k) {
      host.setpoint(hold);
      host.run(0.005);
    }
    EXPECT_EQ(host.state.mode, proto::kFault) << volts << " V";
    EXPECT_NE(host.state.faults & proto::kFaultPot, 0) << volts << " V";
    host.run(0.01);
    expect_all_detached(dut);
  }
}

// Streams a ramp of joint 0 to `target_urad` at 200 Hz for `seconds`; `mangle` may change each
// frame before it is sent. Returns the largest joint-0 angle seen (rad).
template <class Mangle>
double stream_ramp(HilRig& dut, FirmwareHost& host, const SimArm& arm, std::int32_t target_urad,
                   double seconds, Mangle mangle) {
  std::int32_t q[6] = {0, 0, 0, 0, 0, 0};
  double peak = 0.0;
  std::vector<std::vector<std::uint8_t>> frames;
  for (int k = 0; k < static_cast<int>(seconds / 0.005); ++k) {
    q[0] = std::min(target_urad, q[0] + 2000);
    proto::Message m{};
    m.type = proto::kSetpoint;
    m.seq = host.seq++;
    for (int j = 0; j < 6; ++j) m.body.setpoint.position[j] = q[j];
    std::uint8_t f[proto::kMaxFrame];
    frames.emplace_back(f, f + proto::encode(m, f));
    mangle(k, frames);  // may hold frames back, swap them or change bytes
    for (const auto& fr : frames) dut.send(fr.data(), fr.size());
    frames.clear();
    host.run(0.005);
    peak = std::max(peak, truth_of(arm).position[0]);
  }
  return peak;
}

// 1 % of the host's bytes dropped, 1 % with a bit flipped and 1 % sent twice: the damaged frames
// are dropped (counted in the firmware's rx_errors), the arm follows the intact ones to the
// target, never past it, and the link watchdog does not trip.
TEST(HilRealFirmware, CorruptedDroppedAndDuplicatedBytesOnlyDropFrames) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  FirmwareHost host(dut);
  ASSERT_TRUE(host.run(0.05));
  ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
  LinkFaults faults;
  faults.drop_probability = 0.01;
  faults.corrupt_probability = 0.01;
  faults.duplicate_probability = 0.01;
  faults.seed = 3;
  dut.set_link_faults(faults);
  const double peak = stream_ramp(dut, host, *arm, 300000, 2.0, [](int, auto&) {});
  EXPECT_EQ(host.state.mode, proto::kEnabled);
  EXPECT_GT(host.state.rx_errors, 10u) << "damaged frames are counted";
  EXPECT_NEAR(truth_of(*arm).position[0], 0.3, 0.02);
  EXPECT_LT(peak, 0.3 + 0.02) << "no damaged frame moved the arm past the target";
  EXPECT_GT(dut.stats().bytes_dropped + dut.stats().bytes_corrupted, 0u);
}

// Frames swapped in pairs (a late frame after a newer one) are each applied: the arm steps back
// by one 5 ms setpoint at most and reaches the target; bytes swapped inside a frame fail its CRC
// and the frame is dropped.
TEST(HilRealFirmware, ReorderedFramesAreAppliedAndReorderedBytesDropTheFrame) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  FirmwareHost host(dut);
  ASSERT_TRUE(host.run(0.05));
  ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
  std::vector<std::uint8_t> held;
  const double peak = stream_ramp(
      dut, host, *arm, 200000, 1.5, [&](int k, std::vector<std::vector<std::uint8_t>>& f) {
        if (k % 10 == 3) {  // hold this frame back, send it after the next one
          held = f.back();
          f.clear();
        } else if (k % 10 == 4) {
          f.push_back(held);
        } else if (k % 10 == 7) {  // two bytes of the body swapped
          auto& fr = f.back();
          std::size_t i = 2;
          while (fr[i] == fr[i + 1]) ++i;  // two different bytes before the delimiter
          std::swap(fr[i], fr[i + 1]);
        }
      });
  EXPECT_EQ(host.state.mode, proto::kEnabled);
  EXPECT_NEAR(truth_of(*arm).position[0], 0.2, 0.02);
  EXPECT_LT(peak, 0.2 + 0.02);
  EXPECT_GE(host.state.rx_errors, 12u) << "every frame with swapped bytes is dropped";
}

// --- The controllers, the gripper and the supply (issue 23) ---

// The nominal calibration's pulse (ticks) for a command angle (rad): 3000 + 4000/π·θ.
int nominal_pulse(double rad) {
  return static_cast<int>(std::lround(3000.0 + 4000.0 / 3.14159265358979323846 * rad));
}

proto::Gains gains_of(double kp, double ki, double kd, double kv) {
  return proto::Gains{static_cast<std::int32_t>(std::lround(kp * 65536)),
                      static_cast<std::int32_t>(std::lround(ki * 65536)),
                      static_cast<std::int32_t>(std::lround(kd * 65536)),
                      static_cast<std::int32_t>(std::lround(kv * 65536)), 0};
}

// Holds every joint at 0.1 rad for 1.5 s with 6 N·m of load on the shoulder; returns the
// shoulder's final error (rad, pot reading) and leaves the last STATE in host.
double hold_against_a_load(HilRig& dut, FirmwareHost& host, std::int16_t feedforward = 0) {
  VecX tau = VecX::Zero(6);
  tau[1] = 6.0;
  dut.set_external_torque(tau);
  const std::int32_t q[6] = {100000, 100000, 100000, 100000, 100000, 100000};
  host.stream(q, 300, feedforward);
  return std::abs(1e-6 * host.state.joints[1].position - 0.1);
}

// Open loop sends the reference straight to the servo; PID removes the load's droop; hybrid adds
// the host's feedforward (here with every gain zero: exactly the feedforward).
TEST(HilRealFirmware, EachControlModeShapesTheCommand) {
  REQUIRE_REAL_FW();
  double open_error = 0.0;
  for (const std::uint8_t mode :
       {proto::kControlOpenLoop, proto::kControlPid, proto::kControlHybrid}) {
    auto arm = make_arm();
    HilRig dut(elf, *arm);
    FirmwareHost host(dut);
    ASSERT_TRUE(host.run(0.05));
    ASSERT_EQ(
        host.command_with(proto::kSetControl, 0xFF, [&](std::uint8_t* a) { a[0] = mode; }).type,
        proto::kAck);
    if (mode == proto::kControlHybrid) {
      ASSERT_EQ(
          host.command_with(proto::kGainsSet, 0xFF,
                            [](std::uint8_t* a) { proto::pack_gains(gains_of(0, 0, 0, 0), a); })
              .type,
          proto::kAck);
    }
    ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
    const double error = hold_against_a_load(dut, host, mode == proto::kControlHybrid ? 2000 : 0);
    EXPECT_EQ(host.state.control, mode);
    ASSERT_EQ(host.state.mode, proto::kEnabled);
    if (mode == proto::kControlOpenLoop) {
      open_error = error;
      for (int j = 0; j < 6; ++j)
        EXPECT_NEAR(host.state.joints[j].pulse, nominal_pulse(0.1), 1) << j;
      EXPECT_GT(open_error, 0.006) << "the load makes the servo droop";
    } else if (mode == proto::kControlPid) {
      EXPECT_LT(error, 0.5 * open_error) << "the integral takes the droop out";
      EXPECT_GT(std::abs(host.state.joints[1].pulse - nominal_pulse(0.1)), 3)
          << "by commanding past it";
    } else {
      for (int j = 0; j < 6; ++j)  // 2000 × 10 µrad = 0.02 rad on top of the reference
        EXPECT_NEAR(host.state.joints[j].pulse, nominal_pulse(0.12), 1) << j;
    }
    std::printf("mode %d: shoulder error %.2f mrad, pulse %d\n", mode, 1e3 * error,
                host.state.joints[1].pulse);
  }
}

// The derivative acts on the measured angle, never on the error: after a setpoint step it brakes
// the joint (a correction against its motion) instead of kicking it towards the new setpoint.
TEST(HilRealFirmware, TheDerivativeActsOnTheFilteredMeasurement) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  FirmwareHost host(dut);
  ASSERT_TRUE(host.run(0.05));
  ASSERT_EQ(host.command_with(proto::kSetControl, 0xFF,
                              [](std::uint8_t* a) { a[0] = proto::kControlPid; })
                .type,
            proto::kAck);
  ASSERT_EQ(
      host.command_with(proto::kGainsSet, 0,
                        [](std::uint8_t* a) { proto::pack_gains(gains_of(0, 0, 0.02, 0), a); })
          .type,
      proto::kAck);
  proto::Limits fast{-1570796, 1570796, 50000000, 1000000};  // the setpoint steps at once
  ASSERT_EQ(
      host.command_with(proto::kSetLimits, 0, [&](std::uint8_t* a) { proto::pack_limits(fast, a); })
          .type,
      proto::kAck);
  ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
  const std::int32_t step[6] = {300000, 0, 0, 0, 0, 0};
  int first_change = 0;
  for (int k = 0; k < 60 && first_change == 0; ++k) {  // until the pulse first changes
    host.setpoint(step);
    host.run(0.005);
    if (host.state.joints[0].pulse != nominal_pulse(0.0)) first_change = host.state.joints[0].pulse;
  }
  // On the error, the derivative would kick the command past the step; on the measurement it
  // brakes the joint as it starts to move.
  EXPECT_LT(first_change, nominal_pulse(0.3) - 5) << "braking while the joint moves up";
  EXPECT_GT(first_change, nominal_pulse(0.0));
  host.stream(step, 200);  // at rest: no correction left
  EXPECT_NEAR(host.state.joints[0].pulse, nominal_pulse(0.3), 2);
}

// GAINS_SET/GET, SET_CONTROL and GAINS_SAVE; the image survives a reboot (a new emulator with the
// saved EEPROM), and a corrupted image gives the defaults and fault 0x200.
TEST(HilRealFirmware, GainsRoundTripThroughTheEeprom) {
  REQUIRE_REAL_FW();
  proto::Gains mine = gains_of(0.25, 4.0, 0.01, 0.02);
  mine.kr = 983;  // 0.015 s
  std::vector<std::uint8_t> image;
  {
    auto arm = make_arm();
    HilRig dut(elf, *arm);
    FirmwareHost host(dut);
    ASSERT_TRUE(host.run(0.05));
    EXPECT_NE(host.state.faults & proto::kFaultGains, 0) << "blank EEPROM: default gains";
    EXPECT_EQ(host.state.control, proto::kControlHybrid) << "the default mode";
    proto::Message r = host.command(proto::kGainsGet, 1);
    ASSERT_EQ(r.type, proto::kAck);
    const proto::Gains d = proto::unpack_gains(r.body.ack.data);
    EXPECT_EQ(d.kp, 19661);  // 0.3
    EXPECT_EQ(d.kd, 1311);   // 0.02 s on the shoulder
    EXPECT_EQ(d.kr, 1311);   // and the PID's reference half, 0.02 s
    EXPECT_EQ(
        host.command_with(proto::kGainsSet, 3,
                          [](std::uint8_t* a) { proto::pack_gains(gains_of(1.5, 0, 0, 0), a); })
            .type,
        proto::kNack)
        << "kp ≥ 1 is refused";
    EXPECT_EQ(host.command_with(proto::kSetControl, 0xFF, [](std::uint8_t* a) { a[0] = 3; }).type,
              proto::kNack);
    ASSERT_EQ(
        host.command_with(proto::kGainsSet, 3, [&](std::uint8_t* a) { proto::pack_gains(mine, a); })
            .type,
        proto::kAck);
    ASSERT_EQ(host.command_with(proto::kSetControl, 0xFF,
                                [](std::uint8_t* a) { a[0] = proto::kControlPid; })
                  .type,
              proto::kAck);
    r = host.command(proto::kGainsSave, 0xFF);
    for (int k = 0; k < 40 && r.type == 0; ++k) {
      host.run(0.01);
      if (host.have_reply) r = host.reply;
    }
    ASSERT_EQ(r.type, proto::kAck);
    host.run(0.03);
    EXPECT_EQ(host.state.faults & proto::kFaultGains, 0);
    image = dut.eeprom(128, 196);
    EXPECT_EQ(image[0], 3) << "layout version 3: gains with kr and following windows";
  }
  for (const bool corrupt : {false, true}) {
    auto arm = make_arm();
    HilRig dut(elf, *arm);
    std::vector<std::uint8_t> bytes = image;
    if (corrupt) bytes[2 + 16 * 3 + 1] ^= 0x04;  // one bit of joint 3's kp
    dut.write_eeprom(128, bytes);                // before the firmware boots
    FirmwareHost host(dut);
    ASSERT_TRUE(host.run(0.05));
    const proto::Message r = host.command(proto::kGainsGet, 3);
    ASSERT_EQ(r.type, proto::kAck);
    const proto::Gains g = proto::unpack_gains(r.body.ack.data);
    if (!corrupt) {
      EXPECT_EQ(g.kp, mine.kp);
      EXPECT_EQ(g.ki, mine.ki);
      EXPECT_EQ(g.kd, mine.kd);
      EXPECT_EQ(g.kv, mine.kv);
      EXPECT_EQ(g.kr, mine.kr);
      EXPECT_EQ(host.state.control, proto::kControlPid);
      EXPECT_EQ(host.state.faults & proto::kFaultGains, 0);
    } else {
      EXPECT_EQ(g.kp, 19661) << "the defaults";
      EXPECT_EQ(host.state.control, proto::kControlHybrid);
      EXPECT_NE(host.state.faults & proto::kFaultGains, 0) << "reported in telemetry";
    }
  }
}

// GRIPPER slews the seventh output (OC3A) at the commanded speed; STATE reports the opening and
// the emulator hands it to the plant.
TEST(HilRealFirmware, TheGripperSlewsAndIsReported) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  std::vector<double> seen;
  HilSettings hs;
  hs.on_gripper = [&](double opening) { seen.push_back(opening); };
  HilRig dut(elf, *arm, hs);
  FirmwareHost host(dut);
  ASSERT_TRUE(host.run(0.05));
  EXPECT_FALSE(dut.pulses().gripper_attached) << "disabled: detached";
  ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
  const std::int32_t q[6] = {0, 0, 0, 0, 0, 0};
  host.stream(q, 10);
  EXPECT_TRUE(dut.pulses().gripper_attached);
  EXPECT_NEAR(dut.pulses().gripper_pulse_s, 2000e-6, 1e-6) << "open at boot";
  EXPECT_EQ(host.state.gripper, proto::kGripperFull);
  EXPECT_EQ(host.command_with(proto::kGripper, 0xFF,
                              [](std::uint8_t* a) {
                                proto::pack_gripper({10001, 0}, a);
                              })
                .type,
            proto::kNack);
  ASSERT_EQ(host.command_with(proto::kGripper, 0xFF,
                              [](std::uint8_t* a) {
                                proto::pack_gripper({0, 10000}, a);
                              })  // 1 travel/s
                .type,
            proto::kAck);
  host.stream(q, 100);  // 0.5 s
  EXPECT_NEAR(host.state.gripper, 5000, 250) << "half way after half a second";
  EXPECT_NEAR(dut.pulses().gripper_pulse_s, 1500e-6, 40e-6);
  host.stream(q, 120);
  EXPECT_EQ(host.state.gripper, 0);
  EXPECT_NEAR(dut.pulses().gripper_pulse_s, 1000e-6, 1e-6);
  ASSERT_GE(seen.size(), 10u) << "the plant saw the slew";
  for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_LE(seen[i], seen[i - 1]);
  EXPECT_NEAR(seen.back(), 0.0, 1e-3);
  EXPECT_NEAR(dut.gripper_opening(), 0.0, 1e-3);
}

// GRIPPER while the host streams SETPOINTs at 200 Hz and the gripper slews: every command is
// answered by the first attempt, wherever in the stream it falls (the host's driver sends the
// frames one after the other on one wire).
TEST(HilRealFirmware, EveryGripperCommandInTheSetpointStreamIsAnswered) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  FirmwareHost host(dut);
  ASSERT_TRUE(host.run(0.05));
  ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
  const std::int32_t q[6] = {0, 0, 0, 0, 0, 0};
  host.stream(q, 10);
  int unanswered = 0, sent = 0;
  std::string late;
  for (int k = 0; k < 60; ++k) {
    // The command lands 0.1 ms · (k mod 50) after a SETPOINT.
    host.setpoint(q, 100);
    host.run(1e-4 * (k % 50) + 1e-9);
    proto::Message m{};
    m.type = proto::kCommand;
    m.body.command.command = proto::kGripper;
    m.body.command.joint = 0xFF;
    proto::pack_gripper({static_cast<std::uint16_t>(k % 2 ? 10000 : 0), 50000},
                        m.body.command.args);
    const std::uint8_t want = host.seq;
    host.have_reply = false;
    host.send(m);
    ++sent;
    bool answered = false;
    for (int t = 0; t < 50 && !answered; ++t) {  // 50 ms, the stream going on
      if (t % 5 == 4) host.setpoint(q, 100);
      host.run(1e-3);
      answered = host.have_reply && host.reply.type == proto::kAck &&
                 host.reply.body.ack.acked_seq == want;
    }
    if (!answered) {
      ++unanswered;
      late += " " + std::to_string(k);
    }
  }
  EXPECT_EQ(unanswered, 0) << "of " << sent << " GRIPPER commands, unanswered:" << late
                           << "; device rx errors " << host.state.rx_errors;
}

// A burst on the wire, as a pty or a USB-serial bridge delivers what queued while the reader was
// late (20 ms of the 200 Hz stream): four SETPOINT frames back to back at the full 1 Mbaud, then a
// GRIPPER, then more SETPOINTs. At the full line rate the firmware cannot take every frame (the
// receive interrupt and the 1 kHz loop leave the main loop too little time), but the command must
// get through: before, a burst of three SETPOINTs in front of it lost it every time (the host saw
// one GRIPPER in about 30 answered only on its retry).
TEST(HilRealFirmware, ACommandBehindABurstOfSetpointsIsAnswered) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  FirmwareHost host(dut);
  ASSERT_TRUE(host.run(0.05));
  ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
  const std::int32_t q[6] = {0, 0, 0, 0, 0, 0};
  host.stream(q, 10);
  int unanswered = 0;
  for (int burst = 0; burst < 5; ++burst) {
    for (int k = 0; k < 4; ++k) host.setpoint(q, 100);  // 4 × 66 bytes queued at once
    proto::Message m{};
    m.type = proto::kCommand;
    m.body.command.command = proto::kGripper;
    m.body.command.joint = 0xFF;
    proto::pack_gripper({static_cast<std::uint16_t>(burst % 2 ? 10000 : 0), 50000},
                        m.body.command.args);
    const std::uint8_t want = host.seq;
    host.have_reply = false;
    host.send(m);
    for (int k = 0; k < 4; ++k) host.setpoint(q, 100);
    bool answered = false;
    for (int t = 0; t < 60 && !answered; ++t) {
      host.run(1e-3);
      answered = host.have_reply && host.reply.type == proto::kAck &&
                 host.reply.body.ack.acked_seq == want;
    }
    if (!answered) ++unanswered;
    host.stream(q, 4);
  }
  host.run(0.02);
  EXPECT_EQ(unanswered, 0) << "GRIPPER commands lost behind the bursts; frames taken "
                           << host.state.rx_frames << ", dropped " << host.state.rx_errors;
  EXPECT_EQ(host.state.mode, proto::kEnabled);
}

// A sagging servo rail latches fault 0x100: the outputs hold their pulses, setpoints are ignored,
// CLEAR_FAULT is refused until the rail is back; then the device holds where the arm is.
TEST(HilRealFirmware, BrownOutHoldsAndIsReported) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  FirmwareHost host(dut);
  ASSERT_TRUE(host.run(0.05));
  ASSERT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kAck);
  const std::int32_t a[6] = {100000, 0, 0, 0, 0, 0};
  host.stream(a, 100);
  EXPECT_NEAR(host.state.supply_mv[0], 10000, 60);
  EXPECT_NEAR(host.state.supply_mv[1], 6800, 60);
  EXPECT_EQ(host.state.faults & proto::kFaultBrownout, 0);
  const std::uint16_t before = host.state.joints[0].pulse;
  dut.set_supply(7.2, 6.8);  // the 10 V rail sags under a stall
  const std::int32_t b[6] = {300000, 0, 0, 0, 0, 0};
  host.stream(b, 40);  // 0.2 s of new setpoints: ignored
  EXPECT_NE(host.state.faults & proto::kFaultBrownout, 0);
  EXPECT_NEAR(host.state.supply_mv[0], 7200, 60);
  EXPECT_EQ(host.state.mode, proto::kEnabled) << "holding, not detached";
  EXPECT_TRUE(dut.pulses().attached[0]);
  EXPECT_EQ(host.state.joints[0].pulse, before) << "the pulses hold";
  EXPECT_EQ(host.command(proto::kClearFault, 0xFF).type, proto::kNack) << "the rail is still low";
  EXPECT_EQ(host.command(proto::kEnable, 0xFF).type, proto::kNack) << "nor ENABLE while latched";
  dut.set_supply(10.0, 6.8);
  host.stream(b, 20);
  EXPECT_NE(host.state.faults & proto::kFaultBrownout, 0) << "latched";
  EXPECT_NEAR(1e-6 * host.state.joints[0].position, 0.1, 0.02) << "held where it was";
  ASSERT_EQ(host.command(proto::kClearFault, 0xFF).type, proto::kAck);
  host.stream(b, 100);
  EXPECT_EQ(host.state.faults & proto::kFaultBrownout, 0);
  EXPECT_NEAR(1e-6 * host.state.joints[0].position, 0.3, 0.02) << "tracking again";
}

// `armkit calibrate --port`: the sweep over the link to the real firmware in the emulator fits
// each joint's PWM = m·θ + c close to the nominal calibration the firmware starts with (the
// simulated arm's servos and pots are the nominal ones).
TEST(RealFirmware, CalibrationOverTheLinkFitsEachJoint) {
  REQUIRE_REAL_FW();
  auto arm = make_arm();
  HilRig dut(elf, *arm);
  SerialDriverSettings ds;
  ds.port = dut.start_realtime();
  SerialDriver drv({"j0", "j1", "j2", "j3", "j4", "j5"}, ds);
  DeviceCalibrationSettings cs;
  cs.range_rad = 0.35;
  cs.points = 3;
  cs.settle_s = 0.3;
  cs.save = false;
  EXPECT_THROW(calibrate_device(drv, DeviceCalibrationSettings{0.35, 2, 0.3, false, {}}),
               InvalidArgument);
  const std::vector<DeviceJointFit> fits = calibrate_device(drv, cs);
  ASSERT_EQ(fits.size(), 6u);
  for (std::size_t j = 0; j < fits.size(); ++j) {
    EXPECT_NEAR(fits[j].m, fits[j].m_before, 0.05 * std::abs(fits[j].m_before)) << "joint " << j;
    EXPECT_NEAR(fits[j].c, fits[j].c_before, 0.05 * std::abs(fits[j].m_before)) << "joint " << j;
  }
  dut.stop_realtime();
}

}  // namespace
}  // namespace armkit
