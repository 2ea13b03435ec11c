#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <unordered_map>

#include "view_detail.hpp"

namespace armkit::view_detail {

std::string base64(const void* data, std::size_t size) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < size; i += 3) {
    const unsigned v = (unsigned{p[i]} << 16) | (unsigned{p[i + 1]} << 8) | p[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < size) {
    unsigned v = unsigned{p[i]} << 16;
    if (i + 1 < size) v |= unsigned{p[i + 1]} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < size ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string pack_f32(const std::vector<float>& values) {
  static_assert(sizeof(float) == 4 && std::numeric_limits<float>::is_iec559);
  return base64(values.data(), values.size() * sizeof(float));
}

namespace {

// The mesh clustered on a grid of `cell` (m) from `lo`.
Mesh cluster(const Mesh& mesh, const Vec3& lo, double cell) {
  std::unordered_map<std::uint64_t, int> index;
  std::vector<int> remap(mesh.vertices.size());
  std::vector<Vec3> sum;
  std::vector<int> count;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Vec3 g = ((mesh.vertices[v] - lo) / cell).array().floor();
    const std::uint64_t key = (static_cast<std::uint64_t>(g.x()) << 42) ^
                              (static_cast<std::uint64_t>(g.y()) << 21) ^
                              static_cast<std::uint64_t>(g.z());
    auto [it, added] = index.emplace(key, static_cast<int>(sum.size()));
    if (added) {
      sum.push_back(Vec3::Zero());
      count.push_back(0);
    }
    remap[v] = it->second;
    sum[static_cast<std::size_t>(it->second)] += mesh.vertices[v];
    ++count[static_cast<std::size_t>(it->second)];
  }
  Mesh out;
  out.vertices.resize(sum.size());
  for (std::size_t c = 0; c < sum.size(); ++c) out.vertices[c] = sum[c] / count[c];
  for (const auto& t : mesh.triangles) {
    const std::array<int, 3> r{remap[static_cast<std::size_t>(t[0])],
                               remap[static_cast<std::size_t>(t[1])],
                               remap[static_cast<std::size_t>(t[2])]};
    if (r[0] != r[1] && r[1] != r[2] && r[0] != r[2]) out.triangles.push_back(r);
  }
  return out;
}

}  // namespace

Mesh decimate(const Mesh& mesh, int max_triangles) {
  if (mesh.triangles.size() <= static_cast<std::size_t>(std::max(max_triangles, 1))) return mesh;
  Vec3 lo = mesh.vertices.front(), hi = lo;
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double extent = std::max((hi - lo).maxCoeff(), 1e-9);
  // Halve the cell until the mesh no longer fits, then bisect between the last two cells.
  double coarse = extent / 8, fine = coarse;
  Mesh best = cluster(mesh, lo, coarse);
  while (best.triangles.size() <= static_cast<std::size_t>(max_triangles) && fine > extent * 1e-4) {
    fine *= 0.5;
    Mesh m = cluster(mesh, lo, fine);
    if (m.triangles.size() > static_cast<std::size_t>(max_triangles)) break;
    best = std::move(m);
    coarse = fine;
  }
  for (int i = 0; i < 8; ++i) {
    const double mid = 0.5 * (coarse + fine);
    Mesh m = cluster(mesh, lo, mid);
    if (m.triangles.size() > static_cast<std::size_t>(max_triangles)) {
      fine = mid;
    } else {
      best = std::move(m);
      coarse = mid;
    }
  }
  return best;
}

nlohmann::json pack_mesh(const Mesh& mesh) {
  Vec3 lo = mesh.vertices.front(), hi = lo;
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const Vec3 step = ((hi - lo) / 65535.0).cwiseMax(Vec3::Constant(1e-12));
  std::vector<std::uint16_t> q;
  q.reserve(3 * mesh.vertices.size());
  for (const auto& v : mesh.vertices)
    for (int a = 0; a < 3; ++a)
      q.push_back(static_cast<std::uint16_t>(
          std::lround(std::clamp((v[a] - lo[a]) / step[a], 0.0, 65535.0))));
  const bool wide = mesh.vertices.size() > 65535;
  std::string idx;
  if (wide) {
    std::vector<std::uint32_t> i32;
    for (const auto& t : mesh.triangles)
      for (int c : t) i32.push_back(static_cast<std::uint32_t>(c));
    idx = base64(i32.data(), i32.size() * 4);
  } else {
    std::vector<std::uint16_t> i16;
    for (const auto& t : mesh.triangles)
      for (int c : t) i16.push_back(static_cast<std::uint16_t>(c));
    idx = base64(i16.data(), i16.size() * 2);
  }
  auto f = [](double x) { return static_cast<double>(static_cast<float>(x)); };
  return {{"min", {f(lo.x()), f(lo.y()), f(lo.z())}},
          {"step", {step.x(), step.y(), step.z()}},
          {"vertices", mesh.vertices.size()},
          {"triangles", mesh.triangles.size()},
          {"position_u16", base64(q.data(), q.size() * 2)},
          {wide ? "index_u32" : "index_u16", idx}};
}

}  // namespace armkit::view_detail
