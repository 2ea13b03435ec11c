// `armkit firmware build|flash`, `armkit calibrate --port P | --sim ROBOT | --hil ROBOT`.

#include "firmware_cli.hpp"

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "armkit/core/error.hpp"
#include "armkit/execution/emulator_calibration.hpp"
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

// `armkit calibrate`: the library's run_calibration, its text printed, its JSON written.
int calibrate(CalibrationRequest q, const std::string& json) {
  if (!json.empty()) check_writable(json);
  if (!q.hil.empty()) q.firmware = built_firmware(q.firmware.string(), ".elf");
  const CalibrationReport r = run_calibration(q);
  std::fputs(r.text.c_str(), stdout);
  if (!json.empty()) write_file(json, r.json);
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

  auto co = std::make_shared<CalibrationRequest>();
  auto json = std::make_shared<std::string>();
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
  c->add_option("--json", *json, "--sim, --hil: write the results as JSON");
  c->add_option("--plan", co->plan, "--sim: also execute this plan file for the place errors");
  c->add_option("--save-dir", co->save_dir, "--sim: write each unit's calibration file here");
  c->add_option("--baud", co->baud, "baud rate (1000000)");
  c->add_option("--range", co->range_deg, "sweep width per joint (degrees, default 60)");
  c->add_option("--points", co->points, "setpoints per joint (default 7)");
  c->add_option("--settle", co->settle_s, "hold per setpoint before reading (s, default 0.6)");
  c->add_flag("!--no-save", co->save, "do not write the EEPROM");
  c->callback([co, json, &run] { run = [co, json] { return calibrate(*co, *json); }; });
}

}  // namespace armkit::cli
