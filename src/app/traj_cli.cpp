// Trajectory commands: `traj-bench` (BENCHMARKS.md §3) and `traj-time` (time a waypoint file).

#include "traj_cli.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "armkit/bench/traj_bench.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/paths.hpp"
#include "armkit/kinematics/chain.hpp"
#include "armkit/model/load.hpp"
#include "armkit/trajectory/time_parameterization.hpp"
#include "armkit/trajectory/trajectory_io.hpp"
#include "cli_checks.hpp"
#include "number.hpp"
#include "output_file.hpp"
#include "robot_cli.hpp"

namespace armkit::cli {
namespace {

using detail::num_text;

int traj_bench(const bench::TrajBenchSettings& opt, const std::string& json_out) {
  const bench::TrajBenchResult r = bench::run_traj_bench(opt);
  bench::print_traj_bench(opt, r);
  if (!json_out.empty()) write_file(json_out, bench::traj_bench_json(opt, r));
  return kOk;
}

// Waypoints read from a CSV file, with the line of each.
struct Waypoints {
  MatX P;                  // one column per waypoint
  std::vector<int> lines;  // the file line of each column
  std::vector<std::string> names;
};

constexpr std::size_t kMaxWaypoints = 1000000;
constexpr std::size_t kMaxColumns = 64;

// `cell` (spaces around it ignored) as a whole number; nullopt when any of it is not a number.
std::optional<double> csv_number(const std::string& cell) {
  const auto first = cell.find_first_not_of(" \t\r");
  if (first == std::string::npos) return std::nullopt;
  const auto last = cell.find_last_not_of(" \t\r");
  const std::string t = cell.substr(first, last - first + 1);
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size()) return std::nullopt;
  return v;
}

// Waypoints from CSV: one waypoint per line, comma-separated numbers, every cell a whole finite
// number; a first line of names only (no cell a number) is taken as joint names.
Waypoints read_waypoints_csv(const std::string& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw FileError(file + ": cannot read (it is a directory)");
  std::ifstream in(file);
  if (!in) throw FileError(file + ": cannot open");
  Waypoints w;
  std::vector<std::vector<double>> rows;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() > kMaxColumns)
      throw ParseError({file, lineno, 0}, "more than " + std::to_string(kMaxColumns) + " values");
    std::vector<double> row;
    std::size_t numbers = 0;
    for (const auto& c : cells)
      if (const auto v = csv_number(c)) {
        row.push_back(*v);
        ++numbers;
      }
    if (numbers == 0 && rows.empty() && w.names.empty()) {
      w.names = cells;
      continue;
    }
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const auto v = csv_number(cells[i]);
      if (!v)
        throw ParseError({file, lineno, 0}, "value " + std::to_string(i + 1) +
                                                ": expected a number, found '" + cells[i] + "'");
      if (!std::isfinite(*v))
        throw ParseError({file, lineno, 0}, "value " + std::to_string(i + 1) +
                                                ": expected a finite number, found '" + cells[i] +
                                                "'");
    }
    if (!rows.empty() && row.size() != rows[0].size())
      throw ParseError({file, lineno, 0}, "expected " + std::to_string(rows[0].size()) +
                                              " values, found " + std::to_string(row.size()));
    if (rows.size() == kMaxWaypoints)
      throw ParseError({file, lineno, 0},
                       "more than " + std::to_string(kMaxWaypoints) + " waypoints");
    rows.push_back(row);
    w.lines.push_back(lineno);
  }
  if (rows.empty()) throw ParseError({file, lineno, 0}, "no waypoints");
  w.P.resize(static_cast<Eigen::Index>(rows[0].size()), static_cast<Eigen::Index>(rows.size()));
  for (size_t c = 0; c < rows.size(); ++c)
    for (size_t r = 0; r < rows[c].size(); ++r)
      w.P(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[c][r];
  return w;
}

// Every waypoint has one value per joint of `chain`, within the joint's limits.
// @throws ParseError at the waypoint's line.
void check_waypoints(const std::string& file, const Waypoints& w, const KinematicChain& chain) {
  const std::vector<std::string> names = limits_from_chain(chain).joint_names;
  if (w.P.rows() != chain.dof())
    throw ParseError({file, w.lines.front(), 0}, "expected " + std::to_string(chain.dof()) +
                                                     " values (one per joint), found " +
                                                     std::to_string(w.P.rows()));
  constexpr double kTolerance = 1e-9;  // rad or m: a limit written out and read back
  for (Eigen::Index c = 0; c < w.P.cols(); ++c)
    for (Eigen::Index j = 0; j < w.P.rows(); ++j) {
      const double v = w.P(j, c), lo = chain.lower()[j], hi = chain.upper()[j];
      if (v < lo - kTolerance || v > hi + kTolerance)
        throw ParseError({file, w.lines[static_cast<size_t>(c)], 0},
                         "joint '" + names[static_cast<size_t>(j)] + "' at " + num_text(v) +
                             " is outside its limits [" + num_text(lo) + ", " + num_text(hi) + "]");
    }
}

struct TimeOptions {
  std::string waypoints, robot = "mega6", method = "armkit", out, yaml, csv;
  double velocity_scaling = 1.0, acceleration_scaling = 1.0, rate = 0.0;
};

int traj_time(const TimeOptions& o) {
  check_not_input({o.waypoints}, {o.out, o.yaml, o.csv});
  for (const auto& out : {o.out, o.yaml, o.csv}) check_writable(out);
  const Waypoints w = read_waypoints_csv(o.waypoints);
  const MatX& P = w.P;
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
