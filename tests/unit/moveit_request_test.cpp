// The motion-plan-request reader (planning layer): fields, defaults and error places.

#include "armkit/planning/moveit_request.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "test_support.hpp"

namespace armkit {
namespace {

using test::line_of;
using test::parse_error_of;

struct ErrorCase {
  const char* what;
  std::string yaml;  // the line with "# here" is where the error is expected
  const char* field;
};

TEST(MotionPlanRequest, UnreadableFileIsAFileError) {
  EXPECT_THROW(load_motion_plan_request("/nonexistent/armkit/request.yaml"), FileError);
}

TEST(MotionPlanRequest, JointGoalStartAndSettings) {
  const std::string yaml = R"(goal_constraints:
  - joint_constraints:
      - joint_name: j1
        position: -0.5
      - position: 1.25
        tolerance_above: 0.01
        tolerance_below: 0.02
        joint_name: j2
        weight: 1
group_name: manipulator
allowed_planning_time: 60
start_state:
  joint_state:
    position: [1.57, -1.5]
    name: [j1, j2]
  multi_dof_joint_state:
    joint_names: [virtual_joint]
    transforms: [{translation: [0, 0, 0], rotation: [0, 0, 0, 1]}]
num_planning_attempts: 2
planner_id: BKPIECEGood
max_velocity_scaling_factor: 0
workspace_parameters:
  min_corner: [-1, -1, -1]
)";
  const auto r = load_motion_plan_request_string(yaml, "request.yaml");
  EXPECT_EQ(r.source_file, "request.yaml");
  EXPECT_EQ(r.group_name, "manipulator");
  EXPECT_EQ(r.planner_id, "BKPIECEGood");
  EXPECT_DOUBLE_EQ(r.allowed_planning_time, 60.0);
  EXPECT_EQ(r.num_planning_attempts, 2);
  ASSERT_EQ(r.start.size(), 2u);
  EXPECT_DOUBLE_EQ(r.start.at("j1"), 1.57);
  ASSERT_EQ(r.goal.size(), 2u);
  EXPECT_DOUBLE_EQ(r.goal.at("j1"), -0.5);
  EXPECT_DOUBLE_EQ(r.goal.at("j2"), 1.25);
  EXPECT_DOUBLE_EQ(r.goal_tolerance_above.at("j1"), 0.0);
  EXPECT_DOUBLE_EQ(r.goal_tolerance_below.at("j1"), 0.0);
  EXPECT_DOUBLE_EQ(r.goal_tolerance_above.at("j2"), 0.01);
  EXPECT_DOUBLE_EQ(r.goal_tolerance_below.at("j2"), 0.02);
}

TEST(MotionPlanRequest, WindowsLineEndsUpToABareCrAtTheEnd) {
  // CRLF line ends, and a last line ended by a CR alone.
  const auto req = load_motion_plan_request_string(
      "goal_constraints:\r\n  - joint_constraints: [{joint_name: a, position: 1}]\r\n"
      "workspace_parameters:\r\n  min_corner: [-1, -1, -1]\r",
      "crlf.yaml");
  EXPECT_EQ(req.goal.at("a"), 1.0);
}

TEST(MotionPlanRequest, DefaultsWhenSettingsAbsent) {
  const auto r = load_motion_plan_request_string(
      "goal_constraints:\n  - joint_constraints: [{joint_name: a, position: 1}]\n", "request.yaml");
  EXPECT_EQ(r.group_name, "");
  EXPECT_EQ(r.planner_id, "");
  EXPECT_EQ(r.allowed_planning_time, 0.0);
  EXPECT_EQ(r.num_planning_attempts, 0);
  EXPECT_TRUE(r.start.empty());
  EXPECT_EQ(r.goal.size(), 1u);
}

TEST(MotionPlanRequest, MalformedRequestsNameFileLineColumnAndField) {
  const std::string goal =
      "goal_constraints:\n  - joint_constraints: [{joint_name: a, position: 1}]\n";
  const std::vector<ErrorCase> cases = {
      {"misspelt start_state",
       goal + "start_stat:  # here\n  joint_state: {name: [a], position: [0]}\n",
       "unknown key 'start_stat'"},
      {"unknown joint constraint key",
       "goal_constraints:\n  - joint_constraints:\n      - joint_name: a\n        position: 1\n"
       "        tolerance: 0.1  # here\n",
       "unknown key 'tolerance'"},
      {"start names and positions differ",
       goal + "start_state:\n  joint_state:\n    name: [a, b, c]\n    position: [0, 0]  # here\n",
       "start_state.joint_state: 3 names but 2 positions"},
      {"no goal_constraints", "group_name: arm  # here\n", "goal_constraints"},
      {"empty joint constraints", "goal_constraints:\n  - joint_constraints: []  # here\n",
       "goal_constraints[0]: no joint_constraints"},
      {"position constraints",
       "goal_constraints:\n  - position_constraints:\n      - link_name: tool0  # here\n",
       "position_constraints: only joint-space goals"},
      {"orientation constraints",
       "goal_constraints:\n  - joint_constraints: [{joint_name: a, position: 1}]\n"
       "    orientation_constraints: [{link_name: tool0}]  # here\n",
       "orientation_constraints: only joint-space goals"},
      {"goal position not a number",
       "goal_constraints:\n  - joint_constraints:\n      - joint_name: a\n"
       "        position: abc  # here\n",
       "goal_constraints[0].joint_constraints[0].position: expected a number"},
      {"goal position infinite",
       "goal_constraints:\n  - joint_constraints:\n      - joint_name: a\n"
       "        position: .inf  # here\n",
       "position: expected a finite number"},
      {"goal without position",
       "goal_constraints:\n  - joint_constraints:\n      - joint_name: a  # here\n",
       "joint_constraints[0]: missing field 'position'"},
      {"joint constrained twice",
       "goal_constraints:\n  - joint_constraints:\n      - {joint_name: a, position: 1}\n"
       "      - {joint_name: a, position: 2}  # here\n",
       "joint 'a' is constrained twice"},
      {"planning time not a number", goal + "allowed_planning_time: soon  # here\n",
       "allowed_planning_time"},
      {"fractional attempts", goal + "num_planning_attempts: 1.5  # here\n",
       "num_planning_attempts"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string msg =
        parse_error_of([&] { return load_motion_plan_request_string(c.yaml, "request.yaml"); });
    const std::string at = "request.yaml:" + std::to_string(line_of(c.yaml, "# here")) + ":";
    EXPECT_EQ(msg.rfind(at, 0), 0u) << "expected '" << at << "...', got: " << msg;
    EXPECT_NE(msg.find(c.field), std::string::npos) << "expected '" << c.field << "' in: " << msg;
  }
}

}  // namespace
}  // namespace armkit
