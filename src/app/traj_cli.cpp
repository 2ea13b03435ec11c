// Trajectory commands: `traj-bench` (BENCHMARKS.md §3) and `traj-time` (time a waypoint file).

#include "traj_cli.hpp"

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "armkit/bench/traj_bench.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/paths.hpp"
#include "armkit/kinematics/chain.hpp"
#include "armkit/model/load.hpp"
#include "armkit/trajectory/time_parameterization.hpp"
#include "armkit/trajectory/trajectory_io.hpp"
#include "armkit/trajectory/waypoints_csv.hpp"
#include "cli_checks.hpp"
#include "output_file.hpp"
#include "robot_cli.hpp"

namespace armkit::cli {
namespace {

int traj_bench(const bench::TrajBenchSettings& opt, const std::string& json_out) {
  const bench::TrajBenchResult r = bench::run_traj_bench(opt);
  bench::print_traj_bench(opt, r);
  if (!json_out.empty()) write_file(json_out, bench::traj_bench_json(opt, r));
  return kOk;
}

struct TimeOptions {
  std::string waypoints, robot = "mega6", method = "armkit", out, yaml, csv;
  double velocity_scaling = 1.0, acceleration_scaling = 1.0, rate = 0.0;
};

int traj_time(const TimeOptions& o) {
  check_not_input({o.waypoints}, {o.out, o.yaml, o.csv});
  for (const auto& out : {o.out, o.yaml, o.csv}) check_writable(out);
  const WaypointTable w = read_waypoints_csv(o.waypoints);
  const MatX& P = w.positions;
  const std::vector<std::string>& names = w.names;
  const auto path = resolve_robot_argument(o.robot);
  if (!path) throw FileError(o.robot + ": no such file, and no shipped robot of that name");
  LoadOptions lo;
  lo.require_meshes = false;
  check_not_input({path->string()}, {o.out, o.yaml, o.csv});
  const RobotModelPtr m = load_robot(*path, lo);
  std::shared_ptr<const KinematicChain> chain;
  try {
    chain = KinematicChain::extract(m, m->link(m->root_link()).name,
                                    m->find_link("tool0") ? "tool0" : m->links().back().name);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(path->string() + ": " + e.what());
  }
  check_waypoints(o.waypoints, w, *chain);
  TrajectoryLimits L = limits_from_chain(*chain);
  if (!names.empty() && static_cast<int>(names.size()) == L.dof()) L.joint_names = names;
  TimingSettings ts;
  ts.velocity_scaling = o.velocity_scaling;
  ts.acceleration_scaling = o.acceleration_scaling;
  TimingResult r;
  try {
    r = make_time_parameterizer(o.method)->compute(P, L, ts);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(o.waypoints + ": " + e.what());
  }
  std::printf("%s: %s, duration %.6f s, %d knots, max violation %.1e, %.3f ms (%s)\n",
              o.method.c_str(), to_string(r.status), r.trajectory.duration(),
              r.diagnostics.num_knots, r.diagnostics.max_violation, 1e3 * r.diagnostics.elapsed,
              r.diagnostics.message.c_str());
  if (!r.ok()) return kJobFailed;
  TrajectoryLimits used = L;
  used.velocity *= ts.velocity_scaling;
  used.acceleration *= ts.acceleration_scaling;
  if (!o.out.empty()) write_trajectory_json(o.out, r.trajectory, used);
  if (!o.yaml.empty()) write_file(o.yaml, to_joint_trajectory_yaml(r.trajectory));
  if (!o.csv.empty()) write_file(o.csv, to_trajectory_csv(r.trajectory, o.rate));
  return kOk;
}

}  // namespace

void add_trajectory_commands(CLI::App& app, std::function<int()>& run) {
  struct BenchOptions {
    bench::TrajBenchSettings settings;
    std::string json_out;
  };
  auto bench_opt = std::make_shared<BenchOptions>();
  bench::TrajBenchSettings* bench = &bench_opt->settings;
  CLI::App* b = app.add_subcommand(
      "traj-bench",
      "time-parameterisation benchmark (BENCHMARKS.md section 3): every method on "
      "closed-form, random mega6 and edge-case paths vs the time-optimal reference");
  b->add_option("--paths", bench->paths,
                "'builtin' and/or JSON path files ({\"robot\"|\"limits\", \"paths\"})")
      ->expected(1, -1);
  b->add_option("--json", bench_opt->json_out, "write the results as JSON to this file");
  b->add_flag("--smoke", bench->smoke, "a small fast subset (CI)");
  b->add_flag("--per-path", bench->per_path, "print one line per path and method");
  b->add_option("--grid", bench->grid_points, "reference grid points (>= 1000)")
      ->check(CLI::Range(1000, 1000000));
  b->callback([bench_opt, &run] {
    run = [bench_opt] { return traj_bench(bench_opt->settings, bench_opt->json_out); };
  });

  auto topt = std::make_shared<TimeOptions>();
  CLI::App* t = app.add_subcommand("traj-time",
                                   "time a waypoint CSV for a robot and write the "
                                   "trajectory (JSON, ROS JointTrajectory YAML, CSV)");
  t->add_option("WAYPOINTS", topt->waypoints, "CSV, one waypoint per line (rad)")->required();
  t->add_option("--robot", topt->robot, "URDF/DH file or shipped robot name (default mega6)");
  std::string methods;
  for (const auto& n : time_parameterizer_names()) methods += (methods.empty() ? "" : ", ") + n;
  t->add_option("--method", topt->method, "one of: " + methods);
  t->add_option("-o,--output", topt->out, "trajectory JSON file");
  t->add_option("--yaml", topt->yaml, "ROS trajectory_msgs/JointTrajectory YAML file");
  t->add_option("--csv", topt->csv, "CSV file (knots, or samples with --rate)");
  t->add_option("--rate", topt->rate, "CSV sample rate (Hz); 0 = knots")
      ->check(CLI::NonNegativeNumber);
  t->add_option("--velocity-scaling", topt->velocity_scaling, "factor in [0.001, 1]")
      ->check(number_in(1e-3, 1.0));
  t->add_option("--acceleration-scaling", topt->acceleration_scaling, "factor in [0.001, 1]")
      ->check(number_in(1e-3, 1.0));
  t->callback([topt, &run] { run = [topt] { return traj_time(*topt); }; });
}

}  // namespace armkit::cli
