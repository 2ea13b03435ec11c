#pragma once
// Private to the IK benchmarks (protocol A, the tracking and the collision-aware tracks): the
// independent FK check, the sampling of configurations and the solvers under test (armkit's, the
// KDL peers, the caller's).

#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "armkit/bench/ik_bench.hpp"
#include "armkit/ik/ik.hpp"
#include "kdl_ik_peer.hpp"

namespace armkit::bench::detail {

/// An FK independent of the solvers' (the model's tree FK), for the success check.
class Checker {
 public:
  explicit Checker(const KinematicChain& chain)
      : chain_(chain),
        ws_(chain.model()),
        base_(chain.model().link_index(chain.base_link())),
        tip_(chain.model().link_index(chain.tip_link())),
        qm_(chain.model().neutral_configuration()) {}
  Pose fk(const VecX& q) {
    chain_.write_into_model(q, qm_);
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

/// Uniform within the limits (continuous joints in [−π, π]), 53 random bits per value: the same
/// on every platform.
inline VecX random_configuration(const KinematicChain& chain, std::mt19937_64& rng) {
  VecX q(chain.dof());
  for (int i = 0; i < chain.dof(); ++i) {
    const double lo = chain.is_continuous(i) ? -std::numbers::pi : chain.lower()[i];
    const double hi = chain.is_continuous(i) ? std::numbers::pi : chain.upper()[i];
    q[i] = lo + static_cast<double>(rng() >> 11) * 0x1.0p-53 * (hi - lo);
  }
  return q;
}

/// A solver under test: one of armkit's, a KDL peer, or the caller's (a plugin).
struct BenchSolver {
  std::string name;
  std::unique_ptr<IkSolver> solver;        ///< armkit's or the caller's
  std::unique_ptr<peers::KdlIkPeer> peer;  ///< or a KDL peer
  std::mt19937_64 peer_rng{42};            ///< the peer's restarts
  int last_attempts = 0;                   ///< starts of the last solve (0: a peer's)

  /// The answer (empty when none); `claimed` whether the solver said it solved the query.
  VecX solve(const Pose& X, const VecX& seed, const IkSettings& s, bool& claimed) {
    if (solver) {
      IkResult r = solver->solve(X, seed, s);
      claimed = r.solved();
      last_attempts = r.attempts;
      return std::move(r.q);
    }
    claimed = true;  // the peer's claim is the independent check
    return peer->solve(X, seed, s.budget_s,
                       std::min(s.tolerance.head<3>().minCoeff(), s.tolerance.tail<3>().minCoeff()),
                       peer_rng);
  }
};

/// The solvers named in `settings.solvers` (empty: `defaults`, leaving out, with the reason in
/// `skipped`, those that do not apply to the chain), then the caller's.
inline std::vector<BenchSolver> make_bench_solvers(const IkBenchSettings& settings,
                                                   const KinematicChainPtr& chain,
                                                   const std::vector<std::string>& defaults,
                                                   std::vector<std::string>& skipped) {
  std::vector<BenchSolver> out;
  for (const auto& name : settings.solvers.empty() ? defaults : settings.solvers) {
    BenchSolver b;
    b.name = name;
    b.peer_rng.seed(settings.seed);
    try {
      if (name == "kdl_nr_jl" || name == "kdl_lma")
        b.peer = std::make_unique<peers::KdlIkPeer>(*chain, name == "kdl_nr_jl"
                                                                ? peers::KdlIkPeer::Kind::kNrJl
                                                                : peers::KdlIkPeer::Kind::kLma);
      else
        // "armkit_l2rank": armkit's solver, for a row ranked by the 2-norm (the tracking track).
        b.solver = make_ik_solver(name == "armkit_l2rank" ? "armkit" : name, chain);
    } catch (const InvalidArgument& e) {
      if (!settings.solvers.empty()) throw;
      skipped.push_back(name + ": " + e.what());
      continue;
    }
    out.push_back(std::move(b));
  }
  for (const auto& entry : settings.extra_solvers) {
    if (entry.name.empty() || !entry.make)
      throw InvalidArgument("ik-bench: a caller's solver needs a name and a factory");
    BenchSolver b;
    b.name = entry.name;
    b.solver = entry.make(chain);
    if (!b.solver) throw InvalidArgument("ik-bench: the factory of '" + entry.name + "' made none");
    out.push_back(std::move(b));
  }
  return out;
}

/// Loads the benchmark's chain from `settings` (urdf, base, tip; meshes when `meshes`).
KinematicChainPtr load_bench_chain(const IkBenchSettings& settings, bool meshes, std::string* file);

}  // namespace armkit::bench::detail
