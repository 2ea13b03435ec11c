// `plan-bench` (BENCHMARKS.md §2).

#include "armkit/bench/plan_bench.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <numeric>
#include <optional>
#include <sstream>
#include "json.hpp"

#include "armkit/bench/ompl_log.hpp"
#include "armkit/bench/shard.hpp"
#include "armkit/bench/stats.hpp"
#include "armkit/collision/certified_motion.hpp"
#include "armkit/collision/collision_scene.hpp"
#include "armkit/collision/fcl_baseline.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/random.hpp"
#include "armkit/core/version.hpp"
#include "armkit/model/load.hpp"
#include "armkit/model/srdf.hpp"

namespace armkit::bench {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

/// The peer: plain OMPL RRTConnect with MoveIt's defaults (range chosen by OMPL, discrete motion
/// checks at 0.005 of the space's extent, OMPL's path simplifier) on armkit's collision checker.
constexpr const char* kPeerName = "ompl_rrtconnect_moveit";
constexpr double kMoveItSegmentFraction = 0.005;
/// With --fcl-peer, the same peer on a plain FCL checker set up as MoveIt's FCL plugin is
/// (FclBaselineChecker): the whole MoveIt-like stack, as BENCHMARKS.md's anchor measured it.
constexpr const char* kFclPeerName = "ompl_rrtconnect_moveit_fcl";

/// The planner's seed for run `seed` of a problem: SplitMix64 of the seed and the problem's name
/// (FNV-1a), so that every problem of a seed draws from a stream of its own (with one seed for
/// all, a seed's median is one stream's luck, not a sample of independent runs).
std::uint64_t problem_seed(int seed, const std::string& name) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const unsigned char ch : name) h = (h ^ ch) * 0x100000001b3ull;
  SplitMix64 mix{h ^ static_cast<std::uint64_t>(seed)};
  return mix.next();
}

/// The planner names of `--planners`, checked.
std::vector<std::string> planner_list(const std::string& planners) {
  std::vector<std::string> list;
  std::stringstream ss(planners);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) list.push_back(item);
  if (list.empty()) throw InvalidArgument("--planners '" + planners + "': no planner named");
  for (size_t i = 0; i < list.size(); ++i) {
    const auto& p = list[i];
    try {
      check_planner_name(p);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(std::string("--planners: ") + e.what());
    }
    if (std::find(list.begin(), list.begin() + static_cast<long>(i), p) !=
        list.begin() + static_cast<long>(i))
      throw InvalidArgument("--planners: '" + p + "' is named twice");
  }
  return list;
}

/// Why the problem cannot be planned: its start or goal out of the joint limits, or in collision
/// under the exact model (meshes, scene primitives); nothing when both are valid.
std::optional<InvalidProblem> invalid_start_or_goal(const CollisionScene& world,
                                                    const RobotModel& m,
                                                    const std::vector<int>& all_positions,
                                                    const MoveItProblemFiles& pb, const VecX& start,
                                                    const VecX& goal) {
  CollisionContext ctx(world);
  std::string which, reason;
  std::vector<CollisionPair> pairs;
  if (const auto why = limits_violation(m, start, all_positions); !why.empty()) {
    which = "start";
    reason = "out of limits: " + why;
  } else if (const auto why_goal = limits_violation(m, goal, all_positions); !why_goal.empty()) {
    which = "goal";
    reason = "out of limits: " + why_goal;
  } else if (world.in_collision_exact(ctx, start)) {
    which = "start";
    pairs = world.colliding_pairs(ctx, start);
  } else if (world.in_collision_exact(ctx, goal)) {
    which = "goal";
    pairs = world.colliding_pairs(ctx, goal);
  }
  if (which.empty()) return std::nullopt;
  if (reason.empty())
    reason = "in collision (" +
             (pairs.empty() ? std::string("?") : pairs[0].first + " / " + pairs[0].second) + ")";
  InvalidProblem bad{pb.name, which, reason, {}};
  for (const auto& p : pairs) bad.pairs.emplace_back(p.first, p.second);
  return bad;
}

/// The suffix of a configuration with the sampled final check (`--compare-sampled`).
constexpr const char* kSampledSuffix = "_sampled";

/// One run of planner `name` (seed index `s`) on a problem.
PlanRun plan_once(MotionPlanner& planner, const std::string& name, const MoveItProblemFiles& pb,
                  int s, const VecX& start, const VecX& goal, const PlanBenchSettings& o,
                  FclBaselineChecker* fcl) {
  PlannerSettings ps;
  ps.time_limit_s = o.time_limit;
  ps.resolution_rad = o.resolution;
  if (name == kPeerName || name == kFclPeerName) {
    ps.planner = "RRTConnect";
    ps.ompl_segment_fraction = kMoveItSegmentFraction;
  } else {
    const size_t cut = name.rfind(kSampledSuffix);
    const bool sampled = o.compare_sampled && cut != std::string::npos &&
                         cut + std::string(kSampledSuffix).size() == name.size();
    ps.planner = sampled ? name.substr(0, cut) : name;
    ps.certify = !sampled;
    ps.seed = problem_seed(s + 1, pb.name);
    ps.max_iterations = ~0ull >> 1;  // the time limit ends benchmark runs
  }
  const std::uint64_t exact0 = planner.exact_tests();
  if (name == kFclPeerName)
    planner.set_state_checker([fcl](const VecX& q) { return !fcl->in_collision(q); });
  const PlanResult r = planner.plan(start, {goal}, ps);
  planner.set_state_checker({});
  PlanRun run;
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
  if (r.success()) {
    run.recheck_ok = planner.path_valid_exact(r.path, o.resolution);
    inspect_path(planner.scene(), r.path, o, run);
  }
  return run;
}

json stats_json(const PlannerRuns& p, double resolution) {
  std::vector<double> times, solve, simplify, verify, other, lengths, clearances;
  size_t ok = 0, recheck_failures = 0, certified = 0, dense_checked = 0, dense_touching = 0;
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
    if (r.status == PlanStatus::kSuccess) {
      certified += r.certified;
      if (r.certified) clearances.push_back(r.clearance_m);
      dense_checked += r.dense_touch >= 0;
      dense_touching += r.dense_touch > 0;
    }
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
  // Of the returned paths: how many are certified over their whole motion, the certified
  // clearance (m) of those, and how many a dense plain-FCL sampling finds touching.
  size_t returned = 0;
  for (const auto& r : p.runs) returned += r.status == PlanStatus::kSuccess;
  j["returned_paths"] = returned;
  j["certified_paths"] = certified;
  j["min_clearance_m"] =
      clearances.empty() ? 0.0 : *std::min_element(clearances.begin(), clearances.end());
  j["median_clearance_m"] = percentile(clearances, 0.5);
  if (dense_checked > 0) {
    j["dense_checked_paths"] = dense_checked;
    j["dense_touching_paths"] = dense_touching;
  }
  j["statuses"] = statuses;
  return j;
}

std::string peer_description(const PlanBenchSettings& o) {
  return o.no_peer ? ""
                   : std::string(kPeerName) +
                         ": OMPL RRTConnect, default range, discrete checks at 0.005 "
                         "of the extent, OMPL PathSimplifier, same collision checker";
}

}  // namespace

void inspect_path(const CollisionScene& scene, const std::vector<VecX>& path,
                  const PlanBenchSettings& o, PlanRun& run) {
  CollisionContext ctx(scene);
  run.certified = certify_path(scene, ctx, path).certified;
  if (o.clearance && run.certified) run.clearance_m = certified_clearance(scene, ctx, path);
  if (o.dense_step > 0.0) run.dense_touch = dense_touch(scene, path, o.dense_step).touches;
}

DenseTouch dense_touch(const CollisionScene& scene, const std::vector<VecX>& path, double step) {
  if (!(step >= kMinResolution))
    throw InvalidArgument("dense check: step " + std::to_string(step) + " below " +
                          std::to_string(kMinResolution));
  FclBaselineChecker fcl(scene);
  DenseTouch t;
  for (size_t k = 0; k < path.size(); ++k) {
    const VecX& a = k == 0 ? path[0] : path[k - 1];
    const VecX d = path[k] - a;
    const double dmax = d.size() > 0 ? d.cwiseAbs().maxCoeff() : 0.0;
    const int n = std::max(1, static_cast<int>(std::ceil(dmax / step)));
    for (int i = k == 0 ? n : 1; i <= n; ++i) {
      ++t.samples;
      if (fcl.in_collision(a + (static_cast<double>(i) / n) * d)) {
        t.touches = true;
        t.segment = k == 0 ? 0 : k - 1;
        t.fraction = static_cast<double>(i) / n;
        return t;
      }
    }
  }
  return t;
}

MoveItRobot load_planning_robot(const std::string& urdf, const std::string& srdf_file) {
  MoveItRobot r;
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

PlanBenchResult run_plan_bench(const PlanBenchSettings& o) {
  const auto t_start = Clock::now();
  const MoveItRobot robot = load_planning_robot(o.robot, o.srdf);
  PlanBenchResult res =
      run_plan_bench_problems(o, robot, find_moveit_problems(o.problems, o.max_per_dir));
  res.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  return res;
}

PlanBenchResult run_plan_bench_problems(const PlanBenchSettings& o, const MoveItRobot& robot,
                                        const std::vector<MoveItProblemFiles>& problems) {
  const auto t_start = Clock::now();
  const RobotModel& m = *robot.model;
  PlanBenchResult res;
  res.robot = m.name();
  res.problems = problems.size();
  for (const auto& p : planner_list(o.planners)) {
    res.planners.push_back({p, {}});
    if (o.compare_sampled) res.planners.push_back({p + kSampledSuffix, {}});
  }
  if (!o.no_peer) res.planners.push_back({kPeerName, {}});
  if (o.fcl_peer) res.planners.push_back({kFclPeerName, {}});

  std::vector<int> all_positions(static_cast<size_t>(m.num_positions()));
  std::iota(all_positions.begin(), all_positions.end(), 0);
  for (size_t pi = 0; pi < problems.size(); ++pi) {
    const MoveItProblemFiles& pb = problems[pi];
    auto [world, group, start, goal] = load_moveit_problem(robot, pb.scene, pb.request);
    MotionPlanner planner(*world, group);
    if (auto bad = invalid_start_or_goal(*world, m, all_positions, pb, start, goal)) {
      if (!o.quiet)
        std::cerr << pb.name << ": " << bad->which << " " << bad->reason << ", left out\n";
      res.invalid.push_back(std::move(*bad));
      continue;
    }
    ++res.valid;
    ++res.family_valid[pb.family];
    std::unique_ptr<FclBaselineChecker> fcl;
    if (o.fcl_peer) fcl = std::make_unique<FclBaselineChecker>(*world);
    for (int s = 0; s < o.seeds; ++s) {
      // With --compare-sampled, the order of the configurations alternates from one run to the
      // next: the first plan on a problem pays what later plans reuse (the scene's lazily built
      // caches, cold memory), which would otherwise always fall on the certified one.
      const bool reverse = o.compare_sampled && (pi + static_cast<size_t>(s)) % 2 == 1;
      for (size_t k = 0; k < res.planners.size(); ++k) {
        auto& st = res.planners[reverse ? res.planners.size() - 1 - k : k];
        st.runs.push_back(plan_once(planner, st.name, pb, s, start, goal, o, fcl.get()));
      }
    }
    if (!o.quiet && (pi + 1) % 50 == 0)
      std::cerr << "plan-bench: " << pi + 1 << "/" << problems.size() << " problems\n";
  }
  res.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  return res;
}

std::string plan_bench_json(const PlanBenchSettings& o, const PlanBenchResult& res) {
  json out;
  out["robot"] = res.robot;
  out["robot_file"] = o.robot;
  out["problems"] = res.problems;
  out["valid_problems"] = res.valid;
  out["invalid_problems"] = res.problems - static_cast<size_t>(res.valid);
  json invalid = json::array();
  for (const auto& b : res.invalid) {
    json pj = json::array();
    for (const auto& p : b.pairs) pj.push_back({p.first, p.second});
    invalid.push_back(
        {{"problem", b.problem}, {"invalid", b.which}, {"reason", b.reason}, {"pairs", pj}});
  }
  out["invalid"] = invalid;
  out["families"] = res.family_valid;
  out["seeds"] = o.seeds;
  out["time_limit_s"] = o.time_limit;
  out["resolution_rad"] = o.resolution;
  out["threads"] = 1;
  out["armkit_version"] = std::string(version());
  out["peer"] = peer_description(o);
  if (o.fcl_peer)
    out["fcl_peer"] = std::string(kFclPeerName) +
                      ": the same planner on a plain FCL checker (one object per geometry, "
                      "dynamic AABB trees, the ACM in the callback), as MoveIt's FCL plugin";
  json results = json::array();
  for (const auto& st : res.planners) results.push_back(stats_json(st, o.resolution));
  // Per family, for the default configuration and the peer.
  json fam = json::object();
  for (const auto& st : res.planners) {
    std::map<std::string, PlannerRuns> by;
    for (const auto& r : st.runs) {
      const std::string f = r.problem.substr(0, r.problem.find('/'));
      by[f].name = st.name;
      by[f].runs.push_back(r);
    }
    for (auto& [f, ps] : by) fam[f][st.name] = stats_json(ps, o.resolution);
  }
  out["results"] = results;
  out["per_family"] = fam;
  out["wall_s"] = res.wall_s;
  return out.dump(2) + "\n";
}

std::string plan_bench_ompl_log(const PlanBenchSettings& o, const PlanBenchResult& res) {
  OmplLogExperiment e;
  e.version = std::string(version());
  e.name = "plan-bench_" + res.robot;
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
  setup += "peer " + peer_description(o) + "\n";
  e.setup = setup;
  e.seed = 1;
  e.time_limit_s = o.time_limit;
  e.memory_limit_mb = 0.0;
  e.run_count = o.seeds;
  e.total_duration_s = res.wall_s;
  e.parameters.push_back({"robot", "STRING", res.robot});
  e.parameters.push_back({"resolution", "REAL", std::to_string(o.resolution)});
  const std::vector<std::string> status_names = {"success",      "timeout",    "invalid_start",
                                                 "invalid_goal", "infeasible", "recheck_failed"};
  e.enums.push_back({"status", status_names});
  for (const auto& st : res.planners) {
    OmplLogPlanner p;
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
  write_ompl_log(text, e);
  return text.str();
}

std::string plan_bench_family_table(const PlanBenchResult& res) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-24s %-22s %7s %9s %9s %9s %9s %9s %6s %6s %6s\n", "family",
                "planner", "success", "median_us", "p95_us", "solve_us", "simpl_us", "verify_us",
                "solve%", "simpl%", "verif%");
  out += line;
  for (const auto& st : res.planners) {
    std::map<std::string, std::vector<const PlanRun*>> by;
    for (const auto& r : st.runs) by[r.problem.substr(0, r.problem.find('/'))].push_back(&r);
    for (const auto& [family, runs] : by) {
      std::vector<double> total, solve, simplify, verify;
      double sum_total = 0.0, sum_solve = 0.0, sum_simplify = 0.0, sum_verify = 0.0;
      size_t ok = 0;
      for (const PlanRun* r : runs) {
        ok += r->status == PlanStatus::kSuccess && r->recheck_ok;
        total.push_back(r->time_s * 1e6);
        solve.push_back(r->solve_s * 1e6);
        simplify.push_back(r->simplify_s * 1e6);
        verify.push_back(r->verify_s * 1e6);
        sum_total += r->time_s;
        sum_solve += r->solve_s;
        sum_simplify += r->simplify_s;
        sum_verify += r->verify_s;
      }
      // Shares of the summed time of the family's runs (medians of parts do not add up).
      const double share = sum_total > 0.0 ? 100.0 / sum_total : 0.0;
      std::snprintf(
          line, sizeof line, "%-24s %-22s %7.4f %9.0f %9.0f %9.0f %9.0f %9.0f %6.1f %6.1f %6.1f\n",
          family.c_str(), st.name.c_str(),
          static_cast<double>(ok) / static_cast<double>(runs.size()), percentile(total, 0.5),
          percentile(total, 0.95), percentile(solve, 0.5), percentile(simplify, 0.5),
          percentile(verify, 0.5), sum_solve * share, sum_simplify * share, sum_verify * share);
      out += line;
    }
  }
  return out;
}

void print_plan_bench_table(const PlanBenchSettings& o, const PlanBenchResult& res) {
  std::printf("%-26s %8s %10s %10s %10s %12s %8s %10s\n", "planner", "success", "median_ms",
              "p95_ms", "p99_ms", "checks/s", "recheck", "certified");
  for (const auto& st : res.planners) {
    const json r = stats_json(st, o.resolution);
    std::printf("%-26s %8.4f %10.3f %10.3f %10.3f %12.0f %8d %4zu/%-5zu\n",
                r["planner"].get<std::string>().c_str(), r["success_rate"].get<double>(),
                r["median_ms"].get<double>(), r["p95_ms"].get<double>(), r["p99_ms"].get<double>(),
                r["checks_per_s"].get<double>(), r["recheck_failures"].get<int>(),
                r["certified_paths"].get<size_t>(), r["returned_paths"].get<size_t>());
  }
  std::fputs(plan_bench_family_table(res).c_str(), stdout);
  std::printf("problems %zu, valid %d, seeds %d, time limit %.3g s, resolution %.3g rad\n",
              res.problems, res.valid, o.seeds, o.time_limit, o.resolution);
}

}  // namespace armkit::bench
