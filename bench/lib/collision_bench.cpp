// `collision-bench`: validity checks per second in the problems' scenes beside plain FCL, and the
// certified motion check's cost against the sampled one on straight segments.

#include <chrono>
#include <cmath>
#include "json.hpp"

#include "armkit/bench/plan_bench.hpp"
#include "armkit/collision/certified_motion.hpp"
#include "armkit/collision/collision_scene.hpp"
#include "armkit/collision/fcl_baseline.hpp"
#include "armkit/core/random.hpp"
#include "armkit/model/moveit_scene.hpp"

namespace armkit::bench {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

/// Straight segments of `o.segment_rad` (∞-norm) from the free configurations among `qs` in
/// random directions: each end free, then sampled at 0.01 rad (the planner's re-check before
/// certification) and certified, each timed.
void segment_costs(const CollisionScene& world, CollisionContext& ctx, const std::vector<VecX>& qs,
                   const std::vector<char>& colliding, const CollisionBenchSettings& o,
                   SplitMix64& rng, CollisionBenchResult& res) {
  constexpr double kSampleStep = 0.01;  // rad
  res.segment_rad = o.segment_rad;
  const VecX lo = world.model().lower_limits(), hi = world.model().upper_limits();
  int made = 0;
  for (size_t k = 0; k < qs.size() && made < o.segments; ++k) {
    if (colliding[k]) continue;
    VecX dir(qs[k].size());
    for (int i = 0; i < dir.size(); ++i) dir[i] = 2.0 * rng.uniform() - 1.0;
    const VecX b =
        (qs[k] + o.segment_rad * dir / dir.cwiseAbs().maxCoeff()).cwiseMax(lo).cwiseMin(hi);
    if (world.in_collision(ctx, b)) continue;
    ++made;
    const std::uint64_t checks0 = ctx.checks();
    auto t0 = Clock::now();
    const double dmax = (b - qs[k]).cwiseAbs().maxCoeff();
    const int n = std::max(1, static_cast<int>(std::ceil(dmax / kSampleStep)));
    bool sampled_free = true;
    for (int i = 1; i < n && sampled_free; ++i)
      sampled_free = !world.in_collision(ctx, qs[k] + (static_cast<double>(i) / n) * (b - qs[k]));
    res.sampled_s += std::chrono::duration<double>(Clock::now() - t0).count();
    const std::uint64_t checks1 = ctx.checks();
    t0 = Clock::now();
    const MotionCertificate m = certify_segment(world, ctx, qs[k], b);
    res.certified_s += std::chrono::duration<double>(Clock::now() - t0).count();
    res.sampled_checks += checks1 - checks0;
    res.certified_checks += ctx.checks() - checks1;
    res.distance_queries += m.distance_queries;
    ++res.segments;
    res.sampled_free += sampled_free;
    res.certified += m.certified;
    res.unsound += m.certified && !sampled_free;
  }
}

}  // namespace

CollisionBenchResult run_collision_bench(const CollisionBenchSettings& o) {
  const MoveItRobot robot = load_planning_robot(o.robot, o.srdf);
  const RobotModel& m = *robot.model;
  const auto problems = find_moveit_problems(o.problems, o.max_per_dir);
  const VecX lo = m.lower_limits(), hi = m.upper_limits();
  CollisionBenchResult res;
  res.robot = m.name();
  res.problems = problems.size();
  SplitMix64 rng{7};
  for (const auto& pb : problems) {
    auto world = std::make_shared<CollisionScene>(robot.collision);
    world->add_scene(load_moveit_scene(pb.scene));
    CollisionContext ctx(*world);
    std::vector<VecX> qs;
    for (int k = 0; k < o.samples; ++k) {
      VecX q(m.num_positions());
      for (int i = 0; i < q.size(); ++i) {
        const double l = std::isfinite(lo[i]) ? lo[i] : -M_PI,
                     h = std::isfinite(hi[i]) ? hi[i] : M_PI;
        q[i] = l + (h - l) * rng.uniform();
      }
      qs.push_back(q);
    }
    std::vector<char> a(qs.size()), b(qs.size()), c(qs.size());
    auto t0 = Clock::now();
    for (size_t k = 0; k < qs.size(); ++k) a[k] = world->in_collision(ctx, qs[k]);
    res.fast_s += std::chrono::duration<double>(Clock::now() - t0).count();
    res.exact_tests += ctx.exact_tests();
    t0 = Clock::now();
    for (size_t k = 0; k < qs.size(); ++k) b[k] = world->in_collision_exact(ctx, qs[k]);
    res.exact_s += std::chrono::duration<double>(Clock::now() - t0).count();
    FclBaselineChecker fcl_checker(*world);
    t0 = Clock::now();
    for (size_t k = 0; k < qs.size(); ++k) c[k] = fcl_checker.in_collision(qs[k]);
    res.broad_s += std::chrono::duration<double>(Clock::now() - t0).count();
    for (size_t k = 0; k < qs.size(); ++k) {
      res.colliding += b[k];
      res.disagreements += (a[k] != b[k]) + (c[k] != b[k]);
    }
    res.samples += qs.size();
    segment_costs(*world, ctx, qs, a, o, rng, res);
  }
  return res;
}

std::string collision_bench_json(const CollisionBenchResult& r) {
  const auto n = static_cast<double>(r.samples);
  json out;
  out["robot"] = r.robot;
  out["problems"] = r.problems;
  out["samples"] = r.samples;
  out["colliding_fraction"] = static_cast<double>(r.colliding) / n;
  out["disagreements"] = r.disagreements;
  const auto segs = static_cast<double>(r.segments);
  out["segments"] = {
      {"count", r.segments},
      {"length_rad", r.segment_rad},
      {"sampled_free", r.sampled_free},
      {"certified", r.certified},
      {"certified_but_sampled_contact", r.unsound},
      {"sampled_ms_per_segment", segs > 0 ? 1e3 * r.sampled_s / segs : 0.0},
      {"certified_ms_per_segment", segs > 0 ? 1e3 * r.certified_s / segs : 0.0},
      {"certified_to_sampled_time", r.sampled_s > 0 ? r.certified_s / r.sampled_s : 0.0},
      {"sampled_checks_per_segment", segs > 0 ? static_cast<double>(r.sampled_checks) / segs : 0.0},
      {"certified_checks_per_segment",
       segs > 0 ? static_cast<double>(r.certified_checks) / segs : 0.0},
      {"distance_queries_per_segment",
       segs > 0 ? static_cast<double>(r.distance_queries) / segs : 0.0}};
  out["results"] = json::array({{{"checker", "armkit"},
                                 {"checks_per_s", n / r.fast_s},
                                 {"exact_tests_per_check", static_cast<double>(r.exact_tests) / n}},
                                {{"checker", "fcl_broadphase"}, {"checks_per_s", n / r.broad_s}},
                                {{"checker", "fcl_all_pairs"}, {"checks_per_s", n / r.exact_s}}});
  out["note"] =
      "fcl_broadphase: MoveIt-style FCL (one object per geometry, dynamic AABB trees, ACM in the "
      "callback); fcl_all_pairs: FCL on every checked pair, armkit's strict check";
  return out.dump(2);
}

}  // namespace armkit::bench
