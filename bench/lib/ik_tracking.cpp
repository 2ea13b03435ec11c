// `ik-bench --track tracking`: continuous paths with witnesses, each query seeded by the last
// answer (see ik_tracking.hpp).

#include "armkit/bench/ik_tracking.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include "json.hpp"

#include "armkit/bench/stats.hpp"
#include "armkit/core/error.hpp"
#include "ik_common.hpp"

namespace armkit::bench {
namespace {

using detail::Checker;

constexpr double kBranchJump = 0.02;  // rad: a step below this is never a branch change
constexpr int kSubsteps = 4;          // continuation sub-steps per path step
constexpr int kChordPoints = 16;      // the chord rule's checks along a step's joint segment
constexpr double kChordRad = 0.05;    // the chord rule's rotation bound (rad; position: step_m)
constexpr int kBoxStarts = 64;        // random starts of the search for a solution near a seed

const char* const kFamilies[] = {"joint", "joint_singular", "line", "arc", "line_singular"};

struct Path {
  int family = 0;
  std::vector<Pose> targets;
  std::vector<VecX> witness;
};

double uniform(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v(n(rng), n(rng), n(rng));
  return v.norm() > 1e-9 ? Vec3(v.normalized()) : Vec3::UnitX();
}

/// Follows the path continuously from q (whose pose is X_from) to X_to: damped Newton steps
/// (minimum-norm for redundant arms) over sub-steps. False when it does not converge or leaves
/// the limits; q is then unspecified.
class Continuation {
 public:
  explicit Continuation(const KinematicChain& chain) : chain_(chain), ws_(chain) {}

  /// `residual`, when given, receives the last pose error (∞-norm, m or rad).
  bool follow(VecX& q, const Pose& X_from, const Pose& X_to, double* residual = nullptr) {
    for (int s = 1; s <= kSubsteps; ++s) {
      const Pose X = interpolate_pose(X_from, X_to, static_cast<double>(s) / kSubsteps);
      bool converged = false;
      for (int it = 0; it < 30 && !converged; ++it) {
        jacobian(chain_, ws_, q);
        const Vec6 e = pose_error(X, ws_.X_WT);
        if (residual) *residual = e.cwiseAbs().maxCoeff();
        if (e.cwiseAbs().maxCoeff() < 1e-11) {
          converged = true;
          break;
        }
        const Eigen::Matrix<double, 6, 6> A =
            ws_.J * ws_.J.transpose() + 1e-10 * Eigen::Matrix<double, 6, 6>::Identity();
        q += ws_.J.transpose() * A.ldlt().solve(e);
      }
      if (!converged || !q.allFinite() || !chain_.within_limits(q)) return false;
    }
    return true;
  }

  double manipulability(const VecX& q) {
    jacobian(chain_, ws_, q);
    const double d = (ws_.J * ws_.J.transpose()).determinant();
    return d > 0 ? std::sqrt(d) : 0.0;
  }

  Pose fk(const VecX& q) { return tcp_pose(chain_, ws_, q); }

  /// Whether the pose X has a solution within `radius` (∞-norm) of `seed` and the limits: damped
  /// Newton descents held in that box (a joint on a face that the step pushes out stays there),
  /// from the seed, from `hint` clamped into the box and from `kBoxStarts` points drawn uniformly
  /// in it (a fixed RNG seed). `nearest` receives the ∞-norm from the seed of the nearest solution
  /// found (+inf if none).
  bool solution_near(const VecX& seed, const VecX& hint, const Pose& X, double radius,
                     double& nearest) {
    const VecX lo = (seed.array() - radius).max(chain_.lower().array()).matrix();
    const VecX hi = (seed.array() + radius).min(chain_.upper().array()).matrix();
    std::mt19937_64 rng(7);
    nearest = std::numeric_limits<double>::infinity();
    for (int start = 0; start < kBoxStarts + 2; ++start) {
      VecX q = start == 0 ? seed : hint.cwiseMax(lo).cwiseMin(hi);
      if (start >= 2)
        for (int i = 0; i < q.size(); ++i)
          q[i] = lo[i] + (hi[i] - lo[i]) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
      if (box_descent(q, X, lo, hi)) nearest = std::min(nearest, (q - seed).cwiseAbs().maxCoeff());
    }
    return std::isfinite(nearest);
  }

  /// The chord rule: whether the straight joint segment from a to b keeps the tool within
  /// `bound_m` and `bound_rad` of the pose interpolation from X_a to X_b at every check.
  bool chord_follows(const VecX& a, const VecX& b, const Pose& X_a, const Pose& X_b, double bound_m,
                     double bound_rad) {
    for (int i = 1; i < kChordPoints; ++i) {
      const double s = static_cast<double>(i) / kChordPoints;
      const Vec6 e = pose_error(interpolate_pose(X_a, X_b, s), fk(a + s * (b - a)));
      if (e.head<3>().norm() > bound_m || e.tail<3>().norm() > bound_rad) return false;
    }
    return true;
  }

 private:
  // Levenberg-damped minimum-norm Newton steps towards X within [lo, hi].
  bool box_descent(VecX& q, const Pose& X, const VecX& lo, const VecX& hi) {
    const int n = chain_.dof();
    double lambda2 = 1e-10;
    jacobian(chain_, ws_, q);
    Vec6 e = pose_error(X, ws_.X_WT);
    Eigen::Matrix<double, 6, Eigen::Dynamic> Jq = ws_.J;
    for (int it = 0; it < 80; ++it) {
      if (e.cwiseAbs().maxCoeff() < 1e-10) return true;
      Eigen::Matrix<double, 6, Eigen::Dynamic> J = Jq;
      VecX dq(n);
      for (int pass = 0; pass <= n; ++pass) {
        const Eigen::Matrix<double, 6, 6> A =
            J * J.transpose() + lambda2 * Eigen::Matrix<double, 6, 6>::Identity();
        dq = J.transpose() * A.ldlt().solve(e);
        bool changed = false;
        for (int i = 0; i < n; ++i)
          if (J.col(i).squaredNorm() > 0 &&
              ((q[i] <= lo[i] && dq[i] < 0) || (q[i] >= hi[i] && dq[i] > 0))) {
            J.col(i).setZero();
            changed = true;
          }
        if (!changed) break;
      }
      const VecX trial = (q + dq).cwiseMax(lo).cwiseMin(hi);
      const Vec6 e_new = pose_error(X, fk(trial));
      if (trial.allFinite() && e_new.norm() < e.norm()) {
        q = trial;
        e = e_new;
        lambda2 = std::max(lambda2 * 0.1, 1e-12);
        jacobian(chain_, ws_, q);
        Jq = ws_.J;
      } else {
        lambda2 *= 100.0;
        if (lambda2 > 1e4) return false;
      }
    }
    return e.cwiseAbs().maxCoeff() < 1e-10;
  }

  const KinematicChain& chain_;
  ChainWorkspace ws_;
};

/// Where the manipulability is smallest when one joint of a random configuration moves over its
/// range (the joint and value with the smallest of all): a configuration near a singularity;
/// `joint` the joint that moved.
VecX near_singular(const KinematicChain& chain, Continuation& cont, std::mt19937_64& rng,
                   int& joint) {
  VecX q = detail::random_configuration(chain, rng), best = q;
  double best_m = cont.manipulability(q);
  joint = 0;
  for (int j = 0; j < chain.dof(); ++j) {
    const double lo = chain.is_continuous(j) ? -std::numbers::pi : chain.lower()[j];
    const double hi = chain.is_continuous(j) ? std::numbers::pi : chain.upper()[j];
    VecX x = q;
    for (int i = 0; i <= 180; ++i) {
      x[j] = lo + (hi - lo) * i / 180.0;
      const double m = cont.manipulability(x);
      if (m < best_m) best_m = m, best = x, joint = j;
    }
  }
  return best;
}

/// A joint-space segment of `n` points through `center` (at its middle when `centered`, else
/// from it) along d, cut to its longest run within the limits that holds `center`.
Path joint_path(const KinematicChain& chain, Checker& check, const VecX& center, const VecX& d,
                const IkTrackingSettings& t, bool centered) {
  Path p;
  const int n = t.points;
  const int k0 = centered ? n / 2 : 0;
  std::vector<VecX> qs;
  for (int k = 0; k < n; ++k) qs.push_back(center + (k - k0) * t.joint_step * d);
  int a = k0, b = k0;
  while (a > 0 && chain.within_limits(qs[static_cast<size_t>(a - 1)])) --a;
  while (b + 1 < n && chain.within_limits(qs[static_cast<size_t>(b + 1)])) ++b;
  for (int k = a; k <= b; ++k) {
    p.witness.push_back(qs[static_cast<size_t>(k)]);
    p.targets.push_back(check.fk(qs[static_cast<size_t>(k)]));
  }
  return p;
}

/// A Cartesian path from q0 whose k-th pose is pose_at(k), its witness by continuation; it ends
/// where the witness fails or would step more than `witness_step`.
template <typename F>
Path cartesian_path(Continuation& cont, const VecX& q0, const IkTrackingSettings& t, F pose_at) {
  Path p;
  VecX q = q0;
  p.witness.push_back(q);
  p.targets.push_back(pose_at(0));
  for (int k = 1; k < t.points; ++k) {
    const Pose X = pose_at(k);
    VecX next = q;
    if (!cont.follow(next, p.targets.back(), X)) break;
    if ((next - q).cwiseAbs().maxCoeff() > t.witness_step) break;
    q = next;
    p.witness.push_back(q);
    p.targets.push_back(X);
  }
  return p;
}

Path make_path(int family, const KinematicChain& chain, Checker& check, Continuation& cont,
               const IkTrackingSettings& t, std::mt19937_64& rng) {
  const int n = chain.dof();
  VecX d(n);
  if (family == 0 || family == 1) {
    for (int i = 0; i < n; ++i) d[i] = 2 * uniform(rng) - 1;
    if (family == 0) {
      d /= d.cwiseAbs().maxCoeff();
      return joint_path(chain, check, detail::random_configuration(chain, rng), d, t, false);
    }
    // Cross the near-singular point mostly along the joint that reached it.
    int j = 0;
    const VecX qs = near_singular(chain, cont, rng, j);
    d *= 0.3;
    d[j] = 1.0;
    return joint_path(chain, check, qs, d, t, true);
  }
  if (family == 4) {
    // From a configuration near the singular one, towards its pose and beyond: the position on a
    // line, the rotation about one axis, both at constant rates.
    int j = 0;
    const VecX qs = near_singular(chain, cont, rng, j);
    VecX q0 = qs;
    for (int i = 0; i < n; ++i) q0[i] += 0.05 * (2 * uniform(rng) - 1);
    q0[j] = qs[j] + (uniform(rng) < 0.5 ? -1 : 1) * (0.1 + 0.2 * uniform(rng));
    const Pose X0 = cont.fk(q0), Xs = cont.fk(qs);
    const Vec3 dp = Xs.translation() - X0.translation();
    const Eigen::AngleAxisd dr(Mat3(Xs.linear() * X0.linear().transpose()));
    const double len = std::max(dp.norm() / t.step_m, dr.angle() / 0.02);
    const double dt = 1.0 / std::max(1.0, len);
    return cartesian_path(cont, q0, t, [&](int k) {
      Pose X = Pose::Identity();
      X.translation() = X0.translation() + k * dt * dp;
      X.linear() =
          Eigen::AngleAxisd(k * dt * dr.angle(), dr.axis()).toRotationMatrix() * X0.linear();
      return X;
    });
  }
  const VecX q0 = detail::random_configuration(chain, rng);
  const Pose X0 = cont.fk(q0);
  if (family == 3) {
    const Vec3 n1 = random_unit(rng);
    Vec3 axis = random_unit(rng);
    axis = (axis - n1 * n1.dot(axis)).normalized();
    const double r = 0.05 + 0.2 * uniform(rng);
    const Vec3 c = X0.translation() + r * n1;
    const double dth = t.step_m / r;
    return cartesian_path(cont, q0, t, [&](int k) {
      const Mat3 R = Eigen::AngleAxisd(k * dth, axis).toRotationMatrix();
      Pose X = Pose::Identity();
      X.translation() = c + R * (X0.translation() - c);
      X.linear() = R * X0.linear();
      return X;
    });
  }
  const Vec3 u = random_unit(rng);
  return cartesian_path(cont, q0, t, [&](int k) {
    Pose X = X0;
    X.translation() += k * t.step_m * u;
    return X;
  });
}

std::vector<Path> make_paths(const KinematicChain& chain, const IkTrackingSettings& t,
                             std::uint64_t seed, IkTrackingResult& res) {
  Checker check(chain);
  Continuation cont(chain);
  std::mt19937_64 rng(seed);
  std::vector<Path> out;
  res.min_manipulability = std::numeric_limits<double>::infinity();
  for (int f = 0; f < 5; ++f) {
    int made = 0;
    for (int attempt = 0; attempt < 50 * t.paths && made < t.paths; ++attempt) {
      Path p = make_path(f, chain, check, cont, t, rng);
      if (static_cast<int>(p.targets.size()) < t.min_points) continue;
      p.family = f;
      for (size_t k = 1; k < p.witness.size(); ++k)
        res.witness_worst =
            std::max(res.witness_worst, (p.witness[k] - p.witness[k - 1]).cwiseAbs().maxCoeff());
      if (f == 1 || f == 4)
        for (const auto& q : p.witness)
          res.min_manipulability = std::min(res.min_manipulability, cont.manipulability(q));
      out.push_back(std::move(p));
      ++made;
    }
  }
  return out;
}

/// Distance of joint j of q to its nearer limit (+inf for a continuous joint).
double limit_distance(const KinematicChain& chain, const VecX& q, int j) {
  if (chain.is_continuous(j)) return std::numeric_limits<double>::infinity();
  return std::min(q[j] - chain.lower()[j], chain.upper()[j] - q[j]);
}

/// The worst step of a path that was not clean, with the local solve from its seed.
IkTrackingMiss describe_miss(const KinematicChain& chain, Continuation& cont, const Path& p,
                             int step, const VecX& seed, const VecX* answer, int attempts,
                             int chord_before, double jump_target) {
  IkTrackingMiss m;
  m.family = kFamilies[p.family];
  m.step = step;
  m.failure = answer == nullptr;
  m.attempts = attempts;
  if (answer) {
    (*answer - seed).cwiseAbs().maxCoeff(&m.joint);
    m.jump = std::abs((*answer)[m.joint] - seed[m.joint]);
    m.seed_limit = limit_distance(chain, seed, m.joint);
    m.answer_limit = limit_distance(chain, *answer, m.joint);
  }
  m.nearest_limit = std::numeric_limits<double>::infinity();
  for (int j = 0; j < chain.dof(); ++j)
    if (limit_distance(chain, seed, j) < m.nearest_limit)
      m.nearest_limit = limit_distance(chain, seed, j), m.nearest_joint = j;
  m.witness_jump = (p.witness[static_cast<size_t>(step)] - seed).cwiseAbs().maxCoeff();
  VecX q = seed;
  m.local_reached =
      cont.follow(q, cont.fk(seed), p.targets[static_cast<size_t>(step)], &m.local_residual);
  m.local_jump = q.allFinite() ? (q - seed).cwiseAbs().maxCoeff() : 0.0;
  m.near_solution =
      cont.solution_near(seed, m.local_reached ? q : p.witness[static_cast<size_t>(step)],
                         p.targets[static_cast<size_t>(step)], jump_target, m.near_jump);
  // The answer itself, when within the target, is such a solution (the descents may miss it).
  if (answer && m.jump <= jump_target) {
    m.near_jump = std::min(m.near_jump, (*answer - seed).cwiseAbs().maxCoeff());
    m.near_solution = true;
  }
  m.chord_before = chord_before;
  m.dead_end = !m.near_solution && chord_before == 0;
  return m;
}

struct Tally {
  std::vector<double> jumps;
  int paths = 0, steps = 0, failures = 0, branch_changes = 0, clean = 0;
  int chord_branch_changes = 0, chord_clean = 0, dead_ends = 0;
};

IkTrackingRow track(detail::BenchSolver& b, const KinematicChain& chain,
                    const std::vector<Path>& paths, const IkSettings& s,
                    const IkTrackingSettings& settings) {
  const double jump_target = settings.jump_target;
  Checker check(chain);
  Continuation cont(chain);
  std::vector<Tally> fam(5);
  Tally all;
  std::vector<double> ms;
  std::vector<IkTrackingMiss> misses;
  for (size_t pi = 0; pi < paths.size(); ++pi) {
    const Path& p = paths[pi];
    Tally& t = fam[static_cast<size_t>(p.family)];
    int fails = 0, branches = 0, chord_branches = 0;
    double worst = 0;
    // The first failure, else the largest jump: step, seed, answer (empty: failure), attempts.
    struct Worst {
      int step = 0;
      VecX seed, answer;
      int attempts = 0;
      int chord_before = 0;  // chord-rule branch changes before the step
    };
    std::optional<Worst> miss;
    VecX prev = p.witness.front();
    for (size_t k = 1; k < p.targets.size(); ++k) {
      bool claimed = false;
      const auto t0 = std::chrono::steady_clock::now();
      const VecX q = b.solve(p.targets[k], prev, s, claimed);
      ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      if (!claimed || !check.ok(p.targets[k], q, s.tolerance)) {
        if (fails++ == 0)
          miss = Worst{static_cast<int>(k), prev, VecX(), b.last_attempts, chord_branches};
        continue;
      }
      const double jump = (q - prev).cwiseAbs().maxCoeff();
      const int chord_before = chord_branches;
      if (jump > kBranchJump) {
        VecX follow = prev;
        const bool ok = cont.follow(follow, cont.fk(prev), p.targets[k]);
        if (ok ? (q - follow).cwiseAbs().maxCoeff() > kBranchJump : jump > jump_target) ++branches;
        if (!cont.chord_follows(prev, q, cont.fk(prev), p.targets[k], settings.step_m, kChordRad))
          ++chord_branches;
      }
      if (jump > worst && fails == 0)
        miss = Worst{static_cast<int>(k), prev, q, b.last_attempts, chord_before};
      worst = std::max(worst, jump);
      t.jumps.push_back(jump);
      all.jumps.push_back(jump);
      prev = q;
    }
    const int steps = static_cast<int>(p.targets.size()) - 1;
    const bool clean = fails == 0 && branches == 0 && worst <= jump_target;
    const bool chord_clean = fails == 0 && chord_branches == 0 && worst <= jump_target;
    if (!clean && miss) {
      misses.push_back(describe_miss(chain, cont, p, miss->step, miss->seed,
                                     miss->answer.size() ? &miss->answer : nullptr, miss->attempts,
                                     miss->chord_before, jump_target));
      t.dead_ends += misses.back().dead_end ? 1 : 0;
      all.dead_ends += misses.back().dead_end ? 1 : 0;
      misses.back().path = static_cast<int>(pi);
    }
    for (Tally* x : {&t, &all}) {
      ++x->paths;
      x->steps += steps;
      x->failures += fails;
      x->branch_changes += branches;
      x->clean += clean;
      x->chord_branch_changes += chord_branches;
      x->chord_clean += chord_clean;
    }
  }
  IkTrackingRow row;
  row.solver = b.name;
  row.paths = all.paths;
  row.steps = all.steps;
  row.failures = all.failures;
  row.branch_changes = all.branch_changes;
  row.clean_paths = all.clean;
  row.chord_branch_changes = all.chord_branch_changes;
  row.chord_clean_paths = all.chord_clean;
  row.dead_ends = all.dead_ends;
  row.misses = std::move(misses);
  row.worst_jump = percentile(all.jumps, 1.0, 0.0);
  row.p99_jump = percentile(all.jumps, 0.99, 0.0);
  double sum = 0;
  for (double j : all.jumps) sum += j;
  row.mean_jump = all.jumps.empty() ? 0.0 : sum / static_cast<double>(all.jumps.size());
  sum = 0;
  for (double m : ms) sum += m;
  row.mean_ms = ms.empty() ? 0.0 : sum / static_cast<double>(ms.size());
  row.p99_ms = percentile(ms, 0.99, 0.0);
  for (size_t f = 0; f < fam.size(); ++f) {
    const Tally& t = fam[f];
    if (t.paths == 0) continue;
    row.families.push_back({kFamilies[f], t.paths, t.steps, t.failures, t.branch_changes,
                            percentile(t.jumps, 1.0, 0.0), percentile(t.jumps, 0.99, 0.0), t.clean,
                            t.chord_branch_changes, t.chord_clean, t.dead_ends});
  }
  return row;
}

}  // namespace

IkTrackingResult run_ik_tracking(const IkBenchSettings& a, const IkTrackingSettings& t) {
  if (!(a.budget_ms > 0) || !(a.tolerance > 0))
    throw InvalidArgument("ik-bench: --budget-ms and --tolerance must be > 0");
  if (t.paths <= 0 || t.points < 2 || t.min_points < 2 || !(t.step_m > 0) || !(t.joint_step > 0) ||
      !(t.witness_step > 0) || !(t.jump_target > 0))
    throw InvalidArgument(
        "ik-bench --track tracking: paths, points (>= 2) and the steps must be > 0");
  const KinematicChainPtr chain = detail::load_bench_chain(a, false, nullptr);
  IkTrackingResult res;
  res.robot = chain->model().name();
  res.base = chain->base_link();
  res.tip = chain->tip_link();
  res.dof = chain->dof();
  const std::vector<Path> paths = make_paths(*chain, t, a.seed, res);
  res.paths = static_cast<int>(paths.size());
  for (const auto& p : paths) res.steps += static_cast<int>(p.targets.size()) - 1;

  std::vector<std::string> defaults = {"armkit", "armkit_l2rank", "lm"};
  if (analytic_ik_applies(*chain)) defaults.push_back("analytic");
  defaults.insert(defaults.end(), {"kdl_nr_jl", "kdl_lma"});
  std::vector<detail::BenchSolver> solvers =
      detail::make_bench_solvers(a, chain, defaults, res.skipped);
  IkSettings s;
  s.budget_s = a.budget_ms * 1e-3;
  s.tolerance = Vec6::Constant(a.tolerance);
  if (a.rot_tolerance > 0) s.tolerance.tail<3>().setConstant(a.rot_tolerance);
  s.seed = a.seed;
  s.mode = IkMode::kFirst;
  s.local_restarts = 12;
  for (auto& b : solvers) {
    s.seed_distance =
        b.name == "armkit_l2rank" ? IkSeedDistance::kEuclidean : IkSeedDistance::kLargestJointMove;
    if (!a.quiet) std::fprintf(stderr, "  tracking %s ...\n", b.name.c_str());
    res.rows.push_back(track(b, *chain, paths, s, t));
  }
  return res;
}

namespace {

nlohmann::json finite_or_null(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

}  // namespace

std::string ik_tracking_json(const IkBenchSettings& a, const IkTrackingSettings& t,
                             const IkTrackingResult& r) {
  nlohmann::json out = {{"track", "tracking"},
                        {"robot", r.robot},
                        {"base", r.base},
                        {"tip", r.tip},
                        {"dof", r.dof},
                        {"budget_ms", a.budget_ms},
                        {"tolerance", a.tolerance},
                        {"rng_seed", a.seed},
                        {"paths", r.paths},
                        {"steps", r.steps},
                        {"step_m", t.step_m},
                        {"joint_step_rad", t.joint_step},
                        {"witness_step_rad", t.witness_step},
                        {"witness_worst_rad", r.witness_worst},
                        {"min_manipulability", r.min_manipulability},
                        {"jump_target_rad", t.jump_target},
                        {"skipped", r.skipped}};
  for (const auto& row : r.rows) {
    nlohmann::json j = {{"solver", row.solver},
                        {"paths", row.paths},
                        {"steps", row.steps},
                        {"failures", row.failures},
                        {"branch_changes", row.branch_changes},
                        {"worst_jump_rad", row.worst_jump},
                        {"p99_jump_rad", row.p99_jump},
                        {"mean_jump_rad", row.mean_jump},
                        {"clean_paths", row.clean_paths},
                        {"chord_branch_changes", row.chord_branch_changes},
                        {"chord_clean_paths", row.chord_clean_paths},
                        {"dead_ends", row.dead_ends},
                        {"mean_ms", row.mean_ms},
                        {"p99_ms", row.p99_ms}};
    for (const auto& f : row.families)
      j["families"].push_back({{"family", f.family},
                               {"paths", f.paths},
                               {"steps", f.steps},
                               {"failures", f.failures},
                               {"branch_changes", f.branch_changes},
                               {"worst_jump_rad", f.worst_jump},
                               {"p99_jump_rad", f.p99_jump},
                               {"clean_paths", f.clean_paths},
                               {"chord_branch_changes", f.chord_branch_changes},
                               {"chord_clean_paths", f.chord_clean_paths},
                               {"dead_ends", f.dead_ends}});
    j["misses"] = nlohmann::json::array();
    for (const auto& m : row.misses)
      j["misses"].push_back({{"family", m.family},
                             {"path", m.path},
                             {"step", m.step},
                             {"failure", m.failure},
                             {"jump_rad", m.jump},
                             {"joint", m.joint},
                             {"seed_limit", finite_or_null(m.seed_limit)},
                             {"answer_limit", finite_or_null(m.answer_limit)},
                             {"nearest_joint", m.nearest_joint},
                             {"nearest_limit", finite_or_null(m.nearest_limit)},
                             {"witness_jump_rad", m.witness_jump},
                             {"attempts", m.attempts},
                             {"local_reached", m.local_reached},
                             {"local_residual", m.local_residual},
                             {"local_jump_rad", m.local_jump},
                             {"near_solution", m.near_solution},
                             {"near_jump_rad", finite_or_null(m.near_jump)},
                             {"chord_before", m.chord_before},
                             {"dead_end", m.dead_end}});
    out["results"].push_back(j);
  }
  return out.dump(2) + "\n";
}

std::string ik_tracking_csv(const IkTrackingResult& r) {
  std::ostringstream o;
  o.precision(8);
  o << "solver,family,paths,steps,failures,branch_changes,worst_jump_rad,p99_jump_rad,"
       "clean_paths,chord_branch_changes,chord_clean_paths\n";
  for (const auto& row : r.rows) {
    o << row.solver << ",all," << row.paths << "," << row.steps << "," << row.failures << ","
      << row.branch_changes << "," << row.worst_jump << "," << row.p99_jump << ","
      << row.clean_paths << "," << row.chord_branch_changes << "," << row.chord_clean_paths << "\n";
    for (const auto& f : row.families)
      o << row.solver << "," << f.family << "," << f.paths << "," << f.steps << "," << f.failures
        << "," << f.branch_changes << "," << f.worst_jump << "," << f.p99_jump << ","
        << f.clean_paths << "," << f.chord_branch_changes << "," << f.chord_clean_paths << "\n";
  }
  return o.str();
}

void print_ik_tracking_table(const IkTrackingSettings& t, const IkTrackingResult& r) {
  std::printf(
      "ik-bench tracking %s: %s -> %s, %d DOF, %d paths, %d steps; witness steps <= %.3f rad, "
      "smallest manipulability on the singular families %.2e\n",
      r.robot.c_str(), r.base.c_str(), r.tip.c_str(), r.dof, r.paths, r.steps, r.witness_worst,
      r.min_manipulability);
  std::printf("  %-14s %-14s %6s %6s %8s %8s %9s %9s %7s %9s %7s %9s\n", "solver", "family",
              "paths", "steps", "failures", "branches", "worst_rad", "p99_rad", "clean", "mean_ms",
              "chord_b", "chord_cl");
  for (const auto& row : r.rows) {
    std::printf("  %-14s %-14s %6d %6d %8d %8d %9.4f %9.4f %7d %9.4f %7d %9d\n", row.solver.c_str(),
                "all", row.paths, row.steps, row.failures, row.branch_changes, row.worst_jump,
                row.p99_jump, row.clean_paths, row.mean_ms, row.chord_branch_changes,
                row.chord_clean_paths);
    for (const auto& f : row.families)
      std::printf("  %-14s %-14s %6d %6d %8d %8d %9.4f %9.4f %7d %9s %7d %9d\n", "",
                  f.family.c_str(), f.paths, f.steps, f.failures, f.branch_changes, f.worst_jump,
                  f.p99_jump, f.clean_paths, "", f.chord_branch_changes, f.chord_clean_paths);
  }
  for (const auto& row : r.rows)
    for (const auto& m : row.misses) {
      if (m.failure)
        std::printf("  miss %s %s path %d step %d: failure (attempts %d)", row.solver.c_str(),
                    m.family.c_str(), m.path, m.step, m.attempts);
      else
        std::printf(
            "  miss %s %s path %d step %d: jump %.3f rad joint %d (attempts %d), its limit "
            "distance %.3g -> %.3g",
            row.solver.c_str(), m.family.c_str(), m.path, m.step, m.jump, m.joint, m.attempts,
            m.seed_limit, m.answer_limit);
      std::printf(
          "; seed: joint %d %.3g from its limit, witness %.3f rad away; local solve %s, "
          "residual %.1e, step %.3f rad; ",
          m.nearest_joint, m.nearest_limit, m.witness_jump, m.local_reached ? "reaches" : "misses",
          m.local_residual, m.local_jump);
      if (m.near_solution)
        std::printf("a solution found %.3f rad from the seed\n", m.near_jump);
      else
        std::printf("no solution within %.3g rad of the seed%s\n", t.jump_target,
                    m.dead_end ? ", a dead end" : "");
    }
  for (const auto& row : r.rows)
    if (!row.misses.empty())
      std::printf(
          "  %s: %d of %zu paths not clean are dead ends (the answers continuous up to a step "
          "with no solution within %.3g rad of the seed)\n",
          row.solver.c_str(), row.dead_ends, row.misses.size(), t.jump_target);
  for (const auto& s : r.skipped) std::printf("  skipped %s\n", s.c_str());
  std::printf(
      "  target: worst jump <= %.3g rad, no branch change, no failure (clean paths); chord_b, "
      "chord_cl: branch changes and clean paths by the chord rule (tool within %.3g m / %.3g rad "
      "of the path along each step's joint segment)\n",
      t.jump_target, t.step_m, kChordRad);
}

}  // namespace armkit::bench
