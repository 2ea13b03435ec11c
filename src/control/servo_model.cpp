#include "armkit/control/servo_model.hpp"

#include <algorithm>
#include <cmath>

#include "armkit/core/error.hpp"
#include "armkit/core/random.hpp"

namespace armkit {

std::vector<ServoUnit> make_servo_units(const ServoTable& servos,
                                        const std::vector<std::string>& joints,
                                        const ServoAssumptions& a, double variation,
                                        std::uint64_t seed) {
  if (!(a.proportional_band_rad > 0) || !(a.rotor_time_constant_s > 0) || !(a.frame_period_s > 0) ||
      !(variation >= 0 && variation < 0.5) ||
      !(a.friction_fraction >= 0 && a.friction_fraction < 1) || !(a.internal_damping_ratio >= 0))
    throw InvalidArgument(
        "make_servo_units: servo assumptions out of range (band, time constant and frame > 0, "
        "variation in [0, 0.5), friction fraction in [0, 1))");
  std::vector<ServoUnit> units;
  for (size_t i = 0; i < joints.size(); ++i) {
    const ServoJoint* s = servos.find(joints[i]);
    if (s == nullptr)
      throw InvalidArgument("joint '" + joints[i] + "' has no servo in " +
                            (servos.source_file.empty() ? "the servo table" : servos.source_file));
    if (!(s->servo.stall_torque > 0) || !(s->servo.no_load_speed > 0) || !(s->servo.travel > 0) ||
        !(s->servo.pulse_max > s->servo.pulse_min) || s->adc_at_max == s->adc_at_min)
      throw InvalidArgument("servo '" + s->servo.name + "' of joint '" + joints[i] +
                            "' lacks stall torque, speed, travel, pulse range or pot range");
    SplitMix64 rng{seed * 0x9e3779b97f4a7c15ull + i};
    auto spread = [&] { return 1.0 + variation * (2.0 * rng.uniform() - 1.0); };
    ServoUnit u;
    u.joint = joints[i];
    u.calibration = ServoCalibration::nominal(*s);
    u.stall_torque = s->joint_stall_torque() * spread();
    u.no_load_speed = s->servo.no_load_speed / s->gear_ratio * spread();
    u.band = a.proportional_band_rad * spread();
    u.deadband = s->servo.deadband / u.calibration.m;
    u.armature = a.rotor_time_constant_s * u.stall_torque / u.no_load_speed;
    u.friction = a.friction_fraction * u.stall_torque;
    u.backlash = s->backlash;
    u.pot_noise_counts = s->pot_noise;
    // The servo IC's PD: total damping 2ζ√(K·J) on its own rotor, of which the motor's back-EMF
    // already gives τ_stall/ω_no-load.
    const double k = u.stall_torque / u.band;
    const double c_needed = 2.0 * a.internal_damping_ratio * std::sqrt(k * u.armature);
    const double c_emf = u.stall_torque / u.no_load_speed;
    u.derivative_time = std::max(0.0, c_needed - c_emf) / k;
    units.push_back(u);
  }
  return units;
}

}  // namespace armkit
