#pragma once
// Planning commands of the armkit CLI: plan-bench, plan-request, collision-bench.

#include <CLI/CLI.hpp>
#include <functional>

namespace armkit::cli {

/// Registers the planning subcommands; each sets `run` to its action.
void add_planning_commands(CLI::App& app, std::function<int()>& run);

}  // namespace armkit::cli
