// The trajectory JSON reader on arbitrary text. A trajectory it accepts must write back and read
// again to the same text (trajectory_io.hpp: files read back exactly).
#include "armkit/trajectory/trajectory_io.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  armkit::fuzz::run_reader([&] {
    const armkit::TrajectoryFile f =
        armkit::trajectory_from_json(armkit::fuzz::as_text(data, size), "fuzz.json");
    const std::string text = armkit::to_trajectory_json(f.trajectory, f.limits);
    const armkit::TrajectoryFile g = armkit::trajectory_from_json(text, "fuzz.json");
    if (armkit::to_trajectory_json(g.trajectory, g.limits) != text) __builtin_trap();
  });
  return 0;
}
