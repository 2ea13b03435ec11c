#pragma once
// Task commands of the armkit CLI: plan (scenario files).

#include <CLI/CLI.hpp>
#include <functional>

namespace armkit::cli {

/// Registers `plan`; it sets `run` to its action.
void add_task_commands(CLI::App& app, std::function<int()>& run);

}  // namespace armkit::cli
