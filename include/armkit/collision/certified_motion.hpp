#pragma once
/// @file
/// Certified motion checks: a continuous joint-space motion (a straight segment, a path, a timed
/// stretch) is accepted only when the robot and what it holds are proven apart from the scene and
/// from themselves, by more than the padding, at every instant of the motion, on the exact
/// geometry; not only at sampled points.
///
/// The proof is conservative advancement. Over a stretch of the motion, a point of a body moves
/// at most Σ_i ṙ_i·R_i per unit of the motion's parameter: ṙ_i the rate of joint i (from
/// `JointMotion::rate`) and R_i the largest distance from joint i's axis to any point of the
/// body, a bound that holds in every configuration (the distance from the axis to the next
/// joint's origin plus the fixed distances between the later joints' origins plus the body's
/// reach from its own joint; a prismatic joint counts with R = 1 and widens the distances above
/// it by its travel). At the stretch's centre the bodies' sphere trees, each grown by that bound
/// and the padding, rule out the pairs they do not touch; a pair they cannot rule out gets a lower
/// bound d of its exact distance there (for a mesh against a box, a ball or a cylinder the gap of
/// its leaf balls when that proves enough of the stretch, closed-form triangle distances
/// otherwise; for two robot meshes the gap between their sphere trees' leaf balls when that
/// proves enough of the stretch, FCL's otherwise), which proves it over the part of the
/// stretch where the bound stays below d − padding; within a motion, a pair's last d also proves
/// any later stretch whose joint values stay within d − padding of where it was measured by the
/// radii above. On a straight stretch a mesh's leaf near a primitive is also proven by the
/// supporting plane through the primitive's point nearest the leaf's centre: the leaf stays clear
/// while its gap shrinks by less than its motion along the plane's normal. What is not proven is
/// cut into pieces and proven again (only the pairs the parent stretch left open), down to
/// `min_step`; a stretch that cannot be proven at that size, or a centre closer than the padding,
/// rejects the motion. Straight stretches are first tried with `CollisionScene::motion_free` (the
/// trees grown by the velocity bound at the stretch's middle); a long one it does not clear is
/// halved and its halves tried with it again before any proof.

#include <cstdint>
#include <limits>
#include <vector>

#include "armkit/collision/collision_scene.hpp"
#include "armkit/core/types.hpp"

namespace armkit {

/// How a motion is certified.
struct CertifySettings {
  /// Clearance (m) the motion must keep from the scene and between the robot's parts; the larger
  /// of this and the scene's `CollisionOptions::padding` is used.
  double padding = 0.0;
  /// Smallest stretch (largest joint change across it, ∞-norm, rad or m) the check splits a
  /// motion into; a motion that needs a finer stretch to be proven is rejected.
  double min_step = 1e-4;
};

/// What a certified check came to.
struct MotionCertificate {
  bool certified = false;
  /// Where the proof failed (the motion's parameter at the centre of the stretch that could not
  /// be proven: a segment's fraction, a trajectory's time, a path's segment index plus fraction);
  /// -1 when certified.
  double fail_at = -1.0;
  /// The configuration at `fail_at` is itself closer than the padding (a contact), not only too
  /// close to be proven at `min_step`.
  bool contact = false;
  /// Smallest exact (FCL) distance measured at the stretches' centres (m); +inf when the sphere
  /// trees proved every stretch without one. An upper bound of the motion's clearance.
  double min_distance = std::numeric_limits<double>::infinity();
  std::uint64_t stretches = 0;         ///< stretches proven
  std::uint64_t distance_queries = 0;  ///< FCL distance queries
  /// Stretches a mesh was proven apart from a primitive over by its leaf balls alone (no
  /// triangle distances).
  std::uint64_t ball_proofs = 0;
  /// Of those, the stretches only the supporting planes' bound proved (each leaf's motion along
  /// the normal of a plane between it and the primitive, not its whole motion).
  std::uint64_t plane_proofs = 0;
};

/// A continuous joint-space motion over a parameter interval, for `certify_motion`.
class JointMotion {
 public:
  virtual ~JointMotion() = default;
  /// The parameter interval [begin(), end()] (a segment's fraction, a trajectory's time).
  [[nodiscard]] virtual double begin() const = 0;
  [[nodiscard]] virtual double end() const = 0;
  /// The full model configuration at s (q has the model's size).
  virtual void at(double s, Eigen::Ref<VecX> q) const = 0;
  /// For every configuration entry, a bound on |dq_i/ds| over [s0, s1].
  virtual void rate(double s0, double s1, Eigen::Ref<VecX> r) const = 0;
  /// Parameters where the motion's rate bound should restart (a trajectory's knots), inside
  /// (begin, end); the proof starts with these stretches.
  [[nodiscard]] virtual std::vector<double> breaks() const { return {}; }
  /// True for a straight joint-space line, linear in s (`motion_free` then applies).
  [[nodiscard]] virtual bool straight() const { return false; }
};

/// The straight segment a → b over s in [0, 1].
class SegmentMotion final : public JointMotion {
 public:
  /// @throws InvalidArgument for ends of different sizes.
  SegmentMotion(const VecX& a, const VecX& b);
  [[nodiscard]] double begin() const override { return 0.0; }
  [[nodiscard]] double end() const override { return 1.0; }
  void at(double s, Eigen::Ref<VecX> q) const override;
  void rate(double s0, double s1, Eigen::Ref<VecX> r) const override;
  [[nodiscard]] bool straight() const override { return true; }

 private:
  VecX a_, d_;
};

/// Certifies a motion in the scene (see the file comment).
/// @throws InvalidArgument for configurations of the wrong size, a negative or non-finite
/// padding, or a `min_step` that is not positive.
MotionCertificate certify_motion(const CollisionScene& scene, CollisionContext& ctx,
                                 const JointMotion& motion, const CertifySettings& settings = {});
/// Certifies the straight segment a → b.
MotionCertificate certify_segment(const CollisionScene& scene, CollisionContext& ctx, const VecX& a,
                                  const VecX& b, const CertifySettings& settings = {});
/// Certifies every segment of a path (full configurations); `fail_at` is the failing segment's
/// index plus the fraction along it. A single configuration is a motion that stays there.
MotionCertificate certify_path(const CollisionScene& scene, CollisionContext& ctx,
                               const std::vector<VecX>& path, const CertifySettings& settings = {});

/// The clearance a path is proven to keep (m): the largest padding, to within `tolerance`, at
/// which `certify_path` still certifies it, at most `cap`; 0 when it is not certified with none.
/// A lower bound of the true clearance over the whole continuous path (robot to scene and robot
/// to itself), for reports: it certifies the path about a dozen times.
double certified_clearance(const CollisionScene& scene, CollisionContext& ctx,
                           const std::vector<VecX>& path, double tolerance = 5e-4,
                           double cap = 0.1);

}  // namespace armkit
