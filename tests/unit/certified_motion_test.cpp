// Certified motion checks against a dense sampling oracle that shares no code with them: plain
// FCL (FclBaselineChecker, MoveIt's set-up) at 0.0005 rad steps.

#include "armkit/collision/certified_motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include "armkit/collision/collision_scene.hpp"
#include "armkit/collision/fcl_baseline.hpp"
#include "armkit/core/error.hpp"
#include "armkit/planning/planner.hpp"
#include "armkit/planning/timed_path.hpp"
#include "collision_test_support.hpp"
#include "distance_primitives.hpp"
#include "scene_data.hpp"

namespace armkit {
namespace {

using test::box;
using test::cylinder;
using test::object;
using test::sphere;
using test::translation;

constexpr double kOracleStep = 0.0005;  // rad

/// Does the straight segment touch anything at any of its points 0.0005 rad apart (∞-norm)?
bool oracle_touches(FclBaselineChecker& fcl, const VecX& a, const VecX& b) {
  const double dmax = (b - a).cwiseAbs().maxCoeff();
  const int n = std::max(1, static_cast<int>(std::ceil(dmax / kOracleStep)));
  for (int k = 0; k <= n; ++k)
    if (fcl.in_collision(a + (static_cast<double>(k) / n) * (b - a))) return true;
  return false;
}

/// The closed-form triangle distances against a dense sampling of the triangle: each is at most
/// the nearest sample's distance and, where it is the exact distance, within the samples' spacing
/// of it; a cylinder's lower bound is never above it.
TEST(DistancePrimitives, TriangleDistancesAgreeWithADenseSamplingOfTheTriangle) {
  using collision_detail::Triangle;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vec3 half(0.05, 0.02, 0.08);
  const double radius = 0.03, hz = 0.06;
  auto to_box = [&](const Vec3& p) { return (p.cwiseAbs() - half).cwiseMax(0.0).norm(); };
  auto to_ball = [&](const Vec3& p) { return std::max(p.norm() - radius, 0.0); };
  auto to_cylinder = [&](const Vec3& p) {
    return std::hypot(std::max(std::hypot(p.x(), p.y()) - radius, 0.0),
                      std::max(std::abs(p.z()) - hz, 0.0));
  };
  constexpr int kSteps = 80;
  int box_contacts = 0, near_edges = 0, cylinder_exact = 0, trials = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    // Triangles of 1 mm to 4 cm around the shapes, some flat (a sliver).
    const Vec3 centre(0.12 * u(rng), 0.1 * u(rng), 0.14 * u(rng));
    const double size = 0.001 + 0.02 * (u(rng) + 1.0);
    Triangle t;
    for (auto& v : t) v = centre + size * Vec3(u(rng), u(rng), u(rng));
    if (trial % 10 == 0) t[2] = t[0] + 0.5 * (t[1] - t[0]) + 1e-9 * Vec3::UnitZ();
    double box_s = 1e9, ball_s = 1e9, cyl_s = 1e9;
    for (int i = 0; i <= kSteps; ++i)
      for (int j = 0; i + j <= kSteps; ++j) {
        const double a = static_cast<double>(i) / kSteps, b = static_cast<double>(j) / kSteps;
        const Vec3 p = t[0] + a * (t[1] - t[0]) + b * (t[2] - t[0]);
        box_s = std::min(box_s, to_box(p));
        ball_s = std::min(ball_s, to_ball(p));
        cyl_s = std::min(cyl_s, to_cylinder(p));
      }
    const double spacing =
        std::max({(t[1] - t[0]).norm(), (t[2] - t[1]).norm(), (t[0] - t[2]).norm()}) / kSteps;
    ++trials;
    const double d_box = collision_detail::triangle_box_distance(t, half);
    EXPECT_LE(d_box, box_s + 1e-12) << trial;
    EXPECT_GE(d_box, box_s - spacing) << trial;
    EXPECT_EQ(d_box == 0.0, collision_detail::triangle_meets_box(t, half)) << trial;
    box_contacts += d_box == 0.0;
    near_edges += d_box > 0.0 && d_box < 0.01;
    const double d_ball = collision_detail::triangle_ball_distance(t, radius);
    EXPECT_LE(d_ball, ball_s + 1e-12) << trial;
    EXPECT_GE(d_ball, ball_s - spacing) << trial;
    bool exact = false;
    const double d_cyl = collision_detail::triangle_cylinder_distance(t, radius, hz, exact);
    EXPECT_LE(d_cyl, cyl_s + 1e-12) << trial;
    if (exact) {
      EXPECT_GE(d_cyl, cyl_s * (1.0 - 1e-3) - spacing) << trial;
    }
    // Apart by more than a micrometre (the samples sit up to `spacing` from the nearest point, so
    // the true distance is at least cyl_s − spacing): a positive bound.
    if (cyl_s - spacing > 1e-6) {
      EXPECT_GT(d_cyl, 0.0) << trial;
    }
    cylinder_exact += exact;
  }
  // Not vacuous: contacts, near misses and exact cylinder distances all occur.
  EXPECT_GT(box_contacts, 50);
  EXPECT_GT(near_edges, 100);
  EXPECT_GT(cylinder_exact, trials / 3);
}

/// The supporting-plane bound (motion_along) against the exact motion of points of a ball on a
/// chain of turning joints: every point of the ball, at every instant of the straight joint
/// motion, has moved toward the plane by at most |t| times the bound. Normals across the
/// centre's velocity, where only the ball's turn and the second-order term count, and along it.
TEST(DistancePrimitives, MotionAlongANormalBoundsEveryPointOfABallOnAChain) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto unit = [&] { return Vec3(u(rng), u(rng), u(rng)).normalized(); };
  double tightest = 0.0;  // the largest share of the bound a point used
  for (int trial = 0; trial < 3000; ++trial) {
    const int joints = 1 + trial % 6;
    std::vector<Vec3> w, o;
    std::vector<double> delta;
    collision_detail::ChainMotion chain;
    double turn = 0.0;
    // Nearest the body first, as the certificate adds a body's chain.
    for (int i = 0; i < joints; ++i) {
      w.push_back(unit());
      o.push_back(0.3 * Vec3(u(rng), u(rng), u(rng)));
      delta.push_back(0.25 * u(rng));
      chain.add(w.back(), o.back(), delta.back());
      turn += std::abs(delta.back());
    }
    chain.finish();
    const Vec3 c = 0.4 * Vec3(u(rng), u(rng), u(rng));
    const double r = trial % 3 == 0 ? 0.0 : 0.02 * (1.0 + u(rng));
    chain.cap_for(c, r);
    const auto m = chain.in_frame(Pose::Identity(), Vec3::Zero());
    const Vec3 v = m.omega.cross(c) - m.k;
    const Vec3 n = trial % 2 == 0 && v.norm() > 1e-9 ? Vec3(v.cross(unit()).normalized())
                   : trial % 4 == 1                  ? Vec3(v.normalized())
                                                     : unit();
    const double bound =
        collision_detail::motion_along(m, turn, Eigen::Matrix3d::Identity(), c, r, n);
    for (int k = 0; k < 8; ++k) {
      const Vec3 p0 = k == 0 ? c : Vec3(c + r * unit());
      for (int step = -64; step <= 64; ++step) {
        if (step == 0) continue;
        const double t = step / 64.0;
        // The body's pose at t: the turns about the middle's axes, the base's last.
        Vec3 p = p0;
        for (int i = 0; i < joints; ++i)
          p = o[static_cast<size_t>(i)] +
              Eigen::AngleAxisd(t * delta[static_cast<size_t>(i)], w[static_cast<size_t>(i)]) *
                  (p - o[static_cast<size_t>(i)]);
        const double toward = -n.dot(p - p0);
        ASSERT_LE(toward, std::abs(t) * bound + 1e-12)
            << "trial " << trial << " t " << t << " bound " << bound;
        if (bound > 0.0) tightest = std::max(tightest, toward / (std::abs(t) * bound));
      }
    }
  }
  // Not vacuous: some points use most of the bound.
  EXPECT_GT(tightest, 0.9);
}

/// One turning link: an arm (a thin box from the joint to 0.3 m) and, beyond its end, a ball of
/// radius 1 mm at 0.32 m: at 0.01 rad steps the ball moves 3.2 mm, more than its width.
RobotModelPtr wand() {
  RobotModelBuilder b("wand", "code");
  Link base;
  base.name = "base";
  base.collisions.push_back(box(Vec3(0.04, 0.04, 0.04), translation(Vec3(0, 0, -0.05))));
  b.add_link(base);
  Link arm;
  arm.name = "arm";
  arm.collisions.push_back(box(Vec3(0.3, 0.01, 0.01), translation(Vec3(0.15, 0, 0))));
  arm.collisions.push_back(sphere(0.001, translation(Vec3(0.32, 0, 0))));
  b.add_link(arm);
  Joint j;
  j.name = "j";
  j.type = JointType::kRevolute;
  j.axis = Vec3::UnitZ();
  j.limits.lower = -std::numbers::pi;
  j.limits.upper = std::numbers::pi;
  j.limits.velocity = 1.0;
  b.add_joint(j, "base", "arm");
  return b.build();
}

TEST(CertifiedMotion, AThinObstacleBetweenTwoCheckPointsIsFound) {
  const auto model = wand();
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  // The ball sweeps the circle of radius 0.32 m. The segment turns the joint from 0 to 0.2 rad:
  // the 0.01 rad points are at k·0.01; a 0.4 mm post stands on the circle at 0.105 rad, halfway
  // between two of them (1.6 mm from each), where the ball passes over it.
  const double angle = 0.105;
  const Vec3 p(0.32 * std::cos(angle), 0.32 * std::sin(angle), 0.0);
  world.add_object(object("post", p, {cylinder(0.0002, 0.02)}));
  CollisionContext ctx(world);
  const VecX a = VecX::Constant(1, 0.0), b = VecX::Constant(1, 0.2);
  // The sampled check at 0.01 rad finds nothing.
  for (int k = 0; k <= 20; ++k)
    EXPECT_FALSE(world.in_collision_exact(ctx, VecX::Constant(1, 0.01 * k))) << k;
  FclBaselineChecker fcl(world);
  EXPECT_TRUE(oracle_touches(fcl, a, b));
  const MotionCertificate m = certify_segment(world, ctx, a, b);
  EXPECT_FALSE(m.certified);
  EXPECT_NEAR(m.fail_at * 0.2, angle, 0.01);
  // Short of the post, and past it, the motion is certified.
  EXPECT_TRUE(certify_segment(world, ctx, a, VecX::Constant(1, 0.08)).certified);
  EXPECT_TRUE(certify_segment(world, ctx, VecX::Constant(1, 0.13), b).certified);
  // A stationary motion away from it too, and a path through it is not.
  EXPECT_TRUE(certify_path(world, ctx, {a}).certified);
  const MotionCertificate path = certify_path(world, ctx, {VecX::Constant(1, -0.1), a, b});
  EXPECT_FALSE(path.certified);
  EXPECT_GT(path.fail_at, 1.0);
}

/// A spatial arm (turning joints about several axes, a mesh link, a held box) among objects.
RobotModelPtr spatial_arm() {
  RobotModelBuilder b("spatial", "code");
  auto add_link = [&](const std::string& name, const Geometry& g) {
    Link l;
    l.name = name;
    l.collisions.push_back(g);
    b.add_link(l);
  };
  add_link("base", cylinder(0.06, 0.05, translation(Vec3(0, 0, 0.025))));
  add_link("l1", cylinder(0.03, 0.2, translation(Vec3(0, 0, 0.1))));
  add_link("l2", box(Vec3(0.3, 0.04, 0.04), translation(Vec3(0.15, 0, 0))));
  add_link("l3", box(Vec3(0.25, 0.035, 0.035), translation(Vec3(0.125, 0, 0))));
  add_link("l4", test::mesh(test::cube_stl(), Vec3(0.5, 0.3, 0.3), translation(Vec3(0.05, 0, 0))));
  struct J {
    const char* name;
    const char* parent;
    const char* child;
    Vec3 axis;
    Vec3 at;
  };
  const J joints[] = {
      {"j1", "base", "l1", Vec3::UnitZ(), Vec3(0, 0, 0.05)},
      {"j2", "l1", "l2", Vec3::UnitY(), Vec3(0, 0, 0.2)},
      {"j3", "l2", "l3", Vec3(0.3, 1.0, 0.2).normalized(), Vec3(0.3, 0, 0)},
      {"j4", "l3", "l4", Vec3::UnitX(), Vec3(0.25, 0, 0)},
  };
  for (const auto& d : joints) {
    Joint j;
    j.name = d.name;
    j.type = JointType::kRevolute;
    j.axis = d.axis;
    j.X_PJ = translation(d.at);
    j.limits.lower = -std::numbers::pi;
    j.limits.upper = std::numbers::pi;
    j.limits.velocity = 1.0;
    b.add_joint(j, d.parent, d.child);
  }
  return b.build();
}

TEST(CertifiedMotion, ACertifiedSegmentTouchesNothingAtDenseSamples) {
  const auto model = spatial_arm();
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 14; ++k) {
    const Vec3 p(0.6 * u(rng), 0.6 * u(rng), 0.3 + 0.3 * u(rng));
    world.add_object(object("o" + std::to_string(k), p,
                            {k % 3 == 0   ? box(Vec3(0.08, 0.004, 0.12))
                             : k % 3 == 1 ? sphere(0.03)
                                          : cylinder(0.003, 0.2)}));
  }
  world.attach_object(object("held", Vec3::Zero(), {box(Vec3(0.04, 0.04, 0.04))}), "l4",
                      translation(Vec3(0.12, 0.0, 0.0)));
  CollisionContext ctx(world);
  FclBaselineChecker fcl(world);
  const int n = model->num_positions();
  int certified = 0, free_ends = 0, wrong = 0, slipped = 0;
  for (int trial = 0; trial < 400; ++trial) {
    VecX a(n), dir(n);
    for (int i = 0; i < n; ++i) {
      a[i] = 3.0 * u(rng);
      dir[i] = u(rng);
    }
    const double length = 0.02 + 0.4 * 0.5 * (u(rng) + 1.0);
    const VecX b = a + length * dir / dir.cwiseAbs().maxCoeff();
    if (world.in_collision_exact(ctx, a) || world.in_collision_exact(ctx, b)) continue;
    ++free_ends;
    const bool touches = oracle_touches(fcl, a, b);
    // What the sampled check at 0.01 rad misses.
    bool sampled_touch = false;
    const int steps = static_cast<int>(std::ceil(length / 0.01));
    for (int k = 0; k <= steps; ++k)
      sampled_touch = sampled_touch ||
                      world.in_collision_exact(ctx, a + (static_cast<double>(k) / steps) * (b - a));
    slipped += touches && !sampled_touch;
    const MotionCertificate m = certify_segment(world, ctx, a, b);
    certified += m.certified;
    wrong += m.certified && touches;
  }
  EXPECT_EQ(wrong, 0);
  // Not vacuous: most segments with free ends are certified.
  EXPECT_GT(certified, free_ends / 3) << free_ends;
  EXPECT_GT(free_ends, 100);
  RecordProperty("slipped_past_0.01_rad", slipped);
}

TEST(CertifiedMotion, AMeshPassingCylinderCapsAndRimsIsCertifiedOnlyWhenItTouchesNothing) {
  // The mesh link and the held box against short, wide cylinders and balls: the triangles'
  // nearest points on the caps and rims (the separating-direction bound), the pieces after
  // partial proofs and the pairs left open by a parent stretch.
  const auto model = spatial_arm();
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 12; ++k) {
    // Around the arm, clear of its base and first link.
    const double at = std::numbers::pi * u(rng), radius = 0.4 + 0.2 * u(rng);
    const Vec3 p(radius * std::cos(at), radius * std::sin(at), 0.3 + 0.3 * u(rng));
    world.add_object(
        object("c" + std::to_string(k), p, {k % 2 == 0 ? cylinder(0.05, 0.04) : sphere(0.02)}));
  }
  world.attach_object(object("held", Vec3::Zero(), {box(Vec3(0.04, 0.04, 0.04))}), "l4",
                      translation(Vec3(0.12, 0.0, 0.0)));
  CollisionContext ctx(world);
  FclBaselineChecker fcl(world);
  const int n = model->num_positions();
  int certified = 0, free_ends = 0, wrong = 0, touching = 0, measured = 0;
  for (int trial = 0; trial < 300; ++trial) {
    VecX a(n), dir(n);
    for (int i = 0; i < n; ++i) {
      a[i] = 3.0 * u(rng);
      dir[i] = u(rng);
    }
    const VecX b = a + (0.05 + 0.3 * 0.5 * (u(rng) + 1.0)) * dir / dir.cwiseAbs().maxCoeff();
    if (world.in_collision_exact(ctx, a) || world.in_collision_exact(ctx, b)) continue;
    ++free_ends;
    const bool touches = oracle_touches(fcl, a, b);
    touching += touches;
    const MotionCertificate m = certify_segment(world, ctx, a, b);
    certified += m.certified;
    measured += m.certified && m.distance_queries > 0;
    wrong += m.certified && touches;
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(free_ends, 100);
  EXPECT_GT(certified, free_ends / 3) << free_ends;
  // Not vacuous: certified close passes, proven with exact distances.
  EXPECT_GT(measured, 10) << touching;
}

/// An ASCII STL of a ball of radius 0.05 m about the origin, 16 × 32 quads of latitude and
/// longitude (992 triangles): a mesh with many leaves, as a gripper's.
std::filesystem::path ball_stl() {
  const auto file = test::temp_dir("mesh") / "ball.stl";
  if (std::filesystem::exists(file)) return file;
  constexpr int kLat = 16, kLon = 32;
  auto v = [](int i, int j) {
    const double th = std::numbers::pi * i / kLat, ph = 2.0 * std::numbers::pi * j / kLon;
    return Vec3(0.05 * std::sin(th) * std::cos(ph), 0.05 * std::sin(th) * std::sin(ph),
                0.05 * std::cos(th));
  };
  std::ofstream out(file);
  out << "solid ball\n";
  auto facet = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 n = (b - a).cross(c - a).normalized();
    out << "  facet normal " << n.x() << " " << n.y() << " " << n.z() << "\n    outer loop\n";
    for (const Vec3* p : {&a, &b, &c})
      out << "      vertex " << p->x() << " " << p->y() << " " << p->z() << "\n";
    out << "    endloop\n  endfacet\n";
  };
  for (int i = 0; i < kLat; ++i)
    for (int j = 0; j < kLon; ++j) {
      if (i > 0) facet(v(i, j), v(i + 1, j), v(i, j + 1));
      if (i + 1 < kLat) facet(v(i, j + 1), v(i + 1, j), v(i + 1, j + 1));
    }
  out << "endsolid ball\n";
  return file;
}

/// Two turning joints (about z, then y) and a link holding the ball mesh 0.3 m out.
RobotModelPtr ball_mesh_arm() {
  RobotModelBuilder b("ball_arm", "code");
  Link base;
  base.name = "base";
  base.collisions.push_back(cylinder(0.04, 0.04, translation(Vec3(0, 0, -0.03))));
  b.add_link(base);
  Link l1;
  l1.name = "l1";
  b.add_link(l1);
  Link l2;
  l2.name = "l2";
  l2.collisions.push_back(
      test::mesh(ball_stl(), Vec3(1.0, 0.6, 0.8), translation(Vec3(0.3, 0.0, 0.0))));
  b.add_link(l2);
  Joint j;
  j.type = JointType::kRevolute;
  j.limits.lower = -std::numbers::pi;
  j.limits.upper = std::numbers::pi;
  j.limits.velocity = 1.0;
  j.name = "j1";
  j.axis = Vec3::UnitZ();
  b.add_joint(j, "base", "l1");
  j.name = "j2";
  j.axis = Vec3::UnitY();
  b.add_joint(j, "l1", "l2");
  return b.build();
}

TEST(CertifiedMotion, LeafBallProofsOfAFineMeshTouchNothingAtDenseSamples) {
  // The ball mesh swept past boxes, balls and cylinders at a few millimetres to centimetres:
  // stretches proven by the mesh's leaf balls alone, and by its triangles, against plain FCL
  // at 0.0005 rad.
  const auto model = ball_mesh_arm();
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 40; ++k) {
    // On the sphere of radius 0.3 m the mesh's centre sweeps, in and out of it by up to 6 cm.
    const Vec3 dir = Vec3(u(rng), u(rng), u(rng)).normalized();
    const Vec3 p = (0.3 + 0.06 * u(rng)) * dir;
    world.add_object(object("o" + std::to_string(k), p,
                            {k % 3 == 0   ? box(Vec3(0.06, 0.05, 0.04))
                             : k % 3 == 1 ? sphere(0.015)
                                          : cylinder(0.01, 0.08)}));
  }
  CollisionContext ctx(world);
  FclBaselineChecker fcl(world);
  int certified = 0, free_ends = 0, wrong = 0, by_balls = 0, measured = 0;
  for (int trial = 0; trial < 400; ++trial) {
    VecX a(2), b(2);
    a << std::numbers::pi * u(rng), 1.4 * u(rng);
    b << a[0] + 0.4 * u(rng), a[1] + 0.4 * u(rng);
    if (world.in_collision_exact(ctx, a) || world.in_collision_exact(ctx, b)) continue;
    ++free_ends;
    const bool touches = oracle_touches(fcl, a, b);
    const MotionCertificate m = certify_segment(world, ctx, a, b);
    certified += m.certified;
    by_balls += m.certified && m.ball_proofs > 0;
    measured += m.certified && m.distance_queries > 0;
    wrong += m.certified && touches;
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(free_ends, 100);
  EXPECT_GT(certified, free_ends / 3) << free_ends;
  // Not vacuous: both kinds of proofs are taken.
  EXPECT_GT(by_balls, 20) << by_balls;
  EXPECT_GT(measured, 10) << measured;
  RecordProperty("by_balls", by_balls);
  RecordProperty("measured", measured);
  RecordProperty("certified", certified);
  RecordProperty("free_ends", free_ends);
}

TEST(CertifiedMotion, SupportingPlaneProofsOfAMeshSlidingAlongPrimitivesTouchNothing) {
  // The ball mesh slides past a board, a big ball and a big cylinder near the point of its
  // sphere of motion (radius 0.3 m) nearest each, moving mostly along their surfaces, some
  // millimetres off or into them: stretches proven by each leaf's motion along its supporting
  // plane's normal, against plain FCL at 0.0005 rad. A bound that drops the leaf's turn, the
  // second-order term or the normal's sign certifies some of the touching motions.
  const auto model = ball_mesh_arm();
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // The poles of the sphere of motion: the direction and the joint values that point the link
  // there (j2 about y turns x toward −z).
  const std::array<std::pair<Vec3, std::array<double, 2>>, 5> poles{{
      {Vec3::UnitX(), {0.0, 0.0}},
      {-Vec3::UnitX(), {std::numbers::pi, 0.0}},
      {Vec3::UnitY(), {std::numbers::pi / 2, 0.0}},
      {-Vec3::UnitZ(), {0.0, std::numbers::pi / 2}},
      {Vec3::UnitZ(), {0.0, -std::numbers::pi / 2}},
  }};
  int certified = 0, free_ends = 0, touching = 0, wrong = 0, by_planes = 0;
  for (int scene = 0; scene < 30; ++scene) {
    const auto& [e, q_pole] = poles[static_cast<size_t>(scene) % poles.size()];
    // The primitive's near side 0.3 m + 2–7 cm out along e: the mesh reaches 3–5 cm out.
    const double near = 0.3 + 0.04 + 0.015 * u(rng);
    const int kind = scene / static_cast<int>(poles.size()) % 3;
    Geometry g = kind == 0   ? box(Vec3::Constant(0.4) - 0.38 * e.cwiseAbs())
                 : kind == 1 ? sphere(0.2)
                             : cylinder(0.2, 0.4);
    const double depth = kind == 0 ? 0.01 : 0.2;
    CollisionScene world(
        std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
    world.add_object(object("o", (near + depth) * e, {g}));
    CollisionContext ctx(world);
    FclBaselineChecker fcl(world);
    for (int trial = 0; trial < 30; ++trial) {
      VecX a(2), b(2);
      a << q_pole[0] + 0.25 * u(rng), q_pole[1] + 0.25 * u(rng);
      b << a[0] + 0.4 * u(rng), a[1] + 0.15 * u(rng);
      if (world.in_collision_exact(ctx, a) || world.in_collision_exact(ctx, b)) continue;
      ++free_ends;
      const bool touches = oracle_touches(fcl, a, b);
      touching += touches;
      const MotionCertificate m = certify_segment(world, ctx, a, b);
      certified += m.certified;
      by_planes += m.certified && m.plane_proofs > 0;
      wrong += m.certified && touches;
    }
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(free_ends, 150);
  // Not vacuous: motions that touch between free ends, and proofs only the planes make.
  EXPECT_GT(touching, 10) << touching;
  EXPECT_GT(certified, free_ends / 3) << free_ends;
  EXPECT_GT(by_planes, 20) << by_planes;
  RecordProperty("by_planes", by_planes);
  RecordProperty("touching", touching);
  RecordProperty("certified", certified);
  RecordProperty("free_ends", free_ends);
}

TEST(CertifiedMotion, SelfContactsBetweenCheckPointsAreFound) {
  // A three-link planar arm folds its last link over its first: self pairs, no scene.
  const auto model = test::planar_arm(3, 0.3);
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  CollisionContext ctx(world);
  FclBaselineChecker fcl(world);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int certified = 0, touching = 0, wrong = 0;
  for (int trial = 0; trial < 800; ++trial) {
    const VecX a = (VecX(3) << u(rng), 2.4 + 0.4 * u(rng), 3.0 * u(rng)).finished();
    const VecX b = a + (VecX(3) << 0.0, 0.2 * u(rng), 2.0 * u(rng)).finished();
    if (world.in_collision_exact(ctx, a) || world.in_collision_exact(ctx, b)) continue;
    const bool touches = oracle_touches(fcl, a, b);
    touching += touches;
    const MotionCertificate m = certify_segment(world, ctx, a, b);
    certified += m.certified;
    wrong += m.certified && touches;
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GE(touching, 5);
  EXPECT_GT(certified, 100);
}

TEST(CertifiedMotion, ThePaddingIsKeptOverTheWholeMotion) {
  const auto model = wand();
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  // A wall 1 cm beyond the ball's circle: the sweep passes it at 9 mm (wall face to ball).
  world.add_object(object("wall", Vec3(0.34, 0.0, 0.0), {box(Vec3(0.02, 0.2, 0.2))}));
  CollisionContext ctx(world);
  const VecX a = VecX::Constant(1, -0.3), b = VecX::Constant(1, 0.3);
  CertifySettings s;
  s.padding = 0.007;
  EXPECT_TRUE(certify_segment(world, ctx, a, b, s).certified);
  s.padding = 0.0095;
  const MotionCertificate m = certify_segment(world, ctx, a, b, s);
  EXPECT_FALSE(m.certified);
  EXPECT_TRUE(m.contact);
  EXPECT_LE(m.min_distance, 0.0095);
  EXPECT_GE(m.min_distance, 0.009 - 1e-6);
  // The proven clearance is within the tolerance of the true one, and below it.
  const double clearance = certified_clearance(world, ctx, {a, b}, 2e-4);
  EXPECT_LE(clearance, 0.009);
  EXPECT_GT(clearance, 0.0086);
  // Bad settings.
  s.padding = -1.0;
  EXPECT_THROW((void)certify_segment(world, ctx, a, b, s), InvalidArgument);
  s.padding = 0.0;
  s.min_step = 0.0;
  EXPECT_THROW((void)certify_segment(world, ctx, a, b, s), InvalidArgument);
  EXPECT_THROW((void)certify_segment(world, ctx, a, VecX::Zero(2)), InvalidArgument);
}

TEST(CertifiedMotion, ThePlannerRepairsASegmentThatSlipsPastAPostBetweenCheckPoints) {
  // Two links with a 1 mm ball at the tip, 0.6 m out; a 0.4 mm post just outside the tip's
  // circle at 0.105 rad, between two 0.01 rad points of the straight motion from 0 to 0.2 rad.
  // The sampled check passes the straight motion; a certified path bends the elbow.
  const auto model = test::planar_arm(2, 0.3, 0.001);
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  const double angle = 0.105;
  world.add_object(object("post", 0.6008 * Vec3(std::cos(angle), std::sin(angle), 0.0),
                          {cylinder(0.0002, 0.02)}));
  CollisionContext ctx(world);
  const VecX a = VecX::Zero(2), b = (VecX(2) << 0.2, 0.0).finished();
  FclBaselineChecker fcl(world);
  ASSERT_TRUE(oracle_touches(fcl, a, b));
  MotionPlanner planner(world, PlanningGroup::all(*model));
  PlannerSettings s;
  s.time_limit_s = 2.0;
  s.conservative_search = false;
  PlannerSettings sampled = s;
  sampled.certify = false;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    s.seed = sampled.seed = seed;
    // The sampled final check takes the straight motion.
    const PlanResult r0 = planner.plan(a, {b}, sampled);
    ASSERT_TRUE(r0.success()) << r0.message;
    EXPECT_EQ(r0.path.size(), 2u);
    const PlanResult r = planner.plan(a, {b}, s);
    ASSERT_TRUE(r.success()) << seed << ": " << r.message;
    EXPECT_TRUE(r.certified);
    EXPECT_GT(r.path.size(), 2u);
    EXPECT_TRUE(certify_path(world, ctx, r.path).certified);
    for (size_t k = 1; k < r.path.size(); ++k)
      EXPECT_FALSE(oracle_touches(fcl, r.path[k - 1], r.path[k])) << seed << " " << k;
  }
}

TEST(CertifiedMotion, ATimedTrajectoryThroughAThinPostIsNotCertified) {
  const auto model = wand();
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  CollisionContext ctx(world);
  const PlanningGroup group = PlanningGroup::all(*model);
  TrajectoryLimits limits = group_limits(*model, group);
  limits.acceleration.setConstant(2.0);
  const std::vector<VecX> path{VecX::Constant(1, 0.0), VecX::Constant(1, 0.2)};
  const TimingResult timed = time_path(group, path, limits);
  ASSERT_TRUE(timed.ok());
  const CubicTrajectory& tr = timed.trajectory;
  // Free without the post.
  EXPECT_TRUE(certify_trajectory(world, ctx, tr, group.positions, path[0]).certified);
  // The post at 0.105 rad; the trajectory's samples 0.01 rad apart (time steps of 0.01 rad at
  // the velocity limit) straddle it.
  const double angle = 0.105;
  world.add_object(object("post", Vec3(0.32 * std::cos(angle), 0.32 * std::sin(angle), 0.0),
                          {cylinder(0.0002, 0.02)}));
  CollisionContext ctx2(world);
  const MotionCertificate m = certify_trajectory(world, ctx2, tr, group.positions, path[0]);
  EXPECT_FALSE(m.certified);
  EXPECT_NEAR(tr.position_at(m.fail_at)[0], angle, 0.01);
  // The oracle: plain FCL at 0.0005 rad steps of the timed curve finds the contact.
  FclBaselineChecker fcl(world);
  bool touches = false;
  const double T = tr.duration();
  for (int k = 0; k <= 4000 && !touches; ++k)
    touches = fcl.in_collision(tr.position_at(T * k / 4000.0));
  EXPECT_TRUE(touches);
  // Certified, time_path pulls the curve in where it is not certified and fails here (the line
  // itself crosses the post).
  TimedPathSettings certified;
  certified.certify = true;
  const TimedPathResult checked = time_path(world, group, path, limits, certified);
  EXPECT_FALSE(checked.ok());
  EXPECT_FALSE(checked.certified);
  EXPECT_THROW((void)certify_trajectory(world, ctx2, tr, {0, 1}, path[0]), InvalidArgument);
}

}  // namespace
}  // namespace armkit
