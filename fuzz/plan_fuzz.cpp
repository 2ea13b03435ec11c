// The plan reader (plan_from_json, and read_plan_file on the same bytes) on arbitrary text. A plan
// it accepts must write back and read again to the same text (plan_io.hpp).
#include "armkit/plan/plan_io.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  armkit::fuzz::run_reader([&] {
    const armkit::Plan plan = armkit::plan_from_json(armkit::fuzz::as_text(data, size), "fuzz");
    const std::string text = armkit::plan_to_json(plan);
    if (armkit::plan_to_json(armkit::plan_from_json(text, "fuzz")) != text) __builtin_trap();
  });
  const auto file = armkit::fuzz::write_input(data, size, "plan.json");
  armkit::fuzz::run_reader([&] { (void)armkit::read_plan_file(file); });
  return 0;
}
