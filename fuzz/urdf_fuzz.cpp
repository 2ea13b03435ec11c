// The URDF reader on arbitrary text (meshes are resolved but not required).
#include "armkit/model/load.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  armkit::LoadOptions options;
  options.require_meshes = false;
  armkit::fuzz::run_reader([&] {
    (void)armkit::load_urdf_string(armkit::fuzz::as_text(data, size), "fuzz.urdf", {}, options);
  });
  return 0;
}
