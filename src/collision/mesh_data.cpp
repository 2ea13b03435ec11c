#include "mesh_data.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/mman.h>  // memfd_create
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>

#include "armkit/core/error.hpp"
#include "number.hpp"
#include "setup_cache.hpp"

namespace armkit::collision_detail {
namespace {

// Bounds on what a mesh file may make the reader do (a mutated file can claim billions of
// elements). A shipped arm's meshes are far inside them.
constexpr std::uintmax_t kMaxMeshBytes = 256u << 20;
constexpr std::size_t kMaxVertices = 4'000'000;
constexpr std::size_t kMaxTriangles = 4'000'000;
constexpr unsigned kMaxNodeDepth = 256;
constexpr double kMaxCoordinate = 1e3;        // m, as every other length in robot and scene files
constexpr rlim_t kReaderMemory = 768u << 20;  // bytes the reader may map beyond its parent's
constexpr rlim_t kReaderCpuSeconds = 10;
constexpr int kReaderWallSeconds = 15;

// A mesh the reader rejects; its message names the reason, not the file.
struct MeshRejected {
  std::string reason;
};

std::string vec_text(double x, double y, double z) {
  return "(" + detail::num_text(x) + ", " + detail::num_text(y) + ", " + detail::num_text(z) + ")";
}

void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, TriangleMesh& out,
             const Vec3& scale, unsigned depth) {
  if (depth > kMaxNodeDepth)
    throw MeshRejected{"node tree deeper than " + std::to_string(kMaxNodeDepth) + " levels"};
  // The root node's transform is not applied: for Collada files it holds assimp's turn of a Z-up
  // file to Y-up, which the URDF's origins do not expect (MoveIt and RViz drop it too).
  const aiMatrix4x4 X = depth == 0 ? parent : parent * node->mTransformation;
  for (unsigned i = 0; i < node->mNumMeshes; ++i) {
    if (node->mMeshes[i] >= scene->mNumMeshes) throw MeshRejected{"a node names a missing mesh"};
    const aiMesh* m = scene->mMeshes[node->mMeshes[i]];
    if (out.vertices.size() + m->mNumVertices > kMaxVertices ||
        out.triangles.size() + m->mNumFaces > kMaxTriangles)
      throw MeshRejected{"more than " + std::to_string(kMaxVertices) + " vertices or " +
                         std::to_string(kMaxTriangles) + " triangles"};
    const int base = static_cast<int>(out.vertices.size());
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D p = X * m->mVertices[v];
      const Vec3 q(p.x * scale.x(), p.y * scale.y(), p.z * scale.z());
      if (!q.allFinite())
        throw MeshRejected{"vertex " + std::to_string(out.vertices.size()) + " is " +
                           vec_text(q.x(), q.y(), q.z()) + ": not finite"};
      if (q.cwiseAbs().maxCoeff() > kMaxCoordinate)
        throw MeshRejected{"vertex " + std::to_string(out.vertices.size()) + " is " +
                           vec_text(q.x(), q.y(), q.z()) + " m: beyond " +
                           detail::num_text(kMaxCoordinate) + " m (wrong units or scale?)"};
      out.vertices.push_back(q);
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no volume
      for (int k = 0; k < 3; ++k)
        if (face.mIndices[k] >= m->mNumVertices)
          throw MeshRejected{"a triangle names vertex " + std::to_string(face.mIndices[k]) +
                             " of a mesh of " + std::to_string(m->mNumVertices)};
      out.triangles.push_back({base + static_cast<int>(face.mIndices[0]),
                               base + static_cast<int>(face.mIndices[1]),
                               base + static_cast<int>(face.mIndices[2])});
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    collect(scene, node->mChildren[c], X, out, scale, depth + 1);
}

// Reads the mesh in this process. @throws MeshRejected.
TriangleMesh read_mesh(const std::string& path, const Vec3& scale) {
  Assimp::Importer importer;
  // Cameras and lights are dropped: one public Collada file fails validation on duplicate camera
  // names otherwise.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                              aiComponent_CAMERAS | aiComponent_LIGHTS | aiComponent_TEXTURES |
                                  aiComponent_MATERIALS | aiComponent_COLORS | aiComponent_NORMALS);
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                  aiProcess_RemoveComponent | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode) {
    const std::string error = importer.GetErrorString();
    if (error.find("bad_alloc") != std::string::npos) throw std::bad_alloc();
    throw MeshRejected{error};
  }
  TriangleMesh mesh;
  collect(scene, scene->mRootNode, aiMatrix4x4(), mesh, scale, 0);
  if (mesh.triangles.empty()) throw MeshRejected{"mesh has no triangles"};
  return mesh;
}

// A request to the reader process: this header, then `path_bytes` of the mesh file's path.
struct Request {
  std::uint64_t path_bytes = 0;
  double scale[3] = {1.0, 1.0, 1.0};
};

// What the reader process sends back: this header, then the vertices (3 doubles each) and the
// triangles (3 ints each), or `count_a` bytes of the reason it rejected the mesh.
struct Reply {
  std::uint32_t magic = 0x4d455348;  // "MESH"
  std::uint32_t ok = 0;  // 1: a mesh; 0: a reason; kReplyLast: a reason, and the reader ends
  std::uint64_t count_a = 0, count_b = 0;
};

constexpr std::uint32_t kReplyLast = 2;

bool write_all(int fd, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::send(fd, p, n, MSG_NOSIGNAL);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

// Reads exactly `n` bytes from `fd`, before `deadline` when one is given; false on the end of
// the stream, an error or the deadline (then `late` is set).
bool read_all(int fd, void* data, std::size_t n,
              const std::optional<std::chrono::steady_clock::time_point>& deadline, bool& late) {
  char* p = static_cast<char*>(data);
  while (n > 0) {
    if (deadline) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          *deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        late = true;
        return false;
      }
      pollfd pfd{fd, POLLIN, 0};
      const int rc = ::poll(&pfd, 1, static_cast<int>(left.count()) + 1);
      if (rc < 0 && errno != EINTR) return false;
      if (rc <= 0) continue;
    }
    const ssize_t r = ::read(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

// Closes every descriptor but `keep` (sorted): the reader must not hold the parent's files,
// pipes or ports open.
void close_all_but(std::array<int, 2> keep) {
  std::sort(keep.begin(), keep.end());
  unsigned from = STDERR_FILENO + 1;
  for (int k : keep) {
    if (static_cast<unsigned>(k) > from) ::close_range(from, static_cast<unsigned>(k) - 1, 0);
    from = std::max(from, static_cast<unsigned>(k) + 1);
  }
  ::close_range(from, ~0u, 0);
}

// The reader process: limits on its memory, its error output into `err_fd`, then one mesh (or
// why not) per request on `fd`, each with its own CPU-time limit, until the parent closes the
// socket. It ends after a mesh that exhausted its memory. Never returns.
[[noreturn]] void reader_main(int fd, int err_fd) {
  ::dup2(err_fd, STDERR_FILENO);
  close_all_but({fd, err_fd});
  // The parent's signal handlers and mask are not the reader's: its limits' signals (SIGXCPU)
  // must end it, and a handler of the parent's (stopping an arm on Ctrl-C) must not run here.
  for (int sig = 1; sig < NSIG; ++sig)
    if (sig != SIGKILL && sig != SIGSTOP) std::signal(sig, SIG_DFL);
  sigset_t none;
  sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);
  long pages = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld", &pages) != 1) pages = 0;
    std::fclose(f);
  }
  const rlim_t mapped = static_cast<rlim_t>(pages) * static_cast<rlim_t>(::sysconf(_SC_PAGESIZE));
  if (mapped > 0) {
    const rlimit as{mapped + kReaderMemory, mapped + kReaderMemory};
    ::setrlimit(RLIMIT_AS, &as);
  }
  for (;;) {
    Request q;
    bool late = false;
    if (!read_all(fd, &q, sizeof q, std::nullopt, late) || q.path_bytes > 65536) ::_exit(0);
    std::string path(q.path_bytes, '\0');
    if (!read_all(fd, path.data(), path.size(), std::nullopt, late)) ::_exit(0);
    rusage used{};
    ::getrusage(RUSAGE_SELF, &used);
    rlimit cpu{};
    ::getrlimit(RLIMIT_CPU, &cpu);
    cpu.rlim_cur =
        static_cast<rlim_t>(used.ru_utime.tv_sec + used.ru_stime.tv_sec) + 1 + kReaderCpuSeconds;
    if (cpu.rlim_max != RLIM_INFINITY) cpu.rlim_cur = std::min(cpu.rlim_cur, cpu.rlim_max);
    ::setrlimit(RLIMIT_CPU, &cpu);
    if (::ftruncate(err_fd, 0) == 0) ::lseek(err_fd, 0, SEEK_SET);
    Reply h;
    std::string reason;
    bool out_of_memory = false;
    try {
      const TriangleMesh mesh = read_mesh(path, Vec3(q.scale[0], q.scale[1], q.scale[2]));
      h.ok = 1;
      h.count_a = mesh.vertices.size();
      h.count_b = mesh.triangles.size();
      if (!write_all(fd, &h, sizeof h) ||
          !write_all(fd, mesh.vertices.data(), mesh.vertices.size() * sizeof(Vec3)) ||
          !write_all(fd, mesh.triangles.data(), mesh.triangles.size() * sizeof(std::array<int, 3>)))
        ::_exit(1);
      continue;
    } catch (const MeshRejected& e) {
      reason = e.reason;
    } catch (const std::bad_alloc&) {
      reason =
          "reading it needs more than " + std::to_string(kReaderMemory >> 20) + " MB of memory";
      out_of_memory = true;
    } catch (const std::exception& e) {
      reason = e.what();
    }
    h.count_a = reason.size();
    if (out_of_memory) h.ok = kReplyLast;
    if (!write_all(fd, &h, sizeof h) || !write_all(fd, reason.data(), reason.size()) ||
        out_of_memory)
      ::_exit(1);
  }
}

// The first line the reader wrote to its error output (assimp's assertion text), or "".
std::string first_error_line(int err_fd) {
  char buf[512] = {};
  const ssize_t n = ::pread(err_fd, buf, sizeof buf - 1, 0);
  if (n <= 0) return "";
  std::string s(buf, static_cast<std::size_t>(n));
  return s.substr(0, s.find('\n'));
}

// The process that reads meshes for this one, started on first use and again after it ended:
// a hostile or broken file (assimp asserts, crashes or allocates without bound on some) ends
// it, not this process. One for the process, its requests one at a time. Kept across meshes,
// since every new process would make this one's pages copy-on-write again.
class MeshReader {
 public:
  TriangleMesh read(const std::string& path, const Vec3& scale) {
    std::lock_guard lock(mutex_);
    if (pid_ >= 0 && owner_ != ::getpid()) {
      // A child of the process that started the reader: the reader is not its to use.
      ::close(fd_);
      if (err_ >= 0) ::close(err_);
      pid_ = fd_ = err_ = -1;
    }
    if (pid_ >= 0) reap_if_ended();  // killed from outside since its last answer
    if (pid_ < 0) start();
    Request q;
    q.path_bytes = path.size();
    for (int i = 0; i < 3; ++i) q.scale[i] = scale[i];
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::seconds(kReaderWallSeconds);
    bool late = false;
    Reply h;
    TriangleMesh mesh;
    std::string reason;
    bool answered = write_all(fd_, &q, sizeof q) && write_all(fd_, path.data(), path.size()) &&
                    read_all(fd_, &h, sizeof h, deadline, late) && h.magic == Reply{}.magic;
    if (answered && h.ok == 1) {
      answered = h.count_a <= kMaxVertices && h.count_b <= kMaxTriangles;
      if (answered) {
        mesh.vertices.resize(h.count_a);
        mesh.triangles.resize(h.count_b);
        answered = read_all(fd_, mesh.vertices.data(), mesh.vertices.size() * sizeof(Vec3),
                            deadline, late) &&
                   read_all(fd_, mesh.triangles.data(),
                            mesh.triangles.size() * sizeof(std::array<int, 3>), deadline, late);
      }
    } else if (answered) {
      reason.resize(std::min<std::uint64_t>(h.count_a, 4096));
      answered = h.count_a <= 4096 && read_all(fd_, reason.data(), reason.size(), deadline, late);
    }
    if (!answered) throw MeshRejected{stop(late)};
    if (h.ok == kReplyLast) stop(false);  // the next mesh gets a new reader
    if (h.ok != 1) throw MeshRejected{reason};
    const int n = static_cast<int>(mesh.vertices.size());
    for (const auto& t : mesh.triangles)
      if (std::min({t[0], t[1], t[2]}) < 0 || std::max({t[0], t[1], t[2]}) >= n)
        throw MeshRejected{"the mesh reader sent a triangle of a missing vertex"};
    return mesh;
  }

 private:
  void start() {
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
      throw MeshRejected{std::string("socketpair: ") + std::strerror(errno)};
    const int err = ::memfd_create("armkit-mesh-reader", MFD_CLOEXEC);
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::close(sv[0]);
      reader_main(sv[1], err >= 0 ? err : ::open("/dev/null", O_WRONLY));
    }
    ::close(sv[1]);
    if (pid < 0) {
      const int e = errno;
      ::close(sv[0]);
      if (err >= 0) ::close(err);
      throw MeshRejected{std::string("fork: ") + std::strerror(e)};
    }
    pid_ = pid;
    owner_ = ::getpid();
    fd_ = sv[0];
    err_ = err;
  }

  // Forgets the reader if it has ended, so that the next request starts a new one.
  void reap_if_ended() {
    int status = 0;
    pid_t rc = 0;
    while ((rc = ::waitpid(pid_, &status, WNOHANG)) < 0 && errno == EINTR) {
    }
    if (rc != pid_) return;
    ::close(fd_);
    if (err_ >= 0) ::close(err_);
    pid_ = fd_ = err_ = -1;
  }

  // Ends the reader (killed when `late`) and says why it gave no answer.
  std::string stop(bool late) {
    if (late) ::kill(pid_, SIGKILL);
    ::close(fd_);  // a reader waiting for a request ends
    int status = 0;
    pid_t rc = 0;
    while ((rc = ::waitpid(pid_, &status, 0)) < 0 && errno == EINTR) {
    }
    std::string why = "the mesh reader ended without an answer";
    if (late) {
      why = "reading it took longer than " + std::to_string(kReaderWallSeconds) + " s";
    } else if (rc == pid_ && WIFSIGNALED(status) && WTERMSIG(status) == SIGXCPU) {
      why = "reading it took more than " + std::to_string(kReaderCpuSeconds) + " s of CPU time";
    } else if (rc == pid_ && WIFSIGNALED(status)) {
      const char* name = ::strsignal(WTERMSIG(status));
      why = "the mesh reader (assimp) crashed on it (" + std::string(name ? name : "signal") + ")";
      if (const std::string text = err_ >= 0 ? first_error_line(err_) : ""; !text.empty())
        why += ": " + text;
    }
    if (err_ >= 0) ::close(err_);
    pid_ = -1;
    fd_ = err_ = -1;
    return why;
  }

  std::mutex mutex_;
  pid_t pid_ = -1, owner_ = -1;
  int fd_ = -1, err_ = -1;
};

// Reads the mesh in the reader process, after the checks that need no reading.
// @throws MeshRejected.
TriangleMesh read_mesh_isolated(const std::string& path, const Vec3& scale) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (ec) throw MeshRejected{ec.message()};
  if (bytes > kMaxMeshBytes)
    throw MeshRejected{"the file is " + std::to_string(bytes >> 20) + " MB, more than the " +
                       std::to_string(kMaxMeshBytes >> 20) + " MB a mesh may have"};
  static MeshReader* const reader = new MeshReader;  // lives until the process ends
  return reader->read(path, scale);
}

// "FILE:LINE: PATH" (where the mesh is named, then the mesh file), or PATH alone.
std::string mesh_name(const Geometry& g) {
  return g.mesh_source.empty() ? g.mesh_path : g.mesh_source + ": " + g.mesh_path;
}

}  // namespace

// For the set-up cache's keys: a mesh that cannot be hashed is read by the reader, which then
// says why.
std::optional<std::uint64_t> file_content_hash(const std::string& path) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (ec || bytes > kMaxMeshBytes) return std::nullopt;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  // Hashed in parts through a buffer that stays in the processor's cache (no copy of the file).
  constexpr std::size_t kPart = 64 << 10;
  const std::unique_ptr<char[]> part(new char[kPart]);
  ByteHasher h(0, static_cast<std::size_t>(bytes));
  std::uintmax_t got = 0;
  while (got < bytes) {
    const std::size_t want = static_cast<std::size_t>(std::min<std::uintmax_t>(kPart, bytes - got));
    const ssize_t n = ::pread(fd, part.get(), want, static_cast<off_t>(got));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    h.update(part.get(), static_cast<std::size_t>(n));
    got += static_cast<std::uintmax_t>(n);
  }
  char extra = 0;
  const bool whole = got == bytes && ::pread(fd, &extra, 1, static_cast<off_t>(got)) == 0;
  ::close(fd);
  if (!whole) return std::nullopt;
  return h.finish();
}

FclRef::FclRef(std::function<std::shared_ptr<fcl::CollisionGeometryd>()> make)
    : lazy_(std::make_shared<Lazy>()) {
  lazy_->make = std::move(make);
}

fcl::CollisionGeometryd* FclRef::build() const {
  // A builder that throws (out of memory) leaves the flag unset: the next use tries again.
  std::call_once(lazy_->once, [this] {
    lazy_->geometry = lazy_->make();
    lazy_->ready.store(lazy_->geometry.get(), std::memory_order_release);
  });
  return lazy_->geometry.get();
}

GeometryCache::GeometryCache() = default;
GeometryCache::GeometryCache(const SetupCacheOptions& disk)
    : disk_(std::make_unique<SetupCacheStore>(disk)) {}
GeometryCache::~GeometryCache() = default;

SetupCacheStats GeometryCache::disk_stats() const {
  return disk_ ? disk_->stats() : SetupCacheStats{};
}

std::optional<std::uint64_t> GeometryCache::content_of(const std::string& path) {
  {
    std::lock_guard lock(content_mutex_);
    if (auto it = contents_.find(path); it != contents_.end()) return it->second;
  }
  const auto c = file_content_hash(path);
  std::lock_guard lock(content_mutex_);
  return contents_.emplace(path, c).first->second;
}

std::pair<int, int> GeometryCache::bvh_counts() const {
  std::lock_guard lock(bvh_mutex_);
  int built = 0;
  for (const auto& [key, ref] : bvhs_) built += ref.built() ? 1 : 0;
  return {static_cast<int>(bvhs_.size()), built};
}

const TriangleMesh& GeometryCache::mesh(const Geometry& g) {
  const Vec3& scale = g.mesh_scale;
  const MeshKey key{g.mesh_path, {scale.x(), scale.y(), scale.z()}};
  std::lock_guard lock(mesh_mutex_);
  auto it = meshes_.find(key);
  if (it != meshes_.end()) return it->second->mesh;
  if (g.mesh_path.empty())
    throw FileError((g.mesh_source.empty() ? "" : g.mesh_source + ": ") + "mesh '" + g.mesh_uri +
                    "': file not found");
  if (!scale.allFinite() || (scale.cwiseAbs().array() < 1e-6).any() ||
      (scale.cwiseAbs().array() > kMaxCoordinate).any())
    throw FileError(mesh_name(g) + ": scale " + vec_text(scale.x(), scale.y(), scale.z()) +
                    " is not in [1e-06, 1000] on every axis");
  auto read = std::make_unique<ReadMesh>();
  const bool disk = disk_ && disk_->enabled();
  if (disk) read->content = content_of(g.mesh_path);
  if (read->content) {
    // The cached mesh is checked as the reader's reply is, and more (finite, within 1000 m).
    const std::uint64_t k = mesh_key(*read->content, scale);
    if (auto payload = disk_->read(SetupCacheStore::Kind::kMesh, k)) {
      if (decode_mesh(payload->bytes(), read->mesh)) {
        disk_->count_hit();
        return meshes_.emplace(key, std::move(read)).first->second->mesh;
      }
      disk_->count_rejected();
    }
  }
  try {
    read->mesh = read_mesh_isolated(g.mesh_path, scale);
  } catch (const MeshRejected& e) {
    throw FileError(mesh_name(g) + ": cannot read mesh: " + e.reason);
  }
  if (disk) {
    disk_->count_miss();
    // Kept only when the file did not change while it was read.
    if (read->content && file_content_hash(g.mesh_path) != read->content) read->content.reset();
    if (read->content)
      disk_->write(SetupCacheStore::Kind::kMesh, mesh_key(*read->content, scale),
                   encode_mesh(read->mesh));
  }
  return meshes_.emplace(key, std::move(read)).first->second->mesh;
}

std::pair<SetupCacheStore*, std::optional<std::uint64_t>> GeometryCache::obb_place(
    const Geometry& g) {
  (void)mesh(g);  // read (or found) first: its content hash keys the file
  if (!disk_ || !disk_->enabled()) return {nullptr, std::nullopt};
  std::lock_guard lock(mesh_mutex_);
  const auto& content =
      meshes_.at(MeshKey{g.mesh_path, {g.mesh_scale.x(), g.mesh_scale.y(), g.mesh_scale.z()}})
          ->content;
  if (!content) return {disk_.get(), std::nullopt};
  return {disk_.get(), obb_key(*content, g.mesh_scale)};
}

namespace {

// The bounding sphere of triangles' vertices: the centre of their box, the farthest vertex, and
// a rounding margin: the cover must contain every vertex after the transforms applied to it.
Sphere bound_of(const TriangleMesh& mesh, const std::vector<int>& tris) {
  const auto vertex = [&](int t, int k) -> const Vec3& {
    return mesh.vertices[static_cast<size_t>(mesh.triangles[static_cast<size_t>(t)][k])];
  };
  Vec3 lo = vertex(tris.front(), 0), hi = lo;
  for (int t : tris)
    for (int k = 0; k < 3; ++k) {
      lo = lo.cwiseMin(vertex(t, k));
      hi = hi.cwiseMax(vertex(t, k));
    }
  Sphere s{0.5 * (lo + hi), 0.0};
  for (int t : tris)
    for (int k = 0; k < 3; ++k) s.r = std::max(s.r, (vertex(t, k) - s.c).norm());
  s.r = s.r * (1.0 + 1e-9) + 1e-9;
  return s;
}

// Builds the subtree over `tris` and returns its node index. `centroid`: every triangle's.
int build_node(const TriangleMesh& mesh, const std::vector<Vec3>& centroid, std::vector<int>& tris,
               double leaf_r, int depth, SphereTree& tree) {
  const int id = static_cast<int>(tree.nodes.size());
  tree.nodes.push_back({bound_of(mesh, tris), -1, -1, 0, 0});
  auto leaf = [&] {
    auto& n = tree.nodes[static_cast<size_t>(id)];
    n.first = static_cast<int>(tree.triangles.size());
    n.count = static_cast<int>(tris.size());
    for (int t : tris) {
      const auto& v = mesh.triangles[static_cast<size_t>(t)];
      tree.triangles.push_back({mesh.vertices[static_cast<size_t>(v[0])],
                                mesh.vertices[static_cast<size_t>(v[1])],
                                mesh.vertices[static_cast<size_t>(v[2])]});
    }
    return id;
  };
  if (tree.nodes[static_cast<size_t>(id)].s.r <= leaf_r || depth == 0 || tris.size() < 2)
    return leaf();
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (int t : tris) {
    lo = lo.cwiseMin(centroid[static_cast<size_t>(t)]);
    hi = hi.cwiseMax(centroid[static_cast<size_t>(t)]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const double mid = 0.5 * (lo[axis] + hi[axis]);
  std::vector<int> left, right;
  for (int t : tris) (centroid[static_cast<size_t>(t)][axis] < mid ? left : right).push_back(t);
  if (left.empty() || right.empty()) return leaf();
  std::vector<int>().swap(tris);
  const int l = build_node(mesh, centroid, left, leaf_r, depth - 1, tree);
  const int r = build_node(mesh, centroid, right, leaf_r, depth - 1, tree);
  tree.nodes[static_cast<size_t>(id)].left = l;
  tree.nodes[static_cast<size_t>(id)].right = r;
  return id;
}

// A solid box [lo, hi] split in two along its longest side until the parts' spheres are leaves.
int build_volume_node(const Vec3& lo, const Vec3& hi, double leaf_r, int depth, SphereTree& tree) {
  const int id = static_cast<int>(tree.nodes.size());
  const Sphere s{0.5 * (lo + hi), 0.5 * (hi - lo).norm() * (1.0 + 1e-9) + 1e-9};
  tree.nodes.push_back({s, -1, -1, 0, 0});
  if (s.r <= leaf_r || depth == 0) return id;
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  Vec3 mid_hi = hi, mid_lo = lo;
  mid_hi[axis] = mid_lo[axis] = 0.5 * (lo[axis] + hi[axis]);
  const int l = build_volume_node(lo, mid_hi, leaf_r, depth - 1, tree);
  const int r = build_volume_node(mid_lo, hi, leaf_r, depth - 1, tree);
  tree.nodes[static_cast<size_t>(id)].left = l;
  tree.nodes[static_cast<size_t>(id)].right = r;
  return id;
}

SphereTree compute_tree(GeometryCache& cache, const Geometry& g, double leaf_r) {
  SphereTree tree;
  if (g.type == GeometryType::kSphere) {
    tree.nodes.push_back({Sphere{Vec3::Zero(), g.size.x() * (1.0 + 1e-12)}, -1, -1, 0, 0});
    return tree;
  }
  if (g.type != GeometryType::kMesh) {
    // FCL treats primitives as solids (a small object wholly inside a box link collides), so
    // their trees cover the volume, not the surface: sub-boxes of the bounding box, 8 levels deep.
    const auto [lo, hi] = local_bounds(cache, g);
    build_volume_node(lo, hi, leaf_r, 8, tree);
    return tree;
  }
  const TriangleMesh* mesh = &cache.mesh(g);
  // Long thin triangles (a coarse cylinder's sides) would keep every part as long as the link:
  // split them at their longest edge first. The pieces are the same surface.
  TriangleMesh fine;
  fine.vertices = mesh->vertices;
  const double max_edge = leaf_r;
  std::vector<std::array<int, 3>> stack(mesh->triangles.begin(), mesh->triangles.end());
  while (!stack.empty()) {
    const auto t = stack.back();
    stack.pop_back();
    int e = 0;
    double longest = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double len = (fine.vertices[static_cast<size_t>(t[(i + 1) % 3])] -
                          fine.vertices[static_cast<size_t>(t[i])])
                             .norm();
      if (len > longest) {
        longest = len;
        e = i;
      }
    }
    if (longest <= max_edge || fine.triangles.size() + stack.size() > 300000) {
      fine.triangles.push_back(t);
      continue;
    }
    const int a = t[e], b = t[(e + 1) % 3], c = t[(e + 2) % 3];
    fine.vertices.push_back(
        0.5 * (fine.vertices[static_cast<size_t>(a)] + fine.vertices[static_cast<size_t>(b)]));
    const int m = static_cast<int>(fine.vertices.size()) - 1;
    stack.push_back({a, m, c});
    stack.push_back({m, b, c});
  }
  std::vector<int> all(fine.triangles.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  std::vector<Vec3> centroid(fine.triangles.size());
  for (size_t i = 0; i < centroid.size(); ++i) {
    const auto& t = fine.triangles[i];
    centroid[i] =
        (fine.vertices[static_cast<size_t>(t[0])] + fine.vertices[static_cast<size_t>(t[1])] +
         fine.vertices[static_cast<size_t>(t[2])]) /
        3.0;
  }
  tree.triangles.reserve(fine.triangles.size());
  build_node(fine, centroid, all, leaf_r, 14, tree);
  return tree;
}

}  // namespace

const std::array<Vec3, 3>* LeafTriangles::load() const {
  std::lock_guard lock(mutex_);
  if (ready_.load(std::memory_order_acquire)) return data_;
  if (error_.empty()) {
    // A loader that throws for another reason (out of memory) leaves them unread: the next use
    // tries again.
    try {
      const auto& v = load_();
      if (v.size() != size_)
        throw FileError("sphere tree: " + std::to_string(v.size()) + " triangles read, " +
                        std::to_string(size_) + " expected");
      data_ = v.data();
      ready_.store(true, std::memory_order_release);
      return data_;
    } catch (const FileError& e) {
      error_ = e.what();
    }
  }
  throw FileError(error_);
}

namespace {

bool same_nodes(const std::vector<SphereTree::Node>& a, const std::vector<SphereTree::Node>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto &x = a[i], &y = b[i];
    if (!(x.s.c == y.s.c && x.s.r == y.s.r && x.left == y.left && x.right == y.right &&
          x.first == y.first && x.count == y.count))
      return false;
  }
  return true;
}

}  // namespace

GeometryCache::TreeEntry& GeometryCache::tree_entry(const Geometry& g, double leaf_radius,
                                                    bool defer) {
  // Keyed by everything the tree depends on; primitives by type and size.
  const TreeKey key = std::make_tuple(
      g.type == GeometryType::kMesh ? g.mesh_path : std::string(),
      std::array<double, 7>{static_cast<double>(static_cast<int>(g.type)), g.size.x(), g.size.y(),
                            g.size.z(), g.mesh_scale.x() + leaf_radius * 1e3, g.mesh_scale.y(),
                            g.mesh_scale.z()});
  {
    std::lock_guard lock(tree_mutex_);
    if (auto it = trees_.find(key); it != trees_.end()) return *it->second;
  }
  std::unique_ptr<TreeEntry> entry;
  if (g.type == GeometryType::kMesh) {
    entry = mesh_tree(g, leaf_radius, defer);
  } else {
    entry = std::make_unique<TreeEntry>();
    entry->tree = compute_tree(*this, g, leaf_radius);
  }
  std::lock_guard lock(tree_mutex_);
  return *trees_.emplace(key, std::move(entry)).first->second;
}

const SphereTree& GeometryCache::sphere_tree(const Geometry& g, double leaf_radius) {
  TreeEntry& e = tree_entry(g, leaf_radius, false);
  if (e.triangles) (void)e.triangles->data();  // a scene's entry made first: read them now
  return e.tree;
}

GeometryCache::SceneTree GeometryCache::scene_tree(const Geometry& g, double leaf_radius) {
  TreeEntry& e = tree_entry(g, leaf_radius, true);
  return {&e.tree, e.triangles.get()};
}

std::unique_ptr<GeometryCache::TreeEntry> GeometryCache::mesh_tree(const Geometry& g,
                                                                   double leaf_radius, bool defer) {
  (void)mesh(g);  // read (or found) first: its content hash keys the tree
  std::optional<std::uint64_t> content;
  {
    std::lock_guard lock(mesh_mutex_);
    const MeshKey key{g.mesh_path, {g.mesh_scale.x(), g.mesh_scale.y(), g.mesh_scale.z()}};
    content = meshes_.at(key)->content;
  }
  auto e = std::make_unique<TreeEntry>();
  auto held = [&] {
    e->triangles = std::make_unique<LeafTriangles>(&e->tree.triangles);
    return std::move(e);
  };
  if (!content) {
    e->tree = compute_tree(*this, g, leaf_radius);
    return held();
  }
  const std::uint64_t k = tree_key(*content, g.mesh_scale, leaf_radius);
  if (defer) {
    if (const auto at = disk_->read_tree_nodes(k, e->tree)) {
      disk_->count_hit();
      // The entry's address is stable (the map holds it by pointer); the cache outlives it.
      TreeEntry* entry = e.get();
      e->triangles = std::make_unique<LeafTriangles>(
          static_cast<std::size_t>(at->triangles),
          [this, entry, g, leaf_radius, file = *at]() -> const std::vector<std::array<Vec3, 3>>& {
            if (disk_->read_tree_triangles(file, entry->tree)) return entry->tree.triangles;
            // Damaged, cut or replaced since its nodes were read: built again and rewritten.
            disk_->count_miss();
            SphereTree built = compute_tree(*this, g, leaf_radius);
            disk_->write(SetupCacheStore::Kind::kTree, file.key, encode_tree(built));
            if (!same_nodes(built.nodes, entry->tree.nodes))
              throw FileError(mesh_name(g) +
                              ": the set-up cache's sphere tree of this mesh does not hold its "
                              "triangles (a changed cache file); it is built again: run again");
            entry->tree.triangles = std::move(built.triangles);
            return entry->tree.triangles;
          });
      return e;
    }
  } else if (disk_->read_tree(k, e->tree)) {
    disk_->count_hit();
    return held();
  }
  disk_->count_miss();
  e->tree = compute_tree(*this, g, leaf_radius);
  disk_->write(SetupCacheStore::Kind::kTree, k, encode_tree(e->tree));
  return held();
}

Sphere enclosing_sphere(const std::vector<Sphere>& spheres) {
  Vec3 lo = spheres.front().c, hi = spheres.front().c;
  for (const auto& s : spheres) {
    lo = lo.cwiseMin(s.c - Vec3::Constant(s.r));
    hi = hi.cwiseMax(s.c + Vec3::Constant(s.r));
  }
  Sphere e{0.5 * (lo + hi), 0.0};
  for (const auto& s : spheres) e.r = std::max(e.r, (s.c - e.c).norm() + s.r);
  e.r = e.r * (1.0 + 1e-9) + 1e-9;
  return e;
}

std::pair<Vec3, Vec3> local_bounds(GeometryCache& cache, const Geometry& g) {
  switch (g.type) {
    case GeometryType::kBox:
      return {-0.5 * g.size, 0.5 * g.size};
    case GeometryType::kCylinder: {
      const Vec3 h(g.size.x(), g.size.x(), 0.5 * g.size.y());
      return {-h, h};
    }
    case GeometryType::kSphere:
      return {-Vec3::Constant(g.size.x()), Vec3::Constant(g.size.x())};
    case GeometryType::kMesh: {
      const auto& m = cache.mesh(g);
      Vec3 lo = m.vertices.front(), hi = lo;
      for (const auto& v : m.vertices) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
      }
      return {lo, hi};
    }
  }
  return {Vec3::Zero(), Vec3::Zero()};
}

}  // namespace armkit::collision_detail
