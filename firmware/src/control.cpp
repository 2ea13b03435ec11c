// The whole control loop is compiled at -O2 rather than the firmware's -Os: at -Os avr-gcc calls
// Fixed's saturating operators and the small joint functions instead of inlining them and
// spills around the AVR multiply, which made the six-joint loop overrun its 1 ms (measured in
// simavr with a PC-sampling profile). Before any include, so that the templates and inline
// functions instantiated here get it too.
#pragma GCC optimize("O2")

#include "control.hpp"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>
#include <stddef.h>
#include <string.h>
#include <util/atomic.h>

#include "adc.hpp"
#include "armkit/control/fixed_point.hpp"
#include "calibration.hpp"
#include "joint_control.hpp"
#include "joint_math.hpp"
#include "safety.hpp"
#include "servo_pwm.hpp"

namespace armkit {
namespace firmware {
namespace control {
namespace {

// The 1 kHz tick: Timer 1 CTC at clock/8, 2000 ticks.
constexpr uint16_t kTimer1Top = 16000000UL / 8 / kLoopHz - 1;
static_assert(kTimer1Top == 1999, "1 ms at 0.5 µs per tick");

// The fields the 1 kHz loop reads first: the AVR loads and stores at most 63 bytes past a
// pointer register, and avr-gcc recomputes the address for every field beyond.
struct Joint {
  int32_t target_q24 = 0;      // the host's setpoint extrapolated along its velocity (Q8.24 rad)
  int32_t velocity_q24 = 0;    // its velocity, clamped (Q8.24 rad per ms)
  int32_t setpoint_q24 = 0;    // rate-limited setpoint the controller tracks (Q8.24 rad)
  int32_t measured_q16 = 0;    // filtered pot angle (Q16 rad)
  JointControl ctl;            // the controller's state (joint_control.hpp)
  safety::JointLimits limits;  // its loop fields within the first 64 bytes too
  safety::JointMonitor monitor;
  LoopGains gains;         // the controller's gains in the loop's form
  int32_t ff_q16 = 0;      // the host's feedforward (Q16 rad), hybrid
  int32_t correction = 0;  // the controller's latest output (Q16 rad)
  uint16_t pulse = 0;      // commanded pulse (ticks); 0 while detached
  PotScale pot;            // cal's adc_k, adc_d in the loop's form
  proto::Calibration cal;
  proto::Gains given_gains;    // as GAINS_SET gave them
  proto::Following following;  // the following windows per controller, as FOLLOWING_SET gave them
};
static_assert(offsetof(Joint, limits) + offsetof(safety::JointLimits, window_travel_q16) < 64,
              "the loop's fields within reach of one pointer");

Joint g_joints[kJoints];
volatile uint8_t g_mode = kModeDisabled;
volatile uint8_t g_control = proto::kControlHybrid;
// Bit j: joint j's following check warns (0x400) rather than faults under the controller in use.
volatile uint8_t g_following_warn;
volatile uint16_t g_faults;
volatile uint32_t g_now_ms;
uint8_t g_extrapolated_ms;   // ms the targets have moved along the velocities since the frame
uint32_t g_link_ms;          // latest SETPOINT or HEARTBEAT
volatile bool g_estop_edge;  // set by the INT4 interrupt
volatile bool g_main_alive;

// The gripper: opening in 1/10000 of the travel, times 2^16 (so that slow speeds still move).
int32_t g_grip_pos = static_cast<int32_t>(proto::kGripperFull) << 16;
int32_t g_grip_target = static_cast<int32_t>(proto::kGripperFull) << 16;
int32_t g_grip_step = static_cast<int32_t>(proto::kGripperFull) << 16;  // per ms
uint16_t g_grip_pulse = kGripperOpenTicks;

// Supply: consecutive ms a rail was low / both were back; whether a rail is low now; whether the
// setpoints still have to be re-seated after the rails came back.
uint8_t g_supply_low_ms;
uint8_t g_supply_ok_ms;
volatile bool g_supply_low;
bool g_reseat;

// Loop timing over the current STATE window (0.5 µs ticks of Timer 3).
uint16_t g_window_max_ticks;
uint32_t g_window_sum_ticks;
uint8_t g_window_count;
uint8_t g_state_countdown = kStateEveryTicks;
volatile bool g_snapshot_ready;

inline void barrier() {
  asm volatile("" ::: "memory");
}

bool driving(uint8_t mode) {
  return mode == kModeEnabled || mode == kModeHold;
}

// The e-stop's normally-closed contacts hold PE4 low while it is released; pressing it opens
// them, and so does a cut wire or an unplugged button: the pull-up then reads high (fail-safe).
bool estop_pressed() {
  return (PINE & _BV(PE4)) != 0;
}

// The STATE fields as the tick takes them, raw: take_state() converts them in the main loop (a
// 32-bit division and six unit conversions: not in the tick).
struct Snapshot {
  uint32_t time_ms;
  uint8_t mode;
  uint8_t control;
  uint16_t gripper;
  uint16_t supply[2];
  uint16_t faults;
  uint16_t max_ticks;
  uint32_t sum_ticks;
  uint8_t count;
  int32_t measured_q16[kJoints];
  uint16_t pulse[kJoints];
};
Snapshot g_snapshot;

void snapshot(uint8_t mode, uint16_t faults, const uint16_t (&supply)[2]) {
  Snapshot& s = g_snapshot;
  s.time_ms = g_now_ms;
  s.mode = mode;
  s.control = g_control;
  s.gripper = static_cast<uint16_t>(g_grip_pos >> 16);
  s.supply[0] = supply[0];
  s.supply[1] = supply[1];
  s.faults = faults;
  s.max_ticks = g_window_max_ticks;
  s.sum_ticks = g_window_sum_ticks;
  s.count = g_window_count;
  for (uint8_t j = 0; j < kJoints; ++j) {
    s.measured_q16[j] = g_joints[j].measured_q16;
    s.pulse[j] = g_joints[j].pulse;
  }
  g_window_max_ticks = 0;
  g_window_sum_ticks = 0;
  g_window_count = 0;
}

// Starts tracking from where the joints are; interrupts disabled.
void start_tracking() {
  for (uint8_t j = 0; j < kJoints; ++j) {
    Joint& jt = g_joints[j];
    jt.setpoint_q24 = clamp32(jt.measured_q16, -0x7FFFFF, 0x7FFFFF) * 256;  // Q16 → Q24
    jt.target_q24 = jt.setpoint_q24;
    jt.velocity_q24 = 0;
    reset_control(jt.ctl, jt.measured_q16);
    jt.correction = 0;
    safety::reset_tracking(jt.monitor, jt.measured_q16);
  }
  g_extrapolated_ms = kExtrapolationMaxMs;
  g_link_ms = g_now_ms;
}

// One joint's millisecond while the servos are driven: the target moved along the velocity
// (extrapolate), clamped and rate limited into the setpoint, the controller of `control`
// (joint_control.hpp), the pulse (new_pulses) and the tracking checks; returns their fault bits.
// Out of line: inlined into tick()'s loop, avr-gcc runs out of registers and keeps most values on
// the stack.
__attribute__((noinline)) uint16_t drive_joint(Joint& jt, bool extrapolate, bool new_pulses,
                                               uint8_t control) {
  if (extrapolate) jt.target_q24 += jt.velocity_q24;
  const int32_t target = clamp32(jt.target_q24, jt.limits.min_q24, jt.limits.max_q24);
  jt.setpoint_q24 = step_towards(jt.setpoint_q24, target, jt.limits.step_q24);
  const int32_t r = q24_to_q16(jt.setpoint_q24);
  // The reference velocity while the reference moves along it (Q16 rad per ms).
  const int16_t v = extrapolate ? static_cast<int16_t>(clamp32(jt.velocity_q24 >> 8, -32767, 32767))
                                : static_cast<int16_t>(0);
  jt.correction = control_step(jt.ctl, jt.gains, control, r, jt.measured_q16, v, jt.ff_q16);
  if (new_pulses) jt.pulse = pulse_ticks(r + jt.correction, jt.cal.pwm_m, jt.cal.pwm_c);
  return safety::check_tracking(jt.monitor, jt.limits, r, jt.measured_q16);
}

// The supply rails this millisecond (raw counts): sets g_supply_low after kBrownoutMs low and
// clears it (asking for a re-seat) after kSupplyRecoverMs back. Returns kFaultBrownout when a rail
// is low.
uint16_t check_supply(const uint16_t (&supply)[2]) {
  const bool low = supply[0] < kBrownoutCounts[0] || supply[1] < kBrownoutCounts[1];
  const bool good = supply[0] >= kRecoverCounts[0] && supply[1] >= kRecoverCounts[1];
  if (safety::detail::persist(g_supply_low_ms, low, kBrownoutMs)) {
    g_supply_low = true;
    g_supply_ok_ms = 0;
    return kFaultBrownout;
  }
  if (g_supply_low && safety::detail::persist(g_supply_ok_ms, good, kSupplyRecoverMs)) {
    g_supply_low = false;
    g_reseat = true;
  }
  return 0;
}

// After a brown-out: the setpoints where the joints are, the controllers restarted there.
void reseat() {
  for (uint8_t j = 0; j < kJoints; ++j) {
    Joint& jt = g_joints[j];
    jt.setpoint_q24 = clamp32(jt.measured_q16, -0x7FFFFF, 0x7FFFFF) * 256;
    jt.target_q24 = jt.setpoint_q24;
    reset_control(jt.ctl, jt.measured_q16);
    jt.correction = 0;
    safety::reset_tracking(jt.monitor, jt.measured_q16);
  }
}

// The joints' and the gripper's millisecond while the servos are driven; returns fault bits.
uint16_t drive(uint8_t mode, bool brownout) {
  // Pulses matter only when the timers latch them (see frame_ends_soon) or before attaching.
  const bool new_pulses = !servo_pwm::attached() || servo_pwm::frame_ends_soon();
  if (brownout) {
    if (g_supply_low) return 0;  // hold the pulses, the gripper's too; nothing moves or is checked
    if (g_reseat) {
      reseat();
      g_reseat = false;
    }
  }
  g_grip_pos = step_towards(g_grip_pos, g_grip_target, g_grip_step);
  if (new_pulses) {
    // kGripperClosedTicks + travel·opening/10000, once per frame.
    g_grip_pulse = static_cast<uint16_t>(
        kGripperClosedTicks +
        static_cast<uint16_t>(g_grip_pos >> 16) /
            (proto::kGripperFull / (kGripperOpenTicks - kGripperClosedTicks)));
  }
  // Extrapolate along the host's velocities for at most 50 ms after its frame (an add per
  // millisecond: target = position + velocity·min(Δt, 50 ms)); in hold the targets stay.
  const bool extrapolate =
      mode == kModeEnabled && !brownout && g_extrapolated_ms < kExtrapolationMaxMs;
  if (extrapolate) ++g_extrapolated_ms;
  const uint8_t control = g_control;
  const uint8_t warn = g_following_warn;
  uint16_t faults = 0;
  uint8_t bit = 1;
  for (uint8_t j = 0; j < kJoints; ++j, bit = static_cast<uint8_t>(bit << 1)) {
    uint16_t f = drive_joint(g_joints[j], extrapolate, new_pulses, control);
    if ((f & kFaultFollowing) && (warn & bit)) f ^= kFaultFollowing | kFaultFollowingWarning;
    faults |= f;
  }
  return faults;
}

// One control period. Runs with interrupts enabled (only the UART and ADC interrupts nest).
void tick() {
  const uint16_t t0 = TCNT3;
  const uint32_t now = g_now_ms + 1;
  g_now_ms = now;
  uint8_t mode = g_mode;
  uint16_t new_faults = 0;

  if (estop_pressed() || g_estop_edge) {
    servo_pwm::detach_all();  // INT4 has normally done it already
    g_estop_edge = false;
    new_faults |= kFaultEstop;
  }

  uint16_t filtered[kJoints];
  uint16_t raw[kJoints];
  uint16_t supply[2];
  adc::read_all(filtered, raw, supply);  // the round started 1 ms ago ...
  adc::start_round();                    // ... and the next one
  for (uint8_t j = 0; j < kJoints; ++j) {
    Joint& jt = g_joints[j];
    jt.measured_q16 = pot_to_q16(filtered[j], jt.pot);
    new_faults |= safety::check_pot(jt.monitor, raw[j]);
  }
  new_faults |= check_supply(supply);

  if (driving(mode)) {
    const uint32_t silent = now - g_link_ms;
    if (silent > kLinkDetachMs) {
      mode = kModeDisabled;
      new_faults |= kFaultLinkLost;
    } else if (mode == kModeEnabled && silent > kLinkHoldMs) {
      mode = kModeHold;  // hold the current setpoint: the targets stop there
      for (uint8_t j = 0; j < kJoints; ++j) g_joints[j].target_q24 = g_joints[j].setpoint_q24;
    }
  }

  if (driving(mode)) new_faults |= drive(mode, ((g_faults | new_faults) & kFaultBrownout) != 0);

  const uint16_t faults = g_faults | new_faults;
  if (faults & kBlockingFaults) mode = kModeFault;
  g_faults = faults;
  g_mode = mode;

  if (driving(mode)) {
    if (!servo_pwm::attached() || servo_pwm::frame_ends_soon()) {
      for (uint8_t j = 0; j < kJoints; ++j) servo_pwm::set_pulse(j, g_joints[j].pulse);
      servo_pwm::set_pulse(servo_pwm::kGripperChannel, g_grip_pulse);
    }
    if (!servo_pwm::attached()) servo_pwm::attach_all();
  } else {
    servo_pwm::detach_all();
    for (uint8_t j = 0; j < kJoints; ++j) g_joints[j].pulse = 0;
  }

  if (--g_state_countdown == 0) {
    g_state_countdown = kStateEveryTicks;
    if (!g_snapshot_ready) {  // the main loop has taken the previous one
      snapshot(mode, faults, supply);
      barrier();
      g_snapshot_ready = true;
    }
  }

  if (g_main_alive) {
    wdt_reset();
    g_main_alive = false;
  }

  // Timer 3 counts modulo one 20 ms frame; a tick is far shorter.
  const uint16_t t1 = TCNT3;
  const uint16_t elapsed =
      t1 >= t0 ? t1 - t0 : static_cast<uint16_t>(t1 + servo_pwm::kFrameTicks - t0);
  if (elapsed > g_window_max_ticks) g_window_max_ticks = elapsed;
  g_window_sum_ticks += elapsed;
  ++g_window_count;
}

// The loop's following window and reaction of every joint under controller `mode`, from the
// joints' FOLLOWING_SET values. Main loop (64-bit conversions outside the lock).
void apply_following(uint8_t mode) {
  int32_t window[kJoints];
  uint8_t warn = 0;
  for (uint8_t j = 0; j < kJoints; ++j) {
    window[j] = urad_to_q16(g_joints[j].following.window[mode]);
    if (g_joints[j].following.warn_only & (1u << mode)) warn = static_cast<uint8_t>(warn | 1u << j);
  }
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    for (uint8_t j = 0; j < kJoints; ++j) g_joints[j].limits.following_q16 = window[j];
    g_following_warn = warn;
  }
}

}  // namespace

void init(const proto::Calibration (&cal)[kJoints], const proto::Gains (&gains)[kJoints],
          const proto::Following (&following)[kJoints], uint8_t control_mode,
          uint16_t boot_faults) {
  const safety::JointLimits limits = safety::make_limits(safety::default_limits());
  for (uint8_t j = 0; j < kJoints; ++j) {
    g_joints[j].cal = cal[j];
    g_joints[j].pot = make_pot_scale(cal[j].adc_k, cal[j].adc_d);
    g_joints[j].limits = limits;
    g_joints[j].given_gains = gains[j];
    g_joints[j].gains = gains_to_loop(gains[j]);
    g_joints[j].following = following[j];
  }
  g_control = control_mode;
  apply_following(control_mode);
  g_faults = boot_faults;
  g_mode = kModeDisabled;
  // E-stop: PE4 input with pull-up; INT4 on the rising edge (contacts opening) detaches without
  // waiting for the tick, which also polls the level (so a held button is seen even without an
  // edge, and so is a button missing at power-up).
  DDRE &= static_cast<uint8_t>(~_BV(PE4));
  PORTE |= _BV(PE4);
  EICRB = EICRB | _BV(ISC41) | _BV(ISC40);
  EIFR = _BV(INTF4);
  EIMSK |= _BV(INT4);
}

void start() {
  // Timer 3 (servo_pwm::init) runs already; tick() reads it for its duration. Timer 1: CTC (mode 4,
  // TOP = OCR1A) at clock/8.
  TCCR1A = 0;
  OCR1A = kTimer1Top;
  TCNT1 = 0;
  TIFR1 = _BV(OCF1A);
  TIMSK1 = _BV(OCIE1A);
  TCCR1B = _BV(WGM12) | _BV(CS11);
}

void on_setpoint(const proto::Setpoint& sp) {
  int32_t target[kJoints];
  int32_t velocity[kJoints];
  int32_t ff[kJoints];
  for (uint8_t j = 0; j < kJoints; ++j) {
    // 10 µrad units → Q16 rad: ·0.65536 = ·42950/2^16, one 16×16-bit product.
    ff[j] = (control_detail::mul_s16_u16(sp.feedforward[j], 42950) + 32768) >> 16;
    // Only the main loop writes the limits: no lock needed to read them.
    const safety::JointLimits& l = g_joints[j].limits;
    target[j] = urad_to_q24_small(clamp32(sp.position[j], l.given.min, l.given.max));
    velocity[j] = clamp32(
        urad_per_s_to_q24_per_ms_small(clamp32(sp.velocity[j], -kVelocityMax, kVelocityMax)),
        -l.velocity_q24, l.velocity_q24);
  }
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    g_link_ms = g_now_ms;
    if (!(g_faults & kFaultBrownout)) {  // a brown-out holds until CLEAR_FAULT
      for (uint8_t j = 0; j < kJoints; ++j) {
        g_joints[j].target_q24 = target[j];
        g_joints[j].velocity_q24 = velocity[j];
        g_joints[j].ff_q16 = ff[j];
      }
      g_extrapolated_ms = 0;
      if (g_mode == kModeHold) g_mode = kModeEnabled;
    }
  }
}

void on_heartbeat() {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    g_link_ms = g_now_ms;
  }
}

Status enable() {
  Status status = kOk;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    if ((g_faults & (kBlockingFaults | kFaultBrownout)) || g_mode == kModeFault) {
      status = kNotAllowed;
    } else {
      for (uint8_t j = 0; j < kJoints; ++j) {
        const Joint& jt = g_joints[j];
        if (jt.measured_q16 < jt.limits.low_q16 || jt.measured_q16 > jt.limits.high_q16) {
          status = kNotAllowed;
        }
      }
      if (status == kOk && g_mode != kModeEnabled) {
        start_tracking();
        g_mode = kModeEnabled;
      }
    }
  }
  return status;
}

Status disable() {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    servo_pwm::detach_all();
    if (g_mode != kModeFault) g_mode = kModeDisabled;
  }
  return kOk;
}

Status clear_faults() {
  Status status = kOk;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    uint16_t keep = kFaultCalibration | kFaultGains;  // the warning 0x400 is cleared
    if (estop_pressed()) {
      keep |= kFaultEstop;
      status = kNotAllowed;
    }
    if (g_supply_low) {
      keep |= kFaultBrownout;
      status = kNotAllowed;
    }
    g_faults &= keep;
    for (uint8_t j = 0; j < kJoints; ++j) {
      g_joints[j].monitor.pot_bad_ms = 0;
      safety::reset_tracking(g_joints[j].monitor, g_joints[j].measured_q16);
    }
    if (g_mode == kModeFault && !(g_faults & kBlockingFaults)) g_mode = kModeDisabled;
  }
  return status;
}

Status set_limits(uint8_t joint, const proto::Limits& limits) {
  if (joint >= kJoints && joint != 0xFF) return kBadJoint;
  if (!safety::limits_valid(limits)) return kBadArgument;
  const safety::JointLimits l = safety::make_limits(limits);
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    for (uint8_t j = 0; j < kJoints; ++j) {
      if (joint != 0xFF && joint != j) continue;
      const int32_t window = g_joints[j].limits.following_q16;
      g_joints[j].limits = l;
      if (limits.following == 0) {
        g_joints[j].limits.following_q16 = window;  // the controller's window stays
      } else {
        for (uint8_t m = 0; m < 3; ++m) g_joints[j].following.window[m] = limits.following;
      }
    }
  }
  return kOk;
}

Status get_calibration(uint8_t joint, proto::Calibration& cal) {
  if (joint >= kJoints) return kBadJoint;
  cal = g_joints[joint].cal;  // only the main loop writes it
  return kOk;
}

Status set_calibration(uint8_t joint, const proto::Calibration& cal) {
  if (joint >= kJoints && joint != 0xFF) return kBadJoint;
  if (!calibration::plausible(cal)) return kBadArgument;
  const PotScale pot = make_pot_scale(cal.adc_k, cal.adc_d);  // 64-bit: outside the lock
  Status status = kOk;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    if (driving(g_mode)) {
      status = kNotAllowed;
    } else {
      for (uint8_t j = 0; j < kJoints; ++j) {
        if (joint == 0xFF || joint == j) {
          g_joints[j].cal = cal;
          g_joints[j].pot = pot;
        }
      }
    }
  }
  return status;
}

void calibration(proto::Calibration (&cal)[kJoints]) {
  for (uint8_t j = 0; j < kJoints; ++j) cal[j] = g_joints[j].cal;
}

void clear_fault_bits(uint16_t bits) {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    g_faults &= static_cast<uint16_t>(~bits);
  }
}

Status set_control(uint8_t mode) {
  if (mode > proto::kControlHybrid) return kBadArgument;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    g_control = mode;
    for (uint8_t j = 0; j < kJoints; ++j) {
      reset_control(g_joints[j].ctl, g_joints[j].measured_q16);
      g_joints[j].correction = 0;
      g_joints[j].monitor.following_ms = 0;
    }
  }
  apply_following(mode);
  return kOk;
}

Status set_following(uint8_t joint, const proto::Following& f) {
  if (joint >= kJoints && joint != 0xFF) return kBadJoint;
  if (!safety::following_valid(f)) return kBadArgument;
  for (uint8_t j = 0; j < kJoints; ++j) {
    if (joint == 0xFF || joint == j) g_joints[j].following = f;  // only the main loop reads it
  }
  apply_following(g_control);
  return kOk;
}

Status get_following(uint8_t joint, proto::Following& f) {
  if (joint >= kJoints) return kBadJoint;
  f = g_joints[joint].following;
  return kOk;
}

void following(proto::Following (&out)[kJoints]) {
  for (uint8_t j = 0; j < kJoints; ++j) out[j] = g_joints[j].following;
}

uint8_t control_mode() {
  return g_control;
}

Status set_gains(uint8_t joint, const proto::Gains& gains) {
  if (joint >= kJoints && joint != 0xFF) return kBadJoint;
  if (!gains_valid(gains)) return kBadArgument;
  const LoopGains loop = gains_to_loop(gains);  // 64-bit: outside the lock
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    for (uint8_t j = 0; j < kJoints; ++j) {
      if (joint == 0xFF || joint == j) {
        g_joints[j].given_gains = gains;
        g_joints[j].gains = loop;
      }
    }
  }
  return kOk;
}

Status get_gains(uint8_t joint, proto::Gains& gains) {
  if (joint >= kJoints) return kBadJoint;
  gains = g_joints[joint].given_gains;  // only the main loop writes it
  return kOk;
}

void gains(proto::Gains (&out)[kJoints]) {
  for (uint8_t j = 0; j < kJoints; ++j) out[j] = g_joints[j].given_gains;
}

Status set_gripper(const proto::GripperCommand& g) {
  if (g.target > proto::kGripperFull) return kBadArgument;
  const int32_t target = static_cast<int32_t>(g.target) << 16;
  // speed (1/10000 per s) → per ms in 2^-16 units: speed·65536/1000, at least 1; 0: at once.
  const int32_t step =
      g.speed == 0 ? (static_cast<int32_t>(proto::kGripperFull) << 16)
                   : static_cast<int32_t>((static_cast<uint32_t>(g.speed) * 8192u + 62u) / 125u);
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    g_grip_target = target;
    g_grip_step = step > 0 ? step : 1;
  }
  return kOk;
}

bool take_state(proto::State& state) {
  if (!g_snapshot_ready) return false;
  barrier();
  const Snapshot& s = g_snapshot;
  state.time_ms = s.time_ms;
  state.mode = s.mode;
  state.control = s.control;
  state.gripper = s.gripper;
  // counts·20.996 mV as counts·21 − counts/256 (within 0.1 mV over the range; no division).
  static_assert(kSupplyMicrovoltsPerCount == 20996, "the conversion below");
  for (uint8_t r = 0; r < 2; ++r)
    state.supply_mv[r] = static_cast<uint16_t>(s.supply[r] * 21u - (s.supply[r] >> 8));
  state.faults = s.faults;
  state.loop_max_us = static_cast<uint16_t>(s.max_ticks / 2);
  state.loop_avg_us = s.count ? static_cast<uint16_t>(s.sum_ticks / s.count / 2) : 0;
  state.rx_frames = 0;
  state.rx_errors = 0;
  state.last_seq = 0;
  for (uint8_t j = 0; j < kJoints; ++j) {
    state.joints[j].position = q16_to_urad(s.measured_q16[j]);
    state.joints[j].pulse = s.pulse[j];
  }
  barrier();
  g_snapshot_ready = false;
  return true;
}

uint32_t now_ms() {
  uint32_t v;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    v = g_now_ms;
  }
  return v;
}

void main_loop_alive() {
  g_main_alive = true;
}

// Called from the interrupt handlers below.
void tick_from_isr() {
  tick();
}
void estop_from_isr() {
  servo_pwm::detach_all();
  g_estop_edge = true;
}

}  // namespace control
}  // namespace firmware
}  // namespace armkit

ISR(TIMER1_COMPA_vect) {
  // Mask the tick, then let the UART and ADC interrupts in while the loop runs. A tick that
  // overruns 1 ms leaves OCF1A pending and runs again right after: late, never nested.
  TIMSK1 = 0;
  sei();
  armkit::firmware::control::tick_from_isr();
  cli();
  TIMSK1 = _BV(OCIE1A);
}

ISR(INT4_vect) {
  armkit::firmware::control::estop_from_isr();
}
