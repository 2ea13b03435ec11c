#pragma once
/// @file
/// MoveIt's Semantic Robot Description Format (SRDF): planning groups, named states and the
/// link pairs whose collisions are not checked. Every error names the file and line.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "armkit/core/error.hpp"

namespace armkit {

/// A `<chain base_link tip_link>` inside a group.
struct SrdfChain {
  std::string base_link;
  std::string tip_link;
  SourceLocation where;  ///< the `<chain>` element
};

/// A planning group: what it lists, as written (subgroups are not expanded).
struct SrdfGroup {
  std::string name;
  std::vector<SrdfChain> chains;
  std::vector<std::string> joints;
  std::vector<std::string> links;
  std::vector<std::string> subgroups;
  SourceLocation where;
  /// Where each entry of `joints`, `links` and `subgroups` is written (same order).
  std::vector<SourceLocation> joints_where, links_where, subgroups_where;
};

/// A `<group_state>`: joint values (rad or m) of a group.
struct SrdfGroupState {
  std::string name;
  std::string group;
  std::map<std::string, double> values;
  SourceLocation where;
  std::map<std::string, SourceLocation> values_where;  ///< the `<joint>` element of each value
};

/// A `<disable_collisions link1 link2 reason>`.
struct SrdfDisabledPair {
  std::string link1;
  std::string link2;
  std::string reason;  ///< "Adjacent", "Never", "Default", ... or "" when absent
  SourceLocation where;
};

/// The contents of an SRDF file.
struct Srdf {
  std::string robot_name;
  std::string source_file;
  SourceLocation where;  ///< the `<robot>` element
  std::vector<SrdfGroup> groups;
  std::vector<SrdfGroupState> group_states;
  std::vector<SrdfDisabledPair> disabled_collisions;
  /// Elements read and not used by armkit (`end_effector`, `virtual_joint`, `passive_joint`,
  /// ...), "file:line: <element> ignored", for diagnostics.
  std::vector<std::string> ignored;

  /// The group named `name`, or nullptr.
  [[nodiscard]] const SrdfGroup* find_group(const std::string& name) const;
};

class RobotModel;

/// Reads an SRDF file. What needs the robot model is checked by `validate_srdf`.
/// @throws FileError if unreadable; ParseError (file:line) for malformed XML, a root element other
/// than `<robot>`, a required attribute that is missing or empty (`group@name`,
/// `chain@base_link`/`tip_link`, `disable_collisions@link1`/`link2`, `group_state@name`/`group`,
/// `joint@name`/`value` inside a group_state, a `value` that is not a finite number), two groups
/// with the same name (at the second), an empty group (no chain, joint, link or subgroup), or a
/// subgroup or a group_state's group that the SRDF does not define.
Srdf load_srdf(const std::filesystem::path& file);

/// Reads SRDF text; `source_name` is used in messages.
Srdf load_srdf_string(const std::string& xml, const std::string& source_name);

/// Checks an SRDF against the robot it describes (the checks that need the URDF).
/// @returns warnings, "file:line: ...": the SRDF's robot name differs from the model's (MoveIt
/// warns and goes on, as real files sometimes differ). Callers print them.
/// @throws ParseError (file:line of the element) for a group joint, group link, chain link or
/// group_state joint that the model does not have, and for a chain that does not run from
/// `base_link` down to `tip_link` (reversed, on two branches, or base_link == tip_link).
[[nodiscard]] std::vector<std::string> validate_srdf(const RobotModel& model, const Srdf& srdf);

}  // namespace armkit
