// The set-up cache on disk (issue 28): meshes and sphere trees read back exactly as they were
// built; damaged, cut or forged files rebuilt and rewritten, never trusted; the folder bounded.
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBB.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "armkit/collision/acm.hpp"
#include "armkit/collision/collision_model.hpp"
#include "armkit/collision/collision_scene.hpp"
#include "armkit/core/error.hpp"
#include "collision_test_support.hpp"
#include "mesh_data.hpp"
#include "scene_data.hpp"
#include "setup_cache.hpp"

namespace armkit {
namespace {

namespace fs = std::filesystem;
using collision_detail::GeometryCache;
using collision_detail::SphereTree;
using collision_detail::TriangleMesh;

SetupCacheOptions in_folder(const fs::path& dir) {
  SetupCacheOptions o;
  o.dir = dir;
  return o;
}

// A fresh folder of this test's.
fs::path fresh(const std::string& name) {
  const auto dir = test::temp_dir(name);
  fs::remove_all(dir);
  return dir;
}

// The cube mesh, scaled into a long link (its triangles are split into many leaves).
Geometry cube_link(const fs::path& file) {
  return test::mesh(file, Vec3(3.0, 0.4, 0.4));
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  if (fs::exists(dir))
    for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// The tree of g, built by a cache on dir (which writes its files there).
SphereTree tree_written_to(const fs::path& dir, const Geometry& g) {
  GeometryCache first(in_folder(dir));
  return first.sphere_tree(g, collision_detail::kLeafRadius);
}

// Sets the byte of f at offset `at` (counted from the end when negative) to c.
void put_byte(const fs::path& f, std::streamoff at, char c) {
  std::fstream io(f, std::ios::in | std::ios::out | std::ios::binary);
  io.seekp(at < 0 ? static_cast<std::streamoff>(fs::file_size(f)) + at : at);
  io.put(c);
}

// Bit-for-bit the same tree.
void expect_same(const SphereTree& a, const SphereTree& b) {
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    const auto &x = a.nodes[i], &y = b.nodes[i];
    EXPECT_TRUE(x.s.c == y.s.c && x.s.r == y.s.r && x.left == y.left && x.right == y.right &&
                x.first == y.first && x.count == y.count)
        << "node " << i;
  }
  EXPECT_EQ(std::memcmp(static_cast<const void*>(a.triangles.data()),
                        static_cast<const void*>(b.triangles.data()), a.triangles.size() * 72),
            0);
}

TEST(SetupCache, SecondCacheReadsTheSameMeshAndTreeFromDisk) {
  const auto dir = fresh("setup_cache_hit");
  const Geometry g = cube_link(test::cube_stl());
  SphereTree built;
  TriangleMesh mesh;
  {
    GeometryCache plain;  // no disk cache
    built = plain.sphere_tree(g, collision_detail::kLeafRadius);
    mesh = plain.mesh(g);
    EXPECT_FALSE(plain.disk_stats().enabled);
  }
  ASSERT_GT(built.nodes.size(), 100u);
  {
    GeometryCache first(in_folder(dir));
    expect_same(first.sphere_tree(g, collision_detail::kLeafRadius), built);
    const auto st = first.disk_stats();
    EXPECT_TRUE(st.enabled);
    EXPECT_EQ(st.hits, 0);
    EXPECT_EQ(st.misses, 2);  // the mesh and its tree
    EXPECT_EQ(st.written, 2);
  }
  const auto files = files_in(dir);
  ASSERT_EQ(files.size(), 2u);
  for (const auto& f : files) EXPECT_EQ(f.stem().string().size(), 16u) << f;  // a hash alone
  GeometryCache second(in_folder(dir));
  expect_same(second.sphere_tree(g, collision_detail::kLeafRadius), built);
  EXPECT_EQ(second.mesh(g).vertices, mesh.vertices);
  EXPECT_EQ(second.mesh(g).triangles, mesh.triangles);
  const auto st = second.disk_stats();
  EXPECT_EQ(st.hits, 2);
  EXPECT_EQ(st.misses, 0);
  EXPECT_EQ(st.written, 0);
  fs::remove_all(dir);
}

// Every way a file can be damaged (cut short, a byte changed, emptied, another format's header):
// the item is built again, the same as before, and the file rewritten so the next run hits.
TEST(SetupCache, DamagedOrCutFilesAreRebuiltAndRewritten) {
  const auto dir = fresh("setup_cache_damaged");
  const Geometry g = cube_link(test::cube_stl());
  const SphereTree built = tree_written_to(dir, g);
  const std::vector<std::function<void(const fs::path&)>> damage = {
      [](const fs::path& f) { fs::resize_file(f, fs::file_size(f) / 2); },
      [](const fs::path& f) { put_byte(f, -5, '\x7f'); },
      [](const fs::path& f) { fs::resize_file(f, 0); },
      [](const fs::path& f) { put_byte(f, 8, '\x63'); },  // the format
      [](const fs::path& f) { fs::resize_file(f, fs::file_size(f) + 24); },
  };
  for (size_t d = 0; d < damage.size(); ++d) {
    for (const auto& f : files_in(dir)) damage[d](f);
    GeometryCache again(in_folder(dir));
    expect_same(again.sphere_tree(g, collision_detail::kLeafRadius), built);
    const auto st = again.disk_stats();
    EXPECT_EQ(st.rejected, 2) << "damage " << d;
    EXPECT_EQ(st.misses, 2) << "damage " << d;
    EXPECT_EQ(st.written, 2) << "damage " << d;
    GeometryCache next(in_folder(dir));
    expect_same(next.sphere_tree(g, collision_detail::kLeafRadius), built);
    EXPECT_EQ(next.disk_stats().hits, 2) << "damage " << d;
  }
  fs::remove_all(dir);
}

// Content with a correct checksum is still checked: what the reader could never have sent, or a
// tree whose leaves do not hold their triangles, is refused.
TEST(SetupCache, DecodersRefuseContentTheBuildersNeverMake) {
  GeometryCache plain;
  const Geometry g = cube_link(test::cube_stl());
  const SphereTree& tree = plain.sphere_tree(g, collision_detail::kLeafRadius);
  const TriangleMesh& mesh = plain.mesh(g);
  TriangleMesh m;
  SphereTree t;
  ASSERT_TRUE(collision_detail::decode_mesh(collision_detail::encode_mesh(mesh), m));
  ASSERT_TRUE(collision_detail::decode_tree(collision_detail::encode_tree(tree), t));
  expect_same(t, tree);

  auto bad_mesh = [&](const std::function<void(TriangleMesh&)>& change) {
    TriangleMesh copy = mesh;
    change(copy);
    return !collision_detail::decode_mesh(collision_detail::encode_mesh(copy), m);
  };
  EXPECT_TRUE(bad_mesh([](TriangleMesh& x) { x.triangles[3][1] = 1000; }));
  EXPECT_TRUE(bad_mesh([](TriangleMesh& x) { x.triangles[0][0] = -1; }));
  EXPECT_TRUE(bad_mesh([](TriangleMesh& x) { x.vertices[2].x() = std::nan(""); }));
  EXPECT_TRUE(bad_mesh([](TriangleMesh& x) { x.vertices[2].z() = 2e3; }));
  EXPECT_TRUE(bad_mesh([](TriangleMesh& x) { x.triangles.clear(); }));
  std::string cut = collision_detail::encode_mesh(mesh);
  cut.pop_back();
  EXPECT_FALSE(collision_detail::decode_mesh(cut, m));

  auto bad_tree = [&](const std::function<void(SphereTree&)>& change) {
    SphereTree copy = tree;
    change(copy);
    return !collision_detail::decode_tree(collision_detail::encode_tree(copy), t);
  };
  auto first_leaf = [](const SphereTree& x) {
    size_t i = 0;
    while (x.nodes[i].left >= 0) ++i;
    return i;
  };
  EXPECT_TRUE(bad_tree([&](SphereTree& x) { x.nodes[first_leaf(x)].s.r *= 0.5; }));
  EXPECT_TRUE(bad_tree([&](SphereTree& x) { x.nodes[first_leaf(x)].count += 1; }));
  EXPECT_TRUE(bad_tree([&](SphereTree& x) { x.nodes[first_leaf(x)].first = -4; }));
  EXPECT_TRUE(bad_tree([](SphereTree& x) { x.nodes[0].left = 0; }));  // a cycle
  EXPECT_TRUE(bad_tree([](SphereTree& x) { x.nodes[0].right = 1 << 20; }));
  EXPECT_TRUE(bad_tree([](SphereTree& x) { x.nodes[0].s.c.y() = std::nan(""); }));
  EXPECT_TRUE(bad_tree([](SphereTree& x) { x.triangles.pop_back(); }));
  EXPECT_TRUE(bad_tree([](SphereTree& x) { x.triangles[0][1].x() = 1e308; }));
}

// The checksum of a file read in parts is the checksum of the whole.
TEST(SetupCache, HashInPartsIsTheHashOfTheWhole) {
  std::string bytes(1000, '\0');
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 7 + 3);
  for (const size_t n : {0u, 5u, 31u, 32u, 33u, 64u, 1000u})
    for (const size_t cut : {0u, 1u, 16u, 31u, 32u, 40u}) {
      if (cut > n) continue;
      collision_detail::ByteHasher h(9, n);
      h.update(bytes.data(), cut);
      h.update(bytes.data() + cut, (n - cut) / 2);
      h.update(bytes.data() + cut + (n - cut) / 2, n - cut - (n - cut) / 2);
      EXPECT_EQ(h.finish(), collision_detail::hash_bytes(bytes.data(), n, 9)) << n << " " << cut;
    }
  EXPECT_NE(collision_detail::hash_bytes(bytes.data(), 64, 9),
            collision_detail::hash_bytes(bytes.data(), 64, 10));
  EXPECT_NE(collision_detail::hash_bytes(bytes.data(), 64, 9),
            collision_detail::hash_bytes(bytes.data(), 63, 9));
}

// A forged file (right header and checksum, a leaf sphere shrunk) is refused and rebuilt.
TEST(SetupCache, AForgedFileWithARightChecksumIsRebuilt) {
  const auto dir = fresh("setup_cache_forged");
  const Geometry g = cube_link(test::cube_stl());
  const SphereTree built = tree_written_to(dir, g);
  SphereTree forged = built;
  size_t leaf = 0;
  while (forged.nodes[leaf].left >= 0) ++leaf;
  forged.nodes[leaf].s.r *= 0.25;
  fs::path tree_file;
  for (const auto& f : files_in(dir))
    if (f.extension() == ".tree") tree_file = f;
  ASSERT_FALSE(tree_file.empty());
  const std::uint64_t key = std::stoull(tree_file.stem().string(), nullptr, 16);
  collision_detail::SetupCacheStore store(in_folder(dir));
  store.write(collision_detail::SetupCacheStore::Kind::kTree, key,
              collision_detail::encode_tree(forged));
  GeometryCache again(in_folder(dir));
  expect_same(again.sphere_tree(g, collision_detail::kLeafRadius), built);
  EXPECT_EQ(again.disk_stats().rejected, 1);
  fs::remove_all(dir);
}

// The tree file of a folder holding one mesh's cache files.
fs::path tree_file_in(const fs::path& dir) {
  for (const auto& f : files_in(dir))
    if (f.extension() == ".tree") return f;
  return {};
}

// A scene's tree from the set-up cache has its nodes at once and its triangles on their first
// use, the same as the built tree's; the eager tree of the same cache reads them too.
TEST(SetupCache, SceneTreesReadTheirTrianglesOnFirstUse) {
  const auto dir = fresh("setup_cache_deferred");
  const Geometry g = cube_link(test::cube_stl());
  SphereTree built;
  {
    GeometryCache first(in_folder(dir));
    const auto fresh_tree = first.scene_tree(g, collision_detail::kLeafRadius);
    ASSERT_NE(fresh_tree.triangles, nullptr);
    EXPECT_TRUE(fresh_tree.triangles->loaded());  // built: held from the start
    built = first.sphere_tree(g, collision_detail::kLeafRadius);
  }
  GeometryCache second(in_folder(dir));
  const auto st = second.scene_tree(g, collision_detail::kLeafRadius);
  ASSERT_NE(st.triangles, nullptr);
  EXPECT_FALSE(st.triangles->loaded());
  EXPECT_TRUE(st.tree->triangles.empty());
  ASSERT_EQ(st.triangles->size(), built.triangles.size());
  EXPECT_EQ(second.disk_stats().hits, 2);
  const auto& t0 = (*st.triangles)[0];
  EXPECT_TRUE(st.triangles->loaded());
  EXPECT_EQ(t0[1], built.triangles[0][1]);
  expect_same(second.sphere_tree(g, collision_detail::kLeafRadius), built);
  EXPECT_EQ(second.disk_stats().rejected, 0);
  // A primitive has no triangles.
  EXPECT_EQ(
      second.scene_tree(test::box(Vec3(0.1, 0.2, 0.3)), collision_detail::kLeafRadius).triangles,
      nullptr);
  fs::remove_all(dir);
}

// A tree file damaged, cut or removed after its nodes were read: the first use of its triangles
// builds the tree again (the same nodes, so the scene goes on) and rewrites the file.
TEST(SetupCache, TrianglesDamagedAfterTheNodesWereReadAreRebuilt) {
  const auto dir = fresh("setup_cache_deferred_damaged");
  const Geometry g = cube_link(test::cube_stl());
  const SphereTree built = tree_written_to(dir, g);
  const std::vector<std::function<void(const fs::path&)>> damage = {
      [](const fs::path& f) { put_byte(f, -5, '\x7f'); },
      [](const fs::path& f) { fs::resize_file(f, fs::file_size(f) - 72); },
      [](const fs::path& f) { fs::remove(f); },
  };
  for (size_t d = 0; d < damage.size(); ++d) {
    GeometryCache again(in_folder(dir));
    const auto st = again.scene_tree(g, collision_detail::kLeafRadius);
    ASSERT_FALSE(st.triangles->loaded()) << "damage " << d;
    const auto file = tree_file_in(dir);
    ASSERT_FALSE(file.empty());
    damage[d](file);
    ASSERT_EQ(st.triangles->size(), built.triangles.size());
    for (size_t i = 0; i < built.triangles.size(); ++i)
      ASSERT_EQ((*st.triangles)[i], built.triangles[i]) << "damage " << d << " triangle " << i;
    EXPECT_EQ(again.disk_stats().rejected, d < 2 ? 1 : 0) << "damage " << d;
    EXPECT_EQ(again.disk_stats().written, 1) << "damage " << d;
    GeometryCache next(in_folder(dir));
    expect_same(next.sphere_tree(g, collision_detail::kLeafRadius), built);
    EXPECT_EQ(next.disk_stats().hits, 2) << "damage " << d;
  }
  fs::remove_all(dir);
}

// A forged tree file (right checksums, a leaf sphere that does not hold its triangles) passes
// the nodes' checks: the first use of its triangles finds it, throws (every use, since the
// scene's nodes are the forged ones) and rewrites the file, which the next cache reads.
TEST(SetupCache, AForgedTreeFoundOnFirstUseThrowsAndIsRewritten) {
  const auto dir = fresh("setup_cache_deferred_forged");
  const Geometry g = cube_link(test::cube_stl());
  const SphereTree built = tree_written_to(dir, g);
  SphereTree forged = built;
  size_t leaf = 0;
  while (forged.nodes[leaf].left >= 0) ++leaf;
  forged.nodes[leaf].s.r *= 0.25;
  const auto file = tree_file_in(dir);
  ASSERT_FALSE(file.empty());
  const std::uint64_t key = std::stoull(file.stem().string(), nullptr, 16);
  collision_detail::SetupCacheStore store(in_folder(dir));
  store.write(collision_detail::SetupCacheStore::Kind::kTree, key,
              collision_detail::encode_tree(forged));
  {
    GeometryCache again(in_folder(dir));
    const auto st = again.scene_tree(g, collision_detail::kLeafRadius);
    EXPECT_EQ(st.tree->nodes[leaf].s.r, forged.nodes[leaf].s.r);
    EXPECT_THROW((void)st.triangles->data(), FileError);
    EXPECT_THROW((void)st.triangles->data(), FileError);
    EXPECT_FALSE(st.triangles->loaded());
    EXPECT_EQ(again.disk_stats().rejected, 1);
    EXPECT_EQ(again.disk_stats().written, 1);
  }
  GeometryCache next(in_folder(dir));
  expect_same(next.sphere_tree(g, collision_detail::kLeafRadius), built);
  EXPECT_EQ(next.disk_stats().hits, 2);
  fs::remove_all(dir);
}

// A mesh file changed in place, to the same size, is a new key: never the old tree.
TEST(SetupCache, AMeshChangedInPlaceIsBuiltAgain) {
  const auto dir = fresh("setup_cache_changed");
  const auto file = dir.parent_path() / ("changed_cube_" + std::to_string(::getpid()) + ".stl");
  fs::copy_file(test::cube_stl(), file, fs::copy_options::overwrite_existing);
  const Geometry g = cube_link(file);
  const std::string text = [&] {
    std::ifstream in(file);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  {
    GeometryCache first(in_folder(dir));
    (void)first.sphere_tree(g, collision_detail::kLeafRadius);
  }
  std::string moved = text;
  const auto at = moved.find("vertex 0.05");
  ASSERT_NE(at, std::string::npos);
  moved.replace(at, 11, "vertex 0.04");  // the same length
  {
    std::ofstream out(file);
    out << moved;
  }
  GeometryCache again(in_folder(dir));
  SphereTree fresh_tree;
  {
    GeometryCache plain;
    fresh_tree = plain.sphere_tree(g, collision_detail::kLeafRadius);
  }
  expect_same(again.sphere_tree(g, collision_detail::kLeafRadius), fresh_tree);
  EXPECT_EQ(again.disk_stats().hits, 0);
  EXPECT_EQ(files_in(dir).size(), 4u);
  fs::remove(file);
  fs::remove_all(dir);
}

TEST(SetupCache, OffReadsAndWritesNothing) {
  const auto dir = fresh("setup_cache_off");
  SetupCacheOptions o = in_folder(dir);
  o.enabled = false;
  GeometryCache cache(o);
  (void)cache.sphere_tree(cube_link(test::cube_stl()), collision_detail::kLeafRadius);
  EXPECT_FALSE(cache.disk_stats().enabled);
  EXPECT_EQ(cache.disk_stats().misses, 0);
  EXPECT_FALSE(fs::exists(dir));
  ::setenv("ARMKIT_SETUP_CACHE", "off", 1);
  EXPECT_FALSE(SetupCacheOptions::from_environment().enabled);
  ::setenv("ARMKIT_SETUP_CACHE", "on", 1);
  EXPECT_TRUE(SetupCacheOptions::from_environment().enabled);
  ::unsetenv("ARMKIT_SETUP_CACHE");
  EXPECT_TRUE(SetupCacheOptions::from_environment().enabled);
}

// The folder stays within its bound: the least recently used files go first.
TEST(SetupCache, TheFolderIsBoundedLeastRecentlyUsedFirst) {
  const auto dir = fresh("setup_cache_bound");
  SetupCacheOptions o = in_folder(dir);
  o.max_bytes = 2500;
  collision_detail::SetupCacheStore store(o);
  using Kind = collision_detail::SetupCacheStore::Kind;
  const std::string payload(900, 'x');
  store.write(Kind::kMesh, 1, payload);
  store.write(Kind::kMesh, 2, payload);
  // Key 1 used more recently than key 2.
  const auto now = fs::file_time_type::clock::now();
  fs::last_write_time(dir / "0000000000000002.mesh", now - std::chrono::minutes(2));
  fs::last_write_time(dir / "0000000000000001.mesh", now - std::chrono::minutes(1));
  store.write(Kind::kMesh, 3, payload);
  store.write(Kind::kMesh, 4, std::string(5000, 'y'));  // over the bound alone: not written
  const auto files = files_in(dir);
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0].filename(), "0000000000000001.mesh");
  EXPECT_EQ(files[1].filename(), "0000000000000003.mesh");
  ASSERT_TRUE(store.read(Kind::kMesh, 1).has_value());
  EXPECT_EQ(store.read(Kind::kMesh, 1)->bytes(), payload);
  EXPECT_FALSE(store.read(Kind::kMesh, 2).has_value());
  fs::remove_all(dir);
}

// A scene of `model` before a wall, its meshes through a MeshCache on `dir`.
std::pair<std::shared_ptr<CollisionScene>, std::shared_ptr<MeshCache>> wall_scene(
    const RobotModelPtr& model, const fs::path& dir) {
  auto meshes = std::make_shared<MeshCache>(in_folder(dir));
  auto scene = std::make_shared<CollisionScene>(std::make_shared<const CollisionModel>(
      model, test::structural_acm(*model), CollisionOptions{}, meshes));
  scene->add_object(test::object("wall", Vec3(0.45, 0.2, 0.0), {test::box(Vec3(0.05, 0.3, 0.2))}));
  return {scene, meshes};
}

// Two models of one robot through a MeshCache on a folder: the second reads everything from it
// and checks the same.
TEST(SetupCache, ModelsFromTheCacheCheckTheSame) {
  const auto dir = fresh("setup_cache_models");
  const auto model = test::planar_arm(3, 0.3, 0.0, /*mesh_last_link=*/true);
  const auto [a, ma] = wall_scene(model, dir);
  const auto [b, mb] = wall_scene(model, dir);
  EXPECT_GT(ma->disk_stats().misses, 0);
  EXPECT_EQ(mb->disk_stats().misses, 0);
  EXPECT_GT(mb->disk_stats().hits, 0);
  CollisionContext ca(*a), cb(*b);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  int hits = 0;
  for (int i = 0; i < 300; ++i) {
    const VecX q = (VecX(3) << u(rng), u(rng), u(rng)).finished();
    const bool x = a->in_collision(ca, q);
    EXPECT_EQ(x, b->in_collision(cb, q)) << q.transpose();
    hits += x ? 1 : 0;
  }
  EXPECT_GT(hits, 0);
  EXPECT_LT(hits, 300);
  fs::remove_all(dir);
}

// Set-up builds no FCL hierarchy of a mesh: the first query that needs FCL builds it (both kinds
// once for every scene of the model), and what the queries answer is what a model whose
// hierarchies were all built first answers.
TEST(SetupCache, MeshHierarchiesAreBuiltOnFirstUse) {
  const auto dir = fresh("setup_cache_lazy");
  const auto model = test::planar_arm(3, 0.3, 0.0, /*mesh_last_link=*/true);
  const auto [lazy, lazy_meshes] = wall_scene(model, dir);
  EXPECT_EQ(lazy_meshes->impl().bvh_counts(), std::make_pair(2, 0));
  const auto [eager, eager_meshes] = wall_scene(model, dir);
  CollisionContext cl(*lazy), ce(*eager);
  const VecX q0 = VecX::Zero(3);
  (void)eager->scene_clearance(ce, q0);  // builds both hierarchies
  EXPECT_EQ(eager_meshes->impl().bvh_counts(), std::make_pair(2, 2));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 200; ++i) {
    const VecX q = (VecX(3) << u(rng), u(rng), u(rng)).finished();
    EXPECT_EQ(lazy->in_collision(cl, q), eager->in_collision(ce, q)) << q.transpose();
    EXPECT_EQ(lazy->scene_clearance(cl, q), eager->scene_clearance(ce, q)) << q.transpose();
  }
  EXPECT_EQ(lazy_meshes->impl().bvh_counts(), std::make_pair(2, 2));
  fs::remove_all(dir);
}

// The ACM's cache key holds the mesh files' content: a mesh changed to the same size is a new
// model (it was keyed by the file's size before).
TEST(SetupCache, AcmKeyFollowsTheMeshContent) {
  const auto dir = fresh("setup_cache_acm");
  const auto file = dir.parent_path() / ("acm_cube_" + std::to_string(::getpid()) + ".stl");
  fs::copy_file(test::cube_stl(), file, fs::copy_options::overwrite_existing);
  RobotModelBuilder builder("one_mesh");
  Link base;
  base.name = "base";
  base.collisions.push_back(test::mesh(file));
  builder.add_link(base);
  const auto robot = builder.build();
  AcmComputeOptions o;
  o.samples = 5;
  o.cache_dir = dir;
  (void)compute_acm(robot, o);
  EXPECT_EQ(files_in(dir).size(), 1u);
  std::string text;
  {
    std::ifstream in(file);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  text.replace(text.find("vertex 0.05"), 11, "vertex 0.04");
  {
    std::ofstream out(file);
    out << text;
  }
  (void)compute_acm(robot, o);
  EXPECT_EQ(files_in(dir).size(), 2u);
  fs::remove(file);
  fs::remove_all(dir);
}

// The ACM's cache file as compute_acm writes it is read line by line; a file edited into another
// form, or naming a link the robot lacks, goes to the YAML reader, and one that reader refuses is
// sampled again: every form gives what the YAML reader gives, or the sampled matrix.
TEST(SetupCache, AcmFileReadLineByLineAsTheYamlReaderReadsIt) {
  const auto dir = fresh("setup_cache_acm_lines");
  const auto model = test::planar_arm(3);
  AcmComputeOptions o;
  o.samples = 200;
  o.cache_dir = dir;
  const auto sampled = compute_acm(model, o);
  const auto files = files_in(dir);
  ASSERT_EQ(files.size(), 1u);
  auto same = [&](const AllowedCollisionMatrix& a, const AllowedCollisionMatrix& b) {
    for (int i = 0; i < model->num_links(); ++i)
      for (int k = 0; k < model->num_links(); ++k)
        if (a.reason(i, k) != b.reason(i, k)) return false;
    return true;
  };
  auto with_file = [&](const std::string& text) {
    {
      std::ofstream out(files[0], std::ios::binary | std::ios::trunc);
      out << text;
    }
    return compute_acm(model, o);
  };
  const std::string head = "# armkit allowed-collision matrix\ndisable_collisions:\n";
  // The written form, with a pair changed: read back as written (not sampled).
  const std::string edited = head +
                             "  - {link1: base, link2: link1, reason: Adjacent}\n"
                             "  - {link1: link1, link2: link3, reason: Always}\n# end\n";
  const auto a = with_file(edited);
  EXPECT_EQ(a.reason(model->link_index("link1"), model->link_index("link3")),
            AllowedReason::kAlways);
  EXPECT_EQ(a.num_allowed(), 2);
  EXPECT_TRUE(same(a, AllowedCollisionMatrix::from_yaml(*model, edited, "edited")));
  // Other forms of the same YAML: the YAML reader's result.
  for (const std::string& yaml :
       {head + "  - {link2: link3, link1: link1, reason: Always}\n# end\n",
        head + "  - {link1: \"link1\", link2: link3, reason: Always}\n# end\n",
        head + "  - {link1: link1, link2: link3}\n# end\n",
        head + "  - {link1: link1,  link2: link3, reason: Always}\n# end\n"}) {
    EXPECT_TRUE(same(with_file(yaml), AllowedCollisionMatrix::from_yaml(*model, yaml, "y")))
        << yaml;
  }
  // Damaged: an unknown link, a line cut short, bytes that are no YAML, no pair, no end marker.
  for (const std::string& bad :
       {head + "  - {link1: link1, link2: link9, reason: Always}\n# end\n",
        head + "  - {link1: link1, link2: li\n# end\n", head + "  - {link1: [\x01\n# end\n",
        head + "# end\n", head + "  - {link1: link1, link2: link3, reason: Always}\n"}) {
    EXPECT_TRUE(same(with_file(bad), sampled)) << bad;
    EXPECT_TRUE(same(compute_acm(model, o), sampled)) << bad;  // and rewritten
  }
  fs::remove_all(dir);
}

// A mesh of `n` triangles in code: a strip folded over a sphere of radius 0.1 m.
TriangleMesh folded_strip(int n) {
  TriangleMesh m;
  for (int i = 0; i < n + 2; ++i) {
    const double a = 0.37 * i, b = 0.11 * i + (i % 2) * 0.3;
    m.vertices.emplace_back(0.1 * std::cos(a) * std::cos(b), 0.1 * std::sin(a) * std::cos(b),
                            0.1 * std::sin(b));
  }
  for (int i = 0; i < n; ++i) m.triangles.push_back({i, i + 1, i + 2});
  return m;
}

// Every node of two OBB hierarchies the same, bit for bit.
bool same_obbs(const std::shared_ptr<fcl::CollisionGeometryd>& a,
               const std::shared_ptr<fcl::CollisionGeometryd>& b) {
  const auto& x = dynamic_cast<const fcl::BVHModel<fcl::OBBd>&>(*a);
  const auto& y = dynamic_cast<const fcl::BVHModel<fcl::OBBd>&>(*b);
  if (x.getNumBVs() != y.getNumBVs()) return false;
  for (int i = 0; i < x.getNumBVs(); ++i) {
    const auto &p = x.getBV(i), &q = y.getBV(i);
    if (p.bv.axis != q.bv.axis || p.bv.To != q.bv.To || p.bv.extent != q.bv.extent ||
        p.first_child != q.first_child || p.first_primitive != q.first_primitive ||
        p.num_primitives != q.num_primitives)
      return false;
  }
  return true;
}

// FCL's fitted OBBs are replayed from the set-up cache into the hierarchy FCL builds without it;
// a damaged, cut, forged or other mesh's file is refitted (from the first volume that does not
// hold its triangles) and written again, never trusted.
TEST(SetupCache, ObbVolumesAreReplayedAndBadFilesRefitted) {
  const auto dir = fresh("setup_cache_obb");
  collision_detail::SetupCacheStore store(in_folder(dir));
  const TriangleMesh mesh = folded_strip(300), other = folded_strip(280);
  const std::uint64_t key = collision_detail::obb_key(77, Vec3::Ones());
  const auto reference = collision_detail::build_obb_hierarchy(mesh, nullptr, std::nullopt);
  auto build = [&](const TriangleMesh& m) {
    return collision_detail::build_obb_hierarchy(m, &store, key);
  };
  EXPECT_TRUE(same_obbs(build(mesh), reference));  // fitted, written
  EXPECT_EQ(store.stats().misses, 1);
  ASSERT_EQ(store.stats().written, 1);
  const auto files = files_in(dir);
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0].extension(), ".obb");
  EXPECT_TRUE(same_obbs(build(mesh), reference));  // replayed
  EXPECT_EQ(store.stats().hits, 1);

  auto expect_refitted = [&](const char* what) {
    const auto before = store.stats();
    EXPECT_TRUE(same_obbs(build(mesh), reference)) << what;
    EXPECT_EQ(store.stats().rejected, before.rejected + 1) << what;
    EXPECT_EQ(store.stats().written, before.written + 1) << what;
    EXPECT_TRUE(same_obbs(build(mesh), reference)) << what;  // the rewritten file replays
    EXPECT_EQ(store.stats().hits, before.hits + 1) << what;
  };
  std::string bytes;
  {
    std::ifstream in(files[0], std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  auto write_raw = [&](const std::string& b) {
    std::ofstream out(files[0], std::ios::binary | std::ios::trunc);
    out << b;
  };
  std::string flipped = bytes;
  flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x10);
  write_raw(flipped);
  expect_refitted("a flipped byte");
  write_raw(bytes.substr(0, bytes.size() - 100));
  expect_refitted("a cut file");
  write_raw("");
  expect_refitted("an empty file");
  // Forged: the right checksum, one volume's extent halved (the 11th volume; 40 header bytes, a
  // count of 8, then 124 bytes a volume, its extents last).
  auto content = store.read(collision_detail::SetupCacheStore::Kind::kObb, key);
  ASSERT_TRUE(content);
  std::string forged(content->bytes());
  double extent = 0.0;
  const std::size_t at = 8 + 10 * 124 + 4 + 12 * 8;
  std::memcpy(&extent, forged.data() + at, 8);
  ASSERT_GT(extent, 0.0);
  extent *= 0.5;
  std::memcpy(forged.data() + at, &extent, 8);
  store.write(collision_detail::SetupCacheStore::Kind::kObb, key, forged);
  expect_refitted("a forged volume");
  // The file of another mesh under the same key: this mesh's own hierarchy.
  EXPECT_TRUE(
      same_obbs(build(other), collision_detail::build_obb_hierarchy(other, nullptr, std::nullopt)));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace armkit
