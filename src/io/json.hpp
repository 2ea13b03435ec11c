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
/// @throws ParseError "SOURCE:LINE: <the parser's message>" on a syntax error, and
/// "SOURCE:LINE: number 1e999 is beyond the range of a double" for a number that overflows
/// (nlohmann's out_of_range error, which carries no position).
inline nlohmann::json parse_json(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw ParseError({source, line_at(text, e.byte), 0}, e.what());
  } catch (const nlohmann::json::out_of_range& e) {
    // "... number overflow parsing 'TOKEN'": the first occurrence of the token is its place.
    const std::string what = e.what();
    const auto open = what.find('\'');
    const auto close = what.rfind('\'');
    std::string token;
    if (open != std::string::npos && close > open) token = what.substr(open + 1, close - open - 1);
    const auto at = token.empty() ? std::string::npos : text.find(token);
    throw ParseError({source, at == std::string::npos ? 0 : line_at(text, at), 0},
                     token.empty() ? what : "number " + token + " is beyond the range of a double");
  }
}

/// Reads and parses a JSON file. @throws FileError if unreadable; ParseError as `parse_json`.
inline nlohmann::json read_json_file(const std::filesystem::path& file) {
  return parse_json(read_file(file), file.string());
}

}  // namespace armkit::detail
