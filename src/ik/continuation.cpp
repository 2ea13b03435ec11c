// Continuation from the seed: the straight Cartesian motion from the seed's pose to the target,
// followed in sub-steps by damped minimum-norm Newton corrections, each sub-step halved while it
// does not converge or would move a joint too far. The answer is joined to the seed by a
// continuous joint path, which is what a tracked path needs: no other branch, no jump.

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <cmath>
#include <limits>

#include "solvers.hpp"

namespace armkit::detail {

namespace {

constexpr double kReachM = 0.05;        // seeds farther from the target than this are not tracked
constexpr double kReachRad = 0.25;      // (m, rad)
constexpr double kSubstepM = 0.004;     // sub-step of the Cartesian motion (m)
constexpr double kSubstepRad = 0.02;    // (rad)
constexpr int kMaxSubsteps = 64;        // more than this and the motion is not followed
constexpr int kMaxHalvings = 5;         // a sub-step is halved at most this often
constexpr double kMaxJointStep = 0.05;  // rad (m): a sub-step that moves a joint more is halved
constexpr int kIterations = 12;         // Newton corrections per sub-step
constexpr int kMaxIterations = 400;     // Newton corrections (with damping retries) in all
constexpr double kConverged = 1e-11;    // pose error (2-norm) at which the last correction stops
constexpr double kIntermediate = 1e-7;  // ...and one of a sub-step short of the target
constexpr double kLimitMargin = 0.3;    // rad (m): a redundant arm's joints closer to a limit...
constexpr double kAvoidStep = 0.002;    // ...move away from it along the self-motion by up to this
constexpr int kReduceRounds = 4;        // self-motion rounds that shrink the largest joint move
constexpr double kReduceAbove = 0.08;   // rad: a redundant arm's answer moving a joint more is reduced

}  // namespace

SeedContinuation::SeedContinuation(KinematicChainPtr chain)
    : chain_(std::move(chain)), ws_(*chain_) {}

bool SeedContinuation::applies(const Pose& X_WT, const VecX& seed, const IkSettings& settings) {
  if (chain_->dof() < 6) return false;
  for (int i = 0; i < 6; ++i)
    if (!std::isfinite(settings.tolerance[i])) return false;
  if (!chain_->within_limits(seed)) return false;
  forward_kinematics(*chain_, ws_, seed);
  X0_ = ws_.X_WT;
  const Vec6 e = pose_error(X_WT, X0_);
  dist_m_ = e.head<3>().norm();
  dist_rad_ = e.tail<3>().norm();
  return dist_m_ <= kReachM && dist_rad_ <= kReachRad;
}

bool SeedContinuation::correct(const Pose& X, VecX& q, double done, int& iterations, int cap) {
  const int n = chain_->dof();
  const VecX& lo = chain_->lower();
  const VecX& hi = chain_->upper();
  start_ = q;
  const VecX& start = start_;
  double lambda2 = 1e-12;
  forward_kinematics(*chain_, ws_, q);
  Vec6 e = pose_error(X, ws_.X_WT);
  double err = e.norm();
  for (int it = 0; it < kIterations && iterations < cap; ++it) {
    if (err < (done < 1.0 ? kIntermediate : kConverged)) break;
    jacobian_from_last_fk(*chain_, ws_, JacobianFrame::kWorld);
    // A joint at a limit that the step would push out of it is held there: its column leaves the
    // Jacobian and the other joints take the motion (the limit's active set).
    free_.setOnes(n);
    bool accepted = false;
    while (!accepted && lambda2 < 1e2 && iterations < cap) {
      ++iterations;
      for (int pass = 0; pass <= n; ++pass) {
        Jf_ = ws_.J;
        for (int i = 0; i < n; ++i)
          if (free_[i] == 0) Jf_.col(i).setZero();
        const Eigen::Matrix<double, 6, 6> A =
            Jf_ * Jf_.transpose() + lambda2 * Eigen::Matrix<double, 6, 6>::Identity();
        dq_ = Jf_.transpose() * A.ldlt().solve(e);
        bool changed = false;
        for (int i = 0; i < n; ++i)
          if (free_[i] && ((q[i] <= lo[i] && dq_[i] < 0) || (q[i] >= hi[i] && dq_[i] > 0))) {
            free_[i] = 0;
            changed = true;
          }
        if (!changed) break;
      }
      trial_ = (q + dq_).cwiseMax(lo).cwiseMin(hi);
      forward_kinematics(*chain_, ws_, trial_);
      const Vec6 e_new = pose_error(X, ws_.X_WT);
      const double err_new = e_new.norm();
      if (err_new < err && trial_.allFinite()) {
        q = trial_;
        e = e_new;
        err = err_new;
        lambda2 = std::max(lambda2 * 0.01, 1e-12);
        accepted = true;
      } else {
        // Levenberg's damping grows where the step does not pay (near a singularity), so the
        // correction still converges there, if linearly.
        lambda2 = std::max(lambda2 * 100.0, 1e-8);
        forward_kinematics(*chain_, ws_, q);
      }
    }
    if (!accepted) break;
    if ((q - start).cwiseAbs().maxCoeff() > kMaxJointStep) return false;
  }
  if ((q - start).cwiseAbs().maxCoeff() > kMaxJointStep) return false;
  return err < (done < 1.0 ? kIntermediate : final_tolerance_);
}

void SeedContinuation::avoid_limits(VecX& q) {
  const int n = chain_->dof();
  const VecX& lo = chain_->lower();
  const VecX& hi = chain_->upper();
  z_.setZero(n);
  bool any = false;
  for (int i = 0; i < n; ++i) {
    if (q[i] - lo[i] < kLimitMargin) z_[i] = (kLimitMargin - (q[i] - lo[i])) / kLimitMargin;
    if (hi[i] - q[i] < kLimitMargin) z_[i] = -(kLimitMargin - (hi[i] - q[i])) / kLimitMargin;
    any = any || z_[i] != 0.0;
  }
  if (!any) return;
  // The projection of z onto the Jacobian's null space: a self-motion, the pose unchanged to
  // first order (the next correction takes the second-order rest).
  jacobian(*chain_, ws_, q, JacobianFrame::kWorld);
  const Eigen::Matrix<double, 6, 6> A =
      ws_.J * ws_.J.transpose() + 1e-10 * Eigen::Matrix<double, 6, 6>::Identity();
  dq_ = z_ - ws_.J.transpose() * A.ldlt().solve(ws_.J * z_);
  q = (q + kAvoidStep * dq_).cwiseMax(lo).cwiseMin(hi);
}

namespace {

// The α in [-r, r] minimizing max_i |d_i + α v_i| (convex, piecewise linear): ternary search.
double largest_move_minimizer(const VecX& d, const VecX& v, double r) {
  auto f = [&](double a) { return (d + a * v).cwiseAbs().maxCoeff(); };
  double a = -r, b = r;
  for (int i = 0; i < 60; ++i) {
    const double m1 = a + (b - a) / 3, m2 = b - (b - a) / 3;
    if (f(m1) <= f(m2))
      b = m2;
    else
      a = m1;
  }
  return 0.5 * (a + b);
}

}  // namespace

void SeedContinuation::reduce_largest_move(const Pose& X_WT, const VecX& seed,
                                           const IkSettings& settings, VecX& q, int& iterations) {
  const int n = chain_->dof();
  if (n <= 6 || (q - seed).cwiseAbs().maxCoeff() <= kReduceAbove) return;
  const int cap = iterations + std::min(settings.max_iterations, kMaxIterations);
  final_tolerance_ = std::min(settings.tolerance.minCoeff(), 1e-6);
  for (int round = 0; round < kReduceRounds; ++round) {
    const double before = (q - seed).cwiseAbs().maxCoeff();
    jacobian(*chain_, ws_, q, JacobianFrame::kWorld);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(ws_.J, Eigen::ComputeFullV);
    bool improved = false;
    for (int k = 6; k < n; ++k) {
      const VecX v = svd.matrixV().col(k);
      d_ = q - seed;
      const double a = largest_move_minimizer(d_, v, kMaxJointStep / v.cwiseAbs().maxCoeff());
      trial_ = (q + a * v).cwiseMax(chain_->lower()).cwiseMin(chain_->upper());
      if (!correct(X_WT, trial_, 1.0, iterations, cap)) continue;
      forward_kinematics(*chain_, ws_, trial_);
      if (!chain_->within_limits(trial_) ||
          !within_tolerance(pose_error(X_WT, ws_.X_WT), settings.tolerance))
        continue;
      if ((trial_ - seed).cwiseAbs().maxCoeff() < (q - seed).cwiseAbs().maxCoeff() - 1e-9) {
        q = trial_;
        improved = true;
      }
      if (k + 1 < n) jacobian(*chain_, ws_, q, JacobianFrame::kWorld);
    }
    if (!improved || (q - seed).cwiseAbs().maxCoeff() > before - 1e-6) break;
  }
}

bool SeedContinuation::follow(const Pose& X_WT, const VecX& seed, const IkSettings& settings,
                              VecX& q, int& iterations) {
  const int cap = iterations + std::min(settings.max_iterations, kMaxIterations);
  const int n_sub =
      static_cast<int>(std::ceil(std::max(dist_m_ / kSubstepM, dist_rad_ / kSubstepRad)));
  if (n_sub > kMaxSubsteps) return false;
  final_tolerance_ = std::min(settings.tolerance.minCoeff(), 1e-6);
  const double h0 = 1.0 / std::max(1, n_sub);
  q = seed;
  double t = 0.0, h = h0;
  for (int calls = 0; t < 1.0; ++calls) {
    if (calls > 4 * kMaxSubsteps || iterations >= cap) return false;
    const double t_next = t + h >= 1.0 - 1e-12 ? 1.0 : t + h;
    sub_q_ = q;
    if (chain_->dof() > 6) avoid_limits(sub_q_);
    if (correct(t_next >= 1.0 ? X_WT : interpolate_pose(X0_, X_WT, t_next), sub_q_, t_next,
                iterations, cap)) {
      q = sub_q_;
      t = t_next;
      h = std::min(h * 2.0, h0);
    } else {
      h *= 0.5;
      if (h < h0 * std::exp2(-kMaxHalvings)) return false;
    }
  }
  forward_kinematics(*chain_, ws_, q);
  return chain_->within_limits(q) &&
         within_tolerance(pose_error(X_WT, ws_.X_WT), settings.tolerance);
}

}  // namespace armkit::detail
