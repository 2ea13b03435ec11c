#include "armkit/model/servo.hpp"

#include <numbers>

#include "load_util.hpp"
#include "yaml.hpp"

namespace armkit {

namespace yaml = detail::yaml;

double ServoJoint::pot_resolution() const {
  const int span = std::abs(adc_at_max - adc_at_min);
  return span > 0 ? servo.travel / gear_ratio / span : 0.0;
}

const ServoJoint* ServoTable::find(const std::string& joint) const {
  for (const auto& j : joints)
    if (j.joint == joint) return &j;
  return nullptr;
}

ServoTable load_servo_table(const std::filesystem::path& path) {
  const std::string file = path.string();
  const YAML::Node root = yaml::load_text(detail::read_file(path), file);
  yaml::check_keys(file, root, "servo table", {"classes", "joints", "notes"});
  const YAML::Node classes = root["classes"];
  const YAML::Node joints = root["joints"];
  if (!classes || !classes.IsMap())
    throw ParseError(yaml::where(file, root), "servo table: expected a mapping 'classes'");
  if (!joints || !joints.IsMap())
    throw ParseError(yaml::where(file, root), "servo table: expected a mapping 'joints'");
  constexpr double kDeg = std::numbers::pi / 180.0;
  constexpr double kKgCm = 9.80665 / 100.0;  // N·m per kg·cm
  std::vector<ServoClass> parsed;
  for (const auto& kv : classes) {
    ServoClass c;
    c.name = yaml::key(file, kv.first, "classes");
    const YAML::Node& n = kv.second;
    const std::string ctx = "classes." + c.name;
    yaml::check_keys(
        file, n, ctx,
        {"source", "voltage_v", "stall_torque_kgcm", "speed_s_per_60deg", "stall_current_a",
         "deadband_us", "pulse_min_us", "pulse_max_us", "travel_deg", "mass_g", "notes"});
    if (!n["source"]) throw ParseError(yaml::where(file, n), ctx + ": missing field 'source'");
    c.source = yaml::string(file, n["source"], ctx + ".source");
    c.voltage = yaml::required_number(file, n, "voltage_v", ctx);
    c.stall_torque = yaml::required_number(file, n, "stall_torque_kgcm", ctx) * kKgCm;
    const double s60 = yaml::required_number(file, n, "speed_s_per_60deg", ctx);
    if (s60 <= 0.0)
      throw ParseError(yaml::where(file, n["speed_s_per_60deg"]),
                       ctx + ".speed_s_per_60deg must be > 0");
    c.no_load_speed = 60.0 * kDeg / s60;
    c.stall_current = yaml::number_or(file, n, "stall_current_a", ctx, 0.0);
    c.deadband = yaml::required_number(file, n, "deadband_us", ctx) * 1e-6;
    c.pulse_min = yaml::required_number(file, n, "pulse_min_us", ctx) * 1e-6;
    c.pulse_max = yaml::required_number(file, n, "pulse_max_us", ctx) * 1e-6;
    c.travel = yaml::required_number(file, n, "travel_deg", ctx) * kDeg;
    c.mass = yaml::required_number(file, n, "mass_g", ctx) * 1e-3;
    if (c.stall_torque <= 0.0 || c.pulse_max <= c.pulse_min || c.travel <= 0.0 || c.mass < 0.0)
      throw ParseError(yaml::where(file, n),
                       ctx + ": torque and travel must be > 0 and pulse_max > pulse_min");
    parsed.push_back(c);
  }
  ServoTable table;
  table.source_file = file;
  for (const auto& kv : joints) {
    ServoJoint j;
    j.joint = yaml::key(file, kv.first, "joints");
    const YAML::Node& n = kv.second;
    const std::string ctx = "joints." + j.joint;
    yaml::check_keys(file, n, ctx,
                     {"class", "gear_ratio", "adc_bits", "adc_at_min", "adc_at_max",
                      "pot_noise_counts", "backlash_deg", "notes"});
    if (!n["class"]) throw ParseError(yaml::where(file, n), ctx + ": missing field 'class'");
    const std::string cname = yaml::string(file, n["class"], ctx + ".class");
    const ServoClass* c = nullptr;
    for (const auto& pc : parsed)
      if (pc.name == cname) c = &pc;
    if (!c)
      throw ParseError(yaml::where(file, n["class"]),
                       ctx + ".class: no servo class '" + cname + "' under 'classes'");
    j.servo = *c;
    j.gear_ratio = yaml::number_or(file, n, "gear_ratio", ctx, 1.0);
    j.adc_bits = static_cast<int>(yaml::number_or(file, n, "adc_bits", ctx, 10));
    j.adc_at_min = static_cast<int>(yaml::required_number(file, n, "adc_at_min", ctx));
    j.adc_at_max = static_cast<int>(yaml::required_number(file, n, "adc_at_max", ctx));
    j.pot_noise = yaml::number_or(file, n, "pot_noise_counts", ctx, 0.0);
    j.backlash = yaml::number_or(file, n, "backlash_deg", ctx, 0.0) * kDeg;
    const int full = (1 << j.adc_bits) - 1;
    if (j.gear_ratio <= 0.0 || j.adc_bits < 8 || j.adc_bits > 16 || j.adc_at_min < 0 ||
        j.adc_at_max > full || j.adc_at_min == j.adc_at_max)
      throw ParseError(
          yaml::where(file, n),
          ctx + ": gear_ratio must be > 0 and the ADC range within 0.." + std::to_string(full));
    table.joints.push_back(j);
  }
  return table;
}

}  // namespace armkit
