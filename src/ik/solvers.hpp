#pragma once
// Private: the IK solver implementations and their shared restart loop.

#include <chrono>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include "armkit/ik/ik.hpp"

namespace armkit::detail {

/// Default grid of the general 6R search: steps of 2π/grid in q5 and q6.
inline constexpr int kGeneral6rGrid = 96;

class RestartingSolver;

/// Starting points for a local method at pose X_WT: approximate solutions, written to out[0, n),
/// nearest to `seed` first; returns n.
using StartGuesses = std::function<int(const Pose& X_WT, const VecX& seed, std::vector<VecX>& out)>;

std::unique_ptr<IkSolver> make_default_solver(KinematicChainPtr chain);
std::unique_ptr<RestartingSolver> make_lm_solver(KinematicChainPtr chain, bool bounded = true);
std::unique_ptr<IkSolver> make_slsqp_solver(KinematicChainPtr chain);
std::unique_ptr<IkSolver> make_analytic_solver(KinematicChainPtr chain);
std::unique_ptr<IkSolver> make_search_solver(KinematicChainPtr chain);
/// True when the 1-D search of analytic.cpp (or a closed form) covers the chain.
/// Marks `r` (with at least one solution) solved, its answer the solution closest to `seed`
/// by `settings.seed_distance`; in kFirst mode that answer is the only solution kept.
void answer_closest_to_seed(IkResult& r, const VecX& seed, const IkSettings& settings);
/// Whether `chain` has exactly six revolute joints, each its own variable with unit scale and no
/// offset (no mimic or coupled joints); if not, `why` says which.
bool plain_6r_joints(const KinematicChain& chain, std::string* why);
bool search_ik_applies(const KinematicChain& chain, std::string* why_not = nullptr);
/// True for every 6R chain whose joints are its variables (general_6r.cpp applies).
bool general_6r_applies(const KinematicChain& chain, std::string* why_not = nullptr);
/// All solutions of a 6R arm by a grid × grid search over (q5, q6) (general_6r.cpp).
std::unique_ptr<IkSolver> make_general_6r_solver(KinematicChainPtr chain,
                                                 int grid = kGeneral6rGrid);
/// For a chain of the search family that the closed forms miss (axes 2 ∥ 3, axes 4 and 5
/// meeting, axis 6 apart, e.g. an xArm6): the search's residual scanned at `steps` values of q6
/// per way, its sign changes narrowed roughly. Empty for any other chain.
StartGuesses make_search_guesses(KinematicChainPtr chain, int steps);
std::unique_ptr<IkSolver> make_jt_solver(KinematicChainPtr chain);
std::unique_ptr<IkSolver> make_pinv_solver(KinematicChainPtr chain);

/// Tracking from a seed near the target: the straight Cartesian motion from the seed's pose to the
/// target (position on a line, rotation by slerp), followed in sub-steps of 4 mm / 0.02 rad by
/// damped minimum-norm Newton corrections (Levenberg damping where a step does not pay, so it
/// converges at a singular pose too; a joint at a limit that a step pushes out is held there). A
/// sub-step that does not converge or moves a joint more than 0.05 rad is halved, at most five
/// times. The answer is joined to the seed by a continuous joint path.
class SeedContinuation {
 public:
  explicit SeedContinuation(KinematicChainPtr chain);
  /// Whether the continuation is tried: six joints or more, every tolerance finite, the seed
  /// within limits and its pose within 0.05 m and 0.25 rad of X_WT. Keeps the seed's pose for
  /// `follow`.
  bool applies(const Pose& X_WT, const VecX& seed, const IkSettings& settings);
  /// After `applies`: follows the motion from the seed into q. True when q is within the limits
  /// and the tolerance. Adds its Newton steps to `iterations`.
  bool follow(const Pose& X_WT, const VecX& seed, const IkSettings& settings, VecX& q,
              int& iterations);
  /// After `applies`, a redundant arm whose answer q (a solution of X_WT) moves a joint more than
  /// 0.08 rad from the seed: moves q along the self-motion so that its largest joint move from
  /// the seed shrinks (a 1-D minimization along each null-space direction of the Jacobian, then
  /// Newton corrections back onto the pose), while it stays within the limits and the tolerance.
  /// Adds its Newton steps to `iterations`.
  void reduce_largest_move(const Pose& X_WT, const VecX& seed, const IkSettings& settings, VecX& q,
                           int& iterations);

 private:
  /// Newton corrections of q towards X; `done` the fraction of the motion X stands for.
  bool correct(const Pose& X, VecX& q, double done, int& iterations, int cap);
  /// A redundant arm: a small self-motion of q away from the limits it is near.
  void avoid_limits(VecX& q);

  KinematicChainPtr chain_;
  ChainWorkspace ws_;
  Pose X0_ = Pose::Identity();
  double dist_m_ = 0.0, dist_rad_ = 0.0, final_tolerance_ = 1e-6;
  Mat6X Jf_;
  VecX dq_, trial_, sub_q_, free_, z_, start_, d_;
};

/// A local method started from many points: the seed first, then uniform random configurations,
/// until the mode is satisfied or the budget is spent.
class RestartingSolver : public IkSolver {
 public:
  explicit RestartingSolver(KinematicChainPtr chain);

  /// Starting points tried before the uniform restarts: first of all when the seed is far from
  /// the target (over 0.1 m or 0.5 rad off, the seed then right after them), else once the
  /// seed's descent and the local restarts failed (computed only then). Empty: none.
  void set_start_guesses(StartGuesses guesses) { guesses_ = std::move(guesses); }

 protected:
  IkResult do_solve(const Pose& X_WT, const VecX& seed, const IkSettings& settings) override;

  /// One local descent from `q` (in place). Returns true when `q` meets the tolerance within
  /// limits. Adds to `iterations`; must stop by `deadline` or when `iterations` reaches `cap`.
  virtual bool descend(const Pose& X_WT, VecX& q, const IkSettings& settings,
                       std::chrono::steady_clock::time_point deadline, int& iterations,
                       int cap) = 0;

  /// Weighted error and its squared norm: free components (tolerance +inf) weigh 0.
  double weighted_error(const Pose& X_WT, const VecX& q, const Vec6& w, Vec6& e);

  /// Whether q's pose is over 0.1 m or 0.5 rad from X_WT (in the constrained components).
  bool seed_far(const Pose& X_WT, const VecX& q, const Vec6& tolerance);

  /// Uniform within the limits (continuous joints in [-π, π]).
  void random_configuration(std::mt19937_64& rng, VecX& q) const;

  StartGuesses guesses_;
  std::vector<VecX> guess_buf_;
  VecX lo_, hi_;  // limits with continuous joints as ±π for sampling, ±inf for bounds
  VecX bound_lo_, bound_hi_;
  bool from_seed_ = false;  // the descent under way starts at the seed (the first attempt)
};

}  // namespace armkit::detail
