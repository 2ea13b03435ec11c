#include "ompl_connect_planner.hpp"

#include <ompl/base/PlannerData.h>
#include <ompl/base/goals/GoalSampleableRegion.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>

#include <cstdint>
#include <limits>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace armkit::planning_detail {

namespace {

/// The default dynamic domain, as in the "armkit" configuration (connect_plan.cpp).
constexpr double kDefaultDomainRadius = 4.0;

std::vector<double> values_of(const ob::State* s, unsigned dim) {
  const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  return std::vector<double>(v, v + dim);
}

void set_values(ob::State* s, const double* q, unsigned dim) {
  double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
  for (unsigned i = 0; i < dim; ++i) v[i] = q[i];
}

}  // namespace

OmplConnectPlanner::OmplConnectPlanner(const ob::SpaceInformationPtr& si)
    : ob::Planner(si, "ArmkitConnect") {
  specs_.directed = true;
  settings_.domain_radius = kDefaultDomainRadius;
  Planner::declareParam<double>("range", this, &OmplConnectPlanner::setRange,
                                &OmplConnectPlanner::getRange, "0.:0.01:10000.");
  Planner::declareParam<double>("domain_radius", this, &OmplConnectPlanner::setDomainRadius,
                                &OmplConnectPlanner::getDomainRadius, "0.:0.1:100.");
}

OmplConnectPlanner::~OmplConnectPlanner() {
  free_data_states();
}

void OmplConnectPlanner::free_data_states() const {
  for (auto* s : data_states_) si_->freeState(s);
  data_states_.clear();
}

void OmplConnectPlanner::clear() {
  Planner::clear();
  search_.reset();
  free_data_states();
}

ob::PlannerStatus OmplConnectPlanner::solve(const ob::PlannerTerminationCondition& ptc) {
  checkValidity();
  const auto* space = dynamic_cast<const ob::RealVectorStateSpace*>(si_->getStateSpace().get());
  if (!space) {
    OMPL_ERROR("%s: needs a RealVectorStateSpace", getName().c_str());
    return ob::PlannerStatus::ABORT;
  }
  if (!dynamic_cast<const ob::GoalSampleableRegion*>(pdef_->getGoal().get())) {
    OMPL_ERROR("%s: the goal cannot be sampled", getName().c_str());
    return ob::PlannerStatus::UNRECOGNIZED_GOAL_TYPE;
  }
  dim_ = space->getDimension();
  const ob::State* start_state = pis_.nextStart();
  if (!start_state) return ob::PlannerStatus::INVALID_START;
  const std::vector<double> start = values_of(start_state, dim_);
  std::vector<std::vector<double>> goals;
  while (const ob::State* g = pis_.nextGoal()) goals.push_back(values_of(g, dim_));
  if (goals.empty()) return ob::PlannerStatus::INVALID_GOAL;

  // The search's callbacks see group vectors; OMPL's checkers see states.
  ob::State* a = si_->allocState();
  ob::State* b = si_->allocState();
  const unsigned dim = dim_;
  search_ = std::make_unique<ConnectSearch>(
      static_cast<int>(dim), space->getBounds().low, space->getBounds().high,
      [this, a, dim](const double* q) {
        set_values(a, q, dim);
        return si_->isValid(a);
      },
      [this, a, b, dim](const double* from, const double* to) {
        set_values(a, from, dim);
        set_values(b, to, dim);
        return si_->checkMotion(a, b);
      });
  ConnectSearchSettings settings = settings_;
  settings.seed =
      (static_cast<std::uint64_t>(rng_.uniformInt(0, std::numeric_limits<int>::max())) << 31) ^
      static_cast<std::uint64_t>(rng_.uniformInt(0, std::numeric_limits<int>::max()));
  std::uint64_t iterations = 0;
  const auto path = search_->solve(
      start, goals, settings, [&] { return ptc(); }, iterations);
  si_->freeState(b);
  if (path.empty()) {
    si_->freeState(a);
    return ob::PlannerStatus::TIMEOUT;
  }
  auto solution = std::make_shared<og::PathGeometric>(si_);
  for (const auto& q : path) {
    set_values(a, q.data(), dim);
    solution->append(a);
  }
  si_->freeState(a);
  pdef_->addSolutionPath(solution, false, 0.0, getName());
  return ob::PlannerStatus::EXACT_SOLUTION;
}

void OmplConnectPlanner::getPlannerData(ob::PlannerData& data) const {
  Planner::getPlannerData(data);
  if (!search_) return;
  free_data_states();
  for (int t = 0; t < 2; ++t) {
    const int n = search_->tree_size(t);
    const size_t first = data_states_.size();
    for (int i = 0; i < n; ++i) {
      ob::State* s = si_->allocState();
      set_values(s, search_->node(t, i), dim_);
      data_states_.push_back(s);
    }
    for (int i = 0; i < n; ++i) {
      const ob::PlannerDataVertex v(data_states_[first + static_cast<size_t>(i)], t + 1);
      const int p = search_->parent(t, i);
      if (p < 0) {
        if (t == 0)
          data.addStartVertex(v);
        else
          data.addGoalVertex(v);
        continue;
      }
      const ob::PlannerDataVertex parent(data_states_[first + static_cast<size_t>(p)], t + 1);
      if (t == 0)
        data.addEdge(parent, v);
      else
        data.addEdge(v, parent);
    }
  }
}

}  // namespace armkit::planning_detail
