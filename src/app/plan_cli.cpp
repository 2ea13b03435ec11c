// Planning commands: `plan-bench` (BENCHMARKS.md §2) and `collision-bench`.

#include "plan_cli.hpp"

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>

#include "armkit/collision/collision_scene.hpp"
#include "armkit/collision/fcl_baseline.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/random.hpp"
#include "armkit/core/version.hpp"
#include "armkit/model/load.hpp"
#include "armkit/model/moveit_scene.hpp"
#include "armkit/model/srdf.hpp"
#include "armkit/planning/planner.hpp"
#include "cli_checks.hpp"
#include "ompl_log.hpp"
#include "output_file.hpp"
#include "robot_cli.hpp"
#include "stats.hpp"

namespace armkit::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

/// The peer: plain OMPL RRTConnect with MoveIt's defaults (range chosen by OMPL, discrete motion
/// checks at 0.005 of the space's extent, OMPL's path simplifier) on armkit's collision checker.
constexpr const char* kPeerName = "ompl_rrtconnect_moveit";
constexpr double kMoveItSegmentFraction = 0.005;
/// With --fcl-peer, the same peer on a plain FCL checker set up as MoveIt's FCL plugin is
/// (FclBaselineChecker): the whole MoveIt-like stack, as BENCHMARKS.md's anchor measured it.
constexpr const char* kFclPeerName = "ompl_rrtconnect_moveit_fcl";

struct Robot {
  RobotModelPtr model;
  std::optional<Srdf> srdf;
  AllowedCollisionMatrix acm;
  CollisionModelPtr collision;  // shared by the scenes of every problem
};

Robot load_robot_for_planning(const std::string& urdf, const std::string& srdf_file) {
  Robot r;
  r.model = load_urdf(urdf);
  if (!srdf_file.empty()) {
    r.srdf = load_srdf(srdf_file);
    for (const auto& w : validate_srdf(*r.model, *r.srdf))
      std::fprintf(stderr, "armkit: warning: %s\n", w.c_str());
    r.acm = AllowedCollisionMatrix::from_srdf(*r.model, *r.srdf);
  } else {
    r.acm = compute_acm(r.model);
  }
  r.collision = std::make_shared<const CollisionModel>(r.model, r.acm);
  return r;
}

struct Problem {
  std::string family;  // folder name
  std::string name;    // family/NNNN
  fs::path scene, request;
};

/// The planner's seed for run `seed` of a problem: SplitMix64 of the seed and the problem's name
/// (FNV-1a), so that every problem of a seed draws from a stream of its own (with one seed for
/// all, a seed's median is one stream's luck, not a sample of independent runs).
std::uint64_t problem_seed(int seed, const std::string& name) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const unsigned char ch : name) h = (h ^ ch) * 0x100000001b3ull;
  SplitMix64 mix{h ^ static_cast<std::uint64_t>(seed)};
  return mix.next();
}

std::vector<Problem> find_problems(const std::vector<std::string>& dirs, int max_per_dir) {
  std::vector<Problem> out;
  std::vector<fs::path> seen;
  for (const auto& d : dirs) {
    const fs::path dir(d);
    if (!fs::is_directory(dir)) throw FileError(d + ": not a directory of planning problems");
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(dir, ec);
    if (std::find(seen.begin(), seen.end(), canonical) != seen.end())
      throw InvalidArgument("--problems: " + d + " is given twice");
    seen.push_back(canonical);
    std::vector<fs::path> requests;
    for (const auto& e : fs::directory_iterator(dir)) {
      const auto n = e.path().filename().string();
      if (n.rfind("request", 0) == 0 && e.path().extension() == ".yaml")
        requests.push_back(e.path());
    }
    std::sort(requests.begin(), requests.end());
    if (requests.empty())
      throw FileError(d + ": no requestNNNN.yaml files (MotionBenchMaker layout expected)");
    std::string family = dir.filename().string();
    if (family.empty()) family = dir.parent_path().filename().string();
    int k = 0;
    for (const auto& rq : requests) {
      if (max_per_dir > 0 && k >= max_per_dir) break;
      const std::string id = rq.stem().string().substr(7);
      const fs::path scene = dir / ("scene" + id + ".yaml");
      if (!fs::exists(scene))
        throw FileError(rq.string() + ": no matching scene file " + scene.string());
      out.push_back(Problem{family, family + "/" + id, scene, rq});
      ++k;
    }
  }
  return out;
}

/// Joint values by name into a full configuration. Every name must be a joint of the model (a
/// fixed or mimic joint, such as a gripper's, is accepted and left alone); `what` and `where`
/// name the field and its place in the file for the error.
void apply_joints(const RobotModel& m, const std::map<std::string, double>& values,
                  const std::map<std::string, SourceLocation>& where, const std::string& what,
                  VecX& q) {
  for (const auto& [name, v] : values) {
    const auto j = m.find_joint(name);
    if (!j) {
      const auto it = where.find(name);
      throw ParseError(it != where.end() ? it->second : SourceLocation{},
                       what + ": joint '" + name + "' is not a joint of robot '" + m.name() + "'");
    }
    const int pi = m.joint(*j).position_index;
    if (pi >= 0) q[pi] = v;
  }
}

/// The request's goal must constrain exactly the group's joints: no joint outside the group (it
/// could not be reached), none of the group's left out (it would be left at its start value).
void check_goal_joints(const RobotModel& m, const PlanningGroup& group,
                       const MotionPlanRequestDescription& request) {
  std::vector<std::string> missing;
  for (int p : group.positions)
    for (int j = 0; j < m.num_joints(); ++j)
      if (m.joint(j).position_index == p && !request.goal.count(m.joint(j).name))
        missing.push_back(m.joint(j).name);
  for (const auto& [name, v] : request.goal) {
    const auto j = m.find_joint(name);
    const int pi = j ? m.joint(*j).position_index : -1;
    if (!j ||
        std::find(group.positions.begin(), group.positions.end(), pi) == group.positions.end()) {
      const auto it = request.goal_where.find(name);
      throw ParseError(
          it != request.goal_where.end() ? it->second : SourceLocation{request.source_file},
          "goal_constraints: joint '" + name + "' is not " +
              (!j       ? "a joint of robot '" + m.name() + "'"
               : pi < 0 ? "a moving joint (fixed or mimic)"
                        : "in group '" + group.name + "'"));
    }
  }
  if (!missing.empty()) {
    std::string list;
    for (const auto& n : missing) list += (list.empty() ? "" : ", ") + n;
    throw ParseError(SourceLocation{request.source_file},
                     "goal_constraints: the goal leaves out " + std::to_string(missing.size()) +
                         " of the " + std::to_string(group.positions.size()) +
                         " joints of group '" + group.name + "': " + list);
  }
}

struct LoadedProblem {
  std::shared_ptr<CollisionScene> world;
  PlanningGroup group;
  VecX start, goal;
};

/// A MoveIt problem: the scene's objects and allowed pairs, the request's group, start (over the
/// scene's robot state) and joint goal.
LoadedProblem load_problem(const Robot& robot, const fs::path& scene_file,
                           const fs::path& request_file) {
  const RobotModel& m = *robot.model;
  const auto scene = load_moveit_scene(scene_file);
  const auto request = load_motion_plan_request(request_file);
  auto world = std::make_shared<CollisionScene>(robot.collision);
  world->add_scene(scene);
  // Without an SRDF group, the joints the goal constrains (the others keep their start values).
  PlanningGroup group{"goal joints", {}};
  for (const auto& [name, v] : request.goal)
    if (const auto j = m.find_joint(name); j && m.joint(*j).position_index >= 0)
      group.positions.push_back(m.joint(*j).position_index);
  std::sort(group.positions.begin(), group.positions.end());
  if (robot.srdf && !request.group_name.empty()) {
    if (!robot.srdf->find_group(request.group_name))
      throw InvalidArgument(request_file.string() + ": group '" + request.group_name +
                            "' is not in " + robot.srdf->source_file);
    group = PlanningGroup::from_srdf(m, *robot.srdf, request.group_name);
  }
  VecX start = m.neutral_configuration();
  apply_joints(m, scene.joint_positions, scene.joint_where, "robot_state.joint_state", start);
  apply_joints(m, request.start, request.start_where, "start_state.joint_state", start);
  if (request.goal.empty())
    throw InvalidArgument(request_file.string() + ": the request has no joint goal");
  check_goal_joints(m, group, request);
  VecX goal = start;
  apply_joints(m, request.goal, request.goal_where, "goal_constraints", goal);
  return {world, group, start, goal};
}

struct Run {
  std::string problem;
  std::uint64_t seed = 0;
  PlanStatus status = PlanStatus::kTimeout;
  bool recheck_ok = false;
  double time_s = 0.0, solve_s = 0.0, simplify_s = 0.0, verify_s = 0.0, length = 0.0;
  std::uint64_t checks = 0, exact_tests = 0;
  size_t waypoints = 0;
};

struct PlannerStats {
  std::string name;
  std::vector<Run> runs;
};

struct PlanBenchOptions {
  std::string robot, srdf, json_out, ompl_log;
  std::vector<std::string> problems;
  int seeds = 10;
  double time_limit = 1.0;
  double resolution = 0.01;
  std::string planners = "armkit";
  int max_per_dir = 0;
  bool no_peer = false;
  bool fcl_peer = false;
  bool quiet = false;
};

json stats_json(const PlannerStats& p, double resolution) {
  std::vector<double> times, solve, simplify, verify, other, lengths;
  size_t ok = 0, recheck_failures = 0;
  double total_time = 0.0;
  std::uint64_t checks = 0, exact = 0;
  std::map<std::string, size_t> statuses;
  for (const auto& r : p.runs) {
    const bool success = r.status == PlanStatus::kSuccess && r.recheck_ok;
    if (r.status == PlanStatus::kSuccess && !r.recheck_ok) ++recheck_failures;
    ok += success;
    times.push_back(r.time_s * 1e3);
    solve.push_back(r.solve_s * 1e3);
    simplify.push_back(r.simplify_s * 1e3);
    verify.push_back(r.verify_s * 1e3);
    other.push_back((r.time_s - r.solve_s - r.simplify_s - r.verify_s) * 1e3);
    if (success) lengths.push_back(r.length);
    total_time += r.time_s;
    checks += r.checks;
    exact += r.exact_tests;
    ++statuses[r.status == PlanStatus::kSuccess && !r.recheck_ok ? "recheck_failed"
                                                                 : to_string(r.status)];
  }
  const double n = static_cast<double>(p.runs.size());
  json j;
  j["planner"] = p.name;
  j["runs"] = p.runs.size();
  j["success_rate"] = n > 0 ? static_cast<double>(ok) / n : 0.0;
  // Times of every run (a failed run counts with the time it took), planning plus simplification
  // plus armkit's own re-check, as the caller waits for them.
  j["median_ms"] = percentile(times, 0.5);
  j["p95_ms"] = percentile(times, 0.95);
  j["p99_ms"] = percentile(times, 0.99);
  j["mean_ms"] = times.empty() ? 0.0 : std::accumulate(times.begin(), times.end(), 0.0) / n;
  j["median_solve_ms"] = percentile(solve, 0.5);
  j["median_simplify_ms"] = percentile(simplify, 0.5);
  j["median_verify_ms"] = percentile(verify, 0.5);
  // Checking the start and goals, the direct motion, setting OMPL up.
  j["median_other_ms"] = percentile(other, 0.5);
  j["mean_path_length"] = lengths.empty() ? 0.0
                                          : std::accumulate(lengths.begin(), lengths.end(), 0.0) /
                                                static_cast<double>(lengths.size());
  j["checks_per_s"] = total_time > 0 ? static_cast<double>(checks) / total_time : 0.0;
  j["exact_tests_per_check"] =
      checks > 0 ? static_cast<double>(exact) / static_cast<double>(checks) : 0.0;
  j["recheck_failures"] = recheck_failures;
  j["recheck_resolution_rad"] = resolution;
  j["statuses"] = statuses;
  return j;
}

/// Every run in OMPL's benchmark log format, one experiment over all problems (a `problem`
/// column tells them apart), so Planner Arena can plot them.
void write_plan_log(const PlanBenchOptions& o, const RobotModel& m,
                    const std::vector<PlannerStats>& stats, const json& summary,
                    Clock::time_point t_start) {
  app::OmplLogExperiment e;
  e.version = std::string(version());
  e.name = "plan-bench_" + m.name();
  char host[256] = "unknown";
  if (gethostname(host, sizeof host - 1) != 0 || host[0] == 0)
    std::snprintf(host, sizeof host, "unknown");
  e.host = host;
  {
    const std::time_t now = std::time(nullptr);
    char buf[64];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", std::gmtime(&now));
    e.date = buf;
  }
  std::string setup = "robot " + o.robot + "\n";
  for (const auto& p : o.problems) setup += "problems " + p + "\n";
  setup += "resolution_rad " + std::to_string(o.resolution) + " (strict re-check)\n";
  setup += "peer " + summary["peer"].get<std::string>() + "\n";
  e.setup = setup;
  e.seed = 1;
  e.time_limit_s = o.time_limit;
  e.memory_limit_mb = 0.0;
  e.run_count = o.seeds;
  e.total_duration_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  e.parameters.push_back({"robot", "STRING", m.name()});
  e.parameters.push_back({"resolution", "REAL", std::to_string(o.resolution)});
  const std::vector<std::string> status_names = {"success",      "timeout",    "invalid_start",
                                                 "invalid_goal", "infeasible", "recheck_failed"};
  e.enums.push_back({"status", status_names});
  for (const auto& st : stats) {
    app::OmplLogPlanner p;
    p.name = "geometric_" + st.name;
    p.common.push_back({"time_limit", std::to_string(o.time_limit)});
    p.run_properties = {{"problem", "STRING"},
                        {"seed", "INTEGER"},
                        {"time", "REAL"},
                        {"solved", "BOOLEAN"},
                        {"status", "ENUM"},
                        {"solution length", "REAL"},
                        {"solution segments", "INTEGER"},
                        {"valid checks", "INTEGER"},
                        {"solve time", "REAL"},
                        {"simplification time", "REAL"},
                        {"recheck passed", "BOOLEAN"}};
    for (const auto& r : st.runs) {
      const bool solved = r.status == PlanStatus::kSuccess && r.recheck_ok;
      const int status =
          r.status == PlanStatus::kSuccess && !r.recheck_ok ? 5 : static_cast<int>(r.status);
      p.runs.push_back(
          {r.problem, std::to_string(r.seed), std::to_string(r.time_s), solved ? "1" : "0",
           std::to_string(status), solved ? std::to_string(r.length) : "",
           r.waypoints > 0 ? std::to_string(r.waypoints - 1) : "", std::to_string(r.checks),
           std::to_string(r.solve_s), std::to_string(r.simplify_s + r.verify_s),
           r.status == PlanStatus::kSuccess ? (r.recheck_ok ? "1" : "0") : ""});
    }
    e.planners.push_back(std::move(p));
  }
  std::ostringstream text;
  app::write_ompl_log(text, e);
  write_file(o.ompl_log, text.str());
}

int plan_bench(const PlanBenchOptions& o) {
  const auto t_start = Clock::now();
  check_writable(o.json_out);  // before the run, not after it
  check_writable(o.ompl_log);
  const Robot robot = load_robot_for_planning(o.robot, o.srdf);
  const RobotModel& m = *robot.model;
  const auto problems = find_problems(o.problems, o.max_per_dir);
  std::vector<std::string> planner_list;
  {
    std::stringstream ss(o.planners);
    std::string item;
    while (std::getline(ss, item, ','))
      if (!item.empty()) planner_list.push_back(item);
    if (planner_list.empty())
      throw InvalidArgument("--planners '" + o.planners + "': no planner named");
    for (size_t i = 0; i < planner_list.size(); ++i) {
      const auto& p = planner_list[i];
      try {
        check_planner_name(p);
      } catch (const InvalidArgument& e) {
        throw InvalidArgument(std::string("--planners: ") + e.what());
      }
      if (std::find(planner_list.begin(), planner_list.begin() + static_cast<long>(i), p) !=
          planner_list.begin() + static_cast<long>(i))
        throw InvalidArgument("--planners: '" + p + "' is named twice");
    }
  }
  std::vector<PlannerStats> stats;
  for (const auto& p : planner_list) stats.push_back({p, {}});
  if (!o.no_peer) stats.push_back({kPeerName, {}});
  if (o.fcl_peer) stats.push_back({kFclPeerName, {}});

  std::vector<int> all_positions(static_cast<size_t>(m.num_positions()));
  std::iota(all_positions.begin(), all_positions.end(), 0);
  json invalid = json::array();
  std::map<std::string, int> family_valid;
  int n_valid = 0;
  std::uint64_t total_checks = 0;
  for (size_t pi = 0; pi < problems.size(); ++pi) {
    const Problem& pb = problems[pi];
    auto [world, group, start, goal] = load_problem(robot, pb.scene, pb.request);
    MotionPlanner planner(*world, group);
    // Within the joint limits, then valid under the exact model (meshes, scene primitives).
    {
      CollisionContext ctx(*world);
      std::string which, reason;
      std::vector<CollisionPair> pairs;
      if (const auto why = limits_violation(m, start, all_positions); !why.empty()) {
        which = "start";
        reason = "out of limits: " + why;
      } else if (const auto why_goal = limits_violation(m, goal, all_positions);
                 !why_goal.empty()) {
        which = "goal";
        reason = "out of limits: " + why_goal;
      } else if (world->in_collision_exact(ctx, start)) {
        which = "start";
        pairs = world->colliding_pairs(ctx, start);
      } else if (world->in_collision_exact(ctx, goal)) {
        which = "goal";
        pairs = world->colliding_pairs(ctx, goal);
      }
      if (!which.empty()) {
        json pj = json::array();
        for (const auto& p : pairs) pj.push_back({p.first, p.second});
        if (reason.empty())
          reason = "in collision (" +
                   (pairs.empty() ? std::string("?") : pairs[0].first + " / " + pairs[0].second) +
                   ")";
        invalid.push_back(
            {{"problem", pb.name}, {"invalid", which}, {"reason", reason}, {"pairs", pj}});
        if (!o.quiet) std::cerr << pb.name << ": " << which << " " << reason << ", left out\n";
        continue;
      }
    }
    ++n_valid;
    ++family_valid[pb.family];
    std::unique_ptr<FclBaselineChecker> fcl;
    if (o.fcl_peer) fcl = std::make_unique<FclBaselineChecker>(*world);
    for (int s = 0; s < o.seeds; ++s) {
      for (auto& st : stats) {
        PlannerSettings ps;
        ps.time_limit_s = o.time_limit;
        ps.resolution_rad = o.resolution;
        if (st.name == kPeerName || st.name == kFclPeerName) {
          ps.planner = "RRTConnect";
          ps.ompl_segment_fraction = kMoveItSegmentFraction;
        } else {
          ps.planner = st.name;
          ps.seed = problem_seed(s + 1, pb.name);
          ps.max_iterations = ~0ull >> 1;  // the time limit ends benchmark runs
        }
        const std::uint64_t exact0 = planner.exact_tests();
        if (st.name == kFclPeerName)
          planner.set_state_checker([&fcl](const VecX& q) { return !fcl->in_collision(q); });
        const PlanResult r = planner.plan(start, {goal}, ps);
        planner.set_state_checker({});
        Run run;
        run.exact_tests = planner.exact_tests() - exact0;
        run.problem = pb.name;
        run.seed = static_cast<std::uint64_t>(s + 1);
        run.status = r.status;
        run.time_s = r.total_s;
        run.solve_s = r.solve_s;
        run.simplify_s = r.simplify_s;
        run.verify_s = r.verify_s;
        run.checks = r.checks;
        run.length = r.length;
        run.waypoints = r.path.size();
        total_checks += r.checks;
        if (r.success()) run.recheck_ok = planner.path_valid_exact(r.path, o.resolution);
        st.runs.push_back(run);
      }
    }
    if (!o.quiet && (pi + 1) % 50 == 0)
      std::cerr << "plan-bench: " << pi + 1 << "/" << problems.size() << " problems\n";
  }

  json out;
  out["robot"] = m.name();
  out["robot_file"] = o.robot;
  out["problems"] = problems.size();
  out["valid_problems"] = n_valid;
  out["invalid_problems"] = problems.size() - static_cast<size_t>(n_valid);
  out["invalid"] = invalid;
  out["families"] = family_valid;
  out["seeds"] = o.seeds;
  out["time_limit_s"] = o.time_limit;
  out["resolution_rad"] = o.resolution;
  out["threads"] = 1;
  out["armkit_version"] = std::string(version());
  out["peer"] = o.no_peer ? ""
                          : std::string(kPeerName) +
                                ": OMPL RRTConnect, default range, discrete checks at 0.005 "
                                "of the extent, OMPL PathSimplifier, same collision checker";
  if (o.fcl_peer)
    out["fcl_peer"] = std::string(kFclPeerName) +
                      ": the same planner on a plain FCL checker (one object per geometry, "
                      "dynamic AABB trees, the ACM in the callback), as MoveIt's FCL plugin";
  json results = json::array();
  for (const auto& st : stats) results.push_back(stats_json(st, o.resolution));
  // Per family, for the default configuration and the peer.
  json fam = json::object();
  for (const auto& st : stats) {
    std::map<std::string, PlannerStats> by;
    for (const auto& r : st.runs) {
      const std::string f = r.problem.substr(0, r.problem.find('/'));
      by[f].name = st.name;
      by[f].runs.push_back(r);
    }
    for (auto& [f, ps] : by) fam[f][st.name] = stats_json(ps, o.resolution);
  }
  out["results"] = results;
  out["per_family"] = fam;
  out["wall_s"] = std::chrono::duration<double>(Clock::now() - t_start).count();
  // Both files are written, and the table printed, before any error is reported.
  std::string write_error;
  try {
    if (!o.json_out.empty()) write_file(o.json_out, out.dump(2) + "\n");
  } catch (const FileError& e) {
    write_error = e.what();
  }
  try {
    if (!o.ompl_log.empty()) write_plan_log(o, m, stats, out, t_start);
  } catch (const FileError& e) {
    write_error += (write_error.empty() ? "" : "; ") + std::string(e.what());
  }
  if (!o.quiet && n_valid > 0) {
    std::printf("%-26s %8s %10s %10s %10s %12s %8s\n", "planner", "success", "median_ms", "p95_ms",
                "p99_ms", "checks/s", "recheck");
    for (const auto& r : results)
      std::printf("%-26s %8.4f %10.3f %10.3f %10.3f %12.0f %8d\n",
                  r["planner"].get<std::string>().c_str(), r["success_rate"].get<double>(),
                  r["median_ms"].get<double>(), r["p95_ms"].get<double>(),
                  r["p99_ms"].get<double>(), r["checks_per_s"].get<double>(),
                  r["recheck_failures"].get<int>());
    std::printf("problems %zu, valid %d, seeds %d, time limit %.3g s, resolution %.3g rad\n",
                problems.size(), n_valid, o.seeds, o.time_limit, o.resolution);
  }
  if (!write_error.empty()) throw FileError(write_error);
  if (n_valid == 0) {
    std::fprintf(stderr,
                 "plan-bench: none of the %zu problems is valid (each start or goal is out of "
                 "limits or in collision; see \"invalid\" in the JSON), nothing was planned\n",
                 problems.size());
    return kBadInput;
  }
  return kOk;
}

struct PlanRequestOptions {
  std::string robot, srdf, scene, request, planner = "armkit", json_out;
  double time_limit = 1.0, resolution = 0.01;
  std::int64_t seed = -1;
};

int plan_request(const PlanRequestOptions& o) {
  check_writable(o.json_out);
  const Robot robot = load_robot_for_planning(o.robot, o.srdf);
  auto [world, group, start, goal] = load_problem(robot, o.scene, o.request);
  MotionPlanner planner(*world, group);
  PlannerSettings ps;
  ps.planner = o.planner;
  ps.time_limit_s = o.time_limit;
  ps.resolution_rad = o.resolution;
  if (o.seed >= 0) ps.seed = static_cast<std::uint64_t>(o.seed);
  const PlanResult r = planner.plan(start, {goal}, ps);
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
  if (!o.json_out.empty()) {
    write_file(o.json_out, out.dump(2) + "\n");
  }
  std::printf("%s: %s in %.3f ms, %zu waypoints, length %.3f rad%s%s\n", o.request.c_str(),
              to_string(r.status), r.total_s * 1e3, r.path.size(), r.length,
              r.message.empty() ? "" : " — ", r.message.c_str());
  return r.success() ? kOk : kJobFailed;
}

struct CollisionBenchOptions {
  std::string robot, srdf, json_out;
  std::vector<std::string> problems;
  int samples = 20000;
  int max_per_dir = 10;
  bool quiet = false;
};

int collision_bench(const CollisionBenchOptions& o) {
  check_writable(o.json_out);
  const Robot robot = load_robot_for_planning(o.robot, o.srdf);
  const RobotModel& m = *robot.model;
  const auto problems = find_problems(o.problems, o.max_per_dir);
  const VecX lo = m.lower_limits(), hi = m.upper_limits();
  double fast_s = 0, exact_s = 0, broad_s = 0;
  std::uint64_t n = 0, colliding = 0, disagreements = 0, exact_tests = 0;
  SplitMix64 rng{7};
  for (const auto& pb : problems) {
    auto world = std::make_shared<CollisionScene>(robot.collision);
    world->add_scene(load_moveit_scene(pb.scene));
    CollisionContext ctx(*world);
    std::vector<VecX> qs;
    for (int k = 0; k < o.samples; ++k) {
      VecX q(m.num_positions());
      for (int i = 0; i < q.size(); ++i) {
        const double l = std::isfinite(lo[i]) ? lo[i] : -M_PI,
                     h = std::isfinite(hi[i]) ? hi[i] : M_PI;
        q[i] = l + (h - l) * rng.uniform();
      }
      qs.push_back(q);
    }
    std::vector<char> a(qs.size()), b(qs.size()), c(qs.size());
    auto t0 = Clock::now();
    for (size_t k = 0; k < qs.size(); ++k) a[k] = world->in_collision(ctx, qs[k]);
    fast_s += std::chrono::duration<double>(Clock::now() - t0).count();
    exact_tests += ctx.exact_tests();
    t0 = Clock::now();
    for (size_t k = 0; k < qs.size(); ++k) b[k] = world->in_collision_exact(ctx, qs[k]);
    exact_s += std::chrono::duration<double>(Clock::now() - t0).count();
    FclBaselineChecker fcl_checker(*world);
    t0 = Clock::now();
    for (size_t k = 0; k < qs.size(); ++k) c[k] = fcl_checker.in_collision(qs[k]);
    broad_s += std::chrono::duration<double>(Clock::now() - t0).count();
    for (size_t k = 0; k < qs.size(); ++k) {
      colliding += b[k];
      disagreements += (a[k] != b[k]) + (c[k] != b[k]);
    }
    n += qs.size();
  }
  json out;
  out["robot"] = m.name();
  out["problems"] = problems.size();
  out["samples"] = n;
  out["colliding_fraction"] = static_cast<double>(colliding) / static_cast<double>(n);
  out["disagreements"] = disagreements;
  out["results"] = json::array(
      {{{"checker", "armkit"},
        {"checks_per_s", static_cast<double>(n) / fast_s},
        {"exact_tests_per_check", static_cast<double>(exact_tests) / static_cast<double>(n)}},
       {{"checker", "fcl_broadphase"}, {"checks_per_s", static_cast<double>(n) / broad_s}},
       {{"checker", "fcl_all_pairs"}, {"checks_per_s", static_cast<double>(n) / exact_s}}});
  out["note"] =
      "fcl_broadphase: MoveIt-style FCL (one object per geometry, dynamic AABB trees, ACM in the "
      "callback); fcl_all_pairs: FCL on every checked pair, armkit's strict check";
  if (!o.json_out.empty()) {
    write_file(o.json_out, out.dump(2) + "\n");
  }
  if (!o.quiet) std::cout << out.dump(2) << "\n";
  return disagreements == 0 ? kOk : kJobFailed;
}

}  // namespace

void add_planning_commands(CLI::App& app, std::function<int()>& run) {
  auto o = std::make_shared<PlanBenchOptions>();
  CLI::App* b = app.add_subcommand(
      "plan-bench", "benchmark motion planning on MotionBenchMaker problems (BENCHMARKS.md §2)");
  b->add_option("--robot", o->robot, "robot URDF")->required()->check(CLI::ExistingFile);
  b->add_option("--srdf", o->srdf, "SRDF (groups, disabled collision pairs)")
      ->check(CLI::ExistingFile);
  b->add_option("--problems", o->problems, "folders of sceneNNNN.yaml + requestNNNN.yaml")
      ->required();
  b->add_option("--seeds", o->seeds,
                "runs per problem and planner (run k of a problem is seeded from k and the "
                "problem's name)")
      ->check(whole_in(1, 100000));
  b->add_option("--time-limit", o->time_limit, "seconds per run")
      ->check(number_in(0.0, 3600.0, true));
  b->add_option("--resolution", o->resolution, "joint step of the strict re-check (rad)")
      ->check(number_in(kMinResolution, 0.01));
  b->add_option("--planners", o->planners, "comma-separated planner names (default armkit)");
  b->add_option("--max-problems", o->max_per_dir, "at most this many problems per folder (0: all)")
      ->check(whole_in(0, 1000000));
  b->add_flag("--no-peer", o->no_peer, "skip the OMPL RRTConnect peer");
  b->add_flag("--fcl-peer", o->fcl_peer,
              "also run the peer on a plain FCL checker set up as MoveIt's (slow)");
  b->add_option("--json", o->json_out, "write results as JSON")->check(file_name());
  b->add_option("--ompl-log", o->ompl_log, "write OMPL's benchmark .log (Planner Arena)")
      ->check(file_name());
  b->add_flag("--quiet", o->quiet, "no progress or table");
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
  pr->callback([q, &run] { run = [q] { return plan_request(*q); }; });

  auto c = std::make_shared<CollisionBenchOptions>();
  CLI::App* cb = app.add_subcommand(
      "collision-bench", "validity checks per second in planning scenes, beside plain FCL");
  cb->add_option("--robot", c->robot, "robot URDF")->required()->check(CLI::ExistingFile);
  cb->add_option("--srdf", c->srdf, "SRDF (disabled collision pairs)")->check(CLI::ExistingFile);
  cb->add_option("--problems", c->problems, "folders of sceneNNNN.yaml files")->required();
  cb->add_option("--samples", c->samples, "random configurations per scene")
      ->check(whole_in(1, 10000000));
  cb->add_option("--max-problems", c->max_per_dir, "scenes per folder (default 10; 0: all)")
      ->check(whole_in(0, 1000000));
  cb->add_option("--json", c->json_out, "write results as JSON")->check(file_name());
  cb->add_flag("--quiet", c->quiet, "no output");
  cb->callback([c, &run] { run = [c] { return collision_bench(*c); }; });
}

}  // namespace armkit::cli
