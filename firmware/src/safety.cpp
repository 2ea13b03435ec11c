#include "safety.hpp"

#include "joint_math.hpp"

namespace armkit {
namespace firmware {
namespace safety {
namespace {

constexpr int32_t kTenRad = 10000000;  // µrad

}  // namespace

proto::Limits default_limits() {
  proto::Limits l;
  l.min = -1570796;
  l.max = 1570796;
  l.vmax = 6000000;
  l.following = 0;  // the controllers' windows (default_following)
  return l;
}

bool limits_valid(const proto::Limits& l) {
  return l.min >= -kTenRad && l.max <= kTenRad && l.min < l.max && l.vmax > 0 &&
         l.vmax <= kVelocityMax && l.following >= 0 && l.following <= kTenRad;
}

proto::Following default_following() {
  proto::Following f;
  f.window[proto::kControlOpenLoop] = 261799;  // 15°
  f.window[proto::kControlPid] = 174533;       // 10°
  f.window[proto::kControlHybrid] = 174533;
  f.warn_only = 1u << proto::kControlOpenLoop;
  return f;
}

bool following_valid(const proto::Following& f) {
  for (uint8_t m = 0; m < 3; ++m)
    if (f.window[m] <= 0 || f.window[m] > kTenRad) return false;
  return f.warn_only < 8;
}

JointLimits make_limits(const proto::Limits& l) {
  JointLimits j;
  j.given = l;
  j.min_q24 = urad_to_q24(l.min);
  j.max_q24 = urad_to_q24(l.max);
  j.velocity_q24 = urad_per_s_to_q24_per_ms(l.vmax);
  j.step_q24 = j.velocity_q24 > 0 ? j.velocity_q24 : 1;
  j.following_q16 = l.following > 0 ? urad_to_q16(l.following) : 0;
  j.low_q16 = urad_to_q16(l.min - kPositionTolerance);
  j.high_q16 = urad_to_q16(l.max + kPositionTolerance);
  const int32_t margin = l.vmax / 2 > 500000 ? l.vmax / 2 : 500000;
  // (vmax + margin)·10 ms: <= 75e6 µrad/s · 0.01 s, as Q16.
  j.window_travel_q16 = urad_to_q16((l.vmax + margin) / (1000 / kVelocityWindowMs));
  return j;
}

}  // namespace safety
}  // namespace firmware
}  // namespace armkit
