// Mesh loading under broken files (issue 30): the reader runs in a child process with bounded
// memory and time, so an assertion or a crash inside assimp, or a file that makes it allocate
// without bound, is an error naming the file and the place that names it, never the end of
// this process.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "armkit/core/error.hpp"
#include "armkit/model/robot_model.hpp"
#include "mesh_data.hpp"

namespace armkit {
namespace {

const std::string kDir = std::string(ARMKIT_TEST_SOURCE_DIR) + "/tests/data/mesh/";

Geometry mesh_named_at(const std::string& file) {
  Geometry g = Geometry::mesh(kDir + file);
  g.mesh_source = "robot.urdf:7";
  return g;
}

// The message of the FileError that reading `file` throws ("" when it reads).
std::string read_error(const std::string& file) {
  collision_detail::GeometryCache cache;
  try {
    cache.mesh(mesh_named_at(file));
  } catch (const FileError& e) {
    return e.what();
  }
  return "";
}

TEST(MeshLoading, ReadsAColladaCube) {
  collision_detail::GeometryCache cache;
  const auto& m = cache.mesh(Geometry::mesh(kDir + "cube.dae"));
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_EQ(m.vertices.size(), 8u);
  for (const auto& v : m.vertices)
    EXPECT_NEAR(v.cwiseAbs().maxCoeff(), 0.05, 1e-7);  // assimp reads floats
}

// A Z-up Collada file keeps its own axes: assimp's turn to Y-up (in the root node) is not applied,
// as the URDF's origins assume the file's axes.
TEST(MeshLoading, AZUpColladaFileKeepsItsAxes) {
  collision_detail::GeometryCache cache;
  const auto& m = cache.mesh(Geometry::mesh(kDir + "tall_box_z_up.dae"));
  ASSERT_EQ(m.vertices.size(), 8u);
  for (const auto& v : m.vertices) {
    EXPECT_NEAR(std::abs(v.x()), 0.05, 1e-7);
    EXPECT_NEAR(std::abs(v.y()), 0.05, 1e-7);
    EXPECT_NEAR(std::abs(v.z()), 0.2, 1e-7);
  }
}

TEST(MeshLoading, AnAssertionInAssimpIsAnError) {
  const std::string e = read_error("dup_line.dae");
  EXPECT_NE(e.find("robot.urdf:7: "), std::string::npos) << e;
  EXPECT_NE(e.find("dup_line.dae: cannot read mesh: the mesh reader (assimp) crashed"),
            std::string::npos)
      << e;
}

TEST(MeshLoading, NonFiniteAndFarVerticesAreErrors) {
  EXPECT_NE(read_error("nan_vertex.dae").find("vertex 0 is (nan, nan, nan): not finite"),
            std::string::npos);
  EXPECT_NE(read_error("far_vertex.dae").find("(-0.05, -0.05, -5000) m: beyond 1000 m"),
            std::string::npos);
}

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ARMKIT_TEST_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define ARMKIT_TEST_ASAN 1
#endif

TEST(MeshLoading, AFileThatAllocatesWithoutBoundStopsUnderOneGigabyte) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string e = read_error("memory_bomb.dae");
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
#ifdef ARMKIT_TEST_ASAN
  // Under AddressSanitizer the reader's address-space limit stops the sanitizer's own runtime
  // first, so the reader ends without an answer: still a refusal that names the file.
  EXPECT_NE(e.find("memory_bomb.dae: cannot read mesh: "), std::string::npos) << e;
#else
  EXPECT_NE(e.find("memory_bomb.dae: cannot read mesh: reading it needs more than"),
            std::string::npos)
      << e;
#endif
  EXPECT_LT(s, 20.0);
  rusage children{};
  ASSERT_EQ(getrusage(RUSAGE_CHILDREN, &children), 0);
  EXPECT_LT(children.ru_maxrss, 1L << 20) << "KB";  // the largest reader stayed under 1 GB
  rusage self{};
  ASSERT_EQ(getrusage(RUSAGE_SELF, &self), 0);
  EXPECT_LT(self.ru_maxrss, 1L << 20) << "KB";
}

TEST(MeshLoading, AMeshAfterOneThatExhaustedTheReadersMemoryIsRead) {
  // The reader ends after a mesh that exhausted its memory; the next mesh gets a new one.
  read_error("memory_bomb.dae");
  collision_detail::GeometryCache cache;
  EXPECT_EQ(cache.mesh(mesh_named_at("cube.dae")).triangles.size(), 12u);
}

TEST(MeshLoading, ScalesOutsideTheirRangeAreErrors) {
  for (double s : {1e300, 1e-9}) {
    Geometry g = mesh_named_at("cube.dae");
    g.mesh_scale = Vec3(s, 1.0, 1.0);
    collision_detail::GeometryCache cache;
    try {
      cache.mesh(g);
      ADD_FAILURE() << "scale " << s << " accepted";
    } catch (const FileError& e) {
      EXPECT_NE(std::string(e.what()).find("robot.urdf:7: "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("is not in [1e-06, 1000]"), std::string::npos);
    }
  }
}

TEST(MeshLoading, ThreadsReadMeshesAtOnce) {
  // One reader process per mesh, started from several threads of one process.
  std::vector<std::thread> threads;
  std::vector<size_t> triangles(4, 0);
  for (size_t i = 0; i < triangles.size(); ++i)
    threads.emplace_back([&, i] {
      collision_detail::GeometryCache cache;
      triangles[i] = cache.mesh(Geometry::mesh(kDir + "cube.dae")).triangles.size();
    });
  for (auto& t : threads) t.join();
  for (size_t n : triangles) EXPECT_EQ(n, 12u);
}

}  // namespace
}  // namespace armkit
