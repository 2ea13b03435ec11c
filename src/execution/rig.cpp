#include "armkit/execution/rig.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <system_error>
#include <utility>
#include <vector>

#include "armkit/core/enum_names.hpp"
#include "armkit/core/error.hpp"
#include "armkit/drivers/serial_driver.hpp"
#include "armkit/model/load.hpp"
#include "armkit/sim/calibration.hpp"
#include "armkit/sim/grasp_monitor.hpp"
#include "armkit/sim/sim_arm.hpp"
#include "armkit/task/scenario.hpp"
#include "as_built_rig.hpp"
#include "yaml.hpp"
#ifdef ARMKIT_EXECUTION_WITH_HIL
#include "armkit/hil/avr_hil.hpp"
#include "armkit/hil/hil_link.hpp"
#endif

namespace armkit {

namespace fs = std::filesystem;

constexpr EnumName<RigDriver> kRigDriverNames[] = {
    {RigDriver::kSim, "sim"}, {RigDriver::kSerial, "serial"}, {RigDriver::kEmulator, "hil"}};

const char* to_string(RigDriver driver) {
  return enum_name(kRigDriverNames, driver, "sim");
}

RigDriver rig_driver_from_string(const std::string& name) {
  if (name == "emulator") return RigDriver::kEmulator;
  if (const auto driver = enum_from_name(kRigDriverNames, name)) return *driver;
  throw InvalidArgument("execute: driver '" + name + "': expected " +
                        enum_names_text(kRigDriverNames) + " (or emulator, the same as hil)");
}

const char* controller_location(RigDriver driver) {
  return driver == RigDriver::kSim ? "host" : "device";
}

namespace {

// The firmware's mode for a controller kind.
std::uint8_t device_control(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::kOpenLoop:
      return proto::kControlOpenLoop;
    case ControllerKind::kPid:
      return proto::kControlPid;
    case ControllerKind::kHybrid:
      break;
  }
  return proto::kControlHybrid;
}

// The host's share of the hybrid controller on the device: the host hybrid controller's model
// feedforward (JointController::model_feedforward) for the plan's chain, nominal servo data and
// the payload from the grasp on.
class ModelFeedforward final : public DeviceFeedforward {
 public:
  ModelFeedforward(std::shared_ptr<const KinematicChain> chain, const ServoTable& servos)
      : controller_(std::move(chain), servos, ControllerSettings{}) {}
  void set_payload(double mass_kg, const Vec3& p_tip_com) override {
    controller_.set_payload(mass_kg, p_tip_com);
  }
  void compute(const VecX& q, const VecX& qd, const VecX& qdd, VecX& ff) override {
    ff = controller_.model_feedforward(q, qd, qdd);
  }

 private:
  JointController controller_;
};

// The firmware in the emulator on a simulated arm that starts where the plan starts; the
// emulation runs in real time behind a pty. The arm outlives the emulator that borrows it.
struct Emulator {
  std::unique_ptr<SimArm> arm;
#ifdef ARMKIT_EXECUTION_WITH_HIL
  std::unique_ptr<HilRig> mcu;
#endif
  std::string pty;  // real time: the emulator's pty; lockstep: ""
};

std::shared_ptr<Emulator> start_emulator(ExecutionRig& rig, const Plan& plan,
                                         const RigSettings& settings, const SimWorld& world) {
#ifdef ARMKIT_EXECUTION_WITH_HIL
  std::error_code ec;
  if (!fs::is_regular_file(settings.firmware, ec))
    throw FileError(settings.firmware.string() +
                    ": no firmware image; run `armkit firmware build` first");
  auto emu = std::make_shared<Emulator>();
  SimSettings ss;
  if (settings.noise_seed) ss.noise_seed = *settings.noise_seed;
  if (settings.as_built) ss = detail::as_built_emulator_settings(rig, plan, settings, ss);
  emu->arm =
      std::make_unique<SimArm>(rig.model, rig.servos, plan.joint_names, plan.tip_link, ss, world);
  emu->arm->set_positions(plan.segments.front().trajectory.knot_position(0));
  emu->arm->configure();
  emu->arm->activate();
  // The firmware's gripper pin drives the simulated gripper, with the plan's payloads (the link
  // carries no masses).
  HilSettings hs;
  hs.on_gripper = sim_arm_gripper(*emu->arm, hil_gripper_loads(plan));
  emu->mcu = std::make_unique<HilRig>(settings.firmware, *emu->arm, hs);
  // A drawn unit calibrated on the firmware before anything runs (not saved to the EEPROM).
  if (settings.as_built && settings.as_built->calibration == "joints") {
    DeviceCalibrationSettings cs;
    cs.save = false;
    detail::calibrate_with_gauge(*emu->mcu, *emu->arm, plan.joint_names, cs, 0.2, 1);
    // The unit stands where the nominal pulses put it: back to the start, as now calibrated.
    detail::move_emulated_arm(*emu->mcu, *emu->arm, plan.joint_names,
                              plan.segments.front().trajectory.knot_position(0));
  }
  if (settings.emulator_realtime) emu->pty = emu->mcu->start_realtime();
  return emu;
#else
  (void)rig;
  (void)plan;
  (void)settings;
  (void)world;
  throw InvalidArgument("execute --driver hil: this armkit is built without armkit::hil");
#endif
}

// The servo class of a servo data file that no joint uses: the gripper's (mega6's MG90S); none
// when there is not exactly one.
std::optional<ServoClass> gripper_servo(const fs::path& file) {
  namespace yaml = detail::yaml;
  const YAML::Node root = yaml::load_file(file);
  const YAML::Node classes = root["classes"], joints = root["joints"];
  if (!classes || !classes.IsMap() || !joints || !joints.IsMap()) return std::nullopt;
  std::set<std::string> used;
  for (const auto& kv : joints)
    if (kv.second.IsMap() && kv.second["class"]) used.insert(kv.second["class"].as<std::string>());
  std::optional<ServoClass> found;
  for (const auto& kv : classes) {
    const std::string name = kv.first.as<std::string>();
    if (used.count(name) || !kv.second.IsMap()) continue;
    if (found) return std::nullopt;  // more than one: which drives the gripper is not known
    const std::string ctx = "classes." + name;
    const std::string f = file.string();
    ServoClass c;
    c.name = name;
    c.source = kv.second["source"] ? kv.second["source"].as<std::string>() : f;
    // The file's units: kg·cm, s/60°, degrees.
    c.stall_torque = 0.0980665 * yaml::required_number(f, kv.second, "stall_torque_kgcm", ctx);
    c.no_load_speed =
        (std::numbers::pi / 3.0) / yaml::required_number(f, kv.second, "speed_s_per_60deg", ctx);
    c.travel = yaml::required_number(f, kv.second, "travel_deg", ctx) * std::numbers::pi / 180.0;
    found = c;
  }
  return found;
}

// The scenario of a plan: as the plan names it, else beside the plan file; none when absent.
std::optional<Scenario> scenario_of(const Plan& plan) {
  if (plan.scenario_file.empty()) return std::nullopt;
  fs::path p(plan.scenario_file);
  std::error_code ec;
  if (p.is_relative() && !fs::exists(p, ec)) p = fs::path(plan.source).parent_path() / p;
  if (!fs::is_regular_file(p, ec)) return std::nullopt;
  return load_scenario(p);
}

// The simulated arm's world: the scenario's scene and objects, its tool as the gripper; `note`
// says what it is.
SimWorld world_of(const Plan& plan, const fs::path& servo_file, bool servo_data,
                  std::string& note) {
  SimWorld w;
  const std::optional<Scenario> s = scenario_of(plan);
  if (!s) {
    note =
        "the plan names no scenario file that exists: the simulated arm has no objects, a held "
        "payload is a point mass at the tip";
    return w;
  }
  const std::optional<ServoClass> servo = servo_data ? gripper_servo(servo_file) : std::nullopt;
  SimGripper g = servo ? hobby_servo_gripper(*servo, plan.open_width) : default_parallel_gripper();
  g.X_tip_tcp = plan.X_tip_tcp;
  g.finger = s->gripper.finger;
  g.palm = s->gripper.palm;
  g.body = s->gripper.body;
  g.open_width = plan.open_width;
  g.closed_width = plan.closed_width;
  const double mu = g.pad_friction;
  w.surface_friction = mu;
  for (const auto& sh : s->scene) w.scene.push_back({sh.id, sh.geometry});
  for (const auto& o : s->objects)  // a massless object weighs a gram in the simulator
    w.objects.push_back({o.id, o.geometry, o.mass > 0 ? o.mass : 1e-3, mu});
  char text[512];
  std::snprintf(text, sizeof text,
                "the simulated arm works among %zu scene shapes and %zu loose objects of %s, "
                "held by contact alone (friction %.2f); gripper: %s%s",
                w.scene.size(), w.objects.size(), s->source_file.c_str(), mu, g.source.c_str(),
                g.body && g.body->type == GeometryType::kMesh
                    ? "; its mesh body is left out, the palm and fingers stand for it"
                    : "");
  note = text;
  w.gripper = std::move(g);
  return w;
}

}  // namespace

std::shared_ptr<DeviceFeedforward> make_model_feedforward(
    std::shared_ptr<const KinematicChain> chain, const ServoTable& servos) {
  return std::make_shared<ModelFeedforward>(std::move(chain), servos);
}

fs::path find_robot_file(const Plan& plan) {
  fs::path p(plan.robot_file);
  std::error_code ec;
  if (p.is_relative() && !fs::exists(p, ec)) {
    const fs::path beside = fs::path(plan.source).parent_path() / p;
    if (fs::exists(beside, ec)) return beside;
  }
  if (!fs::exists(p, ec))
    throw FileError((plan.source.empty() ? std::string("plan") : plan.source) + ": robot file '" +
                    plan.robot_file + "' not found");
  return p;
}

void check_execution_needs(const fs::path& robot_file, const RigSettings& settings) {
  if (settings.driver == RigDriver::kSerial && settings.port.empty())
    throw InvalidArgument("execute --driver serial: give the port, e.g. --port /dev/ttyACM0");
  std::error_code ec;
  if (settings.driver != RigDriver::kSim &&
      !fs::is_regular_file(robot_file.parent_path() / "servos.yaml", ec))
    throw FileError(robot_file.string() + ": no servos.yaml beside it; the " +
                    to_string(settings.driver) + " driver needs the servo data");
  if (settings.driver == RigDriver::kEmulator && !fs::is_regular_file(settings.firmware, ec))
    throw FileError(settings.firmware.string() +
                    ": no firmware image; run `armkit firmware build` first");
  detail::check_rig_unit(robot_file, settings);
}

ExecutionRig make_rig(const Plan& plan, const RigSettings& settings) {
  if (settings.driver == RigDriver::kSerial && settings.port.empty())
    throw InvalidArgument("execute --driver serial: give the port, e.g. --port /dev/ttyACM0");
  if (!(settings.velocity_margin > 0))
    throw InvalidArgument("make_rig: the velocity margin must be > 0");
  if (plan.segments.empty()) throw InvalidArgument("make_rig: the plan has no segments");
  ExecutionRig rig;
  rig.robot_file = find_robot_file(plan);
  detail::check_rig_unit(rig.robot_file, settings);
  rig.model = load_robot(rig.robot_file);
  const fs::path servo_file = rig.robot_file.parent_path() / "servos.yaml";
  std::error_code ec;
  const bool servo_data = fs::is_regular_file(servo_file, ec);
  if (!servo_data && settings.driver != RigDriver::kSim)
    throw FileError(rig.robot_file.string() + ": no servos.yaml beside it; the " +
                    to_string(settings.driver) + " driver needs the servo data");
  rig.chain = KinematicChain::extract(rig.model, plan.base_link, plan.tip_link, plan.X_tip_tcp);
  const std::string source = plan.source.empty() ? std::string("plan") : plan.source;
  if (rig.chain->variable_names() != plan.joint_names)
    throw InvalidArgument(source + ": the plan's joints are not the chain " + plan.base_link +
                          " → " + plan.tip_link + " of " + rig.robot_file.string());
  if (servo_data) {
    rig.servos = load_servo_table(servo_file);
  } else {
    rig.servos = industrial_drive_table(*rig.model, plan.joint_names);
    char note[256];
    std::snprintf(note, sizeof note,
                  "no servos.yaml beside %s: the simulated arm has industrial joint drives "
                  "(position loop %.0f Hz, velocity loop %.0f Hz, within the URDF's effort and "
                  "velocity limits), the host streams the reference",
                  rig.robot_file.filename().string().c_str(), kDefaultDriveBandwidthHz,
                  4.0 * kDefaultDriveBandwidthHz);
    rig.drive_note = note;
  }
  ControllerSettings cs;
  cs.kind = settings.controller;
  if (settings.driver == RigDriver::kSim) {
    SimSettings ss;
    if (settings.noise_seed) ss.noise_seed = *settings.noise_seed;
    if (!servo_data) {
      // The drives close the loops; every unit is the same drive.
      ss.drive = DriveModel::kIndustrial;
      ss.unit_variation = 0.0;
      cs.kind = ControllerKind::kOpenLoop;
    }
    VecX start = plan.segments.front().trajectory.knot_position(0);
    if (settings.as_built) ss = detail::as_built_sim_settings(rig, plan, settings, ss, start);
    auto arm = std::make_unique<SimArm>(rig.model, rig.servos, plan.joint_names, plan.tip_link, ss,
                                        world_of(plan, servo_file, servo_data, rig.world_note));
    arm->set_positions(start);
    rig.simulated_arm = arm.get();
    rig.hardware = std::move(arm);
    rig.controller_kind = cs.kind;
  } else {
    // The firmware runs the controller asked for at 1 kHz on its pots; the host streams the
    // reference (its own controller open loop) and, for hybrid, the model feedforward.
    cs.kind = ControllerKind::kOpenLoop;
    rig.controller_kind = settings.controller;
    SerialDriverSettings ds;
    ds.port = settings.port;
    ds.baud = settings.baud;
    ds.device_control = device_control(settings.controller);
    ds.following = settings.device_following;
    if (settings.controller == ControllerKind::kHybrid)
      ds.feedforward = make_model_feedforward(rig.chain, rig.servos);
    if (settings.driver == RigDriver::kEmulator) {
      // The emulator's arm works among the scenario's objects; the firmware's gripper pin drives
      // its fingers (sim_arm_gripper).
      const auto emu = start_emulator(rig, plan, settings,
                                      world_of(plan, servo_file, servo_data, rig.world_note));
      rig.simulated_arm = emu->arm.get();
      ds.port = emu->pty;
      rig.backend = emu;
#ifdef ARMKIT_EXECUTION_WITH_HIL
      if (!settings.emulator_realtime) {
        rig.hardware =
            std::make_unique<HilLockstepDriver>(plan.joint_names, *emu->mcu, *emu->arm, ds);
      }
#endif
    }
    if (!rig.hardware) rig.hardware = std::make_unique<SerialDriver>(plan.joint_names, ds);
  }
  rig.driver = settings.driver;
  rig.controller_location = controller_location(settings.driver);
  rig.controller = std::make_unique<JointController>(rig.chain, rig.servos, cs);
  SafetyConfig sc = safety_config_for(*rig.model, rig.servos, plan.joint_names);
  for (auto& j : sc.joints) {
    j.velocity_max *= settings.velocity_margin;
    // On the device the firmware checks the following error (RigSettings::device_following).
    if (settings.driver != RigDriver::kSim)
      j.following_error_max = std::numeric_limits<double>::infinity();
  }
  rig.monitor = std::make_unique<SafetyMonitor>(sc);
  return rig;
}

ExecutionReport execute(const Plan& plan, ExecutionRig& rig, const ExecutorSettings& settings) {
  if (!rig.chain || !rig.hardware || !rig.controller)
    throw InvalidArgument("execute: the rig is incomplete (make it with make_rig)");
  SimArm* arm = rig.simulated_arm;
  std::optional<GraspMonitor> grasps;
  ExecutorSettings es = settings;
  if (arm != nullptr && arm->world().gripper) {
    GraspMonitorSettings gs;
    if (settings.payload_kg) gs.mass_kg = std::max(*settings.payload_kg, 1e-3);
    grasps.emplace(*arm, gs);
    es.observers.push_back(&*grasps);
    const SimGripper& g = *arm->world().gripper;
    // The gripper acts in the middle of the dwell: the half after it covers the fingers' full
    // travel and 0.1 s to settle.
    double close_s = 0.5 * g.open_width / g.speed_m_s;
    if (rig.driver != RigDriver::kSim) {
      // Over the link the firmware slews the pin (its full travel in 1/gripper_speed s) and the
      // command may need a second attempt when its frame is lost on the wire.
      const SerialDriverSettings link;
      close_s = std::max(close_s, 1.0 / link.gripper_speed) + link.ack_timeout_s;
    }
    es.gripper_s = std::max(es.gripper_s, 2.0 * (close_s + 0.1));
  }
  // An as-built unit: the true TCP on its own kinematics; after a kinematic calibration the host
  // runs the plan's TCP poses on its fitted model.
  if (rig.truth_chain && !es.truth_chain) es.truth_chain = rig.truth_chain;
  es.start_tolerance_rad = std::max(es.start_tolerance_rad, rig.start_tolerance_rad);
  std::optional<Plan> compensated;
  if (rig.plan_chain) compensated = compensate_plan(plan, *rig.plan_chain, *rig.chain);
  ExecutionReport report = execute_plan(compensated ? *compensated : plan, *rig.chain,
                                        *rig.hardware, *rig.controller, rig.monitor.get(), es);
  report.driver = to_string(rig.driver);
  report.controller = to_string(rig.controller_kind);
  report.controller_location = rig.controller_location;
  return report;
}

}  // namespace armkit
