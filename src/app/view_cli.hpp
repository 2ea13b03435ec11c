#pragma once
// `armkit view`: a plan as a self-contained HTML page (armkit::view).

#include <CLI/CLI.hpp>
#include <functional>

namespace armkit::cli {

/// Registers `view`; it sets `run` to its action.
void add_view_command(CLI::App& app, std::function<int()>& run);

}  // namespace armkit::cli
