// The waypoint CSV reader of `armkit traj-time` on an arbitrary file. The reader is private to
// the CLI's trajectory commands, so its source is compiled into this target.
#include "../src/app/traj_cli.cpp"  // NOLINT(bugprone-suspicious-include)
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = armkit::fuzz::write_input(data, size, "waypoints.csv");
  armkit::fuzz::run_reader([&] {
    std::vector<std::string> names;
    (void)armkit::cli::read_waypoints_csv(file.string(), names);
  });
  return 0;
}
