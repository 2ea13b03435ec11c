#pragma once
// `armkit control-bench`: the seed paper's control experiments on the simulated mega6 (the
// benchmark itself is armkit::bench::run_control_bench).

#include <CLI/CLI.hpp>
#include <functional>

namespace armkit::cli {

/// Registers `control-bench`; it sets `run` to its action.
void add_control_bench_command(CLI::App& app, std::function<int()>& run);

}  // namespace armkit::cli
