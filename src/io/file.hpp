#pragma once
// Private to armkit's layers (target armkit_io): reading a whole file, and writing one so that a
// failed write never leaves a damaged file behind.

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <system_error>
#include <thread>

#include "armkit/core/error.hpp"

namespace armkit::detail {

/// The whole file as a string. @throws FileError "PATH: cannot open file" or "PATH: read error".
inline std::string read_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FileError(file.string() + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw FileError(file.string() + ": read error");
  return ss.str();
}

/// Throws FileError "PATH: cannot write (reason)" unless a file can be created or replaced at
/// `path`; an empty path is no file and passes. For checking outputs before a long run starts.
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

/// Writes `text` into the file `target` as it is (creating or truncating it), flushed to the
/// disk. Returns 0, or the errno of the first step that failed.
inline int write_in_place(const std::filesystem::path& target, const std::string& text) {
  std::FILE* f = std::fopen(target.c_str(), "wb");
  if (!f) return errno;
  int error = 0;
  if (std::fwrite(text.data(), 1, text.size(), f) != text.size()) error = errno;
  if (error == 0 && std::fflush(f) != 0) error = errno;  // a full disk shows here
  // A device or a pipe cannot be synced (EINVAL, EROFS); only a regular file's data must reach
  // the disk before it replaces another.
  if (error == 0 && ::fsync(::fileno(f)) != 0 && errno != EINVAL && errno != EROFS) error = errno;
  if (std::fclose(f) != 0 && error == 0) error = errno;
  return error;
}

/// Writes `text` to `path`, replacing the file: into a temporary file beside it, then renamed
/// over it, so that a failed write (a full disk, a killed process) leaves the old file or none,
/// never a truncated one. A path that names something other than a regular file (a device such
/// as /dev/stdout, a pipe) is written in place; a symbolic link's target is replaced.
/// @throws FileError "PATH: cannot write (reason)".
inline void write_file(const std::filesystem::path& path, const std::string& text) {
  namespace fs = std::filesystem;
  const std::string name = path.string();
  auto fail = [&](const std::string& reason) {
    return FileError(name + ": cannot write (" + reason + ")");
  };
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (fs::exists(st) && !fs::is_regular_file(st)) {
    if (fs::is_directory(st)) throw fail("it is a directory");
    if (const int e = write_in_place(path, text)) throw fail(std::strerror(e));
    return;
  }
  fs::path target = path;
  if (fs::is_symlink(fs::symlink_status(path, ec))) {
    target = fs::canonical(path, ec);
    if (ec) throw fail(ec.message());
  }
  // A name of this process and thread alone: two writers of one file must not share a temporary.
  fs::path tmp = target;
  tmp += ".tmp." + std::to_string(::getpid()) + "." +
         std::to_string(std::hash<std::thread::id>{}(std::this_thread::get_id()));
  if (const int e = write_in_place(tmp, text)) {
    fs::remove(tmp, ec);
    throw fail(std::strerror(e));
  }
  if (fs::exists(st)) fs::permissions(tmp, st.permissions(), ec);
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw fail(ec.message());
  }
}

}  // namespace armkit::detail
