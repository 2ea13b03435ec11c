// `ik-bench` (protocol A of BENCHMARKS.md), beside KDL.

#include "armkit/bench/ik_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>
#include <system_error>
#include <thread>
#include "json.hpp"

#include "armkit/bench/shard.hpp"
#include "armkit/bench/stats.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/paths.hpp"
#include "armkit/ik/ik.hpp"
#include "armkit/model/load.hpp"
#include "file.hpp"
#include "ik_common.hpp"
#include "ik_scene.hpp"
#include "kdl_ik_peer.hpp"

namespace armkit::bench {
namespace {

using detail::Checker;

std::vector<VecX> make_samples(const KinematicChain& chain, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<VecX> out;
  out.reserve(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) out.push_back(detail::random_configuration(chain, rng));
  return out;
}

std::vector<VecX> read_samples(const std::string& file, int dof) {
  std::ifstream in(file);
  if (!in) throw FileError(file + ": cannot open samples file");
  std::vector<VecX> out;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    VecX q(dof);
    for (int i = 0; i < dof; ++i)
      if (!(ss >> q[i]) || !std::isfinite(q[i]))
        throw ParseError({file, lineno},
                         "expected " + std::to_string(dof) + " finite joint values");
    out.push_back(q);
  }
  return out;
}

void write_samples(const std::string& file, const KinematicChain& chain,
                   const std::vector<VecX>& samples) {
  std::ostringstream o;
  o << "# armkit ik-bench samples: " << chain.base_link() << " -> " << chain.tip_link() << "\n";
  o.precision(17);
  for (const auto& q : samples) {
    for (int i = 0; i < q.size(); ++i) o << (i ? "," : "") << q[i];
    o << "\n";
  }
  armkit::detail::write_file(file, o.str());
}

void progress(const std::string& what, int done, int total, bool quiet) {
  if (quiet || total <= 0) return;
  if (done % std::max(1, total / 50) != 0 && done != total) return;
  const int width = 30, filled = width * done / total;
  std::fprintf(stderr, "\r  %-12s [%.*s%*s] %d/%d", what.c_str(), filled,
               "##############################", width - filled, "", done, total);
  if (done == total) std::fprintf(stderr, "\n");
}

/// The queries of a run: the sampled configurations, their poses and the seeds per protocol.
struct Queries {
  KinematicChainPtr chain;
  std::vector<VecX> samples, seeds;
  std::vector<Pose> targets;
  IkSettings settings;
  Vec6 tol;
  const detail::IkScene* scene = nullptr;  ///< the collision-aware track's scene, or none
};

// CPU time of the calling thread (s): beside the wall clock, what a query cost when the machine is
// shared.
double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The collision-aware track's configurations: uniform ones the scene leaves free (exact check),
// so that every target has a collision-free solution.
std::vector<VecX> make_free_samples(const KinematicChain& c, const detail::IkScene& scene, int n,
                                    std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<VecX> out;
  for (long draws = 0; static_cast<int>(out.size()) < n; ++draws) {
    if (draws > 1000L * n)
      throw InvalidArgument("ik-bench --scene " + scene.name() + ": fewer than 1 in 1000 " +
                            "random configurations is collision-free");
    VecX q = detail::random_configuration(c, rng);
    if (scene.free_exact(q)) out.push_back(std::move(q));
  }
  return out;
}

Queries make_queries(const IkBenchSettings& a, KinematicChainPtr chain,
                     const detail::IkScene* scene) {
  Queries w;
  w.chain = std::move(chain);
  w.scene = scene;
  const KinematicChain& c = *w.chain;
  w.samples = !a.samples_in.empty() ? read_samples(a.samples_in, c.dof())
              : scene               ? make_free_samples(c, *scene, a.samples, a.seed)
                                    : make_samples(c, a.samples, a.seed);
  if (!a.samples_out.empty()) write_samples(a.samples_out, c, w.samples);
  Checker checker(c);
  for (const auto& q : w.samples) w.targets.push_back(checker.fk(q));
  // Seeds per protocol: the middle of the limits; or random; or the truth plus 0.05 rad noise.
  std::mt19937_64 rng(a.seed + 1);
  std::normal_distribution<double> noise(0.0, 0.05);
  const std::vector<VecX> random = make_samples(c, static_cast<int>(w.samples.size()), a.seed + 2);
  for (size_t k = 0; k < w.samples.size(); ++k) {
    if (a.seed_mode == "nominal")
      w.seeds.push_back(c.neutral());
    else if (a.seed_mode == "random")
      w.seeds.push_back(random[k]);
    else {
      VecX s = w.samples[k];
      for (int i = 0; i < s.size(); ++i) s[i] += noise(rng);
      w.seeds.push_back(s.cwiseMax(c.lower()).cwiseMin(c.upper()));
    }
  }
  w.settings.budget_s = a.budget_ms * 1e-3;
  w.tol = Vec6::Constant(a.tolerance);
  if (a.rot_tolerance > 0) w.tol.tail<3>().setConstant(a.rot_tolerance);
  w.settings.tolerance = w.tol;
  w.settings.seed = a.seed;
  return w;
}

// The per-query record of query k taking `ms`; `q` the answer when it passed the check, else null.
IkQueryRecord query_record(Checker& checker, const Queries& w, size_t k, const VecX* q, double ms) {
  IkQueryRecord r;
  r.solve_us = ms * 1e3;
  r.found = q != nullptr;
  if (!q) return r;
  const Vec6 e = pose_error(w.targets[k], checker.fk(*q));
  r.position_error = e.head<3>().norm();
  r.orientation_error = e.tail<3>().norm();
  r.joints_error = (*q - w.samples[k]).norm();
  return r;
}

/// Every query to one solver (an armkit solver or a KDL peer), then the first ones again to
/// check determinism. With a scene, armkit's solvers get its collision test as their acceptance
/// test; a solver that takes none (a KDL peer, a plugin) is re-seeded at random while its answer
/// collides, within the same budget; only collision-free answers (exact meshes) count.
IkSolverRow measure_solver(const IkBenchSettings& a, const Queries& w, const std::string& name,
                           IkSolver* solver, peers::KdlIkPeer* peer) {
  IkSolverRow row;
  row.solver = name;
  Checker checker(*w.chain);
  const size_t det_n = std::min<size_t>(w.samples.size(), 200);
  std::mt19937_64 peer_rng(a.seed), reseed_rng(a.seed + 3);
  std::vector<VecX> first_answers;
  IkSettings s = w.settings;
  if (w.scene) s.accept = w.scene->accept();
  auto call = [&](const Pose& X, const VecX& seed, double budget_s, bool& claimed) {
    if (!solver) {
      claimed = true;  // the peer's claim is the check below
      return peer->solve(X, seed, budget_s,
                         std::min(w.tol.head<3>().minCoeff(), w.tol.tail<3>().minCoeff()),
                         peer_rng);
    }
    IkSettings si = s;
    si.budget_s = budget_s;
    IkResult r = solver->solve(X, seed, si);
    claimed = r.solved();
    row.attempts += r.attempts;
    row.iterations += r.iterations;
    row.rejected += r.rejected;
    return std::move(r.q);
  };
  for (size_t k = 0; k < w.samples.size(); ++k) {
    const double cpu0 = thread_cpu_s();
    const auto t0 = std::chrono::steady_clock::now();
    bool claimed = false;
    VecX q = call(w.targets[k], w.seeds[k], s.budget_s, claimed);
    while (w.scene && claimed && checker.ok(w.targets[k], q, w.tol) && !w.scene->free(q)) {
      ++row.colliding;
      const double left =
          s.budget_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (left <= 0) break;
      q = call(w.targets[k], detail::random_configuration(*w.chain, reseed_rng), left, claimed);
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    row.ms.push_back(ms);
    row.cpu_ms_sum += 1e3 * (thread_cpu_s() - cpu0);
    ++row.n;
    const bool found =
        claimed && checker.ok(w.targets[k], q, w.tol) && (!w.scene || w.scene->free_exact(q));
    if (found) {
      ++row.solved;
      row.joint_jump_sum += (q - w.seeds[k]).cwiseAbs().maxCoeff();
    } else if (claimed && solver && !checker.ok(w.targets[k], q, w.tol)) {
      ++row.wrong;
    }
    if (a.csv_format == "picknik")
      row.queries.push_back(query_record(checker, w, k, found ? &q : nullptr, ms));
    if (solver && k < det_n) first_answers.push_back(q);
    progress(name, static_cast<int>(k + 1), static_cast<int>(w.samples.size()), a.quiet);
  }
  // Determinism: the same queries again give bit-identical answers.
  if (solver) {
    for (size_t k = 0; k < det_n; ++k) {
      const IkResult r = solver->solve(w.targets[k], w.seeds[k], s);
      const VecX& prev = first_answers[k];
      if (r.q.size() != prev.size() || (r.q.size() && r.q != prev)) row.deterministic = false;
    }
  }
  return row;
}

std::vector<IkBudgetPoint> budget_sweep(const Queries& w) {
  auto solver = make_ik_solver("armkit", w.chain);
  Checker checker(*w.chain);
  std::vector<IkBudgetPoint> out;
  for (double b : {0.5, 1.0, 2.0, 5.0, 10.0, 50.0}) {
    IkSettings s = w.settings;
    s.budget_s = b * 1e-3;
    int ok = 0;
    for (size_t k = 0; k < w.samples.size(); ++k)
      ok += checker.ok(w.targets[k], solver->solve(w.targets[k], w.seeds[k], s).q, w.tol);
    out.push_back({b, static_cast<double>(ok) / static_cast<double>(w.samples.size())});
  }
  return out;
}

IkAllBranches all_branches(const Queries& w) {
  auto solver = make_ik_solver("analytic", w.chain);
  IkSettings s = w.settings;
  s.mode = IkMode::kAll;
  int covered = 0;
  double branches = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t k = 0; k < w.samples.size(); ++k) {
    const IkResult r = solver->solve(w.targets[k], w.seeds[k], s);
    branches += static_cast<double>(r.solutions.size());
    for (const auto& q : r.solutions)
      if ((q - w.samples[k]).cwiseAbs().maxCoeff() < 1e-6) {
        ++covered;
        break;
      }
  }
  const auto n = static_cast<double>(w.samples.size());
  const double us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / n;
  return {static_cast<double>(covered) / n, branches / n, us};
}

// Thread scaling: the same queries split over T threads, one solver per thread.
std::vector<IkThreadPoint> thread_scaling(const Queries& w, int threads) {
  std::vector<IkThreadPoint> out;
  // T = 1, 2, 4 ... and last `threads` itself when it is not a power of two.
  for (int T = 1; T <= threads; T = T == threads ? threads + 1 : std::min(2 * T, threads)) {
    std::vector<std::thread> pool;
    std::vector<int> solved(static_cast<size_t>(T), 0);
    const auto t0 = std::chrono::steady_clock::now();
    for (int t = 0; t < T; ++t) {
      try {
        pool.emplace_back([&, t] {
          auto solver = make_ik_solver("armkit", w.chain);
          Checker check(*w.chain);
          for (size_t k = static_cast<size_t>(t); k < w.samples.size(); k += static_cast<size_t>(T))
            solved[static_cast<size_t>(t)] += check.ok(
                w.targets[k], solver->solve(w.targets[k], w.seeds[k], w.settings).q, w.tol);
        });
      } catch (const std::system_error& e) {
        for (auto& th : pool) th.join();  // a joinable thread left behind would abort
        throw InvalidArgument("ik-bench: --threads " + std::to_string(threads) +
                              ": cannot start thread " + std::to_string(t + 1) + " (" + e.what() +
                              ")");
      }
    }
    for (auto& th : pool) th.join();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    int total = 0;
    for (int v : solved) total += v;
    out.push_back({T, static_cast<double>(w.samples.size()) / s,
                   static_cast<double>(total) / static_cast<double>(w.samples.size())});
  }
  return out;
}

nlohmann::json row_json(const IkSolverRow& r) {
  double sum = 0;
  for (double m : r.ms) sum += m;
  const double rate = r.n ? static_cast<double>(r.solved) / r.n : 0.0;
  const double mean = r.n ? sum / r.n : 0.0;
  const double jump = r.solved ? r.joint_jump_sum / r.solved : 0.0;
  nlohmann::json j = {{"solver", r.solver},
                      {"solve_rate", rate},
                      {"mean_ms", mean},
                      {"median_ms", percentile(r.ms, 0.5, 0.0)},
                      {"p99_ms", percentile(r.ms, 0.99, 0.0)},
                      {"max_ms", percentile(r.ms, 1.0, 0.0)},
                      {"wrong", r.wrong},
                      {"mean_joint_jump_rad", jump},
                      {"mean_attempts", r.n ? r.attempts / r.n : 0.0},
                      {"mean_iterations", r.n ? r.iterations / r.n : 0.0},
                      {"colliding_answers", r.colliding},
                      {"mean_rejected", r.n ? r.rejected / r.n : 0.0},
                      {"mean_cpu_ms", r.n ? r.cpu_ms_sum / r.n : 0.0}};
  if (r.solver.rfind("kdl", 0) != 0) j["deterministic"] = r.deterministic;
  return j;
}

}  // namespace

namespace detail {
KinematicChainPtr load_bench_chain(const IkBenchSettings& a, bool meshes, std::string* file) {
  auto path = resolve_robot_argument(a.urdf);
  if (!path) throw FileError(a.urdf + ": no such file or shipped robot");
  LoadOptions opts;
  opts.require_meshes = meshes;
  const RobotModelPtr model = load_robot(*path, opts);
  const std::string base = a.base.empty() ? model->link(model->root_link()).name : a.base;
  const std::string tip = a.tip.empty() ? std::string("tool0") : a.tip;
  if (file) *file = path->string();
  return KinematicChain::extract(model, base, tip);
}
}  // namespace detail

IkBenchResult run_ik_bench(const IkBenchSettings& a) {
  return run_ik_bench_range(a, 0, std::numeric_limits<size_t>::max());
}

IkBenchResult run_ik_bench_range(const IkBenchSettings& a, size_t first, size_t count) {
  std::string file;
  // Kinematics only, but for the collision-aware track.
  KinematicChainPtr chain = detail::load_bench_chain(a, !a.scene.empty(), &file);
  const RobotModel* model = &chain->model();
  std::unique_ptr<detail::IkScene> scene;
  if (!a.scene.empty()) {
    scene = std::make_unique<detail::IkScene>(chain, a.scene, a.srdf);
    // The collision model fills its self-pair grids on first use: fill them before any solver is
    // timed, so that every solver meets them alike, whatever its place in the run.
    std::mt19937_64 rng(a.seed + 4);
    for (int i = 0; i < 20000; ++i) (void)scene->free(detail::random_configuration(*chain, rng));
  }
  if (a.samples <= 0 || !(a.budget_ms > 0) || !(a.tolerance > 0))
    throw InvalidArgument("ik-bench: --samples, --budget-ms and --tolerance must be > 0");
  if (a.seed_mode != "nominal" && a.seed_mode != "random" && a.seed_mode != "tracking")
    throw InvalidArgument("ik-bench: --seed-mode must be nominal, random or tracking");
  if (a.csv_format != "summary" && a.csv_format != "picknik")
    throw InvalidArgument("ik-bench: --csv-format must be summary or picknik");
  Queries w = make_queries(a, chain, scene.get());
  if (first > 0 || count < w.samples.size()) {  // a shard: queries [first, first + count)
    if (a.threads > 0) throw InvalidArgument("ik-bench: thread scaling is not measured in a shard");
    first = std::min(first, w.samples.size());
    const auto b = static_cast<long>(first);
    const auto e = static_cast<long>(std::min(w.samples.size() - first, count) + first);
    w.samples = {w.samples.begin() + b, w.samples.begin() + e};
    w.seeds = {w.seeds.begin() + b, w.seeds.begin() + e};
    w.targets = {w.targets.begin() + b, w.targets.begin() + e};
  }

  IkBenchResult res;
  res.robot = model->name();
  res.file = file;
  res.base = chain->base_link();
  res.tip = chain->tip_link();
  res.dof = chain->dof();
  res.samples = w.samples.size();
  res.rotation_tolerance = w.tol[3];
  res.analytic_applies = analytic_ik_applies(*chain);
  if (scene) {
    res.scene = scene->name();
    res.scene_objects = scene->objects();
  }
  std::vector<std::string> names = a.solvers;
  if (names.empty()) {
    names = {"armkit", "lm", "lm_free", "slsqp"};
    if (res.analytic_applies) names.push_back("analytic");
    names.insert(names.end(), {"pinv", "jt", "kdl_nr_jl", "kdl_lma"});
  }
  for (const auto& name : names) {
    std::unique_ptr<IkSolver> solver;
    std::unique_ptr<peers::KdlIkPeer> peer;
    try {
      if (name == "kdl_nr_jl" || name == "kdl_lma")
        peer = std::make_unique<peers::KdlIkPeer>(*chain, name == "kdl_nr_jl"
                                                              ? peers::KdlIkPeer::Kind::kNrJl
                                                              : peers::KdlIkPeer::Kind::kLma);
      else
        solver = make_ik_solver(name, chain);
    } catch (const InvalidArgument& e) {
      if (!a.solvers.empty()) throw;
      res.skipped.push_back(name + ": " + e.what());
      continue;
    }
    res.rows.push_back(measure_solver(a, w, name, solver.get(), peer.get()));
  }
  for (const auto& entry : a.extra_solvers) {
    if (entry.name.empty() || !entry.make)
      throw InvalidArgument("ik-bench: a caller's solver needs a name and a factory");
    const std::unique_ptr<IkSolver> solver = entry.make(chain);
    if (!solver) throw InvalidArgument("ik-bench: the factory of '" + entry.name + "' made none");
    res.rows.push_back(measure_solver(a, w, entry.name, solver.get(), nullptr));
  }
  if (a.budget_sweep) res.budget_sweep = budget_sweep(w);
  if (a.all_branches && res.analytic_applies) res.all_branches = all_branches(w);
  if (a.threads > 0) res.thread_scaling = thread_scaling(w, a.threads);
  return res;
}

std::string ik_bench_json(const IkBenchSettings& a, const IkBenchResult& r) {
  nlohmann::json out;
  out["robot"] = r.robot;
  out["file"] = r.file;
  out["base"] = r.base;
  out["tip"] = r.tip;
  out["dof"] = r.dof;
  out["samples"] = r.samples;
  out["budget_ms"] = a.budget_ms;
  out["tolerance"] = a.tolerance;
  out["rotation_tolerance"] = r.rotation_tolerance;
  out["seed_mode"] = a.seed_mode;
  out["rng_seed"] = a.seed;
  out["analytic_applies"] = r.analytic_applies;
  out["skipped"] = r.skipped;
  if (!r.scene.empty()) {
    out["track"] = "collision-aware";
    out["scene"] = r.scene;
    out["scene_objects"] = r.scene_objects;
  }
  for (const auto& row : r.rows) out["results"].push_back(row_json(row));
  for (const auto& b : r.budget_sweep)
    out["budget_sweep"].push_back({{"budget_ms", b.budget_ms}, {"solve_rate", b.solve_rate}});
  if (r.all_branches)
    out["all_branches"] = {{"truth_found", r.all_branches->truth_found},
                           {"mean_solutions", r.all_branches->mean_solutions},
                           {"mean_us", r.all_branches->mean_us}};
  for (const auto& t : r.thread_scaling)
    out["thread_scaling"].push_back(
        {{"threads", t.threads}, {"queries_per_s", t.queries_per_s}, {"solve_rate", t.solve_rate}});
  return out.dump(2) + "\n";
}

std::string ik_bench_csv(const IkBenchSettings& a, const IkBenchResult& res) {
  std::ostringstream o;
  if (a.csv_format == "picknik") {
    o.precision(10);
    o << "trial,found_ik,solve_time,position_error,orientation_error,joints_error,solver\n";
    for (const auto& row : res.rows) {
      for (size_t k = 0; k < row.queries.size(); ++k) {
        const IkQueryRecord& q = row.queries[k];
        o << k + 1 << ",";
        if (q.found)
          o << "yes," << q.solve_us << "," << q.position_error << "," << q.orientation_error << ","
            << q.joints_error;
        else
          o << "no,not_available,not_available,not_available,not_available";
        o << "," << row.solver << "\n";
      }
    }
    return o.str();
  }
  o << "solver,solve_rate,mean_ms,median_ms,p99_ms,wrong\n";
  for (const auto& row : res.rows) {
    const nlohmann::json r = row_json(row);
    o << r["solver"].get<std::string>() << "," << r["solve_rate"] << "," << r["mean_ms"] << ","
      << r["median_ms"] << "," << r["p99_ms"] << "," << r["wrong"] << "\n";
  }
  return o.str();
}

void print_ik_bench_table(const IkBenchSettings& a, const IkBenchResult& res) {
  std::printf(
      "ik-bench %s: %s -> %s, %d DOF, %zu samples, budget %.3g ms, tolerance %.0e, seeds %s\n",
      res.robot.c_str(), res.base.c_str(), res.tip.c_str(), res.dof, res.samples, a.budget_ms,
      a.tolerance, a.seed_mode.c_str());
  std::printf("  %-10s %9s %9s %9s %9s %6s %6s %-13s %8s %8s\n", "solver", "solve", "mean_ms",
              "median", "p99", "wrong", "jump", "deterministic", "attempts", "iters");
  for (const auto& r : res.rows) {
    const nlohmann::json j = row_json(r);
    std::printf("  %-10s %8.2f%% %9.4f %9.4f %9.4f %6d %6.3f %-13s %8.2f %8.1f\n", r.solver.c_str(),
                100 * j["solve_rate"].get<double>(), j["mean_ms"].get<double>(),
                percentile(r.ms, 0.5, 0.0), percentile(r.ms, 0.99, 0.0), r.wrong,
                j["mean_joint_jump_rad"].get<double>(),
                r.solver.rfind("kdl", 0) == 0 ? "-" : (r.deterministic ? "yes" : "NO"),
                r.n ? r.attempts / r.n : 0.0, r.n ? r.iterations / r.n : 0.0);
  }
  for (const auto& s : res.skipped) std::printf("  skipped %s\n", s.c_str());
  if (a.budget_sweep) {
    std::printf("  success vs budget (armkit):");
    for (const auto& b : res.budget_sweep)
      std::printf(" %.1fms %.2f%%", b.budget_ms, 100 * b.solve_rate);
    std::printf("\n");
  }
  if (res.all_branches)
    std::printf(
        "  all branches (analytic): truth among the solutions %.2f%%, %.2f solutions per pose, "
        "%.2f us per pose\n",
        100 * res.all_branches->truth_found, res.all_branches->mean_solutions,
        res.all_branches->mean_us);
  if (a.threads > 0) {
    std::printf("  thread scaling (armkit):");
    for (const auto& t : res.thread_scaling) std::printf(" %d: %.0f/s", t.threads, t.queries_per_s);
    std::printf(" (machine has %u cores)\n", std::thread::hardware_concurrency());
  }
}

}  // namespace armkit::bench
