#include <chrono>
#include <cmath>
#include <limits>

#include "armkit/ik/ik.hpp"
#include "solvers.hpp"

namespace armkit {

Vec6 IkSettings::position_only(double tol_m) {
  Vec6 t;
  t << tol_m, tol_m, tol_m, std::numeric_limits<double>::infinity(),
      std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity();
  return t;
}

Vec6 pose_error(const Pose& X_target, const Pose& X) {
  Vec6 e;
  e.head<3>() = X_target.translation() - X.translation();
  // Rotation vector of R_t·Rᵀ through the quaternion: accurate at small and large angles alike.
  Quat dq(Mat3(X_target.linear() * X.linear().transpose()));
  if (dq.w() < 0) dq.coeffs() = -dq.coeffs();
  const Vec3 v = dq.vec();
  const double s = v.norm();
  if (s < 1e-12) {
    e.tail<3>() = 2.0 * v;
  } else {
    e.tail<3>() = v * (2.0 * std::atan2(s, dq.w()) / s);
  }
  return e;
}

Pose interpolate_pose(const Pose& a, const Pose& b, double t) {
  Pose X = Pose::Identity();
  X.translation() = (1 - t) * a.translation() + t * b.translation();
  X.linear() = Quat(a.linear()).slerp(t, Quat(b.linear())).normalized().toRotationMatrix();
  return X;
}

double seed_distance(const VecX& q, const VecX& seed, IkSeedDistance metric) {
  return metric == IkSeedDistance::kEuclidean ? (q - seed).norm()
                                              : (q - seed).cwiseAbs().maxCoeff();
}

bool closer_to_seed(const VecX& a, const VecX& b, const VecX& seed, IkSeedDistance metric) {
  if (metric == IkSeedDistance::kLargestJointMove) {
    const double da = (a - seed).cwiseAbs().maxCoeff(), db = (b - seed).cwiseAbs().maxCoeff();
    if (std::abs(da - db) > 1e-12) return da < db;
  }
  return (a - seed).squaredNorm() < (b - seed).squaredNorm();
}

bool within_tolerance(const Vec6& e, const Vec6& tolerance) {
  for (int i = 0; i < 6; ++i)
    if (!(std::abs(e[i]) <= tolerance[i])) return false;
  return true;
}

IkSolver::IkSolver(KinematicChainPtr chain) : chain_(std::move(chain)), ws_(*chain_) {}

IkResult IkSolver::solve(const Pose& X_WT, const VecX& seed, const IkSettings& settings) {
  if (!X_WT.matrix().allFinite())
    throw InvalidArgument(name() + " IK: target pose is not finite (NaN or inf)");
  const Mat3 R = X_WT.linear();
  if ((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-9 || R.determinant() < 0)
    throw InvalidArgument(name() +
                          " IK: target rotation is not orthonormal (a non-unit quaternion?)");
  if (seed.size() != chain_->dof())
    throw InvalidArgument(name() + " IK: seed has " + std::to_string(seed.size()) +
                          " values, the chain " + chain_->base_link() + " -> " +
                          chain_->tip_link() + " has " + std::to_string(chain_->dof()) + " joints");
  if (!seed.allFinite()) throw InvalidArgument(name() + " IK: seed is not finite");
  if (!(settings.budget_s > 0.0) || settings.max_iterations <= 0)
    throw InvalidArgument(name() + " IK: budget and iteration cap must be > 0");
  for (int i = 0; i < 6; ++i)
    if (!(settings.tolerance[i] > 0.0))
      throw InvalidArgument(name() + " IK: tolerances must be > 0 (use +inf to free a component)");

  const auto t0 = std::chrono::steady_clock::now();
  IkResult r = do_solve(X_WT, seed, settings);
  // Keep only what the chain's FK confirms, whatever the solver claims.
  auto ok = [&](const VecX& q) {
    if (!chain_->within_limits(q)) return false;
    forward_kinematics(*chain_, ws_, q);
    return within_tolerance(pose_error(X_WT, ws_.X_WT), settings.tolerance);
  };
  if (!verifies_itself()) {
    std::vector<VecX> kept;
    for (auto& q : r.solutions)
      if (ok(q)) kept.push_back(std::move(q));
    r.solutions = std::move(kept);
  }
  if (r.status == IkStatus::kSolved && !ok(r.q)) {
    r.status = r.solutions.empty() ? IkStatus::kNoSolutionInBudget : IkStatus::kSolved;
    r.q = r.solutions.empty() ? VecX() : r.solutions.front();
  }
  if (r.status == IkStatus::kSolved) {
    forward_kinematics(*chain_, ws_, r.q);
    r.error = pose_error(X_WT, ws_.X_WT);
  } else {
    r.q.resize(0);
  }
  r.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::vector<std::string> ik_solver_names() {
  return {"armkit", "lm", "slsqp", "analytic", "search", "general_6r", "jt", "pinv"};
}

std::unique_ptr<IkSolver> make_ik_solver(const std::string& name, KinematicChainPtr chain) {
  if (!chain) throw InvalidArgument("make_ik_solver: null chain");
  if (name == "armkit") return detail::make_default_solver(std::move(chain));
  if (name == "lm") return detail::make_lm_solver(std::move(chain));
  if (name == "lm_free") return detail::make_lm_solver(std::move(chain), false);
  if (name == "slsqp") return detail::make_slsqp_solver(std::move(chain));
  if (name == "analytic") {
    std::string why;
    if (!analytic_ik_applies(*chain, &why))
      throw InvalidArgument("analytic IK does not apply to " + chain->base_link() + " -> " +
                            chain->tip_link() + ": " + why);
    return detail::make_analytic_solver(std::move(chain));
  }
  if (name == "search" || name == "general_6r") {
    std::string why;
    if (name == "search" && detail::search_ik_applies(*chain))
      return detail::make_search_solver(std::move(chain));
    if (!detail::general_6r_applies(*chain, &why))
      throw InvalidArgument(name + " IK does not apply to " + chain->base_link() + " -> " +
                            chain->tip_link() + ": " + why);
    return detail::make_general_6r_solver(std::move(chain));
  }
  if (name == "jt") return detail::make_jt_solver(std::move(chain));
  if (name == "pinv") return detail::make_pinv_solver(std::move(chain));
  std::string known;
  for (const auto& n : ik_solver_names()) known += (known.empty() ? "" : ", ") + n;
  throw InvalidArgument("unknown IK solver '" + name + "' (known: " + known + ")");
}

VelocityIkResult velocity_ik(const KinematicChain& chain, ChainWorkspace& ws, const VecX& q,
                             const Vec6& twist, double threshold, double max_damping) {
  if (q.size() != chain.dof() || !q.allFinite())
    throw InvalidArgument("velocity_ik: q must have " + std::to_string(chain.dof()) +
                          " finite values");
  if (!twist.allFinite()) throw InvalidArgument("velocity_ik: twist is not finite");
  jacobian(chain, ws, q, JacobianFrame::kWorld);
  const Eigen::Matrix<double, 6, 6> JJt = ws.J * ws.J.transpose();
  VelocityIkResult r;
  const double det = JJt.determinant();
  r.manipulability = det > 0 ? std::sqrt(det) : 0.0;
  // Damping fades in below the threshold (Nakamura–Hanafusa style).
  if (r.manipulability < threshold) {
    const double x = 1.0 - r.manipulability / threshold;
    r.damping = max_damping * std::sqrt(x);
  }
  const Eigen::Matrix<double, 6, 6> A =
      JJt + r.damping * r.damping * Eigen::Matrix<double, 6, 6>::Identity();
  r.qdot = ws.J.transpose() * A.ldlt().solve(twist);
  return r;
}

}  // namespace armkit
