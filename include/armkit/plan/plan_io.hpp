#pragma once
/// @file
/// The plan file (JSON, format "armkit_plan" version 1): scenario and robot references, tool and
/// gripper, outcome, segments (kind, trajectory in armkit's trajectory format, held objects,
/// gripper events with the payload's mass and frame) and planning metrics. This module is the
/// only place that reads or writes it; docs/control.md describes the fields.

#include <filesystem>
#include <string>

#include "armkit/plan/plan.hpp"

namespace armkit {

/// The plan as "armkit_plan" JSON text. Doubles are written with round-trip precision, so
/// `plan_to_json(plan_from_json(plan_to_json(p), …))` is the same text.
std::string plan_to_json(const Plan& plan);

/// Reads "armkit_plan" JSON text; `source` names it in messages and becomes `Plan::source`.
/// Only executable plans are accepted (see `check_plan`); waypoints and allowed contacts are not
/// in the file and stay empty.
/// @throws ParseError (`source`:line for JSON syntax, the segment index and field for content)
/// for anything that is not a complete, consistent, successful plan.
Plan plan_from_json(const std::string& text, const std::string& source);

/// Writes `plan_to_json(plan)` to `file`. @throws FileError when it cannot be written.
void write_plan_file(const std::filesystem::path& file, const Plan& plan);

/// Reads a plan file. @throws FileError if unreadable, ParseError as `plan_from_json`.
Plan read_plan_file(const std::filesystem::path& file);

}  // namespace armkit
