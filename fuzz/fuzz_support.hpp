#pragma once
// Shared by the libFuzzer targets (fuzz/README.md): the input as text or as a file, and the rule
// every reader must keep on any input: it returns, or throws an armkit::Error (bad input, which
// the CLI reports with exit 2). Anything else escaping — another exception, a crash, a hang, a
// sanitizer report — is a finding.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "armkit/core/error.hpp"

namespace armkit::fuzz {

inline std::string as_text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// A file holding the input, named `name` in a folder of this process under the temporary
/// folder (readers that take only a path, and mesh formats told apart by extension).
inline std::filesystem::path write_input(const std::uint8_t* data, std::size_t size,
                                         const std::string& name) {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() /
             ("armkit-fuzz-" + std::to_string(static_cast<long>(::getpid())));
    std::filesystem::create_directories(d);
    return d;
  }();
  const auto file = dir / name;
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return file;
}

/// Runs `read`; an armkit::Error is the reader's clear refusal and ends the input.
template <class F>
void run_reader(F&& read) {
  try {
    read();
  } catch (const armkit::Error&) {
  }
}

}  // namespace armkit::fuzz
