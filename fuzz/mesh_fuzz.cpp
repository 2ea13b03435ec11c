// The collision layer's mesh loader (assimp, then armkit's checks) on an arbitrary file, named
// by what its first bytes look like (Collada, PLY, OBJ, else STL), as the loader tells formats
// apart by extension first.
#include <cstring>

#include "fuzz_support.hpp"
#include "mesh_data.hpp"

namespace {

const char* name_for(const std::uint8_t* data, std::size_t size) {
  const auto starts = [&](const char* p) {
    return size >= std::strlen(p) && std::memcmp(data, p, std::strlen(p)) == 0;
  };
  if (starts("<")) return "mesh.dae";
  if (starts("ply")) return "mesh.ply";
  if (starts("v ") || starts("#") || starts("o ")) return "mesh.obj";
  return "mesh.stl";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = armkit::fuzz::write_input(data, size, name_for(data, size));
  armkit::fuzz::run_reader([&] {
    armkit::collision_detail::GeometryCache cache;
    (void)cache.mesh(armkit::Geometry::mesh(file.string()));
  });
  return 0;
}
