// The DH-table reader (docs/dh-format.md) on arbitrary text.
#include "armkit/model/load.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  armkit::LoadOptions options;
  options.require_meshes = false;
  armkit::fuzz::run_reader([&] {
    (void)armkit::load_dh_yaml_string(armkit::fuzz::as_text(data, size), "fuzz.dh.yaml", {},
                                      options);
  });
  return 0;
}
