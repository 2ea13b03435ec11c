// `armkit control-bench`: options, then armkit::bench::run_control_bench and its writers.

#include <filesystem>
#include <memory>
#include <string>
#include <system_error>

#include "armkit/bench/control_bench.hpp"
#include "armkit/core/error.hpp"
#include "cli_checks.hpp"
#include "control_bench.hpp"
#include "output_file.hpp"
#include "robot_cli.hpp"

namespace armkit::cli {
namespace {

struct BenchOptions {
  bench::ControlBenchSettings settings;
  std::string json, plots;
};

int control_bench(const BenchOptions& o) {
  const bench::ControlBenchSettings& s = o.settings;
  bench::check_control_bench_settings(s);
  if (!o.plots.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.plots, ec);
    if (ec) throw FileError(o.plots + ": cannot create the plot folder");
  }
  const bench::ControlBenchResult r = bench::run_control_bench(s);
  bench::print_control_bench(s, r);
  if (!o.plots.empty()) bench::write_control_bench_plots(o.plots, s, r);
  if (!o.json.empty()) write_file(o.json, bench::control_bench_json(s, r));
  return kOk;
}

}  // namespace

void add_control_bench_command(CLI::App& app, std::function<int()>& run) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* c = app.add_subcommand("control-bench",
                                   "the seed paper's control experiments on the simulated mega6");
  c->add_option("--json", o->json, "results (JSON)")->check(file_name());
  c->add_option("--plots", o->plots, "folder for SVG plots");
  c->add_option("--payload", o->settings.payload, "payload at the tool (kg), default 0.85")
      ->check(number_in(0.0, 5.0));
  c->add_option("--trials", o->settings.trials,
                "pick-and-place trials for repeatability (default 20)");
  c->add_flag("--quick", o->settings.quick, "smoke mode: short sweep and soak");
  c->callback([o, &run] { run = [o] { return control_bench(*o); }; });
}

}  // namespace armkit::cli
