#pragma once
// Private: armkit's connect search (connect_search.hpp) as an OMPL planner, so that OMPL's own
// tools run it: `ompl::tools::Benchmark` and its log, `getPlannerData`, a `SimpleSetup`. It is the
// search alone, over the space information's validity checker and motion validator: one search
// per `solve` (no restarts), no simplification and no fine re-check, which `MotionPlanner::plan`
// adds around the same search.

#include <ompl/base/Planner.h>
#include <ompl/util/RandomNumbers.h>

#include <memory>
#include <vector>

#include "connect_search.hpp"

namespace armkit::planning_detail {

/// "ArmkitConnect": RRT-Connect that extends its smaller tree, with dynamic domains. Needs a
/// `RealVectorStateSpace`; the goal must be sampleable (`GoalStates`, `GoalState`), every goal
/// state a root of the goal tree. Parameters: "range" (longest tree step, Euclidean; default 1)
/// and "domain_radius" (0 for none; default 4). Seeded from OMPL's generator
/// (`ompl::RNG::setSeed` makes runs repeatable).
class OmplConnectPlanner : public ompl::base::Planner {
 public:
  explicit OmplConnectPlanner(const ompl::base::SpaceInformationPtr& si);
  ~OmplConnectPlanner() override;

  ompl::base::PlannerStatus solve(const ompl::base::PlannerTerminationCondition& ptc) override;
  void clear() override;
  /// The two trees: start-tree edges parent → child, goal-tree edges child → parent (as OMPL's
  /// RRTConnect gives them); the start vertex tagged 1, the goal roots 2.
  void getPlannerData(ompl::base::PlannerData& data) const override;

  void setRange(double range) { settings_.range = range; }
  [[nodiscard]] double getRange() const { return settings_.range; }
  void setDomainRadius(double radius) { settings_.domain_radius = radius; }
  [[nodiscard]] double getDomainRadius() const { return settings_.domain_radius; }

 private:
  void free_data_states() const;

  ConnectSearchSettings settings_;
  std::unique_ptr<ConnectSearch> search_;  // the last search, for its trees
  unsigned dim_ = 0;
  ompl::RNG rng_;
  mutable std::vector<ompl::base::State*> data_states_;  // the planner data's vertices
};

}  // namespace armkit::planning_detail
