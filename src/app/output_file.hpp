#pragma once
/// @file
/// Output files of the command line: checked before a long run starts (`check_writable`,
/// `check_not_input`) and written whole or not at all (`write_file`, or `TempFile` for a stream);
/// they come from armkit's one file wrapper.

#include <filesystem>
#include <initializer_list>
#include <string>
#include <system_error>

#include "armkit/core/error.hpp"
#include "file.hpp"

namespace armkit::cli {

using detail::check_writable;
using detail::TempFile;
using detail::write_file;

/// Whether `a` and `b` name one file: the same file on disk when both exist (hard and symbolic
/// links too), else the same path once made absolute and normal.
inline bool same_file(const std::string& a, const std::string& b) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) {
    const bool same = fs::equivalent(a, b, ec);
    if (!ec) return same;
  }
  const fs::path ca = fs::weakly_canonical(a, ec);
  if (ec) return false;
  const fs::path cb = fs::weakly_canonical(b, ec);
  return !ec && ca == cb;
}

/// Throws InvalidArgument "OUT: is also an input (IN); choose another output file" when an output
/// names the file of an input (writing it would destroy the input), and "OUT: is given for two
/// outputs; choose another file" when two outputs name one file. Empty names are no file and pass.
inline void check_not_input(std::initializer_list<std::string> inputs,
                            std::initializer_list<std::string> outputs) {
  for (auto out = outputs.begin(); out != outputs.end(); ++out) {
    if (out->empty()) continue;
    for (const auto& in : inputs)
      if (!in.empty() && same_file(*out, in))
        throw InvalidArgument(*out + ": is also an input (" + in + "); choose another output file");
    for (auto other = outputs.begin(); other != out; ++other)
      if (!other->empty() && same_file(*out, *other))
        throw InvalidArgument(*out + ": is given for two outputs (and " + *other +
                              "); choose another file");
  }
}

}  // namespace armkit::cli
