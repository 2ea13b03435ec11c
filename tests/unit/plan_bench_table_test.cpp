// Tests of plan-bench's per-family table: one line per family and planner, with the search,
// simplification and final check reported apart.

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "armkit/bench/plan_bench.hpp"

namespace armkit::bench {
namespace {

PlanRun run(const std::string& problem, double solve, double simplify, double verify,
            bool ok = true) {
  PlanRun r;
  r.problem = problem;
  r.status = ok ? PlanStatus::kSuccess : PlanStatus::kTimeout;
  r.recheck_ok = ok;
  r.solve_s = solve;
  r.simplify_s = simplify;
  r.verify_s = verify;
  r.time_s = solve + simplify + verify + 100e-6;  // 100 µs outside the three parts
  return r;
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(PlanBenchTable, OneLinePerFamilyWithTheThreePartsApart) {
  PlanBenchResult res;
  PlannerRuns p{"armkit", {}};
  p.runs.push_back(run("box/request0001", 200e-6, 100e-6, 600e-6));
  p.runs.push_back(run("box/request0002", 200e-6, 100e-6, 600e-6));
  p.runs.push_back(run("shelf/request0001", 400e-6, 0.0, 0.0, false));
  res.planners.push_back(p);
  const auto l = lines(plan_bench_family_table(res));
  ASSERT_EQ(l.size(), 3u);
  EXPECT_NE(l[0].find("solve_us"), std::string::npos);
  EXPECT_NE(l[0].find("simpl_us"), std::string::npos);
  EXPECT_NE(l[0].find("verify_us"), std::string::npos);
  std::istringstream box(l[1]);
  std::string family, planner;
  double success, median, p95, solve, simplify, verify, s_share, p_share, v_share;
  box >> family >> planner >> success >> median >> p95 >> solve >> simplify >> verify >> s_share >>
      p_share >> v_share;
  EXPECT_EQ(family, "box");
  EXPECT_EQ(planner, "armkit");
  EXPECT_DOUBLE_EQ(success, 1.0);
  EXPECT_NEAR(median, 1000.0, 0.5);
  EXPECT_NEAR(solve, 200.0, 0.5);
  EXPECT_NEAR(simplify, 100.0, 0.5);
  EXPECT_NEAR(verify, 600.0, 0.5);
  EXPECT_NEAR(s_share, 20.0, 0.05);
  EXPECT_NEAR(p_share, 10.0, 0.05);
  EXPECT_NEAR(v_share, 60.0, 0.05);
  std::istringstream shelf(l[2]);
  shelf >> family >> planner >> success;
  EXPECT_EQ(family, "shelf");
  EXPECT_DOUBLE_EQ(success, 0.0);
}

}  // namespace
}  // namespace armkit::bench
