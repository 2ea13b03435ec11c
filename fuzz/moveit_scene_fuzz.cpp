// The MoveIt planning-scene reader on arbitrary text.
#include "armkit/model/moveit_scene.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  armkit::fuzz::run_reader([&] {
    (void)armkit::load_moveit_scene_string(armkit::fuzz::as_text(data, size), "fuzz.scene.yaml");
  });
  return 0;
}
