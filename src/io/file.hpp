#pragma once
// Private to armkit's layers (target armkit_io): reading a whole file, and writing one (whole, or
// streamed through TempFile) so that a failed write never leaves a damaged file behind.

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <ostream>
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

/// The file that writing to `path` replaces: `path` itself, or a symbolic link's target.
/// @throws FileError "PATH: cannot write (reason)" when a link cannot be followed.
inline std::filesystem::path replaced_file(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_symlink(fs::symlink_status(path, ec))) return path;
  fs::path target = fs::canonical(path, ec);
  if (ec) throw FileError(path.string() + ": cannot write (" + ec.message() + ")");
  return target;
}

/// A temporary name beside `target`, of this process and thread alone: two writers of one file
/// must not share a temporary.
inline std::filesystem::path temporary_beside(const std::filesystem::path& target) {
  std::filesystem::path tmp = target;
  tmp += ".tmp." + std::to_string(::getpid()) + "." +
         std::to_string(std::hash<std::thread::id>{}(std::this_thread::get_id()));
  return tmp;
}

/// Renames the written temporary `tmp` over `target`, with the permissions `st` of the file it
/// replaces when there is one; removes `tmp` when that fails. Returns the error.
inline std::error_code put_in_place(const std::filesystem::path& tmp,
                                    const std::filesystem::path& target,
                                    const std::filesystem::file_status& st) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(st)) fs::permissions(tmp, st.permissions(), ec);
  ec.clear();
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
  }
  return ec;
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
  const fs::path target = replaced_file(path);
  const fs::path tmp = temporary_beside(target);
  if (const int e = write_in_place(tmp, text)) {
    fs::remove(tmp, ec);
    throw fail(std::strerror(e));
  }
  if (const std::error_code rc = put_in_place(tmp, target, st)) throw fail(rc.message());
}

/// A file written as a stream (a log that grows during a run) and put in place whole: the text
/// goes into a temporary file beside `path`, and `commit()` renames it over `path`, so that a
/// killed or failed run leaves the old file or none, never a truncated one. Destroyed without
/// `commit()` (an exception, an early return), it removes the temporary and leaves `path` as it
/// was. A path that names a device or a pipe (/dev/stdout) is streamed into in place.
class TempFile {
 public:
  /// Opens the temporary file. @throws FileError "PATH: cannot write (reason)".
  explicit TempFile(const std::filesystem::path& path) : path_(path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    status_ = fs::status(path, ec);
    if (fs::is_directory(status_)) throw fail("it is a directory");
    in_place_ = fs::exists(status_) && !fs::is_regular_file(status_);
    if (!in_place_) {
      target_ = replaced_file(path);
      tmp_ = temporary_beside(target_);
    }
    errno = 0;
    out_.open(in_place_ ? path : tmp_, std::ios::binary | std::ios::trunc);
    if (!out_) throw fail(errno ? std::strerror(errno) : "cannot create the file");
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (committed_ || in_place_) return;
    out_.close();
    std::error_code ignored;
    std::filesystem::remove(tmp_, ignored);
  }

  /// The stream to write into.
  std::ostream& stream() { return out_; }

  /// Flushes the text to the disk and puts the file in place of `path` (once).
  /// @throws FileError "PATH: cannot write (reason)"; the old file is then left as it was.
  void commit() {
    if (committed_) return;
    errno = 0;
    out_.close();  // flushes: a full disk shows here
    if (out_.fail()) throw fail(errno ? std::strerror(errno) : "a write failed");
    committed_ = true;
    if (in_place_) return;
    // The data must reach the disk before the file replaces another.
    if (const int fd = ::open(tmp_.c_str(), O_RDONLY); fd >= 0) {
      const int rc = ::fsync(fd);
      const int e = errno;
      ::close(fd);
      if (rc != 0 && e != EINVAL && e != EROFS) {
        committed_ = false;
        throw fail(std::strerror(e));
      }
    }
    if (const std::error_code ec = put_in_place(tmp_, target_, status_)) {
      committed_ = false;
      throw fail(ec.message());
    }
  }

 private:
  FileError fail(const std::string& reason) const {
    return FileError(path_.string() + ": cannot write (" + reason + ")");
  }

  std::filesystem::path path_, target_, tmp_;
  std::filesystem::file_status status_;
  std::ofstream out_;
  bool in_place_ = false, committed_ = false;
};

}  // namespace armkit::detail
