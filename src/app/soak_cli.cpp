// `armkit soak SCENARIO --cycles N [--driver sim|hil] [--json OUT]`: plan once, then execute the
// plan and its return N times on one rig (docs/reliability.md).

#include "soak_cli.hpp"

#include <cstdio>
#include <memory>

#include "armkit/core/error.hpp"
#include "armkit/execution/soak.hpp"
#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"
#include "cli_checks.hpp"
#include "firmware_cli.hpp"
#include "output_file.hpp"
#include "robot_cli.hpp"

namespace armkit::cli {
namespace {

struct SoakOptions {
  std::string scenario, driver = "sim", firmware, json;
  std::int64_t cycles = 10, seed = -1;
  bool quiet = false;
};

int soak_command(const SoakOptions& o) {
  check_writable(o.json);
  check_not_input({o.scenario}, {o.json});
  RigSettings rs;
  if (o.driver != "sim" && o.driver != "hil" && o.driver != "emulator")
    throw InvalidArgument("soak --driver: '" + o.driver +
                          "': expected sim or hil (the firmware in the emulator)");
  rs.driver = o.driver == "sim" ? RigDriver::kSim : RigDriver::kEmulator;
  if (rs.driver == RigDriver::kEmulator) rs.firmware = built_firmware(o.firmware, ".elf");
  const Scenario s = load_scenario(o.scenario);
  ScenarioPlanOptions po;
  if (o.seed >= 0) po.seed = static_cast<std::uint64_t>(o.seed);
  const Plan plan = plan_scenario(s, po);
  if (!plan.success) {
    std::fprintf(stderr, "armkit: %s: planning failed%s%s\n", o.scenario.c_str(),
                 plan.failure ? ": " : "", plan.failure ? plan.failure->reason.c_str() : "");
    return kJobFailed;
  }
  ExecutionRig rig = make_rig(plan, rs);
  SoakSettings ss;
  ss.cycles = static_cast<int>(o.cycles);
  if (!o.quiet)
    ss.on_cycle = [](int c, const SoakCycle& r) {
      std::printf("cycle %4d: %s place error %.2f mm, peak rss %.1f MiB, %.2f s%s%s\n", c + 1,
                  r.completed ? "ok    " : "FAILED", r.place_error_mm, r.peak_rss_mb, r.wall_s,
                  r.fault.empty() ? "" : ", ", r.fault.c_str());
      std::fflush(stdout);
    };
  const SoakReport r = soak(plan, rig, ss);
  if (!o.json.empty()) write_file(o.json, soak_report_to_json(r));
  const SoakCycle &first = r.per_cycle.front(), &last = r.per_cycle.back();
  std::printf(
      "%s: %d cycles on the %s, %d failed; peak rss %.1f -> %.1f MiB; place error %.2f -> "
      "%.2f mm\n",
      o.scenario.c_str(), r.cycles, to_string(rs.driver), r.failed, first.peak_rss_mb,
      last.peak_rss_mb, first.place_error_mm, last.place_error_mm);
  return r.failed == 0 ? kOk : kJobFailed;
}

}  // namespace

void add_soak_command(CLI::App& app, std::function<int()>& run) {
  auto o = std::make_shared<SoakOptions>();
  CLI::App* c = app.add_subcommand(
      "soak", "plan a scenario once, then execute it and return, cycle after cycle");
  c->add_option("scenario", o->scenario, "scenario YAML")->required()->check(CLI::ExistingFile);
  c->add_option("--cycles", o->cycles, "pick-and-place cycles (default 10)")
      ->check(whole_in(1, 100000));
  c->add_option("--driver", o->driver,
                "sim (the simulated arm, default) or hil (the firmware "
                "in the emulator on the simulated arm, real time)");
  c->add_option("--firmware", o->firmware, "hil: the firmware ELF (default: the built one)");
  c->add_option("--json", o->json, "soak report (JSON)")->check(file_name());
  c->add_option("--seed", o->seed, "planning seed (overrides the scenario's)")
      ->check(whole_in(0, 1000000000));
  c->add_flag("--quiet", o->quiet, "no line per cycle");
  c->callback([o, &run] { run = [o] { return soak_command(*o); }; });
}

}  // namespace armkit::cli
