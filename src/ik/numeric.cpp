// Numerical IK: the restart loop shared by the local methods, and three of them:
// Levenberg–Marquardt with bounded steps (armkit's workhorse), and the paper's related-work
// baselines, Jacobian transpose and plain pseudoinverse.

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <numbers>

#include "solvers.hpp"

namespace armkit::detail {

namespace {
constexpr int kMaxDof = 16;
using SmallMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof>;
using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;

bool is_distinct(const std::vector<VecX>& found, const VecX& q, double tol) {
  for (const auto& f : found)
    if ((f - q).cwiseAbs().maxCoeff() <= tol) return false;
  return true;
}
}  // namespace

RestartingSolver::RestartingSolver(KinematicChainPtr chain) : IkSolver(std::move(chain)) {
  const int n = chain_->dof();
  lo_ = chain_->lower();
  hi_ = chain_->upper();
  bound_lo_ = lo_;
  bound_hi_ = hi_;
  for (int i = 0; i < n; ++i) {
    if (chain_->is_continuous(i)) {
      lo_[i] = -std::numbers::pi;
      hi_[i] = std::numbers::pi;
    }
  }
}

void RestartingSolver::random_configuration(std::mt19937_64& rng, VecX& q) const {
  for (int i = 0; i < q.size(); ++i) {
    // 53 random bits → [0, 1): the same on every platform, unlike std::uniform_real_distribution.
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    q[i] = lo_[i] + u * (hi_[i] - lo_[i]);
  }
}

bool RestartingSolver::seed_far(const Pose& X_WT, const VecX& q, const Vec6& tolerance) {
  constexpr double kFarM = 0.1, kFarRad = 0.5;
  forward_kinematics(*chain_, ws_, q);
  const Vec6 e = pose_error(X_WT, ws_.X_WT);
  double p = 0, o = 0;
  for (int i = 0; i < 3; ++i) {
    if (std::isfinite(tolerance[i])) p += e[i] * e[i];
    if (std::isfinite(tolerance[i + 3])) o += e[i + 3] * e[i + 3];
  }
  return p > kFarM * kFarM || o > kFarRad * kFarRad;
}

double RestartingSolver::weighted_error(const Pose& X_WT, const VecX& q, const Vec6& w, Vec6& e) {
  forward_kinematics(*chain_, ws_, q);
  e = pose_error(X_WT, ws_.X_WT).cwiseProduct(w);
  return e.squaredNorm();
}

IkResult RestartingSolver::do_solve(const Pose& X_WT, const VecX& seed,
                                    const IkSettings& settings) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(settings.budget_s));
  std::mt19937_64 rng(settings.seed);
  IkResult r;
  VecX q = seed.cwiseMax(bound_lo_).cwiseMin(bound_hi_);
  int n_guesses = -1, next_guess = 0;  // -1: not computed yet
  // A seed far from the target (protocol A's middle of the limits) is no better a start than the
  // guesses: they go first and the seed after them. A seed near it (a tracked path) goes first.
  bool at_seed = true, seed_pending = false;
  if (guesses_ && seed_far(X_WT, q, settings.tolerance)) {
    n_guesses = guesses_(X_WT, seed, guess_buf_);
    if (n_guesses > 0) {
      q = guess_buf_[static_cast<size_t>(next_guess++)];
      at_seed = false;
      seed_pending = true;
    }
  }
  while (true) {
    ++r.attempts;
    from_seed_ = at_seed;
    at_seed = false;
    bool ok = descend(X_WT, q, settings, deadline, r.iterations, settings.max_iterations);
    if (ok && settings.accept && !settings.accept(q)) {
      ok = false;
      ++r.rejected;
    }
    if (ok && is_distinct(r.solutions, q, settings.distinct)) {
      r.solutions.push_back(q);
      if (settings.mode == IkMode::kFirst) break;
      if (settings.mode == IkMode::kAll &&
          static_cast<int>(r.solutions.size()) >= settings.max_solutions)
        break;
    }
    if (Clock::now() >= deadline || r.iterations >= settings.max_iterations) break;
    if (guesses_ && n_guesses < 0 && r.attempts > settings.local_restarts)
      n_guesses = guesses_(X_WT, seed, guess_buf_);
    if (next_guess < n_guesses) {
      q = guess_buf_[static_cast<size_t>(next_guess++)];
    } else if (seed_pending) {
      q = seed.cwiseMax(bound_lo_).cwiseMin(bound_hi_);
      at_seed = true;
      seed_pending = false;
    } else if (r.attempts <= settings.local_restarts) {
      const double radius = 0.02 * std::exp2(0.5 * (r.attempts - 1));
      for (int i = 0; i < q.size(); ++i)
        q[i] = seed[i] + radius * (2.0 * static_cast<double>(rng() >> 11) * 0x1.0p-53 - 1.0);
      q = q.cwiseMax(bound_lo_).cwiseMin(bound_hi_);
    } else {
      random_configuration(rng, q);
    }
  }
  if (r.solutions.empty()) return r;
  r.status = IkStatus::kSolved;
  size_t best = 0;
  if (settings.mode != IkMode::kFirst) {
    for (size_t i = 1; i < r.solutions.size(); ++i)
      if (closer_to_seed(r.solutions[i], r.solutions[best], seed, settings.seed_distance)) best = i;
  }
  r.q = r.solutions[best];
  return r;
}

namespace {

Vec6 weights_of(const Vec6& tolerance) {
  Vec6 w;
  for (int i = 0; i < 6; ++i) w[i] = std::isfinite(tolerance[i]) ? 1.0 : 0.0;
  return w;
}

// Levenberg–Marquardt on the 6-D pose error with box constraints handled by an active set: joints
// at a bound whose step would leave it are frozen for that step, and the step is shortened so that
// the others stop at their bounds rather than being clamped into a corner.
//
// Unbounded variant ("lm_free"): the same descent ignoring the limits, then every revolute joint
// folded by multiples of 2π into its range; it succeeds only if the folded answer is within limits.
// It reaches solutions that lie against a bound from directions the bounded descent cannot.
class LmSolver final : public RestartingSolver {
 public:
  LmSolver(KinematicChainPtr chain, bool bounded)
      : RestartingSolver(std::move(chain)), bounded_(bounded) {
    if (!bounded_) {
      const double inf = std::numeric_limits<double>::infinity();
      bound_lo_.setConstant(-inf);
      bound_hi_.setConstant(inf);
    }
  }
  [[nodiscard]] std::string name() const override { return bounded_ ? "lm" : "lm_free"; }

 protected:
  bool descend(const Pose& X_WT, VecX& q, const IkSettings& settings,
               std::chrono::steady_clock::time_point deadline, int& iterations, int cap) override {
    if (from_seed_) start_ = q;
    const bool ok =
        descend_bounded(X_WT, q, settings, deadline, iterations, cap, bound_lo_, bound_hi_);
    if (!ok || bounded_) return ok;
    const VecX& lo = chain_->lower();
    const VecX& hi = chain_->upper();
    for (int i = 0; i < q.size(); ++i) {
      if (chain_->is_prismatic(i) || chain_->is_continuous(i)) continue;
      const double two_pi = 2.0 * std::numbers::pi;
      if (q[i] < lo[i]) q[i] += two_pi * std::ceil((lo[i] - q[i]) / two_pi);
      if (q[i] > hi[i]) q[i] -= two_pi * std::ceil((q[i] - hi[i]) / two_pi);
    }
    if (chain_->within_limits(q)) return true;
    if (from_seed_) {
      // The seed's descent met the pose beyond a limit: the seed is near that limit (a tracked
      // path pushing a joint into it). The bounded descent from the seed stops that joint at its
      // limit and moves the others, which keeps the answer next to the seed; a restart would not.
      q = start_.cwiseMax(chain_->lower()).cwiseMin(chain_->upper());
    } else if (redundant(settings.tolerance)) {
      // A redundant arm's solutions form a self-motion manifold: the one met beyond a limit has
      // neighbours within the limits more often than not, and the bounded descent from it,
      // clamped, reaches one in a few steps (measured: 30.5 → 24.6 mean iterations on a Panda,
      // p99 252 → 155), where a new restart would start over.
      q = q.cwiseMax(chain_->lower()).cwiseMin(chain_->upper());
    } else {
      return false;
    }
    return descend_bounded(X_WT, q, settings, deadline, iterations, cap, chain_->lower(),
                           chain_->upper());
  }

  // More variables than constrained pose components (a free component adds one).
  [[nodiscard]] bool redundant(const Vec6& tolerance) const {
    int constrained = 0;
    for (int i = 0; i < 6; ++i) constrained += std::isfinite(tolerance[i]) ? 1 : 0;
    return chain_->dof() > constrained;
  }

  bool descend_bounded(const Pose& X_WT, VecX& q, const IkSettings& settings,
                       std::chrono::steady_clock::time_point deadline, int& iterations, int cap,
                       const VecX& bound_lo, const VecX& bound_hi) {
    // A descent gets 12 iterations, and 6 more when it is then within 1 cm / 0.01 rad (where
    // LM converges fast): the descents cut at 12 just short of the tolerance are the cheapest
    // successes there are.
    constexpr int kMaxLocalIterations = 12, kExtraIterations = 6;
    constexpr double kNearSquared = 1e-4;
    int max_iterations = kMaxLocalIterations;
    const int n = chain_->dof();
    const Vec6 w = weights_of(settings.tolerance);
    Vec6 e;
    double err = weighted_error(X_WT, q, w, e);
    bool fk_at_q = true;
    double lambda = 1e-3;
    int stalls = 0;
    for (int it = 0; it < max_iterations && iterations < cap; ++it) {
      if (within_tolerance(e, settings.tolerance)) return true;
      if (it == kMaxLocalIterations - 1 && err < kNearSquared)
        max_iterations = kMaxLocalIterations + kExtraIterations;
      if ((it & 7) == 7 && std::chrono::steady_clock::now() >= deadline) return false;
      ++iterations;
      // The workspace holds FK at q when the last evaluation was an accepted step (or the start).
      if (fk_at_q)
        jacobian_from_last_fk(*chain_, ws_, JacobianFrame::kWorld);
      else
        jacobian(*chain_, ws_, q, JacobianFrame::kWorld);
      for (int i = 0; i < 6; ++i) ws_.J.row(i) *= w[i];
      const SmallVec g = ws_.J.transpose().lazyProduct(e);  // descent direction of ½|e|²
      // Active set: joints pinned at a bound by the gradient.
      int free_idx[kMaxDof];
      int nf = 0;
      for (int i = 0; i < n; ++i) {
        const bool at_lo = q[i] <= bound_lo[i] && g[i] < 0;
        const bool at_hi = q[i] >= bound_hi[i] && g[i] > 0;
        if (!at_lo && !at_hi) free_idx[nf++] = i;
      }
      Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxDof> Jf(6, n);
      SmallMat A;
      SmallVec b;
      auto normal_equations = [&] {
        Jf.resize(6, nf);
        for (int k = 0; k < nf; ++k) Jf.col(k) = ws_.J.col(free_idx[k]);
        // Coefficient-wise products: at 6 × n the blocked matrix product costs more than it saves.
        A.noalias() = Jf.transpose().lazyProduct(Jf);
        b.noalias() = Jf.transpose().lazyProduct(e);
      };
      if (nf == 0) return false;
      normal_equations();
      bool accepted = false;
      while (!accepted && lambda < 1e8) {
        SmallMat Ad = A;
        Ad.diagonal().array() += lambda * (1.0 + A.diagonal().array());
        // Ad is positive definite for lambda > 0: Cholesky needs no pivoting (cheaper than LDLT).
        const SmallVec dq = Ad.llt().solve(b);
        // A joint at a bound that the step (not only the gradient) pushes out of it joins the
        // active set; without this the step would be cut to nothing at that joint.
        int kept = 0;
        for (int k = 0; k < nf; ++k) {
          const int i = free_idx[k];
          if (!((q[i] <= bound_lo[i] && dq[k] < 0) || (q[i] >= bound_hi[i] && dq[k] > 0)))
            free_idx[kept++] = i;
        }
        if (kept < nf) {
          nf = kept;
          if (nf == 0) return false;
          normal_equations();
          continue;
        }
        // Longest step along dq (≤ 1) that keeps the free joints within their bounds.
        double alpha = 1.0;
        for (int k = 0; k < nf; ++k) {
          const int i = free_idx[k];
          if (dq[k] > 0 && std::isfinite(bound_hi[i]))
            alpha = std::min(alpha, (bound_hi[i] - q[i]) / dq[k]);
          if (dq[k] < 0 && std::isfinite(bound_lo[i]))
            alpha = std::min(alpha, (bound_lo[i] - q[i]) / dq[k]);
        }
        alpha = std::max(alpha, 0.0);
        VecX& trial = trial_;
        trial = q;
        for (int k = 0; k < nf; ++k) trial[free_idx[k]] += alpha * dq[k];
        trial = trial.cwiseMax(bound_lo).cwiseMin(bound_hi);
        Vec6 e_new;
        const double err_new = weighted_error(X_WT, trial, w, e_new);
        if (err_new < err) {
          const double step = (trial - q).cwiseAbs().maxCoeff();
          q = trial;
          e = e_new;
          stalls = (err - err_new < 1e-6 * err && step < 1e-9) ? stalls + 1 : 0;
          err = err_new;
          lambda = std::max(lambda * 0.2, 1e-9);
          accepted = true;
          fk_at_q = true;
        } else {
          lambda *= 8.0;
          fk_at_q = false;
        }
      }
      if (!accepted || stalls > 2) return false;
    }
    return within_tolerance(e, settings.tolerance);
  }

 private:
  bool bounded_;
  VecX trial_, start_;
};

// The related-work baselines: a fixed step rule on the weighted error, clamped to the limits.
class ClampedStepSolver : public RestartingSolver {
 public:
  ClampedStepSolver(KinematicChainPtr chain, int max_iterations, int deadline_mask)
      : RestartingSolver(std::move(chain)),
        max_iterations_(max_iterations),
        deadline_mask_(deadline_mask) {}

 protected:
  /// The step dq for error e with ws_.J (weighted) at the current configuration; false to stop.
  virtual bool step(const Vec6& e, SmallVec& dq) const = 0;

  bool descend(const Pose& X_WT, VecX& q, const IkSettings& settings,
               std::chrono::steady_clock::time_point deadline, int& iterations, int cap) override {
    const Vec6 w = weights_of(settings.tolerance);
    Vec6 e;
    weighted_error(X_WT, q, w, e);
    SmallVec dq;
    for (int it = 0; it < max_iterations_ && iterations < cap; ++it) {
      if (within_tolerance(e, settings.tolerance)) return true;
      if ((it & deadline_mask_) == deadline_mask_ && std::chrono::steady_clock::now() >= deadline)
        return false;
      ++iterations;
      jacobian(*chain_, ws_, q, JacobianFrame::kWorld);
      for (int i = 0; i < 6; ++i) ws_.J.row(i) *= w[i];
      if (!step(e, dq)) return false;
      q = (q + dq).cwiseMax(bound_lo_).cwiseMin(bound_hi_);
      weighted_error(X_WT, q, w, e);
    }
    return within_tolerance(e, settings.tolerance);
  }

 private:
  int max_iterations_;
  int deadline_mask_;  // check the clock when (iteration & mask) == mask
};

// Jacobian transpose with Buss's optimal step length.
class JtSolver final : public ClampedStepSolver {
 public:
  explicit JtSolver(KinematicChainPtr chain) : ClampedStepSolver(std::move(chain), 400, 15) {}
  [[nodiscard]] std::string name() const override { return "jt"; }

 protected:
  bool step(const Vec6& e, SmallVec& dq) const override {
    dq = ws_.J.transpose() * e;
    const Vec6 Jdq = ws_.J * dq;
    const double denom = Jdq.squaredNorm();
    if (denom < 1e-30) return false;
    dq *= e.dot(Jdq) / denom;
    return true;
  }
};

// Plain pseudoinverse Newton steps (SVD, small singular values cut).
class PinvSolver final : public ClampedStepSolver {
 public:
  explicit PinvSolver(KinematicChainPtr chain) : ClampedStepSolver(std::move(chain), 60, 7) {}
  [[nodiscard]] std::string name() const override { return "pinv"; }

 protected:
  bool step(const Vec6& e, SmallVec& dq) const override {
    Eigen::JacobiSVD<Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxDof>> svd(
        ws_.J, Eigen::ComputeThinU | Eigen::ComputeThinV);
    svd.setThreshold(1e-9);
    dq = svd.solve(e);
    return true;
  }
};

}  // namespace

std::unique_ptr<RestartingSolver> make_lm_solver(KinematicChainPtr chain, bool bounded) {
  return std::make_unique<LmSolver>(std::move(chain), bounded);
}
std::unique_ptr<IkSolver> make_jt_solver(KinematicChainPtr chain) {
  return std::make_unique<JtSolver>(std::move(chain));
}
std::unique_ptr<IkSolver> make_pinv_solver(KinematicChainPtr chain) {
  return std::make_unique<PinvSolver>(std::move(chain));
}

}  // namespace armkit::detail
