#include "armkit/drivers/device_clock.hpp"

#include <cmath>
#include <string>

#include "armkit/core/error.hpp"

namespace armkit {

DeviceClock::DeviceClock(double window_s) : window_s_(window_s) {
  if (!(std::isfinite(window_s) && window_s > 0.0))
    throw InvalidArgument("DeviceClock: window_s must be finite and > 0 (s), found " +
                          std::to_string(window_s));
}

void DeviceClock::observe(double device_s, double host_s) {
  if (!std::isfinite(device_s) || !std::isfinite(host_s)) return;
  if (!window_.empty() && device_s < last_device_s_) window_.clear();
  last_device_s_ = device_s;
  const double offset = host_s - device_s;
  // A monotonic queue: an arrival with a smaller offset makes every earlier, larger one
  // irrelevant for as long as it stays in the window, and it stays longer than they would.
  while (!window_.empty() && window_.back().offset >= offset) window_.pop_back();
  window_.push_back({host_s, offset});
  while (window_.front().host_s < host_s - window_s_) window_.pop_front();
}

void DeviceClock::reset() {
  window_.clear();
  last_device_s_ = 0.0;
}

}  // namespace armkit
