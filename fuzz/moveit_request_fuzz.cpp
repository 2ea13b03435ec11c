// The MoveIt motion-plan-request reader on arbitrary text.
#include "armkit/planning/moveit_request.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  armkit::fuzz::run_reader([&] {
    (void)armkit::load_motion_plan_request_string(armkit::fuzz::as_text(data, size),
                                                  "fuzz.request.yaml");
  });
  return 0;
}
