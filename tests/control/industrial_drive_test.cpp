// The simulated arm's industrial joint drives (what a robot without a servos.yaml gets), on the
// mega6 model with its URDF limits.

#include <gtest/gtest.h>

#include <cmath>

#include "armkit/kinematics/forward_kinematics.hpp"
#include "armkit/model/load.hpp"
#include "armkit/sim/sim_arm.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

struct Arm {
  RobotModelPtr model = load_robot(test::source_dir() / "robots/mega6/mega6.urdf");
  std::vector<std::string> joints =
      KinematicChain::extract(model, "base_link", "tool0")->variable_names();
};

TEST(IndustrialDrive, TableComesFromTheUrdfLimits) {
  const Arm a;
  const ServoTable t = industrial_drive_table(*a.model, a.joints);
  ASSERT_EQ(t.joints.size(), a.joints.size());
  for (const auto& j : t.joints) {
    const Joint& mj = a.model->joint(a.model->joint_index(j.joint));
    EXPECT_DOUBLE_EQ(j.servo.stall_torque, mj.limits.effort) << j.joint;
    EXPECT_DOUBLE_EQ(j.servo.no_load_speed, 2.0 * mj.limits.velocity) << j.joint;
    EXPECT_EQ(j.servo.deadband, 0.0);
  }
  EXPECT_THROW((void)industrial_drive_table(*a.model, {"no_such_joint"}), InvalidArgument);
}

TEST(IndustrialDrive, HoldsAgainstGravityAndTracksARampWithinTheLimits) {
  const Arm a;
  SimSettings s;
  s.drive = DriveModel::kIndustrial;
  s.unit_variation = 0.0;
  SimArm arm(a.model, industrial_drive_table(*a.model, a.joints), a.joints, "tool0", s);
  VecX q = VecX::Zero(static_cast<Eigen::Index>(a.joints.size()));
  q[1] = 0.6;  // the shoulder forward: gravity loads it
  arm.set_positions(q);
  arm.configure();
  arm.activate();
  JointCommand c;
  c.position = q;
  for (int k = 0; k < 1000; ++k) ASSERT_TRUE(arm.write(c, 1e-3));
  TruthState t;
  ASSERT_TRUE(arm.truth(t));
  EXPECT_LT((t.position - q).cwiseAbs().maxCoeff(), 1e-3) << t.position.transpose();
  // A ramp of the shoulder at half its velocity limit: the error stays small, the torque within
  // the effort limit.
  const Joint& shoulder = a.model->joint(a.model->joint_index(a.joints[1]));
  const double v = 0.5 * shoulder.limits.velocity;
  double worst = 0.0, torque = 0.0;
  for (int k = 1; k <= 500; ++k) {
    c.position[1] = 0.6 - v * k * 1e-3;
    ASSERT_TRUE(arm.write(c, 1e-3));
    ASSERT_TRUE(arm.truth(t));
    worst = std::max(worst, std::abs(t.position[1] - c.position[1]));
    torque = std::max(torque, t.torque.cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 0.01);
  double effort = 0.0;
  for (const auto& j : a.joints)
    effort = std::max(effort, a.model->joint(a.model->joint_index(j)).limits.effort);
  EXPECT_LE(torque, effort + 1e-9);
}

}  // namespace
}  // namespace armkit
