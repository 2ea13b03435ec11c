#include "armkit/planning/planner.hpp"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateProjections.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/est/BiEST.h>
#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/fmt/BFMT.h>
#include <ompl/geometric/planners/fmt/FMT.h>
#include <ompl/geometric/planners/informedtrees/ABITstar.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/kpiece/LBKPIECE1.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/geometric/planners/prm/LazyPRMstar.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/BiTRRT.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/LazyRRT.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/geometric/planners/rrt/TRRT.h>
#include <ompl/geometric/planners/sbl/SBL.h>
#include <ompl/geometric/planners/stride/STRIDE.h>
#include <ompl/util/Console.h>

#include <pthread.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <functional>
#include <mutex>
#include <numbers>
#include <random>
#include <unordered_map>

#include "armkit/core/error.hpp"
#include "armkit/core/random.hpp"
#include "armkit/ik/ik.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "connect_search.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace armkit {

const char* to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::kSuccess:
      return "success";
    case PlanStatus::kTimeout:
      return "timeout";
    case PlanStatus::kInvalidStart:
      return "invalid_start";
    case PlanStatus::kInvalidGoal:
      return "invalid_goal";
    case PlanStatus::kInfeasible:
      return "infeasible";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------------
// Groups.

PlanningGroup PlanningGroup::all(const RobotModel& model) {
  PlanningGroup g{"all", {}};
  for (int i = 0; i < model.num_positions(); ++i) g.positions.push_back(i);
  return g;
}

PlanningGroup PlanningGroup::from_chain(const RobotModel& model, const std::string& base,
                                        const std::string& tip) {
  PlanningGroup g{base + "->" + tip, {}};
  const auto chain = KinematicChain::extract(
      std::shared_ptr<const RobotModel>(std::shared_ptr<const RobotModel>{}, &model), base, tip);
  for (int j : chain->variable_joints()) {
    const int pi = model.joint(j).position_index;
    if (pi >= 0 && std::find(g.positions.begin(), g.positions.end(), pi) == g.positions.end())
      g.positions.push_back(pi);
  }
  std::sort(g.positions.begin(), g.positions.end());
  return g;
}

PlanningGroup PlanningGroup::from_srdf(const RobotModel& model, const Srdf& srdf,
                                       const std::string& name) {
  // The whole SRDF against the model: a bad group or state is an error even when another group is
  // planned. Its warnings are the caller's to show (validate_srdf returns them).
  (void)validate_srdf(model, srdf);
  std::vector<int> positions;
  std::function<void(const std::string&, int)> expand = [&](const std::string& gname, int depth) {
    const SrdfGroup* g = srdf.find_group(gname);
    if (!g) {
      std::string list;
      for (const auto& x : srdf.groups) list += (list.empty() ? "" : ", ") + x.name;
      throw InvalidArgument(srdf.source_file + ": no group '" + gname + "' (groups: " + list + ")");
    }
    if (depth > 32) throw ParseError(g->where, "group '" + gname + "' includes itself");
    auto add_joint = [&](int j) {
      const int pi = model.joint(j).position_index;
      if (pi >= 0) positions.push_back(pi);
    };
    // validate_srdf has checked every name and chain.
    for (const auto& c : g->chains)
      for (int p : from_chain(model, c.base_link, c.tip_link).positions) positions.push_back(p);
    for (const auto& j : g->joints) add_joint(model.joint_index(j));
    for (const auto& l : g->links) {
      const int li = model.link_index(l);
      if (model.link(li).parent_joint >= 0) add_joint(model.link(li).parent_joint);
    }
    for (const auto& s : g->subgroups) expand(s, depth + 1);
  };
  expand(name, 0);
  std::sort(positions.begin(), positions.end());
  positions.erase(std::unique(positions.begin(), positions.end()), positions.end());
  // An empty group would mean every joint to the planner.
  if (positions.empty())
    throw ParseError(
        srdf.find_group(name)->where,
        "group '" + name + "' has no joint to plan: its joints are fixed or mimic joints");
  return PlanningGroup{name, positions};
}

std::vector<std::string> planner_names() {
  return {"armkit",  "RRTConnect", "RRT",       "RRTstar", "InformedRRTstar", "LazyRRT", "TRRT",
          "BiTRRT",  "PRM",        "PRMstar",   "LazyPRM", "LazyPRMstar",     "BITstar", "ABITstar",
          "KPIECE1", "BKPIECE1",   "LBKPIECE1", "EST",     "BiEST",           "SBL",     "STRIDE",
          "FMT",     "BFMT"};
}

void check_planner_name(const std::string& name) {
  const auto known = planner_names();
  if (std::find(known.begin(), known.end(), name) != known.end()) return;
  std::string list;
  for (const auto& n : known) list += (list.empty() ? "" : ", ") + n;
  throw InvalidArgument("unknown planner '" + name + "' (known: " + list + ")");
}

std::string limits_violation(const RobotModel& m, const VecX& q, const std::vector<int>& pos) {
  const VecX lo = m.lower_limits(), hi = m.upper_limits();
  for (int p : pos)
    if (q[p] < lo[p] - 1e-9 || q[p] > hi[p] + 1e-9)
      return "joint '" + m.joint(m.position_joints()[static_cast<size_t>(p)]).name + "' at " +
             std::to_string(q[p]) + " is outside [" + std::to_string(lo[p]) + ", " +
             std::to_string(hi[p]) + "]";
  return {};
}

double path_length(const std::vector<VecX>& path) {
  double L = 0.0;
  for (size_t i = 1; i < path.size(); ++i) L += (path[i] - path[i - 1]).norm();
  return L;
}

namespace {
/// More checks than this on one straight motion is an input error (a joint value of 1e6 rad).
constexpr double kMaxStepsPerMotion = 1e8;

/// ⌈dmax / step⌉ (at least 1): the intervals of a motion whose largest joint change is dmax.
/// @throws InvalidArgument (prefixed with `who`) beyond kMaxStepsPerMotion.
int motion_intervals(double dmax, double step, const char* who) {
  const double n = std::ceil(dmax / step - 1e-12);
  if (!(n <= kMaxStepsPerMotion))
    throw InvalidArgument(std::string(who) + ": a motion of " + std::to_string(dmax) +
                          " at a step of " + std::to_string(step) + " needs more than " +
                          std::to_string(static_cast<long>(kMaxStepsPerMotion)) + " checks");
  return std::max(1, static_cast<int>(n));
}
}  // namespace

std::vector<VecX> interpolate_path(const std::vector<VecX>& path, double step) {
  if (!(step >= kMinResolution) || !std::isfinite(step))
    throw InvalidArgument("interpolate_path: step " + std::to_string(step) +
                          " must be finite and at least " + std::to_string(kMinResolution));
  std::vector<VecX> out;
  if (path.empty()) return out;
  out.push_back(path.front());
  for (size_t i = 1; i < path.size(); ++i) {
    const VecX d = path[i] - path[i - 1];
    const int n = motion_intervals(d.cwiseAbs().maxCoeff(), step, "interpolate_path");
    for (int k = 1; k < n; ++k) out.push_back(path[i - 1] + (static_cast<double>(k) / n) * d);
    out.push_back(path[i]);  // the waypoint itself, not a rounded copy
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// OMPL adapters.

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void quiet_ompl() {
  static std::once_flag once;
  std::call_once(once, [] { ompl::msg::setLogLevel(ompl::msg::LOG_ERROR); });
}

/// Uniform samples from armkit's seeded generator (OMPL's own generator is process-global).
class SeededSampler : public ob::StateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint64_t seed)
      : ob::StateSampler(space), rng_{seed} {}
  void sampleUniform(ob::State* state) override {
    const auto* rv = space_->as<ob::RealVectorStateSpace>();
    auto* s = state->as<ob::RealVectorStateSpace::StateType>();
    const auto& b = rv->getBounds();
    for (unsigned i = 0; i < rv->getDimension(); ++i)
      s->values[i] = b.low[i] + (b.high[i] - b.low[i]) * rng_.uniform();
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    const auto* rv = space_->as<ob::RealVectorStateSpace>();
    auto* s = state->as<ob::RealVectorStateSpace::StateType>();
    const auto* n = near->as<ob::RealVectorStateSpace::StateType>();
    const auto& b = rv->getBounds();
    for (unsigned i = 0; i < rv->getDimension(); ++i)
      s->values[i] =
          std::clamp(n->values[i] + distance * (2.0 * rng_.uniform() - 1.0), b.low[i], b.high[i]);
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double stdDev) override {
    const auto* rv = space_->as<ob::RealVectorStateSpace>();
    auto* s = state->as<ob::RealVectorStateSpace::StateType>();
    const auto* m = mean->as<ob::RealVectorStateSpace::StateType>();
    const auto& b = rv->getBounds();
    for (unsigned i = 0; i < rv->getDimension(); ++i) {
      // Box–Muller from two uniforms.
      const double u1 = std::max(rng_.uniform(), 1e-300), u2 = rng_.uniform();
      const double z = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
      s->values[i] = std::clamp(m->values[i] + stdDev * z, b.low[i], b.high[i]);
    }
  }

 private:
  SplitMix64 rng_;
};

}  // namespace

struct MotionPlanner::Impl {
  explicit Impl(const CollisionScene& s) : ctx(s), full(s.model().num_positions()), scene(&s) {
    full.setZero();
  }
  CollisionContext ctx;
  VecX full;  // full configuration buffer; non-group entries hold the start's values
  const CollisionScene* scene;
  std::vector<int> positions;
  int repair_depth = 0;
  std::vector<double> scratch_q;
  std::vector<std::pair<int, int>> scratch_queue;
  double search_step = 0.0;  // the armkit motion validator's step in the running search
  std::function<bool(const VecX&)> custom;  // replaces the scene's check (baselines)
  std::uint64_t custom_checks = 0;

  VecX to_full(const double* g) {
    for (size_t i = 0; i < positions.size(); ++i) full[positions[i]] = g[i];
    return full;
  }
  bool valid_group(const double* g) {
    for (size_t i = 0; i < positions.size(); ++i) full[positions[i]] = g[i];
    return valid_full(full);
  }
  bool valid_full(const VecX& q) {
    if (custom) {
      ++custom_checks;
      return custom(q);
    }
    return conservative ? !scene->in_collision_conservative(ctx, q) : !scene->in_collision(ctx, q);
  }
  /// Checks with the sphere trees alone (see PlannerSettings::conservative_search).
  bool conservative = false;
  /// Sets `conservative` for a scope and puts back what it was.
  struct Conservative {
    Conservative(Impl& impl, bool on) : impl_(impl), before_(impl.conservative) {
      impl.conservative = on;
    }
    ~Conservative() { impl_.conservative = before_; }
    Conservative(const Conservative&) = delete;
    Conservative& operator=(const Conservative&) = delete;

   private:
    Impl& impl_;
    bool before_;
  };
  [[nodiscard]] std::uint64_t checks() const { return ctx.checks() + custom_checks; }

  /// The fine re-check's step in the running call. Every segment check samples the points of
  /// the fine grid, a + k/n·(b − a) with n = ⌈‖b − a‖∞ / fine_step⌉ (the points the benchmark's
  /// re-check samples too): a coarser check takes every m-th of them.
  double fine_step = 0.01;
  /// Segments (group vectors a→b, this direction) found free in this call, with the stride m of
  /// the fine points checked.
  std::unordered_map<std::string, int> proven;

  static std::string segment_key(const double* a, const double* b, int dim) {
    std::string key(2 * static_cast<size_t>(dim) * sizeof(double), '\0');
    std::memcpy(key.data(), a, static_cast<size_t>(dim) * sizeof(double));
    std::memcpy(key.data() + static_cast<size_t>(dim) * sizeof(double), b,
                static_cast<size_t>(dim) * sizeof(double));
    return key;
  }
  [[nodiscard]] int fine_intervals(const double* a, const double* b, int dim) const {
    double dmax = 0.0;
    for (int i = 0; i < dim; ++i) dmax = std::max(dmax, std::abs(b[i] - a[i]));
    return motion_intervals(dmax, fine_step, "plan");
  }
  bool point_free(const double* a, const double* b, int dim, int k, int n) {
    auto& q = scratch_q;
    q.resize(static_cast<size_t>(dim));
    const double t = static_cast<double>(k) / n;
    for (int i = 0; i < dim; ++i) q[static_cast<size_t>(i)] = a[i] + t * (b[i] - a[i]);
    return valid_group(q.data());
  }

  /// Visits the indices 0 < k < n in bisection order (breadth first, so that a collision is
  /// found early) until `visit(k)` is false; true if it never is.
  template <class Visit>
  bool bisect(int n, const Visit& visit) {
    auto& queue = scratch_queue;
    queue.assign(1, {0, n});
    for (size_t h = 0; h < queue.size(); ++h) {
      const auto [lo, hi] = queue[h];
      if (hi - lo < 2) continue;
      const int mid = (lo + hi) / 2;
      if (!visit(mid)) return false;
      queue.emplace_back(lo, mid);
      queue.emplace_back(mid, hi);
    }
    return true;
  }
  /// Checks the fine points k = m, 2m, … below n.
  bool stride_free(const double* a, const double* b, int dim, int n, int m) {
    const int last = (n + m - 1) / m;  // stride index of the end (fine index n)
    return bisect(last, [&](int j) { return point_free(a, b, dim, j * m, n); });
  }

  /// Checks the interior of a→b (group vectors) at `step` or finer, ends excluded: every m-th
  /// fine point, m = ⌊step / fine_step⌋. Remembers a free segment for the fine re-check.
  bool segment_free(const double* a, const double* b, int dim, double step) {
    const int n = fine_intervals(a, b, dim);
    const int m = std::max(1, static_cast<int>(std::floor(step / fine_step + 1e-9)));
    if (n <= 1) return true;
    if (!stride_free(a, b, dim, n, m)) return false;
    auto [it, added] = proven.try_emplace(segment_key(a, b, dim), m);
    if (!added) it->second = std::min(it->second, m);
    return true;
  }

  /// Every fine point of a→b, ends excluded; those an earlier check of this very segment covered
  /// are not checked again.
  bool fine_segment_free(const double* a, const double* b, int dim) {
    const auto it = proven.find(segment_key(a, b, dim));
    const int m = it == proven.end() ? 0 : it->second;
    if (m == 1) return true;  // every fine point checked already
    const int n = fine_intervals(a, b, dim);
    if (n <= 1) return true;
    if (!chunks_free(a, b, dim, n, m)) return false;
    proven.insert_or_assign(segment_key(a, b, dim), 1);
    return true;
  }

  /// The fine points 0 < k < n of a→b, stretch by stretch: a stretch over which the joints turn
  /// kStretchTurn together, or 4 fine points where they turn more (measured in docs/planning.md,
  /// "Motion checks in the re-check").
  static constexpr double kStretchTurn = 0.35;  // rad, Σ|Δq|
  bool chunks_free(const double* a, const double* b, int dim, int n, int m) {
    double turn = 0.0;
    for (int i = 0; i < dim; ++i) turn += std::abs(b[i] - a[i]);
    const int stretch = std::max(
        4, static_cast<int>(std::min<double>(n, kStretchTurn * n / std::max(turn, 1e-12))));
    for (int lo = 1; lo < n; lo += stretch)
      if (!stretch_free(a, b, dim, n, m, lo, std::min(n, lo + stretch))) return false;
    return true;
  }
  /// A stretch with at most this many fine points left to check is checked point by point;
  /// a longer one is first tried with one motion check (measured in docs/planning.md, "Motion
  /// checks in the re-check").
  static constexpr int kPointsPerStretch = 2;
  /// The fine points lo <= k < hi of a→b (n fine intervals) but those known free (multiples of
  /// m > 0): the straight motion from point lo to point hi − 1 proven free by one motion check
  /// where it can be, else its halves.
  bool stretch_free(const double* a, const double* b, int dim, int n, int m, int lo, int hi) {
    int left = 0;
    for (int k = lo; k < hi && left <= kPointsPerStretch; ++k) left += m == 0 || k % m != 0;
    if (left == 0) return true;
    if (left <= kPointsPerStretch) {
      for (int k = lo; k < hi; ++k)
        if ((m == 0 || k % m != 0) && !point_free(a, b, dim, k, n)) return false;
      return true;
    }
    if (motion_free(a, b, dim, static_cast<double>(lo) / n, static_cast<double>(hi - 1) / n))
      return true;
    const int mid = lo + (hi - lo) / 2;
    return stretch_free(a, b, dim, n, m, lo, mid) && stretch_free(a, b, dim, n, m, mid, hi);
  }
  /// Is the straight motion between a + t0·(b − a) and a + t1·(b − a) proven free? Never with
  /// a replaced state checker: it alone decides, point by point.
  bool motion_free(const double* a, const double* b, int dim, double t0, double t1) {
    if (custom) return false;
    motion_lo = full;
    motion_hi = full;
    for (int i = 0; i < dim; ++i) {
      const auto p = positions[static_cast<size_t>(i)];
      motion_lo[p] = a[i] + t0 * (b[i] - a[i]);
      motion_hi[p] = a[i] + t1 * (b[i] - a[i]);
    }
    return scene->motion_free(ctx, motion_lo, motion_hi);
  }
  VecX motion_lo, motion_hi;
};

namespace {

/// armkit's motion validator: the straight segment checked at a fixed ∞-norm step.
class StepMotionValidator : public ob::MotionValidator {
 public:
  /// `impl` names the planner whose search runs (the validator outlives one planner).
  StepMotionValidator(const ob::SpaceInformationPtr& si, std::shared_ptr<MotionPlanner::Impl*> impl)
      : ob::MotionValidator(si), impl_(std::move(impl)) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const auto* a = s1->as<ob::RealVectorStateSpace::StateType>()->values;
    const auto* b = s2->as<ob::RealVectorStateSpace::StateType>()->values;
    const int dim = static_cast<int>(si_->getStateDimension());
    auto& impl = **impl_;
    const bool ok = impl.valid_group(b) && impl.segment_free(a, b, dim, impl.search_step);
    (ok ? valid_ : invalid_)++;
    return ok;
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    const auto* a = s1->as<ob::RealVectorStateSpace::StateType>()->values;
    const auto* b = s2->as<ob::RealVectorStateSpace::StateType>()->values;
    const int dim = static_cast<int>(si_->getStateDimension());
    double dmax = 0.0;
    for (int i = 0; i < dim; ++i) dmax = std::max(dmax, std::abs(b[i] - a[i]));
    auto& impl = **impl_;
    const int n = std::max(1, static_cast<int>(std::ceil(dmax / impl.search_step - 1e-12)));
    std::vector<double> q(static_cast<size_t>(dim));
    for (int k = 1; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      for (int i = 0; i < dim; ++i) q[static_cast<size_t>(i)] = a[i] + t * (b[i] - a[i]);
      if (!impl.valid_group(q.data())) {
        const double tl = static_cast<double>(k - 1) / n;
        if (last_valid.first) {
          auto* s = last_valid.first->as<ob::RealVectorStateSpace::StateType>()->values;
          for (int i = 0; i < dim; ++i) s[i] = a[i] + tl * (b[i] - a[i]);
        }
        last_valid.second = tl;
        ++invalid_;
        return false;
      }
    }
    ++valid_;
    return true;
  }

 private:
  std::shared_ptr<MotionPlanner::Impl*> impl_;
};

/// OMPL's objects for one planner configuration on one space, kept between calls and between
/// planners (plan-bench makes a planner per problem): setting up a space (its default
/// projection samples it) and a planner costs 0.1–0.2 ms, as much as a whole search on easy
/// problems. One pool per thread; a context serves the planner that last named itself in
/// `owner`.
struct OmplContext {
  std::string key;  // configuration and bounds
  std::shared_ptr<ob::RealVectorStateSpace> space;
  ob::SpaceInformationPtr si;
  ob::PlannerPtr planner;
  std::shared_ptr<MotionPlanner::Impl*> owner;
};
thread_local std::vector<OmplContext> ompl_pool;

ob::PlannerPtr make_planner(const std::string& name, const ob::SpaceInformationPtr& si) {
  if (name == "RRTConnect") return std::make_shared<og::RRTConnect>(si);
  if (name == "RRT") return std::make_shared<og::RRT>(si);
  if (name == "RRTstar") return std::make_shared<og::RRTstar>(si);
  if (name == "InformedRRTstar") return std::make_shared<og::InformedRRTstar>(si);
  if (name == "LazyRRT") return std::make_shared<og::LazyRRT>(si);
  if (name == "TRRT") return std::make_shared<og::TRRT>(si);
  if (name == "BiTRRT") return std::make_shared<og::BiTRRT>(si);
  if (name == "PRM") return std::make_shared<og::PRM>(si);
  if (name == "PRMstar") return std::make_shared<og::PRMstar>(si);
  if (name == "LazyPRM") return std::make_shared<og::LazyPRM>(si);
  if (name == "LazyPRMstar") return std::make_shared<og::LazyPRMstar>(si);
  if (name == "BITstar") return std::make_shared<og::BITstar>(si);
  if (name == "ABITstar") return std::make_shared<og::ABITstar>(si);
  if (name == "KPIECE1") return std::make_shared<og::KPIECE1>(si);
  if (name == "BKPIECE1") return std::make_shared<og::BKPIECE1>(si);
  if (name == "LBKPIECE1") return std::make_shared<og::LBKPIECE1>(si);
  if (name == "EST") return std::make_shared<og::EST>(si);
  if (name == "BiEST") return std::make_shared<og::BiEST>(si);
  if (name == "SBL") return std::make_shared<og::SBL>(si);
  if (name == "STRIDE") return std::make_shared<og::STRIDE>(si);
  if (name == "FMT") return std::make_shared<og::FMT>(si);
  if (name == "BFMT") return std::make_shared<og::BFMT>(si);
  check_planner_name(name);
  throw InvalidArgument("planner '" + name + "' has no OMPL class");
}

}  // namespace

namespace {

/// The dynamic domain (rad) of a node whose extension towards a sample failed (see
/// connect_search.hpp). Measured in docs/planning.md: 3–4 rad is best on cage-like pockets and
/// no worse elsewhere; 6 rad rarely rejects a sample, 1–2 rad starves the trees.
constexpr double kDomainRadius = 4.0;

/// A numeric parameter of the armkit configuration, or its default.
double param_or(const PlannerSettings& settings, const std::string& name, double fallback) {
  const auto it = settings.params.find(name);
  if (it == settings.params.end()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (end == it->second.c_str() || *end != '\0' || !std::isfinite(v) || v < 0.0)
    throw InvalidArgument("planner 'armkit': bad value '" + it->second + "' for parameter '" +
                          name + "' (expected a number >= 0)");
  return v;
}

/// Runs `f` on a thread with a 1 GiB stack (reserved, committed only as used) and waits for it;
/// its exception, if any, is rethrown here. OMPL 1.5.2's LBKPIECE1, LazyRRT and SBL remove a
/// subtree recursively, which overflows the default 8 MB stack once a tree has grown for a while
/// (measured: LBKPIECE1 in a cage-like UR5 scene crashed after about 20 s). Where no such thread
/// can be made, `f` runs here.
void run_with_large_stack(const std::function<void()>& f) {
  struct Job {
    const std::function<void()>* f;
    std::exception_ptr error;
  } job{&f, nullptr};
  pthread_attr_t attr;
  if (pthread_attr_init(&attr) != 0) return f();
  pthread_t thread;
  const bool made = pthread_attr_setstacksize(&attr, std::size_t{1} << 30) == 0 &&
                    pthread_create(
                        &thread, &attr,
                        [](void* p) -> void* {
                          auto* j = static_cast<Job*>(p);
                          try {
                            (*j->f)();
                          } catch (...) {
                            j->error = std::current_exception();
                          }
                          return nullptr;
                        },
                        &job) == 0;
  pthread_attr_destroy(&attr);
  if (!made) return f();
  pthread_join(thread, nullptr);
  if (job.error) std::rethrow_exception(job.error);
}

/// A seed for an unseeded run: a per-thread sequence started from the system's entropy.
std::uint64_t fresh_seed() {
  thread_local SplitMix64 seeds{(std::uint64_t{std::random_device{}()} << 32) ^
                                std::random_device{}()};
  return seeds.next();
}

}  // namespace

/// The names of a planner's parameters (built once per planner and dimension, on a dummy space).
std::vector<std::string> planner_parameters(const std::string& name, unsigned dim) {
  static std::mutex mutex;
  static std::map<std::pair<std::string, unsigned>, std::vector<std::string>> cache;
  std::lock_guard lock(mutex);
  const auto key = std::make_pair(name, dim);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  auto space = std::make_shared<ob::RealVectorStateSpace>(dim);
  space->setBounds(-1.0, 1.0);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([](const ob::State*) { return true; });
  si->setup();
  std::vector<std::string> names;
  make_planner(name, si)->params().getParamNames(names);
  return cache.emplace(key, names).first->second;
}

/// Unknown planner names and parameters are errors before anything is planned.
void validate_planner(const PlannerSettings& settings, unsigned dim) {
  check_planner_name(settings.planner);
  if (settings.params.empty()) return;
  const auto names = settings.planner == "armkit"
                         ? std::vector<std::string>{"domain_radius", "range"}
                         : planner_parameters(settings.planner, std::max(dim, 1u));
  for (const auto& [k, v] : settings.params)
    if (std::find(names.begin(), names.end(), k) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw InvalidArgument("planner '" + settings.planner + "' has no parameter '" + k +
                            "' (parameters: " + list + ")");
    }
  if (settings.planner == "armkit") {
    for (const auto& [k, v] : settings.params) (void)param_or(settings, k, 0.0);  // values too
    if (settings.params.count("range") && !(param_or(settings, "range", 1.0) > 0.0))
      throw InvalidArgument("planner 'armkit': parameter 'range' must be > 0");
  }
}

// ---------------------------------------------------------------------------------------------
// The planner.

MotionPlanner::MotionPlanner(CollisionScene& scene, PlanningGroup group)
    : scene_(&scene), group_(std::move(group)) {
  const int n = scene_->model().num_positions();
  if (group_.positions.empty()) group_ = PlanningGroup::all(scene_->model());
  for (int p : group_.positions)
    if (p < 0 || p >= n)
      throw InvalidArgument("MotionPlanner: group '" + group_.name + "' has position " +
                            std::to_string(p) + ", the model has " + std::to_string(n));
  impl_ = std::make_unique<Impl>(*scene_);
  impl_->positions = group_.positions;
  quiet_ompl();
}

MotionPlanner::~MotionPlanner() = default;

std::uint64_t MotionPlanner::checks() const {
  return impl_->checks();
}

void MotionPlanner::set_state_checker(std::function<bool(const VecX&)> valid) {
  impl_->custom = std::move(valid);
}
std::uint64_t MotionPlanner::exact_tests() const {
  return impl_->ctx.exact_tests();
}

bool MotionPlanner::motion_valid(const VecX& a, const VecX& b, double resolution) {
  if (a.size() != b.size() || a.size() != scene_->model().num_positions())
    throw InvalidArgument("motion_valid: configurations of the wrong size");
  for (const auto& q : interpolate_path({a, b}, resolution))
    if (scene_->in_collision(impl_->ctx, q)) return false;
  return true;
}

bool MotionPlanner::path_valid_exact(const std::vector<VecX>& path, double resolution,
                                     int* first_bad) {
  if (!path.empty() && scene_->in_collision_exact(impl_->ctx, path.front())) {
    if (first_bad) *first_bad = 0;
    return false;
  }
  for (size_t i = 1; i < path.size(); ++i) {
    const auto pts = interpolate_path({path[i - 1], path[i]}, resolution);
    for (size_t k = 1; k < pts.size(); ++k)
      if (scene_->in_collision_exact(impl_->ctx, pts[k])) {
        if (first_bad) *first_bad = static_cast<int>(i - 1);
        return false;
      }
  }
  return true;
}

namespace {

void check_config(const RobotModel& m, const VecX& q, const char* what) {
  if (q.size() != m.num_positions())
    throw InvalidArgument(std::string("plan: ") + what + " has " + std::to_string(q.size()) +
                          " values, the robot '" + m.name() + "' has " +
                          std::to_string(m.num_positions()) + " positions");
  if (!q.allFinite()) throw InvalidArgument(std::string("plan: ") + what + " has NaN or inf");
}

std::string pairs_text(const std::vector<CollisionPair>& pairs) {
  std::string s;
  for (const auto& p : pairs)
    s += (s.empty() ? "" : "; ") + std::string(p.with_scene ? "link '" : "links '") + p.first +
         (p.with_scene ? "' with object '" : "' and '") + p.second + "'";
  return s.empty() ? "no pair found by the exact check" : s;
}

}  // namespace

PlanResult MotionPlanner::plan(const VecX& start, const std::vector<VecX>& goals,
                               const PlannerSettings& settings) {
  const auto t0 = Clock::now();
  const RobotModel& m = scene_->model();
  check_config(m, start, "start");
  for (const auto& g : goals) check_config(m, g, "goal");
  if (!(settings.time_limit_s > 0.0) || !std::isfinite(settings.time_limit_s))
    throw InvalidArgument("plan: the time limit must be a finite number > 0 s");
  if (!(settings.resolution_rad >= kMinResolution) || !std::isfinite(settings.resolution_rad) ||
      !(settings.coarse_resolution_rad >= kMinResolution) ||
      !std::isfinite(settings.coarse_resolution_rad))
    throw InvalidArgument("plan: resolution " + std::to_string(settings.resolution_rad) +
                          " and coarse resolution " +
                          std::to_string(settings.coarse_resolution_rad) +
                          " rad must be finite and at least " + std::to_string(kMinResolution));
  validate_planner(settings, static_cast<unsigned>(group_.positions.size()));
  const std::uint64_t checks0 = impl_->checks();
  // Segments proven in earlier calls may be blocked now (the scene can change between calls).
  if (impl_->repair_depth == 0) {
    impl_->proven.clear();
    impl_->fine_step = settings.resolution_rad;
  }
  PlanResult r;
  auto finish = [&](PlanResult& res) -> PlanResult {
    res.total_s = seconds_since(t0);
    res.checks = impl_->checks() - checks0;
    if (res.success()) res.length = path_length(res.path);
    return std::move(res);
  };
  const auto& pos = group_.positions;
  const int dim = static_cast<int>(pos.size());

  // Start and goals.
  if (auto why = limits_violation(m, start, pos); !why.empty()) {
    r.status = PlanStatus::kInvalidStart;
    r.message = "start out of limits: " + why;
    return finish(r);
  }
  if (!impl_->valid_full(start)) {
    r.status = PlanStatus::kInvalidStart;
    r.collisions = scene_->colliding_pairs(impl_->ctx, start);
    r.message = "start in collision: " + pairs_text(r.collisions);
    return finish(r);
  }
  std::vector<VecX> valid_goals;
  std::vector<int> goal_ids;
  std::string goal_why;
  for (size_t i = 0; i < goals.size(); ++i) {
    VecX g = start;
    for (int p : pos) g[p] = goals[i][p];
    if (auto why = limits_violation(m, g, pos); !why.empty()) {
      goal_why = "goal out of limits: " + why;
      continue;
    }
    if (!impl_->valid_full(g)) {
      if (r.collisions.empty()) r.collisions = scene_->colliding_pairs(impl_->ctx, g);
      goal_why = "goal in collision: " + pairs_text(r.collisions);
      continue;
    }
    valid_goals.push_back(g);
    goal_ids.push_back(static_cast<int>(i));
  }
  r.num_valid_goals = static_cast<int>(valid_goals.size());
  if (valid_goals.empty()) {
    r.status = PlanStatus::kInvalidGoal;
    r.message = goals.empty() ? "no goal given" : goal_why;
    return finish(r);
  }
  r.collisions.clear();
  impl_->full = start;

  const bool armkit_config = settings.planner == "armkit";
  // The armkit configuration's search and simplification check conservatively (a replaced
  // state checker decides alone).
  const bool conservative_checks = armkit_config && settings.conservative_search && !impl_->custom;
  const bool peer = settings.ompl_segment_fraction > 0.0;
  const double search_step = armkit_config
                                 ? std::max(settings.coarse_resolution_rad, settings.resolution_rad)
                                 : settings.resolution_rad;
  auto group_of = [&](const VecX& q) {
    VecX g(dim);
    for (int i = 0; i < dim; ++i) g[i] = q[pos[static_cast<size_t>(i)]];
    return g;
  };
  // The interior of a→b (full configurations) free at `step`.
  auto edge_ok = [&](const VecX& a, const VecX& b, double step) {
    const VecX ga = group_of(a), gb = group_of(b);
    return impl_->segment_free(ga.data(), gb.data(), dim, step);
  };
  auto fine_ok = [&](const VecX& a, const VecX& b) {
    const VecX ga = group_of(a), gb = group_of(b);
    return impl_->fine_segment_free(ga.data(), gb.data(), dim);
  };

  // The armkit configuration tries the straight motion to each goal first, nearest first.
  if (armkit_config) {
    std::vector<size_t> order(valid_goals.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
      return (valid_goals[a] - start).norm() < (valid_goals[b] - start).norm();
    });
    // The coarse step first: it finds most blocked motions with a fifth of the checks, and the
    // fine check then skips the points it covered.
    for (size_t i : order)
      if (edge_ok(start, valid_goals[i], search_step) && fine_ok(start, valid_goals[i])) {
        r.status = PlanStatus::kSuccess;
        r.path = {start, valid_goals[i]};
        r.goal_index = goal_ids[i];
        r.message = "direct motion";
        return finish(r);
      }
  }

  Impl& impl = *impl_;
  impl.search_step = search_step;
  const double deadline = settings.time_limit_s;
  std::uint64_t iterations = 0;
  const std::uint64_t max_it = settings.seed ? settings.max_iterations : ~0ull;
  std::vector<VecX> path;
  Clock::time_point t_simplify;
  // The search's bounds: the joint limits, ±π where a joint has none.
  std::vector<double> lower(static_cast<size_t>(dim)), upper(static_cast<size_t>(dim));
  {
    const VecX lo = m.lower_limits(), hi = m.upper_limits();
    for (int i = 0; i < dim; ++i) {
      const int p = pos[static_cast<size_t>(i)];
      lower[static_cast<size_t>(i)] = std::isfinite(lo[p]) ? lo[p] : -std::numbers::pi;
      upper[static_cast<size_t>(i)] = std::isfinite(hi[p]) ? hi[p] : std::numbers::pi;
    }
  }
  if (armkit_config) {
    // armkit's own RRT-Connect with dynamic domains, on the coarse step (see connect_search.hpp).
    // Restarts: RRT-Connect's run time is heavy-tailed (a tree that grew into a pocket rarely gets
    // out), so a run that is not done after a budget of iterations starts afresh with new
    // samples, with budgets doubling. Iteration budgets keep seeded runs deterministic.
    planning_detail::ConnectSearchSettings cs;
    cs.range = param_or(settings, "range", 1.0);
    cs.domain_radius = param_or(settings, "domain_radius", kDomainRadius);
    const std::uint64_t base_seed = settings.seed ? *settings.seed : fresh_seed();
    planning_detail::ConnectSearch search(
        dim, lower, upper, [&](const double* q) { return impl.valid_group(q); },
        [&](const double* a, const double* b) {
          return impl.segment_free(a, b, dim, search_step);
        });
    auto group_vector = [&](const VecX& q) {
      const VecX g = group_of(q);
      return std::vector<double>(g.data(), g.data() + dim);
    };
    const std::vector<double> gstart = group_vector(start);
    std::vector<std::vector<double>> ggoals;
    for (const auto& g : valid_goals) ggoals.push_back(group_vector(g));
    const auto ts = Clock::now();
    std::vector<std::vector<double>> gpath;
    std::uint64_t budget = 1500;
    SplitMix64 restart_seeds{base_seed ^ 0x94d049bb133111ebull};
    // The first search checks conservatively unless a root is one only the exact test calls
    // free (a grasp a few mm from its object): then its tree could not grow.
    bool conservative = conservative_checks;
    if (conservative) {
      const Impl::Conservative on(impl, true);
      conservative = impl.valid_group(gstart.data());
      for (const auto& g : ggoals) conservative = conservative && impl.valid_group(g.data());
    }
    for (int restart = 0;; ++restart) {
      const Impl::Conservative mode(impl, conservative && restart == 0);
      const std::uint64_t stop_at = iterations + budget;
      // A restart's samples from a stream of its own (a seed that differs by SplitMix64's
      // increment would replay the last run's samples, shifted by one).
      cs.seed = restart == 0 ? base_seed : restart_seeds.next();
      gpath = search.solve(
          gstart, ggoals, cs,
          [&] {
            return iterations >= max_it || iterations >= stop_at || seconds_since(t0) > deadline;
          },
          iterations);
      if (!gpath.empty() || iterations >= max_it || seconds_since(t0) > deadline) break;
      ++r.restarts;
      budget *= 2;
    }
    r.solve_s = seconds_since(ts);
    r.iterations = iterations;
    if (gpath.empty()) {
      r.status = PlanStatus::kTimeout;
      r.message = "no path found within the " +
                  std::string(settings.seed ? "iteration or time limit" : "time limit") + " (" +
                  std::to_string(iterations) + " iterations, " + std::to_string(r.restarts) +
                  " restarts)";
      return finish(r);
    }
    t_simplify = Clock::now();
    for (const auto& v : gpath) path.push_back(impl.to_full(v.data()));
  } else {
    // OMPL's space, space information and planner for this configuration: made on first use.
    ob::RealVectorBounds bounds(static_cast<unsigned>(dim));
    std::string key = settings.planner;
    if (peer) key += " peer " + std::to_string(settings.ompl_segment_fraction);
    for (const auto& [k, v] : settings.params) key += " " + k + "=" + v;
    for (int i = 0; i < dim; ++i) {
      bounds.setLow(static_cast<unsigned>(i), lower[static_cast<size_t>(i)]);
      bounds.setHigh(static_cast<unsigned>(i), upper[static_cast<size_t>(i)]);
      char text[64];
      std::snprintf(text, sizeof text, " [%a %a]", bounds.low[static_cast<size_t>(i)],
                    bounds.high[static_cast<size_t>(i)]);
      key += text;
    }
    auto ctx_it = std::find_if(ompl_pool.begin(), ompl_pool.end(),
                               [&](const OmplContext& c) { return c.key == key; });
    if (ctx_it == ompl_pool.end()) {
      OmplContext c;
      c.key = key;
      c.owner = std::make_shared<Impl*>(&impl);
      c.space = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned>(dim));
      c.space->setBounds(bounds);
      c.si = std::make_shared<ob::SpaceInformation>(c.space);
      c.si->setStateValidityChecker([owner = c.owner](const ob::State* s) {
        return (*owner)->valid_group(s->as<ob::RealVectorStateSpace::StateType>()->values);
      });
      if (peer)
        c.si->setStateValidityCheckingResolution(settings.ompl_segment_fraction);
      else
        c.si->setMotionValidator(std::make_shared<StepMotionValidator>(c.si, c.owner));
      c.si->setup();
      if (dim <= 2) {
        // OMPL 1.5.2's identity projection, the default for 1- and 2-dimensional spaces, maps a
        // size in bytes as a size in entries and fails an Eigen assertion (KPIECE, SBL, STRIDE
        // abort). An identity-matrix projection does the same job. Registered after setup, which
        // would replace it.
        const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(dim, dim);
        auto projection =
            std::make_shared<ob::RealVectorLinearProjectionEvaluator>(c.space, identity);
        projection->setup();
        c.space->registerDefaultProjection(projection);
      }
      c.planner = make_planner(settings.planner, c.si);
      for (const auto& [k, v] : settings.params) {
        if (!c.planner->params().hasParam(k)) {
          std::vector<std::string> names;
          c.planner->params().getParamNames(names);
          std::string list;
          for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
          throw InvalidArgument("planner '" + settings.planner + "' has no parameter '" + k +
                                "' (parameters: " + list + ")");
        }
        if (!c.planner->params().setParam(k, v))
          throw InvalidArgument("planner '" + settings.planner + "': bad value '" + v +
                                "' for parameter '" + k + "'");
      }
      ompl_pool.push_back(std::move(c));
      ctx_it = ompl_pool.end() - 1;
    }
    *ctx_it->owner = &impl;
    const auto space = ctx_it->space;
    const auto si = ctx_it->si;
    const ob::PlannerPtr planner = ctx_it->planner;
    if (settings.seed) {
      const std::uint64_t seed = *settings.seed;
      space->setStateSamplerAllocator([seed](const ob::StateSpace* s) -> ob::StateSamplerPtr {
        return std::make_shared<SeededSampler>(s, seed);
      });
    } else {
      space->clearStateSamplerAllocator();
    }

    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    {
      ob::ScopedState<> s(space);
      for (int i = 0; i < dim; ++i)
        s[static_cast<unsigned>(i)] = start[pos[static_cast<size_t>(i)]];
      pdef->addStartState(s);
      auto gs = std::make_shared<ob::GoalStates>(si);
      for (const auto& g : valid_goals) {
        ob::ScopedState<> st(space);
        for (int i = 0; i < dim; ++i) st[static_cast<unsigned>(i)] = g[pos[static_cast<size_t>(i)]];
        gs->addState(st);
      }
      pdef->setGoal(gs);
    }
    planner->clear();
    planner->setProblemDefinition(pdef);
    if (!planner->isSetup()) planner->setup();
    // The trees are freed when this call returns, after its time is taken.
    struct ClearOnReturn {
      ob::PlannerPtr planner;
      ~ClearOnReturn() { planner->clear(); }
    } clear_on_return{planner};

    ob::PlannerTerminationCondition ptc([&] {
      ++iterations;
      return iterations > max_it || seconds_since(t0) > deadline;
    });
    const auto ts = Clock::now();
    ob::PlannerStatus st;
    // The peer is timed as MoveIt runs it, on the calling thread (RRTConnect removes nothing).
    auto solve = [&] { st = planner->solve(ptc); };
    if (peer)
      solve();
    else
      run_with_large_stack(solve);
    r.solve_s = seconds_since(ts);
    r.iterations = iterations;
    if (st != ob::PlannerStatus::EXACT_SOLUTION || !pdef->getSolutionPath()) {
      r.status = st == ob::PlannerStatus::INVALID_GOAL || st == ob::PlannerStatus::INVALID_START
                     ? PlanStatus::kInfeasible
                     : PlanStatus::kTimeout;
      r.message = std::string("planner ") + settings.planner + ": " + st.asString();
      return finish(r);
    }
    auto& gpath = *pdef->getSolutionPath()->as<og::PathGeometric>();
    t_simplify = Clock::now();
    if (peer && settings.simplify) {
      og::PathSimplifier simplifier(si);
      const double left = std::max(0.0, deadline - seconds_since(t0));
      simplifier.simplify(gpath, left);
    }
    for (auto* s : gpath.getStates()) {
      const auto* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
      path.push_back(impl.to_full(v));
    }
  }
  path.front() = start;  // exact start, not OMPL's copy
  {
    // Which goal was reached.
    double best = 1e300;
    for (size_t i = 0; i < valid_goals.size(); ++i) {
      const double d = (valid_goals[i] - path.back()).norm();
      if (d < best) {
        best = d;
        r.goal_index = goal_ids[i];
      }
    }
  }

  if (!peer) {
    SplitMix64 rng{settings.seed.value_or(0x5eedull) ^ 0xa5a5a5a5ull};
    if (settings.simplify) {
      const Impl::Conservative mode(impl, conservative_checks);
      // Vertex reduction: connect each waypoint to the farthest later one it sees.
      std::vector<VecX> reduced{path.front()};
      size_t i = 0;
      while (i + 1 < path.size()) {
        size_t j = path.size() - 1;
        while (j > i + 1 && !edge_ok(path[i], path[j], search_step)) --j;
        reduced.push_back(path[j]);
        i = j;
      }
      path = std::move(reduced);
      // Random shortcuts between points on two different segments (not only waypoints). One
      // that buys less than kMinGain of the path's length is not checked and counts as a
      // failure; 3 failures in a row end shortcutting (measured in docs/planning.md, "Shortcut
      // stop").
      constexpr int kFailuresInARow = 3;
      constexpr double kMinGain = 0.01;
      const int attempts = std::min(2 * static_cast<int>(path.size()) + 10, 40);
      int failures_in_a_row = 0;
      double length = path_length(path);
      for (int a = 0; a < attempts && failures_in_a_row < kFailuresInARow && path.size() > 2 &&
                      seconds_since(t0) < deadline;
           ++a) {
        ++failures_in_a_row;
        const int n = static_cast<int>(path.size());
        // Segments s1 < s2 of the n - 1.
        const int s1 = static_cast<int>(rng.uniform() * (n - 2));
        const int s2 = s1 + 1 + static_cast<int>(rng.uniform() * (n - 2 - s1));
        const double u1 = rng.uniform(), u2 = rng.uniform();
        const VecX p1 = path[static_cast<size_t>(s1)] +
                        u1 * (path[static_cast<size_t>(s1) + 1] - path[static_cast<size_t>(s1)]);
        const VecX p2 = path[static_cast<size_t>(s2)] +
                        u2 * (path[static_cast<size_t>(s2) + 1] - path[static_cast<size_t>(s2)]);
        // Shorter only if the new segment replaces a longer stretch.
        double old_len = (path[static_cast<size_t>(s1) + 1] - p1).norm() +
                         (p2 - path[static_cast<size_t>(s2)]).norm();
        for (int k = s1 + 1; k < s2; ++k)
          old_len += (path[static_cast<size_t>(k) + 1] - path[static_cast<size_t>(k)]).norm();
        const double gain = old_len - (p2 - p1).norm();
        if (gain < kMinGain * length) continue;
        if (!impl.valid_group(group_of(p1).data()) || !impl.valid_group(group_of(p2).data()))
          continue;
        if (!edge_ok(p1, p2, search_step)) continue;
        failures_in_a_row = 0;
        length -= gain;
        std::vector<VecX> np(path.begin(), path.begin() + s1 + 1);
        if ((p1 - np.back()).norm() > 1e-12) np.push_back(p1);
        np.push_back(p2);
        // The rest of the path from the end of s2's segment, not twice the same point.
        int rest = s2 + 1;
        if ((path[static_cast<size_t>(rest)] - p2).norm() <= 1e-12)
          np.back() = path[static_cast<size_t>(rest++)];
        for (int k = rest; k < n; ++k) np.push_back(path[static_cast<size_t>(k)]);
        path = std::move(np);
      }
    }
    r.simplify_s = seconds_since(t_simplify);
    const auto t_verify = Clock::now();
    // The fine re-check: every segment at the stated resolution. A segment found only by the
    // coarse search step is repaired by planning it again at the fine step.
    // Every segment, even when the search used the fine step: planners that keep the valid part
    // of a blocked motion (KPIECE, EST) hold edges checked at another motion's points.
    for (size_t k = 1; k < path.size(); ++k) {
      if (fine_ok(path[k - 1], path[k])) continue;
      // Repaired by the armkit configuration searching at the fine step; bounded depth.
      if (impl.repair_depth >= 3) {
        r.status = PlanStatus::kTimeout;
        r.message = "a segment kept failing the fine re-check after repairs";
        return finish(r);
      }
      PlannerSettings fine = settings;
      fine.planner = "armkit";
      fine.params.clear();
      fine.coarse_resolution_rad = settings.resolution_rad;
      fine.time_limit_s = std::max(1e-3, deadline - seconds_since(t0));
      fine.simplify = false;
      ++impl.repair_depth;
      PlanResult sub = plan(path[k - 1], {path[k]}, fine);
      --impl.repair_depth;
      if (!sub.success()) {
        r.status = PlanStatus::kTimeout;
        r.message = "re-check failed and the repair did not finish in time";
        r.simplify_s = seconds_since(t_simplify);
        return finish(r);
      }
      path.erase(path.begin() + static_cast<long>(k));
      path.insert(path.begin() + static_cast<long>(k), sub.path.begin() + 1, sub.path.end());
      k += sub.path.size() - 2;
    }
    r.verify_s = seconds_since(t_verify);
  }
  if (peer) r.simplify_s = seconds_since(t_simplify);
  r.path = std::move(path);
  r.status = PlanStatus::kSuccess;
  return finish(r);
}

PlanResult MotionPlanner::plan_to_pose(const VecX& start, const KinematicChainPtr& chain,
                                       const Pose& X_WT, const PlannerSettings& settings,
                                       int max_ik_solutions) {
  PoseRegion region;
  region.X_center = X_WT;
  return plan_to_region(start, chain, region, settings, max_ik_solutions);
}

PlanResult MotionPlanner::plan_to_region(const VecX& start, const KinematicChainPtr& chain,
                                         const PoseRegion& region, const PlannerSettings& settings,
                                         int max_goals) {
  if (!chain) throw InvalidArgument("plan_to_pose: no chain");
  if (&chain->model() != &scene_->model())
    throw InvalidArgument("plan_to_pose: the chain was extracted from another model");
  if (max_goals < 1) throw InvalidArgument("plan_to_pose: max_ik_solutions must be >= 1");
  check_config(scene_->model(), start, "start");
  const auto t0 = Clock::now();
  auto ik = make_ik_solver("armkit", chain);
  const auto& vj = chain->variable_joints();
  VecX seed(chain->dof());
  for (int i = 0; i < chain->dof(); ++i)
    seed[i] = start[scene_->model().joint(vj[static_cast<size_t>(i)]).position_index];
  IkSettings s;
  s.mode = IkMode::kAll;
  s.budget_s = std::min(0.05, 0.2 * settings.time_limit_s);
  s.seed = settings.seed.value_or(1);
  if (settings.seed) s.max_iterations = 20000;
  SplitMix64 rng{s.seed};
  std::vector<VecX> goals;
  const bool is_region = region.half_extents.squaredNorm() > 0 || region.rotation_tolerance > 0;
  const int pose_samples = is_region ? 4 * max_goals : 1;
  for (int k = 0; k < pose_samples && static_cast<int>(goals.size()) < max_goals; ++k) {
    Pose X = region.X_center;
    if (is_region && k > 0) {
      const Vec3 u(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
      X.translation() += region.X_center.linear() * region.half_extents.cwiseProduct(u);
      Vec3 axis(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
      if (axis.norm() > 1e-9 && region.rotation_tolerance > 0)
        X.linear() = region.X_center.linear() *
                     Eigen::AngleAxisd(region.rotation_tolerance * rng.uniform(), axis.normalized())
                         .toRotationMatrix();
    }
    const IkResult res = ik->solve(X, seed, s);
    if (!res.solved()) continue;
    auto sols = res.solutions.empty() ? std::vector<VecX>{res.q} : res.solutions;
    // Nearest to the start first.
    std::sort(sols.begin(), sols.end(),
              [&](const VecX& a, const VecX& b) { return (a - seed).norm() < (b - seed).norm(); });
    for (const auto& q : sols) {
      VecX full = start;
      for (int i = 0; i < chain->dof(); ++i)
        full[scene_->model().joint(vj[static_cast<size_t>(i)]).position_index] = q[i];
      if (scene_->in_collision(impl_->ctx, full)) continue;
      goals.push_back(full);
      if (static_cast<int>(goals.size()) >= max_goals) break;
    }
  }
  if (goals.empty()) {
    PlanResult r;
    r.status = PlanStatus::kInvalidGoal;
    r.message = "no collision-free IK solution for the goal pose";
    r.total_s = seconds_since(t0);
    return r;
  }
  PlannerSettings rest = settings;
  rest.time_limit_s = std::max(1e-3, settings.time_limit_s - seconds_since(t0));
  PlanResult r = plan(start, goals, rest);
  r.total_s = seconds_since(t0);
  return r;
}

CartesianResult MotionPlanner::plan_cartesian(const VecX& start, const KinematicChainPtr& chain,
                                              const Pose& X_WT, const CartesianSettings& cs) {
  if (!chain) throw InvalidArgument("plan_cartesian: no chain");
  if (&chain->model() != &scene_->model())
    throw InvalidArgument("plan_cartesian: the chain was extracted from another model");
  check_config(scene_->model(), start, "start");
  if (!(cs.step_m > 0) || !(cs.step_rad > 0) || !(cs.max_joint_jump > 0) ||
      !(cs.resolution_rad > 0) || !(cs.ik_tolerance_m > 0))
    throw InvalidArgument("plan_cartesian: steps, jump, resolution and tolerance must be > 0");
  CartesianResult r;
  const RobotModel& m = scene_->model();
  const auto& vj = chain->variable_joints();
  auto chain_q = [&](const VecX& full) {
    VecX q(chain->dof());
    for (int i = 0; i < chain->dof(); ++i)
      q[i] = full[m.joint(vj[static_cast<size_t>(i)]).position_index];
    return q;
  };
  auto with_chain = [&](VecX full, const VecX& q) {
    for (int i = 0; i < chain->dof(); ++i)
      full[m.joint(vj[static_cast<size_t>(i)]).position_index] = q[i];
    return full;
  };
  if (!impl_->valid_full(start)) {
    r.status = PlanStatus::kInvalidStart;
    r.message = "start in collision: " + pairs_text(scene_->colliding_pairs(impl_->ctx, start));
    return r;
  }
  ChainWorkspace ws(*chain);
  const Pose X0 = tcp_pose(*chain, ws, chain_q(start));
  const double dist = (X_WT.translation() - X0.translation()).norm();
  const Eigen::Quaterniond q0(X0.linear()), q1(X_WT.linear());
  const double angle = q0.angularDistance(q1);
  const int n = std::max({1, static_cast<int>(std::ceil(dist / cs.step_m)),
                          static_cast<int>(std::ceil(angle / cs.step_rad))});
  auto ik = make_ik_solver("lm", chain);  // local: follows the seed's branch
  IkSettings is;
  is.tolerance = Vec6::Constant(cs.ik_tolerance_m);
  is.budget_s = 0.01;
  is.max_iterations = 500;
  r.path.push_back(start);
  VecX q = chain_q(start);
  for (int k = 1; k <= n; ++k) {
    const double t = static_cast<double>(k) / n;
    Pose X = Pose::Identity();
    X.linear() = q0.slerp(t, q1).toRotationMatrix();
    X.translation() = X0.translation() + t * (X_WT.translation() - X0.translation());
    const IkResult res = ik->solve(X, q, is);
    if (!res.solved()) {
      r.message = "no IK solution at " + std::to_string(100.0 * t) + "% of the line";
      return r;
    }
    const double jump = (res.q - q).cwiseAbs().maxCoeff();
    if (jump > cs.max_joint_jump) {
      r.message = "joint jump of " + std::to_string(jump) + " at " + std::to_string(100.0 * t) +
                  "% of the line (limit " + std::to_string(cs.max_joint_jump) +
                  "): a singularity or a branch switch";
      return r;
    }
    const VecX next = with_chain(r.path.back(), res.q);
    for (const auto& p : interpolate_path({r.path.back(), next}, cs.resolution_rad))
      if (scene_->in_collision(impl_->ctx, p)) {
        r.message = "collision at " + std::to_string(100.0 * t) +
                    "% of the line: " + pairs_text(scene_->colliding_pairs(impl_->ctx, p));
        return r;
      }
    r.path.push_back(next);
    r.fraction = t;
    q = res.q;
  }
  r.status = PlanStatus::kSuccess;
  r.message = "straight line in " + std::to_string(n) + " steps";
  return r;
}

}  // namespace armkit
