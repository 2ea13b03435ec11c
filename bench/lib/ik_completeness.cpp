// `ik-bench --track completeness` (see ik_completeness.hpp).

#include "armkit/bench/ik_completeness.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include "json.hpp"

#include <Eigen/Cholesky>

#include "armkit/core/error.hpp"
#include "ik_common.hpp"

namespace armkit::bench {

namespace {
constexpr double kSame = 1e-3;  // rad, ∞-norm: two answers are one solution

bool among(const std::vector<VecX>& set, const VecX& q) {
  for (const auto& s : set)
    if ((s - q).cwiseAbs().maxCoeff() < kSame) return true;
  return false;
}

// Gauss–Newton from a run's answer to a pose error below 1e-12 (up to 200 steps, each at most
// 0.05 rad): between two solutions a fraction of a degree apart (near a singularity) an answer
// within the 1e-5 tolerance can lie 0.01–0.02 rad from both, and the slow convergence there needs
// more steps than a local descent of the numerical solvers takes. False when it does not converge
// or leaves the limits.
bool polish(const KinematicChain& chain, ChainWorkspace& ws, const Pose& X, VecX& q) {
  const int n = chain.dof();
  for (int it = 0; it < 200; ++it) {
    forward_kinematics(chain, ws, q);
    const Vec6 e = pose_error(X, ws.X_WT);
    if (e.cwiseAbs().maxCoeff() < 1e-12) return chain.within_limits(q, 1e-9);
    jacobian_from_last_fk(chain, ws);
    const Eigen::MatrixXd A = ws.J.transpose() * ws.J + 1e-14 * Eigen::MatrixXd::Identity(n, n);
    VecX dq = A.ldlt().solve(ws.J.transpose() * e);
    const double big = dq.cwiseAbs().maxCoeff();
    if (!std::isfinite(big)) return false;
    if (big > 0.05) dq *= 0.05 / big;
    q += dq;
  }
  return false;
}
}  // namespace

IkCompletenessResult run_ik_completeness(const IkBenchSettings& a,
                                         const IkCompletenessSettings& c) {
  if (c.poses <= 0 || c.restarts <= 0)
    throw InvalidArgument("ik-bench --track completeness: --poses and --restarts must be > 0");
  const KinematicChainPtr chain = detail::load_bench_chain(a, false, nullptr);
  auto all = make_ik_solver(c.solver, chain);
  auto lm = make_ik_solver("lm", chain);
  detail::Checker check(*chain);
  IkCompletenessResult res;
  res.robot = chain->model().name();
  res.base = chain->base_link();
  res.tip = chain->tip_link();
  res.solver = all->name();
  res.dof = chain->dof();
  res.restarts = c.restarts;
  std::mt19937_64 rng(a.seed);
  IkSettings s_all;
  s_all.mode = IkMode::kAll;
  s_all.max_solutions = 4096;
  s_all.budget_s = 10.0;
  s_all.tolerance = Vec6::Constant(a.tolerance);
  IkSettings s_run = s_all;
  s_run.mode = IkMode::kFirst;
  s_run.budget_s = a.budget_ms * 1e-3;
  ChainWorkspace ws(*chain);
  for (int k = 0; k < c.poses; ++k) {
    const VecX truth = detail::random_configuration(*chain, rng);
    const Pose X = check.fk(truth);
    IkCompletenessPose p;
    const auto t0 = std::chrono::steady_clock::now();
    const IkResult r = all->solve(X, chain->neutral(), s_all);
    p.solver_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    p.solutions = static_cast<int>(r.solutions.size());
    p.truth_found = among(r.solutions, truth);
    std::vector<VecX> found;
    for (int i = 0; i < c.restarts; ++i) {
      s_run.seed =
          a.seed + 1000003ull * static_cast<std::uint64_t>(k) + static_cast<std::uint64_t>(i);
      IkResult n = lm->solve(X, detail::random_configuration(*chain, rng), s_run);
      if (!n.solved() || !check.ok(X, n.q, s_run.tolerance)) continue;
      // Near a singularity a pose within 1e-5 can be 1e-3 rad from the exact solution: polish
      // the answer to 1e-12 before telling solutions apart.
      VecX polished = n.q;
      if (polish(*chain, ws, X, polished) && (polished - n.q).cwiseAbs().maxCoeff() < 0.05)
        n.q = polished;
      if (among(found, n.q)) continue;
      found.push_back(n.q);
      if (among(r.solutions, n.q)) continue;
      ++p.missing;
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& q : r.solutions)
        nearest = std::min(nearest, (q - n.q).cwiseAbs().maxCoeff());
      p.missing_distance.push_back(nearest);
    }
    p.restart_solutions = static_cast<int>(found.size());
    res.poses.push_back(p);
    if (!a.quiet) std::fprintf(stderr, "\r  completeness: pose %d/%d", k + 1, c.poses);
  }
  if (!a.quiet) std::fprintf(stderr, "\n");
  return res;
}

std::string ik_completeness_json(const IkCompletenessResult& r) {
  nlohmann::json out = {{"track", "completeness"},
                        {"robot", r.robot},
                        {"base", r.base},
                        {"tip", r.tip},
                        {"dof", r.dof},
                        {"solver", r.solver},
                        {"restarts_per_pose", r.restarts}};
  int missing = 0;
  for (const auto& p : r.poses) {
    missing += p.missing;
    out["poses"].push_back({{"solutions", p.solutions},
                            {"restart_solutions", p.restart_solutions},
                            {"missing", p.missing},
                            {"truth_found", p.truth_found},
                            {"missing_nearest_rad", p.missing_distance},
                            {"solver_ms", p.solver_ms}});
  }
  out["missing"] = missing;
  return out.dump(2) + "\n";
}

void print_ik_completeness(const IkCompletenessResult& r) {
  int sols = 0, runs = 0, missing = 0, truth = 0;
  double ms = 0;
  for (const auto& p : r.poses) {
    sols += p.solutions;
    runs += p.restart_solutions;
    missing += p.missing;
    truth += p.truth_found;
    ms += p.solver_ms;
  }
  const double n = static_cast<double>(r.poses.size());
  std::printf(
      "ik-bench completeness %s: %s -> %s, %s, %zu poses, %d numerical runs each\n"
      "  %s: %.2f solutions a pose (truth among them %d/%zu), %.3f ms a pose\n"
      "  the runs: %.2f distinct solutions a pose; missing from %s: %d\n",
      r.robot.c_str(), r.base.c_str(), r.tip.c_str(), r.solver.c_str(), r.poses.size(), r.restarts,
      r.solver.c_str(), sols / n, truth, r.poses.size(), ms / n, runs / n, r.solver.c_str(),
      missing);
}

}  // namespace armkit::bench
