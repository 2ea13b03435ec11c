// Planning commands: `plan-bench` (BENCHMARKS.md §2), `plan-request` and `collision-bench`.

#include "plan_cli.hpp"

#include <cstdio>
#include <iostream>
#include <limits>
#include <memory>
#include "json.hpp"

#include "armkit/bench/plan_bench.hpp"
#include "armkit/core/error.hpp"
#include "armkit/planning/moveit_request.hpp"
#include "armkit/planning/planner.hpp"
#include "cli_checks.hpp"
#include "output_file.hpp"
#include "robot_cli.hpp"

namespace armkit::cli {
namespace {

using nlohmann::json;

struct PlanBenchOptions {
  bench::PlanBenchSettings settings;
  std::string json_out, ompl_log;
};

int plan_bench(const PlanBenchOptions& o) {
  const bench::PlanBenchSettings& s = o.settings;
  check_writable(o.json_out);  // before the run, not after it
  check_writable(o.ompl_log);
  const bench::PlanBenchResult r = bench::run_plan_bench(s);
  // Both files are written, and the table printed, before any error is reported.
  std::string write_error;
  try {
    if (!o.json_out.empty()) write_file(o.json_out, bench::plan_bench_json(s, r));
  } catch (const FileError& e) {
    write_error = e.what();
  }
  try {
    if (!o.ompl_log.empty()) write_file(o.ompl_log, bench::plan_bench_ompl_log(s, r));
  } catch (const FileError& e) {
    write_error += (write_error.empty() ? "" : "; ") + std::string(e.what());
  }
  if (!s.quiet && r.valid > 0) bench::print_plan_bench_table(s, r);
  if (!write_error.empty()) throw FileError(write_error);
  if (r.valid == 0) {
    std::fprintf(stderr,
                 "plan-bench: none of the %zu problems is valid (each start or goal is out of "
                 "limits or in collision; see \"invalid\" in the JSON), nothing was planned\n",
                 r.problems);
    return kBadInput;
  }
  return kOk;
}

struct PlanRequestOptions {
  std::string robot, srdf, scene, request, planner = "armkit", json_out;
  double time_limit = 1.0, resolution = 0.01, dense_step = 0.0;
  std::int64_t seed = -1;
  bool sampled_check = false;
};

int plan_request(const PlanRequestOptions& o) {
  check_writable(o.json_out);
  const MoveItRobot robot = bench::load_planning_robot(o.robot, o.srdf);
  auto [scene, group, start, goal] = load_moveit_problem(robot, o.scene, o.request);
  MotionPlanner planner(*scene, group);
  PlannerSettings ps;
  ps.planner = o.planner;
  ps.time_limit_s = o.time_limit;
  ps.resolution_rad = o.resolution;
  ps.certify = !o.sampled_check;
  if (o.seed >= 0) ps.seed = static_cast<std::uint64_t>(o.seed);
  const PlanResult r = planner.plan(start, {goal}, ps);
  // Whether the path is certified and the clearance it is proven to keep, checked afresh.
  bench::PlanBenchSettings inspect;
  inspect.dense_step = o.dense_step;
  bench::PlanRun run;
  if (r.success()) bench::inspect_path(*scene, r.path, inspect, run);
  json out;
  out["status"] = to_string(r.status);
  out["message"] = r.message;
  out["time_ms"] = r.total_s * 1e3;
  out["checks"] = r.checks;
  out["resolution_rad"] = o.resolution;
  json coll = json::array();
  for (const auto& p : r.collisions) coll.push_back({p.first, p.second});
  out["collisions"] = coll;
  json names = json::array();
  for (int j : robot.model->position_joints()) names.push_back(robot.model->joint(j).name);
  out["joint_names"] = names;
  json path = json::array();
  for (const auto& q : r.path) path.push_back(std::vector<double>(q.data(), q.data() + q.size()));
  out["path"] = path;
  out["length_rad"] = r.length;
  out["certified"] = run.certified;
  out["min_clearance_m"] = run.clearance_m;
  if (run.dense_touch >= 0) out["dense_touch"] = run.dense_touch > 0;
  if (!o.json_out.empty()) write_file(o.json_out, out.dump(2) + "\n");
  std::printf("%s: %s in %.3f ms, %zu waypoints, length %.3f rad, %s, clearance %.4f m%s%s%s\n",
              o.request.c_str(), to_string(r.status), r.total_s * 1e3, r.path.size(), r.length,
              run.certified ? "certified" : "not certified", run.clearance_m,
              run.dense_touch > 0 ? ", dense sampling touches" : "", r.message.empty() ? "" : " — ",
              r.message.c_str());
  // A path the dense check finds touching fails the run.
  return r.success() && run.dense_touch <= 0 ? kOk : kJobFailed;
}

struct CollisionBenchOptions {
  bench::CollisionBenchSettings settings;
  std::string json_out;
  bool quiet = false;
};

int collision_bench(const CollisionBenchOptions& o) {
  check_writable(o.json_out);
  const bench::CollisionBenchResult r = bench::run_collision_bench(o.settings);
  const std::string text = bench::collision_bench_json(r);
  if (!o.json_out.empty()) write_file(o.json_out, text + "\n");
  if (!o.quiet) std::cout << text << "\n";
  return r.disagreements == 0 ? kOk : kJobFailed;
}

}  // namespace

void add_planning_commands(CLI::App& app, std::function<int()>& run) {
  auto o = std::make_shared<PlanBenchOptions>();
  bench::PlanBenchSettings& ps = o->settings;
  CLI::App* b = app.add_subcommand(
      "plan-bench", "benchmark motion planning on MotionBenchMaker problems (BENCHMARKS.md §2)");
  b->add_option("--robot", ps.robot, "robot URDF")->required()->check(CLI::ExistingFile);
  b->add_option("--srdf", ps.srdf, "SRDF (groups, disabled collision pairs)")
      ->check(CLI::ExistingFile);
  b->add_option("--problems", ps.problems, "folders of sceneNNNN.yaml + requestNNNN.yaml")
      ->required();
  b->add_option("--seeds", ps.seeds,
                "runs per problem and planner (run k of a problem is seeded from k and the "
                "problem's name)")
      ->check(whole_in(1, 100000));
  b->add_option("--time-limit", ps.time_limit, "seconds per run")
      ->check(number_in(0.0, 3600.0, true));
  b->add_option("--resolution", ps.resolution, "joint step of the strict re-check (rad)")
      ->check(number_in(kMinResolution, 0.01));
  b->add_option("--planners", ps.planners, "comma-separated planner names (default armkit)");
  b->add_option("--max-problems", ps.max_per_dir, "at most this many problems per folder (0: all)")
      ->check(whole_in(0, 1000000));
  b->add_flag("--no-peer", ps.no_peer, "skip the OMPL RRTConnect peer");
  b->add_flag("--fcl-peer", ps.fcl_peer,
              "also run the peer on a plain FCL checker set up as MoveIt's (slow)");
  b->add_option("--json", o->json_out, "write results as JSON")->check(file_name());
  b->add_option("--ompl-log", o->ompl_log, "write OMPL's benchmark .log (Planner Arena)")
      ->check(file_name());
  b->add_flag("--quiet", ps.quiet, "no progress or table");
  b->add_flag("--compare-sampled", ps.compare_sampled,
              "also run each planner with the sampled final check (NAME_sampled)");
  b->add_option("--dense-check", ps.dense_step, "sample every path with plain FCL at this step")
      ->check(number_in(kMinResolution, 0.01));
  b->add_flag("!--no-clearance", ps.clearance, "skip the certified clearance of each path");
  b->callback([o, &run] { run = [o] { return plan_bench(*o); }; });

  auto q = std::make_shared<PlanRequestOptions>();
  CLI::App* pr = app.add_subcommand(
      "plan-request", "plan one MoveIt motion-plan request in a MoveIt planning scene");
  pr->add_option("--robot", q->robot, "robot URDF")->required()->check(CLI::ExistingFile);
  pr->add_option("--srdf", q->srdf, "SRDF (groups, disabled collision pairs)")
      ->check(CLI::ExistingFile);
  pr->add_option("--scene", q->scene, "planning-scene YAML")->required()->check(CLI::ExistingFile);
  pr->add_option("--request", q->request, "motion-plan-request YAML")
      ->required()
      ->check(CLI::ExistingFile);
  pr->add_option("--planner", q->planner, "planner name (default armkit)");
  pr->add_option("--time-limit", q->time_limit, "seconds")->check(number_in(0.0, 3600.0, true));
  pr->add_option("--resolution", q->resolution, "joint step of the re-check (rad)")
      ->check(number_in(kMinResolution, 0.01));
  pr->add_option("--seed", q->seed, "deterministic run with this seed")
      ->check(whole_in(0, std::numeric_limits<std::int64_t>::max()));
  pr->add_option("--json", q->json_out, "write the status and path as JSON")->check(file_name());
  pr->add_flag("--sampled-check", q->sampled_check, "final check sampled, not certified");
  pr->add_option("--dense-check", q->dense_step,
                 "sample the path with plain FCL at this step (a contact fails the run)")
      ->check(number_in(kMinResolution, 0.01));
  pr->callback([q, &run] { run = [q] { return plan_request(*q); }; });

  auto c = std::make_shared<CollisionBenchOptions>();
  bench::CollisionBenchSettings& cs = c->settings;
  CLI::App* cb = app.add_subcommand(
      "collision-bench", "validity checks per second in planning scenes, beside plain FCL");
  cb->add_option("--robot", cs.robot, "robot URDF")->required()->check(CLI::ExistingFile);
  cb->add_option("--srdf", cs.srdf, "SRDF (disabled collision pairs)")->check(CLI::ExistingFile);
  cb->add_option("--problems", cs.problems, "folders of sceneNNNN.yaml files")->required();
  cb->add_option("--samples", cs.samples, "random configurations per scene")
      ->check(whole_in(1, 10000000));
  cb->add_option("--max-problems", cs.max_per_dir, "scenes per folder (default 10; 0: all)")
      ->check(whole_in(0, 1000000));
  cb->add_option("--segments", cs.segments, "straight segments per scene, sampled and certified")
      ->check(whole_in(0, 1000000));
  cb->add_option("--json", c->json_out, "write results as JSON")->check(file_name());
  cb->add_flag("--quiet", c->quiet, "no output");
  cb->callback([c, &run] { run = [c] { return collision_bench(*c); }; });
}

}  // namespace armkit::cli
