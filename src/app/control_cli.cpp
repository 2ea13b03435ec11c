// `armkit execute PLAN.json`, `armkit run SCENARIO.yaml` and `armkit control-bench`.

#include "control_cli.hpp"

#include <unistd.h>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "armkit/control/executor.hpp"
#include "armkit/core/error.hpp"
#include "armkit/execution/rig.hpp"
#include "armkit/plan/plan_io.hpp"
#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"
#include "cli_checks.hpp"
#include "control_bench.hpp"
#include "firmware_cli.hpp"
#include "output_file.hpp"
#include "robot_cli.hpp"

namespace armkit::cli {
namespace {

struct ExecuteOptions {
  std::string plan, scenario, plan_out;
  std::string driver = "sim";
  std::string port, firmware;
  int baud = 1000000;
  std::string controller = "hybrid";
  std::string arm = "nominal";
  std::optional<std::string> calibration;
  std::optional<int> unit;
  std::optional<double> payload;
  std::string log, json;
  std::int64_t seed = -1;
  bool quiet = false;
};

RigSettings rig_settings(const ExecuteOptions& o) {
  RigSettings rs;
  rs.driver = rig_driver_from_string(o.driver);
  rs.port = o.port;
  rs.baud = o.baud;
  rs.controller = controller_kind_from_string(o.controller);
  if (o.seed >= 0) rs.noise_seed = static_cast<std::uint64_t>(o.seed);
  const bool hil = rs.driver == RigDriver::kEmulator;  // the firmware's sweep: joints at most
  if (o.arm == "as-built")
    rs.as_built =
        RigUnit{o.unit.value_or(1), 1, o.calibration.value_or(hil ? "joints" : "kinematic")};
  else if (o.arm != "nominal")
    throw InvalidArgument("execute: --arm: expected nominal or as-built, got '" + o.arm + "'");
  else if (o.unit || o.calibration)
    throw InvalidArgument("execute: --unit and --calibration need --arm as-built");
  if (rs.driver == RigDriver::kEmulator) rs.firmware = built_firmware(o.firmware, ".elf");
  return rs;
}

int execute(const Plan& plan, const std::string& name, const ExecuteOptions& o) {
  check_writable(o.json);
  const RigSettings rs = rig_settings(o);
  if (o.payload && !(*o.payload >= 0 && *o.payload <= 10))
    throw InvalidArgument("execute: --payload must be within 0..10 kg");
  ExecutionRig rig = make_rig(plan, rs);
  if (!rig.drive_note.empty()) std::fprintf(stderr, "armkit: %s\n", rig.drive_note.c_str());
  if (!rig.unit_note.empty()) std::fprintf(stderr, "armkit: %s\n", rig.unit_note.c_str());
  if (!rig.world_note.empty() && !o.quiet)
    std::fprintf(stderr, "armkit: %s\n", rig.world_note.c_str());
  ExecutorSettings es;
  es.payload_kg = o.payload;
  std::optional<TempFile> log;  // put in place when the run ends
  if (!o.log.empty()) es.log = &log.emplace(o.log).stream();
  const bool live = !o.quiet && ::isatty(2);
  if (!o.quiet)
    es.progress = [live](const ExecutionProgress& p) {
      if (!live) return;
      std::fprintf(stderr, "\r[%5.1f/%5.1f s] step %2d/%d %-9s max error %5.2f deg ", p.time_s,
                   p.duration_s, p.step, p.steps, p.kind, p.max_error_rad * 57.29577951308232);
    };
  const ExecutionReport r = armkit::execute(plan, rig, es);
  if (live) std::fprintf(stderr, "\n");
  if (!o.json.empty()) write_file(o.json, report_to_json(r));
  if (log) log->commit();
  if (!o.quiet) {
    std::printf("%s with the %s controller (on the %s) on the %s%s\n", name.c_str(),
                to_string(rig.controller_kind), rig.controller_location.c_str(),
                rs.driver == RigDriver::kSim        ? "simulated arm"
                : rs.driver == RigDriver::kEmulator ? "firmware in the emulator"
                                                    : o.port.c_str(),
                o.payload ? (", payload " + std::to_string(*o.payload) + " kg").c_str() : "");
    std::fputs(report_summary(r).c_str(), stdout);
  }
  return r.completed ? kOk : kJobFailed;
}

int run_command(const ExecuteOptions& o) {
  check_writable(o.plan_out);
  check_writable(o.json);
  check_writable(o.log);
  check_not_input({o.scenario}, {o.plan_out, o.json, o.log});
  const Scenario s = load_scenario(o.scenario);
  check_execution_needs(s.robot_file, rig_settings(o));  // before the planning, not after it
  ScenarioPlanOptions po;
  if (o.seed >= 0) po.seed = static_cast<std::uint64_t>(o.seed);
  const Plan plan = plan_scenario(s, po);
  if (!o.plan_out.empty()) write_plan_file(o.plan_out, plan);
  std::printf("%s: %s, %zu segments, %.1f ms planning, %.2f s of motion\n", o.scenario.c_str(),
              plan.success ? "planned" : "FAILED", plan.segments.size(), plan.planning_s * 1e3,
              plan.motion_s);
  if (!plan.success) {
    if (plan.failure)
      std::fprintf(stderr, "armkit: task %d ('%s'), %s: %s\n", plan.failure->task,
                   plan.failure->object.c_str(), plan.failure->stage.c_str(),
                   plan.failure->reason.c_str());
    return kJobFailed;
  }
  return execute(plan, o.scenario, o);
}

void add_execute_options(CLI::App* c, ExecuteOptions& o) {
  c->add_option("--driver", o.driver,
                "hardware: sim (the simulated arm, default), serial, or hil (the firmware in "
                "simavr on the simulated arm, in lockstep; also called emulator)");
  c->add_option("--firmware", o.firmware, "emulator: the firmware ELF (default: the built one)");
  c->add_option("--port", o.port, "serial: the port (/dev/ttyACM0, or the pty of `armkit hil`)");
  c->add_option("--baud", o.baud, "serial: baud rate (default 1000000)");
  c->add_option("--controller", o.controller,
                "open-loop, pid or hybrid (default); runs on the host for sim, on the device for "
                "serial and hil");
  c->add_option("--arm", o.arm,
                "sim: nominal (default) or as-built (a drawn unit, as control-bench)");
  c->add_option("--unit", o.unit, "as-built: which unit of control-bench's family (default 1)");
  c->add_option("--calibration", o.calibration, "as-built: kinematic (default), joints or none");
  c->add_option("--payload", o.payload, "mass of every held object (kg), overriding the plan's")
      ->check(number_in(0.0, 10.0));
  c->add_option("--log", o.log, "CSV of every control period")->check(file_name());
  c->add_option("--json", o.json, "execution report (JSON)")->check(file_name());
  c->add_option("--seed", o.seed, "sensor-noise seed");
  c->add_flag("--quiet", o.quiet, "no progress line and no summary");
}

}  // namespace

void add_control_commands(CLI::App& app, std::function<int()>& run) {
  auto e = std::make_shared<ExecuteOptions>();
  CLI::App* ex =
      app.add_subcommand("execute", "execute a plan file on an arm (simulated by default)");
  ex->add_option("plan", e->plan, "plan file from `armkit plan`")
      ->required()
      ->check(CLI::ExistingFile);
  add_execute_options(ex, *e);
  ex->callback([e, &run] {
    run = [e] {
      check_not_input({e->plan}, {e->log, e->json});
      return execute(read_plan_file(e->plan), e->plan, *e);
    };
  });

  auto r = std::make_shared<ExecuteOptions>();
  CLI::App* rn = app.add_subcommand("run", "plan a scenario, then execute it on the simulated arm");
  rn->add_option("scenario", r->scenario, "scenario YAML")->required()->check(CLI::ExistingFile);
  rn->add_option("-o,--plan-output", r->plan_out, "also write the plan file")->check(file_name());
  add_execute_options(rn, *r);
  rn->callback([r, &run] { run = [r] { return run_command(*r); }; });

  add_control_bench_command(app, run);
}

}  // namespace armkit::cli
