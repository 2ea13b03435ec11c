#pragma once
// Firmware commands of the armkit CLI: firmware build/flash, calibrate, hil and link-bench.

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <string>

namespace armkit::cli {

/// Registers `firmware`, `calibrate`, `hil` and `link-bench`; each sets `run` to its action.
void add_firmware_commands(CLI::App& app, std::function<int()>& run);

/// The firmware file `given`, or else the one `armkit firmware build` makes in this build tree
/// (armkit_mega + `ext`: ".elf" for the emulator, ".hex" for avrdude).
/// @throws FileError when it does not exist.
std::filesystem::path built_firmware(const std::string& given, const char* ext);

}  // namespace armkit::cli
