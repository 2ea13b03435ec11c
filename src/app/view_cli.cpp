// `armkit view PLAN.json [--execution REPORT.json --log RUN.csv] -o PLAN.html`.

#include <cstdio>
#include <iostream>
#include <memory>

#include "armkit/core/error.hpp"
#include "armkit/plan/plan_io.hpp"
#include "armkit/view/view.hpp"
#include "cli_checks.hpp"
#include "file.hpp"
#include "output_file.hpp"
#include "robot_cli.hpp"

namespace armkit::cli {
namespace {

struct ViewOptions {
  std::string plan, execution, log, scenario, out;
  ViewSettings settings;
};

int view(const ViewOptions& o) {
  check_not_input({o.plan, o.execution, o.log, o.scenario}, {o.out});
  check_writable(o.out);
  if (!o.log.empty() && o.execution.empty())
    throw InvalidArgument("view: --log needs --execution (the report of the same run)");
  const Plan plan = read_plan_file(o.plan);  // bad input is said first
  viewer_script();  // then what is missing when armkit was built without node
  ViewExecution ex;
  if (!o.execution.empty()) {
    ex.report_json = detail::read_file(o.execution);
    ex.report_source = o.execution;
    if (!o.log.empty()) ex.log_csv = detail::read_file(o.log);
    ex.log_source = o.log;
  }
  ViewSettings s = o.settings;
  s.scenario_file = o.scenario;
  std::string notes;
  const std::string page = plan_view_html(plan, o.execution.empty() ? nullptr : &ex, s, &notes);
  std::cerr << notes;
  write_file(o.out, page);
  std::printf("%s: %.1f kB\n", o.out.c_str(), static_cast<double>(page.size()) / 1024.0);
  return kOk;
}

}  // namespace

void add_view_command(CLI::App& app, std::function<int()>& run) {
  auto o = std::make_shared<ViewOptions>();
  CLI::App* c = app.add_subcommand(
      "view", "a plan as one self-contained HTML page: the arm in 3D and its curves");
  c->add_option("plan", o->plan, "plan file from `armkit plan`")
      ->required()
      ->check(CLI::ExistingFile);
  c->add_option("--execution", o->execution, "execution report of `armkit execute --json`")
      ->check(CLI::ExistingFile);
  c->add_option("--log", o->log, "control log of `armkit execute --log`")->check(CLI::ExistingFile);
  c->add_option("--scenario", o->scenario, "the scenario (default: the one the plan names)")
      ->check(CLI::ExistingFile);
  c->add_option("-o,--output", o->out, "the page to write (HTML)")->required()->check(file_name());
  c->add_option("--fps", o->settings.frame_rate_hz, "poses per second of motion (default 30)")
      ->check(number_in(1, 240));
  c->add_option("--triangles", o->settings.triangle_budget,
                "visual meshes decimated to about this many triangles in all (default 20000)")
      ->check(whole_in(1000, 10000000));
  c->callback([o, &run] { run = [o] { return view(*o); }; });
}

}  // namespace armkit::cli
