#pragma once
// Private: closed-form distances between a triangle and a solid box, ball or cylinder, for the
// certified motion checks (src/collision/certified_motion.cpp). Every value returned is the
// length of a segment between a point of the triangle and a point of the solid (or a lower bound
// of the distance, where it says so); rounding aside, each is the exact distance.

#include <algorithm>
#include <cmath>
#include <limits>

#include "triangle_tests.hpp"

namespace armkit::collision_detail {

/// The length of (x, y). std::hypot's guard against overflow is not needed for lengths in
/// metres, and it costs several times as much (docs/benchmark-log.md, "Halved stretches before
/// proofs").
inline double planar_norm(double x, double y) {
  return std::sqrt(x * x + y * y);
}

/// How far any point of the ball (centre c, radius r; the body's frame) moves along the unit
/// vector n (another frame, `rotation` turning the body's frame into it) over a straight joint
/// motion at most |t| of its half width from its middle, per unit of |t|: `m` the motion's
/// velocity bound in the body's frame (ChainMotion::InFrame, its second-order term set for a
/// ball holding this one) and `turn` the joints' summed half change. The centre's first-order
/// motion along n, plus the ball's turn, plus the second-order term.
template <class Motion>
double motion_along(const Motion& m, double turn, const Eigen::Matrix3d& rotation, const Vec3& c,
                    double r, const Vec3& n) {
  if (!m.any) return 0.0;
  const Vec3 v = rotation * (m.omega.cross(c) - m.k);
  return std::abs(n.dot(v)) + turn * r + m.second_order(c);
}

/// The nearest points of two segments p1q1 and p2q2 (Ericson, Real-Time Collision Detection,
/// 5.1.9): their parameters s, t in [0, 1]; the squared distance is returned. Segments closer to
/// parallel than about 1e-6 rad are taken as parallel (the distance along them then changes by
/// less than their length times that).
inline double segment_segment_dist2(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2,
                                    double& s, double& t) {
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kTiny = 1e-30;
  if (a <= kTiny && e <= kTiny) {
    s = t = 0.0;
    return r.squaredNorm();
  }
  if (a <= kTiny) {
    s = 0.0;
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kTiny) {
      t = 0.0;
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;
      s = denom > 1e-12 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return (p1 + s * d1 - (p2 + t * d2)).squaredNorm();
}

/// Does the segment pq cross the triangle (touching counts)? A segment in the triangle's plane
/// does not count here: its distance to the triangle's edges and of its ends to the triangle
/// tell.
inline bool segment_crosses_triangle(const Triangle& tri, const Vec3& p, const Vec3& q,
                                     double& at) {
  const Vec3 n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
  const double dp = n.dot(p - tri[0]), dq = n.dot(q - tri[0]);
  if ((dp > 0.0 && dq > 0.0) || (dp < 0.0 && dq < 0.0) || dp == dq) return false;
  at = dp / (dp - dq);
  const Vec3 x = p + at * (q - p);
  // x inside the triangle: on the same side of its three edges.
  const double u = n.dot((tri[1] - tri[0]).cross(x - tri[0]));
  const double v = n.dot((tri[2] - tri[1]).cross(x - tri[1]));
  const double w = n.dot((tri[0] - tri[2]).cross(x - tri[2]));
  return u >= 0.0 && v >= 0.0 && w >= 0.0;
}

/// The nearest points of a segment pq and a triangle: the squared distance, with the segment's
/// parameter `at` of its nearest point and that point's nearest point on the triangle `on_tri`.
inline double segment_triangle_dist2(const Triangle& tri, const Vec3& p, const Vec3& q, double& at,
                                     Vec3& on_tri) {
  if (segment_crosses_triangle(tri, p, q, at)) {
    on_tri = p + at * (q - p);
    return 0.0;
  }
  // A triangle without area has no nearest point of its own (NaN): its edges stand for it.
  double best = std::numeric_limits<double>::infinity();
  for (int end = 0; end < 2; ++end) {
    const Vec3& x = end == 0 ? p : q;
    const Vec3 y = nearest_on_triangle(tri, x);
    if (const double d2 = (y - x).squaredNorm(); d2 < best) {
      best = d2;
      at = end;
      on_tri = y;
    }
  }
  for (int k = 0; k < 3; ++k) {
    const Vec3& a = tri[static_cast<size_t>(k)];
    const Vec3& b = tri[static_cast<size_t>((k + 1) % 3)];
    double s = 0.0, t = 0.0;
    const double d2 = segment_segment_dist2(p, q, a, b, s, t);
    if (d2 < best) {
      best = d2;
      at = s;
      on_tri = a + t * (b - a);
    }
  }
  return best;
}

/// The squared distance from p to a triangle; a degenerate triangle (no area) by its edges.
inline double point_triangle_dist2(const Triangle& t, const Vec3& p) {
  const double d2 = (nearest_on_triangle(t, p) - p).squaredNorm();
  if (std::isfinite(d2)) return d2;
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    double s = 0.0, u = 0.0;
    best = std::min(best, segment_segment_dist2(p, p, t[static_cast<size_t>(k)],
                                                t[static_cast<size_t>((k + 1) % 3)], s, u));
  }
  return best;
}

/// The distance from a triangle to the solid ball of radius r centred on the origin.
inline double triangle_ball_distance(const Triangle& t, double r) {
  return std::max(std::sqrt(point_triangle_dist2(t, Vec3::Zero())) - r, 0.0);
}

/// The distance from a triangle to the solid box of half extents `half` centred on the origin
/// (vertices in the box's frame); 0 when they meet. The nearest point of the triangle lies in the
/// region of a face, an edge or a corner of the box, or inside it: the triangle's vertices'
/// distances cover the faces', the segment distances to the edges the triangle's bounding box
/// reaches cover theirs (and their corners'), the corners' distances to the triangle the corners
/// it reaches; an intersection is told by separating axes.
inline double triangle_box_distance(const Triangle& t, const Vec3& half) {
  double best = std::numeric_limits<double>::infinity();
  Vec3 lo = t[0], hi = t[0];
  for (const auto& v : t) {
    best = std::min(best, (v.cwiseAbs() - half).cwiseMax(0.0).squaredNorm());
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  if (best == 0.0) return 0.0;
  // Which side of each axis the triangle reaches past the box's faces, and whether it overlaps
  // the box's slab there.
  bool plus[3], minus[3], within[3];
  bool overlap = true;
  for (int i = 0; i < 3; ++i) {
    plus[i] = hi[i] >= half[i];
    minus[i] = lo[i] <= -half[i];
    within[i] = lo[i] <= half[i] && hi[i] >= -half[i];
    overlap = overlap && within[i];
  }
  if (overlap && triangle_meets_box(t, half)) return 0.0;
  unsigned corners_done = 0;
  auto corner = [&](int sx, int sy, int sz) {
    const unsigned bit = 1u << ((sx > 0) + 2 * (sy > 0) + 4 * (sz > 0));
    if (corners_done & bit) return;
    corners_done |= bit;
    const Vec3 c(sx * half.x(), sy * half.y(), sz * half.z());
    best = std::min(best, point_triangle_dist2(t, c));
  };
  // The edges along axis i at the signs (sj, sk) of the other two axes.
  for (int i = 0; i < 3; ++i) {
    if (!within[i]) continue;
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    for (int sj = -1; sj <= 1; sj += 2) {
      if (!(sj > 0 ? plus[j] : minus[j])) continue;
      for (int sk = -1; sk <= 1; sk += 2) {
        if (!(sk > 0 ? plus[k] : minus[k])) continue;
        Vec3 a, b;
        a[i] = -half[i];
        b[i] = half[i];
        a[j] = b[j] = sj * half[j];
        a[k] = b[k] = sk * half[k];
        for (int e = 0; e < 3; ++e) {
          double s = 0.0, u = 0.0;
          best = std::min(best, segment_segment_dist2(a, b, t[static_cast<size_t>(e)],
                                                      t[static_cast<size_t>((e + 1) % 3)], s, u));
        }
        int sa[3], sb[3];
        sa[i] = -1;
        sb[i] = 1;
        sa[j] = sb[j] = sj;
        sa[k] = sb[k] = sk;
        corner(sa[0], sa[1], sa[2]);
        corner(sb[0], sb[1], sb[2]);
      }
    }
  }
  // The corners' own regions.
  for (int sx = -1; sx <= 1; sx += 2) {
    if (!(sx > 0 ? plus[0] : minus[0])) continue;
    for (int sy = -1; sy <= 1; sy += 2) {
      if (!(sy > 0 ? plus[1] : minus[1])) continue;
      for (int sz = -1; sz <= 1; sz += 2)
        if (sz > 0 ? plus[2] : minus[2]) corner(sx, sy, sz);
    }
  }
  return std::sqrt(best);
}

/// The point of the solid cylinder of radius r about the z axis from −hz to hz nearest to p.
inline Vec3 nearest_on_cylinder(const Vec3& p, double r, double hz) {
  const double rho = planar_norm(p.x(), p.y());
  const double k = rho > r ? r / rho : 1.0;
  return {k * p.x(), k * p.y(), std::clamp(p.z(), -hz, hz)};
}

/// A lower bound of the distance from a triangle to the solid cylinder of radius r about the z
/// axis from −hz to hz, within `tolerance` (relative) of the distance where `exact` is set, and
/// 0 only where they meet (or are within about 1e-9 m).
///
/// The cylinder is inside the capsule over its axis, whose distance is the cylinder's when the
/// capsule's nearest point lies on the cylinder's side. Elsewhere (near a cap or a rim): any
/// direction n gives the lower bound min_i n·v_i − h(n), v_i the triangle's vertices and
/// h(n) = hz·|n_z| + r·|n_xy| the cylinder's support, which is the distance for the direction
/// between the nearest points; alternating projections (nearest point of the triangle to the
/// cylinder's point, of the cylinder to the triangle's) approach that pair, and each of their
/// steps gives a direction to bound with and an upper bound to stop at.
inline double triangle_cylinder_distance(const Triangle& t, double r, double hz, bool& exact,
                                         double tolerance = 1e-3) {
  const Vec3 p(0.0, 0.0, -hz), q(0.0, 0.0, hz);
  double at = 0.0;
  Vec3 on_tri = Vec3::Zero();
  const double d = std::sqrt(segment_triangle_dist2(t, p, q, at, on_tri));
  const double z = -hz + 2.0 * hz * at;
  double lower = std::max(std::min({t[0].z(), t[1].z(), t[2].z()}) - hz,
                          -std::max({t[0].z(), t[1].z(), t[2].z()}) - hz);
  lower = std::max(lower, 0.0);
  if (d <= r) {
    // The triangle's nearest point to the axis is in the capsule: in the cylinder when within
    // the slab.
    if (std::abs(on_tri.z()) <= hz) {
      exact = true;
      return 0.0;
    }
  } else {
    // The capsule's nearest point, r from the axis point towards the triangle's.
    if (std::abs(z + r * (on_tri.z() - z) / d) <= hz) {
      exact = true;
      return d - r;
    }
    lower = std::max(lower, d - r);
  }
  Vec3 x = on_tri;
  double upper = std::numeric_limits<double>::infinity();
  exact = false;
  for (int it = 0; it < 24; ++it) {
    const Vec3 y = nearest_on_cylinder(x, r, hz);
    const Vec3 gap = x - y;
    const double len = gap.norm();
    upper = std::min(upper, len);
    if (len <= 1e-9) break;
    const Vec3 n = gap / len;
    const double support = hz * std::abs(n.z()) + r * planar_norm(n.x(), n.y());
    lower = std::max(lower, std::min({n.dot(t[0]), n.dot(t[1]), n.dot(t[2])}) - support);
    if (lower >= upper * (1.0 - tolerance)) {
      exact = true;
      break;
    }
    const Vec3 next = nearest_on_triangle(t, y);
    if (!next.allFinite()) break;
    x = next;
  }
  return lower;
}

}  // namespace armkit::collision_detail
