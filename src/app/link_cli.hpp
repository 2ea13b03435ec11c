#pragma once
// `armkit hil` (the firmware in the emulator behind a pty) and `armkit link-bench`.

#include <CLI/CLI.hpp>
#include <functional>

namespace armkit::cli {

/// Registers `hil` and `link-bench`; each sets `run` to its action.
void add_link_commands(CLI::App& app, std::function<int()>& run);

}  // namespace armkit::cli
