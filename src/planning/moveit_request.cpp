// MoveIt motion-plan requests (YAML, as written by MoveIt and MotionBenchMaker) and the problems
// they pose with a planning scene. Only what armkit uses is read; keys of unknown purpose are
// ignored, while a malformed value of a key that is read is a ParseError naming
// file:line:column and the field.

#include "armkit/planning/moveit_request.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "file.hpp"
#include "moveit_yaml.hpp"
#include "yaml.hpp"

namespace armkit {
namespace fs = std::filesystem;
namespace yaml = detail::yaml;

namespace {

// The fields of the ROS messages a request holds (moveit_msgs): any other key is a typo.
const std::set<std::string> kRequestKeys = {"workspace_parameters",
                                            "start_state",
                                            "goal_constraints",
                                            "path_constraints",
                                            "trajectory_constraints",
                                            "reference_trajectories",
                                            "pipeline_id",
                                            "planner_id",
                                            "group_name",
                                            "num_planning_attempts",
                                            "allowed_planning_time",
                                            "max_velocity_scaling_factor",
                                            "max_acceleration_scaling_factor",
                                            "cartesian_speed_end_effector_link",
                                            "cartesian_speed_limited_link",
                                            "max_cartesian_speed"};
const std::set<std::string> kConstraintsKeys = {"name", "joint_constraints", "position_constraints",
                                                "orientation_constraints",
                                                "visibility_constraints"};
const std::set<std::string> kJointConstraintKeys = {"joint_name", "position", "tolerance_above",
                                                    "tolerance_below", "weight"};

}  // namespace

MotionPlanRequestDescription load_motion_plan_request_string(const std::string& text,
                                                             const std::string& source_name) {
  const std::string& file = source_name;
  const YAML::Node root = detail::root_mapping(text, file, "motion plan request");
  yaml::check_keys(file, root, "motion plan request", kRequestKeys);
  MotionPlanRequestDescription req;
  req.source_file = file;
  if (const YAML::Node n = root["group_name"]; n && !n.IsNull())
    req.group_name = yaml::string(file, n, "group_name");
  if (const YAML::Node n = root["planner_id"]; n && !n.IsNull())
    req.planner_id = yaml::string(file, n, "planner_id");
  if (const YAML::Node n = root["allowed_planning_time"]) {
    req.allowed_planning_time = yaml::number(file, n, "allowed_planning_time");
    if (req.allowed_planning_time < 0.0)
      throw ParseError(yaml::where(file, n), "allowed_planning_time: must be >= 0");
  }
  if (const YAML::Node n = root["num_planning_attempts"]) {
    const double v = yaml::number(file, n, "num_planning_attempts");
    if (v < 0.0 || v != std::floor(v) || v > 1e9)
      throw ParseError(yaml::where(file, n),
                       "num_planning_attempts: expected a whole number >= 0, found " + n.Scalar());
    req.num_planning_attempts = static_cast<int>(v);
  }
  if (const YAML::Node ss = detail::mapping(file, root, "start_state", "start_state");
      ss && ss.IsMap()) {
    yaml::check_keys(file, ss, "start_state", detail::kRobotStateKeys);
    req.start =
        detail::joint_state(file, ss["joint_state"], "start_state.joint_state", req.start_where);
  }

  const YAML::Node goals = detail::sequence(file, root, "goal_constraints", "goal_constraints");
  if (goals.size() == 0)
    throw ParseError(yaml::where(file, root["goal_constraints"] ? root["goal_constraints"] : root),
                     "goal_constraints: expected at least one goal with joint_constraints");
  const YAML::Node goal = goals[0];
  const std::string gf = "goal_constraints[0]";
  if (!goal.IsMap()) throw ParseError(yaml::where(file, goal), gf + ": expected a mapping");
  yaml::check_keys(file, goal, gf, kConstraintsKeys);
  for (const char* other :
       {"position_constraints", "orientation_constraints", "visibility_constraints"})
    if (const YAML::Node c = goal[other]; c && c.IsSequence() && c.size() > 0)
      throw ParseError(yaml::where(file, c), gf + "." + other +
                                                 ": only joint-space goals (joint_constraints) "
                                                 "are supported");
  const YAML::Node jcs =
      detail::sequence(file, goal, "joint_constraints", gf + ".joint_constraints");
  if (jcs.size() == 0)
    throw ParseError(
        yaml::where(file, goal["joint_constraints"] ? goal["joint_constraints"] : goal),
        gf + ": no joint_constraints (only joint-space goals are supported)");
  for (size_t i = 0; i < jcs.size(); ++i) {
    const std::string f = gf + ".joint_constraints[" + std::to_string(i) + "]";
    const YAML::Node jc = jcs[i];
    if (!jc.IsMap()) throw ParseError(yaml::where(file, jc), f + ": expected a mapping");
    yaml::check_keys(file, jc, f, kJointConstraintKeys);
    if (!jc["joint_name"]) throw ParseError(yaml::where(file, jc), f + ": missing 'joint_name'");
    const std::string name = yaml::string(file, jc["joint_name"], f + ".joint_name");
    const double q = yaml::required_number(file, jc, "position", f);
    if (!req.goal.emplace(name, q).second)
      throw ParseError(yaml::where(file, jc["joint_name"]),
                       f + ".joint_name: joint '" + name + "' is constrained twice");
    const double above = yaml::number_or(file, jc, "tolerance_above", f, 0.0);
    const double below = yaml::number_or(file, jc, "tolerance_below", f, 0.0);
    if (above < 0.0 || below < 0.0)
      throw ParseError(yaml::where(file, jc), f + ": tolerances must be >= 0");
    req.goal_where[name] = yaml::where(file, jc["joint_name"]);
    req.goal_tolerance_above[name] = above;
    req.goal_tolerance_below[name] = below;
  }
  return req;
}

MotionPlanRequestDescription load_motion_plan_request(const fs::path& file) {
  return load_motion_plan_request_string(detail::read_file(file), file.string());
}

void apply_joints(const RobotModel& m, const std::map<std::string, double>& values,
                  const std::map<std::string, SourceLocation>& where, const std::string& what,
                  VecX& q) {
  for (const auto& [name, v] : values) {
    const auto j = m.find_joint(name);
    if (!j) {
      const auto it = where.find(name);
      throw ParseError(it != where.end() ? it->second : SourceLocation{},
                       what + ": joint '" + name + "' is not a joint of robot '" + m.name() + "'");
    }
    const int pi = m.joint(*j).position_index;
    if (pi >= 0) q[pi] = v;
  }
}

void check_goal_joints(const RobotModel& m, const PlanningGroup& group,
                       const MotionPlanRequestDescription& request) {
  std::vector<std::string> missing;
  for (int p : group.positions)
    for (int j = 0; j < m.num_joints(); ++j)
      if (m.joint(j).position_index == p && !request.goal.count(m.joint(j).name))
        missing.push_back(m.joint(j).name);
  for (const auto& [name, v] : request.goal) {
    const auto j = m.find_joint(name);
    const int pi = j ? m.joint(*j).position_index : -1;
    if (!j ||
        std::find(group.positions.begin(), group.positions.end(), pi) == group.positions.end()) {
      const auto it = request.goal_where.find(name);
      throw ParseError(
          it != request.goal_where.end() ? it->second : SourceLocation{request.source_file},
          "goal_constraints: joint '" + name + "' is not " +
              (!j       ? "a joint of robot '" + m.name() + "'"
               : pi < 0 ? "a moving joint (fixed or mimic)"
                        : "in group '" + group.name + "'"));
    }
  }
  if (!missing.empty()) {
    std::string list;
    for (const auto& n : missing) list += (list.empty() ? "" : ", ") + n;
    throw ParseError(SourceLocation{request.source_file},
                     "goal_constraints: the goal leaves out " + std::to_string(missing.size()) +
                         " of the " + std::to_string(group.positions.size()) +
                         " joints of group '" + group.name + "': " + list);
  }
}

MoveItProblem load_moveit_problem(const MoveItRobot& robot, const fs::path& scene_file,
                                  const fs::path& request_file) {
  const RobotModel& m = *robot.model;
  const auto scene = load_moveit_scene(scene_file);
  const auto request = load_motion_plan_request(request_file);
  const CollisionModelPtr collision =
      robot.collision ? robot.collision
                      : std::make_shared<const CollisionModel>(robot.model, robot.acm);
  auto world = std::make_shared<CollisionScene>(collision);
  world->add_scene(scene);
  // Without an SRDF group, the joints the goal constrains (the others keep their start values).
  PlanningGroup group{"goal joints", {}};
  for (const auto& [name, v] : request.goal)
    if (const auto j = m.find_joint(name); j && m.joint(*j).position_index >= 0)
      group.positions.push_back(m.joint(*j).position_index);
  std::sort(group.positions.begin(), group.positions.end());
  if (robot.srdf && !request.group_name.empty()) {
    if (!robot.srdf->find_group(request.group_name))
      throw InvalidArgument(request_file.string() + ": group '" + request.group_name +
                            "' is not in " + robot.srdf->source_file);
    group = PlanningGroup::from_srdf(m, *robot.srdf, request.group_name);
  }
  VecX start = m.neutral_configuration();
  apply_joints(m, scene.joint_positions, scene.joint_where, "robot_state.joint_state", start);
  apply_joints(m, request.start, request.start_where, "start_state.joint_state", start);
  if (request.goal.empty())
    throw InvalidArgument(request_file.string() + ": the request has no joint goal");
  check_goal_joints(m, group, request);
  VecX goal = start;
  apply_joints(m, request.goal, request.goal_where, "goal_constraints", goal);
  return {world, group, start, goal};
}

std::vector<MoveItProblemFiles> find_moveit_problems(const std::vector<std::string>& dirs,
                                                     int max_per_dir) {
  std::vector<MoveItProblemFiles> out;
  std::vector<fs::path> seen;
  for (const auto& d : dirs) {
    const fs::path dir(d);
    if (!fs::is_directory(dir)) throw FileError(d + ": not a directory of planning problems");
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(dir, ec);
    if (std::find(seen.begin(), seen.end(), canonical) != seen.end())
      throw InvalidArgument("--problems: " + d + " is given twice");
    seen.push_back(canonical);
    std::vector<fs::path> requests;
    for (const auto& e : fs::directory_iterator(dir)) {
      const auto n = e.path().filename().string();
      if (n.rfind("request", 0) == 0 && e.path().extension() == ".yaml")
        requests.push_back(e.path());
    }
    std::sort(requests.begin(), requests.end());
    if (requests.empty())
      throw FileError(d + ": no requestNNNN.yaml files (MotionBenchMaker layout expected)");
    std::string family = dir.filename().string();
    if (family.empty()) family = dir.parent_path().filename().string();
    int k = 0;
    for (const auto& rq : requests) {
      if (max_per_dir > 0 && k >= max_per_dir) break;
      const std::string id = rq.stem().string().substr(7);
      const fs::path scene = dir / ("scene" + id + ".yaml");
      if (!fs::exists(scene))
        throw FileError(rq.string() + ": no matching scene file " + scene.string());
      out.push_back(MoveItProblemFiles{family, family + "/" + id, scene, rq});
      ++k;
    }
  }
  return out;
}

}  // namespace armkit
