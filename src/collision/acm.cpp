#include "armkit/collision/acm.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string_view>

#include "armkit/collision/collision_scene.hpp"
#include "armkit/core/enum_names.hpp"
#include "armkit/core/error.hpp"
#include "armkit/core/random.hpp"
#include "file.hpp"
#include "mesh_data.hpp"
#include "scene_data.hpp"
#include "setup_cache.hpp"
#include "yaml.hpp"

namespace armkit {

namespace {
constexpr EnumName<AllowedReason> kReasonNames[] = {
    {AllowedReason::kNone, "None"},   {AllowedReason::kAdjacent, "Adjacent"},
    {AllowedReason::kNever, "Never"}, {AllowedReason::kAlways, "Always"},
    {AllowedReason::kRigid, "Rigid"}, {AllowedReason::kUser, "User"}};

const char* reason_name(AllowedReason r) {
  return enum_name(kReasonNames, r, "User");
}
// The reason named; any other name, and "None" too (a listed pair is allowed), reads as User.
AllowedReason reason_from(const std::string& s) {
  const auto r = enum_from_name(kReasonNames, s);
  return r && *r != AllowedReason::kNone ? *r : AllowedReason::kUser;
}

// A link name as a YAML flow scalar: as it is when it has only letters, digits and "_-./" (every
// usual name), else double-quoted, so that a name such as "[weird]" reads back as that name.
std::string yaml_scalar(const std::string& name) {
  const bool plain = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ||
           c == '/';
  });
  if (plain) return name;
  std::string q = "\"";
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      q += '\\';
      q += c;
    } else if (u < 0x20 || u == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", u);
      q += hex;
    } else {
      q += c;
    }
  }
  return q + "\"";
}

// Links rigidly joined (fixed joints only between them) and links joined by one movable joint
// (fixed joints looked through on both sides).
void mark_structural(const RobotModel& model, AllowedCollisionMatrix& acm) {
  const int n = model.num_links();
  std::vector<int> body(static_cast<size_t>(n));
  for (int l = 0; l < n; ++l) body[static_cast<size_t>(l)] = model.rigid_root(l);
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const int ra = body[static_cast<size_t>(a)], rb = body[static_cast<size_t>(b)];
      if (ra == rb) {
        acm.set(a, b, AllowedReason::kRigid);
        continue;
      }
      // Adjacent bodies: the reference link of one is the child of a joint on the other.
      auto parent_body = [&](int ref) {
        const int pj = model.link(ref).parent_joint;
        return pj < 0 ? -1 : body[static_cast<size_t>(model.joint(pj).parent_link)];
      };
      if (parent_body(ra) == rb || parent_body(rb) == ra) acm.set(a, b, AllowedReason::kAdjacent);
    }
}
}  // namespace

AllowedCollisionMatrix::AllowedCollisionMatrix(const RobotModel& model)
    : n_(model.num_links()), m_(static_cast<size_t>(n_ * n_), AllowedReason::kNone) {
  for (const auto& l : model.links()) names_.push_back(l.name);
}

void AllowedCollisionMatrix::set(int a, int b, AllowedReason reason) {
  if (a < 0 || b < 0 || a >= n_ || b >= n_)
    throw InvalidArgument("allowed-collision matrix: link index out of range");
  m_[static_cast<size_t>(a * n_ + b)] = reason;
  m_[static_cast<size_t>(b * n_ + a)] = reason;
}

AllowedReason AllowedCollisionMatrix::reason(int a, int b) const {
  if (a < 0 || b < 0 || a >= n_ || b >= n_) return AllowedReason::kNone;
  return m_[static_cast<size_t>(a * n_ + b)];
}

void AllowedCollisionMatrix::allow_names(const std::string& a, const std::string& b) {
  auto p = std::minmax(a, b);
  const std::pair<std::string, std::string> key{p.first, p.second};
  auto it = std::lower_bound(extra_.begin(), extra_.end(), key);
  if (it == extra_.end() || *it != key) extra_.insert(it, key);
}

void AllowedCollisionMatrix::forbid_names(const std::string& a, const std::string& b) {
  auto p = std::minmax(a, b);
  const std::pair<std::string, std::string> key{p.first, p.second};
  auto it = std::lower_bound(extra_.begin(), extra_.end(), key);
  if (it != extra_.end() && *it == key) extra_.erase(it);
}

bool AllowedCollisionMatrix::names_allowed(const std::string& a, const std::string& b) const {
  auto p = std::minmax(a, b);
  const std::pair<std::string, std::string> key{p.first, p.second};
  return std::binary_search(extra_.begin(), extra_.end(), key);
}

int AllowedCollisionMatrix::num_allowed() const {
  int k = 0;
  for (int a = 0; a < n_; ++a)
    for (int b = a + 1; b < n_; ++b) k += allowed(a, b) ? 1 : 0;
  return k;
}

AllowedCollisionMatrix AllowedCollisionMatrix::from_srdf(const RobotModel& model,
                                                         const Srdf& srdf) {
  AllowedCollisionMatrix acm(model);
  mark_structural(model, acm);
  for (const auto& p : srdf.disabled_collisions) {
    const auto a = model.find_link(p.link1), b = model.find_link(p.link2);
    if (!a || !b)
      throw ParseError(p.where, "disable_collisions names link '" + (a ? p.link2 : p.link1) +
                                    "', which robot '" + model.name() + "' does not have");
    acm.set(*a, *b,
            p.reason == "Adjacent" ? AllowedReason::kAdjacent
            : p.reason == "Never"  ? AllowedReason::kNever
                                   : AllowedReason::kUser);
  }
  return acm;
}

std::string AllowedCollisionMatrix::to_yaml() const {
  std::ostringstream out;
  out << "# armkit allowed-collision matrix\ndisable_collisions:\n";
  for (int a = 0; a < n_; ++a)
    for (int b = a + 1; b < n_; ++b)
      if (allowed(a, b))
        out << "  - {link1: " << yaml_scalar(names_[static_cast<size_t>(a)])
            << ", link2: " << yaml_scalar(names_[static_cast<size_t>(b)])
            << ", reason: " << reason_name(reason(a, b)) << "}\n";
  return out.str();
}

AllowedCollisionMatrix AllowedCollisionMatrix::from_yaml(const RobotModel& model,
                                                         const std::string& text,
                                                         const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ParseError({source_name, e.mark.line + 1, e.mark.column + 1}, "invalid YAML: " + e.msg);
  }
  AllowedCollisionMatrix acm(model);
  const YAML::Node list = root["disable_collisions"];
  if (!list || !list.IsSequence())
    throw ParseError({source_name, 1, 1}, "expected a 'disable_collisions' list");
  for (const auto& e : list) {
    const SourceLocation at{source_name, e.Mark().line + 1, e.Mark().column + 1};
    if (!e.IsMap() || !e["link1"] || !e["link2"])
      throw ParseError(at, "expected {link1, link2, reason}");
    const auto n1 = e["link1"].as<std::string>(), n2 = e["link2"].as<std::string>();
    const auto a = model.find_link(n1), b = model.find_link(n2);
    if (!a || !b)
      throw ParseError(at, "unknown link '" + (a ? n2 : n1) + "' for robot '" + model.name() + "'");
    acm.set(*a, *b, reason_from(e["reason"] ? e["reason"].as<std::string>() : "User"));
  }
  return acm;
}

namespace {

std::uint64_t fnv(std::uint64_t h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  return h;
}
std::uint64_t fnv(std::uint64_t h, const std::string& s) {
  return fnv(h, s.data(), s.size());
}
std::uint64_t fnv(std::uint64_t h, double v) {
  return fnv(h, &v, sizeof v);
}
std::uint64_t fnv(std::uint64_t h, const Pose& X) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) h = fnv(h, X.matrix()(i, j));
  return h;
}

std::uint64_t model_hash(const RobotModel& model, const AcmComputeOptions& o) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  h = fnv(h, std::string("armkit-acm-v3"));
  for (const auto& l : model.links()) {
    h = fnv(h, l.name);
    for (const auto& g : l.collisions) {
      h = fnv(h, static_cast<double>(static_cast<int>(g.type)));
      h = fnv(h, g.X_LG);
      for (int i = 0; i < 3; ++i) h = fnv(fnv(h, g.size[i]), g.mesh_scale[i]);
      h = fnv(h, g.mesh_path);
      // The mesh file's content: a mesh edited in place (even to the same size) is a new model.
      // Hashed once for the set-up cache's keys too (the model's MeshCache keeps it); a file
      // that cannot be read counts as empty.
      if (!g.mesh_path.empty()) {
        const auto content = o.meshes ? o.meshes->impl().content_of(g.mesh_path)
                                      : collision_detail::file_content_hash(g.mesh_path);
        std::error_code ec;
        const auto size = content ? std::filesystem::file_size(g.mesh_path, ec) : 0;
        const std::uint64_t c = content ? *content : collision_detail::hash_bytes(nullptr, 0, 0);
        h = fnv(fnv(h, &c, sizeof c), static_cast<double>(ec ? 0 : size));
      }
    }
  }
  for (const auto& j : model.joints()) {
    h = fnv(fnv(fnv(h, j.name), j.X_PJ), static_cast<double>(static_cast<int>(j.type)));
    for (int i = 0; i < 3; ++i) h = fnv(h, j.axis[i]);
    h = fnv(fnv(h, j.limits.lower), j.limits.upper);
    h = fnv(fnv(h, static_cast<double>(j.parent_link)), static_cast<double>(j.child_link));
  }
  h = fnv(fnv(fnv(h, static_cast<double>(o.samples)), static_cast<double>(o.seed)),
          o.always_fraction);
  return h;
}

// A cache file as `compute_acm` writes it (`to_yaml`, then the end marker), read line by line: a
// tenth of the YAML reader's time. Nothing when a line is not in that form, a name is quoted or
// no link of `model`, or no pair is listed: the YAML reader then decides.
std::optional<AllowedCollisionMatrix> read_cache_lines(const RobotModel& model,
                                                       std::string_view text) {
  constexpr std::string_view kHead = "# armkit allowed-collision matrix\ndisable_collisions:\n",
                             kEnd = "# end\n",
                             kL1 = "  - {link1: ", kL2 = ", link2: ", kR = ", reason: ";
  if (!text.starts_with(kHead) || !text.ends_with(kEnd)) return std::nullopt;
  text = text.substr(kHead.size(), text.size() - kHead.size() - kEnd.size());
  auto field = [&text](std::string_view before, char stop, std::string_view& out) {
    if (!text.starts_with(before)) return false;
    text.remove_prefix(before.size());
    const auto end = text.find(stop);
    if (end == std::string_view::npos || end == 0) return false;
    out = text.substr(0, end);
    text.remove_prefix(end);
    return true;
  };
  auto plain = [](std::string_view n) {
    return std::all_of(n.begin(), n.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ||
             c == '/';
    });
  };
  AllowedCollisionMatrix acm(model);
  int pairs = 0;
  while (!text.empty()) {
    std::string_view n1, n2, why;
    if (!field(kL1, ',', n1) || !field(kL2, ',', n2) || !field(kR, '}', why) ||
        !text.starts_with("}\n") || !plain(n1) || !plain(n2) || !plain(why))
      return std::nullopt;
    text.remove_prefix(2);
    const auto a = model.find_link(std::string(n1)), b = model.find_link(std::string(n2));
    if (!a || !b || *a == *b) return std::nullopt;
    acm.set(*a, *b, reason_from(std::string(why)));
    ++pairs;
  }
  if (pairs == 0) return std::nullopt;
  return acm;
}

std::filesystem::path default_cache_dir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
    return std::filesystem::path(x) / "armkit" / "acm";
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::filesystem::path(home) / ".cache" / "armkit" / "acm";
  return {};
}

}  // namespace

AllowedCollisionMatrix compute_acm(const RobotModelPtr& model, const AcmComputeOptions& options) {
  if (!model) throw InvalidArgument("compute_acm: no model");
  if (options.samples < 1) throw InvalidArgument("compute_acm: samples must be >= 1");
  std::filesystem::path cache_file;
  if (options.use_cache && SetupCacheOptions::from_environment().enabled) {
    const auto dir = options.cache_dir.empty() ? default_cache_dir() : options.cache_dir;
    if (!dir.empty()) {
      char name[64];
      std::snprintf(name, sizeof name, "%016llx.yaml",
                    static_cast<unsigned long long>(model_hash(*model, options)));
      // The name is the hash alone: no text of the model's file (a robot named "../x") goes
      // into the path.
      cache_file = dir / name;
      std::ifstream in(cache_file);
      if (in) {
        std::stringstream ss;
        ss << in.rdbuf();
        const std::string text = ss.str();
        const std::string end = "# end\n";
        if (auto fast = read_cache_lines(*model, text)) return *std::move(fast);
        // Only a complete file (it ends with the marker written last) is used.
        try {
          if (text.size() >= end.size() &&
              text.compare(text.size() - end.size(), end.size(), end) == 0)
            return AllowedCollisionMatrix::from_yaml(*model, text, cache_file.string());
        } catch (const std::exception&) {
          // A damaged cache file (armkit's or the YAML reader's error) is recomputed and
          // rewritten, never an error.
        }
      }
    }
  }

  AllowedCollisionMatrix structural(*model);
  mark_structural(*model, structural);
  CollisionScene scene(std::make_shared<const CollisionModel>(model, structural, CollisionOptions{},
                                                              options.meshes));
  CollisionContext ctx(scene);
  const int n = model->num_links();
  std::vector<int> hits(static_cast<size_t>(n * n), 0);
  SplitMix64 rng{options.seed};
  const VecX lo = model->lower_limits(), hi = model->upper_limits();
  VecX q(model->num_positions());
  for (int s = 0; s < options.samples; ++s) {
    for (int i = 0; i < q.size(); ++i) {
      const double l = std::isfinite(lo[i]) ? lo[i] : -M_PI,
                   h = std::isfinite(hi[i]) ? hi[i] : M_PI;
      q[i] = l + (h - l) * rng.uniform();
    }
    for (const auto& p : scene.colliding_pairs(ctx, q)) {
      const int a = model->link_index(p.first), b = model->link_index(p.second);
      ++hits[static_cast<size_t>(a * n + b)];
      ++hits[static_cast<size_t>(b * n + a)];
    }
  }
  AllowedCollisionMatrix acm = structural;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      if (acm.allowed(a, b)) continue;
      if (model->link(a).collisions.empty() || model->link(b).collisions.empty()) continue;
      const int h = hits[static_cast<size_t>(a * n + b)];
      if (h == 0)
        acm.set(a, b, AllowedReason::kNever);
      else if (h >= options.always_fraction * options.samples)
        acm.set(a, b, AllowedReason::kAlways);
    }
  if (!cache_file.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(cache_file.parent_path(), ec);
    // Written whole through a temporary of this process and thread (a concurrent reader never
    // sees half a file); a cache that cannot be written is no error.
    try {
      detail::write_file(cache_file, acm.to_yaml() + "# end\n");
    } catch (const FileError&) {
    }
  }
  return acm;
}

}  // namespace armkit
