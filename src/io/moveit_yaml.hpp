#pragma once
// Private helpers for the YAML form of MoveIt's messages (moveit_msgs, sensor_msgs), shared by the
// planning-scene reader (model) and the motion-plan-request reader (planning): both hold a
// robot state with a sensor_msgs/JointState, and both report errors as file:line:column.

#include <map>
#include <set>
#include <string>

#include "yaml.hpp"

namespace armkit::detail {

/// The fields of a moveit_msgs/RobotState.
inline const std::set<std::string> kRobotStateKeys = {"joint_state", "multi_dof_joint_state",
                                                      "attached_collision_objects", "is_diff"};
/// The fields of a sensor_msgs/JointState.
inline const std::set<std::string> kJointStateKeys = {"header", "name", "position", "velocity",
                                                      "effort"};

/// `map[key]` must be a sequence (a missing or null value is an empty one).
inline YAML::Node sequence(const std::string& file, const YAML::Node& map, const char* key,
                           const std::string& field) {
  const YAML::Node n = map[key];
  if (!n || n.IsNull()) return YAML::Node(YAML::NodeType::Sequence);
  if (!n.IsSequence()) throw ParseError(yaml::where(file, n), field + ": expected a list");
  return n;
}

/// `map[key]`, which must be a mapping when present.
inline YAML::Node mapping(const std::string& file, const YAML::Node& map, const char* key,
                          const std::string& field) {
  const YAML::Node n = map[key];
  if (n && !n.IsNull() && !n.IsMap())
    throw ParseError(yaml::where(file, n), field + ": expected a mapping");
  return n;
}

/// Names and positions of a sensor_msgs/JointState, paired; `where` gets each name's place.
inline std::map<std::string, double> joint_state(const std::string& file, const YAML::Node& js,
                                                 const std::string& field,
                                                 std::map<std::string, SourceLocation>& where) {
  std::map<std::string, double> out;
  if (!js || js.IsNull()) return out;
  if (!js.IsMap()) throw ParseError(yaml::where(file, js), field + ": expected a mapping");
  yaml::check_keys(file, js, field, kJointStateKeys);
  const YAML::Node names = sequence(file, js, "name", field + ".name");
  const YAML::Node pos = sequence(file, js, "position", field + ".position");
  if (names.size() != pos.size())
    throw ParseError(yaml::where(file, js["position"] ? js["position"] : js),
                     field + ": " + std::to_string(names.size()) + " names but " +
                         std::to_string(pos.size()) + " positions");
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    const std::string name = yaml::string(file, names[i], field + ".name" + idx);
    if (!out.emplace(name, yaml::number(file, pos[i], field + ".position" + idx)).second)
      throw ParseError(yaml::where(file, names[i]),
                       field + ".name" + idx + ": joint '" + name + "' appears twice");
    where[name] = yaml::where(file, names[i]);
  }
  return out;
}

/// The document `text` of `file`, which must be a mapping (`what` names it in the error).
inline YAML::Node root_mapping(const std::string& text, const std::string& file, const char* what) {
  const YAML::Node root = yaml::load_text(text, file);
  if (!root || !root.IsMap())
    throw ParseError({file, 1, 0}, std::string("expected a ") + what + " (a YAML mapping)");
  return root;
}

}  // namespace armkit::detail
