#pragma once
/// @file
/// Option checks for the command line with short messages (CLI11's own number checks print the
/// range up to DBL_MAX in full and let NaN through).

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

namespace armkit::cli {

/// A finite number in [lo, hi], or in (lo, hi] when `open_lo`.
inline CLI::Validator number_in(double lo, double hi, bool open_lo = false) {
  auto text = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return std::string(buf);
  };
  const std::string range = (open_lo ? "(" : "[") + text(lo) + ", " + text(hi) + "]";
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        double v = 0.0;
        const auto* end = s.data() + s.size();
        const auto [p, ec] = std::from_chars(s.data(), end, v);
        if (ec != std::errc() || p != end || !std::isfinite(v))
          return "expected a finite number " + range + ", got '" + s + "'";
        if (v < lo || v > hi || (open_lo && v == lo)) return "must be " + range + ", got " + s;
        return {};
      },
      "NUMBER " + range);
}

/// A whole number in [lo, hi].
inline CLI::Validator whole_in(std::int64_t lo, std::int64_t hi) {
  const std::string range = "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        std::int64_t v = 0;
        const auto* end = s.data() + s.size();
        const auto [p, ec] = std::from_chars(s.data(), end, v);
        if (ec != std::errc() || p != end)
          return "expected a whole number " + range + ", got '" + s + "'";
        if (v < lo || v > hi) return "must be " + range + ", got " + s;
        return {};
      },
      "INT " + range);
}

/// A file name that is not empty (`--json ""` would otherwise write nothing and say nothing).
inline CLI::Validator file_name() {
  return CLI::Validator(
      [](std::string& s) -> std::string { return s.empty() ? "expected a file name" : ""; },
      "FILE");
}

}  // namespace armkit::cli
