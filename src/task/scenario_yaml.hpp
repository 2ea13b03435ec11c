#pragma once
// Private: a scenario's YAML text parsed, its syntax errors at their own line in armkit's words.

#include <string>

#include "yaml.hpp"

namespace armkit::task_detail {

/// Parses a scenario's text. Brackets and quotes that do not close where they should, tabs in the
/// indentation and the parser's own errors are a ParseError at the line where the mistake is
/// (not where the parser noticed it), saying what was expected.
YAML::Node load_scenario_yaml(const std::string& text, const std::string& file);

}  // namespace armkit::task_detail
