#pragma once
// Private to armkit's layers (target armkit_io): numbers in messages, short and plain.

#include <cstdio>
#include <string>

namespace armkit::detail {

/// `v` in at most 6 significant digits ("0.25", "1e+300", "nan"): what a message shows of a
/// number, never the 300 digits std::to_string gives a large double.
inline std::string num_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace armkit::detail
