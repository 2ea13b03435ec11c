// One conformance suite that every IK solver passes, the analytic solver against the numerical
// ones, bad input, unreachable targets, modes, determinism, and inverse velocity kinematics.

#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <cmath>
#include <cstdio>
#include <random>

#include "armkit/ik/ik.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

// Arms built in code from DH tables: a spherical-wrist 6R (OPW-like, with offsets a1, a2, a3, d4,
// d6), a UR-like 6R (axes 2–4 parallel), a 7R arm, and a 5R arm (not every pose reachable).
const char* kOpw = test::kOpwDh;
const char* kUr = R"(name: ur_like
joints:
  - {a: 0, alpha: 1.5707963267948966, d: 0.089159, lower: -6.28, upper: 6.28, velocity: 3}
  - {a: -0.425, alpha: 0, d: 0, lower: -6.28, upper: 6.28, velocity: 3}
  - {a: -0.39225, alpha: 0, d: 0, lower: -3.14, upper: 3.14, velocity: 3}
  - {a: 0, alpha: 1.5707963267948966, d: 0.10915, lower: -6.28, upper: 6.28, velocity: 3}
  - {a: 0, alpha: -1.5707963267948966, d: 0.09465, lower: -6.28, upper: 6.28, velocity: 3}
  - {a: 0, alpha: 0, d: 0.0823, lower: -6.28, upper: 6.28, velocity: 3}
)";
const char* k7r = R"(name: seven
joints:
  - {a: 0, alpha: -1.5707963267948966, d: 0.34, lower: -2.9, upper: 2.9, velocity: 2}
  - {a: 0, alpha: 1.5707963267948966, d: 0, lower: -2.0, upper: 2.0, velocity: 2}
  - {a: 0, alpha: 1.5707963267948966, d: 0.40, lower: -2.9, upper: 2.9, velocity: 2}
  - {a: 0, alpha: -1.5707963267948966, d: 0, lower: -2.0, upper: 2.0, velocity: 2}
  - {a: 0, alpha: -1.5707963267948966, d: 0.40, lower: -2.9, upper: 2.9, velocity: 2}
  - {a: 0, alpha: 1.5707963267948966, d: 0, lower: -2.0, upper: 2.0, velocity: 2}
  - {a: 0, alpha: 0, d: 0.126, lower: -3.0, upper: 3.0, velocity: 2}
)";
const char* k5r = R"(name: five
joints:
  - {a: 0, alpha: 1.5707963267948966, d: 0.1, lower: -3, upper: 3, velocity: 2}
  - {a: 0.2, alpha: 0, d: 0, lower: -2, upper: 2, velocity: 2}
  - {a: 0.2, alpha: 0, d: 0, lower: -2.5, upper: 2.5, velocity: 2}
  - {a: 0, alpha: 1.5707963267948966, d: 0, lower: -2, upper: 2, velocity: 2}
  - {a: 0, alpha: 0, d: 0.1, lower: -3, upper: 3, velocity: 2}
)";

// A 6R arm outside the closed-form families: axes 2 ∥ 3, axes 4 and 5 meet, axis 6 offset (a5),
// like an xArm6.
const char* kOffsetWrist = R"(name: offset_wrist
joints:
  - {a: 0, alpha: -1.5707963267948966, d: 0.267, lower: -6.28, upper: 6.28, velocity: 3}
  - {a: 0.289, alpha: 0, d: 0, lower: -2.0, upper: 2.0, velocity: 3}
  - {a: 0.078, alpha: -1.5707963267948966, d: 0, lower: -3.9, upper: 0.19, velocity: 3}
  - {a: 0, alpha: 1.5707963267948966, d: 0.343, lower: -6.28, upper: 6.28, velocity: 3}
  - {a: 0.076, alpha: -1.5707963267948966, d: 0, lower: -1.69, upper: 3.14, velocity: 3}
  - {a: 0, alpha: 0, d: 0.097, lower: -6.28, upper: 6.28, velocity: 3}
)";

// A 6R arm with no pair of parallel and no pair of intersecting axes: every DH a and twist nonzero,
// offsets everywhere (the same table as bench/data/general6r.yaml).
const char* kGeneral = R"(name: general6r
joints:
  - {a: 0.12, alpha: 1.1, d: 0.33, lower: -6.28, upper: 6.28, velocity: 3}
  - {a: 0.41, alpha: -0.45, d: 0.07, theta_offset: 0.3, lower: -2.6, upper: 2.6, velocity: 3}
  - {a: 0.09, alpha: 1.35, d: -0.05, lower: -3.1, upper: 3.1, velocity: 3}
  - {a: 0.06, alpha: -1.2, d: 0.36, lower: -3.1, upper: 3.1, velocity: 3}
  - {a: 0.05, alpha: 0.9, d: 0.04, theta_offset: -0.2, lower: -2.4, upper: 2.4, velocity: 3}
  - {a: 0.03, alpha: 0.4, d: 0.11, lower: -6.28, upper: 6.28, velocity: 3}
)";

KinematicChainPtr chain_of(const char* dh) {
  return KinematicChain::extract(load_dh_yaml_string(dh, "arm.yaml"), "base_link", "flange");
}

// An FK the solvers do not use: the model's tree FK.
Pose tree_fk(const KinematicChain& c, const VecX& q) {
  TreeWorkspace ws(c.model());
  forward_kinematics(c.model(), ws, c.to_model(q, c.model().neutral_configuration()));
  return ws.X_RL[static_cast<size_t>(c.model().link_index(c.tip_link()))] * c.X_tip_tcp();
}

struct Case {
  const char* arm;
  const char* dh;
  const char* solver;
  double min_rate;      // from the middle of the limits, 5 ms budget
  int min_nearby = 45;  // of 50, from a seed 0.02 rad from the truth
  bool local = true;    // converges from a close seed without jumping to another branch
};

class Conformance : public ::testing::TestWithParam<Case> {};

TEST_P(Conformance, RoundTripsOnRandomReachablePoses) {
  const auto chain = chain_of(GetParam().dh);
  auto dut = make_ik_solver(GetParam().solver, chain);
  std::mt19937_64 rng(21);
  int solved = 0;
  const int n = 200;
  // Bounded by iterations, not wall time, so that a loaded machine gives the same answers.
  IkSettings s;
  s.budget_s = 1.0;
  s.max_iterations = 3000;
  for (int k = 0; k < n; ++k) {
    const VecX truth = test::random_configuration(*chain, rng);
    const Pose X = tree_fk(*chain, truth);
    const IkResult r = dut->solve(X, chain->neutral(), s);
    if (!r.solved()) continue;
    ++solved;
    ASSERT_TRUE(chain->within_limits(r.q)) << r.q.transpose();
    EXPECT_TRUE(within_tolerance(pose_error(X, tree_fk(*chain, r.q)), Vec6::Constant(1e-5)));
  }
  EXPECT_GE(static_cast<double>(solved) / n, GetParam().min_rate) << solved << "/" << n;
}

TEST_P(Conformance, SolvesFromANearbySeed) {
  const auto chain = chain_of(GetParam().dh);
  auto dut = make_ik_solver(GetParam().solver, chain);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.02);
  int solved = 0;
  for (int k = 0; k < 50; ++k) {
    const VecX truth = test::random_configuration(*chain, rng);
    VecX seed = truth;
    for (int i = 0; i < seed.size(); ++i) seed[i] += noise(rng);
    seed = seed.cwiseMax(chain->lower()).cwiseMin(chain->upper());
    IkSettings s;
    s.budget_s = 1.0;
    s.max_iterations = 3000;
    const IkResult r = dut->solve(tree_fk(*chain, truth), seed, s);
    solved += r.solved();
    if (r.solved() && GetParam().local) {
      EXPECT_LT((r.q - seed).cwiseAbs().maxCoeff(), 0.5) << "jumped away from a close seed";
    }
  }
  EXPECT_GE(solved, GetParam().min_nearby);
}

TEST_P(Conformance, BadInputIsAClearError) {
  const auto chain = chain_of(GetParam().dh);
  auto dut = make_ik_solver(GetParam().solver, chain);
  Pose X = tree_fk(*chain, chain->neutral());
  Pose bad = X;
  bad.translation().x() = std::nan("");
  try {
    (void)dut->solve(bad, chain->neutral());
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
  }
  bad = X;
  bad.linear() *= 1.1;  // a non-unit quaternion's rotation
  EXPECT_THROW((void)dut->solve(bad, chain->neutral()), InvalidArgument);
  try {
    (void)dut->solve(X, VecX::Zero(chain->dof() + 1));
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("seed has"), std::string::npos) << e.what();
  }
  IkSettings s;
  s.tolerance[0] = 0.0;
  EXPECT_THROW((void)dut->solve(X, chain->neutral(), s), InvalidArgument);
}

TEST_P(Conformance, UnreachableIsAStatusNotAnException) {
  const auto chain = chain_of(GetParam().dh);
  auto dut = make_ik_solver(GetParam().solver, chain);
  Pose far = Pose::Identity();
  far.translation() = Vec3(5.0, 0.0, 0.0);
  IkSettings s;
  s.budget_s = 0.002;
  const IkResult r = dut->solve(far, chain->neutral(), s);
  EXPECT_FALSE(r.solved());
  EXPECT_EQ(r.q.size(), 0);
}

std::vector<Case> cases() {
  std::vector<Case> c;
  for (const char* s : {"armkit", "lm", "lm_free", "slsqp", "analytic"}) {
    c.push_back({"opw", kOpw, s, 0.99});
    c.push_back({"ur", kUr, s, 0.99});
  }
  // The related-work baselines: correct whenever they answer, but slow and often out of budget.
  c.push_back({"opw", kOpw, "pinv", 0.8});
  c.push_back({"ur", kUr, "pinv", 0.4});
  for (const char* s : {"armkit", "lm", "lm_free", "slsqp"}) c.push_back({"seven", k7r, s, 0.99});
  for (const char* s : {"armkit", "lm", "lm_free"}) c.push_back({"five", k5r, s, 0.99});
  c.push_back({"opw", kOpw, "jt", 0.0, 10, false});
  return c;
}

INSTANTIATE_TEST_SUITE_P(Solvers, Conformance, ::testing::ValuesIn(cases()),
                         [](const auto& param_info) {
                           return std::string(param_info.param.arm) + "_" + param_info.param.solver;
                         });

TEST(AnalyticIk, AppliesToTheRightGeometries) {
  std::string why;
  EXPECT_TRUE(analytic_ik_applies(*chain_of(kOpw), &why)) << why;
  EXPECT_TRUE(analytic_ik_applies(*chain_of(kUr), &why)) << why;
  EXPECT_FALSE(analytic_ik_applies(*chain_of(k7r), &why));
  EXPECT_NE(why.find("6 joints"), std::string::npos) << why;
  EXPECT_THROW((void)make_ik_solver("analytic", chain_of(k5r)), InvalidArgument);
  EXPECT_THROW((void)make_ik_solver("nope", chain_of(kOpw)), InvalidArgument);
}

TEST(AnalyticIk, AllBranchesContainTheTruthAndEveryNumericalAnswer) {
  for (const char* dh : {kOpw, kUr}) {
    const auto chain = chain_of(dh);
    auto analytic = make_ik_solver("analytic", chain);
    auto lm = make_ik_solver("lm", chain);
    std::mt19937_64 rng(8);
    IkSettings all;
    all.mode = IkMode::kAll;
    for (int k = 0; k < 100; ++k) {
      const VecX truth = test::random_configuration(*chain, rng);
      const Pose X = tree_fk(*chain, truth);
      const IkResult a = analytic->solve(X, chain->neutral(), all);
      ASSERT_TRUE(a.solved());
      auto contains = [&](const VecX& q, double tol) {
        for (const auto& s : a.solutions)
          if ((s - q).cwiseAbs().maxCoeff() < tol) return true;
        return false;
      };
      EXPECT_TRUE(contains(truth, 1e-6)) << truth.transpose();
      const IkResult n = lm->solve(X, chain->neutral());
      // A numerical answer (tolerance 1e-5) lies within about 1e-4 rad of an analytic branch.
      if (n.solved()) {
        EXPECT_TRUE(contains(n.q, 2e-3)) << n.q.transpose();
      }
      EXPECT_LE(a.solutions.size(), 8u * 64u);
    }
  }
}

// The wrist singularity (axes 4 and 6 aligned) leaves q4 − q6 (or q4 + q6) free: a path through
// it must keep the seed's split, not jump to whatever the closed form picks.
TEST(AnalyticIk, KeepsTheSeedsWristThroughTheSingularity) {
  for (const char* dh : {kOpw, kUr}) {
    const auto chain = chain_of(dh);
    auto analytic = make_ik_solver("analytic", chain);
    std::mt19937_64 rng(5);
    int checked = 0;
    for (int k = 0; k < 40; ++k) {
      VecX truth = test::random_configuration(*chain, rng);
      truth[4] = (k % 2) ? 0.0 : 3.141592653589793;  // sin(q5) = 0
      if (!chain->within_limits(truth)) continue;
      VecX seed = truth;
      for (int i = 0; i < 6; ++i) seed[i] += (i % 2 ? 0.004 : -0.004);
      IkSettings s;
      s.seed_distance = IkSeedDistance::kLargestJointMove;
      const IkResult r = analytic->solve(tree_fk(*chain, truth), seed, s);
      ASSERT_TRUE(r.solved()) << truth.transpose();
      EXPECT_LT((r.q - seed).cwiseAbs().maxCoeff(), 0.1)
          << "truth " << truth.transpose() << "\nanswer " << r.q.transpose();
      ++checked;
    }
    EXPECT_GE(checked, 20);
  }
}

TEST(Ik, RanksBySmallestLargestJointMove) {
  const VecX seed = VecX::Zero(2);
  VecX a(2), b(2);
  a << 0.3, 0.3;  // 2-norm 0.42, largest move 0.3
  b << 0.4, 0.0;  // 2-norm 0.40, largest move 0.4
  EXPECT_TRUE(closer_to_seed(b, a, seed, IkSeedDistance::kEuclidean));
  EXPECT_TRUE(closer_to_seed(a, b, seed, IkSeedDistance::kLargestJointMove));
  EXPECT_DOUBLE_EQ(seed_distance(a, seed, IkSeedDistance::kLargestJointMove), 0.3);
  // The analytic solver's answer is the branch the metric ranks first among all of them.
  const auto chain = chain_of(kUr);
  auto analytic = make_ik_solver("analytic", chain);
  std::mt19937_64 rng(6);
  IkSettings s;
  s.mode = IkMode::kAll;
  s.seed_distance = IkSeedDistance::kLargestJointMove;
  for (int k = 0; k < 50; ++k) {
    const Pose X = tree_fk(*chain, test::random_configuration(*chain, rng));
    const VecX seed6 = test::random_configuration(*chain, rng);
    const IkResult r = analytic->solve(X, seed6, s);
    ASSERT_TRUE(r.solved());
    for (const auto& q : r.solutions)
      EXPECT_LE((r.q - seed6).cwiseAbs().maxCoeff(), (q - seed6).cwiseAbs().maxCoeff() + 1e-12);
  }
}

// Tracking along a joint limit (issue 29): the seed has a joint at its limit, and the descent
// from the seed meets the next pose with that joint beyond it. The answer must then come from the
// bounded descent from the seed (that joint stopped, the others moving), not from a restart,
// which lands anywhere on the self-motion manifold.
TEST(Ik, SeedAtAJointLimitKeepsTheAnswerNextToTheSeed) {
  const auto chain = chain_of(k7r);
  auto dut = make_ik_solver("armkit", chain);
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(-0.02, 0.02);
  IkSettings s;
  s.max_iterations = 5000;  // iteration-bounded: independent of the machine's speed
  s.budget_s = 60.0;
  int near = 0, n = 0;
  for (int k = 0; k < 60; ++k) {
    VecX seed = test::random_configuration(*chain, rng);
    const int j = static_cast<int>(rng() % 7);
    seed[j] = chain->upper()[j];
    // The next pose has a solution 0.02 rad from the seed with joint j still at its limit; the
    // minimum-norm step towards it moves joint j out for about half of them.
    VecX next = seed;
    for (int i = 0; i < 7; ++i)
      if (i != j) next[i] += u(rng);
    const IkResult r = dut->solve(tree_fk(*chain, next), seed, s);
    ++n;
    if (r.solved() && r.attempts == 1 && (r.q - seed).cwiseAbs().maxCoeff() <= 0.1) ++near;
  }
  EXPECT_GE(near, n * 9 / 10) << near << " of " << n << " answers within 0.1 rad of the seed";
}

// The acceptance test (e.g. collision-free): the analytic solver moves on to the branches it
// accepts, and reports "unreachable" when it accepts none; the default solver then gives up at
// once instead of spending the budget; the numerical solvers restart.
TEST(Ik, AcceptanceTestPicksAnotherBranchOrGivesUp) {
  const auto chain = chain_of(kOpw);
  std::mt19937_64 rng(9);
  for (const char* name : {"analytic", "armkit"}) {
    auto dut = make_ik_solver(name, chain);
    int rejected = 0;
    for (int k = 0; k < 30; ++k) {
      const VecX truth = test::random_configuration(*chain, rng);
      const Pose X = tree_fk(*chain, truth);
      IkSettings s;
      // Only the truth's branch (its elbow and wrist) is accepted.
      s.accept = [&](const VecX& q) {
        return (q.head<6>() - truth)
                   .unaryExpr(
                       [](double d) { return std::abs(std::remainder(d, 2 * 3.141592653589793)); })
                   .maxCoeff() < 1e-6;
      };
      const IkResult r = dut->solve(X, chain->neutral(), s);
      ASSERT_TRUE(r.solved()) << name << " " << truth.transpose();
      EXPECT_TRUE(s.accept(r.q));
      rejected += r.rejected;
      s.accept = [](const VecX&) { return false; };
      s.budget_s = 1.0;
      const IkResult none = dut->solve(X, chain->neutral(), s);
      EXPECT_EQ(none.status, IkStatus::kUnreachable) << name;
      EXPECT_GT(none.rejected, 0);
      EXPECT_LT(none.elapsed_s, 0.1) << name << ": spent the budget on a settled question";
    }
    EXPECT_GT(rejected, 0) << name << ": the neutral seed's branch was never the truth's?";
  }
  auto lm = make_ik_solver("lm", chain_of(k7r));
  const auto seven = chain_of(k7r);
  int solved = 0;
  for (int k = 0; k < 20; ++k) {
    VecX truth = test::random_configuration(*seven, rng);
    truth[0] = -std::abs(truth[0]);
    IkSettings s;
    s.accept = [](const VecX& q) { return q[0] <= 0.0; };
    // Restarts until an accepted answer, capped by iterations rather than the wall clock (a
    // sanitizer build runs several times slower).
    s.budget_s = 10.0;
    s.max_iterations = 20000;
    VecX seed = seven->neutral();
    seed[0] = 1.0;  // the seed's own answer is likely refused
    const IkResult r = lm->solve(tree_fk(*seven, truth), seed, s);
    if (r.solved()) {
      ++solved;
      EXPECT_LE(r.q[0], 0.0);
    }
  }
  EXPECT_GE(solved, 18);
}

// The all-solutions search for 6R arms outside the closed-form families: every solution that
// 1,000 independent numerical runs find is among its answers.
TEST(SearchIk, FindsEverySolutionTheRestartsFind) {
  const auto chain = chain_of(kOffsetWrist);
  EXPECT_FALSE(analytic_ik_applies(*chain));
  auto search = make_ik_solver("search", chain);
  auto lm = make_ik_solver("lm", chain);
  EXPECT_THROW((void)make_ik_solver("search", chain_of(k7r)), InvalidArgument);
  std::mt19937_64 rng(12);
  IkSettings all;
  all.mode = IkMode::kAll;
  all.max_solutions = 1024;
  all.budget_s = 10.0;
  for (int k = 0; k < 3; ++k) {
    const VecX truth = test::random_configuration(*chain, rng);
    const Pose X = tree_fk(*chain, truth);
    const IkResult a = search->solve(X, chain->neutral(), all);
    ASSERT_TRUE(a.solved());
    auto contains = [&](const std::vector<VecX>& set, const VecX& q) {
      for (const auto& s : set)
        if ((s - q).cwiseAbs().maxCoeff() < 1e-3) return true;
      return false;
    };
    EXPECT_TRUE(contains(a.solutions, truth)) << truth.transpose();
    std::vector<VecX> found;
    IkSettings one;
    for (int i = 0; i < 1000; ++i) {
      one.seed = static_cast<std::uint64_t>(i + 1);
      const IkResult n = lm->solve(X, test::random_configuration(*chain, rng), one);
      if (n.solved() && !contains(found, n.q)) found.push_back(n.q);
    }
    EXPECT_GE(found.size(), 2u);
    for (const auto& q : found) EXPECT_TRUE(contains(a.solutions, q)) << q.transpose();
  }
}

// The general 6R search: on an arm with no parallel and no intersecting axes, every solution it
// returns meets the pose to 1e-9 by the tree FK, and every solution that 1,000 independent
// numerical runs find (each polished to 1e-12) is among its answers, on 20 poses.
TEST(General6rIk, FindsEverySolutionTheRestartsFind) {
  const auto chain = chain_of(kGeneral);
  {  // no two axes parallel or meeting, at the zero configuration (hence at every one)
    ChainWorkspace ws(*chain);
    forward_kinematics(*chain, ws, VecX::Zero(6));
    for (size_t i = 0; i < 6; ++i)
      for (size_t j = i + 1; j < 6; ++j) {
        const Vec3 wi = ws.R_WE[i].col(2), wj = ws.R_WE[j].col(2), n = wi.cross(wj);
        ASSERT_GT(n.norm(), 0.05) << i << " " << j;
        EXPECT_GT(std::abs((ws.p_WE[j] - ws.p_WE[i]).dot(n)) / n.norm(), 0.005) << i << " " << j;
      }
  }
  EXPECT_FALSE(analytic_ik_applies(*chain));
  auto search = make_ik_solver("search", chain);
  EXPECT_EQ(search->name(), "general_6r");
  EXPECT_THROW((void)make_ik_solver("general_6r", chain_of(k7r)), InvalidArgument);
  auto lm = make_ik_solver("lm", chain);
  std::mt19937_64 rng(29);
  IkSettings all;
  all.mode = IkMode::kAll;
  all.max_solutions = 1024;
  all.budget_s = 10.0;
  IkSettings one;
  one.max_iterations = 400;
  one.budget_s = 10.0;
  IkSettings polish = one;
  polish.tolerance = Vec6::Constant(1e-12);
  polish.max_iterations = 50;
  auto contains = [](const std::vector<VecX>& set, const VecX& q) {
    for (const auto& s : set)
      if ((s - q).cwiseAbs().maxCoeff() < 1e-3) return true;
    return false;
  };
  int restart_solutions = 0;
  for (int k = 0; k < 20; ++k) {
    const VecX truth = test::random_configuration(*chain, rng);
    const Pose X = tree_fk(*chain, truth);
    const IkResult a = search->solve(X, chain->neutral(), all);
    ASSERT_TRUE(a.solved());
    EXPECT_TRUE(contains(a.solutions, truth)) << truth.transpose();
    for (const auto& q : a.solutions) {
      EXPECT_TRUE(chain->within_limits(q));
      const Vec6 e = pose_error(X, tree_fk(*chain, q));
      EXPECT_LE(e.cwiseAbs().maxCoeff(), 1e-9) << q.transpose();
    }
    std::vector<VecX> found;
    for (int i = 0; i < 1000; ++i) {
      one.seed = static_cast<std::uint64_t>(1000 * k + i + 1);
      IkResult n = lm->solve(X, test::random_configuration(*chain, rng), one);
      if (!n.solved()) continue;
      const IkResult p = lm->solve(X, n.q, polish);
      if (p.solved() && (p.q - n.q).cwiseAbs().maxCoeff() < 0.01) n.q = p.q;
      if (contains(found, n.q)) continue;
      found.push_back(n.q);
      EXPECT_TRUE(contains(a.solutions, n.q)) << "pose " << k << ": " << n.q.transpose();
    }
    restart_solutions += static_cast<int>(found.size());
  }
  EXPECT_GE(restart_solutions, 40);
  // An acceptance test keeps only the solutions it accepts.
  const Pose X = tree_fk(*chain, test::random_configuration(*chain, rng));
  const IkResult every = search->solve(X, chain->neutral(), all);
  IkSettings picky = all;
  picky.accept = [](const VecX& q) { return q[0] <= 0.0; };
  const IkResult some = search->solve(X, chain->neutral(), picky);
  int negative = 0;
  for (const auto& q : every.solutions) negative += q[0] <= 0.0;
  EXPECT_EQ(static_cast<int>(some.solutions.size()), negative);
  EXPECT_EQ(some.rejected, static_cast<int>(every.solutions.size()) - negative);
  for (const auto& q : some.solutions) EXPECT_LE(q[0], 0.0);
  // Out of reach: no solution, and no claim of a proof either.
  Pose far = X;
  far.translation() = Vec3(3.0, 0.0, 0.0);
  const IkResult none = search->solve(far, chain->neutral(), all);
  EXPECT_EQ(none.status, IkStatus::kNoSolutionInBudget);
  EXPECT_TRUE(none.solutions.empty());
}

TEST(Ik, DeterministicForASeed) {
  const auto chain = chain_of(k7r);
  auto a = make_ik_solver("armkit", chain);
  auto b = make_ik_solver("armkit", chain);
  std::mt19937_64 rng(2);
  IkSettings s;
  s.max_iterations = 2000;  // iteration-bounded: independent of the machine's speed
  s.budget_s = 60.0;        // so the wall clock never ends a run first on a busy machine
  for (int k = 0; k < 50; ++k) {
    const Pose X = tree_fk(*chain, test::random_configuration(*chain, rng));
    const IkResult ra = a->solve(X, chain->neutral(), s), rb = b->solve(X, chain->neutral(), s);
    ASSERT_EQ(ra.solved(), rb.solved());
    if (ra.solved()) {
      EXPECT_TRUE(ra.q == rb.q);
    }
  }
}

// Iterations of the default solver over protocol A's queries (uniform configurations, the middle
// of the limits as the seed): the share of queries that needed more than `over`, with the clock
// out of the way.
double share_over(const char* name, const char* dh, int queries, int over) {
  const auto chain = chain_of(dh);
  auto dut = make_ik_solver("armkit", chain);
  std::mt19937_64 rng(7);
  IkSettings s;
  s.budget_s = 60.0;
  s.max_iterations = 100000;
  int slow = 0;
  for (int k = 0; k < queries; ++k) {
    const IkResult r =
        dut->solve(tree_fk(*chain, test::random_configuration(*chain, rng)), chain->neutral(), s);
    EXPECT_TRUE(r.solved());
    slow += r.iterations > over;
  }
  const double share = static_cast<double>(slow) / queries;
  std::printf("%s: %.1f%% of %d queries over %d iterations\n", name, 100 * share, queries, over);
  return share;
}

// On the offset-wrist arm the restarts after the seed start from the branches of a coarse scan
// of the search residual, not at random: the long tail of restarts is gone.
TEST(Ik, OffsetWristRestartsFromApproximateBranches) {
  // Measured: 9.8 % of the queries over 60 iterations with uniform restarts, 0.8 % now.
  EXPECT_LE(share_over("offset wrist", kOffsetWrist, 400, 60), 0.02);
}

// On a redundant arm a restart that meets the pose beyond a limit slides along the self-motion
// into the limits rather than being dropped, and a descent cut just short of the tolerance gets
// a few more steps.
TEST(Ik, RedundantArmKeepsARestartThatMetThePoseBeyondALimit) {
  // Measured: 0.5 % of the queries over 80 iterations when such restarts were dropped, 0.1 % now.
  EXPECT_LE(share_over("7R", k7r, 1500, 80), 0.0025);
}

TEST(Ik, PositionOnlyAndModes) {
  const auto chain = chain_of(k5r);  // 5 joints: position-only targets are the natural use
  auto dut = make_ik_solver("armkit", chain);
  IkSettings s;
  s.tolerance = IkSettings::position_only(1e-5);
  Pose X = Pose::Identity();
  X.translation() = Vec3(0.25, 0.1, 0.2);
  X.linear() = rotation_from_rpy(0.3, 0.2, 0.1);  // orientation not reachable with 5 joints
  const IkResult r = dut->solve(X, chain->neutral(), s);
  ASSERT_TRUE(r.solved());
  EXPECT_LT((tree_fk(*chain, r.q).translation() - X.translation()).cwiseAbs().maxCoeff(), 1e-5);
  s.mode = IkMode::kAll;
  s.budget_s = 0.01;
  const IkResult all = dut->solve(X, chain->neutral(), s);
  ASSERT_TRUE(all.solved());
  EXPECT_GE(all.solutions.size(), 2u);  // a redundant position problem: many answers
  for (size_t i = 0; i < all.solutions.size(); ++i)
    for (size_t j = i + 1; j < all.solutions.size(); ++j)
      EXPECT_GT((all.solutions[i] - all.solutions[j]).cwiseAbs().maxCoeff(), s.distinct);
}

TEST(VelocityIk, InvertsTheJacobianAndDampsNearSingularities) {
  const auto chain = chain_of(kOpw);
  ChainWorkspace ws(*chain);
  std::mt19937_64 rng(4);
  const VecX q = test::random_configuration(*chain, rng);
  Vec6 twist;
  twist << 0.1, -0.05, 0.02, 0.1, 0.2, -0.1;
  const VelocityIkResult r = velocity_ik(*chain, ws, q, twist);
  jacobian(*chain, ws, q);
  EXPECT_LT((ws.J * r.qdot - twist).norm(), 1e-9);
  EXPECT_GT(r.manipulability, 0.0);
  EXPECT_EQ(r.damping, 0.0);
  // Wrist singularity (q5 = 0 aligns axes 4 and 6): finite, damped, manipulability ~0.
  VecX qs = VecX::Zero(6);
  qs[1] = 0.3;
  qs[2] = 0.4;
  const VelocityIkResult s = velocity_ik(*chain, ws, qs, twist);
  EXPECT_TRUE(s.qdot.allFinite());
  EXPECT_LT(s.manipulability, 1e-6);
  EXPECT_GT(s.damping, 0.0);
  EXPECT_THROW((void)velocity_ik(*chain, ws, VecX::Zero(5), twist), InvalidArgument);
}

TEST(PoseError, IsTheRotationVectorAndTranslation) {
  Pose A = Pose::Identity(), B = Pose::Identity();
  B.linear() = Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix();
  B.translation() = Vec3(0.1, 0.2, 0.3);
  const Vec6 e = pose_error(B, A);
  EXPECT_NEAR(e[5], 0.3, 1e-15);
  EXPECT_NEAR(e[0], 0.1, 1e-15);
  A.linear() = Eigen::AngleAxisd(3.1, Vec3::UnitX()).toRotationMatrix();
  EXPECT_NEAR(pose_error(Pose::Identity(), A).tail<3>().norm(), 3.1, 1e-12);
}

// Tracking joint paths of a 7R arm through its elbow and wrist singularities (0.01 rad steps,
// each query seeded by the last answer, as ik-bench's tracking track does): the continuation
// from the seed keeps the answers joined to the seed. Without it, 3 of the 53 paths have a step
// of more than 0.1 rad (worst 0.35 rad); with it, at most 1.
TEST(Ik, ContinuationTracksThroughASingularityWithoutJumps) {
  const auto chain = chain_of(k7r);
  auto dut = make_ik_solver("armkit", chain);
  int jumps[2] = {0, 0}, paths = 0;
  for (const bool continuation : {false, true}) {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    paths = 0;
    for (int k = 0; k < 60; ++k) {
      VecX center = test::random_configuration(*chain, rng);
      const int j = (k % 2) ? 3 : 5;  // the elbow, the wrist
      center[j] = 0.0;
      VecX d(7);
      for (int i = 0; i < 7; ++i) d[i] = 0.3 * u(rng);
      d[j] = 1.0;
      bool inside = true;
      for (int s = -30; s <= 30; ++s)
        inside = inside && chain->within_limits(center + s * 0.01 * d);
      if (!inside) continue;
      ++paths;
      VecX prev = center - 0.3 * d;
      double worst = 0;
      for (int s = -29; s <= 30; ++s) {
        IkSettings st;
        st.seed_distance = IkSeedDistance::kLargestJointMove;
        st.local_restarts = 12;
        st.max_iterations = 20000;  // iteration-bounded: independent of the machine's speed
        st.budget_s = 60;
        st.continuation = continuation;
        const IkResult r = dut->solve(tree_fk(*chain, center + s * 0.01 * d), prev, st);
        ASSERT_TRUE(r.solved()) << "path " << k << " step " << s;
        worst = std::max(worst, (r.q - prev).cwiseAbs().maxCoeff());
        prev = r.q;
      }
      jumps[continuation ? 1 : 0] += worst > 0.1 ? 1 : 0;
    }
  }
  EXPECT_GE(paths, 40);
  EXPECT_LE(jumps[1], 1) << "paths with a step over 0.1 rad, of " << paths;
  EXPECT_LT(jumps[1], jumps[0]) << "without the continuation: " << jumps[0];
}

// A tracked step of more than 0.08 rad on a 7R arm: the answer is a local minimum of the largest
// joint move along the self-motion (moving a little either way along the null space of the
// Jacobian, then back onto the pose, does not shrink it). Before the self-motion reduction, 115 of
// the 150 such steps could shrink that way.
TEST(Ik, ALargeTrackedStepOfA7rArmHasTheSmallestLargestJointMove) {
  const auto chain = chain_of(k7r);
  auto dut = make_ik_solver("armkit", chain);
  ChainWorkspace ws(*chain);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  int large = 0, shrinkable = 0;
  for (int k = 0; k < 400; ++k) {
    const VecX seed = test::random_configuration(*chain, rng);
    VecX d(7);
    for (int i = 0; i < 7; ++i) d[i] = 0.04 * u(rng);
    d[k % 7] = 0.1;
    const VecX truth = seed + d;
    if (!chain->within_limits(seed) || !chain->within_limits(truth)) continue;
    IkSettings st;
    st.seed_distance = IkSeedDistance::kLargestJointMove;
    st.local_restarts = 12;
    st.max_iterations = 20000;
    st.budget_s = 60;
    const Pose X = tree_fk(*chain, truth);
    const Vec6 gap = pose_error(X, tree_fk(*chain, seed));
    if (gap.head<3>().norm() > 0.05 || gap.tail<3>().norm() > 0.25) continue;  // not tracked
    const IkResult r = dut->solve(X, seed, st);
    ASSERT_TRUE(r.solved());
    const double step = (r.q - seed).cwiseAbs().maxCoeff();
    if (step <= 0.08) continue;
    ++large;
    jacobian(*chain, ws, r.q);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(ws.J, Eigen::ComputeFullV);
    bool shrinks = false;
    for (const double eps : {-0.01, 0.01}) {
      VecX q = r.q + eps * svd.matrixV().col(6);
      for (int it = 0; it < 20; ++it) {
        jacobian(*chain, ws, q);
        const Vec6 e = pose_error(X, ws.X_WT);
        if (e.norm() < 1e-12) break;
        q += ws.J.transpose() * (ws.J * ws.J.transpose()).ldlt().solve(e);
      }
      shrinks =
          shrinks || (chain->within_limits(q) && (q - seed).cwiseAbs().maxCoeff() < step - 1e-4);
    }
    shrinkable += shrinks ? 1 : 0;
  }
  EXPECT_GE(large, 10);
  EXPECT_EQ(shrinkable, 0) << "of " << large << " steps over 0.08 rad";
}

}  // namespace
}  // namespace armkit
