// `control-bench --driver hil`: the paper's experiments with the firmware's own controllers (open
// loop, PID, hybrid on the device) in the emulator, the MCU in lockstep with the simulated arm
// (`HilLockstepDriver`), so that the figures do not depend on how loaded the host is:
//  - Table 1's error: the shipped pick-and-place with the scenario's objects held by contact (the
//    firmware's gripper pin drives the fingers), min(trials, kHilTable1Runs) runs per controller,
//    each on a fresh emulator whose arm draws its sensor noise from another seed; the place errors
//    on the simulator's truth; Figure 2's spread from those runs;
//  - Table 1's overshoot and recovery, Figure 3: the simulated experiment's 30° step of joint 2 at
//    full extension with the payload, the reference streamed at 200 Hz to the device, then the
//    push;
//  - Figure 4: the multi-point tracking path streamed to the device, desired and true angles.

#include "control_bench_hil.hpp"

#include <chrono>
#include <cmath>
#include <memory>

#include "armkit/core/error.hpp"
#include "armkit/execution/rig.hpp"
#include "control_bench_common.hpp"
#ifdef ARMKIT_BENCH_WITH_HIL
#include "armkit/hil/avr_hil.hpp"
#include "armkit/hil/hil_link.hpp"
#endif

namespace armkit::bench::control_detail {

namespace {

constexpr double kStepTestWindowRad = 1.0;  // the device's following window in the held tests

#ifdef ARMKIT_BENCH_WITH_HIL

std::uint8_t device_mode(ControllerKind k) {
  return k == ControllerKind::kOpenLoop ? proto::kControlOpenLoop
         : k == ControllerKind::kPid    ? proto::kControlPid
                                        : proto::kControlHybrid;
}

// The nominal arm (unit 1) at rest at `q0` holding `payload` at the tip, its firmware in the
// emulator running `kind`, the host streaming a raw reference (no trajectory).
class HilHeldArm {
 public:
  HilHeldArm(const ControlBenchSettings& o, const Mega6Rig& rig, ControllerKind kind,
             double payload, const VecX& q0, std::uint64_t noise_seed)
      : ref_(q0), zero_(VecX::Zero(q0.size())) {
    SimSettings ss;
    ss.unit_seed = 1;
    ss.noise_seed = noise_seed;
    arm_ = std::make_unique<SimArm>(rig.model, rig.servos, rig.joints, rig.tip, ss);
    arm_->set_positions(q0);
    arm_->configure();
    arm_->activate();
    arm_->set_gripper(true, payload, rig.p_tip_payload);
    mcu_ = std::make_unique<HilRig>(o.firmware, *arm_);
    HilLockstepSettings ls;
    ls.device_control = device_mode(kind);
    // The step is the reference jumping 30° (the firmware rate-limits it to vmax): its following
    // error is the step by construction, so the window is opened beyond it, as for a drive's
    // step-response test; the push stays within it.
    DeviceFollowing wide;
    wide.open_loop = wide.pid = wide.hybrid = {kStepTestWindowRad, false};
    ls.following = wide;
    if (kind == ControllerKind::kHybrid) {
      ls.feedforward = make_model_feedforward(rig.chain, rig.servos);
      ls.feedforward->set_payload(payload, rig.p_tip_payload);
    }
    drv_ = std::make_unique<HilLockstepDriver>(rig.joints, *mcu_, *arm_, ls);
    drv_->configure();
    drv_->activate();
  }
  // Runs `duration` (s); `each(t, truth)` after every millisecond, t from the call's start.
  // @throws Error when the firmware faults.
  template <class F>
  void run(double duration, F&& each) {
    constexpr double dt = 1e-3;
    for (double t = 0; t < duration - 1e-9; t += dt) {
      cmd_.position = ref_;
      if (!drv_->read(js_) || !drv_->write(cmd_, dt))
        throw Error("control-bench --driver hil: " + drv_->last_error());
      arm_->truth(truth_);
      each(t + dt, truth_.position);
    }
    sim_s_ += duration;
  }
  HilRig& mcu() { return *mcu_; }
  SimArm& arm() { return *arm_; }
  VecX& reference() { return ref_; }
  [[nodiscard]] double sim_s() const { return sim_s_; }

 private:
  std::unique_ptr<SimArm> arm_;
  std::unique_ptr<HilRig> mcu_;
  std::unique_ptr<HilLockstepDriver> drv_;
  VecX ref_, zero_;
  JointState js_;
  JointCommand cmd_;
  TruthState truth_;
  double sim_s_ = 0;
};

VecX extended(const ControlBenchResult& res) {
  VecX q(static_cast<Eigen::Index>(res.extended_deg.size()));
  for (Eigen::Index i = 0; i < q.size(); ++i)
    q[i] = res.extended_deg[static_cast<std::size_t>(i)] * kRad;
  return q;
}

// Table 1's step and push and Figure 3 on the device: the simulated experiment's sequence.
ControlStepResult hil_step(const ControlBenchSettings& o, const Mega6Rig& rig, ControllerKind kind,
                           ControlBenchResult& res) {
  const auto wall0 = std::chrono::steady_clock::now();
  const VecX q0 = extended(res);
  HilHeldArm h(o, rig, kind, o.payload, q0, 1);
  ControlStepResult r =
      step_and_push(h, q0, [&](const VecX& torque) { h.mcu().set_external_torque(torque); });
  res.sim_s += h.sim_s();
  res.wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

// Figure 4 on the device: the tracking path streamed with the payload held, desired and true
// angles every millisecond.
TrackingRun hil_tracking(const ControlBenchSettings& o, const Mega6Rig& rig, ControllerKind kind,
                         const Plan& path, ControlBenchResult& res) {
  const auto wall0 = std::chrono::steady_clock::now();
  const auto& traj = path.segments.front().trajectory;
  HilHeldArm h(o, rig, kind, o.payload, traj.knot_position(0), 2);
  TrackingRun tr;
  const std::size_t n = rig.joints.size();
  tr.desired_deg.assign(n, {});
  tr.actual_deg.assign(n, {});
  tr.max_error_rad = VecX::Zero(static_cast<Eigen::Index>(n));
  h.run(1.0, [](double, const VecX&) {});  // the preroll
  const double T = traj.duration();
  double t_ref = 0;
  h.run(T + 0.5, [&](double t, const VecX& q) {
    // The reference of the next millisecond; the recorded pair is this one's.
    const VecX desired = traj.position_at(std::min(t_ref, T));
    tr.t.push_back(t);
    for (std::size_t i = 0; i < n; ++i) {
      const auto e = static_cast<Eigen::Index>(i);
      tr.desired_deg[i].push_back(desired[e] * kDeg);
      tr.actual_deg[i].push_back(q[e] * kDeg);
      tr.max_error_rad[e] = std::max(tr.max_error_rad[e], std::abs(q[e] - desired[e]));
    }
    t_ref = t;
    h.reference() = traj.position_at(std::min(t_ref, T));
  });
  res.sim_s += h.sim_s();
  res.wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return tr;
}

// Table 1's error and Figure 2 on the device: the shipped pick-and-place `runs` times, each on a
// fresh emulator (noise seed 1, 2, …) with the scenario's objects.
HilPickPlace hil_pick_place(const ControlBenchSettings& o, const Plan& pp, ControllerKind kind,
                            int runs) {
  HilPickPlace h;
  h.completed = true;
  for (int k = 0; k < runs && h.completed; ++k) {
    RigSettings rs;
    rs.driver = RigDriver::kEmulator;
    rs.emulator_realtime = false;
    rs.firmware = o.firmware;
    rs.controller = kind;
    rs.noise_seed = static_cast<std::uint64_t>(k + 1);
    ExecutionRig rig = make_rig(pp, rs);
    const ExecutionReport r = execute(pp, rig, {});
    h.completed = r.completed;
    h.fault = r.fault;
    h.max_tcp_error_mm = std::max(h.max_tcp_error_mm, r.ee_max_mm);
    h.wall_s += r.wall_s;
    h.sim_s += r.duration_s;
    if (const auto* d = dynamic_cast<const HilLockstepDriver*>(rig.hardware.get()))
      h.following_warning = h.following_warning || d->following_warning();
    std::vector<Vec3> errors;
    for (const auto& pl : r.places) {
      h.error_mm.push_back(1e3 * pl.error_m.norm());
      errors.push_back(pl.error_m);
    }
    if (r.completed) h.place_error_m.push_back(errors);
  }
  return h;
}

#endif  // ARMKIT_BENCH_WITH_HIL

}  // namespace

void run_hil_experiments(const ControlBenchSettings& o, const Mega6Rig& rig,
                         ControlBenchResult& res) {
#ifdef ARMKIT_BENCH_WITH_HIL
  res.hil_payload = "the scenario's objects, held by contact";
  const Plan pp = shipped_pick_place_plan();
  const Plan path = tracking_plan(rig);
  const int runs = std::min(o.trials, kHilTable1Runs);
  for (auto k : kKinds) {
    res.hil[k] = hil_pick_place(o, pp, k, runs);
    res.sim_s += res.hil[k].sim_s;
    res.wall_s += res.hil[k].wall_s;
    res.hil_steps[k] = hil_step(o, rig, k, res);
    res.hil_tracking[k] = hil_tracking(o, rig, k, path, res);
  }
#else
  (void)o;
  (void)rig;
  (void)res;
  throw InvalidArgument("control-bench --driver hil: this armkit is built without armkit::hil");
#endif
}

}  // namespace armkit::bench::control_detail
