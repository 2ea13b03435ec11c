#pragma once
// Private to armkit's layers (target armkit_io): the one place that includes nlohmann-json, and
// JSON parsing whose syntax errors carry the file and line.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "armkit/core/error.hpp"
#include "file.hpp"

namespace armkit::detail {

/// Parses JSON text; `source` names it in messages.
/// @throws ParseError "SOURCE:LINE: <the parser's message>" on a syntax error.
inline nlohmann::json parse_json(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw ParseError({source, line_at(text, e.byte), 0}, e.what());
  }
}

/// Reads and parses a JSON file. @throws FileError if unreadable; ParseError as `parse_json`.
inline nlohmann::json read_json_file(const std::filesystem::path& file) {
  return parse_json(read_file(file), file.string());
}

}  // namespace armkit::detail
