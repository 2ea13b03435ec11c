#pragma once
/// @file
/// Inverse kinematics: solvers behind one interface (settings struct in, result struct out).
/// Outcomes are statuses, never exceptions; malformed input (NaN pose, non-orthonormal rotation,
/// wrong joint count) throws `InvalidArgument`. A solver instance holds scratch space: use one per
/// thread.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "armkit/kinematics/forward_kinematics.hpp"

namespace armkit {

/// What an IK call came to.
enum class IkStatus {
  kSolved,              ///< at least one solution within tolerance and limits
  kNoSolutionInBudget,  ///< none found before the time or iteration budget ran out
  kUnreachable,  ///< shown to have no solution (analytic solvers only), or every solution the
                 ///< analytic solver found was refused by `IkSettings::accept`
};

/// Which solutions to look for.
enum class IkMode {
  kFirst,          ///< stop at the first solution (speed)
  kClosestToSeed,  ///< use the budget, return the solution closest to the seed
  kAll,            ///< use the budget, return all distinct solutions found
};

/// How candidates are ranked against the seed (kClosestToSeed, and the analytic solver in every
/// mode, since it has all branches at hand).
enum class IkSeedDistance {
  kEuclidean,         ///< the 2-norm of q − seed
  kLargestJointMove,  ///< the ∞-norm of q − seed (the smallest largest single-joint move), ties
                      ///< broken by the 2-norm: for tracking a path, where a flip of one joint
                      ///< is what must not happen
};

/// Input of an IK call. Tolerances are per component of the pose error, in the chain's base frame:
/// translation (m) then rotation vector (rad); +inf frees a component (e.g. position-only).
struct IkSettings {
  double budget_s = 0.005;       ///< wall-clock budget per call (s)
  int max_iterations = 1 << 30;  ///< iteration cap over all restarts (determinism)
  IkMode mode = IkMode::kFirst;
  Vec6 tolerance = Vec6::Constant(1e-5);  ///< m, m, m, rad, rad, rad
  std::uint64_t seed = 1;                 ///< RNG seed for restarts (same seed → same answer)
  double distinct = 1e-4;                 ///< solutions closer than this (rad, ∞-norm) are one
  int max_solutions = 64;                 ///< cap for kAll
  IkSeedDistance seed_distance = IkSeedDistance::kEuclidean;
  /// Restarts drawn near the seed (uniform within ±r per joint, r from 0.02 rad doubling every
  /// second restart) before the uniform ones: for tracking, where an answer far from the seed is
  /// a flip. 0: uniform restarts only.
  int local_restarts = 0;
  /// `armkit`, kFirst mode, every tolerance finite, the seed within limits and its pose within
  /// 0.05 m / 0.25 rad of the target (a tracked path): also follow the straight Cartesian motion
  /// from the seed's pose to the target in small sub-steps (damped minimum-norm Newton
  /// corrections, a sub-step halved while it does not converge or would move a joint more than
  /// 0.05 rad). Its answer is joined to the seed by a continuous joint path. The usual stages run
  /// as well, and the continuation's answer wins unless theirs is more than 0.01 rad nearer to the
  /// seed (∞-norm). On a redundant arm an answer that moves a joint more than 0.08 rad is then
  /// moved along the self-motion to shrink its largest joint move (unless `accept` is set). The
  /// analytic solver, where it applies, goes first all the same (it ranks every branch). False:
  /// the usual stages only.
  bool continuation = true;
  /// Optional acceptance test of a solution (chain variables), e.g. "collision-free": when set, a
  /// solution counts only if it returns true; the numerical solvers then restart from new random
  /// configurations and the analytic solver tries its other branches and 2π variants, closest to
  /// the seed first, within the budget. Rejections are counted in `IkResult::rejected`. It runs
  /// on the calling thread, only after the solution met the tolerance and the limits.
  std::function<bool(const VecX&)> accept;
  /// True: `accept` depends on the links' poses alone (a collision test does), so the analytic
  /// solver asks it once per branch rather than once per ±2π variant of the same poses. False
  /// for a test of the joint values themselves.
  bool accept_pose_only = true;

  /// Position only: rotation tolerance +inf.
  [[nodiscard]] static Vec6 position_only(double tol_m = 1e-5);
};

/// Output of an IK call.
struct IkResult {
  IkStatus status = IkStatus::kNoSolutionInBudget;
  VecX q;                       ///< the answer (chain variables), empty unless solved
  std::vector<VecX> solutions;  ///< all distinct solutions found (kAll, kClosestToSeed)
  Vec6 error = Vec6::Zero();    ///< pose error of `q`, or of the best attempt (m, rad)
  int iterations = 0;           ///< solver iterations over all attempts
  int attempts = 0;             ///< starts: the seed plus random restarts
  int rejected = 0;             ///< solutions refused by `IkSettings::accept`
  double elapsed_s = 0.0;       ///< wall-clock time (s)
  [[nodiscard]] bool solved() const { return status == IkStatus::kSolved; }
};

/// Distance of q from the seed as `metric` measures it: the 2-norm or the ∞-norm (rad, m).
double seed_distance(const VecX& q, const VecX& seed, IkSeedDistance metric);

/// True when a ranks before b against the seed under `metric` (kLargestJointMove: the ∞-norm,
/// ties within 1e-12 broken by the 2-norm).
bool closer_to_seed(const VecX& a, const VecX& b, const VecX& seed, IkSeedDistance metric);

/// Pose error e = [p_target − p ; log(R_target · Rᵀ)] in the base frame (m, rad).
Vec6 pose_error(const Pose& X_target, const Pose& X);

/// The pose a fraction t ∈ [0, 1] of the way from a to b: the position on the straight line, the
/// rotation by slerp (the motion a tracked Cartesian step stands for).
Pose interpolate_pose(const Pose& a, const Pose& b, double t);

/// True when |e_i| ≤ tolerance_i for every component.
bool within_tolerance(const Vec6& e, const Vec6& tolerance);

/// Interface of every IK solver.
class IkSolver {
 public:
  explicit IkSolver(KinematicChainPtr chain);
  virtual ~IkSolver() = default;
  IkSolver(const IkSolver&) = delete;
  IkSolver& operator=(const IkSolver&) = delete;

  /// Solves for the TCP pose X_WT (in the chain base frame), starting from `seed` (dof entries).
  /// Every returned solution is within limits and tolerance by the chain's FK.
  /// @throws InvalidArgument for a non-finite or non-rigid pose, a seed of the wrong size or with
  /// NaN, or non-positive tolerances/budget.
  IkResult solve(const Pose& X_WT, const VecX& seed, const IkSettings& settings = {});

  [[nodiscard]] virtual std::string name() const = 0;
  [[nodiscard]] const KinematicChain& chain() const { return *chain_; }

 protected:
  /// Does the work; input is validated. Implementations fill status, q, solutions, counters.
  virtual IkResult do_solve(const Pose& X_WT, const VecX& seed, const IkSettings& settings) = 0;

  /// True when do_solve already checks every returned solution with the chain's FK, limits and
  /// tolerance (the analytic solver must, to tell solutions from branches), so solve() need not.
  [[nodiscard]] virtual bool verifies_itself() const { return false; }

  KinematicChainPtr chain_;
  ChainWorkspace ws_;
};

/// Names accepted by `make_ik_solver`: "armkit" (the default combination), "lm" (damped least
/// squares / Levenberg–Marquardt with bounded steps and restarts), "lm_free" (the same without
/// bounds, answers folded by 2π into the limits), "slsqp" (NLopt), "analytic"
/// (6R with spherical wrist and parallel axes 2–3, or the UR layout), "search" (all solutions of
/// those and of 6R arms with axes 2 ∥ 3 and axes 4, 5 meeting, e.g. an offset wrist: a 1-D search
/// over q6 with subproblems for the rest; about 1 ms a pose; on any other 6R arm it is
/// "general_6r"), "general_6r" (all solutions of any 6R arm, none of its axes need be parallel or
/// meet: a 2-D search over q5, q6 with the 3R position problem of joints 1–3 in closed form, each
/// candidate refined by Newton's method; 15–30 ms a pose, so give it a budget of 0.1 s or more),
/// "jt" (Jacobian transpose), "pinv" (pseudoinverse).
std::vector<std::string> ik_solver_names();

/// @throws InvalidArgument for an unknown name, or "analytic", "search" or "general_6r" on a chain
/// it cannot solve.
std::unique_ptr<IkSolver> make_ik_solver(const std::string& name, KinematicChainPtr chain);

/// True when the analytic solver applies to the chain (detected from its geometry).
bool analytic_ik_applies(const KinematicChain& chain, std::string* why_not = nullptr);

/// Result of inverse velocity kinematics.
struct VelocityIkResult {
  VecX qdot;                    ///< joint velocities (rad/s or m/s)
  double manipulability = 0.0;  ///< sqrt(det(J·Jᵀ)) (Yoshikawa), 0 at a singularity
  double damping = 0.0;         ///< damping λ used (0 away from singularities)
};

/// θ̇ = J⁻¹(q)·ẋ (the seed paper's last equation) for a TCP twist ẋ = [v; ω] in the base frame (m/s,
/// rad/s), as damped least squares θ̇ = Jᵀ(JJᵀ + λ²I)⁻¹ẋ with λ growing only near singularities
/// (manipulability below `threshold`).
/// @throws InvalidArgument if q or the twist have the wrong size or are not finite.
VelocityIkResult velocity_ik(const KinematicChain& chain, ChainWorkspace& ws, const VecX& q,
                             const Vec6& twist, double threshold = 1e-3, double max_damping = 0.05);

}  // namespace armkit
