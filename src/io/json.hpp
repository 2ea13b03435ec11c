#pragma once
// Private to armkit's layers (target armkit_io): the one place that includes nlohmann-json, and
// JSON parsing whose syntax errors carry the file and line.

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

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

/// One step of a path into a JSON document: a member's key or an array index.
struct JsonStep {
  JsonStep(const char* k) : key(k) {}  // NOLINT(google-explicit-constructor): paths read as lists
  JsonStep(std::string k) : key(std::move(k)) {}         // NOLINT(google-explicit-constructor)
  JsonStep(std::size_t i) : index(i), is_index(true) {}  // NOLINT(google-explicit-constructor)
  std::string key;
  std::size_t index = 0;
  bool is_index = false;
};

/// The 1-based line where the value at `path` starts in the JSON `text` (parsed before, so well
/// formed), or of the deepest step found; 1 for the empty path. For messages about content
/// nlohmann's values do not know the place of.
inline int json_line(const std::string& text, const std::vector<JsonStep>& path) {
  std::size_t i = 0;
  auto ws = [&] {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
  };
  auto skip_string = [&] {  // at the opening quote
    for (++i; i < text.size() && text[i] != '"'; ++i)
      if (text[i] == '\\') ++i;
    ++i;
  };
  auto skip_value = [&] {  // one value; nested ones counted without recursion
    ws();
    if (i >= text.size()) return;
    if (text[i] == '"') return skip_string();
    if (text[i] == '{' || text[i] == '[') {
      for (int depth = 0; i < text.size();) {
        const char c = text[i];
        if (c == '"') {
          skip_string();
          continue;
        }
        ++i;
        if (c == '{' || c == '[') ++depth;
        if ((c == '}' || c == ']') && --depth == 0) return;
      }
      return;
    }
    while (i < text.size() && text[i] != ',' && text[i] != '}' && text[i] != ']' &&
           !std::isspace(static_cast<unsigned char>(text[i])))
      ++i;
  };
  ws();
  for (const JsonStep& step : path) {
    if (i >= text.size()) break;
    const std::size_t here = i;
    bool found = false;
    if (step.is_index && text[i] == '[') {
      ++i;
      for (std::size_t k = 0;; ++k) {
        ws();
        if (i >= text.size() || text[i] == ']') break;
        if (k == step.index) {
          found = true;
          break;
        }
        skip_value();
        ws();
        if (i < text.size() && text[i] == ',') ++i;
      }
    } else if (!step.is_index && text[i] == '{') {
      ++i;
      for (;;) {
        ws();
        if (i >= text.size() || text[i] != '"') break;
        const std::size_t start = i + 1;
        skip_string();
        const std::string key = text.substr(start, i - 1 - start);
        ws();
        if (i < text.size() && text[i] == ':') ++i;
        ws();
        if (key == step.key) {
          found = true;
          break;
        }
        skip_value();
        ws();
        if (i < text.size() && text[i] == ',') ++i;
      }
    }
    if (!found) {
      i = here;
      break;
    }
  }
  return line_at(text, std::min(i, text.empty() ? 0 : text.size() - 1));
}

/// Reads and parses a JSON file. @throws FileError if unreadable; ParseError as `parse_json`.
inline nlohmann::json read_json_file(const std::filesystem::path& file) {
  return parse_json(read_file(file), file.string());
}

}  // namespace armkit::detail
