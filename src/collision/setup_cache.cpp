#include "setup_cache.hpp"

#include <fcl/config.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/bvh/detail/BV_fitter.h>
#include <fcl/math/bv/OBB.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "file.hpp"
#include "mesh_data.hpp"

namespace armkit {

SetupCacheOptions SetupCacheOptions::from_environment() {
  SetupCacheOptions o;
  if (const char* v = std::getenv("ARMKIT_SETUP_CACHE"); v) {
    const std::string s(v);
    o.enabled = !(s == "off" || s == "0" || s == "no" || s == "false");
  }
  return o;
}

}  // namespace armkit

namespace armkit::collision_detail {

namespace {

constexpr std::uint64_t kP1 = 0x9e3779b97f4a7c15ull, kP2 = 0xbf58476d1ce4e5b9ull,
                        kP3 = 0x94d049bb133111ebull;

std::uint64_t round_of(std::uint64_t h, std::uint64_t w) {
  return std::rotl(h ^ (w * kP1), 29) * kP2;
}

// One 32-byte block's step of a lane: the two halves of the 128-bit product of two words, each
// mixed with a constant or the lane, folded (one multiplication for 16 bytes).
__extension__ using U128 = unsigned __int128;
std::uint64_t fold_of(std::uint64_t a, std::uint64_t b) {
  const U128 m = static_cast<U128>(a) * b;
  return static_cast<std::uint64_t>(m) ^ static_cast<std::uint64_t>(m >> 64);
}

std::uint64_t avalanche(std::uint64_t h) {
  h = (h ^ (h >> 30)) * kP2;
  h = (h ^ (h >> 27)) * kP3;
  return h ^ (h >> 31);
}

// What begins every cache file; the content follows.
struct Header {
  char magic[8] = {'a', 'r', 'm', 'k', 'i', 't', 'S', 'C'};
  std::uint32_t format = kSetupCacheFormat;
  std::uint32_t kind = 0;
  std::uint64_t key = 0;
  std::uint64_t bytes = 0;     // of the content
  std::uint64_t checksum = 0;  // hash_bytes of the content
};
static_assert(sizeof(Header) == 40);

// Appends the bytes of trivially copyable values.
template <class T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

// Reads values in order from a payload; `ok` turns false (and stays) past its end.
struct Reader {
  std::string_view in;
  std::size_t at = 0;
  bool ok = true;
  template <class T>
  T get() {
    T v{};
    if (!ok || in.size() - at < sizeof v) {
      ok = false;
      return v;
    }
    std::memcpy(&v, in.data() + at, sizeof v);
    at += sizeof v;
    return v;
  }
  // `n` items of `each` bytes, the pointer to the first; null (and not ok) when they are not all
  // there.
  const char* span(std::uint64_t n, std::size_t each) {
    if (!ok || n > (in.size() - at) / each) {
      ok = false;
      return nullptr;
    }
    const char* p = in.data() + at;
    at += static_cast<std::size_t>(n) * each;
    return p;
  }
};

constexpr std::uint64_t kMaxMeshItems = 4'000'000;       // the reader's vertex and triangle limits
constexpr std::uint64_t kMaxTreeNodes = (1u << 15) - 1;  // 14 levels below the root
constexpr std::uint64_t kMaxTreeTriangles = 8'000'000;
constexpr double kMaxCoordinate = 1e3;  // m, as the mesh reader

// Finite and within 1000 m on every axis (false for NaN).
bool finite_within(const Vec3& v) {
  return std::abs(v.x()) <= kMaxCoordinate && std::abs(v.y()) <= kMaxCoordinate &&
         std::abs(v.z()) <= kMaxCoordinate;
}

std::filesystem::path default_dir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
    return std::filesystem::path(x) / "armkit" / "setup";
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::filesystem::path(home) / ".cache" / "armkit" / "setup";
  return {};
}

}  // namespace

ByteHasher::ByteHasher(std::uint64_t seed, std::size_t total)
    : lane_{seed ^ kP1, seed ^ kP2}, total_(total) {}

void ByteHasher::update(const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  if (pending_ > 0) {
    // Bytes complete the block a previous call began.
    const std::size_t k = std::min(n, 32 - pending_);
    std::memcpy(block_ + pending_, p, k);
    pending_ += k;
    p += k;
    n -= k;
    if (pending_ < 32) return;
    rounds(block_);
    pending_ = 0;
  }
  // The lanes stay in registers over the whole blocks (the same steps as `rounds`).
  std::uint64_t l0 = lane_[0], l1 = lane_[1];
  for (; n >= 32; p += 32, n -= 32) {
    std::uint64_t w[4];
    std::memcpy(w, p, 32);
    l0 = fold_of(w[0] ^ kP1, w[1] ^ l0);
    l1 = fold_of(w[2] ^ kP3, w[3] ^ l1);
  }
  lane_[0] = l0;
  lane_[1] = l1;
  if (n > 0) std::memcpy(block_, p, n);
  pending_ = n;
}

void ByteHasher::rounds(const unsigned char* p) {
  std::uint64_t w[4];
  std::memcpy(w, p, 32);
  lane_[0] = fold_of(w[0] ^ kP1, w[1] ^ lane_[0]);
  lane_[1] = fold_of(w[2] ^ kP3, w[3] ^ lane_[1]);
}

std::uint64_t ByteHasher::finish() const {
  std::uint64_t h = avalanche(lane_[0]) ^ std::rotl(avalanche(lane_[1]), 29);
  for (std::size_t i = 0; i < pending_; ++i) h = round_of(h, block_[i]);
  return avalanche(h ^ total_);
}

std::uint64_t hash_bytes(const void* data, std::size_t n, std::uint64_t seed) {
  ByteHasher h(seed, n);
  h.update(data, n);
  return h.finish();
}

std::uint64_t mesh_key(std::uint64_t content, const Vec3& scale) {
  std::string k = "armkit-setup-mesh";
  put(k, kSetupCacheFormat);
  put(k, content);
  for (int i = 0; i < 3; ++i) put(k, scale[i]);
  return hash_bytes(k.data(), k.size(), 1);
}

std::uint64_t tree_key(std::uint64_t content, const Vec3& scale, double leaf_radius) {
  std::string k = "armkit-setup-tree";
  put(k, kSetupCacheFormat);
  put(k, content);
  for (int i = 0; i < 3; ++i) put(k, scale[i]);
  put(k, leaf_radius);
  return hash_bytes(k.data(), k.size(), 2);
}

std::uint64_t obb_key(std::uint64_t content, const Vec3& scale) {
  std::string k = "armkit-setup-obb";
  put(k, kSetupCacheFormat);
  put(k, content);
  for (int i = 0; i < 3; ++i) put(k, scale[i]);
  k += FCL_VERSION;
  return hash_bytes(k.data(), k.size(), 3);
}

// ---------------------------------------------------------------------------------------------
// Content.

std::string encode_mesh(const TriangleMesh& mesh) {
  std::string out;
  put(out, static_cast<std::uint64_t>(mesh.vertices.size()));
  put(out, static_cast<std::uint64_t>(mesh.triangles.size()));
  out.append(reinterpret_cast<const char*>(mesh.vertices.data()), mesh.vertices.size() * 24);
  out.append(reinterpret_cast<const char*>(mesh.triangles.data()), mesh.triangles.size() * 12);
  return out;
}

bool decode_mesh(std::string_view payload, TriangleMesh& out) {
  static_assert(sizeof(Vec3) == 24 && sizeof(std::array<int, 3>) == 12);
  Reader r{payload};
  const auto nv = r.get<std::uint64_t>(), nt = r.get<std::uint64_t>();
  if (!r.ok || nv > kMaxMeshItems || nt > kMaxMeshItems || nt == 0) return false;
  const char* v = r.span(nv, 24);
  const char* t = r.span(nt, 12);
  if (!r.ok || r.at != payload.size()) return false;
  out.vertices.resize(nv);
  out.triangles.resize(nt);
  std::memcpy(static_cast<void*>(out.vertices.data()), v, nv * 24);
  std::memcpy(out.triangles.data(), t, nt * 12);
  for (const Vec3& p : out.vertices)
    if (!finite_within(p)) return false;
  const int n = static_cast<int>(nv);
  for (const auto& tri : out.triangles)
    for (int i : tri)
      if (i < 0 || i >= n) return false;
  return true;
}

namespace {

// The seed of a tree's triangle checksum (the file's header checksum, seeded by the key, covers
// it).
constexpr std::uint64_t kTriangleSeed = 4;
constexpr std::size_t kTreeTable = 32;  // the counts, the triangles' checksum, a zero

}  // namespace

std::string encode_tree(const SphereTree& tree) {
  std::string out;
  put(out, static_cast<std::uint64_t>(tree.nodes.size()));
  put(out, static_cast<std::uint64_t>(tree.triangles.size()));
  put(out, hash_bytes(tree.triangles.data(), tree.triangles.size() * 72, kTriangleSeed));
  put(out, std::uint64_t{0});
  for (const auto& n : tree.nodes) {
    for (int i = 0; i < 3; ++i) put(out, n.s.c[i]);
    put(out, n.s.r);
    for (const std::int32_t x : {n.left, n.right, n.first, n.count}) put(out, x);
  }
  out.append(reinterpret_cast<const char*>(tree.triangles.data()), tree.triangles.size() * 72);
  return out;
}

namespace {

// A node in memory is its 48 bytes in a file (the centre, the radius, left, right, first,
// count; no padding): nodes are read straight into place.
static_assert(sizeof(Sphere) == 32 && sizeof(SphereTree::Node) == 48);

// Whether `nodes` make a tree whose leaves' ranges follow each other and cover `nt` triangles,
// with finite spheres within reach.
bool nodes_valid(const std::vector<SphereTree::Node>& nodes, std::uint64_t nt) {
  const int count = static_cast<int>(nodes.size());
  int next_first = 0;  // the leaves' ranges follow each other in node order
  for (int id = 0; id < count; ++id) {
    const auto& n = nodes[static_cast<std::size_t>(id)];
    // Within 1000 m (false for NaN and infinities too).
    if (!(std::abs(n.s.c.x()) <= kMaxCoordinate && std::abs(n.s.c.y()) <= kMaxCoordinate &&
          std::abs(n.s.c.z()) <= kMaxCoordinate && n.s.r >= 0.0 && n.s.r <= 4 * kMaxCoordinate))
      return false;
    if (n.left >= 0) {
      // Children come after their parent, the left one first: no cycle, every index in range.
      if (n.left <= id || n.right <= n.left || n.right >= count || n.first != 0 || n.count != 0)
        return false;
      continue;
    }
    if (n.right != -1 || n.left != -1 || n.first != next_first || n.count < 0 ||
        static_cast<std::uint64_t>(n.first) + static_cast<std::uint64_t>(n.count) > nt)
      return false;
    next_first += n.count;
  }
  return static_cast<std::uint64_t>(next_first) == nt;
}

// Whether every leaf's sphere holds its triangles (the property every "no leaf touches" proof
// uses): within a finite sphere, so finite and within 5000 m. Squared: the builder's margin (1e-9
// relative and absolute) is far above the rounding of either form. The nodes are checked by
// `nodes_valid` first.
bool leaves_hold_triangles(const SphereTree& tree) {
  for (const auto& n : tree.nodes) {
    if (n.left >= 0) continue;
    if (static_cast<std::uint64_t>(n.first) + static_cast<std::uint64_t>(n.count) >
        tree.triangles.size())
      return false;
    const double r2 = n.s.r * n.s.r;
    for (int t = n.first; t < n.first + n.count; ++t)
      for (const Vec3& p : tree.triangles[static_cast<std::size_t>(t)])
        if (!((p - n.s.c).squaredNorm() <= r2)) return false;
  }
  return true;
}

// The counts of a tree's content and the checksum of its triangles, checked against the
// content's size and the limits.
struct TreeCounts {
  std::uint64_t nodes = 0, triangles = 0, triangle_checksum = 0, zero = 0;
  [[nodiscard]] bool fit(std::uint64_t content_bytes) const {
    return nodes > 0 && nodes <= kMaxTreeNodes && triangles <= kMaxTreeTriangles && zero == 0 &&
           content_bytes == kTreeTable + nodes * 48 + triangles * 72;
  }
};
static_assert(sizeof(TreeCounts) == kTreeTable);

// How many bytes from the start of a payload of `kind` its header's checksum covers: a tree's
// counts and nodes, anything else whole.
std::size_t checked_bytes(SetupCacheStore::Kind kind, std::string_view payload) {
  if (kind != SetupCacheStore::Kind::kTree || payload.size() < kTreeTable) return payload.size();
  TreeCounts c;
  std::memcpy(&c, payload.data(), sizeof c);
  if (c.nodes > kMaxTreeNodes) return payload.size();
  return std::min<std::size_t>(payload.size(), kTreeTable + c.nodes * 48);
}

}  // namespace

bool decode_tree(std::string_view payload, SphereTree& out) {
  static_assert(sizeof(std::array<Vec3, 3>) == 72);
  Reader r{payload};
  const auto c = r.get<TreeCounts>();
  if (!r.ok || !c.fit(payload.size())) return false;
  const char* nodes = r.span(c.nodes, 48);
  const char* tris = r.span(c.triangles, 72);
  if (!r.ok || r.at != payload.size() ||
      hash_bytes(tris, c.triangles * 72, kTriangleSeed) != c.triangle_checksum)
    return false;
  out.triangles.resize(c.triangles);
  std::memcpy(static_cast<void*>(out.triangles.data()), tris, c.triangles * 72);
  out.nodes.resize(c.nodes);
  std::memcpy(static_cast<void*>(out.nodes.data()), nodes, c.nodes * 48);
  return nodes_valid(out.nodes, c.triangles) && leaves_hold_triangles(out);
}

// ---------------------------------------------------------------------------------------------
// Files.

SetupCacheStore::SetupCacheStore(SetupCacheOptions options)
    : options_(std::move(options)), dir_(options_.dir.empty() ? default_dir() : options_.dir) {}

SetupCacheStats SetupCacheStore::stats() const {
  return {enabled(), hits_.load(), misses_.load(), rejected_.load(), written_.load()};
}

std::filesystem::path SetupCacheStore::file_of(Kind kind, std::uint64_t key) const {
  // The name is the hash alone: no text of a robot or mesh file goes into the path.
  char name[40];
  std::snprintf(name, sizeof name, "%016llx.%s", static_cast<unsigned long long>(key),
                kind == Kind::kMesh   ? "mesh"
                : kind == Kind::kTree ? "tree"
                                      : "obb");
  return dir_ / name;
}

int SetupCacheStore::open_checked(Kind kind, std::uint64_t key, std::uint64_t& bytes,
                                  std::uint64_t& checksum) {
  if (!enabled()) return -1;
  const auto file = file_of(kind, key);
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return -1;
  // Read, not mapped: a file cut by someone else while it is mapped would end this process.
  struct stat st {};
  Header h;
  const bool ok = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) &&
                  static_cast<std::uint64_t>(st.st_size) >= sizeof h &&
                  static_cast<std::uint64_t>(st.st_size) <= options_.max_bytes &&
                  ::pread(fd, &h, sizeof h, 0) == static_cast<ssize_t>(sizeof h) &&
                  std::memcmp(h.magic, Header{}.magic, sizeof h.magic) == 0 &&
                  h.format == kSetupCacheFormat && h.kind == static_cast<std::uint32_t>(kind) &&
                  h.key == key && h.bytes == static_cast<std::uint64_t>(st.st_size) - sizeof h;
  if (!ok) {
    ::close(fd);
    ++rejected_;
    return -1;
  }
  bytes = h.bytes;
  checksum = h.checksum;
  return fd;
}

namespace {

// Asks for the 2 MiB pages of the memory a big tree's triangles are about to fill (the whole
// pages inside it): with 4 kB pages, faulting in the 10^8 bytes of a robot's trees is most of a
// warm set-up's time. Only advice: the kernel may keep small pages.
void prefer_huge_pages(void* data, std::size_t bytes) {
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto at = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t first = (at + kHuge - 1) & ~(kHuge - 1), end = (at + bytes) & ~(kHuge - 1);
  if (end > first)
    (void)::madvise(reinterpret_cast<void*>(first), end - first, MADV_HUGEPAGE);  // NOLINT
}

// Reads exactly `n` bytes at `at` (then moved past them) into `dst`, hashed into `h` (when given).
bool pull(int fd, void* dst, std::size_t n, std::uint64_t& at, ByteHasher* h) {
  auto* p = static_cast<char*>(dst);
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = ::pread(fd, p + got, n - got, static_cast<off_t>(at + got));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    got += static_cast<std::size_t>(r);
  }
  if (h) h->update(dst, n);
  at += n;
  return true;
}

}  // namespace

std::optional<SetupCacheStore::Content> SetupCacheStore::read(Kind kind, std::uint64_t key) {
  std::uint64_t bytes = 0, checksum = 0;
  const int fd = open_checked(kind, key, bytes, checksum);
  if (fd < 0) return std::nullopt;
  Content content;
  content.size = static_cast<std::size_t>(bytes);
  content.data.reset(new char[content.size]);  // uninitialised: the read fills it
  ByteHasher h(key, content.size);
  std::uint64_t at = sizeof(Header);
  const bool ok = pull(fd, content.data.get(), content.size, at, &h) && h.finish() == checksum;
  if (ok) ::futimens(fd, nullptr);  // recently used: trimmed last
  ::close(fd);
  if (!ok) {
    ++rejected_;
    return std::nullopt;
  }
  return content;
}

std::optional<SetupCacheStore::TreeFile> SetupCacheStore::tree_nodes_from(int fd, std::uint64_t key,
                                                                          std::uint64_t bytes,
                                                                          std::uint64_t checksum,
                                                                          SphereTree& out) {
  TreeCounts c;
  std::uint64_t at = sizeof(Header);
  if (bytes < sizeof c || !pull(fd, &c, sizeof c, at, nullptr) || !c.fit(bytes))
    return std::nullopt;
  ByteHasher h(key, kTreeTable + c.nodes * 48);
  h.update(&c, sizeof c);
  out.nodes.resize(c.nodes);
  if (!pull(fd, static_cast<void*>(out.nodes.data()), c.nodes * 48, at, &h) ||
      h.finish() != checksum || !nodes_valid(out.nodes, c.triangles))
    return std::nullopt;
  return TreeFile{key, checksum, c.nodes, c.triangles, c.triangle_checksum};
}

bool SetupCacheStore::tree_triangles_from(int fd, const TreeFile& at, SphereTree& out) {
  // The triangles come in parts through a buffer small enough to stay in the processor's cache:
  // the checksum reads each part there, and the tree's vector is written once (a `resize` would
  // zero it first, a pass over 10^7 bytes for a big mesh).
  constexpr std::uint64_t kPart = 1024;  // 72 kB: from the heap, not a mapping of its own
  const std::unique_ptr<std::array<Vec3, 3>[]> part(new std::array<Vec3, 3>[kPart]);
  const std::uint64_t nt = at.triangles;
  std::uint64_t offset = sizeof(Header) + kTreeTable + at.nodes * 48;
  ByteHasher h(kTriangleSeed, nt * 72);
  out.triangles.clear();
  out.triangles.reserve(nt);
  prefer_huge_pages(out.triangles.data(), nt * 72);
  bool ok = true;
  for (std::uint64_t done = 0; ok && done < nt; done += kPart) {
    const std::uint64_t k = std::min(kPart, nt - done);
    ok = pull(fd, static_cast<void*>(part.get()), k * 72, offset, &h);
    if (ok) out.triangles.insert(out.triangles.end(), part.get(), part.get() + k);
  }
  ok = ok && h.finish() == at.triangle_checksum && leaves_hold_triangles(out);
  if (!ok) std::vector<std::array<Vec3, 3>>().swap(out.triangles);
  return ok;
}

std::optional<SetupCacheStore::TreeFile> SetupCacheStore::read_tree_nodes(std::uint64_t key,
                                                                          SphereTree& out) {
  std::uint64_t bytes = 0, checksum = 0;
  const int fd = open_checked(Kind::kTree, key, bytes, checksum);
  if (fd < 0) return std::nullopt;
  out.triangles.clear();
  auto found = tree_nodes_from(fd, key, bytes, checksum, out);
  if (found) ::futimens(fd, nullptr);  // recently used: trimmed last
  ::close(fd);
  if (!found) ++rejected_;
  return found;
}

bool SetupCacheStore::read_tree_triangles(const TreeFile& at, SphereTree& out) {
  std::uint64_t bytes = 0, checksum = 0;
  const int fd = open_checked(Kind::kTree, at.key, bytes, checksum);
  if (fd < 0) {
    // Gone (trimmed) since the nodes were read: built again by the caller.
    std::vector<std::array<Vec3, 3>>().swap(out.triangles);
    return false;
  }
  // Another file than the nodes' (rewritten meanwhile) is not read into them.
  const bool ok = checksum == at.header_checksum &&
                  bytes == kTreeTable + at.nodes * 48 + at.triangles * 72 &&
                  tree_triangles_from(fd, at, out);
  ::close(fd);
  if (!ok) {
    std::vector<std::array<Vec3, 3>>().swap(out.triangles);
    ++rejected_;
  }
  return ok;
}

bool SetupCacheStore::read_tree(std::uint64_t key, SphereTree& out) {
  std::uint64_t bytes = 0, checksum = 0;
  const int fd = open_checked(Kind::kTree, key, bytes, checksum);
  if (fd < 0) return false;
  const auto found = tree_nodes_from(fd, key, bytes, checksum, out);
  const bool ok = found && tree_triangles_from(fd, *found, out);
  if (ok) ::futimens(fd, nullptr);  // recently used: trimmed last
  ::close(fd);
  if (!ok) ++rejected_;
  return ok;
}

void SetupCacheStore::write(Kind kind, std::uint64_t key, const std::string& payload) {
  if (!enabled() || payload.size() + sizeof(Header) > options_.max_bytes) return;
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  const auto file = file_of(kind, key);
  const auto tmp = detail::temporary_beside(file);
  Header h;
  h.kind = static_cast<std::uint32_t>(kind);
  h.key = key;
  h.bytes = payload.size();
  h.checksum = hash_bytes(payload.data(), checked_bytes(kind, payload), key);
  // No fsync: a file the disk lost half of fails validation and is rebuilt, and the set-up
  // must not wait for the disk.
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return;
  bool ok = std::fwrite(&h, sizeof h, 1, f) == 1 &&
            std::fwrite(payload.data(), 1, payload.size(), f) == payload.size();
  ok = std::fclose(f) == 0 && ok;
  if (ok) {
    std::filesystem::rename(tmp, file, ec);
    ok = !ec;
  }
  if (!ok) {
    std::filesystem::remove(tmp, ec);
    return;
  }
  ++written_;
  trim();
}

void SetupCacheStore::trim() {
  struct Entry {
    std::filesystem::file_time_type used;
    std::uint64_t bytes;
    std::filesystem::path path;
  };
  std::vector<Entry> entries;
  std::uint64_t total = 0;
  std::error_code ec;
  const auto now = std::filesystem::file_time_type::clock::now();
  for (auto it = std::filesystem::directory_iterator(dir_, ec);
       !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
    const auto& p = it->path();
    const std::string ext = p.extension().string(), stem = p.stem().string();
    std::error_code e2;
    const auto used = std::filesystem::last_write_time(p, e2);
    const auto bytes = std::filesystem::file_size(p, e2);
    if (e2) continue;
    // A temporary a killed writer left behind an hour ago is removed.
    if (stem.find(".tmp.") != std::string::npos && now - used > std::chrono::hours(1)) {
      std::filesystem::remove(p, e2);
      continue;
    }
    if ((ext != ".mesh" && ext != ".tree" && ext != ".obb") || stem.size() != 16) continue;
    entries.push_back({used, bytes, p});
    total += bytes;
  }
  if (total <= options_.max_bytes) return;
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.used < b.used; });
  for (const auto& e : entries) {
    if (total <= options_.max_bytes) break;
    std::filesystem::remove(e.path, ec);
    total -= e.bytes;
  }
}

}  // namespace armkit::collision_detail

// ---------------------------------------------------------------------------------------------
// OBB hierarchies.

namespace armkit::collision_detail {

namespace {

// The volumes FCL fitted, in the order it asked for them, and each one's number of triangles.
struct ObbFits {
  std::vector<fcl::OBBd> boxes;
  std::vector<std::int32_t> counts;
};

constexpr std::size_t kObbBytes = 4 + 15 * 8;  // a count, the axes, the centre, the extents

std::string encode_obbs(const ObbFits& fits) {
  std::string out;
  put(out, static_cast<std::uint64_t>(fits.boxes.size()));
  for (std::size_t i = 0; i < fits.boxes.size(); ++i) {
    const fcl::OBBd& b = fits.boxes[i];
    put(out, fits.counts[i]);
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) put(out, b.axis(r, c));
    for (int r = 0; r < 3; ++r) put(out, b.To[r]);
    for (int r = 0; r < 3; ++r) put(out, b.extent[r]);
  }
  return out;
}

// False for what FCL never fits: counts below 1 or beyond the reader's limit, values not finite
// or beyond 1000 m, axes not orthonormal (1e-9), negative extents.
bool decode_obbs(std::string_view payload, ObbFits& out) {
  Reader r{payload};
  const auto n = r.get<std::uint64_t>();
  if (!r.ok || n == 0 || n > 2 * kMaxMeshItems || (payload.size() - 8) != n * kObbBytes)
    return false;
  out.boxes.resize(n);
  out.counts.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    fcl::OBBd& b = out.boxes[i];
    out.counts[i] = r.get<std::int32_t>();
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) b.axis(k, c) = r.get<double>();
    for (int k = 0; k < 3; ++k) b.To[k] = r.get<double>();
    for (int k = 0; k < 3; ++k) b.extent[k] = r.get<double>();
    if (out.counts[i] < 1 || static_cast<std::uint64_t>(out.counts[i]) > kMaxMeshItems ||
        !b.axis.allFinite() || !finite_within(b.To) || !b.extent.allFinite() ||
        !(b.extent.minCoeff() >= 0.0 && b.extent.maxCoeff() <= 4 * kMaxCoordinate) ||
        !((b.axis.transpose() * b.axis - Mat3::Identity()).cwiseAbs().maxCoeff() <= 1e-9))
      return false;
  }
  return r.ok && r.at == payload.size();
}

// FCL's own fitter, but a recorded volume is given back while the build asks for the volumes in
// the recorded order and each holds its triangles; every volume given is recorded.
class ReplayingObbFitter final : public fcl::detail::BVFitter<fcl::OBBd> {
 public:
  using Base = fcl::detail::BVFitter<fcl::OBBd>;
  using Base::set;
  explicit ReplayingObbFitter(const ObbFits* replay) : replay_(replay) {}

  void set(fcl::Vector3d* points, fcl::Triangle* faces, fcl::BVHModelType model) override {
    vertices_ = points;
    triangles_ = faces;
    Base::set(points, faces, model);
  }

  fcl::OBBd fit(unsigned int* primitives, int count) override {
    if (replay_ && next_ < replay_->boxes.size() && replay_->counts[next_] == count &&
        holds(replay_->boxes[next_], primitives, count)) {
      ++next_;
      return replay_->boxes[next_ - 1];
    }
    if (replay_ && !stopped_) {
      // From here on FCL fits: the volumes so far are kept for the file written after.
      stopped_ = true;
      fits_.boxes.assign(replay_->boxes.begin(),
                         replay_->boxes.begin() + static_cast<std::ptrdiff_t>(next_));
      fits_.counts.assign(replay_->counts.begin(),
                          replay_->counts.begin() + static_cast<std::ptrdiff_t>(next_));
      replay_ = nullptr;
    }
    const fcl::OBBd box = Base::fit(primitives, count);
    fits_.boxes.push_back(box);
    fits_.counts.push_back(count);
    return box;
  }

  /// Whether every volume came from the file, and the file held no more.
  [[nodiscard]] bool replayed_all() const {
    return replay_ && !stopped_ && next_ == replay_->boxes.size();
  }
  /// The volumes of this build as far as it went with the file's (for writing it again).
  [[nodiscard]] ObbFits record() const {
    if (!replay_) return fits_;
    const auto n = static_cast<std::ptrdiff_t>(next_);
    return {{replay_->boxes.begin(), replay_->boxes.begin() + n},
            {replay_->counts.begin(), replay_->counts.begin() + n}};
  }

 private:
  bool holds(const fcl::OBBd& box, const unsigned int* primitives, int count) const {
    Vec3 slack;
    for (int k = 0; k < 3; ++k) slack[k] = box.extent[k] * (1.0 + 1e-9) + 1e-12;
    for (int i = 0; i < count; ++i) {
      const fcl::Triangle& t = triangles_[primitives[i]];
      for (int v = 0; v < 3; ++v) {
        const Vec3 d = box.axis.transpose() * (vertices_[t[v]] - box.To);
        if (!(d.cwiseAbs().array() <= slack.array()).all()) return false;
      }
    }
    return true;
  }

  const ObbFits* replay_;
  std::size_t next_ = 0;
  bool stopped_ = false;
  ObbFits fits_;
  const fcl::Vector3d* vertices_ = nullptr;
  const fcl::Triangle* triangles_ = nullptr;
};

}  // namespace

std::shared_ptr<fcl::CollisionGeometryd> build_obb_hierarchy(const TriangleMesh& mesh,
                                                             SetupCacheStore* disk,
                                                             std::optional<std::uint64_t> key) {
  const bool cached = disk && disk->enabled() && key;
  ObbFits recorded;
  bool have = false;
  if (cached) {
    if (auto payload = disk->read(SetupCacheStore::Kind::kObb, *key)) {
      have = decode_obbs(payload->bytes(), recorded);
      if (!have) disk->count_rejected();
    }
  }
  auto fitter = std::make_shared<ReplayingObbFitter>(have ? &recorded : nullptr);
  auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBd>>();
  bvh->bv_fitter = fitter;
  fill_bvh(*bvh, mesh);
  if (cached) {
    if (fitter->replayed_all()) {
      disk->count_hit();
    } else {
      if (have) disk->count_rejected();  // read and valid, but not this build's volumes
      disk->count_miss();
      const ObbFits fits = fitter->record();
      if (!fits.boxes.empty()) disk->write(SetupCacheStore::Kind::kObb, *key, encode_obbs(fits));
    }
  }
  // No pointer to the recorded volumes stays behind them.
  bvh->bv_fitter = std::make_shared<fcl::detail::BVFitter<fcl::OBBd>>();
  return bvh;
}

}  // namespace armkit::collision_detail
