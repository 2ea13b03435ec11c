// The SRDF reader on arbitrary text.
#include "armkit/model/srdf.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  armkit::fuzz::run_reader(
      [&] { (void)armkit::load_srdf_string(armkit::fuzz::as_text(data, size), "fuzz.srdf"); });
  return 0;
}
