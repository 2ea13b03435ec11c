#include "ik_cli.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <sstream>
#include <thread>

#include "armkit/core/paths.hpp"
#include "armkit/ik/ik.hpp"
#include "armkit/model/load.hpp"
#include "cli_checks.hpp"
#include "kdl_ik_peer.hpp"
#include "output_file.hpp"
#include "robot_cli.hpp"
#include "stats.hpp"

namespace armkit::cli {
namespace fs = std::filesystem;

namespace {

struct BenchArgs {
  std::string urdf, base, tip;
  int samples = 10000;
  double budget_ms = 5.0;
  std::string seed_mode = "nominal";
  std::vector<std::string> solvers;
  std::string json, csv, samples_in, samples_out;
  std::uint64_t seed = 42;
  double tolerance = 1e-5;
  double rot_tolerance = -1.0;  // rad; < 0: same as tolerance
  int threads = 0;              // > 0: thread-scaling track with 1..threads threads
  bool budget_sweep = false, all_branches = false, quiet = false;
};

struct Row {
  std::string solver;
  int solved = 0, wrong = 0, n = 0;
  std::vector<double> ms;
  double joint_jump_sum = 0.0;  // ∞-norm distance from the seed, summed over successes
  bool deterministic = true;
  double attempts = 0, iterations = 0;  // sums over queries (armkit solvers)
};

// An FK independent of the solvers' (the model's tree FK), for the success check.
class Checker {
 public:
  Checker(const KinematicChain& chain)
      : chain_(chain),
        ws_(chain.model()),
        base_(chain.model().link_index(chain.base_link())),
        tip_(chain.model().link_index(chain.tip_link())),
        qm_(chain.model().neutral_configuration()) {}
  Pose fk(const VecX& q) {
    for (int i = 0; i < chain_.dof(); ++i)
      qm_[chain_.model().joint(chain_.variable_joints()[static_cast<size_t>(i)]).position_index] =
          q[i];
    forward_kinematics(chain_.model(), ws_, qm_);
    return ws_.X_RL[static_cast<size_t>(base_)].inverse() * ws_.X_RL[static_cast<size_t>(tip_)] *
           chain_.X_tip_tcp();
  }
  bool ok(const Pose& target, const VecX& q, const Vec6& tol) {
    if (q.size() != chain_.dof() || !chain_.within_limits(q)) return false;
    return within_tolerance(pose_error(target, fk(q)), tol);
  }

 private:
  const KinematicChain& chain_;
  TreeWorkspace ws_;
  int base_, tip_;
  VecX qm_;
};

std::vector<VecX> make_samples(const KinematicChain& chain, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<VecX> out;
  out.reserve(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    VecX q(chain.dof());
    for (int i = 0; i < chain.dof(); ++i) {
      const double lo = chain.is_continuous(i) ? -std::numbers::pi : chain.lower()[i];
      const double hi = chain.is_continuous(i) ? std::numbers::pi : chain.upper()[i];
      q[i] = lo + static_cast<double>(rng() >> 11) * 0x1.0p-53 * (hi - lo);
    }
    out.push_back(q);
  }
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

void progress(const std::string& what, int done, int total, bool quiet) {
  if (quiet || total <= 0) return;
  if (done % std::max(1, total / 50) != 0 && done != total) return;
  const int width = 30, filled = width * done / total;
  std::fprintf(stderr, "\r  %-12s [%.*s%*s] %d/%d", what.c_str(), filled,
               "##############################", width - filled, "", done, total);
  if (done == total) std::fprintf(stderr, "\n");
}

int ik_bench(const BenchArgs& a) {
  check_writable(a.json);
  check_writable(a.csv);
  auto path = resolve_robot_argument(a.urdf);
  if (!path) throw FileError(a.urdf + ": no such file or shipped robot");
  LoadOptions opts;
  opts.require_meshes = false;  // kinematics only
  const RobotModelPtr model = load_robot(*path, opts);
  const std::string base = a.base.empty() ? model->link(model->root_link()).name : a.base;
  const std::string tip = a.tip.empty() ? std::string("tool0") : a.tip;
  const KinematicChainPtr chain = KinematicChain::extract(model, base, tip);
  if (a.samples <= 0 || !(a.budget_ms > 0) || !(a.tolerance > 0))
    throw InvalidArgument("ik-bench: --samples, --budget-ms and --tolerance must be > 0");
  if (a.seed_mode != "nominal" && a.seed_mode != "random" && a.seed_mode != "tracking")
    throw InvalidArgument("ik-bench: --seed-mode must be nominal, random or tracking");

  std::vector<VecX> samples = a.samples_in.empty() ? make_samples(*chain, a.samples, a.seed)
                                                   : read_samples(a.samples_in, chain->dof());
  if (!a.samples_out.empty()) {
    std::ofstream o(a.samples_out);
    o << "# armkit ik-bench samples: " << chain->base_link() << " -> " << chain->tip_link() << "\n";
    o.precision(17);
    for (const auto& q : samples) {
      for (int i = 0; i < q.size(); ++i) o << (i ? "," : "") << q[i];
      o << "\n";
    }
  }
  Checker checker(*chain);
  std::vector<Pose> targets;
  for (const auto& q : samples) targets.push_back(checker.fk(q));
  // Seeds per protocol: the middle of the limits; or random; or the truth plus 0.05 rad noise.
  std::vector<VecX> seeds;
  {
    std::mt19937_64 rng(a.seed + 1);
    std::normal_distribution<double> noise(0.0, 0.05);
    const std::vector<VecX> random =
        make_samples(*chain, static_cast<int>(samples.size()), a.seed + 2);
    for (size_t k = 0; k < samples.size(); ++k) {
      if (a.seed_mode == "nominal")
        seeds.push_back(chain->neutral());
      else if (a.seed_mode == "random")
        seeds.push_back(random[k]);
      else {
        VecX s = samples[k];
        for (int i = 0; i < s.size(); ++i) s[i] += noise(rng);
        seeds.push_back(s.cwiseMax(chain->lower()).cwiseMin(chain->upper()));
      }
    }
  }

  std::vector<std::string> names = a.solvers;
  if (names.empty()) {
    names = {"armkit", "lm", "lm_free", "slsqp"};
    if (analytic_ik_applies(*chain)) names.push_back("analytic");
    names.insert(names.end(), {"pinv", "jt", "kdl_nr_jl", "kdl_lma"});
  }
  IkSettings settings;
  settings.budget_s = a.budget_ms * 1e-3;
  Vec6 tol = Vec6::Constant(a.tolerance);
  if (a.rot_tolerance > 0) tol.tail<3>().setConstant(a.rot_tolerance);
  settings.tolerance = tol;
  settings.seed = a.seed;

  std::vector<Row> rows;
  std::vector<std::string> skipped;
  const size_t det_n = std::min<size_t>(samples.size(), 200);
  for (const auto& name : names) {
    Row row;
    row.solver = name;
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
      skipped.push_back(name + ": " + e.what());
      continue;
    }
    std::mt19937_64 peer_rng(a.seed);
    std::vector<VecX> first_answers;
    for (size_t k = 0; k < samples.size(); ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      VecX q;
      bool claimed = false;
      if (solver) {
        const IkResult r = solver->solve(targets[k], seeds[k], settings);
        claimed = r.solved();
        q = r.q;
        row.attempts += r.attempts;
        row.iterations += r.iterations;
      } else {
        q = peer->solve(targets[k], seeds[k], settings.budget_s,
                        std::min(tol.head<3>().minCoeff(), tol.tail<3>().minCoeff()), peer_rng);
        claimed = true;  // the peer's claim is the check below
      }
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      row.ms.push_back(ms);
      ++row.n;
      if (claimed && checker.ok(targets[k], q, tol)) {
        ++row.solved;
        row.joint_jump_sum += (q - seeds[k]).cwiseAbs().maxCoeff();
      } else if (claimed && solver) {
        ++row.wrong;
      }
      if (solver && k < det_n) first_answers.push_back(q);
      progress(name, static_cast<int>(k + 1), static_cast<int>(samples.size()), a.quiet);
    }
    // Determinism: the same queries again give bit-identical answers.
    if (solver) {
      for (size_t k = 0; k < det_n; ++k) {
        const IkResult r = solver->solve(targets[k], seeds[k], settings);
        const VecX& prev = first_answers[k];
        if (r.q.size() != prev.size() || (r.q.size() && r.q != prev)) row.deterministic = false;
      }
    }
    rows.push_back(std::move(row));
  }

  nlohmann::json out;
  out["robot"] = model->name();
  out["file"] = path->string();
  out["base"] = chain->base_link();
  out["tip"] = chain->tip_link();
  out["dof"] = chain->dof();
  out["samples"] = samples.size();
  out["budget_ms"] = a.budget_ms;
  out["tolerance"] = a.tolerance;
  out["rotation_tolerance"] = tol[3];
  out["seed_mode"] = a.seed_mode;
  out["rng_seed"] = a.seed;
  out["analytic_applies"] = analytic_ik_applies(*chain);
  out["skipped"] = skipped;
  std::printf(
      "ik-bench %s: %s -> %s, %d DOF, %zu samples, budget %.3g ms, tolerance %.0e, seeds %s\n",
      model->name().c_str(), chain->base_link().c_str(), chain->tip_link().c_str(), chain->dof(),
      samples.size(), a.budget_ms, a.tolerance, a.seed_mode.c_str());
  std::printf("  %-10s %9s %9s %9s %9s %6s %6s %-13s %8s %8s\n", "solver", "solve", "mean_ms",
              "median", "p99", "wrong", "jump", "deterministic", "attempts", "iters");
  for (const auto& r : rows) {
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
                        {"mean_iterations", r.n ? r.iterations / r.n : 0.0}};
    if (r.solver.rfind("kdl", 0) != 0) j["deterministic"] = r.deterministic;
    out["results"].push_back(j);
    std::printf("  %-10s %8.2f%% %9.4f %9.4f %9.4f %6d %6.3f %-13s %8.2f %8.1f\n", r.solver.c_str(),
                100 * rate, mean, percentile(r.ms, 0.5, 0.0), percentile(r.ms, 0.99, 0.0), r.wrong,
                jump, r.solver.rfind("kdl", 0) == 0 ? "-" : (r.deterministic ? "yes" : "NO"),
                r.n ? r.attempts / r.n : 0.0, r.n ? r.iterations / r.n : 0.0);
  }
  for (const auto& s : skipped) std::printf("  skipped %s\n", s.c_str());

  if (a.budget_sweep) {
    auto solver = make_ik_solver("armkit", chain);
    std::printf("  success vs budget (armkit):");
    for (double b : {0.5, 1.0, 2.0, 5.0, 10.0, 50.0}) {
      IkSettings s = settings;
      s.budget_s = b * 1e-3;
      int ok = 0;
      for (size_t k = 0; k < samples.size(); ++k)
        ok += checker.ok(targets[k], solver->solve(targets[k], seeds[k], s).q, tol);
      const double rate = static_cast<double>(ok) / static_cast<double>(samples.size());
      out["budget_sweep"].push_back({{"budget_ms", b}, {"solve_rate", rate}});
      std::printf(" %.1fms %.2f%%", b, 100 * rate);
    }
    std::printf("\n");
  }
  if (a.all_branches && analytic_ik_applies(*chain)) {
    auto solver = make_ik_solver("analytic", chain);
    IkSettings s = settings;
    s.mode = IkMode::kAll;
    int covered = 0;
    double branches = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (size_t k = 0; k < samples.size(); ++k) {
      const IkResult r = solver->solve(targets[k], seeds[k], s);
      branches += static_cast<double>(r.solutions.size());
      for (const auto& q : r.solutions)
        if ((q - samples[k]).cwiseAbs().maxCoeff() < 1e-6) {
          ++covered;
          break;
        }
    }
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() /
        static_cast<double>(samples.size());
    const double cov = static_cast<double>(covered) / static_cast<double>(samples.size());
    out["all_branches"] = {{"truth_found", cov},
                           {"mean_solutions", branches / static_cast<double>(samples.size())},
                           {"mean_us", us}};
    std::printf(
        "  all branches (analytic): truth among the solutions %.2f%%, %.2f solutions per pose, "
        "%.2f us per pose\n",
        100 * cov, branches / static_cast<double>(samples.size()), us);
  }
  if (a.threads > 0) {
    // Thread scaling: the same queries split over T threads, one solver per thread.
    std::printf("  thread scaling (armkit):");
    for (int T = 1; T <= a.threads; T *= 2) {
      std::vector<std::thread> pool;
      std::vector<int> solved(static_cast<size_t>(T), 0);
      const auto t0 = std::chrono::steady_clock::now();
      for (int t = 0; t < T; ++t) {
        pool.emplace_back([&, t] {
          auto solver = make_ik_solver("armkit", chain);
          Checker check(*chain);
          for (size_t k = static_cast<size_t>(t); k < samples.size(); k += static_cast<size_t>(T))
            solved[static_cast<size_t>(t)] +=
                check.ok(targets[k], solver->solve(targets[k], seeds[k], settings).q, tol);
        });
      }
      for (auto& th : pool) th.join();
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      int total = 0;
      for (int v : solved) total += v;
      const double qps = static_cast<double>(samples.size()) / s;
      out["thread_scaling"].push_back(
          {{"threads", T},
           {"queries_per_s", qps},
           {"solve_rate", static_cast<double>(total) / static_cast<double>(samples.size())}});
      std::printf(" %d: %.0f/s", T, qps);
      if (T * 2 > a.threads && T != a.threads) T = a.threads / 2;  // end on a.threads
    }
    std::printf(" (machine has %u cores)\n", std::thread::hardware_concurrency());
  }
  if (!a.json.empty()) {
    write_file(a.json, out.dump(2) + "\n");
  }
  if (!a.csv.empty()) {
    std::ostringstream o;
    o << "solver,solve_rate,mean_ms,median_ms,p99_ms,wrong\n";
    for (const auto& r : out["results"])
      o << r["solver"].get<std::string>() << "," << r["solve_rate"] << "," << r["mean_ms"] << ","
        << r["median_ms"] << "," << r["p99_ms"] << "," << r["wrong"] << "\n";
    write_file(a.csv, o.str());
  }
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
  auto b = std::make_shared<BenchArgs>();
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
         "comma-separated subset (armkit,lm,lm_free,slsqp,analytic,pinv,jt,kdl_nr_jl,kdl_lma)")
      ->delimiter(',');
  cmd->add_option("--tolerance", b->tolerance,
                  "per-component pose tolerance (m and rad, default 1e-5)");
  cmd->add_option(
      "--rot-tolerance", b->rot_tolerance,
      "rotation tolerance (rad) when it differs, e.g. the loose track: --tolerance 1e-3 "
      "--rot-tolerance 1e-2");
  cmd->add_option("--threads", b->threads,
                  "extension: thread scaling with 1, 2, 4 ... up to N threads");
  cmd->add_option("--rng-seed", b->seed,
                  "seed of the sample set and the solvers' restarts (default 42)");
  cmd->add_option("--json", b->json, "write results as JSON")->check(file_name());
  cmd->add_option("--csv", b->csv, "write results as CSV")->check(file_name());
  cmd->add_option("--samples-in", b->samples_in,
                  "read the configurations from a file (one per line)");
  cmd->add_option("--samples-out", b->samples_out, "write the configurations to a file");
  cmd->add_flag("--budget-sweep", b->budget_sweep,
                "extension: armkit's success vs budget 0.5–50 ms");
  cmd->add_flag("--all-branches", b->all_branches,
                "extension: analytic all-branch coverage and time");
  cmd->add_flag("--quiet", b->quiet, "no progress bar");
  cmd->callback([&run, b] { run = [=] { return ik_bench(*b); }; });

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
  one->add_option("--mode", i->mode, "first, closest (default) or all");
  one->add_option("--budget-ms", i->budget_ms, "budget (ms)");
  one->add_flag("--deg", i->degrees, "angles in degrees");
  one->add_flag("--json", i->json, "print JSON");
  one->callback([&run, i] { run = [=] { return ik_one(*i); }; });
}

}  // namespace armkit::cli
