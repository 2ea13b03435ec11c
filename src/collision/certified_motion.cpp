// Certified motion checks: conservative advancement over the exact geometry (see
// armkit/collision/certified_motion.hpp and docs/planning.md, "Certified motions").

#include "armkit/collision/certified_motion.hpp"

#include <fcl/fcl.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include "armkit/core/error.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "distance_primitives.hpp"
#include "scene_context.hpp"
#include "scene_data.hpp"

namespace armkit {

namespace {

using collision_detail::AncestorJoint;
using collision_detail::BodyPair;
using collision_detail::FclGeometry;
using collision_detail::SceneData;
using collision_detail::Sphere;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// FCL's distances are iterative (GJK) on primitives: a reported distance is taken this much
/// smaller (m).
constexpr double kDistanceSlack = 1e-6;
/// A pair the trees cannot rule out gets an exact distance only when its motion bound over the
/// stretch is at most this (m); a longer stretch is split first (docs/benchmark-log.md,
/// "Certified motions").
constexpr double kMaxDistanceGrowth = 0.02;
/// The trees are grown by at most this much (m): a stretch with more motion near something is
/// split first (a tree grown by much visits most of its nodes).
constexpr double kMaxTreeGrowth = 0.06;
/// Straight motions start in stretches over which the joints turn this much together (rad)
/// (docs/benchmark-log.md, "Supporting planes and halved first stretches").
constexpr double kStretchTurn = 0.7;
/// A straight stretch that `motion_free` does not clear, and that no proof has cut yet, is
/// halved (the halves go to `motion_free` again) while its joints turn more than this together
/// (rad); a shorter one goes to the certifier's proof (docs/benchmark-log.md, "Halved stretches
/// before proofs").
constexpr double kHalveTurn = 0.15;
/// A self pair's leaf balls' gap is used instead of the meshes' distance when it proves at least
/// this share of the stretch (docs/benchmark-log.md, "The certified check's measurement").
constexpr double kGapShare = 0.4;
/// A mesh's leaf balls are used instead of its triangles' distances to a primitive when they
/// prove at least this share of the stretch (docs/benchmark-log.md, "Leaf balls before
/// triangles").
constexpr double kLeafShare = 0.1;

/// The travel (m) of a prismatic joint's child origin from its place at q0, over the limits.
double prismatic_travel(const RobotModel& m, const Joint& j, const VecX& q0) {
  const int p = j.is_mimic() ? m.joint(j.mimic.master).position_index : j.position_index;
  const double mult = j.is_mimic() ? std::abs(j.mimic.multiplier) : 1.0;
  if (p < 0) return 0.0;
  const VecX lo = m.lower_limits(), hi = m.upper_limits();
  const double t = std::max(hi[p] - q0[p], q0[p] - lo[p]) * mult;
  return std::isfinite(t) ? std::max(t, 0.0) : kInf;
}

/// Per body and joint of its chain: the largest distance from the joint's axis to a point of the
/// body in any configuration (1 for a prismatic joint, whose points move as it does). From the
/// neutral configuration: the body's reach from its own joint (its trees), then along the chain
/// the distance from each axis to the next joint's origin and the fixed distances between them.
void update_radii(const SceneData& d, CollisionContext::Impl& c) {
  if (c.radii_scene == &d && c.radii_generation == d.generation) return;
  const RobotModel& m = *d.robot;
  TreeWorkspace ws(m);
  const VecX q0 = m.neutral_configuration();
  forward_kinematics(m, ws, q0);
  c.chain_radii.assign(d.bodies.size(), {});
  for (size_t b = 0; b < d.bodies.size(); ++b) {
    const auto& body = d.bodies[b];
    auto& R = c.chain_radii[b];
    R.assign(body.chain.size(), 0.0);
    if (body.geoms.empty()) continue;
    const Pose& X_WB = ws.X_RL[static_cast<size_t>(body.ref_link)];
    double reach = 0.0;  // from the previous joint's origin to the farthest point of the body
    Vec3 o_prev = Vec3::Zero();
    double slack = 0.0;  // the previous joint's travel, when prismatic
    for (size_t k = 0; k < body.chain.size(); ++k) {
      const Joint& j = m.joint(body.chain[k].joint);
      const Pose& X = ws.X_RL[static_cast<size_t>(j.child_link)];
      const Vec3 o = X.translation(), w = X.linear() * j.axis;
      double from_axis = 0.0;
      if (k == 0) {
        // The tree's nodes kCut levels down hold all of it (a few dozen balls a geometry).
        constexpr int kCut = 5;
        for (int g : body.geoms) {
          const auto& nodes = d.geoms[static_cast<size_t>(g)].nodes;
          std::pair<int, int> stack[64];
          int top = 0;
          stack[top++] = {0, 0};
          while (top > 0) {
            const auto [i, depth] = stack[--top];
            const auto& n = nodes[static_cast<size_t>(i)];
            if (n.left >= 0 && depth < kCut) {
              stack[top++] = {n.left, depth + 1};
              stack[top++] = {n.right, depth + 1};
              continue;
            }
            const Vec3 p = X_WB * n.s.c - o;
            reach = std::max(reach, p.norm() + n.s.r);
            from_axis = std::max(from_axis, w.cross(p).norm() + n.s.r);
          }
        }
      } else {
        from_axis = w.cross(o_prev - o).norm() + slack + reach;
        reach += (o_prev - o).norm() + slack;
      }
      R[k] = j.type == JointType::kPrismatic ? 1.0 : from_axis;
      slack = j.type == JointType::kPrismatic ? prismatic_travel(m, j, q0) : 0.0;
      o_prev = o;
    }
  }
  c.radii_scene = &d;
  c.radii_generation = d.generation;
}

double chain_rate(const std::vector<double>& R, const AncestorJoint& a, size_t k,
                  const VecX& rate) {
  const double r = rate[a.position] * a.multiplier;
  return r == 0.0 ? 0.0 : r * R[k];
}

/// FCL's distance (OBBRSS trees) may stop early: a pair of bounding volumes at c from each other
/// is passed over when c >= d − kAbsErr and c·(1 + kRelErr) >= d, d the best so far, so the true
/// distance is at least max(d − kAbsErr, d / (1 + kRelErr)).
constexpr double kAbsErr = 1e-3, kRelErr = 0.03;

/// A lower bound of the exact distance between two geometries (0 when they touch); `a_mesh`,
/// `b_mesh`: which are meshes. FCL's distance does not see into a primitive from inside: a
/// contact test first where there is one.
double fcl_distance(const FclGeometry& a, const Pose& Xa, bool a_mesh, const FclGeometry& b,
                    const Pose& Xb, bool b_mesh) {
  if (!a_mesh || !b_mesh) {
    fcl::CollisionRequestd creq;
    fcl::CollisionResultd cres;
    if (fcl::collide(a.collide.get(), Xa, b.collide.get(), Xb, creq, cres) > 0) return 0.0;
  }
  fcl::DistanceRequestd req;
  const bool tree = a_mesh || b_mesh;  // a tree traversal, which may stop early
  if (tree) {
    req.rel_err = kRelErr;
    req.abs_err = kAbsErr;
  }
  req.gjk_solver_type = fcl::GST_INDEP;
  fcl::DistanceResultd res;
  const double dist = fcl::distance(a.distance.get(), Xa, b.distance.get(), Xb, req, res);
  const double bound =
      tree ? std::max(dist - kAbsErr, dist / (1.0 + kRelErr)) : dist * (1.0 - 1e-4);
  return std::max(bound - kDistanceSlack, 0.0);
}

/// A lower bound of the distance from a triangle (in the shape's frame, less its offset) to a
/// scene primitive, 0 when they meet: boxes and balls in closed form, cylinders by their capsule
/// or a separating direction (distance_primitives.hpp).
double triangle_distance(const collision_detail::SceneShape& shape, const Vec3& a, const Vec3& b,
                         const Vec3& c) {
  using Kind = collision_detail::SceneShape::Kind;
  const collision_detail::Triangle t{a, b, c};
  double d = 0.0;
  switch (shape.kind) {
    case Kind::kBox:
      d = collision_detail::triangle_box_distance(t, shape.exact_half);
      break;
    case Kind::kSphere:
      d = collision_detail::triangle_ball_distance(t, shape.exact_half.x());
      break;
    case Kind::kCylinder: {
      bool exact = false;
      d = collision_detail::triangle_cylinder_distance(t, shape.exact_half.x(),
                                                       shape.exact_half.z(), exact);
      break;
    }
  }
  return std::max(d - kDistanceSlack, 0.0);
}

/// A lower bound of the distance from a point (in the shape's frame) to a scene primitive: to
/// its analytic bound, 0 inside.
double box_distance(const collision_detail::SceneShape& s, const Vec3& p_shape) {
  const Vec3 p = p_shape - s.offset;
  switch (s.kind) {
    case collision_detail::SceneShape::Kind::kBox:
      return (p.cwiseAbs() - s.half).cwiseMax(0.0).norm();
    case collision_detail::SceneShape::Kind::kCylinder:
      return collision_detail::planar_norm(
          std::max(collision_detail::planar_norm(p.x(), p.y()) - s.half.x(), 0.0),
          std::max(std::abs(p.z()) - s.half.z(), 0.0));
    case collision_detail::SceneShape::Kind::kSphere:
      return std::max(p.norm() - s.half.x(), 0.0);
  }
  return 0.0;
}

/// The unit normal of the supporting plane of a scene primitive's analytic bound (in the shape's
/// frame) nearest a point outside it: from the bound's nearest point to the point. False inside.
bool support_normal(const collision_detail::SceneShape& s, const Vec3& p_shape, Vec3& n) {
  const Vec3 p = p_shape - s.offset;
  Vec3 nearest = p;
  switch (s.kind) {
    case collision_detail::SceneShape::Kind::kBox:
      nearest = p.cwiseMax(-s.half).cwiseMin(s.half);
      break;
    case collision_detail::SceneShape::Kind::kCylinder: {
      const double rho = collision_detail::planar_norm(p.x(), p.y());
      const double k = rho > s.half.x() ? s.half.x() / rho : 1.0;
      nearest = Vec3(p.x() * k, p.y() * k, std::clamp(p.z(), -s.half.z(), s.half.z()));
      break;
    }
    case collision_detail::SceneShape::Kind::kSphere: {
      const double r = p.norm();
      nearest = r > s.half.x() ? Vec3(p * (s.half.x() / r)) : p;
      break;
    }
  }
  const Vec3 d = p - nearest;
  const double len = d.norm();
  if (!(len > 0.0)) return false;
  n = d / len;
  return true;
}

/// A lower bound of the distance between two robot geometries (their sphere trees, centres in
/// their bodies' frames; X_ab the pose of b's body in a's), at most `enough`: the smallest gap
/// between a leaf ball of one and a leaf ball of the other (each leaf's ball holds its
/// triangles), found by descending the pairs of balls nearer than the smallest gap so far. It
/// stops at `floor` or below (the caller then measures the meshes).
double tree_gap(const collision_detail::RobotGeom& ga, const collision_detail::RobotGeom& gb,
                const Pose& X_ab, double enough, double floor) {
  constexpr int kStack = 128;
  std::pair<int, int> stack[kStack];
  int top = 0;
  stack[top++] = {0, 0};
  double best = enough;
  while (top > 0) {
    const auto [i, j] = stack[--top];
    const auto& na = ga.nodes[static_cast<size_t>(i)];
    const auto& nb = gb.nodes[static_cast<size_t>(j)];
    const double gap = (na.s.c - X_ab * nb.s.c).norm() - na.s.r - nb.s.r;
    if (gap >= best) continue;
    const bool leaf_a = na.left < 0, leaf_b = nb.left < 0;
    // Two leaves, or no room to descend: the gap of these balls bounds what they hold.
    if ((leaf_a && leaf_b) || top + 2 > kStack) {
      best = gap;
      if (best <= floor) return best;
      continue;
    }
    if (!leaf_a && (leaf_b || na.s.r >= nb.s.r)) {
      stack[top++] = {na.right, j};
      stack[top++] = {na.left, j};
    } else {
      stack[top++] = {i, nb.right};
      stack[top++] = {i, nb.left};
    }
  }
  return best;
}

/// One stretch's proof at its centre: `proven` is the half width (in the motion's parameter)
/// around the centre over which every pair is proven; `contact` a centre closer than the padding.
struct StretchProof {
  double proven = kInf;
  bool contact = false;
  bool split = false;   // a pair needs a shorter stretch before its distance is worth measuring
  double shrink = 2.0;  // with `split`: by how much the stretch is to be shortened (at least)
};

/// Which bodies (against the scene) and which body pairs a stretch still has to prove: those
/// its parent stretch's grown trees did not clear (a sub-stretch moves within its parent's
/// motion, so what was cleared over the parent stays cleared). Bodies past 64 and pairs past
/// 256 are always proven.
struct OpenPairs {
  static constexpr size_t kPairWords = 4;
  std::uint64_t bodies = ~0ull;
  std::array<std::uint64_t, kPairWords> pairs{~0ull, ~0ull, ~0ull, ~0ull};
  /// The stretch is a piece of one a proof cut (its parent was proven in part, or asked for
  /// pieces): it goes to the proof when `motion_free` does not clear it, not halved.
  bool cut = false;
  [[nodiscard]] bool body(size_t b) const { return b >= 64 || (bodies >> b & 1u) != 0; }
  [[nodiscard]] bool pair(size_t k) const {
    return k >= 64 * kPairWords || (pairs[k / 64] >> (k % 64) & 1u) != 0;
  }
  void clear_body(size_t b) {
    if (b < 64) bodies &= ~(1ull << b);
  }
  void clear_pair(size_t k) {
    if (k < 64 * kPairWords) pairs[k / 64] &= ~(1ull << (k % 64));
  }
};

class Certifier {
 public:
  Certifier(const CollisionScene& scene, CollisionContext::Impl& c, double pad,
            MotionCertificate& out)
      : scene_(scene), d_(scene.data()), c_(c), pad_(pad), out_(out) {
    // Slots: the self pairs (geometry pairs, body pair by body pair), then each robot geometry
    // against each scene shape. None is remembered yet in this motion.
    self_offsets_.resize(d_.body_pairs.size() + 1);
    self_offsets_[0] = 0;
    for (size_t k = 0; k < d_.body_pairs.size(); ++k)
      self_offsets_[k + 1] = self_offsets_[k] + d_.body_pairs[k].pairs.size();
    shape_offsets_.resize(d_.objects.size() + 1);
    shape_offsets_[0] = 0;
    for (size_t o = 0; o < d_.objects.size(); ++o)
      shape_offsets_[o + 1] = shape_offsets_[o] + d_.objects[o].shapes.size();
    memo_.start(self_offsets_.back() + d_.geoms.size() * shape_offsets_.back(),
                static_cast<size_t>(scene.model().num_positions()));
  }

  /// Proves the stretch of half width h around the configuration c_.cert_q, the joints moving at
  /// most at c_.cert_rate; for a straight motion (`straight`, direction c_.cert_dir per unit of
  /// the parameter) also with the velocity bound of `motion_free`.
  /// Only the bodies and pairs `open` names are proven; those the grown trees clear are taken
  /// out of it.
  StretchProof prove(double h, bool straight, OpenPairs& open) {
    StretchProof p;
    collision_detail::prepare(scene_.model(), d_, c_, c_.cert_q);
    const size_t nb = d_.bodies.size();
    c_.cert_kappa.assign(nb, 0.0);
    for (size_t b = 0; b < nb; ++b) {
      const auto& chain = d_.bodies[b].chain;
      for (size_t k = 0; k < chain.size(); ++k)
        c_.cert_kappa[b] += chain_rate(c_.chain_radii[b], chain[k], k, c_.cert_rate);
    }
    tight_ = straight && straight_axes(h);
    if (tight_) {
      c_.cert_motion.resize(nb);
      c_.cert_turn.resize(nb);
      c_.X_BW.resize(nb);
      for (size_t b = 0; b < nb; ++b) {
        const auto& body = d_.bodies[b];
        const Pose& X = c_.X_WB[b];
        c_.X_BW[b] = X.inverse(Eigen::Isometry);
        collision_detail::ChainMotion world;
        for (const auto& a : body.chain) add(world, a.joint);
        world.finish();
        world.cap_for(c_.body_c[b], body.bound.r);
        c_.cert_motion[b] = world.in_frame(c_.X_BW[b], X.translation());
        c_.cert_turn[b] = world.S;
      }
    }
    for (size_t b = nb; b-- > 0;) {
      if (!open.body(b)) continue;
      touched_ = false;
      const bool ok = scene_pairs(b, h, p);
      if (!touched_) open.clear_body(b);
      if (!ok) return p;
    }
    for (size_t k = 0; k < d_.body_pairs.size(); ++k) {
      if (!open.pair(k)) continue;
      touched_ = false;
      const bool ok = self_pairs(k, h, p);
      if (!touched_) open.clear_pair(k);
      if (!ok) return p;
    }
    return p;
  }

 private:
  /// Each joint's signed half change over the stretch and its axis at the centre (world), as
  /// `motion_free` takes them; false when a prismatic joint moves (the velocity bound is for
  /// turning joints).
  bool straight_axes(double h) {
    return collision_detail::set_joint_motion(scene_.model(), c_,
                                              [&](int p) { return h * c_.cert_dir[p]; });
  }
  /// How many times 2 cells of the pair's finest grid level the stretch's box of joint values
  /// spans, on its widest side (0 without a grid).
  double wider_than_grid(const BodyPair& bp, size_t k) const {
    const auto* grid = bp.grids[k].get();
    if (!grid) return 0.0;
    const double cell = grid->levels.back().cell;
    double wide = 0.0;
    for (int u = 0; u < grid->dims; ++u) {
      const int pos = grid->position[static_cast<size_t>(u)];
      wide = std::max(wide, (c_.cert_hi[pos] - c_.cert_lo[pos]) / (2.0 * cell));
    }
    return wide;
  }
  void add(collision_detail::ChainMotion& m, int joint) const {
    const auto u = static_cast<size_t>(joint);
    if (c_.joint_delta[u] != 0.0) m.add(c_.joint_w[u], c_.joint_o[u], c_.joint_delta[u]);
  }

  /// Takes a pair's exact distance into the proof; false when the stretch is settled (contact).
  bool measured(double dist, double kappa, StretchProof& p) {
    ++out_.distance_queries;
    ++c_.distances;
    out_.min_distance = std::min(out_.min_distance, dist);
    if (dist <= pad_) {
      p.contact = true;
      return false;
    }
    if (kappa > 0.0) p.proven = std::min(p.proven, (dist - pad_) / kappa * (1.0 - 1e-9));
    return true;
  }

  /// A pair the trees did not rule out: false when the proof of this stretch ends here.
  bool unresolved(double growth, StretchProof& p, double cap = kMaxDistanceGrowth) {
    if (growth <= cap) return true;
    p.split = true;
    p.shrink = std::max(p.shrink, growth / cap);
    return false;
  }

  /// A body's motion over a straight stretch in its own frame (the velocity bound), for the
  /// supporting-plane bound of `leaves_apart`; `rotation` turns the body's frame into the
  /// shape's.
  struct PlaneMotion {
    const collision_detail::ChainMotion::InFrame* m = nullptr;
    double turn = 0.0;
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    /// How far any point of the ball s moves along the unit `normal` (shape frame) over the
    /// half width: the centre's first-order motion along it, the ball's turn and the
    /// second-order term.
    [[nodiscard]] double along(const Sphere& s, const Vec3& normal) const {
      return collision_detail::motion_along(*m, turn, rotation, s.c, s.r, normal);
    }
  };
  /// Per leaf within reach of `leaves_apart`: its ball's gap to the primitive, its points'
  /// largest motion, and their largest motion along the supporting plane's normal (∞ without a
  /// plane).
  struct LeafBound {
    double gap, motion, along;
  };
  /// The half width (in units of the stretch's half width) over which every leaf in `bounds`
  /// keeps more than the padding from the primitive, each leaf at least `floor` from it: a leaf
  /// moves toward the primitive by at most its motion (the distance) or its motion along the
  /// normal (the supporting plane: the primitive lies on the far side of the plane through
  /// the bound's point nearest the ball's centre, normal to the line between them).
  [[nodiscard]] double leaf_share(const std::vector<LeafBound>& bounds, double floor,
                                  bool planes = true) const {
    double share = kInf;
    for (const auto& l : bounds) {
      const double gap = std::max(l.gap, floor) - pad_;
      if (!(gap > 0.0)) return 0.0;
      double best = l.motion > 0.0 ? gap / l.motion : kInf;
      if (planes && l.gap > pad_ && l.along < kInf)
        best = std::max(best, l.along > 0.0 ? (l.gap - pad_) / l.along : kInf);
      share = std::min(share, best);
    }
    return share * (1.0 - 1e-9);
  }

  /// A mesh against a scene primitive: the leaves of the mesh's tree that the primitive grown by
  /// the padding and the leaf's motion bound touches, nearest first (by their balls), get the
  /// exact distances of their triangles until a leaf's ball is farther than the nearest triangle
  /// found; each leaf is proven over its distance less its point motion, or (straight
  /// stretches) its ball's gap less its motion along the supporting plane's normal. False when
  /// the stretch is settled.
  template <class Grow, class PointGrow>
  bool leaves_apart(const collision_detail::RobotGeom& g, const Pose& X_SB,
                    const collision_detail::SceneShape& shape, double h, const Grow& grow,
                    const PointGrow& point_grow, const PlaneMotion* plane, StretchProof& p,
                    bool& cleared, double& lower_bound) {
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    auto& near = c_.cert_leaves;
    near.clear();
    thread_local std::vector<LeafBound> bounds;
    bounds.clear();
    double motion = 0.0;    // the largest point motion of the leaves within reach
    double outside = kInf;  // a lower bound of the distance of the nodes passed over
    while (top > 0) {
      const int id = stack[--top];
      const auto& n = g.nodes[static_cast<size_t>(id)];
      const Vec3 centre = X_SB * n.s.c;
      if (!collision_detail::sphere_touches_shape_local(shape, centre, n.s.r + pad_ + grow(n.s))) {
        outside = std::min(outside, box_distance(shape, centre) - n.s.r);
        continue;
      }
      // A node within reach whose ball the supporting plane keeps clear over the whole stretch
      // (its points move toward the plane by less than its gap beyond the padding) is not
      // descended: its triangles stay clear, and its leaves and triangles are not read.
      const double gap = box_distance(shape, centre) - n.s.r;
      Vec3 normal;
      const double along = plane && gap > pad_ && support_normal(shape, centre, normal)
                               ? plane->along(n.s, normal)
                               : kInf;
      if (along < (gap - pad_) * (1.0 - 1e-9)) {
        outside = std::min(outside, gap);
        continue;
      }
      if (n.left >= 0) {
        stack[top++] = n.right;
        stack[top++] = n.left;
        continue;
      }
      near.emplace_back(gap, id);
      const double pm = point_grow(n.s);
      motion = std::max(motion, pm);
      bounds.push_back({gap, pm, along < kInf ? std::min(pm, along) : kInf});
    }
    cleared = near.empty();
    if (cleared) {
      lower_bound = outside;
      return true;
    }
    if (!unresolved(motion, p)) return false;
    // The leaf balls alone first: every point of a leaf's triangles lies in its ball, at least
    // its gap from the primitive at the centre (the leaves out of reach stay clear over the
    // whole stretch). Taken when that proves at least kLeafShare of the stretch; the pieces it
    // leaves cost less than the triangles' distances.
    double ball_gap = kInf;
    for (const auto& leaf : near) ball_gap = std::min(ball_gap, leaf.first);
    if (motion > 0.0) {
      const double share = leaf_share(bounds, -kInf);
      if (share >= kLeafShare) {
        ++out_.ball_proofs;
        if (leaf_share(bounds, -kInf, false) < kLeafShare) ++out_.plane_proofs;
        lower_bound = std::min(ball_gap, outside);
        p.proven = std::min(p.proven, h * share);
        return true;
      }
    }
    ++out_.distance_queries;
    ++c_.distances;
    // Nearest first from a heap: the search mostly stops after a few of them (a surface along
    // a face has thousands within reach, which a sort would order to no use).
    const auto farther = [](const std::pair<double, int>& x, const std::pair<double, int>& y) {
      return x > y;
    };
    std::make_heap(near.begin(), near.end(), farther);
    const Pose X_SG = X_SB * g.X_BG;
    // The leaves not visited are at least `rest` away: past the nearest triangle found, or
    // past the padding and the motion, which proves the whole stretch. A triangle whose ball
    // (about its centroid) is as far is not measured either: it counts with the ball's
    // distance (`skipped`).
    double best = std::numeric_limits<double>::infinity();
    double rest = std::numeric_limits<double>::infinity();
    double skipped = std::numeric_limits<double>::infinity();
    for (auto end = near.end(); end != near.begin(); --end) {
      std::pop_heap(near.begin(), end, farther);
      const auto [lower, id] = *(end - 1);
      if (lower >= std::min(best, pad_ + motion)) {
        rest = lower;
        break;
      }
      const auto& n = g.nodes[static_cast<size_t>(id)];
      for (int v = n.first; v < n.first + n.count; ++v) {
        const auto& tv = (*g.triangles)[static_cast<size_t>(v)];
        const Vec3 a = X_SG * tv[0], b = X_SG * tv[1], c = X_SG * tv[2];
        const Vec3 centre = (a + b + c) / 3.0;
        const double ball = std::sqrt(std::max(
            {(a - centre).squaredNorm(), (b - centre).squaredNorm(), (c - centre).squaredNorm()}));
        const double far = box_distance(shape, centre) - ball;
        if (far >= std::min(best, pad_ + motion)) {
          skipped = std::min(skipped, far);
          continue;
        }
        best = std::min(
            best, triangle_distance(shape, a - shape.offset, b - shape.offset, c - shape.offset));
      }
    }
    out_.min_distance = std::min(out_.min_distance, best);
    if (best <= pad_) {
      p.contact = true;
      return false;
    }
    // Every leaf within reach is at least `dist` away (and at least its ball's gap).
    const double dist = std::min({best, rest, skipped});
    lower_bound = std::min(dist, outside);
    if (motion > 0.0) p.proven = std::min(p.proven, h * leaf_share(bounds, dist));
    return true;
  }

  bool scene_pairs(size_t b, double h, StretchProof& p) {
    const auto& body = d_.bodies[b];
    if (body.geoms.empty()) return true;
    const double chain_growth = c_.cert_kappa[b] * h;
    const auto* m = tight_ ? &c_.cert_motion[b] : nullptr;
    // A ball moves as its centre does (the trees' tests); a point of it up to the turn times
    // the radius more (the measured distances).
    auto growth_of = [&](const Sphere& n) {
      return m ? std::min(chain_growth, m->of(n)) : chain_growth;
    };
    const double turn = m ? c_.cert_turn[b] : 0.0;
    auto point_growth = [&](const Sphere& n) {
      return m ? std::min(chain_growth, m->of(n) + turn * n.r) : chain_growth;
    };
    const double body_growth = growth_of(body.bound);
    PlaneMotion plane;
    const Pose& X = c_.X_WB[b];
    const Vec3& cb = c_.body_c[b];
    const double rb = body.bound.r + pad_ + body_growth;
    for (const int o : body.objects) {
      const auto uo = static_cast<size_t>(o);
      const Sphere& bound = d_.object_bounds[uo];
      if (!collision_detail::spheres_overlap(cb, rb, bound.c, bound.r)) continue;
      const auto& obj = d_.objects[uo];
      const auto& gs = body.object_geoms[uo];
      for (size_t si = 0; si < obj.shapes.size(); ++si) {
        const auto& shape = obj.shapes[si];
        if (!collision_detail::sphere_touches_shape(shape, cb, rb)) continue;
        const Pose X_SB = shape.X_SW * X;
        if (m) plane = {m, turn, X_SB.linear()};
        for (int g : gs) {
          const auto& geom = d_.geoms[static_cast<size_t>(g)];
          const double growth = growth_of(geom.bound);
          if (!collision_detail::sphere_touches_shape_local(shape, X_SB * geom.bound.c,
                                                            geom.bound.r + pad_ + growth))
            continue;
          const size_t slot = shape_slot(static_cast<size_t>(g), uo, si);
          if (remembered_clear(slot, [&](const double* qm) { return body_reach(b, qm); })) continue;
          const bool touched_before = touched_;
          touched_ = true;  // cleared below, or not
          if (!unresolved(growth, p, kMaxTreeGrowth)) return false;
          // A mesh against a primitive: the triangles of the leaves within reach. Its descent
          // clears the pair as the grown tree's test would (the same test of each node).
          const bool leaves = geom.triangles && shape.primitive;
          if (!leaves || growth > kMaxDistanceGrowth) {
            if (!collision_detail::grown_tree_touches_shape_rel(geom, X_SB, shape, pad_,
                                                                growth_of)) {
              touched_ = touched_before;
              continue;
            }
            if (!unresolved(growth, p)) return false;
          }
          if (leaves) {
            bool cleared = false;
            double lower_bound = -kInf;
            const bool ok = leaves_apart(geom, X_SB, shape, h, growth_of, point_growth,
                                         m ? &plane : nullptr, p, cleared, lower_bound);
            if (lower_bound > -kInf) remember(slot, lower_bound);
            if (!ok) return false;
            if (cleared) touched_ = touched_before;
            continue;
          }
          const double dist =
              fcl_distance(geom.geom, collision_detail::geom_pose(d_, c_, g), geom.triangles,
                           shape.geom, shape.X_WS, !shape.primitive);
          remember(slot, dist);
          if (!measured(dist, point_growth(geom.bound) / h, p)) return false;
        }
      }
    }
    return true;
  }

  bool self_pairs(size_t bpi, double h, StretchProof& p) {
    const BodyPair& bp = d_.body_pairs[bpi];
    const auto ia = static_cast<size_t>(bp.a), ib = static_cast<size_t>(bp.b);
    double kappa = 0.0;  // the two bodies against each other: the joints above one of them
    collision_detail::ChainMotion side[2];
    for (const auto& [s, e] : bp.joints) {
      const size_t body = s == 0 ? ia : ib;
      const auto k = static_cast<size_t>(e);
      const auto& a = d_.bodies[body].chain[k];
      kappa += chain_rate(c_.chain_radii[body], a, k, c_.cert_rate);
      if (tight_) add(side[s], a.joint);
    }
    const double chain_growth = kappa * h;
    const auto& ba = d_.bodies[ia];
    const auto& bb = d_.bodies[ib];
    const Pose& Xa = c_.X_WB[ia];
    const Pose& Xb = c_.X_WB[ib];
    if (!collision_detail::spheres_overlap(c_.body_c[ia], ba.bound.r + pad_ + chain_growth,
                                           c_.body_c[ib], bb.bound.r))
      return true;
    auto ma = collision_detail::ChainMotion{}.in_frame(Pose::Identity(), Vec3::Zero());
    auto mb = ma;
    if (tight_) {
      side[0].finish();
      side[1].finish();
      side[0].cap_for(c_.body_c[ia], ba.bound.r);
      side[1].cap_for(c_.body_c[ib], bb.bound.r);
      ma = side[0].in_frame(c_.X_BW[ia], Xa.translation());
      mb = side[1].in_frame(c_.X_BW[ib], Xb.translation());
    }
    auto growth_of = [&](const Sphere& sa, const Sphere& sb) {
      return tight_ ? std::min(chain_growth, ma.of(sa) + mb.of(sb)) : chain_growth;
    };
    auto point_growth = [&](const Sphere& sa, const Sphere& sb) {
      return tight_ ? std::min(chain_growth,
                               ma.of(sa) + side[0].S * sa.r + mb.of(sb) + side[1].S * sb.r)
                    : chain_growth;
    };
    const Pose X_ab = Xa.inverse(Eigen::Isometry) * Xb;
    // The grids' cells are proven at the scene's padding.
    const bool grids = pad_ <= d_.padding;
    for (size_t k = 0; k < bp.pairs.size(); ++k) {
      const auto [i, j] = bp.pairs[k];
      const bool swap = d_.geoms[static_cast<size_t>(i)].body != bp.a;
      const int gi = swap ? j : i, gj = swap ? i : j;
      const auto& ga = d_.geoms[static_cast<size_t>(gi)];
      const auto& gb = d_.geoms[static_cast<size_t>(gj)];
      const double growth = growth_of(ga.bound, gb.bound);
      if (!collision_detail::spheres_overlap(ga.bound.c, ga.bound.r + pad_ + growth,
                                             X_ab * gb.bound.c, gb.bound.r))
        continue;
      if (grids && collision_detail::grid_range_free(d_, c_, bp, k, c_.cert_lo, c_.cert_hi))
        continue;
      const size_t slot = self_slot(bpi, k);
      if (remembered_clear(slot, [&](const double* qm) { return pair_reach(bp, qm); })) continue;
      const bool touched_before = touched_;
      touched_ = true;  // cleared below, or not
      // A pair with a grid (two big links always near each other, a UR5's base and upper arm):
      // a stretch wider than a few of its finest cells is split, which the grid proves, before
      // any distance between the two meshes is measured.
      if (grids) {
        if (const double wide = wider_than_grid(bp, k); wide > 1.0) {
          p.split = true;
          p.shrink = std::max(p.shrink, wide);
          return false;
        }
      }
      if (!unresolved(growth, p, kMaxTreeGrowth)) return false;
      if (!collision_detail::grown_trees_touch(ga, gb, X_ab, pad_, growth_of)) {
        touched_ = touched_before;
        continue;
      }
      if (!unresolved(growth, p)) return false;
      // The leaf balls' gap first: when it proves 40 % of the stretch or more, the pieces it
      // leaves cost less than a mesh-to-mesh distance (a few hundred µs).
      const double need = point_growth(ga.bound, gb.bound);
      if (const double gap = tree_gap(ga, gb, X_ab, pad_ + need, pad_ + kGapShare * need);
          gap > pad_ + kGapShare * need) {
        remember(slot, gap);
        p.proven = std::min(p.proven, h * (gap - pad_) / need * (1.0 - 1e-9));
        continue;
      }
      const double dist =
          fcl_distance(ga.geom, collision_detail::geom_pose(d_, c_, gi), ga.triangles, gb.geom,
                       collision_detail::geom_pose(d_, c_, gj), gb.triangles);
      remember(slot, dist);
      if (!measured(dist, point_growth(ga.bound, gb.bound) / h, p)) return false;
    }
    return true;
  }

  /// The last exact distance measured in this motion for each self pair and each robot
  /// geometry against each scene shape, with the configuration it was measured at. A slot is
  /// valid when its stamp is this motion's (no clearing between motions).
  struct Memo {
    std::uint64_t now = 0;
    size_t n = 0;
    std::vector<std::uint64_t> stamp;
    std::vector<double> dist, q;
    void start(size_t slots, size_t positions) {
      ++now;
      if (stamp.size() < slots || n != positions) {
        stamp.assign(slots, 0);
        dist.resize(slots);
        q.resize(slots * positions);
      }
      n = positions;
    }
  };
  [[nodiscard]] size_t self_slot(size_t bpi, size_t k) const { return self_offsets_[bpi] + k; }
  [[nodiscard]] size_t shape_slot(size_t g, size_t o, size_t s) const {
    return self_offsets_.back() + g * shape_offsets_.back() + shape_offsets_[o] + s;
  }
  /// The largest change of the configuration entry `pos` from the remembered `qm` to the
  /// stretch's box [cert_lo, cert_hi].
  [[nodiscard]] double box_change(const double* qm, int pos) const {
    const auto i = static_cast<Eigen::Index>(pos);
    return std::max(std::abs(c_.cert_hi[i] - qm[pos]), std::abs(c_.cert_lo[i] - qm[pos]));
  }
  /// Does the distance remembered in `slot` prove its pair over the whole box [cert_lo,
  /// cert_hi]? Along the straight joint-space line from the remembered configuration to any
  /// configuration of the box, a point of a body moves (against the scene, or against the other
  /// body) by at most Σ_i |Δq_i|·R_i (`reach`; the radii hold in every configuration), so the
  /// distance stays above the padding while that is below the remembered distance less it.
  template <class Reach>
  [[nodiscard]] bool remembered_clear(size_t slot, const Reach& reach) const {
    if (memo_.stamp[slot] != memo_.now || !(memo_.dist[slot] > pad_)) return false;
    const double* qm = &memo_.q[slot * memo_.n];
    return reach(qm) * (1.0 + 1e-9) < memo_.dist[slot] - pad_;
  }
  /// Σ_i |Δq_i|·R_i over the joints that move the two bodies of a body pair against each other.
  [[nodiscard]] double pair_reach(const BodyPair& bp, const double* qm) const {
    double reach = 0.0;
    for (const auto& [side, e] : bp.joints) {
      const auto body = static_cast<size_t>(side == 0 ? bp.a : bp.b);
      const auto ke = static_cast<size_t>(e);
      const auto& a = d_.bodies[body].chain[ke];
      reach += box_change(qm, a.position) * a.multiplier * c_.chain_radii[body][ke];
    }
    return reach;
  }
  /// Σ_i |Δq_i|·R_i over the joints of a body's chain (its motion against the scene).
  [[nodiscard]] double body_reach(size_t b, const double* qm) const {
    const auto& chain = d_.bodies[b].chain;
    double reach = 0.0;
    for (size_t k = 0; k < chain.size(); ++k)
      reach += box_change(qm, chain[k].position) * chain[k].multiplier * c_.chain_radii[b][k];
    return reach;
  }
  void remember(size_t slot, double dist) {
    memo_.stamp[slot] = memo_.now;
    memo_.dist[slot] = dist;
    std::copy(c_.cert_q.data(), c_.cert_q.data() + memo_.n,
              memo_.q.begin() + static_cast<std::ptrdiff_t>(slot * memo_.n));
  }

  const CollisionScene& scene_;
  const SceneData& d_;
  CollisionContext::Impl& c_;
  double pad_;
  MotionCertificate& out_;
  std::vector<size_t> self_offsets_, shape_offsets_;
  static thread_local Memo memo_;
  bool tight_ = false;    // the velocity bound applies to this stretch
  bool touched_ = false;  // a pair of the body (or body pair) being proven was not cleared
};

thread_local Certifier::Memo Certifier::memo_;

/// Stretches left to prove, each with the pairs it still has to prove.
struct Stretches {
  std::vector<std::pair<double, double>>& stack;
  std::vector<OpenPairs>& open;
  /// Pushes [s0, s1] in equal pieces about `width` wide (at most 16; at least 1), the first on
  /// top.
  void push_pieces(double s0, double s1, double width, const OpenPairs& pairs) {
    if (!(s1 > s0)) return;
    constexpr int kMaxPieces = 16;
    const double n = std::ceil((s1 - s0) / width * (1.0 - 1e-9));
    const int pieces = n >= kMaxPieces ? kMaxPieces : std::max(1, static_cast<int>(n));
    const double w = (s1 - s0) / pieces;
    for (int k = pieces; k-- > 0;) {
      stack.emplace_back(s0 + k * w, k + 1 == pieces ? s1 : s0 + (k + 1) * w);
      open.push_back(pairs);
    }
  }
};

void check_settings(const CertifySettings& s) {
  if (!(s.padding >= 0.0) || !std::isfinite(s.padding))
    throw InvalidArgument("certify: padding " + std::to_string(s.padding) +
                          " must be finite and >= 0");
  if (!(s.min_step > 0.0) || !std::isfinite(s.min_step))
    throw InvalidArgument("certify: min_step " + std::to_string(s.min_step) +
                          " must be finite and > 0");
}

}  // namespace

SegmentMotion::SegmentMotion(const VecX& a, const VecX& b) : a_(a), d_(b - a) {
  if (a.size() != b.size())
    throw InvalidArgument("certify: segment ends of " + std::to_string(a.size()) + " and " +
                          std::to_string(b.size()) + " values");
}

void SegmentMotion::at(double s, Eigen::Ref<VecX> q) const {
  q = a_ + s * d_;
}

void SegmentMotion::rate(double, double, Eigen::Ref<VecX> r) const {
  r = d_.cwiseAbs();
}

MotionCertificate certify_motion(const CollisionScene& scene, CollisionContext& ctx,
                                 const JointMotion& motion, const CertifySettings& settings) {
  check_settings(settings);
  auto& c = ctx.impl();
  const SceneData& d = scene.data();
  const int n = scene.model().num_positions();
  c.sync(d);
  update_radii(d, c);
  c.cert_q.resize(n);
  c.cert_rate.resize(n);
  c.cert_lo.resize(n);
  c.cert_hi.resize(n);
  const double pad = std::max(settings.padding, d.padding);
  c.cert_dir.resize(n);
  if (motion.straight() && motion.end() > motion.begin()) {
    VecX qa0(n), qb0(n);
    motion.at(motion.begin(), qa0);
    motion.at(motion.end(), qb0);
    c.cert_dir = (qb0 - qa0) / (motion.end() - motion.begin());
  }
  MotionCertificate out;
  Certifier certifier(scene, c, pad, out);
  const double s_begin = motion.begin(), s_end = motion.end();
  if (!(s_end >= s_begin) || !std::isfinite(s_begin) || !std::isfinite(s_end))
    throw InvalidArgument("certify: the motion's interval [" + std::to_string(s_begin) + ", " +
                          std::to_string(s_end) + "] is empty or not finite");
  // The first stretches: the motion's breaks, and for a straight motion pieces of kStretchTurn.
  auto& stack = c.cert_stack;
  stack.clear();
  {
    std::vector<double> cuts{s_begin};
    for (double s : motion.breaks())
      if (s > s_begin && s < s_end) cuts.push_back(s);
    cuts.push_back(s_end);
    std::sort(cuts.begin(), cuts.end());
    for (size_t i = cuts.size() - 1; i-- > 0;) {
      int pieces = 1;
      if (motion.straight()) {
        motion.rate(cuts[i], cuts[i + 1], c.cert_rate);
        const double turn = c.cert_rate.sum() * (cuts[i + 1] - cuts[i]);
        if (!std::isfinite(turn)) return out;
        pieces = std::max(1, static_cast<int>(std::ceil(turn / kStretchTurn)));
        pieces = std::min(pieces, 1 << 20);
      }
      const double w = (cuts[i + 1] - cuts[i]) / pieces;
      for (int k = pieces; k-- > 0;)
        stack.emplace_back(cuts[i] + k * w, k + 1 == pieces ? cuts[i + 1] : cuts[i] + (k + 1) * w);
    }
  }
  // Every pair is open in the first stretches.
  thread_local std::vector<OpenPairs> open_pairs;
  open_pairs.assign(stack.size(), OpenPairs{});
  Stretches pending{stack, open_pairs};
  // motion_free proves at the scene's padding only.
  const bool tree_motion = motion.straight() && pad <= d.padding;
  VecX qa(n), qb(n);
  auto fail = [&](double s, bool contact) {
    out.certified = false;
    out.fail_at = s;
    out.contact = contact;
    return out;
  };
  while (!stack.empty()) {
    const auto [s0, s1] = stack.back();
    stack.pop_back();
    OpenPairs open = open_pairs.back();
    open_pairs.pop_back();
    motion.rate(s0, s1, c.cert_rate);
    if (!c.cert_rate.allFinite()) return fail(0.5 * (s0 + s1), false);
    const double sc = 0.5 * (s0 + s1), h = 0.5 * (s1 - s0);
    const double vmax = c.cert_rate.maxCoeff();
    if (tree_motion && vmax > 0.0) {
      motion.at(s0, qa);
      motion.at(s1, qb);
      const bool mfok = scene.motion_free(ctx, qa, qb);
      if (mfok) {
        ++out.stretches;
        continue;
      }
      // A long stretch is halved at once: `motion_free` clears most halves for less than the
      // certifier's set-up, which on a stretch this long mostly only asks for a split.
      if (!open.cut && c.cert_rate.sum() * 2.0 * h > kHalveTurn) {
        pending.push_pieces(s0, s1, h * (1.0 + 1e-6), open);
        continue;
      }
    }
    motion.at(sc, c.cert_q);
    c.cert_lo = c.cert_q - h * c.cert_rate;
    c.cert_hi = c.cert_q + h * c.cert_rate;
    const StretchProof p = certifier.prove(h, motion.straight(), open);
    if (p.contact) return fail(sc, true);
    open.cut = true;
    if (!p.split && p.proven >= h) {
      ++out.stretches;
      continue;
    }
    // Not proven at this size: too small to split is a rejection.
    if (2.0 * h * vmax < settings.min_step) return fail(sc, false);
    const double r = p.split ? 0.0 : p.proven;
    if (r > 0.0 && 2.0 * r * vmax >= 0.5 * settings.min_step) {
      ++out.stretches;  // the middle [sc - r, sc + r] is proven
      // Either side in pieces as wide as the proven middle: the distances change little
      // from one to the next (conservative advancement, a piece per step).
      pending.push_pieces(sc + r, s1, 2.0 * r, open);
      pending.push_pieces(s0, sc - r, 2.0 * r, open);
    } else {
      // A pair's bound was too wide by `shrink`: the pieces it needs at once, not halves of
      // halves (each a proof of its own).
      pending.push_pieces(s0, s1, 2.0 * h / std::clamp(p.shrink, 2.0, 64.0), open);
    }
  }
  out.certified = true;
  return out;
}

MotionCertificate certify_segment(const CollisionScene& scene, CollisionContext& ctx, const VecX& a,
                                  const VecX& b, const CertifySettings& settings) {
  const int n = scene.model().num_positions();
  if (a.size() != n || b.size() != n)
    throw InvalidArgument("certify: expected " + std::to_string(n) +
                          " joint values at each end, got " + std::to_string(a.size()) + " and " +
                          std::to_string(b.size()));
  if (!a.allFinite() || !b.allFinite())
    throw InvalidArgument("certify: a segment end has NaN or inf");
  return certify_motion(scene, ctx, SegmentMotion(a, b), settings);
}

MotionCertificate certify_path(const CollisionScene& scene, CollisionContext& ctx,
                               const std::vector<VecX>& path, const CertifySettings& settings) {
  MotionCertificate total;
  total.certified = true;
  if (path.size() == 1) return certify_segment(scene, ctx, path[0], path[0], settings);
  for (size_t k = 1; k < path.size(); ++k) {
    const MotionCertificate m = certify_segment(scene, ctx, path[k - 1], path[k], settings);
    total.stretches += m.stretches;
    total.distance_queries += m.distance_queries;
    total.ball_proofs += m.ball_proofs;
    total.plane_proofs += m.plane_proofs;
    total.min_distance = std::min(total.min_distance, m.min_distance);
    if (!m.certified) {
      total.certified = false;
      total.contact = m.contact;
      total.fail_at = static_cast<double>(k - 1) + m.fail_at;
      return total;
    }
  }
  return total;
}

double certified_clearance(const CollisionScene& scene, CollisionContext& ctx,
                           const std::vector<VecX>& path, double tolerance, double cap) {
  if (!(tolerance > 0.0) || !(cap > 0.0))
    throw InvalidArgument("certified_clearance: tolerance and cap must be > 0");
  CertifySettings s;
  s.padding = scene.data().padding;
  MotionCertificate m = certify_path(scene, ctx, path, s);
  if (!m.certified) return 0.0;
  // Certified at lo; not at hi (or hi the cap). The measured distances bound the clearance from
  // above.
  double lo = s.padding;
  double hi = std::min(cap, m.min_distance);
  while (hi - lo > tolerance) {
    s.padding = 0.5 * (lo + hi);
    m = certify_path(scene, ctx, path, s);
    if (m.certified) {
      lo = s.padding;
      hi = std::min(hi, m.min_distance);
    } else {
      hi = std::min(s.padding, m.min_distance);
    }
  }
  if (hi >= cap && lo < cap) {
    s.padding = cap;
    if (certify_path(scene, ctx, path, s).certified) lo = cap;
  }
  return lo;
}

}  // namespace armkit
