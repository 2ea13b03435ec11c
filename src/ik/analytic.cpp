// Closed-form IK for 6R arms whose axes 2 and 3 are parallel and whose last three axes meet in one
// point (spherical wrist): the OPW family (mega6, ABB, KUKA, Fanuc industrial arms) and more, since
// the geometry is read from the chain itself. Product of exponentials with the zero configuration
// as reference and Paden–Kahan subproblems:
//   wrist centre c(q1,q2,q3): q1 from the plane that axes 2–3 sweep (one sinusoid, ≤ 2 roots),
//   q3 from the distance to axis 2 (≤ 2 roots), q2 by one rotation; the wrist rotation
//   R4·R5·R6 = W gives (q4, q5) from subproblem 2 (≤ 2 roots) and q6 by one rotation.
// Up to 8 branches, then every ±2π variant that fits the limits.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include "solvers.hpp"

namespace armkit {

namespace {

struct Line {
  Vec3 w;  // unit direction (joint value q rotates about w by +q)
  Vec3 r;  // a point on the axis
};

Mat3 rot(const Vec3& w, double t) {
  return Eigen::AngleAxisd(t, w).toRotationMatrix();
}

// Subproblem 1: the angle about unit w that takes the direction of p to the direction of q (their
// components perpendicular to w).
double sp1(const Vec3& w, const Vec3& p, const Vec3& q) {
  const Vec3 pp = p - w * w.dot(p), qp = q - w * w.dot(q);
  return std::atan2(w.dot(pp.cross(qp)), pp.dot(qp));
}

// Solutions of a·cos t + b·sin t = c (0, 1 or 2); `slack` lets |c| exceed the amplitude by
// rounding.
int sinusoid(double a, double b, double c, double out[2], double slack = 1e-10) {
  const double rho = std::hypot(a, b);
  if (rho < 1e-14) return 0;
  double x = c / rho;
  if (std::abs(x) > 1.0 + slack) return 0;
  x = std::clamp(x, -1.0, 1.0);
  const double phi = std::atan2(b, a), d = std::acos(x);
  out[0] = phi + d;
  out[1] = phi - d;
  return d < 1e-12 ? 1 : 2;
}

double wrap(double t) {
  t = std::remainder(t, 2.0 * std::numbers::pi);
  return t <= -std::numbers::pi ? t + 2.0 * std::numbers::pi : t;
}

enum class Family {
  kSphericalWrist,  // axes 2 ∥ 3, axes 4–6 meet in a point (OPW and the like)
  kThreeParallel,   // axes 2 ∥ 3 ∥ 4, axes 5 and 6 meet (the UR family)
  kSearch45,        // axes 2 ∥ 3, axes 4 and 5 meet, axis 6 apart: a 1-D search over q6
};

struct WristGeometry {
  Family family = Family::kSphericalWrist;
  std::array<Line, 6> axis;
  Pose X0 = Pose::Identity();  // TCP at q = 0
  double s4 = 1.0;             // three-parallel: +1 when axis 4 points like axis 2
  Vec3 c0;                     // wrist centre at q = 0
  Vec3 c_T;                    // wrist centre in the tool frame (constant)
  Mat3 R0;                     // TCP rotation at q = 0
  Vec3 e1, e2;                 // basis of the plane perpendicular to axis 2
  double s3 = 1.0;             // +1 when axis 3 points like axis 2, -1 when opposite
};

// Fills axes and the zero pose; checks what both families need.
bool common_checks(const KinematicChain& chain, WristGeometry& g, std::string* why) {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!detail::plain_6r_joints(chain, why)) return false;
  ChainWorkspace ws(chain);
  forward_kinematics(chain, ws, VecX::Zero(6));
  for (int i = 0; i < 6; ++i) {
    const auto& e = chain.elements()[static_cast<size_t>(i)];
    g.axis[static_cast<size_t>(i)] = {e.scale * ws.R_WE[static_cast<size_t>(i)].col(2),
                                      ws.p_WE[static_cast<size_t>(i)]};
  }
  g.X0 = ws.X_WT;
  g.R0 = ws.X_WT.linear();
  const auto& a = g.axis;
  if (a[0].w.cross(a[1].w).norm() < 1e-6) return fail("axes 1 and 2 are parallel");
  if (a[1].w.cross(a[2].w).norm() > 1e-9) return fail("axes 2 and 3 are not parallel");
  g.s3 = a[1].w.dot(a[2].w) > 0 ? 1.0 : -1.0;
  const Vec3 d23 = a[2].r - a[1].r;
  if ((d23 - a[1].w * a[1].w.dot(d23)).norm() < 1e-6) return fail("axes 2 and 3 coincide");
  // Basis with e1 × e2 = w2, for the planar problem of the parallel axes.
  const Vec3 w2 = a[1].w;
  g.e1 = (std::abs(w2.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(w2).normalized();
  g.e2 = w2.cross(g.e1);
  return true;
}

double off_line(const Line& l, const Vec3& p) {
  const Vec3 v = p - l.r;
  return (v - l.w * l.w.dot(v)).norm();
}

// The point where lines a and b meet, if they do (within 1e-9 m).
bool meet(const Line& a, const Line& b, Vec3& c) {
  const Vec3 n = a.w.cross(b.w);
  if (n.norm() < 1e-6) return false;
  const double t = (b.r - a.r).cross(b.w).dot(n) / n.squaredNorm();
  c = a.r + t * a.w;
  return off_line(b, c) <= 1e-9;
}

bool detect(const KinematicChain& chain, WristGeometry& g, std::string* why,
            bool allow_search = false) {
  if (!common_checks(chain, g, why)) return false;
  const auto& a = g.axis;
  Vec3 c;
  if (meet(a[3], a[4], c) && off_line(a[5], c) <= 1e-9) {
    g.family = Family::kSphericalWrist;
    g.c0 = c;
    g.c_T = g.X0.inverse() * c;
    if (off_line(a[2], c) < 1e-6) {
      if (why) *why = "the wrist centre lies on axis 3";
      return false;
    }
    return true;
  }
  // The UR family: axes 2, 3, 4 parallel, axes 5 and 6 meet.
  const bool parallel4 = a[1].w.cross(a[3].w).norm() <= 1e-9;
  if (parallel4 && meet(a[4], a[5], c) && a[1].w.cross(a[4].w).norm() > 1e-6 &&
      off_line(a[2], a[3].r) > 1e-6) {
    g.family = Family::kThreeParallel;
    g.s4 = a[1].w.dot(a[3].w) > 0 ? 1.0 : -1.0;
    g.c0 = c;  // here: where axes 5 and 6 meet
    g.c_T = g.X0.inverse() * c;
    return true;
  }
  if (allow_search && meet(a[3], a[4], c) && off_line(a[2], c) > 1e-6) {
    g.family = Family::kSearch45;
    g.c0 = c;  // here: where axes 4 and 5 meet
    return true;
  }
  if (why)
    *why = allow_search
               ? "axes 2 and 3 parallel but axes 4 and 5 do not meet (or meet on axis 3)"
               : "neither a spherical wrist (axes 4-6 meeting) nor the UR layout (axes 2-4 "
                 "parallel, axes 5 and 6 meeting)";
  return false;
}

// Up to 8 branches, and near a wrist singularity a second value of the joint the singularity
// leaves free (the seed's), for each.
constexpr int kMaxBranches = 16;
using Branches = std::array<std::array<double, 6>, kMaxBranches>;

// Per joint, the ±2π variants of one branch that fit the limits.
struct Variants {
  std::array<std::array<double, 3>, 6> val{};
  std::array<int, 6> n{};
};

class AnalyticSolver final : public IkSolver {
 public:
  AnalyticSolver(KinematicChainPtr chain, bool search)
      : IkSolver(std::move(chain)), search_(search) {
    std::string why;
    if (!detect(*chain_, g_, &why, search))
      throw InvalidArgument(std::string(search ? "search" : "analytic") + " IK: " + why);
  }
  [[nodiscard]] std::string name() const override { return search_ ? "search" : "analytic"; }
  [[nodiscard]] bool verifies_itself() const override { return true; }

  // q1 candidates: the point ct must end up in the plane that axes 2–3(–4) sweep around axis 1,
  // (R1(q1)·w2)·(ct − r1) = w2·(c0 − r1). With ct on axis 1 every q1 works; the seed's is kept.
  int solve_q1(const Vec3& ct, const VecX& seed, double q1s[2]) const {
    const auto& a = g_.axis;
    const Vec3 w1 = a[0].w, w2 = a[1].w, dd = ct - a[0].r;
    const double k = w1.dot(w2);
    const double A = w2.dot(dd) - k * w1.dot(dd), B = w1.cross(w2).dot(dd);
    const int n = sinusoid(A, B, w2.dot(g_.c0 - a[0].r) - k * w1.dot(dd), q1s);
    if (n == 0 && std::hypot(A, B) < 1e-12) {
      q1s[0] = seed[0];
      return 1;
    }
    return n;
  }

  // The planar two-link step about the parallel axes 2 and 3: rotations θ3 about axis 3 then q2
  // about axis 2 that take point p (at q = 0) to target. Returns the (q2, θ3) pairs, θ3 about w2.
  int planar_two_link(const Vec3& p, const Vec3& target, double q2s[2], double th3s[2]) const {
    const auto& a = g_.axis;
    auto plane = [&](const Vec3& x) { return Eigen::Vector2d(g_.e1.dot(x), g_.e2.dot(x)); };
    const Eigen::Vector2d A2 = plane(a[1].r), B3 = plane(a[2].r);
    const Eigen::Vector2d u = plane(p) - B3, w = B3 - A2, t = plane(target) - A2;
    // |w + Rot(θ)u| = |t|  ⇔  (w·u) cos θ + (w_y u_x − w_x u_y) sin θ = (|t|² − |w|² − |u|²)/2
    const int n = sinusoid(w.dot(u), w.y() * u.x() - w.x() * u.y(),
                           0.5 * (t.squaredNorm() - w.squaredNorm() - u.squaredNorm()), th3s, 1e-9);
    for (int i = 0; i < n; ++i) {
      const double c = std::cos(th3s[i]), s = std::sin(th3s[i]);
      const Eigen::Vector2d v = w + Eigen::Vector2d(c * u.x() - s * u.y(), s * u.x() + c * u.y());
      q2s[i] = std::atan2(v.x() * t.y() - v.y() * t.x(), v.dot(t));
    }
    return n;
  }

  /// All branches (before limits and 2π variants), each as 6 joint values in (−π, π].
  int branches(const Pose& X, Branches& out, const VecX& seed) const {
    if (g_.family == Family::kThreeParallel) return branches_three_parallel(X, out, seed);
    if (g_.family == Family::kSearch45) return branches_search(X, out, seed);
    const auto& a = g_.axis;
    const Vec3 ct = X * g_.c_T;
    const Vec3 w1 = a[0].w, w2 = a[1].w;
    double q1s[2];
    const int n1 = solve_q1(ct, seed, q1s);
    int count = 0;
    for (int i1 = 0; i1 < n1; ++i1) {
      const double q1 = q1s[i1];
      const Mat3 R1 = rot(w1, q1);
      const Vec3 cp = a[0].r + R1.transpose() * (ct - a[0].r);  // target for axes 2–3
      double q2s[2], th3[2];
      const int n3 = planar_two_link(g_.c0, cp, q2s, th3);
      for (int i3 = 0; i3 < n3; ++i3) {
        const double q2 = q2s[i3];
        const double q3 = g_.s3 * th3[i3];
        const Mat3 R123 = R1 * rot(w2, q2) * rot(a[2].w, q3);
        const Mat3 W = R123.transpose() * X.linear() * g_.R0.transpose();
        // Subproblem 2: R4(q4)·R5(q5)·w6 = W·w6.
        const Vec3 wa = a[3].w, wb = a[4].w, p = a[5].w, q = W * a[5].w;
        const double kab = wa.dot(wb), den = 1.0 - kab * kab;
        const double al = (wa.dot(q) - kab * wb.dot(p)) / den;
        const double be = (wb.dot(p) - kab * wa.dot(q)) / den;
        const Vec3 x = wa.cross(wb);
        double g2 = (p.squaredNorm() - al * al - be * be - 2 * al * be * kab) / x.squaredNorm();
        if (g2 < -1e-9) continue;
        g2 = std::max(g2, 0.0);
        const double gs[2] = {std::sqrt(g2), -std::sqrt(g2)};
        for (int iw = 0; iw < (g2 > 1e-20 ? 2 : 1); ++iw) {
          const Vec3 z = al * wa + be * wb + gs[iw] * x;
          const double q5 = sp1(wb, p, z);
          // With axes 4 and 6 (nearly) aligned, q4 is (nearly) free: the seed's is tried too,
          // so that a path through the singularity can keep its q4.
          const bool near_singular = (z - wa * wa.dot(z)).norm() < 1e-6;
          const double q4s[2] = {sp1(wa, z, q), seed[3]};
          for (int i4 = 0; i4 < (near_singular ? 2 : 1) && count < kMaxBranches; ++i4) {
            const double q4 = q4s[i4];
            const Mat3 R6 = (rot(wa, q4) * rot(wb, q5)).transpose() * W;
            // Any vector perpendicular to w6 fixes q6.
            const Vec3 w6 = a[5].w;
            const Vec3 perp = (std::abs(w6.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(w6);
            const double q6 = sp1(w6, perp, R6 * perp);
            out[static_cast<size_t>(count++)] = {wrap(q1), wrap(q2), wrap(q3),
                                                 wrap(q4), wrap(q5), wrap(q6)};
          }
        }
      }
    }
    return count;
  }

  // Rigid motion of a rotation by t about line l.
  static Pose about(const Line& l, double t) {
    Pose E = Pose::Identity();
    E.linear() = rot(l.w, t);
    E.translation() = l.r - E.linear() * l.r;
    return E;
  }

  // The UR family. c = where axes 5 and 6 meet: fixed by joints 5 and 6, and joints 2–4 keep its
  // height along the common axis direction, so q1 comes from the same sinusoid as above. Then q5
  // from the height of the tool axis, q6 from one rotation, and joints 2–4 as a planar 3R problem.
  int branches_three_parallel(const Pose& X, Branches& out, const VecX& seed) const {
    const auto& a = g_.axis;
    const Vec3 ct = X * g_.c_T;
    const Vec3 w1 = a[0].w, w = a[1].w, w5 = a[4].w, w6 = a[5].w;
    double q1s[2];
    const int n1 = solve_q1(ct, seed, q1s);
    int count = 0;
    for (int i1 = 0; i1 < n1; ++i1) {
      const double q1 = q1s[i1];
      const Mat3 M = rot(w1, q1).transpose() * X.linear() * g_.R0.transpose();  // R234·R5·R6
      // w·(R5(q5)·w6) = w·(M·w6): joints 2–4 rotate about w and leave that component alone.
      const double k56 = w5.dot(w6), kw5 = w.dot(w5);
      double q5s[2];
      const int n5 = sinusoid(w.dot(w6) - k56 * kw5, w.dot(w5.cross(w6)), w.dot(M * w6) - k56 * kw5,
                              q5s, 1e-9);
      for (int i5 = 0; i5 < n5; ++i5) {
        const double q5 = q5s[i5];
        // R6(q6)·(Mᵀ·w) = R5ᵀ·w; at sin(q5) = 0 joints 4 and 6 align and the seed's q6 is kept;
        // near it q6 is nearly free and the seed's is tried beside the computed one.
        const Vec3 from = M.transpose() * w, to = rot(w5, q5).transpose() * w;
        const double off = (from - w6 * w6.dot(from)).norm();
        double q6s[2] = {seed[5], seed[5]};
        int n6 = 1;
        if (off >= 1e-10) q6s[0] = sp1(w6, from, to);
        if (off >= 1e-10 && off < 1e-6) n6 = 2;
        for (int i6 = 0; i6 < n6; ++i6) {
          const double q6 = q6s[i6];
          const Pose Y =
              about(a[0], -q1) * X * g_.X0.inverse() * about(a[5], -q6) * about(a[4], -q5);
          const double phi = sp1(w, g_.e1, Y.linear() * g_.e1);
          double q2s[2], th3[2];
          const int n3 = planar_two_link(a[3].r, Y * a[3].r, q2s, th3);
          for (int i3 = 0; i3 < n3; ++i3) {
            const double q2 = q2s[i3];
            const double q3 = g_.s3 * th3[i3];
            const double q4 = g_.s4 * (phi - q2 - th3[i3]);
            if (count < kMaxBranches)
              out[static_cast<size_t>(count++)] = {wrap(q1), wrap(q2), wrap(q3),
                                                   wrap(q4), wrap(q5), wrap(q6)};
          }
        }
      }
    }
    return count;
  }

 protected:
  // The ±2π variants of branch b's joint values that fit the limits; false if a joint has none.
  bool variants(const std::array<double, 6>& b, Variants& v) const {
    const VecX& lo = chain_->lower();
    const VecX& hi = chain_->upper();
    v.n = {};
    for (int j = 0; j < 6; ++j) {
      const auto ju = static_cast<size_t>(j);
      for (double shift : {0.0, -2 * std::numbers::pi, 2 * std::numbers::pi}) {
        const double x = b[ju] + shift;
        const bool inside =
            chain_->is_continuous(j) ? shift == 0.0 : (x >= lo[j] - 1e-12 && x <= hi[j] + 1e-12);
        if (inside)
          v.val[ju][static_cast<size_t>(v.n[ju]++)] =
              chain_->is_continuous(j) ? x : std::clamp(x, lo[j], hi[j]);
      }
      if (v.n[ju] == 0) return false;
    }
    return true;
  }

  // Keeps, per joint, only the variant closest to the seed (the distance is separable, in both
  // metrics).
  static void keep_closest(Variants& v, const VecX& seed) {
    for (size_t j = 0; j < 6; ++j) {
      auto& vj = v.val[j];
      int bi = 0;
      for (int m = 1; m < v.n[j]; ++m)
        if (std::abs(vj[static_cast<size_t>(m)] - seed[static_cast<int>(j)]) <
            std::abs(vj[static_cast<size_t>(bi)] - seed[static_cast<int>(j)]))
          bi = m;
      v.n[j] = 1;
      vj[0] = vj[static_cast<size_t>(bi)];
    }
  }

  // Calls f(q) for every combination of the variants; stops when f returns false.
  template <typename F>
  static void for_each_combination(const Variants& v, VecX& q, F&& f) {
    std::array<int, 6> idx{};
    while (true) {
      for (size_t j = 0; j < 6; ++j) q[static_cast<int>(j)] = v.val[j][static_cast<size_t>(idx[j])];
      if (!f(q)) return;
      size_t j = 0;
      while (j < 6 && ++idx[j] >= v.n[j]) idx[j++] = 0;
      if (j == 6) return;
    }
  }

  bool distinct_from(const IkResult& r, const VecX& q, double tol) const {
    for (const auto& s : r.solutions)
      if ((s - q).cwiseAbs().maxCoeff() <= tol) return false;
    return true;
  }

  // With an acceptance test: every variant of every branch that meets the tolerance, tried closest
  // to the seed first until one is accepted (kAll: all of them), within the budget. Returns false
  // when the budget ran out first.
  bool solve_with_accept(const Pose& X, const VecX& seed, const IkSettings& settings,
                         const Branches& br, int nb, IkResult& r) {
    using Clock = std::chrono::steady_clock;
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(settings.budget_s));
    std::vector<std::pair<int, VecX>> cand;  // (branch, variant)
    VecX q(6);
    for (int b = 0; b < nb; ++b) {
      Variants v;
      if (!variants(br[static_cast<size_t>(b)], v)) continue;
      // 2π shifts leave the pose alone: one FK check per branch.
      for (size_t j = 0; j < 6; ++j) q[static_cast<int>(j)] = v.val[j][0];
      forward_kinematics(*chain_, ws_, q);
      if (!within_tolerance(pose_error(X, ws_.X_WT), settings.tolerance)) continue;
      for_each_combination(v, q, [&](const VecX& c) {
        cand.emplace_back(b, c);
        return true;
      });
    }
    std::stable_sort(cand.begin(), cand.end(), [&](const auto& a, const auto& b) {
      return closer_to_seed(a.second, b.second, seed, settings.seed_distance);
    });
    // Per branch: 0 not asked yet, 1 accepted, -1 refused (a test of the poses alone answers
    // alike for every variant of a branch).
    std::array<int, kMaxBranches> verdict{};
    for (const auto& [b, c] : cand) {
      if (!distinct_from(r, c, settings.distinct)) continue;
      int& v = verdict[static_cast<size_t>(b)];
      if (v == 0 || !settings.accept_pose_only) {
        if (Clock::now() >= deadline) return false;
        v = settings.accept(c) ? 1 : -1;
        r.rejected += v < 0;
      }
      if (v < 0) continue;
      r.solutions.push_back(c);
      if (settings.mode != IkMode::kAll ||
          static_cast<int>(r.solutions.size()) >= settings.max_solutions)
        break;
    }
    return true;
  }

  IkResult do_solve(const Pose& X, const VecX& seed, const IkSettings& settings) override {
    IkResult r;
    r.attempts = 1;
    Branches br;
    const int nb = branches(X, br, seed);
    r.iterations = nb;
    bool complete = true;
    if (settings.accept) {
      complete = solve_with_accept(X, seed, settings, br, nb, r);
    } else {
      VecX q(6);
      for (int b = 0; b < nb; ++b) {
        Variants v;
        if (!variants(br[static_cast<size_t>(b)], v)) continue;
        if (settings.mode != IkMode::kAll) keep_closest(v, seed);
        for_each_combination(v, q, [&](const VecX& c) {
          forward_kinematics(*chain_, ws_, c);
          if (within_tolerance(pose_error(X, ws_.X_WT), settings.tolerance) &&
              distinct_from(r, c, settings.distinct))
            r.solutions.push_back(c);
          return true;
        });
      }
    }
    if (r.solutions.empty()) {
      r.status = complete ? IkStatus::kUnreachable : IkStatus::kNoSolutionInBudget;
      return r;
    }
    // Every mode gets the branch closest to the seed: it costs nothing here.
    detail::answer_closest_to_seed(r, seed, settings);
    return r;
  }

  // One way (q1 root i1, elbow root i3) of the search family at q6: joints 1–3 and the rotation
  // M = R4·R5 that joints 4 and 5 must make; `e` the residual w4·(M·w5) − w4·w5, zero exactly
  // when two rotations about axes 4 and 5 can make M.
  struct SearchPoint {
    bool ok = false;
    double e = 0.0, q1 = 0.0, q2 = 0.0, q3 = 0.0;
    Mat3 M = Mat3::Identity();
  };
  SearchPoint search_point(const Pose& Y, double q6, int i1, int i3, const VecX& seed) const {
    const auto& a = g_.axis;
    SearchPoint r;
    const Pose Y6 = Y * about(a[5], -q6);  // M1···M5
    const Vec3 c = Y6 * g_.c0;             // joints 4 and 5 leave their meeting point alone
    double q1s[2], q2s[2], th3[2];
    if (i1 >= solve_q1(c, seed, q1s)) return r;
    const Mat3 R1 = rot(a[0].w, q1s[i1]);
    if (i3 >= planar_two_link(g_.c0, a[0].r + R1.transpose() * (c - a[0].r), q2s, th3)) return r;
    r.q1 = q1s[i1];
    r.q2 = q2s[i3];
    r.q3 = g_.s3 * th3[i3];
    r.M = (R1 * rot(a[1].w, r.q2) * rot(a[2].w, r.q3)).transpose() * Y6.linear();
    r.e = a[3].w.dot(r.M * a[4].w) - a[3].w.dot(a[4].w);
    r.ok = true;
    return r;
  }

  // All four ways at q6 at once (way = 2·i1 + i3), sharing the wrist point and q1.
  void search_points(const Pose& Y, double q6, const VecX& seed, SearchPoint p[4]) const {
    const auto& a = g_.axis;
    for (int w = 0; w < 4; ++w) p[w].ok = false;
    const Pose Y6 = Y * about(a[5], -q6);
    const Vec3 c = Y6 * g_.c0;
    double q1s[2];
    const int n1 = solve_q1(c, seed, q1s);
    for (int i1 = 0; i1 < n1; ++i1) {
      const Mat3 R1 = rot(a[0].w, q1s[i1]);
      double q2s[2], th3[2];
      const int n3 = planar_two_link(g_.c0, a[0].r + R1.transpose() * (c - a[0].r), q2s, th3);
      for (int i3 = 0; i3 < n3; ++i3) {
        SearchPoint& r = p[2 * i1 + i3];
        r.q1 = q1s[i1];
        r.q2 = q2s[i3];
        r.q3 = g_.s3 * th3[i3];
        // Axes 2 and 3 are parallel: their two rotations are one by q2 + θ3 about axis 2.
        r.M = (R1 * rot(a[1].w, r.q2 + th3[i3])).transpose() * Y6.linear();
        r.e = a[3].w.dot(r.M * a[4].w) - a[3].w.dot(a[4].w);
        r.ok = true;
      }
    }
  }

  // A root of the residual of one way in [t0, t1] (the residual there p0.e, p1.e), appended to
  // `out` as a branch. Where joints 1–3 or the residual change fast (near a shoulder
  // singularity, where q1 swings), the interval is first cut in 8, down to 4 levels, so that
  // roots close together are told apart.
  void search_interval(const Pose& Y, int way, double t0, const SearchPoint& p0, double t1,
                       const SearchPoint& p1, int depth, const VecX& seed, Branches& out,
                       int& count) const {
    if (!p0.ok || !p1.ok || count >= kMaxBranches) return;
    const double swing = std::max({std::abs(wrap(p1.q1 - p0.q1)), std::abs(wrap(p1.q2 - p0.q2)),
                                   std::abs(wrap(p1.q3 - p0.q3)), std::abs(p1.e - p0.e)});
    if (swing > 0.05 && depth < 4) {
      double ta = t0;
      SearchPoint pa = p0;
      for (int i = 1; i <= 8; ++i) {
        const double tb = t0 + (t1 - t0) * i / 8;
        const SearchPoint pb = i == 8 ? p1 : search_point(Y, tb, way / 2, way % 2, seed);
        search_interval(Y, way, ta, pa, tb, pb, depth + 1, seed, out, count);
        ta = tb;
        pa = pb;
      }
      return;
    }
    if ((p0.e < 0) == (p1.e < 0)) return;
    double lo = t0, hi = t1, elo = p0.e;
    while (hi - lo > 1e-13) {
      const double mid = 0.5 * (lo + hi);
      const SearchPoint pm = search_point(Y, mid, way / 2, way % 2, seed);
      if (!pm.ok) return;
      if ((pm.e < 0) == (elo < 0))
        lo = mid, elo = pm.e;
      else
        hi = mid;
    }
    const double q6 = 0.5 * (lo + hi);
    const SearchPoint r = search_point(Y, q6, way / 2, way % 2, seed);
    if (!r.ok) return;
    out[static_cast<size_t>(count++)] = branch_at(r, q6);
  }

  // The branch of search point r at q6: q4 and q5 from M = R4·R5 by subproblem 1.
  std::array<double, 6> branch_at(const SearchPoint& r, double q6) const {
    const auto& a = g_.axis;
    const Vec3 w5 = a[4].w;
    const Vec3 perp = (std::abs(w5.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(w5);
    const double q4 = sp1(a[3].w, w5, r.M * w5);
    const double q5 = sp1(w5, perp, rot(a[3].w, q4).transpose() * r.M * perp);
    return {wrap(r.q1), wrap(r.q2), wrap(r.q3), wrap(q4), wrap(q5), wrap(q6)};
  }

 public:
  // Approximate branches of the search family, as starting points for a local method: the
  // residual at `steps` values of q6 per way, each sign change narrowed by 2 steps of regula
  // falsi (no finer scan, no bisection to the end), each branch moved by 2π to the variant
  // closest to the seed within the limits (0.1 rad of slack, then clamped), nearest to the seed
  // first. Returns how many it wrote to out[0, n).
  int start_guesses(const Pose& X, const VecX& seed, int steps, std::vector<VecX>& out) const {
    const Pose Y = X * g_.X0.inverse();
    Branches br;
    int count = 0;
    SearchPoint p0[4], p1[4];
    double t0 = -std::numbers::pi;
    search_points(Y, t0, seed, p0);
    for (int k = 1; k <= steps; ++k) {
      const double t1 = -std::numbers::pi + 2 * std::numbers::pi * k / steps;
      search_points(Y, t1, seed, p1);
      for (int way = 0; way < 4 && count < kMaxBranches; ++way) {
        if (p0[way].ok && p1[way].ok && (p0[way].e < 0) != (p1[way].e < 0)) {
          double ta = t0, tb = t1, t = t0;
          SearchPoint pa = p0[way], pb = p1[way], pm = p0[way];
          for (int i = 0; i < 2 && pm.ok; ++i) {
            t = ta - pa.e * (tb - ta) / (pb.e - pa.e);
            pm = search_point(Y, t, way / 2, way % 2, seed);
            if ((pm.e < 0) == (pa.e < 0))
              ta = t, pa = pm;
            else
              tb = t, pb = pm;
          }
          if (pm.ok) br[static_cast<size_t>(count++)] = branch_at(pm, t);
        }
      }
      t0 = t1;
      std::copy(p1, p1 + 4, p0);
    }
    const VecX& lo = chain_->lower();
    const VecX& hi = chain_->upper();
    constexpr double kSlack = 0.1;  // rad: a guess this far out may still lead inside
    int n = 0;
    for (int b = 0; b < count; ++b) {
      if (static_cast<int>(out.size()) <= n) out.emplace_back(6);
      VecX& q = out[static_cast<size_t>(n)];
      bool inside = true;
      for (int j = 0; j < 6 && inside; ++j) {
        const double v = br[static_cast<size_t>(b)][static_cast<size_t>(j)];
        double best = std::numeric_limits<double>::infinity();
        for (double shift : {0.0, -2 * std::numbers::pi, 2 * std::numbers::pi}) {
          const double x = v + shift;
          if (x >= lo[j] - kSlack && x <= hi[j] + kSlack &&
              std::abs(x - seed[j]) < std::abs(best - seed[j]))
            best = x;
        }
        inside = std::isfinite(best);
        q[j] = std::clamp(best, lo[j], hi[j]);
      }
      if (inside) ++n;
    }
    std::sort(out.begin(), out.begin() + n, [&](const VecX& x, const VecX& y) {
      return (x - seed).squaredNorm() < (y - seed).squaredNorm();
    });
    return n;
  }

 private:
  // Axes 2 ∥ 3 and axes 4, 5 meeting at c (axis 6 apart), in the spirit of IK-Geo: for a given
  // q6, c = X·X0⁻¹·M6(q6)⁻¹·c0 is where joints 1–3 must put c (up to 4 ways, as for a wrist
  // centre), and joints 4 and 5 then make R4·R5 = M if and only if the residual vanishes. The
  // residual is scanned over q6 (720 steps, finer where it changes fast) per way, each sign change
  // bisected to 1e-13 rad, and q4, q5 follow from subproblem 1.
  int branches_search(const Pose& X, Branches& out, const VecX& seed) const {
    constexpr int kSteps = 720;
    const Pose Y = X * g_.X0.inverse();
    int count = 0;
    for (int way = 0; way < 4; ++way) {
      double t0 = -std::numbers::pi;
      SearchPoint p0 = search_point(Y, t0, way / 2, way % 2, seed);
      for (int k = 1; k <= kSteps; ++k) {
        const double t1 = -std::numbers::pi + 2 * std::numbers::pi * k / kSteps;
        const SearchPoint p1 = search_point(Y, t1, way / 2, way % 2, seed);
        search_interval(Y, way, t0, p0, t1, p1, 0, seed, out, count);
        t0 = t1;
        p0 = p1;
      }
    }
    return count;
  }

 private:
  WristGeometry g_;
  bool search_ = false;
};

}  // namespace

bool analytic_ik_applies(const KinematicChain& chain, std::string* why_not) {
  WristGeometry g;
  return detect(chain, g, why_not);
}

namespace detail {
void answer_closest_to_seed(IkResult& r, const VecX& seed, const IkSettings& settings) {
  r.status = IkStatus::kSolved;
  size_t best = 0;
  for (size_t i = 1; i < r.solutions.size(); ++i)
    if (closer_to_seed(r.solutions[i], r.solutions[best], seed, settings.seed_distance)) best = i;
  r.q = r.solutions[best];
  if (settings.mode == IkMode::kFirst) r.solutions = {r.q};
}

bool plain_6r_joints(const KinematicChain& chain, std::string* why) {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (chain.dof() != 6 || chain.elements().size() != 6) return fail("needs exactly 6 joints");
  for (int i = 0; i < 6; ++i) {
    const auto& e = chain.elements()[static_cast<size_t>(i)];
    if (e.prismatic) return fail("joint " + std::to_string(i + 1) + " is prismatic");
    if (e.variable != i || std::abs(std::abs(e.scale) - 1.0) > 0 || e.offset != 0.0)
      return fail("mimic or coupled joints");
  }
  return true;
}

bool search_ik_applies(const KinematicChain& chain, std::string* why_not) {
  WristGeometry g;
  return detect(chain, g, why_not, true);
}
std::unique_ptr<IkSolver> make_analytic_solver(KinematicChainPtr chain) {
  return std::make_unique<AnalyticSolver>(std::move(chain), false);
}
std::unique_ptr<IkSolver> make_search_solver(KinematicChainPtr chain) {
  return std::make_unique<AnalyticSolver>(std::move(chain), true);
}
StartGuesses make_search_guesses(KinematicChainPtr chain, int steps) {
  if (!search_ik_applies(*chain) || analytic_ik_applies(*chain)) return {};
  auto solver = std::make_shared<AnalyticSolver>(std::move(chain), true);
  return [solver, steps](const Pose& X, const VecX& seed, std::vector<VecX>& out) {
    return solver->start_guesses(X, seed, steps, out);
  };
}
}  // namespace detail

}  // namespace armkit
