// armkit's connect search as an OMPL planner: run by OMPL's own tools (SimpleSetup, planner data,
// ompl::tools::Benchmark and its log) on a two-link planar arm around a wall, next to OMPL's
// RRTConnect, and the log OMPL writes read back.

#include <gtest/gtest.h>

#include <ompl/base/PlannerData.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/tools/benchmark/Benchmark.h>
#include <ompl/util/Console.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "armkit/collision/collision_scene.hpp"
#include "collision_test_support.hpp"
#include "ompl_connect_planner.hpp"

namespace armkit {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

// The wall of planning_test.cpp: the straight joint-space line from (-1.2, 0) to (1.2, 0)
// stretches the arm into it, so every path is longer than that line (2.4 rad).
struct WallSetup {
  std::shared_ptr<CollisionScene> scene;
  std::unique_ptr<CollisionContext> ctx;
  std::unique_ptr<og::SimpleSetup> ss;

  WallSetup() {
    const auto model = test::planar_arm(2);
    scene = std::make_shared<CollisionScene>(
        std::make_shared<const CollisionModel>(model, test::structural_acm(*model)));
    scene->add_object(test::object("wall", Vec3(0.5, 0.0, 0.0), {test::box(Vec3(0.05, 0.1, 0.2))}));
    ctx = std::make_unique<CollisionContext>(*scene);
    auto space = std::make_shared<ob::RealVectorStateSpace>(2);
    space->setBounds(-3.14159, 3.14159);
    ss = std::make_unique<og::SimpleSetup>(space);
    ss->setStateValidityChecker([this](const ob::State* s) {
      const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
      return !scene->in_collision(*ctx, (VecX(2) << v[0], v[1]).finished());
    });
    ss->getSpaceInformation()->setStateValidityCheckingResolution(0.002);
    ob::ScopedState<> start(space), goal(space);
    start[0] = -1.2;
    start[1] = 0.0;
    goal[0] = 1.2;
    goal[1] = 0.0;
    ss->setStartAndGoalStates(start, goal);
  }
};

constexpr double kStraightLine = 2.4;  // rad

TEST(OmplConnectPlanner, SolvesThroughSimpleSetupAndGivesItsTrees) {
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  WallSetup w;
  auto planner = std::make_shared<planning_detail::OmplConnectPlanner>(w.ss->getSpaceInformation());
  w.ss->setPlanner(planner);
  ASSERT_EQ(w.ss->solve(5.0), ob::PlannerStatus::EXACT_SOLUTION);
  const auto& path = w.ss->getSolutionPath();
  EXPECT_GT(path.length(), kStraightLine);
  EXPECT_TRUE(path.check());  // every state and motion valid by OMPL's own checks
  ob::PlannerData data(w.ss->getSpaceInformation());
  w.ss->getPlannerData(data);
  EXPECT_EQ(data.numStartVertices(), 1u);
  EXPECT_EQ(data.numGoalVertices(), 1u);
  // Two trees: one edge per vertex but the two roots.
  EXPECT_GE(data.numVertices(), path.getStateCount());
  EXPECT_EQ(data.numEdges(), data.numVertices() - 2);
  EXPECT_TRUE(planner->params().hasParam("range"));
  EXPECT_TRUE(planner->params().setParam("domain_radius", "2.5"));
  EXPECT_DOUBLE_EQ(planner->getDomainRadius(), 2.5);
}

// One planner's runs in an OMPL benchmark log: property name -> values, run by run.
using Runs = std::vector<std::map<std::string, std::string>>;

std::map<std::string, Runs> read_runs(const std::string& text) {
  std::map<std::string, Runs> out;
  std::istringstream in(text);
  std::string line, planner;
  std::vector<std::string> props;
  while (std::getline(in, line)) {
    if (line.rfind("geometric_", 0) == 0) planner = line;
    const auto words = line.find(" properties for each run");
    if (words != std::string::npos) {
      props.assign(static_cast<size_t>(std::stoi(line.substr(0, words))), {});
      for (auto& p : props) {
        std::getline(in, p);
        p = p.substr(0, p.rfind(' '));  // drop the type
      }
    }
    const auto runs = line.find(" runs");
    if (runs != std::string::npos && runs + 5 == line.size() && !props.empty()) {
      const int n = std::stoi(line.substr(0, runs));
      for (int k = 0; k < n; ++k) {
        std::getline(in, line);
        std::map<std::string, std::string> row;
        std::istringstream cells(line);
        std::string cell;
        for (const auto& p : props) {
          if (!std::getline(cells, cell, ';')) break;
          row[p] = cell.empty() || cell[0] != ' ' ? cell : cell.substr(1);
        }
        out[planner].push_back(row);
      }
      props.clear();
    }
  }
  return out;
}

TEST(OmplConnectPlanner, RunsInOmplsBenchmarkNextToRRTConnect) {
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  WallSetup w;
  const auto si = w.ss->getSpaceInformation();
  ompl::tools::Benchmark benchmark(*w.ss, "planar_wall");
  benchmark.addPlanner(std::make_shared<planning_detail::OmplConnectPlanner>(si));
  benchmark.addPlanner(std::make_shared<og::RRTConnect>(si));
  constexpr unsigned kRuns = 4;
  // No console file in the working directory.
  ompl::tools::Benchmark::Request request(5.0, 1024.0, kRuns, 0.05, false, false);
  benchmark.benchmark(request);
  const auto path = std::filesystem::temp_directory_path() / "armkit_ompl_planner_test.log";
  ASSERT_TRUE(benchmark.saveResultsToFile(path.string().c_str()));
  std::ifstream f(path);
  std::stringstream text;
  text << f.rdbuf();
  const auto runs = read_runs(text.str());
  ASSERT_EQ(runs.size(), 2u) << text.str();
  for (const char* name : {"geometric_ArmkitConnect", "geometric_RRTConnect"}) {
    ASSERT_TRUE(runs.count(name)) << name;
    const Runs& r = runs.at(name);
    ASSERT_EQ(r.size(), kRuns) << name;
    for (const auto& row : r) {
      EXPECT_EQ(row.at("solved"), "1") << name;
      EXPECT_EQ(row.at("approximate solution"), "0") << name;
      EXPECT_GT(std::stod(row.at("solution length")), kStraightLine) << name;
      // Filled from getPlannerData: the trees of the run.
      EXPECT_GE(std::stoi(row.at("graph states")), 3) << name;
      EXPECT_GE(std::stoi(row.at("graph motions")), 1) << name;
    }
  }
  // The planner's parameters are in the log, as OMPL records every declared one.
  EXPECT_NE(text.str().find("domain_radius = 4"), std::string::npos);

  // And the log parses the way OMPL's statistics script reads it.
  const std::string python = ARMKIT_TEST_PYTHON;
  if (!python.empty()) {
    const std::string script =
        std::string(ARMKIT_TEST_SOURCE_DIR) + "/tests/tools/read_ompl_log.py";
    const std::string cmd = "\"" + python + "\" \"" + script + "\" \"" + path.string() + "\" 2>&1";
    std::string output;
    FILE* pipe = popen(cmd.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    char buf[512];
    while (fgets(buf, sizeof buf, pipe) != nullptr) output += buf;
    EXPECT_EQ(pclose(pipe), 0) << output;
    EXPECT_NE(output.find("planners=2 runs=8"), std::string::npos) << output;
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace armkit
