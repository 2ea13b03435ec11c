// The simulated arm, the controllers and the executor on the shipped mega6 (label: files).

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <deque>
#include <fstream>
#include <nlohmann/json.hpp>

#include "alloc_counter.hpp"
#include "armkit/control/controller.hpp"
#include "armkit/control/executor.hpp"
#include "armkit/core/error.hpp"
#include "armkit/execution/rig.hpp"
#include "armkit/kinematics/statics.hpp"
#include "armkit/model/load.hpp"
#include "armkit/plan/plan.hpp"
#include "armkit/plan/plan_io.hpp"
#include "armkit/sim/as_built.hpp"
#include "armkit/sim/calibration.hpp"
#include "armkit/sim/sim_arm.hpp"
#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"
#include "armkit/trajectory/spline_timing.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct Mega6 {
  RobotModelPtr model = load_robot(test::source_dir() / "robots/mega6/mega6.urdf");
  ServoTable servos = load_servo_table(test::source_dir() / "robots/mega6/servos.yaml");
  std::shared_ptr<const KinematicChain> chain =
      KinematicChain::extract(model, "base_link", "tool0");
  std::vector<std::string> joints = chain->variable_names();
};

const Mega6& mega6() {
  static const Mega6 m;
  return m;
}

// The simulated arm's ground truth now.
TruthState truth_of(const SimArm& arm) {
  TruthState t;
  EXPECT_TRUE(arm.truth(t));
  return t;
}

// Runs the arm with a constant command for `seconds`.
void hold(SimArm& arm, const VecX& command, double seconds) {
  JointCommand c;
  c.position = command;
  for (double t = 0; t < seconds; t += 1e-3) ASSERT_TRUE(arm.write(c, 1e-3));
}

TEST(SimArm, BuildsMjcfFromTheModel) {
  const auto& m = mega6();
  SimArm arm(m.model, m.servos, m.joints, "tool0");
  const std::string& x = arm.mjcf();
  for (const auto& j : m.joints) {
    EXPECT_NE(x.find("<joint name=\"" + j + "__gear\""), std::string::npos) << j;
    EXPECT_NE(x.find("<motor name=\"" + j + "\""), std::string::npos) << j;
  }
  EXPECT_NE(x.find("armature="), std::string::npos);
  EXPECT_NE(x.find("type=\"mesh\""), std::string::npos);  // collision meshes, ASCII STL converted
  EXPECT_NE(x.find("armkit_payload"), std::string::npos);
}

TEST(SimArm, StaticDroopMatchesTheServoModel) {
  // Holding against gravity, the servo's own loop needs an error e = band·τ/τ_stall (linear range,
  // outside the dead band); the backlash is already taken up on the loaded side at start.
  const auto& m = mega6();
  SimSettings s;
  s.pot_noise = false;
  SimArm arm(m.model, m.servos, m.joints, "tool0", s);
  VecX q = VecX::Zero(6);
  q[1] = -60 * kDeg;  // shoulder forward: a large gravity load
  arm.set_positions(q);
  arm.configure();
  arm.activate();
  hold(arm, q, 1.5);
  const auto truth = truth_of(arm);
  const auto& u = arm.units()[1];
  TreeWorkspace ws(*m.model);
  const VecX tau_g = gravity_torques(*m.model, ws, truth.position);
  EXPECT_NEAR(truth.torque[1], tau_g[1], 0.02 * std::abs(tau_g[1]) + u.friction);
  const double expected_error = u.band * tau_g[1] / u.stall_torque;
  EXPECT_NEAR(
      q[1] - truth.position[1], expected_error,
      0.15 * std::abs(expected_error) + 0.5 * u.deadband + u.friction / u.stall_torque * u.band);
}

TEST(SimArm, NoLoadSpeedWithoutGravity) {
  const auto& m = mega6();
  SimSettings s;
  s.gravity = 0.0;
  s.pot_noise = false;
  SimArm arm(m.model, m.servos, m.joints, "tool0", s);
  arm.configure();
  arm.activate();
  VecX cmd = VecX::Zero(6);
  cmd[0] = 80 * kDeg;  // base yaw, a long move at full duty
  double top = 0;
  JointCommand c;
  c.position = cmd;
  for (int k = 0; k < 300; ++k) {
    arm.write(c, 1e-3);
    top = std::max(top, truth_of(arm).velocity[0]);
  }
  // Terminal speed at full duty: ω = ω_no-load·(1 − friction/τ_stall) minus the servo's own
  // derivative braking, bounded by the no-load speed.
  const auto& u = arm.units()[0];
  EXPECT_LT(top, u.no_load_speed);
  EXPECT_GT(top, 0.85 * u.no_load_speed);
}

TEST(SimArm, PotReadingIsQuantisedAndPayloadAddsTorque) {
  const auto& m = mega6();
  SimSettings s;
  s.pot_noise = false;
  SimArm arm(m.model, m.servos, m.joints, "tool0", s);
  VecX q = VecX::Zero(6);
  q[1] = -60 * kDeg;
  arm.set_positions(q);
  arm.configure();
  arm.activate();
  hold(arm, q, 1.0);
  JointState js;
  ASSERT_TRUE(arm.read(js));
  for (int i = 0; i < 6; ++i) {
    const auto& cal = arm.units()[static_cast<size_t>(i)].calibration;
    const double counts = cal.adc(js.position[i]);
    EXPECT_NEAR(counts, std::round(counts), 1e-6) << i;
    EXPECT_NEAR(js.position[i], truth_of(arm).position[i], 0.5 * cal.adc_resolution() + 1e-9);
  }
  const double before = truth_of(arm).torque[1];
  ASSERT_TRUE(arm.set_gripper(true, 0.5, Vec3::Zero()));
  EXPECT_DOUBLE_EQ(arm.payload(), 0.5);
  hold(arm, q, 1.0);
  TreeWorkspace ws(*m.model);
  const VecX with = gravity_torques(*m.model, ws, truth_of(arm).position,
                                    {PointMass{m.model->link_index("tool0"), 0.5, Vec3::Zero()}});
  EXPECT_NEAR(truth_of(arm).torque[1], with[1], 0.03 * std::abs(with[1]) + arm.units()[1].friction);
  EXPECT_GT(std::abs(truth_of(arm).torque[1]), std::abs(before) + 0.5 * 9.8 * 0.1);
}

TEST(SimArm, RejectsBadInput) {
  const auto& m = mega6();
  EXPECT_THROW(SimArm(m.model, m.servos, {"base_yaw", "nope"}, "tool0"), InvalidArgument);
  try {
    SimArm arm(m.model, m.servos, m.joints, "no_such_link");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_link"), std::string::npos);
  }
  SimArm arm(m.model, m.servos, m.joints, "tool0");
  JointState js;
  EXPECT_THROW(arm.read(js), InvalidArgument);  // not active
  arm.configure();
  arm.activate();
  JointCommand c;
  c.position = VecX::Zero(5);
  EXPECT_THROW(arm.write(c, 1e-3), InvalidArgument);
  c.position = VecX::Constant(6, std::nan(""));
  EXPECT_THROW(arm.write(c, 1e-3), InvalidArgument);
}

TEST(Controller, ModelTorqueGravityMatchesStatics) {
  const auto& m = mega6();
  JointController ctl(m.chain, m.servos, {});
  std::mt19937_64 rng(7);
  TreeWorkspace ws(*m.model);
  const VecX zero = VecX::Zero(6);
  for (int k = 0; k < 50; ++k) {
    const VecX q = test::random_configuration(*m.chain, rng);
    ctl.set_payload(0.3, Vec3(0, 0, 0.02));
    const VecX tau = ctl.compute_model_torque(q, zero, zero);
    const VecX ref = gravity_torques(
        *m.model, ws, q, {PointMass{m.model->link_index("tool0"), 0.3, Vec3(0, 0, 0.02)}});
    EXPECT_LT((tau - ref).cwiseAbs().maxCoeff(), 1e-9) << k;
  }
}

TEST(Controller, InertiaTermMatchesFiniteDifferenceOfKineticEnergy) {
  // I_jj is the diagonal of the mass matrix plus the rotor: for a unit velocity on joint j only,
  // kinetic energy ½·I_jj; check the payload point-mass part against m·|v|² from the Jacobian.
  const auto& m = mega6();
  JointController ctl(m.chain, m.servos, {});
  VecX q(6);
  q << 0.2, -0.7, 0.9, 0.3, -0.4, 0.1;
  const VecX zero = VecX::Zero(6);
  ctl.set_payload(0.0, Vec3::Zero());
  const VecX g = ctl.compute_model_torque(q, zero, zero);
  ctl.set_payload(1.0, Vec3::Zero());
  const VecX g1 = ctl.compute_model_torque(q, zero, zero);
  ChainWorkspace cw(*m.chain);
  jacobian(*m.chain, cw, q);
  for (int j = 0; j < 6; ++j) {
    VecX acc = VecX::Zero(6);
    acc[j] = 1.0;
    ctl.set_payload(0.0, Vec3::Zero());
    const double i0 = ctl.compute_model_torque(q, zero, acc)[j] - g[j];
    ctl.set_payload(1.0, Vec3::Zero());
    const double i1 = ctl.compute_model_torque(q, zero, acc)[j] - g1[j];
    EXPECT_NEAR(i1 - i0, cw.J.col(j).head<3>().squaredNorm(), 1e-9) << j;
    EXPECT_GE(i0, ctl.servos()[static_cast<size_t>(j)].armature);
  }
}

TEST(Controller, KindsAndBadSettings) {
  EXPECT_EQ(controller_kind_from_string("pid"), ControllerKind::kPid);
  EXPECT_EQ(controller_kind_from_string("open-loop"), ControllerKind::kOpenLoop);
  try {
    controller_kind_from_string("lqr");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("open-loop, pid or hybrid"), std::string::npos);
  }
  ControllerSettings s;
  s.ki = -1;
  EXPECT_THROW(JointController(mega6().chain, mega6().servos, s), InvalidArgument);
}

TEST(Execution, RigDriverNames) {
  for (RigDriver d : {RigDriver::kSim, RigDriver::kSerial, RigDriver::kEmulator})
    EXPECT_EQ(rig_driver_from_string(to_string(d)), d) << to_string(d);
  EXPECT_STREQ(to_string(RigDriver::kEmulator), "hil");
  EXPECT_EQ(rig_driver_from_string("emulator"), RigDriver::kEmulator) << "the older name";
  EXPECT_STREQ(controller_location(RigDriver::kSim), "host");
  EXPECT_STREQ(controller_location(RigDriver::kSerial), "device");
  EXPECT_STREQ(controller_location(RigDriver::kEmulator), "device");
  try {
    rig_driver_from_string("Sim");
    FAIL() << "nothing thrown";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(
        e.what(),
        "execute: driver 'Sim': expected sim, serial or hil (or emulator, the same as hil)");
  }
}

// The shipped pick-and-place plan, planned once.
const Plan& pick_place() {
  static const Plan p = [] {
    const Scenario s = load_scenario(test::source_dir() / "scenarios/mega6/pick_place.yaml");
    const Plan plan = plan_scenario(s, {});
    EXPECT_TRUE(plan.success);
    return plan;
  }();
  return p;
}

// The simulated arm behind a link that delivers each reading `delay` periods late, as telemetry
// does, saying how late (age_s) or not; no ground truth, so the errors are taken on the readings.
class LateReadings : public HardwareInterface {
 public:
  LateReadings(SimArm& arm, int delay, bool say_age) : arm_(arm), delay_(delay), say_(say_age) {}
  const std::vector<std::string>& joint_names() const override { return arm_.joint_names(); }

 protected:
  void on_configure() override {
    if (arm_.state() == HardwareState::kUnconfigured) arm_.configure();
  }
  void on_activate() override {
    if (arm_.state() == HardwareState::kInactive) arm_.activate();
  }
  void on_deactivate() override { arm_.deactivate(); }
  bool on_read(JointState& state) override {
    JointState now;
    if (!arm_.read(now)) return false;
    readings_.push_back(now);
    if (static_cast<int>(readings_.size()) > delay_ + 1) readings_.pop_front();
    state = readings_.front();
    state.age_s = say_ ? (static_cast<double>(readings_.size()) - 1.0) * 1e-3 : 0.0;
    return true;
  }
  bool on_write(const JointCommand& command, double period_s) override {
    return arm_.write(command, period_s);
  }
  bool on_set_gripper(bool closed, double mass_kg, const Vec3& p_tip_com) override {
    return arm_.set_gripper(closed, mass_kg, p_tip_com);
  }

 private:
  SimArm& arm_;
  int delay_;
  bool say_;
  std::deque<JointState> readings_;
};

// The shipped plan on the simulated arm; with late_ms >= 0, behind LateReadings.
ExecutionReport run(ControllerKind kind, double payload, SafetyMonitor* monitor = nullptr,
                    int late_ms = -1, bool say_age = true) {
  const auto& m = mega6();
  const auto& plan = pick_place();
  const auto chain =
      KinematicChain::extract(m.model, plan.base_link, plan.tip_link, plan.X_tip_tcp);
  SimArm arm(m.model, m.servos, plan.joint_names, plan.tip_link);
  arm.set_positions(plan.segments.front().trajectory.knot_position(0));
  LateReadings late(arm, std::max(late_ms, 0), say_age);
  ControllerSettings cs;
  cs.kind = kind;
  JointController ctl(chain, m.servos, cs);
  ExecutorSettings es;
  es.payload_kg = payload;
  HardwareInterface& hw = late_ms >= 0 ? static_cast<HardwareInterface&>(late) : arm;
  return execute_plan(plan, *chain, hw, ctl, monitor, es);
}

TEST(Executor, PickAndPlaceOnTheSimulatedArm) {
  const auto& plan = pick_place();
  const auto hybrid = run(ControllerKind::kHybrid, 0.85);
  ASSERT_TRUE(hybrid.completed) << hybrid.fault;
  EXPECT_TRUE(hybrid.truth);
  EXPECT_EQ(hybrid.places.size(), 2u);
  EXPECT_EQ(hybrid.stops.size(), plan.segments.size());
  double planned = 0.5 + 0.5;  // preroll + final dwell at least
  for (const auto& s : plan.segments) planned += s.trajectory.duration();
  EXPECT_GT(hybrid.duration_s, planned);
  for (const auto& p : hybrid.places) EXPECT_LT(p.error_m.norm(), 0.005) << p.object;
  EXPECT_LT(hybrid.max_error_rad.maxCoeff(), 3 * kDeg);
  const auto open = run(ControllerKind::kOpenLoop, 0.85);
  ASSERT_TRUE(open.completed);
  EXPECT_LT(hybrid.ee_rms_mm, open.ee_rms_mm);
  EXPECT_LT(hybrid.rms_error_rad.norm(), open.rms_error_rad.norm());
  const std::string json = report_to_json(hybrid);
  const auto j = nlohmann::json::parse(json);
  EXPECT_EQ(j["format"], "armkit_execution");
  EXPECT_EQ(j["places"].size(), 2u);
}

TEST(Executor, FollowingErrorTripsTheMonitor) {
  const auto& m = mega6();
  SafetyConfig sc = safety_config_for(*m.model, m.servos, pick_place().joint_names, 0.1 * kDeg);
  for (auto& j : sc.joints) j.velocity_max *= 1.25;
  SafetyMonitor monitor(sc);
  const auto r = run(ControllerKind::kOpenLoop, 0.85, &monitor);
  EXPECT_FALSE(r.completed);
  EXPECT_NE(r.fault.find("following"), std::string::npos) << r.fault;
}

TEST(Executor, ALateReadingIsComparedWithTheReferenceOfItsMoment) {
  const auto kind = ControllerKind::kHybrid;
  const auto fresh = run(kind, 0.85, nullptr, 0, true);
  const auto said = run(kind, 0.85, nullptr, 20, true);
  const auto unsaid = run(kind, 0.85, nullptr, 20, false);
  for (const auto* r : {&fresh, &said, &unsaid}) {
    ASSERT_TRUE(r->completed) << r->fault;
    EXPECT_FALSE(r->truth);
  }
  EXPECT_EQ(fresh.reading_age_max_s, 0.0);
  EXPECT_NEAR(said.reading_age_max_s, 0.020, 1e-12);
  EXPECT_NEAR(said.reading_age_mean_s, 0.020, 1e-4);
  // Said, the late readings measure about what the fresh ones do (measured: 1.0° fresh, 0.85°
  // 20 ms late); unsaid, the lateness counts as error, and the PID, taking it for lag, drives the
  // arm ahead of the reference (2.3°).
  const double f = fresh.max_error_rad.maxCoeff(), s = said.max_error_rad.maxCoeff(),
               u = unsaid.max_error_rad.maxCoeff();
  EXPECT_LT(s, f + 1.0 * kDeg) << f / kDeg << "° " << s / kDeg << "°";
  EXPECT_GT(u, s + 1.0 * kDeg) << s / kDeg << "° " << u / kDeg << "°";
}

TEST(PlanFile, BadFilesGiveClearErrors) {
  auto message = [](const std::string& text) {
    try {
      plan_from_json(text, "bad.json");
    } catch (const ParseError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{\n  \"format\": \"armkit_plan\",\n  oops\n}").find("bad.json:3"),
            std::string::npos);
  EXPECT_NE(message("{\"format\": \"something\"}").find("not an armkit plan"), std::string::npos);
  EXPECT_NE(message("{\"format\": \"armkit_plan\", \"version\": 7}").find("version 7"),
            std::string::npos);
  EXPECT_NE(message("{\"format\": \"armkit_plan\", \"version\": 1, \"success\": false}")
                .find("did not succeed"),
            std::string::npos);
  // A valid plan with one knot of one segment short of a joint.
  const Scenario s = load_scenario(test::source_dir() / "scenarios/mega6/pick_place.yaml");
  const Plan& plan = pick_place();
  auto j = nlohmann::json::parse(plan_to_json(plan));
  j["segments"][2]["trajectory"]["positions"][3] = {0.1, 0.2};
  EXPECT_NE(message(j.dump()).find("segment 2: trajectory.positions[3]: expected 6 numbers"),
            std::string::npos)
      << message(j.dump());
  j = nlohmann::json::parse(plan_to_json(plan));
  j["segments"][4]["trajectory"]["durations"][2] = -0.5;
  EXPECT_NE(message(j.dump()).find("segment 4: trajectory.durations: expected numbers > 0"),
            std::string::npos);
  j = nlohmann::json::parse(plan_to_json(plan));
  j["limits"]["velocity"] = {1.0};
  EXPECT_NE(message(j.dump()).find("limits.velocity: expected 6 numbers, found 1"),
            std::string::npos);
  j = nlohmann::json::parse(plan_to_json(plan));
  j["version"] = 3;
  EXPECT_NE(message(j.dump()).find("plan version 3 is not supported (1 or 2)"), std::string::npos);
  j = nlohmann::json::parse(plan_to_json(plan));
  j["segments"][1]["gripper_event"] = {{"type", "squeeze"}};
  EXPECT_NE(message(j.dump()).find("squeeze"), std::string::npos);
  j = nlohmann::json::parse(plan_to_json(plan));
  j["segments"][3]["kind"] = "wander";
  EXPECT_NE(message(j.dump()).find("segment 3: kind 'wander'"), std::string::npos);
  j = nlohmann::json::parse(plan_to_json(plan));
  j["segments"][1]["gripper_event"]["link"] = "link3";
  EXPECT_NE(message(j.dump()).find("segment 1: gripper_event.link 'link3'"), std::string::npos);
  EXPECT_THROW(read_plan_file("/nonexistent/plan.json"), FileError);
}

// A plan made in code: out along a timed path and back, the gripper closing on a 0.3 kg object
// between the two and opening at the end. Nothing is read but the robot.
Plan plan_in_code() {
  const auto& m = mega6();
  const int n = static_cast<int>(m.joints.size());
  Plan p;
  p.robot_file = (test::source_dir() / "robots/mega6/mega6.urdf").string();
  p.base_link = "base_link";
  p.tip_link = "tool0";
  p.joint_names = m.joints;
  p.success = true;
  const SplineTimeParameterizer timing;
  TimingSettings ts;
  ts.velocity_scaling = 0.5;
  ts.acceleration_scaling = 0.5;
  p.limits = limits_from_chain(*m.chain);
  MatX out(n, 3), back(n, 3);
  out.col(0) << 0.0, 0.3, 0.6, 0.0, 0.5, 0.0;
  out.col(1) << 0.3, 0.5, 0.5, 0.2, 0.3, 0.2;
  out.col(2) << 0.6, 0.4, 0.8, -0.2, 0.5, -0.3;
  back.col(0) = out.col(2);
  back.col(1) = out.col(1);
  back.col(2) = out.col(0);
  for (const MatX* w : {&out, &back}) {
    const TimingResult tr = timing.compute(*w, p.limits, ts);
    EXPECT_TRUE(tr.ok());
    PlanSegment s;
    s.kind = SegmentKind::kPath;
    s.trajectory =
        CubicTrajectory(m.joints, tr.trajectory.knot_times(), tr.trajectory.coefficients());
    p.segments.push_back(std::move(s));
  }
  GripperEvent& close = p.segments[0].event;
  close.type = GripperEvent::Type::kClose;
  close.object = "weight";
  close.link = "tool0";
  close.mass = 0.3;
  close.X_LO.translation() = Vec3(0.0, 0.0, 0.02);
  GripperEvent& open = p.segments[1].event;
  open.type = GripperEvent::Type::kOpen;
  open.object = "weight";
  return p;
}

// Counts what an execution shows its observers.
class CountingObserver final : public ExecutionObserver {
 public:
  void on_start(const Plan& plan, const KinematicChain&) override {
    segments = plan.segments.size();
  }
  void on_period(const PeriodSample& s, PeriodControl&) override {
    if (periods > 0) {
      EXPECT_NEAR(s.time_s - last_t, s.period_s, 1e-12);
    }
    last_t = s.time_s;
    ++periods;
    if (s.moving) ++moving;
  }
  void on_stop_end(const StopSample&) override { ++stops; }
  void on_gripper(const PeriodSample&, const GripperEvent& e) override {
    (e.type == GripperEvent::Type::kClose ? closes : opens)++;
  }
  void on_finish(ExecutionReport&) override { finished = true; }
  std::size_t segments = 0;
  int periods = 0, moving = 0, stops = 0, closes = 0, opens = 0;
  double last_t = 0.0;
  bool finished = false;
};

TEST(Execution, APlanMadeInCodeRunsOnTheSimulatedArmWithoutAPlanFile) {
  const Plan plan = plan_in_code();
  ExecutionRig rig = make_rig(plan);  // the simulated arm, hybrid controller, safety monitor
  ASSERT_TRUE(rig.monitor);
  CountingObserver counter;
  ExecutorSettings es;
  es.observers.push_back(&counter);
  const ExecutionReport r = execute(plan, rig, es);
  ASSERT_TRUE(r.completed) << r.fault;
  EXPECT_TRUE(r.truth);
  EXPECT_EQ(r.stops.size(), 2u);
  ASSERT_EQ(r.places.size(), 1u);
  EXPECT_EQ(r.places[0].object, "weight");
  EXPECT_LT(r.places[0].error_m.norm(), 0.005);
  EXPECT_LT(r.max_error_rad.maxCoeff(), 3 * kDeg);
  // The observer added by the caller is called every period, at both stops and both events.
  EXPECT_EQ(counter.segments, 2u);
  EXPECT_EQ(counter.periods, r.periods);
  EXPECT_GT(counter.moving, 0);
  EXPECT_LT(counter.moving, counter.periods);
  EXPECT_EQ(counter.stops, 2);
  EXPECT_EQ(counter.closes, 1);
  EXPECT_EQ(counter.opens, 1);
  EXPECT_TRUE(counter.finished);
}

// Counts operator new and malloc between consecutive control periods, leaving out the periods in
// which a stop begins or ends or the gripper acts (their metrics and the payload change may
// allocate).
class AllocationsBetweenStops final : public ExecutionObserver {
 public:
  void on_period(const PeriodSample&, PeriodControl&) override {
    const long new_now = g_allocations.load(), malloc_now = g_mallocs.load();
    if (counting_) {
      allocations += new_now - last_new_;
      mallocs += malloc_now - last_malloc_;
      ++periods;
    }
    last_new_ = new_now;
    last_malloc_ = malloc_now;
    counting_ = true;
  }
  void on_stop_begin(const StopSample&) override { counting_ = false; }
  void on_stop_end(const StopSample&) override { counting_ = false; }
  void on_gripper(const PeriodSample&, const GripperEvent&) override { counting_ = false; }
  long allocations = 0, mallocs = 0;
  int periods = 0;

 private:
  bool counting_ = false;
  long last_new_ = 0, last_malloc_ = 0;
};

TEST(Execution, TheLoopOnTheSimulatedArmAllocatesNothingBetweenStops) {
  const Plan plan = plan_in_code();
  ExecutionRig rig = make_rig(plan);  // the simulated arm with ground truth, the safety monitor
  AllocationsBetweenStops probe;
  ExecutorSettings es;
  es.observers.push_back(&probe);
  const ExecutionReport r = execute(plan, rig, es);
  ASSERT_TRUE(r.completed) << r.fault;
  ASSERT_TRUE(r.truth);
  EXPECT_GT(probe.periods, r.periods / 2);
  EXPECT_EQ(probe.allocations, 0) << "operator new in " << probe.periods << " periods";
  EXPECT_EQ(probe.mallocs, 0) << "malloc in " << probe.periods << " periods";
  // The counters work: a vector allocates, a dynamic Eigen vector mallocs.
  const long news = g_allocations.load(), mallocs = g_mallocs.load();
  auto v = std::make_unique<std::vector<double>>(10);
  const VecX w = VecX::Constant(100, 1.0);
  EXPECT_GT(g_allocations.load(), news);
  EXPECT_GT(g_mallocs.load(), mallocs);
  EXPECT_EQ(v->size(), 10u);
  EXPECT_EQ(w.sum(), 100.0);
}

// Stops the execution at a given time, as a user's own watchdog would.
class StopAt final : public ExecutionObserver {
 public:
  explicit StopAt(double t) : t_(t) {}
  void on_period(const PeriodSample& s, PeriodControl& c) override {
    if (s.time_s < t_) return;
    c.stop = true;
    c.fault = "watchdog";
  }

 private:
  double t_;
};

TEST(Execution, AnObserverCanStopTheExecution) {
  const Plan plan = plan_in_code();
  ExecutionRig rig = make_rig(plan);
  StopAt stop(0.2);
  ExecutorSettings es;
  es.observers.push_back(&stop);
  const ExecutionReport r = execute(plan, rig, es);
  EXPECT_FALSE(r.completed);
  EXPECT_EQ(r.fault, "watchdog");
  EXPECT_NEAR(r.periods, 200, 1);
  EXPECT_TRUE(r.stops.empty());
}

TEST(Execution, APlanThatCannotRunIsRefusedWithTheReason) {
  auto message = [](const Plan& plan) {
    try {
      ExecutionRig rig = make_rig(plan);
      execute(plan, rig);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  Plan p = plan_in_code();
  p.segments[1].trajectory = p.segments[0].trajectory;  // starts where the first one started
  EXPECT_NE(message(p).find("segment 1: starts"), std::string::npos) << message(p);
  p = plan_in_code();
  p.segments[0].event.mass = std::nan("");
  EXPECT_NE(message(p).find("segment 0: gripper_event.mass_kg"), std::string::npos);
  p = plan_in_code();
  p.success = false;
  EXPECT_NE(message(p).find("did not succeed"), std::string::npos);
  p = plan_in_code();
  p.robot_file = "no_such_robot.urdf";
  EXPECT_NE(message(p).find("no_such_robot.urdf' not found"), std::string::npos);
  RigSettings serial;
  serial.driver = RigDriver::kSerial;
  try {
    make_rig(plan_in_code(), serial);
    ADD_FAILURE() << "a serial rig without a port";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("give the port"), std::string::npos);
  }
}

// Figure 4 of control-bench on the nominal arm: six joint-space waypoints timed by the spline at
// half the limits, 0.85 kg held from the start; the worst joint error of each controller (deg).
double figure4_worst_deg(ControllerKind kind) {
  const auto& m = mega6();
  MatX w(6, 6);
  w.col(0) << 0.0, 0.3, 0.6, 0.0, 0.5, 0.0;
  w.col(1) << 0.6, 0.7, 0.3, 0.4, 0.2, 0.5;
  w.col(2) << 0.9, 0.2, 0.9, -0.3, 0.6, -0.4;
  w.col(3) << 0.2, -0.1, 1.1, 0.2, -0.3, 0.3;
  w.col(4) << -0.6, 0.5, 0.5, -0.5, 0.4, -0.2;
  w.col(5) << 0.0, 0.3, 0.6, 0.0, 0.5, 0.0;
  TimingSettings ts;
  ts.velocity_scaling = 0.5;
  ts.acceleration_scaling = 0.5;
  const TimingResult tr = SplineTimeParameterizer().compute(w, limits_from_chain(*m.chain), ts);
  EXPECT_TRUE(tr.ok());
  const Plan path = path_plan("figure 4", "base_link", "tool0", m.joints, tr.trajectory);
  SimArm arm(m.model, m.servos, m.joints, "tool0");
  arm.set_positions(tr.trajectory.knot_position(0));
  arm.configure();
  arm.activate();
  arm.set_gripper(true, 0.85, Vec3::Zero());
  ControllerSettings cs;
  cs.kind = kind;
  JointController ctl(m.chain, m.servos, cs);
  ctl.set_payload(0.85, Vec3::Zero());
  ExecutorSettings es;
  es.preroll_s = 1.0;
  const ExecutionReport r = execute_plan(path, *m.chain, arm, ctl, nullptr, es);
  EXPECT_TRUE(r.completed) << r.fault;
  return r.max_error_rad.maxCoeff() / kDeg;
}

TEST(Control, ThePidFeedsTheReferenceHalfOfItsDerivativeForwardOnEveryJoint) {
  const auto& m = mega6();
  ControllerSettings cs;
  cs.kind = ControllerKind::kPid;
  cs.error_deadband_fraction = 100.0;  // no error the loop acts on: only the feedforward is left
  JointController ctl(m.chain, m.servos, cs);
  const auto n = static_cast<Eigen::Index>(m.joints.size());
  const VecX q = VecX::Constant(n, 0.2), qd = VecX::LinSpaced(n, -1.0, 1.5);
  ctl.reset(q);
  const VecX cmd = ctl.update(q, qd, VecX::Zero(n), q);
  // Light wrist servos (no measurement derivative) and heavy ones alike: Kd·θ̇_ref.
  for (Eigen::Index i = 0; i < n; ++i)
    EXPECT_NEAR(cmd[i], q[i] + cs.kd * qd[i], 1e-12) << m.joints[static_cast<std::size_t>(i)];
}

TEST(Control, PidTracksTheMultiPointPathWithinHalfThePapersFiveDegrees) {
  // With the reference half of Kd·de/dt on the heavy servos only, the light joints kept their
  // servos' own lag behind the moving reference: 3.1° at base_yaw. Hybrid stays below 1.5°.
  EXPECT_LT(figure4_worst_deg(ControllerKind::kPid), 2.5);
  EXPECT_LT(figure4_worst_deg(ControllerKind::kHybrid), 1.5);
}

TEST(Execution, AnAsBuiltUnitRunsOnItsOwnKinematicsCalibratedAsControlBenchDoes) {
  Plan plan = pick_place();  // the bare arm: the payload a point mass at the tip
  plan.scenario_file.clear();
  RigSettings rs;
  rs.controller = ControllerKind::kPid;
  rs.as_built = RigUnit{2, 1, "kinematic"};
  ExecutionRig rig = make_rig(plan, rs);
  ASSERT_TRUE(rig.truth_chain && rig.plan_chain);
  EXPECT_NE(rig.unit_note.find("as-built unit 2 of"), std::string::npos) << rig.unit_note;
  EXPECT_NE(&rig.chain->model(), rig.model.get());  // the host has the fitted model
  // The truth is control-bench's unit 2 (0-based 1) of seed 1: the same plant.
  const auto& m = mega6();
  const AsBuiltSpec spec =
      load_as_built_spec(test::source_dir() / "robots" / "mega6" / "as_built.yaml", m.servos);
  const AsBuiltArm a = as_built_arm(spec, m.model, m.servos, plan.joint_names, plan.tip_link, 1, 1,
                                    CalibrationLevel::kNone);
  const auto plant = KinematicChain::extract(a.plant_model, plan.base_link, plan.tip_link);
  const VecX q = plan.segments[0].trajectory.knot_position(1);
  ChainWorkspace w1(*plant), w2(*rig.truth_chain), w3(*rig.plan_chain);
  const Vec3 p_unit = tcp_pose(*plant, w1, q).translation();
  EXPECT_LT((tcp_pose(*rig.truth_chain, w2, q).translation() - p_unit).norm(), 1e-12);
  EXPECT_GT((tcp_pose(*rig.plan_chain, w3, q).translation() - p_unit).norm(), 1e-4);
  const ExecutionReport r = execute(plan, rig);
  ASSERT_TRUE(r.completed) << r.fault;
  ASSERT_EQ(r.places.size(), 2u);
  EXPECT_LT(r.places[0].error_m.norm(), 0.01);
  // Uncalibrated, the unit's horn offsets and geometry stay at the tool.
  rs.as_built->calibration = "none";
  ExecutionRig raw = make_rig(plan, rs);
  EXPECT_FALSE(raw.plan_chain);
  const ExecutionReport u = execute(plan, raw);
  ASSERT_TRUE(u.completed) << u.fault;
  ASSERT_EQ(u.places.size(), 2u);
  EXPECT_GT(u.places[0].error_m.norm(), 2 * r.places[0].error_m.norm());
  // What it needs is checked before anything runs.
  auto message = [&](const std::filesystem::path& robot, RigSettings s) {
    try {
      check_execution_needs(robot, s);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const auto urdf = test::source_dir() / "robots" / "mega6" / "mega6.urdf";
  RigSettings bad = rs;
  bad.as_built->unit = 0;
  EXPECT_NE(message(urdf, bad).find("--unit: expected 1..1000, got 0"), std::string::npos);
  bad = rs;
  bad.as_built->calibration = "full";
  EXPECT_NE(message(urdf, bad).find("expected kinematic, joints or none, got 'full'"),
            std::string::npos);
  bad = rs;
  bad.driver = RigDriver::kSerial;
  bad.port = "/dev/null";
  EXPECT_NE(message(urdf, bad).find("the serial driver has no as-built unit"), std::string::npos);
  EXPECT_NE(message(test::source_dir() / "tests" / "data" / "limits_sidecar" / "arm.urdf", rs)
                .find("an as-built unit is drawn from the robot's as_built.yaml"),
            std::string::npos);
}

TEST(Execution, TheRigExecutesAsTheHandBuiltOneDoes) {
  // make_rig builds what the command line built by hand before: the same report. (Without the
  // plan's scenario: with it the arm works among the scenario's objects, see below.)
  Plan plan = pick_place();
  plan.scenario_file.clear();
  RigSettings rs;
  rs.controller = ControllerKind::kHybrid;
  ExecutionRig rig = make_rig(plan, rs);
  ExecutorSettings es;
  es.payload_kg = 0.85;
  const auto a = execute(plan, rig, es);
  const auto& m = mega6();
  SafetyConfig sc = safety_config_for(*m.model, m.servos, plan.joint_names);
  for (auto& j : sc.joints) j.velocity_max *= 1.25;
  SafetyMonitor monitor(sc);
  const auto b = run(ControllerKind::kHybrid, 0.85, &monitor);
  ASSERT_TRUE(a.completed && b.completed);
  EXPECT_EQ(a.periods, b.periods);
  EXPECT_EQ(a.rms_error_rad, b.rms_error_rad);
  EXPECT_EQ(a.ee_max_mm, b.ee_max_mm);
  ASSERT_EQ(a.places.size(), b.places.size());
  for (std::size_t k = 0; k < a.places.size(); ++k)
    EXPECT_EQ(a.places[k].error_m, b.places[k].error_m);
  EXPECT_EQ(a.max_temperature_c, b.max_temperature_c);
}

TEST(Execution, TheRigHoldsTheScenariosObjectsByContact) {
  // The plan names its scenario: the simulated arm works among its table and cubes, the MG90S of
  // servos.yaml drives the printed gripper, the cubes are held by the fingers' friction alone.
  const Plan& plan = pick_place();
  ExecutionRig rig = make_rig(plan);
  ASSERT_NE(rig.simulated_arm, nullptr);
  const SimWorld& w = rig.simulated_arm->world();
  EXPECT_EQ(w.scene.size(), 1u);
  ASSERT_EQ(w.objects.size(), 2u);
  ASSERT_TRUE(w.gripper);
  EXPECT_NE(rig.world_note.find("MG90S"), std::string::npos) << rig.world_note;
  AllocationsBetweenStops probe;  // the contacts and the grasp monitor allocate nothing either
  ExecutorSettings es;
  es.observers.push_back(&probe);
  const ExecutionReport r = execute(plan, rig, es);
  ASSERT_TRUE(r.completed) << r.fault;
  EXPECT_GT(probe.periods, r.periods / 2);
  EXPECT_EQ(probe.allocations, 0);
  EXPECT_EQ(probe.mallocs, 0);
  EXPECT_EQ(r.drops, 0);
  ASSERT_EQ(r.places.size(), 2u);
  for (const auto& p : r.places) {
    EXPECT_EQ(p.grasp, "contact");
    ASSERT_TRUE(p.object_error_m) << p.object;
    EXPECT_LT(p.object_error_m->norm(), 0.003) << p.object;  // the target: 3 mm
  }
}

}  // namespace
}  // namespace armkit
