// `armkit firmware build|flash`, `armkit calibrate --port P | --sim ROBOT | --hil ROBOT`.

#include "firmware_cli.hpp"

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>

#include "armkit/core/error.hpp"
#include "armkit/drivers/device_calibration.hpp"
#include "armkit/drivers/serial_driver.hpp"
#include "armkit/execution/emulator_calibration.hpp"
#include "armkit/sim/calibration.hpp"
#include "output_file.hpp"
#include "robot_cli.hpp"

#ifndef ARMKIT_BUILD_DIR
#define ARMKIT_BUILD_DIR ""
#endif

namespace armkit::cli {
namespace {

namespace fs = std::filesystem;

int run_process(const std::string& command) {
  std::printf("+ %s\n", command.c_str());
  std::fflush(stdout);
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 1;
}

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char ch : s) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return out + "'";
}

struct FirmwareOptions {
  std::string port, file;
  int baud = 115200;
  std::string programmer = "wiring";
};

int firmware_build() {
  if (std::string(ARMKIT_BUILD_DIR).empty())
    throw Error("firmware build: this armkit was not built from a source tree");
  return run_process("cmake --build " + quoted(ARMKIT_BUILD_DIR) + " --target firmware") == 0
             ? kOk
             : kJobFailed;
}

int firmware_flash(const FirmwareOptions& o) {
  if (o.port.empty())
    throw InvalidArgument("firmware flash: give the board's port, --port /dev/ttyACM0");
  const fs::path hex = built_firmware(o.file, ".hex");
  if (run_process("command -v avrdude >/dev/null") != 0)
    throw Error("firmware flash: avrdude is not installed (apt-get install avrdude)");
  // The Mega's stk500v2 bootloader ("wiring") at 115200 baud; -D keeps the bootloader.
  return run_process("avrdude -p atmega2560 -c " + quoted(o.programmer) + " -P " + quoted(o.port) +
                     " -b " + std::to_string(o.baud) + " -D -U flash:w:" + quoted(hex.string()) +
                     ":i") == 0
             ? kOk
             : kJobFailed;
}

struct CalibrateOptions {
  std::string port;
  int baud = 1000000;
  double range_deg = 60.0;
  int points = 7;
  double settle_s = 0.6;
  bool save = true;
  std::string sim, hil, firmware, json, save_dir, plan;  // drawn as-built units
  int units = 5, poses = 10, unit = 1;
  std::uint64_t seed = 1;
};

// --sim: the procedure on N simulated as-built units; --hil: one unit on the firmware in the
// emulator. Errors before and after.
int calibrate_drawn(const CalibrateOptions& o, const DeviceCalibrationSettings& cs) {
  if (!o.json.empty()) check_writable(o.json);
  std::string text, json;
  if (!o.hil.empty()) {
    const EmulatorCalibration r =
        calibrate_on_emulator({.robot_file = o.hil,
                               .firmware = built_firmware(o.firmware, ".elf"),
                               .unit = o.unit,
                               .seed = o.seed,
                               .poses = o.poses,
                               .sweep = cs});
    text = r.table(), json = r.json();
  } else {
    const CalibrationStudy st =
        calibration_study(o.sim, o.units, o.seed, o.poses, o.save_dir, {}, o.plan);
    text = st.table(), json = st.json();
  }
  std::fputs(text.c_str(), stdout);
  if (!o.json.empty()) write_file(o.json, json);
  return kOk;
}

// The seed paper's calibration on the board (calibrate_device), its fits printed.
int calibrate(const CalibrateOptions& o) {
  const DeviceCalibrationSettings cs{
      o.range_deg * std::numbers::pi / 180.0, o.points, o.settle_s, o.save, {}};
  if (!o.sim.empty() || !o.hil.empty()) return calibrate_drawn(o, cs);
  if (o.port.empty())
    throw InvalidArgument("calibrate: give the port, --port /dev/ttyACM0, --sim or --hil ROBOT");
  SerialDriverSettings ds;
  ds.port = o.port;
  ds.baud = o.baud;
  SerialDriver drv({"j0", "j1", "j2", "j3", "j4", "j5"}, ds);
  const std::vector<DeviceJointFit> fits = calibrate_device(drv, cs);
  for (std::size_t j = 0; j < fits.size(); ++j)
    std::printf("joint %zu: pulse = %.2f ticks/rad · θ + %.2f ticks (was %.2f, %.2f)\n", j,
                fits[j].m, fits[j].c, fits[j].m_before, fits[j].c_before);
  std::printf("calibrated 6 joints%s; servos released\n",
              o.save ? ", saved to EEPROM" : " (not saved)");
  return kOk;
}

}  // namespace

fs::path built_firmware(const std::string& given, const char* ext) {
  const fs::path f =
      !given.empty() ? fs::path(given)
                     : fs::path(ARMKIT_BUILD_DIR) / "firmware" / (std::string("armkit_mega") + ext);
  std::error_code ec;
  if (!fs::is_regular_file(f, ec))
    throw FileError(f.string() + ": no firmware image; run `armkit firmware build` first");
  return f;
}

void add_firmware_commands(CLI::App& app, std::function<int()>& run) {
  CLI::App* fw = app.add_subcommand("firmware", "build or flash the Arduino Mega firmware");
  fw->require_subcommand(1);
  CLI::App* b = fw->add_subcommand("build", "cross-compile firmware/ with avr-g++");
  b->callback([&run] { run = [] { return firmware_build(); }; });
  auto fo = std::make_shared<FirmwareOptions>();
  CLI::App* f = fw->add_subcommand("flash", "write the firmware to a board with avrdude");
  f->add_option("--port", fo->port, "the board's port")->required();
  f->add_option("--hex", fo->file, "firmware image (default: the built one)");
  f->add_option("--baud", fo->baud, "bootloader baud rate (115200)");
  f->add_option("--programmer", fo->programmer, "avrdude programmer (wiring)");
  f->callback([fo, &run] { run = [fo] { return firmware_flash(*fo); }; });

  auto co = std::make_shared<CalibrateOptions>();
  CLI::App* c = app.add_subcommand("calibrate", "fit each joint's PWM = m·θ + c and save it");
  c->add_option("--port", co->port, "the board's port (or a HIL pty)");
  auto* sim = c->add_option("--sim", co->sim, "instead: calibrate simulated as-built units");
  c->add_option("--hil", co->hil,
                "instead: calibrate a drawn unit of this robot on the firmware "
                "in the emulator")
      ->excludes(sim);
  c->add_option("--unit", co->unit, "--hil: which unit of the family, from 1 (default 1)");
  c->add_option("--firmware", co->firmware, "--hil: the firmware's ELF (default: the built one)");
  c->add_option("--units", co->units, "--sim: units drawn (default 5)");
  c->add_option("--seed", co->seed, "--sim, --hil: the units' seed (default 1)");
  c->add_option("--poses", co->poses, "--sim, --hil: test poses per unit (default 10)");
  c->add_option("--json", co->json, "--sim, --hil: write the results as JSON");
  c->add_option("--plan", co->plan, "--sim: also execute this plan file for the place errors");
  c->add_option("--save-dir", co->save_dir, "--sim: write each unit's calibration file here");
  c->add_option("--baud", co->baud, "baud rate (1000000)");
  c->add_option("--range", co->range_deg, "sweep width per joint (degrees, default 60)");
  c->add_option("--points", co->points, "setpoints per joint (default 7)");
  c->add_option("--settle", co->settle_s, "hold per setpoint before reading (s, default 0.6)");
  c->add_flag("!--no-save", co->save, "do not write the EEPROM");
  c->callback([co, &run] { run = [co] { return calibrate(*co); }; });
}

}  // namespace armkit::cli
