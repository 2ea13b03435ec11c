#pragma once
// Private to the control-bench sources: the units and helpers its experiments, its report and its
// figures share.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "armkit/bench/control_bench.hpp"
#include "armkit/bench/control_metrics.hpp"
#include "armkit/control/controller.hpp"

namespace armkit::bench::control_detail {

inline constexpr double kDeg = 57.29577951308232;  // degrees per radian
inline constexpr double kRad = 1.0 / kDeg;         // radians per degree

/// The controllers in the paper's Table 1 order.
inline const std::vector<ControllerKind> kKinds = {ControllerKind::kOpenLoop, ControllerKind::kPid,
                                                   ControllerKind::kHybrid};

/// `v` with `digits` decimals, or "–" when it is not finite (not settled, no limit found).
inline std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

inline constexpr double kStepDeg = 30.0;     // Figure 3's step
inline constexpr double kStepRecordS = 3.0;  // recorded after the step (s)
inline constexpr double kPushS = 0.3;        // the push's length (s)
inline constexpr double kPushRecordS = 3.0;  // recorded after the push (s)
inline constexpr double kPushBandDeg = 0.5;  // back "for good" within this of where it held

/// Table 1's step and push and Figure 3 on joint 2 of an arm held at `q0`: settle 1 s, a 30°
/// step recorded for 3 s, then a push of half the joint's stall torque for 0.3 s, recorded until
/// 3 s after it. `Held` runs the loop (`run(seconds, on_sample)`, `reference()`, `arm()`);
/// `push(torque)` applies the external torque where the arm is simulated.
template <class Held, class Push>
ControlStepResult step_and_push(Held& h, const VecX& q0, Push push_torque) {
  double q_now = q0[1];
  h.run(1.0, [&](double, const VecX& q) { q_now = q[1]; });  // settle under load
  const double start = q_now;
  const double target = q0[1] + kStepDeg * kRad;
  h.reference()[1] = target;
  ControlStepResult r;
  std::vector<double> q_rad;
  h.run(kStepRecordS, [&](double t, const VecX& q) {
    r.t.push_back(t);
    q_rad.push_back(q[1]);
    r.q.push_back((q[1] - q0[1]) * kDeg);
    q_now = q[1];
  });
  r.step = step_metrics(r.t, q_rad, start, target);
  r.final_error_deg = (q_now - target) * kDeg;
  // armkit's own: recovery from a push, timed from its end.
  const double held = q_now;
  VecX push = VecX::Zero(q0.size());
  push[1] = -0.5 * h.arm().units()[1].stall_torque;
  push_torque(push);
  std::vector<double> pt, pq;
  auto record = [&](double offset) {
    return [&, offset](double t, const VecX& q) {
      pt.push_back(offset + t);
      pq.push_back(q[1]);
      r.push_deflection_deg = std::max(r.push_deflection_deg, std::abs(q[1] - held) * kDeg);
    };
  };
  h.run(kPushS, record(0.0));
  push_torque(VecX::Zero(q0.size()));
  h.run(kPushRecordS, record(kPushS));
  r.push_recovery_s = recovery_after(pt, pq, held, kPushBandDeg * kRad, kPushS);
  return r;
}

}  // namespace armkit::bench::control_detail
