#include "ik_cli.hpp"

#include <cstdio>
#include <iostream>
#include <memory>
#include <numbers>
#include "json.hpp"

#include "armkit/bench/ik_bench.hpp"
#include "armkit/bench/ik_completeness.hpp"
#include "armkit/bench/ik_plugin.hpp"
#include "armkit/bench/ik_tracking.hpp"
#include "armkit/core/paths.hpp"
#include "armkit/ik/ik.hpp"
#include "armkit/model/load.hpp"
#include "cli_checks.hpp"
#include "output_file.hpp"
#include "robot_cli.hpp"

namespace armkit::cli {

namespace {

int ik_bench(bench::IkBenchSettings a, const std::vector<std::string>& plugins,
             const std::string& json, const std::string& csv, const std::string& track,
             const bench::IkTrackingSettings& tracking,
             const bench::IkCompletenessSettings& completeness) {
  check_writable(json);
  check_writable(csv);
  check_writable(a.samples_out);
  for (const auto& spec : plugins) a.extra_solvers.push_back(bench::load_ik_plugin_spec(spec));
  if (track == "tracking") {
    const bench::IkTrackingResult r = bench::run_ik_tracking(a, tracking);
    bench::print_ik_tracking_table(tracking, r);
    if (!json.empty()) write_file(json, bench::ik_tracking_json(a, tracking, r));
    if (!csv.empty()) write_file(csv, bench::ik_tracking_csv(r));
    return kOk;
  }
  if (track == "completeness") {
    const bench::IkCompletenessResult r = bench::run_ik_completeness(a, completeness);
    bench::print_ik_completeness(r);
    if (!json.empty()) write_file(json, bench::ik_completeness_json(r));
    return kOk;
  }
  const bench::IkBenchResult r = bench::run_ik_bench(a);
  bench::print_ik_bench_table(a, r);
  if (!json.empty()) write_file(json, bench::ik_bench_json(a, r));
  if (!csv.empty()) write_file(csv, bench::ik_bench_csv(a, r));
  return kOk;
}

struct IkArgs {
  std::string robot, base, tip, solver = "armkit", mode = "closest";
  std::vector<double> xyz, rpy, seed;
  bool degrees = false, json = false, position_only = false;
  double budget_ms = 5.0;
};

int ik_one(const IkArgs& a) {
  auto path = resolve_robot_argument(a.robot);
  if (!path) throw FileError(a.robot + ": no such file or shipped robot");
  const RobotModelPtr model = load_robot(*path);
  const std::string base = a.base.empty() ? model->link(model->root_link()).name : a.base;
  const std::string tip = a.tip.empty() ? std::string("tool0") : a.tip;
  const KinematicChainPtr chain = KinematicChain::extract(model, base, tip);
  if (a.xyz.size() != 3) throw InvalidArgument("--xyz: expected 3 values (m)");
  if (!a.rpy.empty() && a.rpy.size() != 3) throw InvalidArgument("--rpy: expected 3 values");
  const double k = a.degrees ? std::numbers::pi / 180.0 : 1.0;
  Vec3 rpy = Vec3::Zero();
  if (!a.rpy.empty()) rpy = Vec3(a.rpy[0], a.rpy[1], a.rpy[2]) * k;
  const Pose target = pose_from_xyz_rpy(Vec3(a.xyz[0], a.xyz[1], a.xyz[2]), rpy);
  VecX seed = chain->neutral();
  if (!a.seed.empty()) {
    if (static_cast<int>(a.seed.size()) != chain->dof())
      throw InvalidArgument("--seed: expected " + std::to_string(chain->dof()) + " values");
    for (int i = 0; i < chain->dof(); ++i) seed[i] = a.seed[static_cast<size_t>(i)] * k;
  }
  IkSettings s;
  s.budget_s = a.budget_ms * 1e-3;
  s.mode = a.mode == "all"     ? IkMode::kAll
           : a.mode == "first" ? IkMode::kFirst
                               : IkMode::kClosestToSeed;
  if (a.position_only || a.rpy.empty()) s.tolerance = IkSettings::position_only();
  auto solver = make_ik_solver(a.solver, chain);
  const IkResult r = solver->solve(target, seed, s);
  nlohmann::json o = {{"status", r.solved()                           ? "solved"
                                 : r.status == IkStatus::kUnreachable ? "unreachable"
                                                                      : "no_solution_in_budget"},
                      {"solver", solver->name()},
                      {"elapsed_ms", r.elapsed_s * 1e3},
                      {"attempts", r.attempts}};
  std::vector<std::vector<double>> sols;
  for (const auto& q : (r.solutions.empty() && r.solved() ? std::vector<VecX>{r.q} : r.solutions)) {
    std::vector<double> v(q.data(), q.data() + q.size());
    for (auto& x : v) x /= k;
    sols.push_back(v);
  }
  if (r.solved()) o["q"] = std::vector<double>(sols.front());
  if (r.solved()) {
    std::vector<double> v(r.q.data(), r.q.data() + r.q.size());
    for (auto& x : v) x /= k;
    o["q"] = v;
  }
  o["solutions"] = sols;
  if (a.json) {
    std::cout << o.dump(2) << "\n";
  } else {
    std::printf("%s (%s, %.3f ms, %d attempts)\n", o["status"].get<std::string>().c_str(),
                solver->name().c_str(), r.elapsed_s * 1e3, r.attempts);
    if (r.solved()) {
      std::printf("  q (%s):", a.degrees ? "deg" : "rad");
      for (int i = 0; i < r.q.size(); ++i) std::printf(" %.6f", r.q[i] / k);
      std::printf("\n  %zu distinct solution(s)\n", r.solutions.size());
    }
  }
  return r.solved() ? kOk : kJobFailed;
}

}  // namespace

void add_ik_commands(CLI::App& app, std::function<int()>& run) {
  struct BenchArgs {
    bench::IkBenchSettings settings;
    std::string json, csv, track = "protocol-a";
    std::vector<std::string> plugins;
    bench::IkTrackingSettings tracking;
    bench::IkCompletenessSettings completeness;
  };
  auto args = std::make_shared<BenchArgs>();
  bench::IkBenchSettings* b = &args->settings;
  auto* cmd =
      app.add_subcommand("ik-bench", "IK benchmark, protocol A of BENCHMARKS.md, beside KDL");
  cmd->add_option("--urdf", b->urdf, "robot file (URDF, DH YAML or a shipped name)")->required();
  cmd->add_option("--base", b->base, "base link (default: root)");
  cmd->add_option("--tip", b->tip, "tip link (default: tool0)");
  cmd->add_option("--samples", b->samples, "number of random configurations (default 10000)");
  cmd->add_option("--budget-ms", b->budget_ms, "wall-clock budget per query (ms, default 5)");
  cmd->add_option("--seed-mode", b->seed_mode,
                  "nominal (mid-limits), random or tracking (truth + 0.05 rad)");
  cmd->add_option(
         "--solvers", b->solvers,
         "comma-separated subset (armkit,lm,lm_free,slsqp,analytic,search,general_6r,pinv,jt,"
         "kdl_nr_jl,kdl_lma)")
      ->delimiter(',');
  cmd->add_option("--plugin", args->plugins,
                  "LIB.so[:NAME]: an IK plugin (armkit/ik/plugin.h) measured beside the solvers, "
                  "NAME its row (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--track", args->track,
                  "protocol-a (default), tracking (continuous paths, each query seeded by the "
                  "last answer: per-step joint jumps, branch changes) or completeness (the "
                  "all-solutions solver against --restarts numerical runs on --poses poses)")
      ->check(CLI::IsMember({"protocol-a", "tracking", "completeness"}));
  cmd->add_option("--paths", args->tracking.paths, "tracking: paths per family (default 20)")
      ->check(whole_in(1, 100000));
  cmd->add_option("--scene", b->scene,
                  "collision-aware track: a MoveIt scene YAML; only collision-free answers (exact "
                  "meshes) count")
      ->check(CLI::ExistingFile);
  cmd->add_option("--srdf", b->srdf, "with --scene: the SRDF's allowed-collision matrix")
      ->check(CLI::ExistingFile);
  cmd->add_option("--poses", args->completeness.poses, "completeness: poses (default 20)")
      ->check(whole_in(1, 100000));
  cmd->add_option("--restarts", args->completeness.restarts,
                  "completeness: numerical runs per pose (default 1000)")
      ->check(whole_in(1, 10000000));
  cmd->add_option("--tolerance", b->tolerance,
                  "per-component pose tolerance (m and rad, default 1e-5)");
  cmd->add_option(
      "--rot-tolerance", b->rot_tolerance,
      "rotation tolerance (rad) when it differs, e.g. the loose track: --tolerance 1e-3 "
      "--rot-tolerance 1e-2");
  cmd->add_option("--threads", b->threads,
                  "extension: thread scaling with 1, 2, 4 ... up to N threads")
      ->check(whole_in(1, 256));
  cmd->add_option("--rng-seed", b->seed,
                  "seed of the sample set and the solvers' restarts (default 42)");
  cmd->add_option("--json", args->json, "write results as JSON")->check(file_name());
  cmd->add_option("--csv", args->csv, "write results as CSV")->check(file_name());
  cmd->add_option("--csv-format", b->csv_format,
                  "summary (a row per solver, default) or picknik (a row per query, the columns "
                  "of PickNik's ik_benchmarking)");
  cmd->add_option("--samples-in", b->samples_in,
                  "read the configurations from a file (one per line)");
  cmd->add_option("--samples-out", b->samples_out, "write the configurations to a file");
  cmd->add_flag("--budget-sweep", b->budget_sweep,
                "extension: armkit's success vs budget 0.5–50 ms");
  cmd->add_flag("--all-branches", b->all_branches,
                "extension: analytic all-branch coverage and time");
  cmd->add_flag("--quiet", b->quiet, "no progress bar");
  cmd->callback([&run, args] {
    run = [=] {
      return ik_bench(args->settings, args->plugins, args->json, args->csv, args->track,
                      args->tracking, args->completeness);
    };
  });

  auto i = std::make_shared<IkArgs>();
  auto* one = app.add_subcommand("ik", "solve IK for one TCP pose");
  one->add_option("ROBOT", i->robot, "robot file or shipped name")->required();
  one->add_option("--base", i->base, "base link (default: root)");
  one->add_option("--tip", i->tip, "tip link (default: tool0)");
  one->add_option("--xyz", i->xyz, "TCP position (m)")->required()->delimiter(',');
  one->add_option("--rpy", i->rpy,
                  "TCP roll, pitch, yaw (rad, or deg with --deg); omit for position only")
      ->delimiter(',');
  one->add_option("--seed", i->seed, "seed configuration (default: mid-limits)")->delimiter(',');
  one->add_option("--solver", i->solver, "armkit, lm, lm_free, slsqp, analytic, jt, pinv");
  one->add_option("--mode", i->mode, "first, closest (default) or all")
      ->check(CLI::IsMember({"first", "closest", "all"}));
  one->add_option("--budget-ms", i->budget_ms, "budget (ms)");
  one->add_flag("--deg", i->degrees, "angles in degrees");
  one->add_flag("--json", i->json, "print JSON");
  one->callback([&run, i] { run = [=] { return ik_one(*i); }; });
}

}  // namespace armkit::cli
