// All solutions of a general 6R arm (no pair of parallel or intersecting axes needed), in the
// spirit of IK-Geo's subproblem decomposition with a 2-D search. Product of exponentials with the
// zero configuration as reference: X·X0⁻¹ = M1···M6, so for given (q5, q6)
//   M1·M2·M3·M4 = T(q5, q6) = X·X0⁻¹·M6(q6)⁻¹·M5(q5)⁻¹.
// A point P on axis 4 is left alone by M4, so joints 1–3 must take P to t = T·P: the position
// problem of a general 3R chain. Rotations about axis 1 keep the height along w1 and the distance
// from axis 1, which removes q1 and leaves two equations in (q2, q3), each of the form
//   A(q3) + B(q3)·cos q2 + C(q3)·sin q2 = 0   (A, B, C sinusoids in q3).
// cos q2 and sin q2 follow linearly, and cos² + sin² = 1 gives one polynomial of degree 8 in
// tan(q3/2) (at most 4 real solutions, the others complex). q2 follows, then q1 by subproblem 1.
// Joint 4 must then make R4 = (R1·R2·R3)ᵀ·R_T, possible only when that rotation keeps w4: the
// residual |R4·w4 − w4| over the (q5, q6) torus vanishes exactly at the solutions. The torus is
// scanned on a grid, every local minimum of the residual (per branch of the 3R problem, matched to
// the nearest branch of each neighbouring cell) is refined by Newton's method on all six joints,
// and the refined solutions are deduplicated, then expanded by their ±2π variants within limits.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include "solvers.hpp"

namespace armkit {

namespace {

constexpr double kPi = std::numbers::pi;

struct Line {
  Vec3 w;  // unit direction
  Vec3 r;  // a point on the axis
};

Mat3 rot(const Vec3& w, double t) {
  return Eigen::AngleAxisd(t, w).toRotationMatrix();
}

// Rigid motion of a rotation by t about line l.
Pose about(const Line& l, double t) {
  Pose E = Pose::Identity();
  E.linear() = rot(l.w, t);
  E.translation() = l.r - E.linear() * l.r;
  return E;
}

// Subproblem 1: the angle about unit w that takes the direction of p to that of q (their parts
// perpendicular to w).
double sp1(const Vec3& w, const Vec3& p, const Vec3& q) {
  const Vec3 pp = p - w * w.dot(p), qp = q - w * w.dot(q);
  return std::atan2(w.dot(pp.cross(qp)), pp.dot(qp));
}

double wrap(double t) {
  t = std::remainder(t, 2.0 * kPi);
  return t <= -kPi ? t + 2.0 * kPi : t;
}

// |a − b| around the circle, for a and b in [−π, π].
double circle_distance(double a, double b) {
  const double d = std::abs(a - b);
  return d > kPi ? 2.0 * kPi - d : d;
}

// A sinusoid f0 + f1·cos θ + f2·sin θ.
using Trig = Eigen::Vector3d;

// A polynomial of degree ≤ 8, ascending coefficients.
struct Poly {
  std::array<double, 9> c{};
  int n = 0;  // degree
  [[nodiscard]] double at(double x) const {
    double v = c[static_cast<size_t>(n)];
    for (int i = n - 1; i >= 0; --i) v = v * x + c[static_cast<size_t>(i)];
    return v;
  }
};

Poly mul(const Poly& a, const Poly& b) {
  Poly r;
  r.n = a.n + b.n;
  for (int i = 0; i <= a.n; ++i)
    for (int j = 0; j <= b.n; ++j)
      r.c[static_cast<size_t>(i + j)] += a.c[static_cast<size_t>(i)] * b.c[static_cast<size_t>(j)];
  return r;
}

Poly sub(const Poly& a, const Poly& b) {
  Poly r;
  r.n = std::max(a.n, b.n);
  for (int i = 0; i <= r.n; ++i)
    r.c[static_cast<size_t>(i)] = a.c[static_cast<size_t>(i)] - b.c[static_cast<size_t>(i)];
  return r;
}

Poly add(const Poly& a, const Poly& b) {
  Poly r;
  r.n = std::max(a.n, b.n);
  for (int i = 0; i <= r.n; ++i)
    r.c[static_cast<size_t>(i)] = a.c[static_cast<size_t>(i)] + b.c[static_cast<size_t>(i)];
  return r;
}

// (1 + x²)·f(θ) with x = tan(θ/2): cos θ = (1 − x²)/(1 + x²), sin θ = 2x/(1 + x²).
Poly half_angle(const Trig& f) {
  Poly p;
  p.n = 2;
  p.c = {f[0] + f[1], 2.0 * f[2], f[0] - f[1]};
  return p;
}

// The real roots of p in [a, b] (at most p.n, ascending): the roots of p′ cut [a, b] into pieces
// where p is monotone, and each piece with a sign change holds one root, found by Newton's method
// kept inside its bracket. A double root (p touching zero at a root of p′) counts once.
int roots_in(const Poly& p, double a, double b, double* out, double tol = 1e-12) {
  if (p.n <= 0) return 0;
  if (p.n == 1) {
    if (p.c[1] == 0.0) return 0;
    const double x = -p.c[0] / p.c[1];
    if (x < a || x > b) return 0;
    out[0] = x;
    return 1;
  }
  Poly d;
  d.n = p.n - 1;
  for (int i = 1; i <= p.n; ++i) d.c[static_cast<size_t>(i - 1)] = i * p.c[static_cast<size_t>(i)];
  std::array<double, 10> cut{};
  cut[0] = a;
  const int nc = roots_in(d, a, b, cut.data() + 1, 1e-8);
  cut[static_cast<size_t>(nc + 1)] = b;
  double scale = 0.0;
  for (int i = 0; i <= p.n; ++i) scale += std::abs(p.c[static_cast<size_t>(i)]);
  const double touch = 1e-11 * scale;
  int count = 0;
  double fl = p.at(a);
  for (int k = 0; k <= nc; ++k) {
    double lo = cut[static_cast<size_t>(k)], hi = cut[static_cast<size_t>(k + 1)];
    const double fh = p.at(hi);
    if (k > 0 && count < p.n && (fl == 0.0 || ((fl > 0) == (fh > 0) && std::abs(fl) < touch)))
      out[count++] = lo;  // a root at the cut itself, or a double root there
    if (fl == 0.0 || fh == 0.0 || (fl > 0) == (fh > 0) || count >= p.n) {
      fl = fh;
      continue;
    }
    const bool rising = fh > 0;
    double x = 0.5 * (lo + hi);
    // Seeds for Newton's method on all six joints later: 1e-12 is plenty.
    for (int it = 0; it < 60; ++it) {
      const double fx = p.at(x);
      if (fx == 0.0) break;
      if ((fx > 0) == rising)
        hi = x;
      else
        lo = x;
      const double dx = d.at(x);
      double xn = dx != 0.0 ? x - fx / dx : 0.5 * (lo + hi);
      if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi);
      const bool done = std::abs(xn - x) < tol || hi - lo < tol;
      x = xn;
      if (done) break;
    }
    out[count++] = x;
    fl = fh;
  }
  if (fl == 0.0 && count < p.n) out[count++] = b;
  return count;
}

// One candidate of one grid cell: joints 1–4 and the residual.
struct Candidate {
  std::array<double, 4> q{};
  double r = 0.0;
};
constexpr int kPerCell = 8;

struct Cell {
  std::array<Candidate, kPerCell> c;
  int n = 0;
};

bool general_checks(const KinematicChain& chain, std::array<Line, 6>& axis, Pose& X0,
                    std::string* why) {
  if (!detail::plain_6r_joints(chain, why)) return false;
  ChainWorkspace ws(chain);
  forward_kinematics(chain, ws, VecX::Zero(6));
  for (size_t i = 0; i < 6; ++i)
    axis[i] = {chain.elements()[i].scale * ws.R_WE[i].col(2), ws.p_WE[i]};
  X0 = ws.X_WT;
  return true;
}

class General6rSolver final : public IkSolver {
 public:
  explicit General6rSolver(KinematicChainPtr chain, int grid)
      : IkSolver(std::move(chain)), grid_(grid) {
    std::string why;
    if (!general_checks(*chain_, a_, X0_, &why)) throw InvalidArgument("general_6r IK: " + why);
    precompute();
    cells_.resize(static_cast<size_t>(grid_ * grid_));
  }
  [[nodiscard]] std::string name() const override { return "general_6r"; }

 protected:
  IkResult do_solve(const Pose& X, const VecX& seed, const IkSettings& settings) override;

 private:
  // The constant parts of the two equations of the 3R position problem (see the file comment):
  // with z(q3) = M3·P − r2 = z0 + cos q3·z1 + sin q3·z2 and, for a vector g,
  // gᵀ·R2·z = a_g·z + cos q2·b_g·z + sin q2·c_g·z,
  //   (1) w1·(r2 − r1) − w1·(t − r1) + a_w1·z + cos q2·b_w1·z + sin q2·c_w1·z = 0
  //   (2) |d|² + |z|² − |t − r1|² + 2·(a_d·z + cos q2·b_d·z + sin q2·c_d·z) = 0, d = r2 − r1.
  void precompute() {
    const Vec3 w1 = a_[0].w, w2 = a_[1].w, w3 = a_[2].w;
    P_ = a_[3].r;
    const Vec3 v = P_ - a_[2].r;
    z0_ = a_[2].r - a_[1].r + w3 * w3.dot(v);
    z1_ = v - w3 * w3.dot(v);
    z2_ = w3.cross(v);
    auto dot_z = [&](const Vec3& g) { return Trig(g.dot(z0_), g.dot(z1_), g.dot(z2_)); };
    const Vec3 d = a_[1].r - a_[0].r;
    const Vec3 aw = w2 * w1.dot(w2), ad = w2 * d.dot(w2);
    A1_ = dot_z(aw);
    A1_[0] += w1.dot(d);
    B1_ = dot_z(w1 - aw);
    C1_ = dot_z(w1.cross(w2));
    A2_ = 2.0 * dot_z(ad) +
          Trig(z0_.squaredNorm() + z1_.squaredNorm(), 2.0 * z0_.dot(z1_), 2.0 * z0_.dot(z2_));
    A2_[0] += d.squaredNorm();
    B2_ = 2.0 * dot_z(d - ad);
    C2_ = 2.0 * dot_z(d.cross(w2));
  }

  // Joints 1–3 that take P to t: up to kPerCell (q1, q2, q3).
  int position_123(const Vec3& t, std::array<std::array<double, 3>, kPerCell>& out) const;
  // Fills one cell of the grid at (q5, q6).
  void fill_cell(const Pose& Y, double q5, double q6, Cell& cell) const;
  // Newton's method on all six joints from q; true when the pose error is below 1e-10.
  bool polish(const Pose& X, VecX& q);
  // The grid's local minima of the residual (as 6-joint starting points).
  void local_minima(std::vector<VecX>& starts) const;
  // Polishes q and adds it to `roots` (joint values wrapped into (−π, π]) unless already there.
  void add_root(const Pose& X, VecX q, std::vector<VecX>& roots, IkResult& r);
  // Near a singular solution a second one can lie within a grid step: starts on both sides along
  // the Jacobian's weakest direction.
  void partners(const Pose& X, std::vector<VecX>& roots, IkResult& r);
  void add_variants(const VecX& q, const IkSettings& settings, IkResult& r) const;

  int grid_;
  std::array<Line, 6> a_;
  Pose X0_ = Pose::Identity();
  Vec3 P_, z0_, z1_, z2_;
  Trig A1_, B1_, C1_, A2_, B2_, C2_;
  std::vector<Cell> cells_;
};

int General6rSolver::position_123(const Vec3& t,
                                  std::array<std::array<double, 3>, kPerCell>& out) const {
  const Vec3 tr = t - a_[0].r;
  Trig A1 = A1_, A2 = A2_;
  A1[0] -= a_[0].w.dot(tr);
  A2[0] -= tr.squaredNorm();
  std::array<double, 16> th{};
  int nth = 0;
  // Two half-angle charts, q3 ∈ [−π/2, π/2] and q3 − π ∈ (−π/2, π/2): every root in [−1, 1].
  for (int chart = 0; chart < 2; ++chart) {
    const double s = chart == 0 ? 1.0 : -1.0;
    auto h = [&](const Trig& f) { return half_angle(Trig(f[0], s * f[1], s * f[2])); };
    const Poly a1 = h(A1), b1 = h(B1_), c1 = h(C1_), a2 = h(A2), b2 = h(B2_), c2 = h(C2_);
    const Poly g1 = sub(mul(a2, c1), mul(a1, c2)), g2 = sub(mul(a1, b2), mul(a2, b1)),
               g3 = sub(mul(b1, c2), mul(b2, c1));
    Poly p = sub(add(mul(g1, g1), mul(g2, g2)), mul(g3, g3));
    double big = 0.0;
    for (double c : p.c) big = std::max(big, std::abs(c));
    if (big == 0.0) continue;
    while (p.n > 0 && std::abs(p.c[static_cast<size_t>(p.n)]) < 1e-14 * big) --p.n;
    double x[8];
    const int nx = roots_in(p, -1.0, 1.0, x);
    for (int i = 0; i < nx; ++i) {
      if (chart == 1 && std::abs(x[i]) >= 1.0) continue;
      th[static_cast<size_t>(nth++)] = wrap(2.0 * std::atan(x[i]) + (chart == 0 ? 0.0 : kPi));
    }
  }
  int count = 0;
  for (int i = 0; i < nth && count < kPerCell; ++i) {
    const double q3 = th[static_cast<size_t>(i)], c3 = std::cos(q3), s3 = std::sin(q3);
    const Trig cs(1.0, c3, s3);
    const double a1 = A1.dot(cs), b1 = B1_.dot(cs), c1 = C1_.dot(cs);
    const double a2 = A2.dot(cs), b2 = B2_.dot(cs), c2 = C2_.dot(cs);
    const double det = b1 * c2 - b2 * c1;
    double q2s[2];
    int n2 = 0;
    if (std::abs(det) > 1e-9 * (std::hypot(b1, c1) * std::hypot(b2, c2)) && det != 0.0) {
      q2s[n2++] = std::atan2((a1 * b2 - a2 * b1) / det, (a2 * c1 - a1 * c2) / det);
    } else {
      // Equations (1) and (2) are dependent in q2 here: solve the stronger one, a sinusoid.
      const bool first = std::hypot(b1, c1) >= std::hypot(b2, c2);
      const double bb = first ? b1 : b2, cc = first ? c1 : c2, aa = first ? a1 : a2;
      const double rho = std::hypot(bb, cc);
      if (rho < 1e-14 || std::abs(aa) > rho * (1 + 1e-9)) continue;
      const double phi = std::atan2(cc, bb), dd = std::acos(std::clamp(-aa / rho, -1.0, 1.0));
      q2s[n2++] = wrap(phi + dd);
      q2s[n2++] = wrap(phi - dd);
    }
    for (int k = 0; k < n2 && count < kPerCell; ++k) {
      const Vec3 z = z0_ + c3 * z1_ + s3 * z2_;
      const Vec3 u = a_[1].r + rot(a_[1].w, q2s[k]) * z;  // M2·M3·P
      const double q1 = sp1(a_[0].w, u - a_[0].r, t - a_[0].r);
      out[static_cast<size_t>(count++)] = {q1, q2s[k], q3};
    }
  }
  return count;
}

void General6rSolver::fill_cell(const Pose& Y, double q5, double q6, Cell& cell) const {
  const Pose T = Y * about(a_[5], -q6) * about(a_[4], -q5);
  std::array<std::array<double, 3>, kPerCell> s;
  const int n = position_123(T * P_, s);
  const Vec3 w4 = a_[3].w;
  const Vec3 perp = (std::abs(w4.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(w4);
  cell.n = 0;
  for (int i = 0; i < n; ++i) {
    const auto& q = s[static_cast<size_t>(i)];
    const Mat3 R123 = rot(a_[0].w, q[0]) * rot(a_[1].w, q[1]) * rot(a_[2].w, q[2]);
    const Mat3 N = R123.transpose() * T.linear();
    Candidate& c = cell.c[static_cast<size_t>(cell.n++)];
    c.q = {q[0], q[1], q[2], sp1(w4, perp, N * perp)};
    c.r = (N * w4 - w4).norm();
  }
}

void General6rSolver::local_minima(std::vector<VecX>& starts) const {
  const int n = grid_;
  auto angle = [&](int i) { return -kPi + 2.0 * kPi * i / n; };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const Cell& cell = cells_[static_cast<size_t>(i * n + j)];
      for (int k = 0; k < cell.n; ++k) {
        const Candidate& c = cell.c[static_cast<size_t>(k)];
        bool minimum = true;
        for (int di = -1; di <= 1 && minimum; ++di) {
          for (int dj = -1; dj <= 1 && minimum; ++dj) {
            if (di == 0 && dj == 0) continue;
            const Cell& nb = cells_[static_cast<size_t>(((i + di + n) % n) * n + (j + dj + n) % n)];
            // The neighbour's branch: its candidate nearest in joints 1–4.
            double best = 0.5, r = 0.0;
            bool matched = false;
            for (int m = 0; m < nb.n; ++m) {
              const Candidate& o = nb.c[static_cast<size_t>(m)];
              double dist = 0.0;
              for (size_t l = 0; l < 4; ++l) dist = std::max(dist, circle_distance(o.q[l], c.q[l]));
              if (dist < best) best = dist, r = o.r, matched = true;
            }
            if (matched && r < c.r) minimum = false;
          }
        }
        if (!minimum) continue;
        VecX q(6);
        q << c.q[0], c.q[1], c.q[2], c.q[3], angle(i), angle(j);
        starts.push_back(q);
      }
    }
  }
}

bool General6rSolver::polish(const Pose& X, VecX& q) {
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  double err = 0.0;
  for (int it = 0; it < 60; ++it) {
    forward_kinematics(*chain_, ws_, q);
    const Vec6 e = pose_error(X, ws_.X_WT);
    err = e.cwiseAbs().maxCoeff();
    if (err < 1e-14) return true;
    jacobian_from_last_fk(*chain_, ws_);
    const Mat6 J = ws_.J;
    // Barely damped Gauss–Newton: quadratic convergence at regular solutions, bounded steps at
    // singular ones.
    Vec6 dq = (J.transpose() * J + 1e-12 * Mat6::Identity()).ldlt().solve(J.transpose() * e);
    const double big = dq.cwiseAbs().maxCoeff();
    if (!std::isfinite(big)) return false;
    if (big > 0.3) dq *= 0.3 / big;
    q += dq;
  }
  return err < 1e-10;
}

void General6rSolver::add_root(const Pose& X, VecX q, std::vector<VecX>& roots, IkResult& r) {
  ++r.iterations;
  if (!polish(X, q)) return;
  for (int j = 0; j < 6; ++j) q[j] = wrap(q[j]);
  for (const auto& s : roots) {
    double dist = 0.0;
    for (int j = 0; j < 6; ++j) dist = std::max(dist, std::abs(wrap(s[j] - q[j])));
    if (dist < 1e-6) return;
  }
  roots.push_back(q);
}

void General6rSolver::partners(const Pose& X, std::vector<VecX>& roots, IkResult& r) {
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  for (size_t i = 0; i < roots.size(); ++i) {  // new roots get their turn too
    const VecX q = roots[i];
    jacobian(*chain_, ws_, q);
    const Eigen::JacobiSVD<Mat6> svd(Mat6(ws_.J), Eigen::ComputeFullV);
    const auto& sv = svd.singularValues();
    if (sv[5] > 0.05 * sv[0]) continue;
    const Vec6 v = svd.matrixV().col(5);
    for (double h : {0.004, 0.015, 0.05, 0.15})
      for (double sign : {-1.0, 1.0}) add_root(X, q + sign * h * v, roots, r);
  }
}

void General6rSolver::add_variants(const VecX& q, const IkSettings& settings, IkResult& r) const {
  const VecX& lo = chain_->lower();
  const VecX& hi = chain_->upper();
  std::array<std::array<double, 3>, 6> val{};
  std::array<int, 6> nv{};
  for (int j = 0; j < 6; ++j) {
    const auto ju = static_cast<size_t>(j);
    for (double shift : {0.0, -2 * kPi, 2 * kPi}) {
      const double x = q[j] + shift;
      if (chain_->is_continuous(j) ? shift == 0.0 : (x >= lo[j] - 1e-12 && x <= hi[j] + 1e-12))
        val[ju][static_cast<size_t>(nv[ju]++)] =
            chain_->is_continuous(j) ? x : std::clamp(x, lo[j], hi[j]);
    }
    if (nv[ju] == 0) return;
  }
  std::array<int, 6> idx{};
  VecX c(6);
  while (static_cast<int>(r.solutions.size()) < settings.max_solutions) {
    for (size_t j = 0; j < 6; ++j) c[static_cast<int>(j)] = val[j][static_cast<size_t>(idx[j])];
    bool distinct = true;
    for (const auto& s : r.solutions)
      if ((s - c).cwiseAbs().maxCoeff() <= settings.distinct) distinct = false;
    if (distinct) r.solutions.push_back(c);
    size_t j = 0;
    while (j < 6 && ++idx[j] >= nv[j]) idx[j++] = 0;
    if (j == 6) return;
  }
}

IkResult General6rSolver::do_solve(const Pose& X, const VecX& seed, const IkSettings& settings) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(settings.budget_s));
  IkResult r;
  r.attempts = 1;
  const Pose Y = X * X0_.inverse();
  const int n = grid_;
  bool complete = true;
  for (int i = 0; i < n && complete; ++i) {
    for (int j = 0; j < n; ++j)
      fill_cell(Y, -kPi + 2.0 * kPi * i / n, -kPi + 2.0 * kPi * j / n,
                cells_[static_cast<size_t>(i * n + j)]);
    if (Clock::now() >= deadline) complete = false;
  }
  std::vector<VecX> starts, roots;
  if (complete) local_minima(starts);
  for (const auto& q : starts) add_root(X, q, roots, r);
  if (complete) partners(X, roots, r);
  for (const auto& q : roots) add_variants(q, settings, r);
  if (settings.accept) {
    std::vector<VecX> kept;
    for (auto& q : r.solutions) {
      if (settings.accept(q))
        kept.push_back(std::move(q));
      else
        ++r.rejected;
    }
    r.solutions = std::move(kept);
  }
  if (r.solutions.empty()) {
    r.status = IkStatus::kNoSolutionInBudget;
    return r;
  }
  detail::answer_closest_to_seed(r, seed, settings);
  return r;
}

}  // namespace

namespace detail {
bool general_6r_applies(const KinematicChain& chain, std::string* why_not) {
  std::array<Line, 6> axis;
  Pose X0;
  return general_checks(chain, axis, X0, why_not);
}
std::unique_ptr<IkSolver> make_general_6r_solver(KinematicChainPtr chain, int grid) {
  return std::make_unique<General6rSolver>(std::move(chain), grid);
}
}  // namespace detail

}  // namespace armkit
