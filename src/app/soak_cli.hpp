#pragma once
// `armkit soak`: a scenario's plan executed cycle after cycle (include/armkit/execution/soak.hpp).

#include <CLI/CLI.hpp>
#include <functional>

namespace armkit::cli {

/// Registers `soak`; it sets `run` to its action.
void add_soak_command(CLI::App& app, std::function<int()>& run);

}  // namespace armkit::cli
