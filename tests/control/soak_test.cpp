// Soak runs: the return path is the plan's own path backwards; the report's JSON fields.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "armkit/execution/soak.hpp"

namespace armkit {
namespace {

// Two joints, two cubic segments that join with matching position and velocity.
Plan two_segment_plan() {
  Plan p;
  p.joint_names = {"a", "b"};
  p.success = true;
  MatX c1(2, 8), c2(2, 4);
  c1.col(0) << 0.1, -0.2;  // segment 0: a0..a3
  c1.col(1) << 0.0, 0.0;
  c1.col(2) << 0.6, 0.3;
  c1.col(3) << -0.2, -0.1;
  // segment 1 starts where segment 0 ends (h = 1): p(1), p'(1), p''(1)/2
  c1.col(4) = c1.col(0) + c1.col(1) + c1.col(2) + c1.col(3);
  c1.col(5) = c1.col(1) + 2 * c1.col(2) + 3 * c1.col(3);
  c1.col(6) << 0.05, -0.02;
  c1.col(7) << -0.1, 0.04;
  VecX t1(3);
  t1 << 0.0, 1.0, 1.5;
  PlanSegment s1;
  s1.trajectory = CubicTrajectory(p.joint_names, t1, c1);
  s1.held = {"cube"};
  s1.event.type = GripperEvent::Type::kOpen;
  VecX end = s1.trajectory.knot_position(2);
  c2.col(0) = end;
  c2.col(1).setZero();
  c2.col(2) << 0.2, 0.1;
  c2.col(3) << -0.1, -0.05;
  VecX t2(2);
  t2 << 0.0, 0.8;
  PlanSegment s2;
  s2.trajectory = CubicTrajectory(p.joint_names, t2, c2);
  p.segments = {s1, s2};
  return p;
}

TEST(Soak, ReversedPlanRetracesThePathBackwards) {
  const Plan p = two_segment_plan();
  const Plan back = reversed_plan(p);
  ASSERT_EQ(back.segments.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const CubicTrajectory& fwd = p.segments[1 - i].trajectory;
    const CubicTrajectory& rev = back.segments[i].trajectory;
    EXPECT_TRUE(back.segments[i].held.empty());
    EXPECT_EQ(back.segments[i].event.type, GripperEvent::Type::kNone);
    ASSERT_NEAR(rev.duration(), fwd.duration(), 1e-12);
    const double T = fwd.duration();
    for (double t = 0.0; t <= T; t += T / 37) {
      VecX q(2), qd(2), qdd(2), r(2), rd(2), rdd(2);
      fwd.evaluate(T - t, q, qd, qdd);
      rev.evaluate(t, r, rd, rdd);
      EXPECT_LT((q - r).norm(), 1e-12) << "segment " << i << " t " << t;
      EXPECT_LT((qd + rd).norm(), 1e-12) << "segment " << i << " t " << t;
      EXPECT_LT((qdd - rdd).norm(), 1e-12) << "segment " << i << " t " << t;
    }
  }
  // The return starts where the plan ends and ends where it starts.
  EXPECT_LT((back.segments.front().trajectory.knot_position(0) -
             p.segments.back().trajectory.knot_position(1))
                .norm(),
            1e-12);
  EXPECT_LT((back.segments.back().trajectory.knot_position(2) -
             p.segments.front().trajectory.knot_position(0))
                .norm(),
            1e-12);
}

TEST(Soak, ReportJsonHasFirstMiddleAndLast) {
  SoakReport r;
  for (int c = 0; c < 5; ++c) {
    SoakCycle cycle;
    cycle.completed = c < 4;
    cycle.fault = c < 4 ? "" : "plan: safety: \"following\" error";
    cycle.place_error_mm = 0.1 * c;
    cycle.peak_rss_mb = 50.0 + c;
    r.per_cycle.push_back(cycle);
  }
  r.cycles = 5;
  r.failed = 1;
  const auto j = nlohmann::json::parse(soak_report_to_json(r));
  EXPECT_EQ(j["format"], "armkit_soak");
  EXPECT_EQ(j["cycles"], 5);
  EXPECT_EQ(j["failed"], 1);
  EXPECT_DOUBLE_EQ(j["peak_rss_mb"]["first"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(j["peak_rss_mb"]["middle"].get<double>(), 52.0);
  EXPECT_DOUBLE_EQ(j["peak_rss_mb"]["last"].get<double>(), 54.0);
  EXPECT_NEAR(j["place_error_mm"]["last"].get<double>(), 0.4, 1e-9);
  EXPECT_NEAR(j["place_error_slope_mm_per_cycle"].get<double>(), 0.1, 1e-9);
  EXPECT_EQ(j["per_cycle"].size(), 5u);
  EXPECT_EQ(j["per_cycle"][4]["fault"], "plan: safety: \"following\" error");
}

TEST(Soak, PeakRssIsKnownOnLinux) {
  EXPECT_GT(peak_rss_mb(), 1.0);
}

}  // namespace
}  // namespace armkit
