// The waypoint CSV reader of `armkit traj-time` (read_waypoints_csv) on an arbitrary file.
#include "armkit/trajectory/waypoints_csv.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = armkit::fuzz::write_input(data, size, "waypoints.csv");
  armkit::fuzz::run_reader([&] { (void)armkit::read_waypoints_csv(file.string()); });
  return 0;
}
