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
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <numbers>
#include <random>

#include "armkit/core/error.hpp"
#include "planner_impl.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace armkit {
namespace planning_detail {

namespace {

/// The share of the time limit an optimising OMPL planner leaves to the final check and repair.
constexpr double kOptimizerCheckShare = 0.2;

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

/// armkit's motion validator: the straight segment checked at a fixed ∞-norm step.
class StepMotionValidator : public ob::MotionValidator {
 public:
  /// `impl`: the planner whose search runs (it owns the validator).
  StepMotionValidator(const ob::SpaceInformationPtr& si, MotionPlanner::Impl* impl)
      : ob::MotionValidator(si), impl_(impl) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const auto* a = s1->as<ob::RealVectorStateSpace::StateType>()->values;
    const auto* b = s2->as<ob::RealVectorStateSpace::StateType>()->values;
    const int dim = static_cast<int>(si_->getStateDimension());
    auto& impl = *impl_;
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
    auto& impl = *impl_;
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
  MotionPlanner::Impl* impl_;
};

/// OMPL's objects for one planner configuration on one space, kept between a planner's calls:
/// setting up a space (its default projection samples it) and a planner costs 0.1–0.2 ms, as
/// much as a whole search on easy problems.
struct OmplContext {
  std::string key;  // configuration and bounds
  std::shared_ptr<ob::RealVectorStateSpace> space;
  ob::SpaceInformationPtr si;
  ob::PlannerPtr planner;
};

template <class P>
ob::PlannerPtr make_ompl(const ob::SpaceInformationPtr& si) {
  return std::make_shared<P>(si);
}

/// The OMPL planners armkit offers by their OMPL class names, in `planner_names()` order.
struct OmplPlannerEntry {
  const char* name;
  ob::PlannerPtr (*make)(const ob::SpaceInformationPtr&);
};
constexpr OmplPlannerEntry kOmplPlanners[] = {
    {"RRTConnect", &make_ompl<og::RRTConnect>},
    {"RRT", &make_ompl<og::RRT>},
    {"RRTstar", &make_ompl<og::RRTstar>},
    {"InformedRRTstar", &make_ompl<og::InformedRRTstar>},
    {"LazyRRT", &make_ompl<og::LazyRRT>},
    {"TRRT", &make_ompl<og::TRRT>},
    {"BiTRRT", &make_ompl<og::BiTRRT>},
    {"PRM", &make_ompl<og::PRM>},
    {"PRMstar", &make_ompl<og::PRMstar>},
    {"LazyPRM", &make_ompl<og::LazyPRM>},
    {"LazyPRMstar", &make_ompl<og::LazyPRMstar>},
    {"BITstar", &make_ompl<og::BITstar>},
    {"ABITstar", &make_ompl<og::ABITstar>},
    {"KPIECE1", &make_ompl<og::KPIECE1>},
    {"BKPIECE1", &make_ompl<og::BKPIECE1>},
    {"LBKPIECE1", &make_ompl<og::LBKPIECE1>},
    {"EST", &make_ompl<og::EST>},
    {"BiEST", &make_ompl<og::BiEST>},
    {"SBL", &make_ompl<og::SBL>},
    {"STRIDE", &make_ompl<og::STRIDE>},
    {"FMT", &make_ompl<og::FMT>},
    {"BFMT", &make_ompl<og::BFMT>},
};

ob::PlannerPtr make_planner(const std::string& name, const ob::SpaceInformationPtr& si) {
  for (const auto& e : kOmplPlanners)
    if (name == e.name) return e.make(si);
  check_planner_name(name);
  throw InvalidArgument("planner '" + name + "' has no OMPL class");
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

}  // namespace

/// What a planner keeps of OMPL between its calls.
struct OmplPool {
  std::vector<OmplContext> contexts;
  /// The names of planners' parameters, per planner name and dimension.
  std::map<std::pair<std::string, unsigned>, std::vector<std::string>> parameters;
};

std::vector<std::string> planner_parameters(MotionPlanner::Impl& impl, const std::string& name,
                                            unsigned dim) {
  auto& cache = impl.ompl->parameters;
  const auto key = std::make_pair(name, dim);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  // Built on a dummy space.
  auto space = std::make_shared<ob::RealVectorStateSpace>(dim);
  space->setBounds(-1.0, 1.0);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([](const ob::State*) { return true; });
  si->setup();
  std::vector<std::string> names;
  make_planner(name, si)->params().getParamNames(names);
  return cache.emplace(key, names).first->second;
}

namespace {

/// OMPL's space, space information and planner for this configuration: made on first use.
OmplContext& ompl_context(MotionPlanner::Impl& impl, const PlanProblem& problem,
                          const PlannerSettings& settings) {
  const int dim = static_cast<int>(impl.positions.size());
  const bool peer = problem.peer;
  const auto& lower = problem.lower;
  const auto& upper = problem.upper;
  auto& pool = impl.ompl->contexts;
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
  auto ctx_it =
      std::find_if(pool.begin(), pool.end(), [&](const OmplContext& c) { return c.key == key; });
  if (ctx_it == pool.end()) {
    OmplContext c;
    c.key = key;
    c.space = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned>(dim));
    c.space->setBounds(bounds);
    c.si = std::make_shared<ob::SpaceInformation>(c.space);
    c.si->setStateValidityChecker([owner = &impl](const ob::State* s) {
      return owner->valid_group(s->as<ob::RealVectorStateSpace::StateType>()->values);
    });
    if (peer)
      c.si->setStateValidityCheckingResolution(settings.ompl_segment_fraction);
    else
      c.si->setMotionValidator(std::make_shared<StepMotionValidator>(c.si, &impl));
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
    pool.push_back(std::move(c));
    ctx_it = pool.end() - 1;
  }
  return *ctx_it;
}

}  // namespace

bool ompl_plan(MotionPlanner::Impl& impl, const PlanProblem& problem,
               const PlannerSettings& settings, PlanResult& r, std::vector<VecX>& path,
               Clock::time_point& t_simplify) {
  const int dim = static_cast<int>(impl.positions.size());
  const auto& pos = impl.positions;
  std::uint64_t iterations = 0;
  const OmplContext& context = ompl_context(impl, problem, settings);
  const auto space = context.space;
  const auto si = context.si;
  const ob::PlannerPtr planner = context.planner;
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
      s[static_cast<unsigned>(i)] = problem.start[pos[static_cast<size_t>(i)]];
    pdef->addStartState(s);
    auto gs = std::make_shared<ob::GoalStates>(si);
    for (const auto& g : problem.goals) {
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

  // A planner that optimises its path searches until it is stopped: it is stopped early enough
  // to leave the final check and a repair their share of the time limit.
  const double search_deadline = !problem.peer && planner->getSpecs().optimizingPaths
                                     ? (1.0 - kOptimizerCheckShare) * problem.deadline
                                     : problem.deadline;
  ob::PlannerTerminationCondition ptc([&] {
    ++iterations;
    return iterations > problem.max_iterations || seconds_since(problem.t0) > search_deadline;
  });
  const auto ts = Clock::now();
  ob::PlannerStatus st;
  // The peer is timed as MoveIt runs it, on the calling thread (RRTConnect removes nothing).
  auto solve = [&] { st = planner->solve(ptc); };
  if (problem.peer)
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
    return false;
  }
  auto& gpath = *pdef->getSolutionPath()->as<og::PathGeometric>();
  t_simplify = Clock::now();
  if (problem.peer && settings.simplify) {
    og::PathSimplifier simplifier(si);
    const double left = std::max(0.0, problem.deadline - seconds_since(problem.t0));
    simplifier.simplify(gpath, left);
  }
  for (auto* s : gpath.getStates()) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    path.push_back(impl.to_full(v));
  }
  return true;
}

std::vector<std::string> ompl_planner_names() {
  std::vector<std::string> names;
  for (const auto& e : kOmplPlanners) names.emplace_back(e.name);
  return names;
}

}  // namespace planning_detail

MotionPlanner::Impl::Impl(const CollisionScene& s)
    : ctx(s),
      full(s.model().num_positions()),
      scene(&s),
      ompl(std::make_unique<planning_detail::OmplPool>()),
      seeds{(std::uint64_t{std::random_device{}()} << 32) ^ std::random_device{}()} {
  full.setZero();
  planning_detail::quiet_ompl();
}

MotionPlanner::Impl::~Impl() = default;

}  // namespace armkit
