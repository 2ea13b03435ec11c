#pragma once
/// @file
/// Output files of the command line: checked before a long run starts, and written so that a
/// failed write (a full disk, a read-only file system) is an error with the system's reason.

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

#include "armkit/core/error.hpp"

namespace armkit::cli {

/// Throws FileError "PATH: cannot write (reason)" unless a file can be created or replaced at
/// `path`; an empty path is no file and passes. For checking outputs before the work starts.
inline void check_writable(const std::string& path) {
  if (path.empty()) return;
  namespace fs = std::filesystem;
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) throw FileError(path + ": cannot write (it is a directory)");
  if (fs::exists(p, ec)) {
    if (::access(path.c_str(), W_OK) != 0)
      throw FileError(path + ": cannot write (" + std::strerror(errno) + ")");
    return;
  }
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  if (!fs::is_directory(dir, ec))
    throw FileError(path + ": cannot write (no directory " + dir.string() + ")");
  if (::access(dir.c_str(), W_OK) != 0)
    throw FileError(path + ": cannot write (" + dir.string() + ": " + std::strerror(errno) + ")");
}

/// Writes `text` to `path`, replacing the file. Throws FileError "PATH: cannot write (reason)"
/// when opening, writing or closing fails.
inline void write_file(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw FileError(path + ": cannot write (" + std::strerror(errno) + ")");
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const int write_errno = errno;
  const bool closed = std::fclose(f) == 0;  // flushes: a full disk shows here
  if (!written || !closed)
    throw FileError(path + ": cannot write (" + std::strerror(written ? errno : write_errno) + ")");
}

}  // namespace armkit::cli
