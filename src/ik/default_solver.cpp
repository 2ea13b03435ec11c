// armkit's default IK: the analytic solver where the geometry allows it (all branches in
// microseconds); otherwise Levenberg–Marquardt (unbounded then folded, and bounded) with restarts,
// SLSQP for queries LM keeps missing, then LM again. On an arm of the search family that the
// closed forms miss, LM's first restarts after the seed are the branches a coarse scan of the
// search residual approximates.

#include <algorithm>
#include <chrono>

#include "solvers.hpp"

namespace armkit::detail {

namespace {

// Steps of q6 per way in the coarse scan. xArm6, protocol A, 2,000 samples, callgrind: 272k
// instructions a query without guesses, 203k / 209k / 217k with 8 / 12 / 16 steps; p99
// iterations 149 → 43 / 29 / 27.
constexpr int kGuessSteps = 12;

// rad: the continuation's answer wins when its step from the seed is at most this much larger
// than the stages' (its self-motion away from the limits moves a redundant arm a little more).
constexpr double kContinuationSlack = 0.01;

class DefaultSolver final : public IkSolver {
 public:
  explicit DefaultSolver(KinematicChainPtr chain)
      : IkSolver(chain),
        lm_(make_lm_solver(chain)),
        lm_free_(make_lm_solver(chain, false)),
        slsqp_(make_slsqp_solver(chain)),
        continuation_(chain) {
    if (analytic_ik_applies(*chain)) analytic_ = make_analytic_solver(chain);
    // An arm of the search family outside the closed forms (an offset wrist, e.g. an xArm6):
    // when the seed's descent misses, LM starts from the branches a coarse scan of the search
    // residual approximates before it draws random restarts.
    lm_free_->set_start_guesses(make_search_guesses(chain, kGuessSteps));
  }
  [[nodiscard]] std::string name() const override { return "armkit"; }

 protected:
  IkResult do_solve(const Pose& X_WT, const VecX& seed, const IkSettings& settings) override {
    const auto t0 = std::chrono::steady_clock::now();
    bool proven_unreachable = false;
    if (analytic_) {
      IkResult a = analytic_->solve(X_WT, seed, settings);
      if (a.solved()) return a;
      // Every branch met the pose and the acceptance test refused them all: the branches are all
      // the solutions there are, so the numerical stages would only spend the budget.
      if (a.rejected > 0 && a.status == IkStatus::kUnreachable) return a;
      // Near a singularity the closed form can miss by rounding; the numerical method still tries,
      // but a miss then stays "unreachable".
      proven_unreachable = a.status == IkStatus::kUnreachable;
    }
    if (!settings.continuation || settings.mode != IkMode::kFirst ||
        !continuation_.applies(X_WT, seed, settings))
      return numeric(X_WT, seed, settings, t0, proven_unreachable);
    // A tracked path: the continuation from the seed, and the usual stages; the answer nearer to
    // the seed (∞-norm) wins, the continuation on a tie. The stages' descent from the seed lands
    // on a distant solution now and then near a singularity or a limit; the continuation's
    // sub-steps then stay on the seed's branch. Where the continuation crosses a near-singular
    // pose with a large motion, the stages' answer is the nearer one.
    int iterations = 0;
    cont_q_.resize(seed.size());
    const bool reached = continuation_.follow(X_WT, seed, settings, cont_q_, iterations) &&
                         (!settings.accept || settings.accept(cont_q_));
    IkSettings s = settings;
    s.max_iterations = std::max(1, settings.max_iterations - iterations);
    IkResult r = numeric(X_WT, seed, s, t0, proven_unreachable);
    // The continuation starts from the seed too: one start with the stages' descent from it.
    r.iterations += iterations;
    r.attempts = std::max(r.attempts, 1);
    if (reached && (!r.solved() || (cont_q_ - seed).cwiseAbs().maxCoeff() <=
                                       (r.q - seed).cwiseAbs().maxCoeff() + kContinuationSlack)) {
      r.status = IkStatus::kSolved;
      r.q = cont_q_;
      r.solutions = {cont_q_};
    }
    if (r.solved() && !settings.accept) {
      // A step of more than 0.08 rad on a redundant arm: the self-motion shrinks its largest
      // joint move (the one a tracked path's jump is measured by).
      continuation_.reduce_largest_move(X_WT, seed, settings, r.q, r.iterations);
      r.solutions = {r.q};
    }
    return r;
  }

 private:
  IkResult numeric(const Pose& X_WT, const VecX& seed, const IkSettings& settings,
                   std::chrono::steady_clock::time_point t0, bool proven_unreachable) {
    // Unbounded LM folded into the limits solves almost everything within a fraction of the budget
    // (measured faster than bounded LM on 8 of 9 shared arms, equal on the ninth). The rare query
    // it keeps missing gets bounded LM, then SLSQP, whose different steps escape LM's traps, then
    // unbounded LM again from new restarts.
    auto remaining = [&] {
      return settings.budget_s -
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    IkResult total;
    const struct {
      IkSolver* solver;
      double share;
      std::uint64_t salt;
    } stages[] = {{lm_free_.get(), 0.35, 0},
                  {lm_.get(), 0.35, 1},
                  {slsqp_.get(), 0.5, 2},
                  {lm_free_.get(), 1.0, 3}};
    for (const auto& stage : stages) {
      IkSettings s = settings;
      s.budget_s = stage.share * remaining();
      s.seed = settings.seed + 0x9e3779b97f4a7c15ull * stage.salt;
      s.max_iterations = settings.max_iterations - total.iterations;
      if (s.budget_s <= 0 || s.max_iterations <= 0) break;
      IkResult r = stage.solver->solve(X_WT, seed, s);
      r.iterations += total.iterations;
      r.attempts += total.attempts;
      r.rejected += total.rejected;
      if (r.solved()) return r;
      total.iterations = r.iterations;
      total.attempts = r.attempts;
      total.rejected = r.rejected;
    }
    if (proven_unreachable) total.status = IkStatus::kUnreachable;
    return total;
  }

  std::unique_ptr<IkSolver> lm_;
  std::unique_ptr<RestartingSolver> lm_free_;
  std::unique_ptr<IkSolver> slsqp_;
  std::unique_ptr<IkSolver> analytic_;
  SeedContinuation continuation_;
  VecX cont_q_;
};

}  // namespace

std::unique_ptr<IkSolver> make_default_solver(KinematicChainPtr chain) {
  return std::make_unique<DefaultSolver>(std::move(chain));
}

}  // namespace armkit::detail
