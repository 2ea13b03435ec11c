#pragma once
// Private: exact contact tests between a triangle and a solid box or ball, for the leaves of the
// sphere trees (the same answers as FCL's mesh-against-primitive tests: a mesh is its surface, a
// primitive is solid).

#include <algorithm>
#include <array>
#include <cmath>

#include "armkit/core/types.hpp"

namespace armkit::collision_detail {

using Triangle = std::array<Vec3, 3>;

/// Does a triangle meet the solid box of half extents `half` centred on the origin (its
/// vertices in the box's frame; touching counts)? Separating axes (Akenine-Möller 2001).
inline bool triangle_meets_box(const Triangle& t, const Vec3& half) {
  // The box's faces.
  for (int i = 0; i < 3; ++i) {
    const double lo = std::min({t[0][i], t[1][i], t[2][i]});
    const double hi = std::max({t[0][i], t[1][i], t[2][i]});
    if (lo > half[i] || hi < -half[i]) return false;
  }
  // The triangle's plane.
  const Vec3 e0 = t[1] - t[0], e1 = t[2] - t[1], e2 = t[0] - t[2];
  const Vec3 n = e0.cross(-e2);
  if (std::abs(n.dot(t[0])) > half.dot(n.cwiseAbs())) return false;
  // The box's edges crossed with the triangle's.
  const Vec3 edges[3] = {e0, e1, e2};
  for (const auto& e : edges)
    for (int i = 0; i < 3; ++i) {
      const Vec3 axis = Vec3::Unit(i).cross(e);
      const double p0 = axis.dot(t[0]), p1 = axis.dot(t[1]), p2 = axis.dot(t[2]);
      const double r = half.dot(axis.cwiseAbs());
      if (std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r) return false;
    }
  return true;
}

/// The point of a triangle nearest to p (Ericson, Real-Time Collision Detection, 5.1.5).
inline Vec3 nearest_on_triangle(const Triangle& t, const Vec3& p) {
  const Vec3 &a = t[0], &b = t[1], &c = t[2];
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

/// Does a triangle meet the solid ball of radius r centred on the origin?
inline bool triangle_meets_ball(const Triangle& t, double r) {
  return nearest_on_triangle(t, Vec3::Zero()).squaredNorm() <= r * r;
}

}  // namespace armkit::collision_detail
