#pragma once
/// @file
/// The device's clock on the host's time line. The firmware stamps each STATE with its own
/// millisecond counter; the host knows only when the frame arrived. The arrival lags the reading
/// by the transmission plus whatever the firmware and the operating system added, never less than
/// the fastest frame's. So the offset host − device is taken as the smallest seen over a recent
/// window (the lower envelope, as in NTP's minimum-delay filter): a reading's host time is its
/// device time plus that offset. It is never later than the true one by more than the fastest
/// frame's delay, and a device that stalls (an emulator falling behind) shows as older readings,
/// not as a new offset.

#include <cstddef>
#include <deque>

namespace armkit {

class DeviceClock {
 public:
  /// `window_s`: how long an arrival counts towards the offset (s); a longer window rides out
  /// longer stalls, a shorter one follows the crystals' drift sooner. Must be > 0.
  explicit DeviceClock(double window_s = 2.0);

  /// A frame stamped `device_s` (device clock) arrived at `host_s` (host clock). A device time
  /// that goes backwards (the device restarted) starts the estimate afresh. Non-finite times are
  /// ignored.
  void observe(double device_s, double host_s);
  /// Whether an arrival has been observed since construction or reset().
  bool valid() const { return !window_.empty(); }
  /// Host − device offset (s); 0 before the first arrival.
  double offset() const { return window_.empty() ? 0.0 : window_.front().offset; }
  /// When, on the host's clock, the device stamped `device_s` (s).
  double host_time(double device_s) const { return device_s + offset(); }
  /// Forgets every arrival.
  void reset();

 private:
  struct Arrival {
    double host_s;
    double offset;
  };
  double window_s_;
  double last_device_s_ = 0.0;
  std::deque<Arrival> window_;  // offsets increasing from the front, arrivals in time order
};

}  // namespace armkit
