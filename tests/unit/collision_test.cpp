// CollisionModel, CollisionScene and the allowed-collision matrix on small robots built in code:
// truth tables for every primitive and a mesh against every scene primitive, padding, held objects,
// self collision and the ACM (SRDF, computed and cached, YAML), clearance, and queries from several
// threads.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "armkit/collision/acm.hpp"
#include "armkit/collision/collision_scene.hpp"
#include "armkit/collision/fcl_baseline.hpp"
#include "armkit/model/load.hpp"
#include "armkit/model/srdf.hpp"
#include "collision_test_support.hpp"
#include "scene_data.hpp"
#include "triangle_tests.hpp"

namespace armkit {
namespace {

using test::box;
using test::cylinder;
using test::mesh;
using test::object;
using test::sphere;

// ---------------------------------------------------------------------------------------------
// The slider: a probe link on a prismatic x joint, so that q[0] is the probe's centre x (m).
// Every probe shape reaches 0.05 m in +x from its centre; every scene shape (centred at x = 0.5)
// reaches 0.1 m in -x, so the two touch at q = 0.35 on the line y = z = 0.

RobotModelPtr slider(const Geometry& probe_shape) {
  RobotModelBuilder b("slider", "code");
  Link base;
  base.name = "base";
  b.add_link(base);
  Link probe;
  probe.name = "probe";
  probe.collisions.push_back(probe_shape);
  b.add_link(probe);
  Joint j;
  j.name = "x";
  j.type = JointType::kPrismatic;
  j.axis = Vec3::UnitX();
  j.limits.lower = -2.0;
  j.limits.upper = 2.0;
  j.limits.velocity = 1.0;
  b.add_joint(j, "base", "probe");
  return b.build();
}

struct ProbeKind {
  const char* name;
  Geometry (*make)();
};

Geometry probe_box() {
  return box(Vec3(0.1, 0.1, 0.1));
}
Geometry probe_cylinder() {
  return cylinder(0.05, 0.1);
}
Geometry probe_sphere() {
  return sphere(0.05);
}
Geometry probe_mesh() {
  return mesh(test::cube_stl());
}

const ProbeKind kProbes[] = {{"box", probe_box},
                             {"cylinder", probe_cylinder},
                             {"sphere", probe_sphere},
                             {"mesh", probe_mesh}};

// Scene shapes reaching 0.1 m in -x from their centre (a cylinder with its axis along z).
std::vector<std::pair<const char*, Geometry>> scene_shapes() {
  return {
      {"box", box(Vec3(0.2, 0.2, 0.2))}, {"cylinder", cylinder(0.1, 0.2)}, {"sphere", sphere(0.1)}};
}

// Big scene shapes centred at x = 0.5 that contain a probe centred there.
std::vector<std::pair<const char*, Geometry>> big_scene_shapes() {
  return {
      {"box", box(Vec3(1.0, 1.0, 1.0))}, {"cylinder", cylinder(0.5, 1.0)}, {"sphere", sphere(0.5)}};
}

VecX q1(double x) {
  VecX q(1);
  q[0] = x;
  return q;
}

// An overlap (m) every FCL pair reports as contact.
constexpr double kTouch = 1e-6;

// Both checks agree; returns their answer.
bool checked(const CollisionScene& world, CollisionContext& ctx, const VecX& q,
             const std::string& what) {
  const bool fast = world.in_collision(ctx, q);
  const bool exact = world.in_collision_exact(ctx, q);
  EXPECT_EQ(fast, exact) << what << ": in_collision and in_collision_exact disagree";
  if (exact) {
    EXPECT_TRUE(world.in_collision_conservative(ctx, q))
        << what << ": the conservative check calls a collision free";
  }
  return exact;
}

// The conservative check: a contact is always one, and so is a mesh face lying 1 mm from a box
// face (hundreds of 3 mm leaves touch the box, too many for their triangles), which the exact
// check calls free; 5 cm apart it proves the state free like the others.
TEST(CollisionConservative, ANearMissMayCountAsContactAFarOneNever) {
  const auto model = slider(probe_mesh());
  CollisionScene world(
      std::make_shared<const CollisionModel>(model, AllowedCollisionMatrix(*model)));
  world.add_object(object("obstacle", Vec3(0.5, 0.0, 0.0), {box(Vec3(0.2, 0.2, 0.2))}));
  CollisionContext ctx(world);
  EXPECT_TRUE(world.in_collision_conservative(ctx, q1(0.36)));
  EXPECT_FALSE(checked(world, ctx, q1(0.349), "1 mm apart"));
  EXPECT_TRUE(world.in_collision_conservative(ctx, q1(0.349)));
  EXPECT_FALSE(checked(world, ctx, q1(0.30), "5 cm apart"));
  EXPECT_FALSE(world.in_collision_conservative(ctx, q1(0.30)));
}

TEST(CollisionTruthTable, PrimitiveAndMeshLinksAgainstSceneBoxCylinderSphere) {
  for (const auto& probe : kProbes) {
    const auto model = slider(probe.make());
    for (const auto& [shape_name, shape] : scene_shapes()) {
      const std::string what = std::string(probe.name) + " link vs " + shape_name + " object";
      CollisionScene world(
          std::make_shared<const CollisionModel>(model, AllowedCollisionMatrix(*model)));
      world.add_object(object("obstacle", Vec3(0.5, 0.0, 0.0), {shape}));
      CollisionContext ctx(world);

      EXPECT_TRUE(checked(world, ctx, q1(0.351), what + ", 1 mm overlap")) << what;
      // Touching, up to FCL's GJK tolerance (box-cylinder pairs miss a 0.1 um overlap).
      EXPECT_TRUE(checked(world, ctx, q1(0.35 + kTouch), what + ", touching")) << what;
      EXPECT_TRUE(checked(world, ctx, q1(0.45), what + ", deep overlap")) << what;
      EXPECT_FALSE(checked(world, ctx, q1(0.349), what + ", 1 mm apart")) << what;
      EXPECT_FALSE(checked(world, ctx, q1(-1.0), what + ", far apart")) << what;

      const auto pairs = world.colliding_pairs(ctx, q1(0.36));
      ASSERT_EQ(pairs.size(), 1u) << what;
      EXPECT_EQ(pairs[0].first, "probe") << what;
      EXPECT_EQ(pairs[0].second, "obstacle") << what;
      EXPECT_TRUE(pairs[0].with_scene) << what;
      EXPECT_TRUE(world.colliding_pairs(ctx, q1(0.349)).empty()) << what;
    }
  }
}

TEST(CollisionTruthTable, LinkInsideBigSceneObjectCollides) {
  // FCL treats primitives as solids, so a link (mesh links too) inside one is in collision.
  for (const auto& probe : kProbes) {
    const auto model = slider(probe.make());
    for (const auto& [shape_name, shape] : big_scene_shapes()) {
      const std::string what = std::string(probe.name) + " link inside a " + shape_name;
      CollisionScene world(
          std::make_shared<const CollisionModel>(model, AllowedCollisionMatrix(*model)));
      world.add_object(object("big", Vec3(0.5, 0.0, 0.0), {shape}));
      CollisionContext ctx(world);
      EXPECT_TRUE(checked(world, ctx, q1(0.5), what)) << what;
      const auto pairs = world.colliding_pairs(ctx, q1(0.5));
      ASSERT_EQ(pairs.size(), 1u) << what;
      EXPECT_EQ(pairs[0].second, "big") << what;
    }
  }
}

TEST(CollisionTruthTable, SmallSceneObjectInsidePrimitiveLinkCollides) {
  // The converse of the test above: a small scene object wholly inside a solid primitive link.
  // The exact (FCL) test reports contact; the fast check must agree.
  for (const auto& probe : {kProbes[0], kProbes[1], kProbes[2]}) {
    const auto model = slider(probe.make());
    const std::string what = std::string("small sphere inside a ") + probe.name + " link";
    CollisionScene world(
        std::make_shared<const CollisionModel>(model, AllowedCollisionMatrix(*model)));
    world.add_object(object("pebble", Vec3(0.5, 0.0, 0.0), {sphere(0.01)}));
    CollisionContext ctx(world);
    EXPECT_TRUE(world.in_collision_exact(ctx, q1(0.5))) << what;
    EXPECT_TRUE(world.in_collision(ctx, q1(0.5))) << what << ": the fast check misses it";
    EXPECT_EQ(world.colliding_pairs(ctx, q1(0.5)).size(), 1u) << what;
  }
}

TEST(CollisionPadding, OneMillimetreGapCollidesOnlyWithLargerPadding) {
  for (const auto& probe : kProbes) {
    const auto model = slider(probe.make());
    for (const auto& [shape_name, shape] : scene_shapes()) {
      const std::string what = std::string(probe.name) + " link vs " + shape_name + " object";
      CollisionOptions wide;
      wide.padding = 0.002;
      CollisionScene padded(
          std::make_shared<const CollisionModel>(model, AllowedCollisionMatrix(*model), wide));
      padded.add_object(object("obstacle", Vec3(0.5, 0.0, 0.0), {shape}));
      CollisionContext ctx(padded);
      EXPECT_TRUE(checked(padded, ctx, q1(0.349), what + ", 2 mm padding")) << what;
      EXPECT_EQ(padded.colliding_pairs(ctx, q1(0.349)).size(), 1u) << what;
      EXPECT_FALSE(checked(padded, ctx, q1(0.347), what + ", 3 mm gap, 2 mm padding")) << what;

      CollisionOptions narrow;
      narrow.padding = 0.0005;
      CollisionScene less(
          std::make_shared<const CollisionModel>(model, AllowedCollisionMatrix(*model), narrow));
      less.add_object(object("obstacle", Vec3(0.5, 0.0, 0.0), {shape}));
      CollisionContext ctx2(less);
      EXPECT_FALSE(checked(less, ctx2, q1(0.349), what + ", 0.5 mm padding")) << what;
      EXPECT_TRUE(less.colliding_pairs(ctx2, q1(0.349)).empty()) << what;
    }
  }
}

TEST(CollisionPadding, NegativeOrNanPaddingIsRejected) {
  const auto model = slider(probe_box());
  CollisionOptions o;
  o.padding = -0.001;
  EXPECT_THROW(CollisionModel(model, AllowedCollisionMatrix(*model), o), InvalidArgument);
  o.padding = std::nan("");
  EXPECT_THROW(CollisionModel(model, AllowedCollisionMatrix(*model), o), InvalidArgument);
}

TEST(CollisionModelSetup, AcmOfAnotherRobotIsRejected) {
  const auto model = slider(probe_box());
  const auto arm = test::planar_arm(3);
  EXPECT_THROW(CollisionModel(model, AllowedCollisionMatrix(*arm)), InvalidArgument);
}

// A mesh cache shared by two models: the second model reads no file (the file is gone by then),
// while a model with a cache of its own must read it.
TEST(CollisionModelSetup, ModelsSharingAMeshCacheReadEachFileOnce) {
  const auto file = test::temp_dir("mesh_once") / "cube.stl";
  std::filesystem::copy_file(test::cube_stl(), file,
                             std::filesystem::copy_options::overwrite_existing);
  RobotModelBuilder b("one_mesh");
  Link base;
  base.name = "base";
  base.collisions.push_back(test::mesh(file));
  b.add_link(base);
  const auto robot = b.build();
  auto meshes = std::make_shared<MeshCache>();
  const CollisionModel first(robot, AllowedCollisionMatrix(*robot), {}, meshes);
  std::filesystem::remove(file);
  EXPECT_THROW(CollisionModel(robot, AllowedCollisionMatrix(*robot)), FileError);
  CollisionScene scene(std::make_shared<const CollisionModel>(robot, AllowedCollisionMatrix(*robot),
                                                              CollisionOptions{}, meshes));
  // The cube's surface crosses a box beside it and misses one farther out.
  scene.add_object(object("near", Vec3(0.06, 0.0, 0.0), {box(Vec3(0.04, 0.04, 0.04))}));
  CollisionContext ctx(scene);
  EXPECT_TRUE(scene.in_collision(ctx, VecX(0)));
  scene.remove_object("near");
  scene.add_object(object("far", Vec3(0.2, 0.0, 0.0), {box(Vec3(0.04, 0.04, 0.04))}));
  EXPECT_FALSE(scene.in_collision(ctx, VecX(0)));
}

TEST(CollisionModelSetup, WrongSizeConfigurationIsRejected) {
  const auto model = slider(probe_box());
  CollisionScene world(
      std::make_shared<const CollisionModel>(model, AllowedCollisionMatrix(*model)));
  CollisionContext ctx(world);
  EXPECT_THROW((void)world.in_collision(ctx, VecX::Zero(2)), InvalidArgument);
  EXPECT_THROW((void)world.in_collision_exact(ctx, VecX::Zero(0)), InvalidArgument);
}

// ---------------------------------------------------------------------------------------------
// Held objects, on the two-link planar arm (links 0.3 m along x, 0.04 m square).

TEST(CollisionAttached, HeldBoxMovesWithTheLastLink) {
  const auto model = test::planar_arm(2);
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  // A target just beyond the arm's reach at q = 0 (the arm ends at x = 0.6): x = 0.67 .. 0.71.
  // (Not wholly inside the held box: see SmallSceneObjectInsidePrimitiveLinkCollides.)
  world.add_object(object("target", Vec3(0.69, 0.0, 0.0), {box(Vec3(0.04, 0.04, 0.04))}));
  CollisionContext ctx(world);
  const VecX straight = VecX::Zero(2);
  const VecX turned = (VecX(2) << 1.0, 0.0).finished();
  EXPECT_FALSE(checked(world, ctx, straight, "arm alone"));

  // A 5 cm box held 0.35 m along link2: it spans x = 0.625 .. 0.675 at q = 0.
  Pose X_LO = Pose::Identity();
  X_LO.translation() = Vec3(0.35, 0.0, 0.0);
  world.attach_object(object("held", Vec3::Zero(), {box(Vec3(0.05, 0.05, 0.05))}), "link2", X_LO);
  CollisionContext ctx2(world);
  EXPECT_TRUE(checked(world, ctx2, straight, "held box at the target"));
  EXPECT_TRUE(checked(world, ctx, straight, "an older context sees the change"));
  const auto pairs = world.colliding_pairs(ctx2, straight);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].first, "held");
  EXPECT_EQ(pairs[0].second, "target");
  EXPECT_TRUE(pairs[0].with_scene);
  EXPECT_FALSE(checked(world, ctx2, turned, "held box turned away"));
  EXPECT_EQ(world.object_ids(), (std::vector<std::string>{"target", "held"}));

  // Removing the target frees the straight arm; removing the held box forgets it.
  world.remove_object("target");
  EXPECT_FALSE(checked(world, ctx2, straight, "target removed"));
  world.remove_object("held");
  EXPECT_TRUE(world.object_ids().empty());
  EXPECT_THROW(world.remove_object("held"), InvalidArgument);
  EXPECT_THROW(world.remove_object("never_there"), InvalidArgument);
}

TEST(CollisionAttached, TouchLinksAreNotReported) {
  const auto model = test::planar_arm(2);
  const VecX q = VecX::Zero(2);
  // A 6 cm box around joint 2 overlaps link1 (and link2, its own link, which never counts).
  Pose X_LO = Pose::Identity();
  X_LO.translation() = Vec3(-0.005, 0.0, 0.0);
  const auto grip = object("grip", Vec3::Zero(), {box(Vec3(0.06, 0.06, 0.06))});
  {
    CollisionScene world(
        std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
    world.attach_object(grip, "link2", X_LO);
    CollisionContext ctx(world);
    EXPECT_TRUE(checked(world, ctx, q, "grip overlapping link1"));
    const auto pairs = world.colliding_pairs(ctx, q);
    ASSERT_EQ(pairs.size(), 1u);
    EXPECT_EQ(pairs[0].first, "grip");
    EXPECT_EQ(pairs[0].second, "link1");
    EXPECT_FALSE(pairs[0].with_scene);
  }
  {
    CollisionScene world(
        std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
    world.attach_object(grip, "link2", X_LO, {"link1"});
    CollisionContext ctx(world);
    EXPECT_FALSE(checked(world, ctx, q, "grip with link1 as a touch link"));
    EXPECT_TRUE(world.colliding_pairs(ctx, q).empty());
  }
}

TEST(CollisionAttached, DetachLeavesTheObjectWhereItWas) {
  const auto model = test::planar_arm(2);
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  Pose X_LO = Pose::Identity();
  X_LO.translation() = Vec3(0.35, 0.0, 0.0);
  world.attach_object(object("held", Vec3::Zero(), {box(Vec3(0.05, 0.05, 0.05))}), "link2", X_LO);
  CollisionContext ctx(world);
  const VecX q_detach = (VecX(2) << 0.5, 0.0).finished();
  // Held: no scene, so infinite clearance.
  EXPECT_TRUE(std::isinf(world.scene_clearance(ctx, q_detach)));
  world.detach_object("held", q_detach);
  EXPECT_EQ(world.object_ids(), (std::vector<std::string>{"held"}));
  // Now a scene object 25 mm beyond the end of link2 (x = 0.6 .. 0.625 along the arm).
  EXPECT_NEAR(world.scene_clearance(ctx, q_detach), 0.025, 1e-5);
  EXPECT_FALSE(checked(world, ctx, q_detach, "after detach"));
  // It stays where it was when the arm moves away.
  EXPECT_GT(world.scene_clearance(ctx, VecX::Zero(2)), 0.05);
  // No longer held: detaching again is an error.
  EXPECT_THROW(world.detach_object("held", q_detach), InvalidArgument);
  // It is a scene object now: removable as one.
  world.remove_object("held");
  EXPECT_TRUE(world.object_ids().empty());
}

TEST(CollisionAttached, BadIdsAndLinksAreRejected) {
  const auto model = test::planar_arm(2);
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  const auto cube = object("cube", Vec3(1.0, 1.0, 0.0), {box(Vec3(0.1, 0.1, 0.1))});
  world.add_object(cube);
  EXPECT_THROW(world.add_object(cube), InvalidArgument);
  EXPECT_THROW(world.attach_object(cube, "link2", Pose::Identity()), InvalidArgument);
  auto other = cube;
  other.id = "other";
  EXPECT_THROW(world.attach_object(other, "no_such_link", Pose::Identity()), InvalidArgument);
  EXPECT_THROW(world.attach_object(other, "link2", Pose::Identity(), {"no_such_link"}),
               InvalidArgument);
  auto named_like_link = cube;
  named_like_link.id = "link1";
  EXPECT_THROW(world.add_object(named_like_link), InvalidArgument);
  auto empty = cube;
  empty.id = "empty";
  empty.shapes.clear();
  EXPECT_THROW(world.add_object(empty), InvalidArgument);
  world.attach_object(other, "link2", Pose::Identity());
  EXPECT_THROW(world.attach_object(other, "link1", Pose::Identity()), InvalidArgument);
  EXPECT_THROW(world.detach_object("cube", VecX::Zero(2)), InvalidArgument);  // not held
  EXPECT_EQ(world.object_ids(), (std::vector<std::string>{"cube", "other"}));
}

// ---------------------------------------------------------------------------------------------
// Self collision and the ACM, on the three-link planar arm folded so that link3 crosses link1.

const VecX kFolded = (VecX(3) << 0.0, 2.0, 2.62).finished();

TEST(CollisionSelf, NonAdjacentLinksOverlapUntilAllowed) {
  const auto model = test::planar_arm(3);
  AllowedCollisionMatrix acm = test::structural_acm(*model);
  {
    CollisionScene world(std::make_shared<const CollisionModel>(model, acm));
    CollisionContext ctx(world);
    EXPECT_FALSE(checked(world, ctx, VecX::Zero(3), "straight"));
    EXPECT_TRUE(checked(world, ctx, kFolded, "folded"));
    const auto pairs = world.colliding_pairs(ctx, kFolded);
    ASSERT_EQ(pairs.size(), 1u);
    EXPECT_EQ(pairs[0].first, "link1");
    EXPECT_EQ(pairs[0].second, "link3");
    EXPECT_FALSE(pairs[0].with_scene);
  }
  acm.set(model->link_index("link1"), model->link_index("link3"), AllowedReason::kUser);
  EXPECT_EQ(acm.reason(model->link_index("link3"), model->link_index("link1")),
            AllowedReason::kUser);
  CollisionScene world(std::make_shared<const CollisionModel>(model, acm));
  CollisionContext ctx(world);
  EXPECT_FALSE(checked(world, ctx, kFolded, "folded, pair allowed"));
  EXPECT_TRUE(world.colliding_pairs(ctx, kFolded).empty());
}

TEST(CollisionSelf, AdjacentLinksCollideWithoutTheAcm) {
  const auto model = test::planar_arm(3);
  CollisionScene world(
      std::make_shared<const CollisionModel>(model, AllowedCollisionMatrix(*model)));
  CollisionContext ctx(world);
  // Links overlap at each joint: with nothing allowed every configuration collides.
  EXPECT_TRUE(checked(world, ctx, VecX::Zero(3), "nothing allowed"));
}

TEST(CollisionSelf, SmallLinkInsideAnotherLinkCollides) {
  // A 1 cm sphere on a "tip" link (fixed to link3, at its end) lands wholly inside link1's box
  // (0.04 m square): link3's tip reaches (0.15, 0, 0) at this configuration. link1-link3 is
  // allowed, so the only pair left is tip-link1, a solid sphere inside a solid box.
  const auto model = test::planar_arm(3, 0.3, /*tip_sphere=*/0.01);
  auto acm = test::structural_acm(*model);
  acm.set(model->link_index("link1"), model->link_index("link3"), AllowedReason::kUser);
  CollisionScene world(std::make_shared<const CollisionModel>(model, acm));
  CollisionContext ctx(world);
  const double q2 = std::acos(-0.25);
  const VecX q = (VecX(3) << 0.0, q2, 2.0 * std::numbers::pi - 2.0 * q2).finished();
  EXPECT_TRUE(world.in_collision_exact(ctx, q));
  EXPECT_TRUE(world.in_collision(ctx, q)) << "the fast check misses a link inside a link";
  const auto pairs = world.colliding_pairs(ctx, q);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].first, "link1");
  EXPECT_EQ(pairs[0].second, "tip");
}

// Pairs moved against each other by one or two joints (base/link2: j1, j2; link1/link3: j2, j3;
// link2/link4: j3, j4) get grids of proven cells. Skipping a pair in a proven cell must never
// change an answer, from a cold grid, on two threads filling it at once.
TEST(CollisionSelfGrid, SkippedPairsNeverChangeAnAnswer) {
  const auto model = test::planar_arm(4, 0.3, 0.0, /*mesh_last_link=*/true);
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  constexpr int kPerThread = 6000;
  std::vector<VecX> qs(2 * kPerThread);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-3.1, 3.1);
  for (auto& q : qs) q = (VecX(4) << u(rng), u(rng), u(rng), u(rng)).finished();
  std::vector<int> disagree(2, 0), colliding(2, 0);
  std::vector<std::uint64_t> skips(2, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t)
    threads.emplace_back([&, t] {
      CollisionContext ctx(world);
      for (int k = 0; k < kPerThread; ++k) {
        const VecX& q = qs[static_cast<size_t>(t * kPerThread + k)];
        const bool fast = world.in_collision(ctx, q);
        colliding[static_cast<size_t>(t)] += fast;
        disagree[static_cast<size_t>(t)] += fast != world.in_collision_exact(ctx, q);
      }
      skips[static_cast<size_t>(t)] = ctx.grid_skips();
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(disagree[0] + disagree[1], 0);
  EXPECT_GT(colliding[0] + colliding[1], 1000);
  EXPECT_LT(colliding[0] + colliding[1], 2 * kPerThread - 1000);
  // Random states rarely meet a fine cell eight times, but the coarse cells are proven.
  EXPECT_GT(skips[0] + skips[1], static_cast<std::uint64_t>(kPerThread / 6));
}

// A point check proves a grid cell on its eighth use only (most fine cells a search meets are
// never met again, and a proof costs many plain tests); a motion check proves the cells it
// meets at once. The answers stay the exact check's.
TEST(CollisionSelfGrid, PointChecksProveACellOnItsEighthUse) {
  const auto model = test::planar_arm(3);
  // Folded: link3 near link1, but apart.
  const VecX a = (VecX(3) << 0.3, 1.3, 1.9).finished(), b = (VecX(3) << 0.3, 1.3, 1.91).finished();
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  CollisionContext ctx(world);
  ASSERT_FALSE(world.in_collision_exact(ctx, a));
  ASSERT_FALSE(world.in_collision_exact(ctx, b));
  for (int use = 1; use < 8; ++use) {
    EXPECT_FALSE(world.in_collision(ctx, a));
    EXPECT_EQ(ctx.grid_skips(), 0u) << "use " << use;
  }
  EXPECT_FALSE(world.in_collision(ctx, a));
  EXPECT_GT(ctx.grid_skips(), 0u);

  CollisionScene other(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  CollisionContext octx(other);
  EXPECT_TRUE(other.motion_free(octx, a, b));
  EXPECT_GT(octx.grid_skips(), 0u);
}

// A link against a "gripper" of several parts much smaller than it (five boxes on a hand fixed
// to link3): in_collision finds the parts near link1 with one descent of link1's tree and tests
// only those pairs. Its answers must be the exact check's, and the hand must be in the contacts.
TEST(CollisionSelf, ALinkAgainstManySmallGripperPartsMatchesTheExactCheck) {
  const auto model = test::planar_arm(3, 0.3, 0.0, false, /*hand_boxes=*/5);
  auto acm = test::structural_acm(*model);
  acm.set(model->link_index("link1"), model->link_index("link3"), AllowedReason::kUser);
  CollisionScene world(std::make_shared<const CollisionModel>(model, acm));
  CollisionContext ctx(world);
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-3.1, 3.1);
  int disagree = 0, colliding = 0, with_hand = 0;
  for (int k = 0; k < 6000; ++k) {
    const VecX q = (VecX(3) << u(rng), u(rng), u(rng)).finished();
    const bool fast = world.in_collision(ctx, q);
    disagree += fast != world.in_collision_exact(ctx, q);
    colliding += fast;
    if (fast)
      for (const auto& pair : world.colliding_pairs(ctx, q))
        with_hand += pair.first == "hand" || pair.second == "hand";
  }
  EXPECT_EQ(disagree, 0);
  EXPECT_GT(with_hand, 100) << "too few contacts with the hand to test it";
  EXPECT_LT(colliding, 5500);
}

// Through a contact: link3 folds back onto link1 in 1e-4 rad steps; cells near the contact
// cannot be proven, and every answer matches the exact check.
TEST(CollisionSelfGrid, AContactSweptFinelyMatchesTheExactCheck) {
  const auto model = test::planar_arm(3);
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  CollisionContext ctx(world);
  int changes = 0, disagree = 0;
  bool last = false;
  for (int k = 0; k <= 20000; ++k) {
    const double q3 = 2.2 + 1e-4 * k;  // link3 swings back past link1
    const VecX q = (VecX(3) << 0.3, 1.3, q3).finished();
    const bool fast = world.in_collision(ctx, q);
    disagree += fast != world.in_collision_exact(ctx, q);
    if (k > 0 && fast != last) ++changes;
    last = fast;
  }
  EXPECT_EQ(disagree, 0);
  EXPECT_GE(changes, 1) << "the sweep never reaches the contact";
  EXPECT_GT(ctx.grid_skips(), 0u);
}

// The leaves' exact test of a mesh against a solid box or ball gives FCL's answer: random
// triangles (one-triangle STL files) around a box and a ball, both answers common.
// A spatial arm: five revolute joints on different axes (one oblique), a prismatic finger,
// boxes, cylinders, a ball and a mesh, so that a segment moves links in three dimensions
// against each other and against the scene.
RobotModelPtr spatial_arm() {
  RobotModelBuilder b("spatial", "code");
  const auto at = [](double x, double y, double z) { return test::translation(Vec3(x, y, z)); };
  const auto add_link = [&](const std::string& name, Geometry g) {
    Link l;
    l.name = name;
    l.collisions.push_back(std::move(g));
    b.add_link(l);
  };
  add_link("base", box(Vec3(0.1, 0.1, 0.1)));
  add_link("l1", cylinder(0.03, 0.2, at(0, 0, 0.1)));
  add_link("l2", box(Vec3(0.3, 0.04, 0.04), at(0.15, 0, 0)));
  add_link("l3", box(Vec3(0.25, 0.035, 0.035), at(0.125, 0, 0)));
  add_link("l4", sphere(0.03));
  add_link("l5", mesh(test::cube_stl(), Vec3(0.5, 0.3, 0.3), at(0.05, 0, 0)));
  add_link("finger", box(Vec3(0.02, 0.02, 0.06), at(0, 0, 0.03)));
  struct J {
    const char* name;
    const char* parent;
    const char* child;
    Vec3 axis;
    Pose X;
    JointType type;
  };
  const J joints[] = {
      {"j1", "base", "l1", Vec3::UnitZ(), at(0, 0, 0.05), JointType::kRevolute},
      {"j2", "l1", "l2", Vec3::UnitY(), at(0, 0, 0.2), JointType::kRevolute},
      {"j3", "l2", "l3", Vec3(0.3, 1.0, 0.2).normalized(), at(0.3, 0, 0), JointType::kRevolute},
      {"j4", "l3", "l4", Vec3::UnitX(), at(0.25, 0, 0), JointType::kRevolute},
      {"j5", "l4", "l5", Vec3::UnitZ(), at(0.03, 0, 0), JointType::kRevolute},
      {"slide", "l5", "finger", Vec3::UnitY(), at(0.08, 0, 0.02), JointType::kPrismatic},
  };
  for (const auto& d : joints) {
    Joint j;
    j.name = d.name;
    j.type = d.type;
    j.axis = d.axis;
    j.X_PJ = d.X;
    j.limits.lower = d.type == JointType::kPrismatic ? -0.03 : -std::numbers::pi;
    j.limits.upper = d.type == JointType::kPrismatic ? 0.03 : std::numbers::pi;
    j.limits.velocity = 1.0;
    b.add_joint(j, d.parent, d.child);
  }
  return b.build();
}

TEST(CollisionMotion, AProvenSegmentIsFreeAtEveryPoint) {
  const auto model = spatial_arm();
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 16; ++k) {
    const Vec3 p(0.7 * u(rng), 0.7 * u(rng), 0.35 + 0.35 * u(rng));
    world.add_object(object("o" + std::to_string(k), p,
                            {k % 3 == 0   ? box(Vec3(0.08, 0.05, 0.12))
                             : k % 3 == 1 ? sphere(0.04)
                                          : cylinder(0.03, 0.15)}));
  }
  Pose X_LO = Pose::Identity();
  X_LO.translation() = Vec3(0.12, 0.0, 0.0);
  world.attach_object(object("held", Vec3::Zero(), {box(Vec3(0.04, 0.04, 0.04))}), "l5", X_LO);
  CollisionContext ctx(world);
  const int n = model->num_positions();
  int proven = 0, short_ones = 0, short_proven = 0, wrong = 0, slides_proven = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    // The finger (the last entry) slides in one trial of four: the bound is for turning joints,
    // so those segments are never proven.
    const bool slide = trial % 4 == 0;
    VecX a(n), dir(n);
    for (int i = 0; i < n; ++i) {
      a[i] = i == n - 1 ? 0.03 * u(rng) : 3.0 * u(rng);
      dir[i] = i == n - 1 ? (slide ? 0.1 * u(rng) : 0.0) : u(rng);
    }
    // Lengths from 0.005 rad to 0.5 rad (∞-norm), most of them short.
    const double length = 0.005 * std::pow(100.0, 0.5 * (u(rng) + 1.0));
    const VecX b = a + length * dir / dir.cwiseAbs().maxCoeff();
    const bool is_short = length < 0.05;
    short_ones += is_short && !slide;
    if (!world.motion_free(ctx, a, b)) continue;
    slides_proven += slide;
    ++proven;
    short_proven += is_short;
    for (int s = 0; s <= 200; ++s) wrong += world.in_collision(ctx, a + (s / 200.0) * (b - a));
  }
  // Segments that end in a contact, the other end up to 0.3 rad away: the middle is free of it,
  // so only the growth of the trees can tell (measured: with the growth a fifth of the bound,
  // 411 of these 500 are wrongly proven).
  int contacts = 0;
  while (contacts < 500) {
    VecX c(n), dir(n);
    for (int i = 0; i < n; ++i) {
      c[i] = i == n - 1 ? 0.03 * u(rng) : 3.0 * u(rng);
      dir[i] = i == n - 1 ? 0.1 * u(rng) : u(rng);
    }
    if (!world.in_collision(ctx, c)) continue;
    ++contacts;
    const double length = 0.005 * std::pow(60.0, 0.5 * (u(rng) + 1.0));
    dir[n - 1] = 0.0;
    wrong += world.motion_free(ctx, c, c + length * dir / dir.cwiseAbs().maxCoeff());
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(slides_proven, 0);
  // Not vacuous: a good part of the segments, most of the short ones, are proven.
  EXPECT_GT(proven, 600) << short_proven << " of " << short_ones << " short";
  EXPECT_GT(short_proven, short_ones / 3) << proven;
  // Bad input: a wrong size is a wiring bug; a non-finite end proves nothing.
  EXPECT_THROW((void)world.motion_free(ctx, VecX::Zero(n), VecX::Zero(n + 1)), InvalidArgument);
  VecX bad = VecX::Zero(n);
  bad[0] = std::nan("");
  EXPECT_FALSE(world.motion_free(ctx, VecX::Zero(n), bad));
}

TEST(CollisionMotion, ASegmentThroughAnObstacleIsNeverProven) {
  const auto model = test::planar_arm(2);
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  // A post at x = 0.45 on the arm's straight line: j1 from -0.5 to 0.5 sweeps the arm through it.
  world.add_object(object("post", Vec3(0.45, 0.0, 0.0), {cylinder(0.02, 0.2)}));
  CollisionContext ctx(world);
  const VecX a = (VecX(2) << -0.5, 0.0).finished(), b = (VecX(2) << 0.5, 0.0).finished();
  EXPECT_FALSE(world.in_collision(ctx, a));
  EXPECT_FALSE(world.in_collision(ctx, b));
  EXPECT_FALSE(world.motion_free(ctx, a, b));
  // Away from the post, the same sweep is proven.
  const VecX c = (VecX(2) << 0.6, 0.0).finished(), d = (VecX(2) << 0.7, 0.0).finished();
  EXPECT_TRUE(world.motion_free(ctx, c, d));
  const auto motions = ctx.motion_checks();
  EXPECT_EQ(motions, 2u);
  // A third link folded back onto the first: every segment over a self contact is unproven.
  const auto arm3 = test::planar_arm(3);
  CollisionScene bare(std::make_shared<const CollisionModel>(arm3, test::structural_acm(*arm3)));
  CollisionContext bctx(bare);
  int contacts = 0;
  for (double t = -3.0; t <= 3.0; t += 0.05) {
    const VecX q = (VecX(3) << 0.0, 2.6, t).finished();
    if (!bare.in_collision(bctx, q)) continue;
    ++contacts;
    const VecX lo = (VecX(3) << 0.0, 2.6, t - 0.1).finished();
    const VecX hi = (VecX(3) << 0.0, 2.6, t + 0.1).finished();
    EXPECT_FALSE(bare.motion_free(bctx, lo, hi)) << t;
  }
  EXPECT_GT(contacts, 0);
}

TEST(CollisionExactLeaves, TriangleAgainstBoxAndBallMatchesFcl) {
  const auto dir = test::temp_dir("triangles");
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.12, 0.12);
  const Vec3 half(0.05, 0.04, 0.03);
  const double radius = 0.05;
  int disagree = 0, box_hits = 0, ball_hits = 0;
  constexpr int kTriangles = 400;
  for (int k = 0; k < kTriangles; ++k) {
    collision_detail::Triangle t{Vec3(u(rng), u(rng), u(rng)), Vec3(u(rng), u(rng), u(rng)),
                                 Vec3(u(rng), u(rng), u(rng))};
    // Small triangles too, so that some lie wholly inside.
    if (k % 2 == 1)
      for (size_t i = 1; i < 3; ++i) t[i] = t[0] + 0.2 * (t[i] - t[0]);
    const auto file = dir / ("t" + std::to_string(k) + ".stl");
    {
      std::ofstream out(file);
      out << std::setprecision(17) << "solid t\n  facet normal 0 0 1\n    outer loop\n";
      for (const auto& v : t)
        out << "      vertex " << v.x() << " " << v.y() << " " << v.z() << "\n";
      out << "    endloop\n  endfacet\nendsolid t\n";
    }
    const Geometry m = mesh(file);
    const bool box_fcl = shapes_touch(m, Pose::Identity(), box(2.0 * half), Pose::Identity());
    const bool ball_fcl = shapes_touch(m, Pose::Identity(), sphere(radius), Pose::Identity());
    disagree += box_fcl != collision_detail::triangle_meets_box(t, half);
    disagree += ball_fcl != collision_detail::triangle_meets_ball(t, radius);
    box_hits += box_fcl;
    ball_hits += ball_fcl;
  }
  EXPECT_EQ(disagree, 0);
  EXPECT_GT(box_hits, kTriangles / 10);
  EXPECT_LT(box_hits, kTriangles - kTriangles / 10);
  EXPECT_GT(ball_hits, kTriangles / 10);
  EXPECT_LT(ball_hits, kTriangles - kTriangles / 10);
}

// A mesh link (the cube mesh, 12 triangles) against scene boxes and balls on random
// configurations: the leaves' exact test, and FCL where many leaves touch, agree with FCL on
// every pair.
// On random configurations of a 3-link arm (joints in ±3.1 rad): how many answers of
// in_collision differ from in_collision_exact, and how many configurations collide.
std::pair<int, int> compare_with_exact(const CollisionScene& world, std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(-3.1, 3.1);
  CollisionContext ctx(world);
  int disagree = 0, colliding = 0;
  for (int k = 0; k < n; ++k) {
    const VecX q = (VecX(3) << u(rng), u(rng), u(rng)).finished();
    const bool fast = world.in_collision(ctx, q);
    colliding += fast;
    disagree += fast != world.in_collision_exact(ctx, q);
    // The conservative check may call a free state colliding, never the other way round.
    disagree += fast && !world.in_collision_conservative(ctx, q);
  }
  return {disagree, colliding};
}

TEST(CollisionExactLeaves, MeshLinkAgainstBoxesAndBallsMatchesTheExactCheck) {
  const auto model = test::planar_arm(3, 0.3, 0.0, /*mesh_last_link=*/true);
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  // Small objects, so that few leaves touch them and the leaves decide (a large one goes to FCL).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3.1, 3.1), radius(0.3, 0.85);
  for (int k = 0; k < 24; ++k) {
    const double a = u(rng), r = radius(rng);
    const Vec3 at(r * std::cos(a), r * std::sin(a), 0.0);
    world.add_object(object("o" + std::to_string(k), at,
                            {k % 2 == 0 ? box(Vec3(0.012, 0.008, 0.01)) : sphere(0.006)}));
  }
  const auto [disagree, colliding] = compare_with_exact(world, rng, 5000);
  EXPECT_EQ(disagree, 0);
  EXPECT_GT(colliding, 250);
  EXPECT_LT(colliding, 4750);
}

TEST(CollisionExactLeaves, MeshLinkDeepInsidePrimitivesMatchesTheExactCheck) {
  // Boxes, cylinders and balls larger than the link's leaves, often wholly around parts of the
  // mesh: a tree node inside a primitive decides the contact without FCL.
  const auto model = test::planar_arm(3, 0.3, 0.0, /*mesh_last_link=*/true);
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-3.1, 3.1), radius(0.3, 0.85), size(0.03, 0.12);
  for (int k = 0; k < 12; ++k) {
    const double a = u(rng), r = radius(rng), d = size(rng);
    const Vec3 at(r * std::cos(a), r * std::sin(a), 0.0);
    const Geometry g = k % 3 == 0   ? box(Vec3(d, 0.7 * d, 0.2))
                       : k % 3 == 1 ? cylinder(0.5 * d, 0.2)
                                    : sphere(0.5 * d);
    world.add_object(object("o" + std::to_string(k), at, {g}));
  }
  const auto [disagree, colliding] = compare_with_exact(world, rng, 5000);
  EXPECT_EQ(disagree, 0);
  EXPECT_GT(colliding, 500);
  EXPECT_LT(colliding, 4500);
}

TEST(CollisionAcm, FromSrdfDisablesPairs) {
  const auto model = test::planar_arm(3);
  const std::string xml = R"(<?xml version="1.0"?>
<robot name="planar3">
  <disable_collisions link1="link1" link2="link3" reason="Never"/>
  <disable_collisions link1="base" link2="link2" reason="User"/>
</robot>
)";
  const Srdf srdf = load_srdf_string(xml, "planar3.srdf");
  const auto acm = AllowedCollisionMatrix::from_srdf(*model, srdf);
  const int base = model->link_index("base"), l1 = model->link_index("link1"),
            l2 = model->link_index("link2"), l3 = model->link_index("link3");
  EXPECT_EQ(acm.reason(l1, l3), AllowedReason::kNever);
  EXPECT_EQ(acm.reason(base, l2), AllowedReason::kUser);
  EXPECT_EQ(acm.reason(base, l1), AllowedReason::kAdjacent);  // structural pairs come too
  EXPECT_EQ(acm.reason(l2, l3), AllowedReason::kAdjacent);
  EXPECT_FALSE(acm.allowed(base, l3));
  EXPECT_EQ(acm.num_allowed(), 5);
  CollisionScene world(std::make_shared<const CollisionModel>(model, acm));
  CollisionContext ctx(world);
  EXPECT_FALSE(checked(world, ctx, kFolded, "folded, SRDF allows link1-link3"));

  // The same from a Srdf built in code.
  Srdf code;
  code.robot_name = "planar3";
  code.disabled_collisions.push_back({"link3", "link1", "Never", {"code", 1, 0}});
  const auto acm2 = AllowedCollisionMatrix::from_srdf(*model, code);
  EXPECT_EQ(acm2.reason(l1, l3), AllowedReason::kNever);
  EXPECT_EQ(acm2.num_allowed(), 4);
}

TEST(CollisionAcm, UnknownSrdfLinkIsAParseErrorAtItsLine) {
  const auto model = test::planar_arm(3);
  const std::string xml = R"(<?xml version="1.0"?>
<robot name="planar3">
  <disable_collisions link1="link1" link2="link3" reason="Never"/>
  <disable_collisions link1="link1" link2="gripper" reason="Never"/>
</robot>
)";
  const Srdf srdf = load_srdf_string(xml, "planar3.srdf");
  try {
    (void)AllowedCollisionMatrix::from_srdf(*model, srdf);
    FAIL() << "expected ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.where().line, 4) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("planar3.srdf:4", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("gripper"), std::string::npos) << e.what();
  }
}

TEST(CollisionAcm, ComputedMatrixIsCachedAndRoundTrips) {
  const auto model = test::planar_arm(3);
  const auto dir = test::temp_dir("acm_cache");
  std::filesystem::remove_all(dir);
  AcmComputeOptions o;
  o.samples = 300;
  o.cache_dir = dir;
  const auto acm = compute_acm(model, o);
  const int base = model->link_index("base"), l1 = model->link_index("link1"),
            l2 = model->link_index("link2"), l3 = model->link_index("link3");
  EXPECT_EQ(acm.reason(base, l1), AllowedReason::kAdjacent);
  EXPECT_EQ(acm.reason(l1, l2), AllowedReason::kAdjacent);
  EXPECT_EQ(acm.reason(l2, l3), AllowedReason::kAdjacent);
  // link1 and link3 can cross (see kFolded): never allowed as "never colliding".
  EXPECT_FALSE(acm.allowed(l1, l3));

  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0].extension(), ".yaml");
  // The name is the model's hash alone: 16 hex digits.
  EXPECT_EQ(files[0].stem().string().size(), 16u) << files[0];
  EXPECT_EQ(files[0].stem().string().find_first_not_of("0123456789abcdef"), std::string::npos)
      << files[0];

  // The second call reads the file: what it returns comes from the file, not from sampling.
  const auto again = compute_acm(model, o);
  for (int a = 0; a < model->num_links(); ++a)
    for (int b = 0; b < model->num_links(); ++b)
      EXPECT_EQ(again.reason(a, b), acm.reason(a, b)) << a << " " << b;
  {
    std::ofstream out(files[0]);
    out << "disable_collisions:\n  - {link1: link1, link2: link3, reason: User}\n# end\n";
  }
  const auto from_file = compute_acm(model, o);
  EXPECT_EQ(from_file.num_allowed(), 1);
  EXPECT_EQ(from_file.reason(l1, l3), AllowedReason::kUser);
  {
    // A file cut short (no end marker: a writer stopped half-way) is not used.
    std::ofstream out(files[0]);
    out << "disable_collisions:\n  - {link1: link1, link2: link3, reason: User}\n";
  }
  EXPECT_EQ(compute_acm(model, o).num_allowed(), acm.num_allowed());
  // Without the cache it samples again.
  AcmComputeOptions no_cache = o;
  no_cache.use_cache = false;
  EXPECT_EQ(compute_acm(model, no_cache).num_allowed(), acm.num_allowed());

  // to_yaml / from_yaml.
  const auto back = AllowedCollisionMatrix::from_yaml(*model, acm.to_yaml(), "acm.yaml");
  EXPECT_EQ(back.num_allowed(), acm.num_allowed());
  for (int a = 0; a < model->num_links(); ++a)
    for (int b = 0; b < model->num_links(); ++b)
      EXPECT_EQ(back.reason(a, b), acm.reason(a, b)) << a << " " << b;
  EXPECT_THROW((void)AllowedCollisionMatrix::from_yaml(
                   *model, "disable_collisions:\n  - {link1: link1, link2: nope}\n", "x.yaml"),
               ParseError);
  std::filesystem::remove_all(dir);
}

// Two links with boxes on a revolute joint, the robot and the moving link named as given.
RobotModelPtr two_box_robot(const std::string& robot, const std::string& link) {
  const std::string xml = "<robot name=\"" + robot + R"("><link name="base"><collision><geometry>
<box size="0.1 0.1 0.1"/></geometry></collision></link>
<link name=")" + link + R"("><collision><origin xyz="0.5 0 0"/><geometry><box size="0.2 0.05 0.05"/>
</geometry></collision></link>
<link name="tip"><collision><origin xyz="0.3 0 0"/><geometry><box size="0.1 0.05 0.05"/>
</geometry></collision></link>
<joint name="j1" type="revolute"><parent link="base"/><child link=")" +
                          link + R"("/>
<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<joint name="j2" type="revolute"><parent link=")" +
                          link + R"("/><child link="tip"/>
<origin xyz="0.6 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
</joint></robot>)";
  return load_urdf_string(xml, "two_box.urdf");
}

std::vector<std::filesystem::path> files_under(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path());
  return files;
}

// The cache file's name holds no text of the model: a robot named "../../../x" writes into the
// cache folder (the default one, under $XDG_CACHE_HOME) and nowhere else.
TEST(CollisionAcm, CacheFileNameIsAHashInsideTheCacheFolder) {
  const auto root = test::temp_dir("acm_name");
  std::filesystem::remove_all(root);
  const auto cache = root / "a" / "b" / "c" / "cache";
  std::filesystem::create_directories(cache);
  const char* old = std::getenv("XDG_CACHE_HOME");
  const std::string saved = old ? old : "";
  ::setenv("XDG_CACHE_HOME", cache.c_str(), 1);
  AcmComputeOptions o;
  o.samples = 50;
  const auto acm = compute_acm(two_box_robot("../../../x", "link1"), o);
  if (old)
    ::setenv("XDG_CACHE_HOME", saved.c_str(), 1);
  else
    ::unsetenv("XDG_CACHE_HOME");
  const auto files = files_under(root);
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0].parent_path(), cache / "armkit" / "acm") << files[0];
  EXPECT_GT(acm.num_allowed(), 0);
  std::filesystem::remove_all(root);
}

// A link name that is YAML syntax ("[weird]") reads back from the cache: the second run uses the
// file and gives the same matrix; a damaged cache file is recomputed and rewritten, never an error.
TEST(CollisionAcm, CacheWorksForAnyLinkNameAndSurvivesADamagedFile) {
  const auto dir = test::temp_dir("acm_weird");
  std::filesystem::remove_all(dir);
  const auto model = two_box_robot("weird", "[weird]");
  AcmComputeOptions o;
  o.samples = 50;
  o.cache_dir = dir;
  const auto first = compute_acm(model, o);
  const auto files = files_under(dir);
  ASSERT_EQ(files.size(), 1u);
  const auto again = compute_acm(model, o);
  EXPECT_EQ(again.num_allowed(), first.num_allowed());
  for (int a = 0; a < model->num_links(); ++a)
    for (int b = 0; b < model->num_links(); ++b)
      EXPECT_EQ(again.reason(a, b), first.reason(a, b)) << a << " " << b;
  // The file is read, not recomputed: a user entry written into it comes back.
  const int base = model->link_index("base"), tip = model->link_index("tip");
  {
    std::ofstream out(files[0]);
    out << "disable_collisions:\n  - {link1: base, link2: tip, reason: User}\n# end\n";
  }
  EXPECT_EQ(compute_acm(model, o).reason(base, tip), AllowedReason::kUser);
  {
    std::ofstream out(files[0]);
    out << "disable_collisions:\n  - {link1: [weird], link2: base}\n# end\n";
  }
  const auto rewritten = compute_acm(model, o);
  EXPECT_EQ(rewritten.num_allowed(), first.num_allowed());
  EXPECT_EQ(compute_acm(model, o).num_allowed(), first.num_allowed());
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Clearance.

TEST(CollisionClearance, SphereLinkToBox) {
  const auto model = slider(probe_sphere());
  CollisionScene world(
      std::make_shared<const CollisionModel>(model, AllowedCollisionMatrix(*model)));
  CollisionContext ctx(world);
  EXPECT_TRUE(std::isinf(world.scene_clearance(ctx, q1(0.0))));
  world.add_object(object("wall", Vec3(0.5, 0.0, 0.0), {box(Vec3(0.2, 0.2, 0.2))}));
  EXPECT_NEAR(world.scene_clearance(ctx, q1(0.25)), 0.1, 1e-6);
  EXPECT_NEAR(world.scene_clearance(ctx, q1(0.30)), 0.05, 1e-6);
  // Touching (up to the rounding of 0.35 + 0.05) and penetrating.
  EXPECT_NEAR(world.scene_clearance(ctx, q1(0.35)), 0.0, 1e-12);
  EXPECT_EQ(world.scene_clearance(ctx, q1(0.35 + kTouch)), 0.0);
  EXPECT_EQ(world.scene_clearance(ctx, q1(0.40)), 0.0);
  // The nearest of several objects.
  world.add_object(object("ball", Vec3(-0.5, 0.0, 0.0), {sphere(0.1)}));
  EXPECT_NEAR(world.scene_clearance(ctx, q1(-0.2)), 0.15, 1e-6);
}

// ---------------------------------------------------------------------------------------------
// Threads: one world, a context per thread.

TEST(CollisionThreads, TwoThreadsMatchASingleThreadedPass) {
  const auto model = test::planar_arm(3, 0.3, 0.0, /*mesh_last_link=*/true);
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  world.add_object(object("wall", Vec3(0.45, 0.2, 0.0), {box(Vec3(0.05, 0.3, 0.2))}));
  world.add_object(object("post", Vec3(-0.3, -0.3, 0.0), {cylinder(0.05, 0.3)}));
  world.add_object(object("ball", Vec3(0.0, 0.5, 0.0), {sphere(0.08)}));
  constexpr int kPerThread = 2000;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<VecX> qs(2 * kPerThread);
  for (auto& q : qs) q = (VecX(3) << u(rng), u(rng), u(rng)).finished();

  std::vector<char> serial(qs.size());
  int colliding = 0;
  {
    CollisionContext ctx(world);
    for (size_t i = 0; i < qs.size(); ++i) {
      serial[i] = world.in_collision(ctx, qs[i]) ? 1 : 0;
      colliding += serial[i];
    }
    int disagree = 0;
    for (size_t i = 0; i < qs.size(); ++i)
      disagree += (world.in_collision_exact(ctx, qs[i]) ? 1 : 0) != serial[i];
    EXPECT_EQ(disagree, 0);
  }
  // Both answers are common, or the comparison says little.
  EXPECT_GT(colliding, 200);
  EXPECT_LT(colliding, static_cast<int>(qs.size()) - 200);

  std::vector<char> parallel(qs.size(), 2);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t)
    threads.emplace_back([&, t] {
      CollisionContext ctx(world);
      for (int k = 0; k < kPerThread; ++k) {
        const size_t i = static_cast<size_t>(t * kPerThread + k);
        parallel[i] = world.in_collision(ctx, qs[i]) ? 1 : 0;
        // The exact check too: meshes (shared BVHs) and primitives.
        if ((world.in_collision_exact(ctx, qs[i]) ? 1 : 0) != parallel[i]) parallel[i] = 3;
      }
    });
  for (auto& th : threads) th.join();
  int differ = 0;
  for (size_t i = 0; i < qs.size(); ++i) differ += parallel[i] != serial[i];
  EXPECT_EQ(differ, 0);
}

// Two scenes of one shared model, one with a wall and one without: one context used on both in
// turn answers as a context of each scene's own, and the wall shows in the answers.
TEST(CollisionScenes, ScenesOfOneModelShareItAndAContext) {
  const auto robot = test::planar_arm(4, 0.3, 0.0, /*mesh_last_link=*/true);
  const auto model = std::make_shared<const CollisionModel>(robot, test::structural_acm(*robot));
  CollisionScene walled(model), empty(model);
  walled.add_object(object("wall", Vec3(0.45, 0.0, 0.0), {box(Vec3(0.05, 0.6, 0.2))}));
  EXPECT_EQ(&walled.collision_model(), &empty.collision_model());
  EXPECT_EQ(walled.object_ids(), std::vector<std::string>{"wall"});
  EXPECT_TRUE(empty.object_ids().empty());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-3.1, 3.1);
  CollisionContext shared(walled), own_walled(walled), own_empty(empty);
  int differ = 0, wall_only = 0;
  for (int k = 0; k < 3000; ++k) {
    const VecX q = (VecX(4) << u(rng), u(rng), u(rng), u(rng)).finished();
    const bool a = walled.in_collision(shared, q);
    const bool b = empty.in_collision(shared, q);
    differ += a != walled.in_collision(own_walled, q);
    differ += b != empty.in_collision(own_empty, q);
    differ += a != walled.in_collision_exact(own_walled, q);
    wall_only += a && !b;
  }
  EXPECT_EQ(differ, 0);
  EXPECT_GT(wall_only, 100);
  // A context of another robot's scene is refused.
  const auto other = test::planar_arm(2);
  CollisionScene elsewhere(
      std::make_shared<const CollisionModel>(other, test::structural_acm(*other)));
  CollisionContext wrong(elsewhere);
  try {
    (void)walled.in_collision(wrong, VecX::Zero(4));
    ADD_FAILURE() << "no error for a context of another robot";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("the context was made for the robot"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace armkit

namespace armkit {
namespace {

TEST(CollisionFclBaseline, AgreesWithTheExactCheck) {
  const auto model = test::planar_arm(3, 0.3, 0.0, /*mesh_last_link=*/true);
  CollisionScene world(std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  world.add_object(test::object("wall", Vec3(0.45, 0.2, 0.0), {test::box(Vec3(0.05, 0.3, 0.2))}));
  world.add_object(test::object("post", Vec3(-0.3, -0.3, 0.0), {test::cylinder(0.05, 0.3)}));
  FclBaselineChecker baseline(world);
  CollisionContext ctx(world);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  int colliding = 0;
  for (int k = 0; k < 2000; ++k) {
    const VecX q = (VecX(3) << u(rng), u(rng), u(rng)).finished();
    const bool exact = world.in_collision_exact(ctx, q);
    ASSERT_EQ(baseline.in_collision(q), exact) << q.transpose();
    colliding += exact;
  }
  EXPECT_GT(colliding, 100);
  EXPECT_LT(colliding, 1900);
  EXPECT_THROW((void)baseline.in_collision(VecX::Zero(2)), InvalidArgument);
}

// ---------------------------------------------------------------------------------------------
// The pair descent of two sphere trees against every pair of their leaves.

/// A nested sphere tree over random leaf balls (each parent holds its children's balls).
collision_detail::RobotGeom random_tree(std::mt19937_64& rng, int leaves, double spread) {
  using Node = collision_detail::SphereTree::Node;
  std::uniform_real_distribution<double> u(-spread, spread);
  std::vector<Node> nodes;
  std::vector<collision_detail::Sphere> balls;
  for (int k = 0; k < leaves; ++k)
    balls.push_back({Vec3(u(rng), u(rng), 0.2 * u(rng)), collision_detail::kLeafRadius});
  // Median splits on the widest axis, parents made after their children.
  const std::function<int(std::vector<collision_detail::Sphere>)> build =
      [&](std::vector<collision_detail::Sphere> part) {
        const int id = static_cast<int>(nodes.size());
        nodes.emplace_back();
        if (part.size() == 1) {
          nodes[static_cast<size_t>(id)].s = part[0];
          return id;
        }
        Vec3 lo = part[0].c, hi = part[0].c;
        for (const auto& b : part) {
          lo = lo.cwiseMin(b.c);
          hi = hi.cwiseMax(b.c);
        }
        int axis = 0;
        (hi - lo).maxCoeff(&axis);
        std::sort(part.begin(), part.end(),
                  [&](const auto& x, const auto& y) { return x.c[axis] < y.c[axis]; });
        const auto mid = part.begin() + static_cast<long>(part.size() / 2);
        const int left = build({part.begin(), mid});
        const int right = build({mid, part.end()});
        const auto& l = nodes[static_cast<size_t>(left)].s;
        const auto& r = nodes[static_cast<size_t>(right)].s;
        const Vec3 c = 0.5 * (l.c + r.c);
        Node& n = nodes[static_cast<size_t>(id)];
        n.s = {c, std::max((l.c - c).norm() + l.r, (r.c - c).norm() + r.r) * (1.0 + 1e-12)};
        n.left = left;
        n.right = right;
        return id;
      };
  build(balls);
  collision_detail::RobotGeom g;
  g.nodes = collision_detail::SharedNodes(std::move(nodes));
  g.bound = g.nodes.front().s;
  return g;
}

TEST(CollisionTreePairs, DescentFindsATouchingPairExactlyWhenAnyTwoLeavesTouch) {
  std::mt19937_64 rng(5);
  const auto a = random_tree(rng, 60, 0.05), b = random_tree(rng, 45, 0.04);
  std::uniform_real_distribution<double> shift(-0.12, 0.12), angle(-3.0, 3.0);
  int touching = 0, apart = 0;
  for (int k = 0; k < 400; ++k) {
    const Pose X_ab = Eigen::Translation3d(shift(rng), shift(rng), 0.3 * shift(rng)) *
                      Eigen::AngleAxisd(angle(rng), Vec3(0.3, -0.5, 1.0).normalized());
    // A growth that rises with the distance from an axis, as a joint's turn does.
    const double turn = k % 2 == 0 ? 0.0 : 0.05;
    auto grow = [&](const collision_detail::Sphere& sa, const collision_detail::Sphere& sb) {
      return turn * (std::hypot(sa.c.x(), sa.c.y()) + sa.r + sb.r);
    };
    bool any = false;
    for (size_t i = 0; i < a.nodes.size() && !any; ++i)
      for (size_t j = 0; j < b.nodes.size() && !any; ++j) {
        const auto& na = a.nodes[i];
        const auto& nb = b.nodes[j];
        if (na.left >= 0 || nb.left >= 0) continue;
        const double r = na.s.r + nb.s.r + 0.001 + grow(na.s, nb.s);
        any = (na.s.c - X_ab * nb.s.c).squaredNorm() <= r * r;
      }
    EXPECT_EQ(collision_detail::grown_trees_touch(a, b, X_ab, 0.001, grow), any) << "pose " << k;
    // The same growth as each side's own.
    EXPECT_EQ(collision_detail::grown_apart_trees_touch(
                  a, b, X_ab, 0.001,
                  [&](const collision_detail::Sphere& sa) {
                    return turn * (std::hypot(sa.c.x(), sa.c.y()) + sa.r);
                  },
                  [&](const collision_detail::Sphere& sb) { return turn * sb.r; }),
              any)
        << "pose " << k;
    (any ? touching : apart) += 1;
  }
  EXPECT_GT(touching, 40);
  EXPECT_GT(apart, 40);
}

}  // namespace
}  // namespace armkit
