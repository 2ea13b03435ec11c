// MotionPlanner on a two-link planar arm: around a wall the straight joint-space line hits, invalid
// starts and goals, a goal the arm cannot reach, determinism with a seed, several OMPL planners,
// argument errors, path helpers, and planning to a pose on a 6R arm.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "armkit/kinematics/forward_kinematics.hpp"
#include "armkit/model/load.hpp"
#include "armkit/model/srdf.hpp"
#include "armkit/planning/planner.hpp"
#include "collision_test_support.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

using test::box;
using test::object;

VecX q2(double a, double b) {
  return (VecX(2) << a, b).finished();
}
VecX q3(double a, double b, double c) {
  return (VecX(3) << a, b, c).finished();
}

// A wall 0.5 m out on the x axis: the stretched arm (0.6 m) hits it near q1 = 0, the folded arm
// passes.
std::shared_ptr<CollisionScene> wall_world() {
  const auto model = test::planar_arm(2);
  auto world = std::make_shared<CollisionScene>(
      std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  world->add_object(object("wall", Vec3(0.5, 0.0, 0.0), {box(Vec3(0.05, 0.1, 0.2))}));
  return world;
}

// Two thin plates along the stretched arm (y = ±0.04, x from 0.05 to 0.55): the arm fits between
// them at q1 = 0, but turning link1 by more than ~0.05 rad either way hits a plate, so from
// q1 = 2 the region around q1 = 0 cannot be reached.
std::shared_ptr<CollisionScene> cage_world() {
  const auto model = test::planar_arm(2);
  auto world = std::make_shared<CollisionScene>(
      std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  world->add_object(object("plate_left", Vec3(0.3, 0.04, 0.0), {box(Vec3(0.5, 0.01, 0.2))}));
  world->add_object(object("plate_right", Vec3(0.3, -0.04, 0.0), {box(Vec3(0.5, 0.01, 0.2))}));
  return world;
}

const VecX kStart = q2(-1.2, 0.0);
const VecX kGoal = q2(1.2, 0.0);

// Every state of the path, interpolated at 1 cm (rad), is free by the exact check.
void expect_path_free(const CollisionScene& world, const std::vector<VecX>& path,
                      const std::string& what) {
  CollisionContext ctx(world);
  int bad = 0;
  for (const auto& q : interpolate_path(path, 0.01)) bad += world.in_collision_exact(ctx, q);
  EXPECT_EQ(bad, 0) << what;
}

// The same wall for a three-link arm (reaching 0.9 m stretched), 0.75 m out.
std::shared_ptr<CollisionScene> wall_world3() {
  const auto model = test::planar_arm(3);
  auto world = std::make_shared<CollisionScene>(
      std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  world->add_object(object("wall", Vec3(0.75, 0.0, 0.0), {box(Vec3(0.05, 0.1, 0.2))}));
  return world;
}

void expect_solves_wall(const std::string& planner_name, double time_limit, int links = 2) {
  const auto world = links == 2 ? wall_world() : wall_world3();
  const VecX start = links == 2 ? kStart : q3(-1.2, 0.0, 0.0);
  const VecX goal = links == 2 ? kGoal : q3(1.2, 0.0, 0.0);
  MotionPlanner planner(*world);
  PlannerSettings s;
  s.planner = planner_name;
  s.time_limit_s = time_limit;
  const PlanResult r = planner.plan(start, {goal}, s);
  ASSERT_TRUE(r.success()) << planner_name << ": " << to_string(r.status) << ": " << r.message;
  ASSERT_GE(r.path.size(), 3u) << planner_name << ": the straight line collides";
  EXPECT_EQ(r.path.front(), start) << planner_name;
  EXPECT_LT((r.path.back() - goal).norm(), 1e-12) << planner_name;
  EXPECT_EQ(r.goal_index, 0) << planner_name;
  EXPECT_EQ(r.num_valid_goals, 1) << planner_name;
  EXPECT_NEAR(r.length, path_length(r.path), 1e-12) << planner_name;
  EXPECT_GT(r.length, (goal - start).norm()) << planner_name;
  EXPECT_GT(r.checks, 0u) << planner_name;
  EXPECT_TRUE(planner.path_valid_exact(r.path, 0.01)) << planner_name;
  expect_path_free(*world, r.path, planner_name);
}

TEST(PlanningWall, StraightLineCollidesButAPathExists) {
  const auto world = wall_world();
  MotionPlanner planner(*world);
  EXPECT_FALSE(planner.motion_valid(kStart, kGoal, 0.01));
  EXPECT_TRUE(planner.motion_valid(q2(1.2, 0.0), q2(1.5, 0.3), 0.01));
  int first_bad = -1;
  EXPECT_FALSE(planner.path_valid_exact({kStart, kGoal}, 0.01, &first_bad));
  EXPECT_EQ(first_bad, 0);
  expect_solves_wall("armkit", 1.0);
}

TEST(PlanningWall, DirectMotionWhenNothingIsInTheWay) {
  const auto world = wall_world();
  MotionPlanner planner(*world);
  const PlanResult r = planner.plan(q2(1.2, 0.0), {q2(1.5, 0.3)});
  ASSERT_TRUE(r.success()) << r.message;
  ASSERT_EQ(r.path.size(), 2u);
  EXPECT_TRUE(planner.path_valid_exact(r.path, 0.01));
}

// A replaced state checker decides every check of plan(): the direct motion that the world
// allows is refused, the path goes around the region it forbids, and the world's check is back
// once it is cleared.
TEST(PlanningWall, AStateCheckerReplacesTheWorldsCheck) {
  const auto world = wall_world();
  MotionPlanner planner(*world);
  const VecX a = q2(1.2, 0.0), b = q2(1.5, 0.3);  // free in the world, and the straight line too
  std::uint64_t calls = 0;
  // Forbidden: the middle of the straight motion a-b.
  planner.set_state_checker([&](const VecX& q) {
    ++calls;
    return (q - 0.5 * (a + b)).norm() > 0.05;
  });
  PlannerSettings s;
  s.seed = 3;
  const PlanResult r = planner.plan(a, {b}, s);
  ASSERT_TRUE(r.success()) << r.message;
  EXPECT_GE(r.path.size(), 3u) << "the direct motion crosses the forbidden region";
  EXPECT_EQ(r.checks, calls);
  for (const auto& q : interpolate_path(r.path, 0.01)) EXPECT_GT((q - 0.5 * (a + b)).norm(), 0.05);
  planner.set_state_checker({});
  const PlanResult back = planner.plan(a, {b}, s);
  ASSERT_TRUE(back.success()) << back.message;
  EXPECT_EQ(back.path.size(), 2u);
}

TEST(PlanningWall, AnErrorInsideAnOmplSearchReachesTheCaller) {
  // OMPL's planners search on a thread of their own (a large stack for OMPL's recursive tree
  // removal): an exception thrown by a check there still comes out of plan().
  const auto world = wall_world();
  MotionPlanner planner(*world);
  std::uint64_t calls = 0;
  for (const char* name : {"RRT", "LBKPIECE1", "armkit"}) {
    calls = 0;
    PlannerSettings s;
    s.planner = name;
    s.seed = 1;
    // A wall in the checker's place: the direct motion is not free.
    planner.set_state_checker([&](const VecX& q) {
      if (++calls > 10) throw InvalidArgument("checker gave up");
      return std::abs(q[0]) > 0.2 || std::abs(q[1]) > 0.5;
    });
    EXPECT_THROW((void)planner.plan(kStart, {kGoal}, s), InvalidArgument) << name;
  }
}

// A goal 2 mm from the wall, where the conservative check of the search sees a contact (the
// cube mesh's face leaves touch the wall) and only the exact check sees it free: the search
// checks exactly from the start and reaches it, with and without the conservative search.
TEST(PlanningWall, AGoalOnlyTheExactCheckCallsFreeIsReached) {
  const auto model = test::planar_arm(2, 0.3, 0.0, /*mesh_last_link=*/true);
  auto world = std::make_shared<CollisionScene>(
      std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
  // Stretched along x, the last link's end face (x = 0.6) is 2 mm short of the wall's (0.602).
  world->add_object(object("wall", Vec3(0.702, 0.0, 0.0), {box(Vec3(0.2, 1.0, 0.2))}));
  world->add_object(object("post", Vec3(0.0, -0.45, 0.0), {box(Vec3(0.1, 0.1, 0.2))}));
  const VecX goal = q2(0.0, 0.0), start = q2(-2.2, 0.0);
  CollisionContext ctx(*world);
  ASSERT_FALSE(world->in_collision_exact(ctx, goal));
  ASSERT_TRUE(world->in_collision_conservative(ctx, goal)) << "the goal must be a near miss";
  ASSERT_FALSE(world->in_collision_exact(ctx, start));
  MotionPlanner planner(*world);
  for (bool conservative : {true, false}) {
    PlannerSettings s;
    s.seed = 3;
    s.conservative_search = conservative;
    const PlanResult r = planner.plan(start, {goal}, s);
    ASSERT_TRUE(r.success()) << conservative << ": " << r.message;
    EXPECT_GE(r.path.size(), 3u) << "the post blocks the straight motion";
    EXPECT_TRUE(planner.path_valid_exact(r.path, 0.01));
  }
}

TEST(PlanningWall, SeededRunsAreIdentical) {
  const auto world = wall_world();
  MotionPlanner a(*world), b(*world);
  PlannerSettings s;
  s.seed = 7;
  s.time_limit_s = 5.0;  // a safety net: the seeded run ends on iterations
  const PlanResult ra = a.plan(kStart, {kGoal}, s);
  const PlanResult rb = b.plan(kStart, {kGoal}, s);
  ASSERT_TRUE(ra.success()) << ra.message;
  ASSERT_TRUE(rb.success()) << rb.message;
  ASSERT_EQ(ra.path.size(), rb.path.size());
  for (size_t i = 0; i < ra.path.size(); ++i) EXPECT_EQ(ra.path[i], rb.path[i]) << "waypoint " << i;
  EXPECT_EQ(ra.iterations, rb.iterations);
  // And again with the same planner object.
  const PlanResult rc = a.plan(kStart, {kGoal}, s);
  ASSERT_EQ(rc.path.size(), ra.path.size());
  for (size_t i = 0; i < ra.path.size(); ++i) EXPECT_EQ(rc.path[i], ra.path[i]) << "waypoint " << i;
}

// Simplification (vertex reduction, then shortcuts that must each buy 1 % of the length) over
// many seeds on the three-link wall: the path keeps its exact ends, never holds one point twice,
// is never longer than the same seed's unsimplified path, and passes the strict check.
TEST(PlanningWall, SimplifiedPathsKeepTheirEndsAndAreNoLonger) {
  const auto world = wall_world3();
  const VecX start = q3(-1.2, 0.0, 0.0), goal = q3(1.2, 0.0, 0.0);
  MotionPlanner planner(*world);
  int shorter = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    PlannerSettings s;
    s.seed = seed;
    s.time_limit_s = 5.0;
    const PlanResult r = planner.plan(start, {goal}, s);
    s.simplify = false;
    const PlanResult raw = planner.plan(start, {goal}, s);
    ASSERT_TRUE(r.success() && raw.success()) << "seed " << seed << ": " << r.message;
    EXPECT_EQ(r.path.front(), start) << "seed " << seed;
    EXPECT_EQ(r.path.back(), goal) << "seed " << seed;
    for (size_t i = 1; i < r.path.size(); ++i)
      EXPECT_GT((r.path[i] - r.path[i - 1]).norm(), 1e-12) << "seed " << seed << ", point " << i;
    EXPECT_LE(r.length, raw.length + 1e-9) << "seed " << seed;
    shorter += r.length < raw.length - 1e-6;
    EXPECT_TRUE(planner.path_valid_exact(r.path, 0.01)) << "seed " << seed;
  }
  EXPECT_GT(shorter, 20) << "simplification shortened few of the paths";
}

TEST(PlanningWall, OmplPlanners) {
  expect_solves_wall("RRTConnect", 1.0);
  // The optimising planners search until 80 % of their limit and leave the rest to the final
  // check and a repair; 0.5 s keeps a first solution within reach under the sanitizers.
  expect_solves_wall("PRMstar", 0.5);
  expect_solves_wall("BITstar", 0.5);
  // KPIECE1 on three joints (see TwoJointProjectionPlanners for two); its paths are checked in
  // Kpiece1PathsPassTheExactCheck.
  {
    const auto world = wall_world3();
    MotionPlanner planner(*world);
    PlannerSettings s;
    s.planner = "KPIECE1";
    // Seeded: an unseeded KPIECE1 misses the 1 s limit about once in a hundred runs under the
    // sanitizers.
    s.seed = 1;
    s.time_limit_s = 5.0;
    const PlanResult r = planner.plan(q3(-1.2, 0.0, 0.0), {q3(1.2, 0.0, 0.0)}, s);
    ASSERT_TRUE(r.success()) << r.message;
    EXPECT_EQ(r.path.front(), q3(-1.2, 0.0, 0.0));
    EXPECT_LT((r.path.back() - q3(1.2, 0.0, 0.0)).norm(), 1e-12);
  }
  expect_solves_wall("armkit", 1.0, 3);
}

TEST(PlanningWall, Kpiece1PathsPassTheExactCheck) {
  // A successful path is re-checked at its resolution: path_valid_exact at the same resolution
  // holds. KPIECE1 keeps partial motions (OMPL's checkMotion with a last valid state); those edges
  // were checked at the points of the longer motion, not at the points of their own
  // discretisation, and the final re-check is skipped for OMPL planners. Intermittent: a few runs
  // in a hundred give a path with a colliding state at 0.01 rad.
  const auto world = wall_world3();
  int invalid = 0, solved = 0;
  for (int run = 0; run < 100; ++run) {
    MotionPlanner planner(*world);
    PlannerSettings s;
    s.planner = "KPIECE1";
    const PlanResult r = planner.plan(q3(-1.2, 0.0, 0.0), {q3(1.2, 0.0, 0.0)}, s);
    if (!r.success()) continue;
    ++solved;
    invalid += !planner.path_valid_exact(r.path, 0.01);
  }
  EXPECT_GE(solved, 95);
  EXPECT_EQ(invalid, 0) << "of " << solved << " KPIECE1 paths";
}

TEST(PlanningWall, TwoJointProjectionPlanners) {
  // KPIECE1 needs a projection; OMPL's default for a space of one or two dimensions (the identity)
  // aborts in this OMPL (1.5.2: Eigen assertion in RealVectorIdentityProjectionEvaluator::project).
  // Run in a child process so that an abort fails this test only.
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        const auto world = wall_world();
        MotionPlanner planner(*world);
        PlannerSettings s;
        s.planner = "KPIECE1";
        const PlanResult r = planner.plan(kStart, {kGoal}, s);
        std::exit(r.success() && planner.path_valid_exact(r.path, 0.01) ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST(PlanningWall, SeveralGoalsReportWhichWasReached) {
  const auto world = wall_world();
  MotionPlanner planner(*world);
  // The first goal is in the wall, the second free.
  const PlanResult r = planner.plan(kStart, {q2(0.0, 0.0), kGoal});
  ASSERT_TRUE(r.success()) << r.message;
  EXPECT_EQ(r.num_valid_goals, 1);
  EXPECT_EQ(r.goal_index, 1);
  EXPECT_LT((r.path.back() - kGoal).norm(), 1e-12);
}

TEST(PlanningInvalid, StartInCollision) {
  const auto world = wall_world();
  MotionPlanner planner(*world);
  const PlanResult r = planner.plan(q2(0.0, 0.0), {kGoal});
  EXPECT_EQ(r.status, PlanStatus::kInvalidStart);
  ASSERT_FALSE(r.collisions.empty());
  EXPECT_EQ(r.collisions[0].first, "link2");
  EXPECT_EQ(r.collisions[0].second, "wall");
  EXPECT_TRUE(r.collisions[0].with_scene);
  EXPECT_NE(r.message.find("wall"), std::string::npos) << r.message;
  EXPECT_TRUE(r.path.empty());
}

TEST(PlanningInvalid, StartOutOfLimits) {
  const auto world = wall_world();
  MotionPlanner planner(*world);
  const PlanResult r = planner.plan(q2(-3.5, 0.0), {kGoal});
  EXPECT_EQ(r.status, PlanStatus::kInvalidStart);
  EXPECT_NE(r.message.find("j1"), std::string::npos) << r.message;
}

TEST(PlanningInvalid, GoalInCollision) {
  const auto world = wall_world();
  MotionPlanner planner(*world);
  const PlanResult r = planner.plan(kStart, {q2(0.0, 0.0)});
  EXPECT_EQ(r.status, PlanStatus::kInvalidGoal);
  ASSERT_FALSE(r.collisions.empty());
  EXPECT_EQ(r.collisions[0].second, "wall");
  EXPECT_EQ(r.num_valid_goals, 0);
}

TEST(PlanningInvalid, GoalOutOfLimits) {
  const auto world = wall_world();
  MotionPlanner planner(*world);
  const PlanResult r = planner.plan(kStart, {q2(1.0, 4.0)});
  EXPECT_EQ(r.status, PlanStatus::kInvalidGoal);
  EXPECT_NE(r.message.find("j2"), std::string::npos) << r.message;
  const PlanResult none = planner.plan(kStart, {});
  EXPECT_EQ(none.status, PlanStatus::kInvalidGoal);
}

TEST(PlanningInvalid, EnclosedGoalTimesOut) {
  const auto world = cage_world();
  MotionPlanner planner(*world);
  const VecX start = q2(2.0, 0.0), goal = q2(0.0, 0.0);
  {
    CollisionContext ctx(*world);
    ASSERT_FALSE(world->in_collision_exact(ctx, start));
    ASSERT_FALSE(world->in_collision_exact(ctx, goal));
    ASSERT_TRUE(world->in_collision_exact(ctx, q2(0.2, 0.0)));
    ASSERT_TRUE(world->in_collision_exact(ctx, q2(-0.2, 0.0)));
  }
  PlannerSettings s;
  s.time_limit_s = 0.2;
  const auto t0 = std::chrono::steady_clock::now();
  const PlanResult r = planner.plan(start, {goal}, s);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status, PlanStatus::kTimeout) << to_string(r.status) << ": " << r.message;
  EXPECT_TRUE(r.path.empty());
  EXPECT_LT(elapsed, 1.0);
  EXPECT_GE(r.total_s, 0.15);
  EXPECT_LT(r.total_s, 1.0);
}

TEST(PlanningErrors, AnSrdfGroupWithoutAJointToPlanIsAnError) {
  // An empty group would mean every joint to the planner; tool_joint is fixed.
  const auto model = test::branchy();
  const Srdf srdf = load_srdf_string(R"(<robot name="branchy">
  <group name="hand"><link name="tool"/></group>
  <group name="arm"><chain base_link="base" tip_link="l3"/></group>
</robot>)",
                                     "hand.srdf");
  EXPECT_EQ(PlanningGroup::from_srdf(*model, srdf, "arm").positions.size(), 3u);
  try {
    (void)PlanningGroup::from_srdf(*model, srdf, "hand");
    ADD_FAILURE() << "accepted";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("hand.srdf:2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("group 'hand' has no joint to plan"), std::string::npos)
        << e.what();
  }
}

TEST(PlanningErrors, NestedSrdfSubgroupsExpandInLinearTime) {
  // a_k and b_k each include a_(k-1) and b_(k-1): 2^30 paths down to a_0 and b_0 at 30 levels,
  // which the expansion once walked one by one.
  constexpr int kLevels = 30;
  std::string xml = R"(<robot name="branchy">
  <group name="a0"><chain base_link="base" tip_link="l3"/></group>
  <group name="b0"><joint name="slide"/></group>
)";
  for (int k = 1; k <= kLevels; ++k)
    for (const char* g : {"a", "b"})
      xml += "  <group name=\"" + std::string(g) + std::to_string(k) + "\"><group name=\"a" +
             std::to_string(k - 1) + "\"/><group name=\"b" + std::to_string(k - 1) +
             "\"/></group>\n";
  xml += "</robot>\n";
  const auto model = test::branchy();
  const auto t0 = std::chrono::steady_clock::now();
  const Srdf srdf = load_srdf_string(xml, "nested.srdf");
  const PlanningGroup g = PlanningGroup::from_srdf(*model, srdf, "a" + std::to_string(kLevels));
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(g.positions, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_LT(s, 0.5);
}

TEST(PlanningErrors, BadArguments) {
  const auto world = wall_world();
  MotionPlanner planner(*world);
  PlannerSettings unknown;
  unknown.planner = "NoSuchPlanner";
  EXPECT_THROW((void)planner.plan(kStart, {kGoal}, unknown), InvalidArgument);
  PlannerSettings bad_param;
  bad_param.planner = "RRTConnect";
  bad_param.params["no_such_parameter"] = "1";
  EXPECT_THROW((void)planner.plan(kStart, {kGoal}, bad_param), InvalidArgument);
  PlannerSettings bad_armkit_param;
  bad_armkit_param.params["no_such_parameter"] = "1";
  EXPECT_THROW((void)planner.plan(kStart, {kGoal}, bad_armkit_param), InvalidArgument);
  for (const auto& [name, value] : std::vector<std::pair<std::string, std::string>>{
           {"domain_radius", "wide"}, {"domain_radius", "-1"}, {"range", "0"}, {"range", "1x"}}) {
    PlannerSettings bad_value;
    bad_value.params[name] = value;
    EXPECT_THROW((void)planner.plan(kStart, {kGoal}, bad_value), InvalidArgument)
        << name << " = " << value;
  }
  PlannerSettings armkit_params;
  armkit_params.params = {{"range", "0.5"}, {"domain_radius", "0"}};
  EXPECT_TRUE(planner.plan(kStart, {kGoal}, armkit_params).success());
  EXPECT_THROW((void)planner.plan(VecX::Zero(3), {kGoal}), InvalidArgument);
  EXPECT_THROW((void)planner.plan(kStart, {VecX::Zero(1)}), InvalidArgument);
  EXPECT_THROW((void)planner.plan(q2(std::nan(""), 0.0), {kGoal}), InvalidArgument);
  PlannerSettings zero_time;
  zero_time.time_limit_s = 0.0;
  EXPECT_THROW((void)planner.plan(kStart, {kGoal}, zero_time), InvalidArgument);
  // A time limit past an hour (1e308 s once planned with RRTstar until killed) or not finite.
  for (const double limit : {3600.5, 1e308, HUGE_VAL, std::nan("")}) {
    PlannerSettings endless;
    endless.time_limit_s = limit;
    EXPECT_THROW((void)planner.plan(kStart, {kGoal}, endless), InvalidArgument) << limit;
  }
  PlannerSettings hour;
  hour.time_limit_s = 3600.0;
  EXPECT_TRUE(planner.plan(kStart, {kGoal}, hour).success());
  // A step under kMinResolution is refused: at 1e-9 rad the step count of a 4 rad motion once
  // overflowed an int and the motion went unchecked.
  for (const double step : {1e-9, kMinResolution / 2, std::nan(""), HUGE_VAL}) {
    PlannerSettings fine;
    fine.resolution_rad = step;
    EXPECT_THROW((void)planner.plan(kStart, {kGoal}, fine), InvalidArgument) << step;
    PlannerSettings coarse;
    coarse.coarse_resolution_rad = step;
    EXPECT_THROW((void)planner.plan(kStart, {kGoal}, coarse), InvalidArgument) << step;
    EXPECT_THROW((void)interpolate_path({kStart, kGoal}, step), InvalidArgument) << step;
    EXPECT_THROW((void)planner.motion_valid(kStart, kGoal, step), InvalidArgument) << step;
  }
  PlannerSettings finest;
  finest.resolution_rad = kMinResolution;
  EXPECT_TRUE(planner.plan(kStart, {kGoal}, finest).success());
  // A motion of more than 1e8 steps is an input error, not an overflow.
  EXPECT_THROW((void)interpolate_path({kStart, q2(1e6, 0.0)}, kMinResolution), InvalidArgument);
  EXPECT_THROW((void)planner.motion_valid(VecX::Zero(3), kGoal, 0.01), InvalidArgument);
  EXPECT_THROW(CollisionScene(CollisionModelPtr{}), InvalidArgument);
  EXPECT_THROW(MotionPlanner(*world, PlanningGroup{"bad", {0, 2}}), InvalidArgument);
  const auto names = planner_names();
  for (const char* n : {"armkit", "RRTConnect", "PRMstar", "BITstar", "KPIECE1"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
}

TEST(PlanningErrors, UnknownParameterIsRejectedWhenTheDirectMotionIsFree) {
  // PlannerSettings::params: "Unknown names are an error". The armkit configuration returns its
  // direct motion before it looks at the parameters.
  const auto world = wall_world();
  MotionPlanner planner(*world);
  PlannerSettings s;
  s.params["no_such_parameter"] = "1";
  EXPECT_THROW((void)planner.plan(q2(1.2, 0.0), {q2(1.5, 0.3)}, s), InvalidArgument);
}

TEST(PlanningErrors, UnknownPlannerIsRejectedWhenTheStartIsInvalid) {
  // plan(): "@throws InvalidArgument for ... an unknown planner": not only when planning starts.
  const auto world = wall_world();
  MotionPlanner planner(*world);
  PlannerSettings s;
  s.planner = "NoSuchPlanner";
  EXPECT_THROW((void)planner.plan(q2(0.0, 0.0), {kGoal}, s), InvalidArgument);
}

TEST(PlanningGroupTest, PartialGroupKeepsOtherJointsAtTheirStart) {
  const auto world = wall_world();
  MotionPlanner planner(*world, PlanningGroup{"elbow", {1}});
  // Only j2 moves; the goal's j1 entry is ignored.
  const PlanResult r = planner.plan(q2(1.2, 0.0), {q2(-2.0, 0.5)});
  ASSERT_TRUE(r.success()) << r.message;
  for (const auto& q : r.path) EXPECT_EQ(q[0], 1.2);
  EXPECT_EQ(r.path.back()[1], 0.5);
}

// ---------------------------------------------------------------------------------------------
// Path helpers.

TEST(PlanningPath, InterpolateKeepsWaypointsAndStepBound) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<VecX> path(5);
  for (auto& q : path) q = (VecX(3) << u(rng), u(rng), u(rng)).finished();
  path[2] = path[1];  // a zero-length segment
  for (double step : {0.5, 0.05, 0.013}) {
    const auto out = interpolate_path(path, step);
    ASSERT_GE(out.size(), path.size());
    EXPECT_EQ(out.front(), path.front());
    EXPECT_LT((out.back() - path.back()).norm(), 1e-12);
    for (size_t i = 1; i < out.size(); ++i)
      EXPECT_LE((out[i] - out[i - 1]).cwiseAbs().maxCoeff(), step * (1.0 + 1e-9)) << i;
    // Every waypoint is kept, in order.
    size_t k = 0;
    for (const auto& q : out)
      if (k < path.size() && (q - path[k]).norm() < 1e-12) ++k;
    EXPECT_EQ(k, path.size());
    // Points on the segments: the length does not change.
    EXPECT_NEAR(path_length(out), path_length(path), 1e-9);
  }
  // A segment an exact multiple of the step long gets exactly that many pieces.
  const auto even = interpolate_path({q2(0.0, 0.0), q2(1.0, 0.5)}, 0.25);
  EXPECT_EQ(even.size(), 5u);
  EXPECT_TRUE(interpolate_path({}, 0.1).empty());
  EXPECT_EQ(interpolate_path({q2(1.0, 2.0)}, 0.1).size(), 1u);
  EXPECT_THROW((void)interpolate_path(path, 0.0), InvalidArgument);
  EXPECT_THROW((void)interpolate_path(path, -1.0), InvalidArgument);
}

TEST(PlanningPath, InterpolateKeepsWaypointsExactly) {
  // The original states are in the interpolated path bit for bit (a goal stays the goal), not
  // recomputed as a + 1.0 * (b - a).
  const std::vector<VecX> path{(VecX(3) << 0.1, -0.7, 0.3).finished(),
                               (VecX(3) << 0.272483, 1.65229, -0.955709).finished(),
                               (VecX(3) << -1.3, 0.77, 2.9).finished()};
  const auto out = interpolate_path(path, 0.05);
  EXPECT_EQ(out.back(), path.back());
  int kept = 0;
  for (const auto& q : out) kept += q == path[1];
  EXPECT_EQ(kept, 1);
}

TEST(PlanningPath, Length) {
  EXPECT_EQ(path_length({}), 0.0);
  EXPECT_EQ(path_length({q2(1.0, 1.0)}), 0.0);
  EXPECT_DOUBLE_EQ(path_length({q2(0.0, 0.0), q2(3.0, 4.0), q2(3.0, 4.0), q2(0.0, 0.0)}), 10.0);
}

// ---------------------------------------------------------------------------------------------
// Planning to a pose on a 6R arm (spherical wrist) built from a DH table.

const char* kOpw = test::kOpwDh;

TEST(PlanningToPose, FinalConfigurationReachesThePose) {
  const auto model = load_dh_yaml_string(kOpw, "opw.yaml");
  auto world = std::make_shared<CollisionScene>(
      std::make_shared<const CollisionModel>(model, AllowedCollisionMatrix(*model)));
  const auto chain = KinematicChain::extract(world->model_ptr(), "base_link", "flange");
  ASSERT_EQ(chain->dof(), 6);
  ChainWorkspace ws(*chain);
  const VecX q_target = (VecX(6) << 0.3, 0.2, -0.3, 0.4, 0.5, 0.6).finished();
  const Pose X_target = tcp_pose(*chain, ws, q_target);
  MotionPlanner planner(*world);
  const VecX start = model->neutral_configuration();
  PlannerSettings s;
  s.seed = 1;
  const PlanResult r = planner.plan_to_pose(start, chain, X_target, s);
  ASSERT_TRUE(r.success()) << to_string(r.status) << ": " << r.message;
  EXPECT_EQ(r.path.front(), start);
  const Pose X = tcp_pose(*chain, ws, chain->from_model(r.path.back()));
  EXPECT_LT((X.translation() - X_target.translation()).norm(), 1e-4);
  EXPECT_LT(Eigen::AngleAxisd(X.linear().transpose() * X_target.linear()).angle(), 1e-4);
  EXPECT_TRUE(planner.path_valid_exact(r.path, 0.01));

  // Far out of reach: no IK solution, so no goal.
  Pose far = X_target;
  far.translation() += Vec3(10.0, 0.0, 0.0);
  EXPECT_EQ(planner.plan_to_pose(start, chain, far, s).status, PlanStatus::kInvalidGoal);
  // A chain of another model instance is refused.
  const auto other =
      KinematicChain::extract(load_dh_yaml_string(kOpw, "opw.yaml"), "base_link", "flange");
  EXPECT_THROW((void)planner.plan_to_pose(start, other, X_target, s), InvalidArgument);
}

}  // namespace
}  // namespace armkit
