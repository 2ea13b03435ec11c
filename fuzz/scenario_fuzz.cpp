// The scenario reader (scenarios/README.md) on an arbitrary file: it also loads the robot the
// scenario names (a shipped one such as mega6) and the scene's meshes.
#include "armkit/task/scenario.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = armkit::fuzz::write_input(data, size, "scenario.yaml");
  armkit::fuzz::run_reader([&] { (void)armkit::load_scenario(file); });
  return 0;
}
