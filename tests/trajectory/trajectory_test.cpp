// Trajectory layer: closed forms, analytic limit checks on random paths (fixed seed), C2
// continuity, rest at both ends, file round trips, bad inputs (message text checked).

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "armkit/core/error.hpp"
#include "armkit/core/random.hpp"
#include "armkit/trajectory/spline_timing.hpp"
#include "armkit/trajectory/time_optimal.hpp"
#include "armkit/trajectory/trajectory_io.hpp"
#include "band_matrix.hpp"  // src/trajectory: the band Cholesky of the interior points
#include "spline_core.hpp"  // src/trajectory: the spline solve and its sensitivities

namespace armkit {
namespace {

using Rng = SplitMix64;

// mega6's limits (rad/s, rad/s²): 320/170 deg/s, 1150/570 deg/s².
TrajectoryLimits mega6_limits() {
  TrajectoryLimits L;
  const double d = M_PI / 180.0;
  L.joint_names = {"base_yaw", "shoulder", "elbow", "wrist_roll", "wrist_pitch", "tool_roll"};
  L.velocity.resize(6);
  L.acceleration.resize(6);
  L.velocity << 320 * d, 170 * d, 170 * d, 320 * d, 320 * d, 320 * d;
  L.acceleration << 1150 * d, 570 * d, 570 * d, 1150 * d, 1150 * d, 1150 * d;
  return L;
}

MatX random_path(Rng& rng, int n) {
  MatX P(6, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 6; ++j) P(j, i) = (rng.uniform() - 0.5) * M_PI;
  return P;
}

CubicTrajectory line_path(double d) {
  VecX t(2);
  t << 0.0, 1.0;
  MatX c = MatX::Zero(1, 4);
  c(0, 1) = d;
  return CubicTrajectory({}, t, c);
}

TrajectoryLimits one_joint(double v, double a) {
  TrajectoryLimits L;
  L.velocity = VecX::Constant(1, v);
  L.acceleration = VecX::Constant(1, a);
  return L;
}

TEST(TimeOptimal, ClosedFormAccelerationLimited) {
  EXPECT_NEAR(rest_to_rest_time(0.718599, 4.54, 28.0), 0.320401, 1e-6);
  const auto r = time_optimal_profile(line_path(0.718599), one_joint(4.54, 28.0), {1001});
  ASSERT_TRUE(r.feasible);
  EXPECT_NEAR(r.duration, 0.320401, 1e-6);
}

TEST(TimeOptimal, ClosedFormVelocityLimited) {
  // T = d/v + v/a.
  EXPECT_DOUBLE_EQ(rest_to_rest_time(2.0, 1.5, 5.0), 2.0 / 1.5 + 1.5 / 5.0);
  const double exact = 2.0 / 1.5 + 1.5 / 5.0;
  const auto coarse = time_optimal_profile(line_path(2.0), one_joint(1.5, 5.0), {1001});
  const auto fine = time_optimal_profile(line_path(2.0), one_joint(1.5, 5.0), {40001});
  EXPECT_NEAR(coarse.duration, exact, 1e-4);
  EXPECT_NEAR(fine.duration, exact, 1e-6);
  EXPECT_LT(std::abs(fine.duration - exact), std::abs(coarse.duration - exact) + 1e-15);
}

TEST(TimeOptimal, GridConvergesOnRandomSplines) {
  Rng rng{7};
  const TrajectoryLimits L = mega6_limits();
  for (int k = 0; k < 5; ++k) {
    const MatX P = random_path(rng, 6);
    const auto dut = NaiveSplineTimeParameterizer(KnotSpacing::kChordLength).compute(P, L);
    ASSERT_TRUE(dut.ok());
    const GridConvergence g = time_optimal_convergence(dut.trajectory, L, 1001);
    EXPECT_LT(g.relative_change, 2e-3);
    // The reference is a lower bound for any feasible timing of the same curve.
    EXPECT_LE(g.duration_fine, dut.trajectory.duration() * (1.0 + 1e-3));
  }
}

// Curves that (nearly) stop: 180° reversals and a near-reversal, through the armkit method and the
// rest spline. The reference must converge (< 0.2 % between N and 2N at the bench's default) and
// keep converging monotonically at finer grids (the former start-only discretisation of the
// acceleration bound jumped by tens of % at 16k points).
TEST(TimeOptimal, GridConvergesOnReversals) {
  const TrajectoryLimits L = mega6_limits();
  MatX rev(6, 3), near(6, 4);
  rev.col(0).setZero();
  rev.col(1).setConstant(1.0);
  rev.col(2).setZero();
  near << 0.0, 1.0, 0.02, 1.1,  //
      0.0, 0.8, 0.01, 0.9,      //
      0.0, -0.5, 0.0, -0.6,     //
      0.0, 1.2, 0.05, 1.0,      //
      0.0, 0.3, -0.01, 0.2,     //
      0.0, 0.0, 0.0, 0.0;
  for (const MatX* P : {&rev, &near})
    for (const char* method : {"armkit", "spline_chord"}) {
      const auto r = make_time_parameterizer(method)->compute(*P, L);
      ASSERT_TRUE(r.ok()) << method;
      const GridConvergence g = time_optimal_convergence(r.trajectory, L, 2001);
      EXPECT_LT(g.relative_change, 2e-3) << method;
      double prev = g.duration;
      for (int n : {4002, 8004, 16008}) {
        const double T = time_optimal_profile(r.trajectory, L, {n}).duration;
        EXPECT_LE(T, prev * (1.0 + 1e-9)) << method << " at " << n;  // conservative: from above
        EXPECT_LT(std::abs(T - prev) / T, 2e-3) << method << " at " << n;
        prev = T;
      }
      EXPECT_LE(prev, r.trajectory.duration() * (1.0 + 1e-9)) << method;
    }
}

// A path that stops at every waypoint (the trapezoids: q' = 0 at the knots) is timed exactly by
// its own trapezoid, and the reference sees that at any grid (rest at the ends with q' = 0 does not
// force ṡ = 0, and knots are grid points).
TEST(TimeOptimal, TrapezoidIsItsOwnOptimum) {
  Rng rng{11};
  const TrajectoryLimits L = mega6_limits();
  const MatX P = random_path(rng, 8);
  const auto r = make_time_parameterizer("trapezoid_per_segment")->compute(P, L);
  ASSERT_TRUE(r.ok());
  for (int n : {1001, 2002, 4004})
    EXPECT_NEAR(time_optimal_profile(r.trajectory, L, {n}).duration, r.trajectory.duration(),
                1e-9 * r.trajectory.duration());
}

// The former start-only (collocation) discretisation, kept selectable, is what did not converge.
TEST(TimeOptimal, CollocationStillSelectable) {
  const auto r = time_optimal_profile(line_path(0.718599), one_joint(4.54, 28.0),
                                      {1001, TimeOptimalDiscretization::kCollocation, false});
  ASSERT_TRUE(r.feasible);
  EXPECT_NEAR(r.duration, 0.320401, 1e-4);
}

TEST(RestSpline, C2ThroughWaypointsAndAtRest) {
  Rng rng{11};
  for (int n : {2, 3, 5, 12}) {
    const MatX P = random_path(rng, n);
    VecX h(n + 1);
    for (int k = 0; k <= n; ++k) h[k] = 0.05 + rng.uniform();
    const CubicTrajectory dut = rest_spline(P, h);
    ASSERT_EQ(dut.num_segments(), n + 1);
    const VecX& t = dut.knot_times();
    const MatX& c = dut.coefficients();
    // C2: each segment's end value equals the next segment's start value.
    for (int k = 0; k + 1 < dut.num_segments(); ++k) {
      const double hk = t[k + 1] - t[k];
      for (int j = 0; j < 6; ++j) {
        const double a0 = c(j, 4 * k), a1 = c(j, 4 * k + 1), a2 = c(j, 4 * k + 2),
                     a3 = c(j, 4 * k + 3);
        EXPECT_NEAR(a0 + hk * (a1 + hk * (a2 + hk * a3)), c(j, 4 * k + 4), 1e-9);
        EXPECT_NEAR(a1 + hk * (2 * a2 + 3 * a3 * hk), c(j, 4 * k + 5), 1e-9);
        EXPECT_NEAR(2 * a2 + 6 * a3 * hk, 2 * c(j, 4 * k + 6), 1e-8);
      }
    }
    // Rest at both ends, through every waypoint (knots 1 and N−1 are the extra knots).
    EXPECT_LT(dut.knot_velocity(0).norm(), 1e-12);
    EXPECT_LT(dut.knot_acceleration(0).norm(), 1e-12);
    EXPECT_LT(dut.knot_velocity(n + 1).norm(), 1e-9);
    EXPECT_LT(dut.knot_acceleration(n + 1).norm(), 1e-9);
    EXPECT_LT((dut.knot_position(0) - P.col(0)).norm(), 1e-12);
    EXPECT_LT((dut.knot_position(n + 1) - P.col(n - 1)).norm(), 1e-9);
    for (int i = 1; i + 1 < n; ++i)
      EXPECT_LT((dut.knot_position(i + 1) - P.col(i)).norm(), 1e-9) << "waypoint " << i;
  }
}

// The analytic derivatives of the knot accelerations and velocities with respect to every
// segment duration (implicit differentiation of the spline system, which the knot-time
// optimiser's gradients use) against central differences, on random paths and durations.
TEST(RestSpline, SensitivitiesMatchFiniteDifferences) {
  Rng rng{77};
  for (int n : {2, 3, 4, 7}) {
    const MatX P = random_path(rng, n);
    VecX h(n + 1);
    for (Eigen::Index k = 0; k < h.size(); ++k) h[k] = 0.05 + rng.uniform();
    detail::RestSplineWork w(6, n), wp(6, n), wm(6, n);
    ASSERT_TRUE(w.solve(P, h.data()));
    MatX G, dM, dV;
    for (int i = 0; i <= n; ++i) {
      w.sensitivities(h.data(), i, G, dM, dV);
      const double eps = 1e-6 * h[i];
      VecX hp = h, hm = h;
      hp[i] += eps;
      hm[i] -= eps;
      ASSERT_TRUE(wp.solve(P, hp.data()));
      ASSERT_TRUE(wm.solve(P, hm.data()));
      const MatX fdM = (wp.M - wm.M) / (2.0 * eps), fdV = (wp.V - wm.V) / (2.0 * eps);
      const double scale = 1.0 + fdM.cwiseAbs().maxCoeff() + fdV.cwiseAbs().maxCoeff();
      EXPECT_LT((dM - fdM).cwiseAbs().maxCoeff(), 1e-5 * scale) << "n " << n << ", h_" << i;
      EXPECT_LT((dV - fdV).cwiseAbs().maxCoeff(), 1e-5 * scale) << "n " << n << ", h_" << i;
    }
  }
}

// The band Cholesky factor and solve (the interior points' Newton systems) against a dense
// solve, for several sizes and bandwidths (the bandwidth clipped to the size); a matrix that is
// not positive definite is refused.
TEST(BandMatrix, SolvesLikeDenseCholesky) {
  Rng rng{79};
  for (int n : {1, 2, 5, 17}) {
    for (int bw : {0, 1, 3, 8}) {
      detail::Band b;
      b.reset(n, bw);
      MatX A = MatX::Zero(n, n);
      for (int c = 0; c < n; ++c)
        for (int r = c; r <= std::min(n - 1, c + b.bw); ++r) {
          const double v = r == c ? 4.0 + 2.0 * bw + rng.uniform() : 2.0 * rng.uniform() - 1.0;
          b.add(r, c, v);
          A(r, c) = A(c, r) = v;
        }
      VecX rhs(n);
      for (int i = 0; i < n; ++i) rhs[i] = 2.0 * rng.uniform() - 1.0;
      ASSERT_TRUE(b.factor()) << "n " << n << ", bw " << bw;
      VecX x = rhs;
      b.solve(x);
      const VecX ref = A.llt().solve(rhs);
      EXPECT_LT((x - ref).cwiseAbs().maxCoeff(), 1e-12) << "n " << n << ", bw " << bw;
      EXPECT_LT((A * x - rhs).cwiseAbs().maxCoeff(), 1e-12) << "n " << n << ", bw " << bw;
    }
  }
  detail::Band bad;
  bad.reset(3, 1);
  bad.add(0, 0, 1.0);
  bad.add(1, 0, 2.0);  // A = [1 2; 2 1] in the leading block: indefinite
  bad.add(1, 1, 1.0);
  bad.add(2, 2, 1.0);
  EXPECT_FALSE(bad.factor());
}

// The windowed sensitivities (the barrier optimiser's Jacobian) equal the full ones when the
// window covers the spline, and stay close on a long spline with a narrow window.
TEST(RestSpline, LocalSensitivitiesMatchFullOnes) {
  Rng rng{78};
  for (int n : {2, 3, 5, 30}) {
    const MatX P = random_path(rng, n);
    VecX h(n + 1);
    for (Eigen::Index k = 0; k < h.size(); ++k) h[k] = 0.2 + rng.uniform();
    detail::RestSplineWork w(6, n);
    ASSERT_TRUE(w.solve(P, h.data()));
    MatX G, dM, dV, lM(6, n + 2), lV(6, n + 2);
    for (int i = 0; i <= n; ++i) {
      w.sensitivities(h.data(), i, G, dM, dV);
      for (int width : {n + 2, 8}) {
        int first = 0, last = -1;
        lM.setConstant(1e9);
        lV.setConstant(1e9);
        w.local_sensitivities(h.data(), i, width, lM, lV, first, last);
        ASSERT_LE(first, std::max(0, i - 2));
        ASSERT_GE(last, std::min(n + 1, i + 2));
        const double scale = 1.0 + dM.cwiseAbs().maxCoeff() + dV.cwiseAbs().maxCoeff();
        const double tol = width > n ? 1e-9 : 1e-3;
        for (int k = first; k <= last; ++k) {
          EXPECT_LT((lM.col(k) - dM.col(k)).cwiseAbs().maxCoeff(), tol * scale)
              << "n " << n << ", h_" << i << ", knot " << k << ", width " << width;
          EXPECT_LT((lV.col(k) - dV.col(k)).cwiseAbs().maxCoeff(), tol * scale)
              << "n " << n << ", h_" << i << ", knot " << k << ", width " << width;
        }
      }
    }
  }
}

TEST(Limits, AnalyticCheckBoundsDenseSampling) {
  Rng rng{3};
  const TrajectoryLimits L = mega6_limits();
  const MatX P = random_path(rng, 8);
  VecX h = VecX::Constant(9, 0.3);
  const CubicTrajectory dut = rest_spline(P, h);
  const double analytic = max_limit_ratio(dut, L);
  const SampledTrajectory s = dut.sample(20000.0);
  double sampled = 0.0;
  for (Eigen::Index i = 0; i < s.time.size(); ++i)
    for (int j = 0; j < 6; ++j)
      sampled = std::max({sampled, std::abs(s.velocity(j, i)) / L.velocity[j],
                          std::abs(s.acceleration(j, i)) / L.acceleration[j]});
  EXPECT_LE(sampled, analytic * (1 + 1e-12));
  EXPECT_GT(sampled, analytic * (1 - 1e-4));  // the check is tight, not loose
}

// Every feasible method on random paths: within the limits (analytic), endpoints at rest.
TEST(Methods, RandomPathsWithinLimitsAndAtRest) {
  const TrajectoryLimits L = mega6_limits();
  for (const std::string name :
       {"armkit", "spline_uniform", "spline_chord", "trapezoid_per_segment"}) {
    const auto dut = make_time_parameterizer(name);
    Rng rng{42};
    for (int k = 0; k < 8; ++k) {
      const int n = 4 + static_cast<int>(rng.uniform() * 9);
      const MatX P = random_path(rng, n);
      const TimingResult r = dut->compute(P, L);
      ASSERT_TRUE(r.ok()) << name << ": " << r.diagnostics.message;
      const CubicTrajectory& t = r.trajectory;
      EXPECT_LE(max_limit_violation(t, L), 1e-9) << name << " path " << k;
      EXPECT_LT((t.knot_position(0) - P.col(0)).norm(), 1e-9);
      EXPECT_LT((t.knot_position(t.num_knots() - 1) - P.col(n - 1)).norm(), 1e-9);
      EXPECT_LT(t.knot_velocity(0).norm(), 1e-9);
      EXPECT_LT(t.knot_velocity(t.num_knots() - 1).norm(), 1e-9);
      if (name != "trapezoid_per_segment") {
        EXPECT_LT(t.knot_acceleration(0).norm(), 1e-9);
        EXPECT_LT(t.knot_acceleration(t.num_knots() - 1).norm(), 1e-9);
      }
      // No timing beats the time-optimal profile of its own curve. (Not for the trapezoid: its
      // curve, parameterised by its own time, stops at every waypoint, where the grid reference
      // converges slowly and overestimates by ~0.5%.)
      if (name != "trapezoid_per_segment") {
        const double ref = time_optimal_profile(t, L, {2001}).duration;
        EXPECT_GE(t.duration(), ref * (1.0 - 2e-3)) << name;
      }
    }
  }
}

// The densified curve keeps every input waypoint as a knot, moves by at most the tolerance from
// the raw-waypoint spline, and is timed within 10 % of the optimum of its own curve (p95 target).
TEST(Armkit, DensifiedCurveKeepsWaypointsAndToleranceAndIsNearOptimal) {
  const TrajectoryLimits L = mega6_limits();
  const SplineTimeParameterizer dut;
  Rng rng{77};
  for (int k = 0; k < 6; ++k) {
    const int n = 4 + 3 * k;
    const MatX P = random_path(rng, n);
    const TimingResult r = dut.compute(P, L);
    ASSERT_TRUE(r.ok()) << r.diagnostics.message;
    const CubicTrajectory& t = r.trajectory;
    EXPECT_GT(t.num_knots(), n + 2) << "densification was not used: " << r.diagnostics.message;
    EXPECT_LE(r.diagnostics.path_deviation, dut.settings().deviation_tolerance);
    EXPECT_LE(max_limit_violation(t, L), 1e-9);
    int found = 0;
    for (int i = 0; i < n; ++i)
      for (int q = 0; q < t.num_knots(); ++q)
        if ((t.knot_position(q) - P.col(i)).cwiseAbs().maxCoeff() <= 1e-9) {
          ++found;
          break;
        }
    EXPECT_EQ(found, n) << "path " << k;
    const double ref = time_optimal_profile(t, L, {2001}).duration;
    EXPECT_LE(t.duration(), 1.10 * ref) << "path " << k;
  }
}

// A zero tolerance rejects every densified curve: the raw-waypoint spline (n + 2 knots) is kept,
// still within the limits and faster than the naive chord-length baseline.
TEST(Armkit, ZeroToleranceKeepsRawSpline) {
  const TrajectoryLimits L = mega6_limits();
  SplineTimingSettings st;
  st.deviation_tolerance = 0.0;
  const SplineTimeParameterizer dut(st);
  Rng rng{31};
  const MatX P = random_path(rng, 7);
  const TimingResult r = dut.compute(P, L);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.trajectory.num_knots(), 9);
  EXPECT_EQ(r.diagnostics.path_deviation, 0.0);
  EXPECT_NE(r.diagnostics.message.find("kept the raw-waypoint spline"), std::string::npos);
  EXPECT_LE(max_limit_violation(r.trajectory, L), 1e-9);
  const double chord = make_time_parameterizer("spline_chord")->compute(P, L).trajectory.duration();
  EXPECT_LT(r.trajectory.duration(), chord);
}

TEST(Armkit, BadSettingsThrow) {
  SplineTimingSettings st;
  st.dense_segments = 0;
  try {
    const SplineTimeParameterizer dut(st);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("dense_segments >= 1"), std::string::npos) << e.what();
  }
  SplineTimingSettings no_evaluations;
  no_evaluations.nlopt_max_evaluations = 0;
  EXPECT_THROW(SplineTimeParameterizer{no_evaluations}, InvalidArgument);
}

TEST(Armkit, SingleJointNearClosedForm) {
  const auto dut = make_time_parameterizer("armkit");
  MatX P(1, 2);
  P << 0.0, 0.718599;
  const TimingResult r = dut->compute(P, one_joint(4.54, 28.0));
  ASSERT_TRUE(r.ok());
  EXPECT_GE(r.trajectory.duration(), 0.320401 - 1e-6);  // cannot beat bang-bang
  EXPECT_LE(r.trajectory.duration(), 1.15 * 0.320401);
  EXPECT_LE(r.diagnostics.max_violation, 1e-9);
}

// Both knot-time optimisers (the interior point, the default, and NLopt's SLSQP): on short paths
// (few knots) they shorten the local re-timing's result towards the time optimum, and the result
// stays within every limit.
TEST(Armkit, KnotTimeOptimisersShortenShortPaths) {
  struct Case {
    double d, v, a;
  };
  for (const Case& c : {Case{0.718599, 4.54, 28.0}, Case{-1.2, 2.967, 9.948}}) {
    MatX P(1, 2);
    P << 0.0, c.d;
    const TrajectoryLimits L = one_joint(c.v, c.a);
    const double optimum = rest_to_rest_time(c.d, c.v, c.a);
    SplineTimingSettings without;
    without.knot_optimizer = KnotTimeOptimizer::kNone;
    const TimingResult off = SplineTimeParameterizer(without).compute(P, L);
    ASSERT_TRUE(off.ok());
    for (KnotTimeOptimizer k : {KnotTimeOptimizer::kInteriorPoint, KnotTimeOptimizer::kSlsqp}) {
      SplineTimingSettings with;
      with.knot_optimizer = k;
      const TimingResult on = SplineTimeParameterizer(with).compute(P, L);
      ASSERT_TRUE(on.ok());
      EXPECT_LE(on.diagnostics.max_violation, 1e-9);
      EXPECT_GE(on.trajectory.duration(), optimum - 1e-6);
      EXPECT_LE(on.trajectory.duration(), 1.02 * optimum) << "d " << c.d;
      EXPECT_LT(on.trajectory.duration(), off.trajectory.duration() - 0.01 * optimum)
          << "d " << c.d;
    }
  }
}

// The interior point on a long spline (85 knots on a straight line, beyond SLSQP's reach):
// within the limits and within 1 % of the time optimum of its own curve.
TEST(Armkit, InteriorPointNearOptimalOnLongSplines) {
  const TrajectoryLimits L = mega6_limits();
  VecX a(6), b(6);
  a << 0.1, -0.4, 0.3, 0.9, -1.0, 0.2;
  b << 1.2, 0.5, -0.6, -0.3, 0.8, -1.1;
  const int n = 37;
  MatX P(6, n);
  for (int i = 0; i < n; ++i) P.col(i) = a + (b - a) * (static_cast<double>(i) / (n - 1));
  SplineTimingSettings none;
  none.knot_optimizer = KnotTimeOptimizer::kNone;
  const TimingResult off = SplineTimeParameterizer(none).compute(P, L);
  const TimingResult on = SplineTimeParameterizer().compute(P, L);
  ASSERT_TRUE(off.ok() && on.ok());
  EXPECT_LE(on.diagnostics.max_violation, 1e-9);
  const double ref = time_optimal_profile(on.trajectory, L, {2001}).duration;
  EXPECT_LE(on.trajectory.duration(), 1.01 * ref);
  EXPECT_LT(on.trajectory.duration(), 0.8 * off.trajectory.duration());
}

// The interior point's sensitivity window is a setting: on the long collinear spline above the
// default window keeps within 1 % of the optimum where none does not; a negative one is refused.
TEST(Armkit, InteriorPointWindowIsASetting) {
  const TrajectoryLimits L = mega6_limits();
  VecX a(6), b(6);
  a << 0.1, -0.4, 0.3, 0.9, -1.0, 0.2;
  b << 1.2, 0.5, -0.6, -0.3, 0.8, -1.1;
  MatX P(6, 37);
  for (int i = 0; i < 37; ++i) P.col(i) = a + (b - a) * (static_cast<double>(i) / 36);
  SplineTimingSettings narrow;
  narrow.interior_point_window = 0;
  const TimingResult wide = SplineTimeParameterizer().compute(P, L);
  const TimingResult none = SplineTimeParameterizer(narrow).compute(P, L);
  ASSERT_TRUE(wide.ok() && none.ok());
  EXPECT_LE(none.diagnostics.max_violation, 1e-9);
  EXPECT_LT(wide.trajectory.duration(), none.trajectory.duration());
  SplineTimingSettings bad;
  bad.interior_point_window = -1;
  EXPECT_THROW(SplineTimeParameterizer{bad}, InvalidArgument);
}

TEST(Armkit, BeatsNaiveBaseline) {
  Rng rng{5};
  const TrajectoryLimits L = mega6_limits();
  const MatX P = random_path(rng, 10);
  const double armkit = make_time_parameterizer("armkit")->compute(P, L).trajectory.duration();
  const double uniform =
      make_time_parameterizer("spline_uniform")->compute(P, L).trajectory.duration();
  EXPECT_LT(armkit, uniform);
}

TEST(Armkit, ScalingFactors) {
  Rng rng{9};
  const TrajectoryLimits L = mega6_limits();
  const MatX P = random_path(rng, 5);
  const auto dut = make_time_parameterizer("armkit");
  TimingSettings s;
  s.velocity_scaling = 0.5;
  s.acceleration_scaling = 0.25;
  const TimingResult full = dut->compute(P, L), slow = dut->compute(P, L, s);
  ASSERT_TRUE(full.ok() && slow.ok());
  TrajectoryLimits scaled = L;
  scaled.velocity *= 0.5;
  scaled.acceleration *= 0.25;
  EXPECT_LE(max_limit_violation(slow.trajectory, scaled), 1e-9);
  EXPECT_GT(slow.trajectory.duration(), 1.5 * full.trajectory.duration());
}

TEST(Armkit, JerkLimit) {
  Rng rng{13};
  TrajectoryLimits L = mega6_limits();
  L.jerk = VecX::Constant(6, 200.0);
  const MatX P = random_path(rng, 5);
  const TimingResult r = make_time_parameterizer("armkit")->compute(P, L);
  ASSERT_TRUE(r.ok());
  EXPECT_LE(max_limit_violation(r.trajectory, L), 1e-9);
}

// The jerk-limited reference on a straight single-joint move reproduces the closed-form
// rest-to-rest optimum with velocity, acceleration and jerk limits: d = 2, v = 1.5, a = 5,
// j = 50 gives ramps of a/j = 0.1 s, 0.2 s at constant acceleration and a cruise of 0.9333 s,
// 1.7333 s in all.
TEST(JerkReference, ClosedFormSingleJoint) {
  TrajectoryLimits L = one_joint(1.5, 5.0);
  L.jerk = VecX::Constant(1, 50.0);
  MatX P(1, 2);
  P << 0.0, 2.0;
  const TimingResult r = JerkLimitedTimeParameterizer().compute(P, L);
  ASSERT_TRUE(r.ok());
  const JerkTimeOptimalResult ref = jerk_time_optimal_profile(r.trajectory, L);
  EXPECT_TRUE(ref.converged) << ref.message;
  EXPECT_NEAR(ref.duration, 0.8 + 1.4 / 1.5, 2e-3);
  EXPECT_THROW(jerk_time_optimal_profile(r.trajectory, one_joint(1.5, 5.0)), InvalidArgument);
}

// The jerk-limited method: velocity, acceleration and jerk within their limits exactly (the
// jerk derived from the acceleration when the limits carry none), and close to the jerk-limited
// reference of its own curve.
TEST(JerkLimited, WithinLimitsAndNearReference) {
  Rng rng{21};
  const TrajectoryLimits L = mega6_limits();
  const JerkLimitedTimeParameterizer dut;
  for (int n : {2, 5, 10}) {
    const MatX P = random_path(rng, n);
    const TimingResult r = dut.compute(P, L);
    ASSERT_TRUE(r.ok()) << r.diagnostics.message;
    const TrajectoryLimits LJ = dut.jerk_limits(L);
    ASSERT_TRUE(LJ.has_jerk());
    EXPECT_LE(max_limit_violation(r.trajectory, LJ), 1e-9);
    const JerkTimeOptimalResult ref = jerk_time_optimal_profile(r.trajectory, LJ);
    EXPECT_LE(r.trajectory.duration(), 1.15 * ref.duration) << "n " << n;
    EXPECT_GE(r.trajectory.duration(), 0.98 * ref.duration) << "n " << n;
    // Slower than the unlimited-jerk timing of the same waypoints.
    EXPECT_GT(r.trajectory.duration(),
              make_time_parameterizer("armkit")->compute(P, L).trajectory.duration());
  }
  JerkTimingSettings bad;
  bad.jerk_per_acceleration = 0.0;
  EXPECT_THROW(JerkLimitedTimeParameterizer{bad}, InvalidArgument);
}

TEST(EdgeCases, HandledWithoutViolation) {
  const TrajectoryLimits L = mega6_limits();
  VecX a(6), b(6), c(6);
  a << 0.1, -0.4, 0.3, 0.9, -1.0, 0.2;
  b << 1.2, 0.5, -0.6, -0.3, 0.8, -1.1;
  c << -0.7, 1.0, 0.3, 0.4, 0.1, 0.6;  // joint 2 equals a's
  VecX tiny = b;
  tiny[0] += 1e-9;
  VecX b2 = b;
  b2[2] = a[2];
  const std::vector<std::pair<std::string, std::vector<VecX>>> cases = {
      {"repeated", {a, a, b, b, c, c}}, {"tiny", {a, b, tiny, c}}, {"reversal", {a, b, a}},
      {"still_joint", {a, b2, c}},      {"single", {b}},           {"identical", {c, c, c}}};
  for (const std::string name : {"armkit", "spline_uniform", "trapezoid_per_segment"}) {
    const auto dut = make_time_parameterizer(name);
    for (const auto& [label, pts] : cases) {
      MatX P(6, static_cast<Eigen::Index>(pts.size()));
      for (size_t i = 0; i < pts.size(); ++i) P.col(static_cast<Eigen::Index>(i)) = pts[i];
      const TimingResult r = dut->compute(P, L);
      ASSERT_TRUE(r.ok()) << name << " " << label << ": " << r.diagnostics.message;
      EXPECT_LE(max_limit_violation(r.trajectory, L), 1e-9) << name << " " << label;
      const CubicTrajectory& t = r.trajectory;
      EXPECT_LT((t.knot_position(t.num_knots() - 1) - P.col(P.cols() - 1)).norm(), 1e-9);
      if (label == "still_joint") {
        const SampledTrajectory s = t.sample(200.0);
        EXPECT_LT((s.position.row(2).array() - a[2]).abs().maxCoeff(), 1e-12) << name;
      }
      if (label == "single" || label == "identical") {
        EXPECT_EQ(t.duration(), 0.0);
      }
    }
  }
}

TEST(BadInput, MessagesNameTheProblem) {
  const auto dut = make_time_parameterizer("armkit");
  const TrajectoryLimits L = mega6_limits();
  MatX P = MatX::Zero(6, 3);
  P(2, 1) = std::numeric_limits<double>::quiet_NaN();
  auto message = [&](const MatX& w, const TrajectoryLimits& l, TimingSettings s = {}) {
    try {
      (void)dut->compute(w, l, s);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message(P, L).find("waypoint 1, joint 2: expected a finite value, found nan"),
            std::string::npos)
      << message(P, L);
  EXPECT_NE(message(MatX::Zero(5, 3), L).find("waypoints have 5 joints but the limits have 6"),
            std::string::npos);
  TrajectoryLimits zero = L;
  zero.velocity[1] = 0.0;
  EXPECT_NE(message(MatX::Zero(6, 3), zero)
                .find("joint 1 'shoulder': velocity limit must be finite and > 0, found 0"),
            std::string::npos)
      << message(MatX::Zero(6, 3), zero);
  TrajectoryLimits neg = L;
  neg.acceleration[4] = -3.0;
  EXPECT_NE(
      message(MatX::Zero(6, 3), neg).find("acceleration limit must be finite and > 0, found -3"),
      std::string::npos);
  TimingSettings s;
  s.velocity_scaling = 0.0;
  EXPECT_NE(message(MatX::Zero(6, 3), L, s).find("velocity scaling must be in (0, 1], found 0"),
            std::string::npos);
  EXPECT_THROW((void)make_time_parameterizer("bogus"), InvalidArgument);
  EXPECT_THROW((void)rest_spline(MatX::Zero(6, 3), VecX::Constant(4, -1.0)), InvalidArgument);
}

TEST(Files, JsonRoundTripIsExact) {
  Rng rng{21};
  const TrajectoryLimits L = mega6_limits();
  const TimingResult r = make_time_parameterizer("armkit")->compute(random_path(rng, 6), L);
  ASSERT_TRUE(r.ok());
  const auto file = std::filesystem::temp_directory_path() / "armkit_traj_roundtrip.json";
  write_trajectory_json(file, r.trajectory, L);
  const TrajectoryFile back = read_trajectory_json(file);
  std::filesystem::remove(file);
  EXPECT_EQ(back.trajectory.joint_names(), L.joint_names);
  EXPECT_EQ(back.trajectory.knot_times(), r.trajectory.knot_times());
  EXPECT_EQ(back.trajectory.coefficients(), r.trajectory.coefficients());
  EXPECT_EQ(back.limits.velocity, L.velocity);
  EXPECT_EQ(back.limits.acceleration, L.acceleration);
  EXPECT_FALSE(back.limits.has_jerk());
  // A single held configuration round-trips too.
  MatX one(6, 1);
  one.col(0) = VecX::Constant(6, 0.25);
  const TimingResult held = make_time_parameterizer("armkit")->compute(one, L);
  const TrajectoryFile back1 =
      trajectory_from_json(to_trajectory_json(held.trajectory, L), "held.json");
  EXPECT_EQ(back1.trajectory.num_segments(), 0);
  EXPECT_EQ(back1.trajectory.position_at(0.0), one.col(0));
}

TEST(Files, BadJsonNamesFileAndLine) {
  try {
    (void)trajectory_from_json("{\n\"format\": \"armkit_trajectory\",\n oops }", "bad.json");
    FAIL() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json:3"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)trajectory_from_json("{\"format\": \"other\"}", "x.json"), ParseError);
}

TEST(Files, KnotsAndDurationsThatDisagreeWithTheCoefficientsAreRefused) {
  Rng rng{23};
  const TrajectoryLimits L = mega6_limits();
  const TimingResult r = make_time_parameterizer("armkit")->compute(random_path(rng, 4), L);
  ASSERT_TRUE(r.ok());
  const nlohmann::json good = nlohmann::json::parse(to_trajectory_json(r.trajectory, L));
  EXPECT_NO_THROW((void)trajectory_from_json(good.dump(), "good.json"));
  auto refused = [&](const char* what, auto&& edit, const std::string& expected) {
    nlohmann::json j = good;
    edit(j);
    try {
      (void)trajectory_from_json(j.dump(), "edited.json");
      ADD_FAILURE() << what << ": accepted";
    } catch (const ParseError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
          << what << ": " << e.what();
    }
  };
  refused(
      "a moved knot", [](nlohmann::json& j) { j["knots"][2]["positions"][1] = 0.9; },
      "knot 2 positions: joint 'shoulder'");
  refused(
      "a short knot", [](nlohmann::json& j) { j["knots"][1]["positions"] = {0.0}; },
      "knot 1 positions: expected 6 values, found 1");
  refused(
      "a huge coefficient",
      [](nlohmann::json& j) { j["segments"][0]["coefficients"][0][3] = 1e300; },
      "knot 1 positions: joint 'base_yaw'");
  refused(
      "a negative segment duration", [](nlohmann::json& j) { j["segments"][1]["duration"] = -1.0; },
      "segment 1: duration -1 s");
  refused(
      "a wrong total duration", [](nlohmann::json& j) { j["duration"] = 99.0; }, "duration 99 s");
}

TEST(Files, RosYamlAndCsvCarrySplineKnots) {
  const TrajectoryLimits L = mega6_limits();
  Rng rng{17};
  const TimingResult r = make_time_parameterizer("armkit")->compute(random_path(rng, 4), L);
  ASSERT_TRUE(r.ok());
  const std::string yaml = to_joint_trajectory_yaml(r.trajectory);
  EXPECT_NE(yaml.find("joint_names:\n- base_yaw\n"), std::string::npos);
  EXPECT_NE(yaml.find("accelerations: ["), std::string::npos);
  EXPECT_NE(yaml.find("time_from_start:\n    sec: "), std::string::npos);
  size_t points = 0;
  for (size_t p = yaml.find("- positions:"); p != std::string::npos;
       p = yaml.find("- positions:", p + 1))
    ++points;
  EXPECT_EQ(static_cast<int>(points), r.trajectory.num_knots());
  const std::string csv = to_trajectory_csv(r.trajectory);
  EXPECT_EQ(csv.substr(0, 25), "time,base_yaw_pos,shoulde");
  EXPECT_EQ(static_cast<int>(std::count(csv.begin(), csv.end(), '\n')),
            r.trajectory.num_knots() + 1);
  const std::string sampled = to_trajectory_csv(r.trajectory, 100.0);
  EXPECT_EQ(static_cast<long>(std::count(sampled.begin(), sampled.end(), '\n')),
            r.trajectory.sample(100.0).time.size() + 1);
  EXPECT_THROW((void)to_trajectory_csv(r.trajectory, -1.0), InvalidArgument);
}

TEST(Sampling, AnyRateAnalyticDerivatives) {
  Rng rng{23};
  const CubicTrajectory t = rest_spline(random_path(rng, 5), VecX::Constant(6, 0.2));
  const SampledTrajectory s = t.sample(1000.0);
  EXPECT_DOUBLE_EQ(s.time[s.time.size() - 1], t.duration());
  // Velocity is the derivative of position: central differences agree to O(dt²).
  const double dt = 1e-6;
  for (double tq : {0.05, 0.31, 0.77, 1.1}) {
    const VecX fd = (t.position_at(tq + dt) - t.position_at(tq - dt)) / (2 * dt);
    VecX q(6), v(6), a(6);
    t.evaluate(tq, q, v, a);
    EXPECT_LT((fd - v).cwiseAbs().maxCoeff(), 1e-6);
    // The position-only overload gives evaluate's position, bit for bit.
    VecX p = VecX::Constant(6, -1.0);
    t.position_at(tq, p);
    EXPECT_EQ(p, q);
  }
  {  // clamped past the end, like evaluate
    VecX p(6), q(6), v(6), a(6);
    t.position_at(t.duration() + 1.0, p);
    t.evaluate(t.duration() + 1.0, q, v, a);
    EXPECT_EQ(p, q);
  }
  EXPECT_THROW((void)t.sample(0.0), InvalidArgument);
}

}  // namespace
}  // namespace armkit
