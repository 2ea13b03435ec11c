#pragma once
// Private to armkit's layers (target armkit_io): the one place that includes yaml-cpp, and YAML
// reading with file:line:column diagnostics and typed getters whose errors say where and what.

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <string>

#include "armkit/core/error.hpp"
#include "armkit/core/types.hpp"
#include "file.hpp"

namespace armkit::detail::yaml {
/// Where `node` is in `file` (1-based line and column; 0 when the node has no mark).
inline SourceLocation where(const std::string& file, const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.line < 0) return {file, 0, 0};
  return {file, m.line + 1, m.column + 1};
}

/// Parses YAML text; `file` names it in messages.
/// @throws ParseError "FILE:LINE:COLUMN: invalid YAML: <the parser's message>", and
/// "FILE:LINE: binary data (a NUL byte)" for a NUL byte.
inline YAML::Node load_text(const std::string& text, const std::string& file) {
  // yaml-cpp stops at a NUL byte or calls it "unknown escape character": a binary file.
  if (const auto nul = text.find('\0'); nul != std::string::npos)
    throw ParseError({file, line_at(text, nul), 0},
                     "binary data (a NUL byte): not a YAML text file");
  try {
    // A file written on Windows may end in a bare CR, which yaml-cpp takes for part of the last
    // value ("end of map not found"); it is a line end like any other.
    if (!text.empty() && text.back() == '\r') return YAML::Load(text.substr(0, text.size() - 1));
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ParseError({file, e.mark.line + 1, e.mark.column + 1}, "invalid YAML: " + e.msg);
  }
}

/// Reads and parses a YAML file. @throws FileError if unreadable; ParseError as `load_text`.
inline YAML::Node load_file(const std::filesystem::path& file) {
  return load_text(read_file(file), file.string());
}

/// A mapping key as text. @throws ParseError "FILE:LINE:COL: CONTEXT: expected a name as key"
/// for a list or a mapping used as a key (yaml-cpp would throw its own "bad conversion").
inline std::string key(const std::string& file, const YAML::Node& k, const std::string& context) {
  if (!k.IsScalar())
    throw ParseError(where(file, k), context + ": expected a name as key, found a " +
                                         (k.IsSequence() ? "list"
                                          : k.IsMap()    ? "mapping"
                                                         : "null"));
  return k.Scalar();
}

/// Fails on keys not in `allowed` (typos are the commonest scenario error) and on a key given
/// twice (YAML's reader would keep the first silently).
inline void check_keys(const std::string& file, const YAML::Node& map, const std::string& context,
                       const std::set<std::string>& allowed) {
  if (!map.IsMap()) throw ParseError(where(file, map), context + ": expected a mapping");
  std::set<std::string> seen;
  for (const auto& kv : map) {
    const std::string name = key(file, kv.first, context);
    if (!seen.insert(name).second)
      throw ParseError(where(file, kv.first), context + ": key '" + name + "' appears twice");
    if (!allowed.count(name)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw ParseError(where(file, kv.first),
                       context + ": unknown key '" + name + "' (expected one of: " + list + ")");
    }
  }
}

inline double number(const std::string& file, const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) throw ParseError(where(file, n), field + ": expected a number");
  double v = 0.0;
  if (!YAML::convert<double>::decode(n, v))
    throw ParseError(where(file, n), field + ": expected a number, found '" + n.Scalar() + "'");
  if (!std::isfinite(v))
    throw ParseError(where(file, n),
                     field + ": expected a finite number, found '" + n.Scalar() + "'");
  return v;
}

inline double number_or(const std::string& file, const YAML::Node& map, const char* key,
                        const std::string& context, double fallback) {
  const YAML::Node n = map[key];
  if (!n) return fallback;
  return number(file, n, context + "." + key);
}

inline double required_number(const std::string& file, const YAML::Node& map, const char* key,
                              const std::string& context) {
  const YAML::Node n = map[key];
  if (!n) throw ParseError(where(file, map), context + ": missing field '" + key + "'");
  return number(file, n, context + "." + key);
}

inline std::string string(const std::string& file, const YAML::Node& n, const std::string& field) {
  if (!n.IsScalar()) throw ParseError(where(file, n), field + ": expected a string");
  return n.Scalar();
}

inline bool boolean(const std::string& file, const YAML::Node& n, const std::string& field) {
  bool b = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, b))
    throw ParseError(where(file, n), field + ": expected true or false");
  return b;
}

inline Vec3 vec3(const std::string& file, const YAML::Node& n, const std::string& field) {
  if (!n.IsSequence() || n.size() != 3)
    throw ParseError(where(file, n), field + ": expected a list of 3 numbers");
  return {number(file, n[0], field + "[0]"), number(file, n[1], field + "[1]"),
          number(file, n[2], field + "[2]")};
}

}  // namespace armkit::detail::yaml
