// The hot paths allocate nothing once their workspace exists: global operator new is counted, and
// malloc where Eigen's dynamic vectors are involved.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "alloc_counter.hpp"

#include "armkit/control/executor.hpp"
#include "armkit/kinematics/forward_kinematics.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

TEST(NoAllocation, ChainFkJacobianAndTreeFk) {
  const auto model = test::branchy();
  const auto chain = KinematicChain::extract(model, "base", "tool");
  ChainWorkspace ws(*chain);
  TreeWorkspace tws(*model);
  const VecX q = chain->neutral();
  const VecX qm = model->neutral_configuration();
  const long before = g_allocations.load();
  double sink = 0.0;
  for (int k = 0; k < 100; ++k) {
    forward_kinematics(*chain, ws, q);
    jacobian(*chain, ws, q, JacobianFrame::kWorld);
    jacobian(*chain, ws, q, JacobianFrame::kTool);
    forward_kinematics(*model, tws, qm);
    sink += ws.X_WT.translation().x() + ws.J(0, 0) + tws.X_RL.back().translation().x();
  }
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0) << "allocations in the hot path";
  EXPECT_TRUE(std::isfinite(sink));
  // The counter works: a vector allocates.
  std::vector<double>* v = new std::vector<double>(10);
  EXPECT_GT(g_allocations.load(), after);
  delete v;
}

// An arm that is exactly where it was commanded, one period late; no heap use once configured.
class PerfectArm final : public HardwareInterface {
 public:
  PerfectArm(std::vector<std::string> joints, const VecX& q0)
      : joints_(std::move(joints)), q_(q0) {}
  [[nodiscard]] const std::vector<std::string>& joint_names() const override { return joints_; }

 protected:
  void on_configure() override {}
  void on_activate() override {}
  void on_deactivate() override {}
  bool on_read(JointState& state) override {
    state.position = q_;
    return true;
  }
  bool on_write(const JointCommand& command, double) override {
    q_ = command.position;
    return true;
  }
  bool on_set_gripper(bool, double, const Vec3&) override { return true; }

 private:
  std::vector<std::string> joints_;
  VecX q_;
};

// Records the allocation counter at every control period.
class AllocationProbe final : public ExecutionObserver {
 public:
  void on_start(const Plan&, const KinematicChain&) override {
    counts.reserve(10000);
    mallocs.reserve(10000);
  }
  void on_period(const PeriodSample&, PeriodControl&) override {
    counts.push_back(g_allocations.load());
    mallocs.push_back(g_mallocs.load());
  }
  std::vector<long> counts, mallocs;
};

TEST(NoAllocation, TheExecutionLoopPerPeriod) {
  const auto model = test::branchy();
  const auto chain = KinematicChain::extract(model, "base", "l3");
  const std::vector<std::string> joints = chain->variable_names();
  const auto n = static_cast<Eigen::Index>(joints.size());
  ServoTable servos;
  for (const auto& j : joints) {
    ServoJoint s;
    s.joint = j;
    s.servo = {"test", "", 6.0, 2.0, 6.0, 2.0, 3e-6, 0.5e-3, 2.5e-3, 3.0, 0.06};
    servos.joints.push_back(s);
  }
  // Two straight segments, out and back (a0 + a1·τ per joint), a gripper event after each.
  Plan plan;
  plan.base_link = "base";
  plan.tip_link = "l3";
  plan.joint_names = joints;
  plan.success = true;
  const VecX q0 = VecX::Constant(n, 0.1), q1 = VecX::Constant(n, 0.4);
  for (const auto& [a, b] : {std::pair{q0, q1}, std::pair{q1, q0}}) {
    MatX c = MatX::Zero(n, 4);
    c.col(0) = a;
    c.col(1) = (b - a) / 1.5;
    PlanSegment seg;
    seg.kind = SegmentKind::kPath;
    seg.trajectory = CubicTrajectory(joints, (VecX(2) << 0.0, 1.5).finished(), c);
    plan.segments.push_back(seg);
  }
  plan.segments[0].event.type = GripperEvent::Type::kClose;
  plan.segments[0].event.link = "l3";
  plan.segments[0].event.mass = 0.1;
  plan.segments[1].event.type = GripperEvent::Type::kOpen;
  plan.segments[1].event.object = "box";
  PerfectArm arm(joints, q0);
  ControllerSettings cs;
  cs.kind = ControllerKind::kPid;
  JointController controller(chain, servos, cs);
  AllocationProbe probe;
  ExecutorSettings es;
  es.observers.push_back(&probe);
  const ExecutionReport r = execute_plan(plan, *chain, arm, controller, nullptr, es);
  ASSERT_TRUE(r.completed) << r.fault;
  ASSERT_EQ(static_cast<int>(probe.counts.size()), r.periods);
  ASSERT_GT(r.periods, 4000);  // 3 s of motion, the dwells and the gripper events
  EXPECT_EQ(r.places.size(), 1u);
  EXPECT_EQ(probe.counts.back() - probe.counts.front(), 0) << "allocations in the control loop";
  // Periods in which something called malloc (Eigen's vectors): only where a stop begins or ends
  // (its metrics), never in the periods between.
  int periods_with_malloc = 0;
  for (std::size_t k = 1; k < probe.mallocs.size(); ++k)
    if (probe.mallocs[k] != probe.mallocs[k - 1]) ++periods_with_malloc;
  EXPECT_LE(periods_with_malloc, static_cast<int>(plan.segments.size()) * 2)
      << "of " << r.periods << " periods; " << probe.mallocs.back() - probe.mallocs.front()
      << " mallocs";
  // The malloc counter works: a dynamic Eigen vector allocates.
  const long before = g_mallocs.load();
  const VecX v = VecX::Constant(100, 1.0);
  EXPECT_GT(g_mallocs.load(), before);
  EXPECT_EQ(v.sum(), 100.0);
}

}  // namespace
}  // namespace armkit
