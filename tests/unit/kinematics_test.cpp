// Forward kinematics and Jacobians against oracles: a plain tree FK written from the URDF
// definition, and central finite differences.

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "armkit/kinematics/forward_kinematics.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

// Oracle: link poses straight from X_PC = X_PJ · motion(axis, q), recursing to the root.
Pose oracle_link_pose(const RobotModel& m, int link, const VecX& q_model) {
  Pose X = Pose::Identity();
  while (m.link(link).parent_joint >= 0) {
    const Joint& j = m.joint(m.link(link).parent_joint);
    double v = 0.0;
    if (j.position_index >= 0) v = q_model[j.position_index];
    if (j.is_mimic())
      v = j.mimic.multiplier * q_model[m.joint(j.mimic.master).position_index] + j.mimic.offset;
    Pose M = Pose::Identity();
    if (j.type == JointType::kPrismatic) M.translation() = v * j.axis;
    if (j.type == JointType::kRevolute || j.type == JointType::kContinuous)
      M.linear() = Eigen::AngleAxisd(v, j.axis).toRotationMatrix();
    X = j.X_PJ * M * X;
    link = j.parent_link;
  }
  return X;
}

void expect_pose_near(const Pose& a, const Pose& b, double tol) {
  EXPECT_LE((a.translation() - b.translation()).cwiseAbs().maxCoeff(), tol);
  EXPECT_LE((a.linear() - b.linear()).cwiseAbs().maxCoeff(), tol);
}

struct ChainCase {
  const char* base;
  const char* tip;
};

class ChainTest : public ::testing::TestWithParam<ChainCase> {};

TEST_P(ChainTest, FkMatchesOracleOnRandomConfigurations) {
  const auto model = test::branchy();
  const Pose X_tcp = pose_from_xyz_rpy(Vec3(0.01, -0.02, 0.03), Vec3(0.1, 0.2, -0.3));
  const auto dut = KinematicChain::extract(model, GetParam().base, GetParam().tip, X_tcp);
  ChainWorkspace ws(*dut);
  TreeWorkspace tws(*model);
  std::mt19937_64 rng(7);
  const int b = model->link_index(GetParam().base), t = model->link_index(GetParam().tip);
  for (int k = 0; k < 200; ++k) {
    const VecX q = test::random_configuration(*dut, rng);
    const VecX qm = dut->to_model(q, model->neutral_configuration());
    const Pose expected =
        oracle_link_pose(*model, b, qm).inverse() * oracle_link_pose(*model, t, qm) * X_tcp;
    expect_pose_near(tcp_pose(*dut, ws, q), expected, 1e-12);
    // The tree FK gives the same link poses.
    forward_kinematics(*model, tws, qm);
    expect_pose_near(tws.X_RL[static_cast<size_t>(t)], oracle_link_pose(*model, t, qm), 1e-12);
  }
}

TEST_P(ChainTest, JacobianMatchesFiniteDifferences) {
  const auto model = test::branchy();
  const auto dut = KinematicChain::extract(model, GetParam().base, GetParam().tip,
                                           pose_from_xyz_rpy(Vec3(0, 0.05, 0.1), Vec3(0.3, 0, 0)));
  ChainWorkspace ws(*dut), ws2(*dut);
  std::mt19937_64 rng(11);
  const double h = 1e-6;
  for (int k = 0; k < 50; ++k) {
    const VecX q = test::random_configuration(*dut, rng);
    for (JacobianFrame frame : {JacobianFrame::kWorld, JacobianFrame::kTool}) {
      jacobian(*dut, ws, q, frame);
      const Pose X0 = ws.X_WT;
      for (int i = 0; i < dut->dof(); ++i) {
        VecX qp = q, qn = q;
        qp[i] += h;
        qn[i] -= h;
        const Pose Xp = tcp_pose(*dut, ws2, qp), Xn = tcp_pose(*dut, ws2, qn);
        Vec3 v = (Xp.translation() - Xn.translation()) / (2 * h);
        const Eigen::AngleAxisd aa(Xp.linear() * Xn.linear().transpose());
        Vec3 w = aa.axis() * aa.angle() / (2 * h);
        if (frame == JacobianFrame::kTool) {
          v = X0.linear().transpose() * v;
          w = X0.linear().transpose() * w;
        }
        EXPECT_LE((ws.J.col(i).head<3>() - v).norm(), 1e-7) << "column " << i;
        EXPECT_LE((ws.J.col(i).tail<3>() - w).norm(), 1e-7) << "column " << i;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Paths, ChainTest,
                         ::testing::Values(ChainCase{"base", "tool"},      // down only
                                           ChainCase{"base", "finger_b"},  // mimic, master off path
                                           ChainCase{"finger_a", "tool"},  // up then down
                                           ChainCase{"l3", "base"},        // up only
                                           ChainCase{"l1", "l5"}),         // starts mid-tree
                         [](const auto& param_info) {
                           return std::string(param_info.param.base) + "_to_" +
                                  param_info.param.tip;
                         });

// The tree FK turns two columns for an axis along ±x, ±y or ±z, skips the rotation at zero
// angle and the origin's rotation product where it has none: a chain with every such axis, a
// generic one, rotated and plain origins, against the oracle, zero angles included.
TEST(TreeFk, EveryAxisKindMatchesTheOracle) {
  RobotModelBuilder b("axes", "code");
  Link root;
  root.name = "l0";
  b.add_link(root);
  const Vec3 axes[] = {Vec3::UnitX(),
                       -Vec3::UnitX(),
                       Vec3::UnitY(),
                       -Vec3::UnitY(),
                       Vec3::UnitZ(),
                       -Vec3::UnitZ(),
                       Vec3(0.3, -0.5, 0.8).normalized()};
  for (int i = 0; i < 7; ++i) {
    Link l;
    l.name = "l" + std::to_string(i + 1);
    b.add_link(l);
    Joint j;
    j.name = "j" + std::to_string(i + 1);
    j.type = i == 6 ? JointType::kContinuous : JointType::kRevolute;
    j.axis = axes[i];
    j.X_PJ = i % 2 == 0 ? pose_from_xyz_rpy(Vec3(0.1, 0.02 * i, 0.05), Vec3(0.0, 0.0, 0.0))
                        : pose_from_xyz_rpy(Vec3(0.0, 0.1, 0.03 * i), Vec3(0.4, -0.2, 0.7));
    j.limits.lower = -3.0;
    j.limits.upper = 3.0;
    j.limits.velocity = 1.0;
    b.add_joint(j, "l" + std::to_string(i), l.name);
  }
  const auto model = b.build();
  TreeWorkspace ws(*model);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int k = 0; k < 300; ++k) {
    VecX q(model->num_positions());
    for (int i = 0; i < q.size(); ++i) q[i] = (k + i) % 4 == 0 ? 0.0 : u(rng);
    forward_kinematics(*model, ws, q);
    for (int l = 0; l < model->num_links(); ++l)
      expect_pose_near(ws.X_RL[static_cast<size_t>(l)], oracle_link_pose(*model, l, q), 1e-12);
  }
}

// The rigid FK poses the rigid roots only, with the fixed joints between two movable ones folded
// into one origin: runs of rotated fixed joints, a fixed branch off the root, prismatic and mimic
// joints, against the oracle.
TEST(TreeFk, RigidRootsMatchTheOracle) {
  RobotModelBuilder b("rigid", "code");
  auto link = [&](const std::string& name) {
    Link l;
    l.name = name;
    b.add_link(l);
  };
  auto joint = [&](const std::string& name, JointType type, const std::string& parent,
                   const std::string& child, const Vec3& xyz, const Vec3& rpy,
                   const std::string& master = {}) {
    Joint j;
    j.name = name;
    j.type = type;
    j.axis = type == JointType::kPrismatic ? Vec3(0.6, 0.0, 0.8) : Vec3::UnitZ();
    j.X_PJ = pose_from_xyz_rpy(xyz, rpy);
    j.limits.lower = -2.0;
    j.limits.upper = 2.0;
    j.limits.velocity = 1.0;
    if (!master.empty()) j.mimic.multiplier = -0.5, j.mimic.offset = 0.1;
    b.add_joint(j, parent, child, master);
  };
  for (const char* n :
       {"base", "plate", "arm", "arm_cover", "arm_tip", "slider", "finger", "camera"})
    link(n);
  joint("mount", JointType::kFixed, "base", "plate", Vec3(0, 0, 0.1), Vec3(0.3, 0, 0));
  joint("shoulder", JointType::kRevolute, "plate", "arm", Vec3(0.05, 0, 0.2), Vec3(0, 0.4, 0));
  joint("cover", JointType::kFixed, "arm", "arm_cover", Vec3(0.3, 0.1, 0), Vec3(0.1, 0.2, 0.3));
  joint("tip", JointType::kFixed, "arm_cover", "arm_tip", Vec3(0, 0.2, 0.1), Vec3(-0.5, 0, 0.9));
  joint("slide", JointType::kPrismatic, "arm_tip", "slider", Vec3(0.1, 0, 0), Vec3(0, 0, 0));
  joint("finger_joint", JointType::kRevolute, "slider", "finger", Vec3(0, 0.02, 0),
        Vec3(0.2, 0.2, 0.2), "shoulder");
  joint("camera_mount", JointType::kFixed, "base", "camera", Vec3(1, 0, 1), Vec3(0, 1, 0));
  const auto model = b.build();
  TreeWorkspace ws(*model);
  EXPECT_EQ(ws.rigid_steps.size(), 3u);  // shoulder, slide, finger_joint
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int k = 0; k < 200; ++k) {
    VecX q(model->num_positions());
    for (int i = 0; i < q.size(); ++i) q[i] = k % 5 == 0 ? 0.0 : u(rng);
    forward_kinematics_rigid(*model, ws, q);
    for (int l = 0; l < model->num_links(); ++l) {
      const int r = model->rigid_root(l);
      if (r != l) continue;
      expect_pose_near(ws.X_RL[static_cast<size_t>(r)], oracle_link_pose(*model, r, q), 1e-12);
    }
  }
}

TEST(KinematicChain, VariablesAreTheIndependentJointsOnThePath) {
  const auto model = test::branchy();
  const auto dut = KinematicChain::extract(model, "base", "finger_b");
  const std::vector<std::string> expected{"j1", "j2", "j3", "slide", "spin", "finger_a_joint"};
  EXPECT_EQ(dut->variable_names(), expected);
  EXPECT_TRUE(dut->is_continuous(4));
  EXPECT_TRUE(dut->is_prismatic(3));
  EXPECT_TRUE(dut->within_limits(dut->neutral()));
  VecX out = dut->neutral();
  out[0] = 3.5;
  EXPECT_FALSE(dut->within_limits(out));
}

TEST(KinematicChain, MimicFollowsItsMaster) {
  // finger_b moves along -y by the same amount finger_a moves along +y.
  const auto model = test::branchy();
  const auto a = KinematicChain::extract(model, "l5", "finger_a");
  const auto b = KinematicChain::extract(model, "l5", "finger_b");
  ChainWorkspace wa(*a), wb(*b);
  VecX q(1);
  q << 0.03;
  EXPECT_NEAR(tcp_pose(*a, wa, q).translation().y(), 0.03, 1e-15);
  EXPECT_NEAR(tcp_pose(*b, wb, q).translation().y(), -0.03, 1e-15);
}

TEST(KinematicChain, MapsChainVariablesToModelPositionsByJoint) {
  const auto model = test::branchy();
  const auto dut = KinematicChain::extract(model, "l2", "finger_b");
  const std::vector<std::string> names{"j3", "slide", "spin", "finger_a_joint"};
  ASSERT_EQ(dut->variable_names(), names);
  // Every model position holds a distinct value, so a wrong index shows.
  const int n = model->num_positions();
  VecX q_model(n);
  for (int p = 0; p < n; ++p) q_model[p] = 10.0 + p;
  auto position_of = [&](const std::string& joint) {
    const auto& pj = model->position_joints();
    for (int p = 0; p < n; ++p)
      if (model->joint(pj[static_cast<size_t>(p)]).name == joint) return p;
    ADD_FAILURE() << joint << " has no position";
    return -1;
  };
  const VecX q = dut->from_model(q_model);
  ASSERT_EQ(q.size(), 4);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(q[i], q_model[position_of(names[static_cast<size_t>(i)])])
        << names[static_cast<size_t>(i)];
    EXPECT_EQ(dut->model_positions()[static_cast<size_t>(i)],
              position_of(names[static_cast<size_t>(i)]));
  }
  const VecX q_chain = (VecX(4) << -1.0, -2.0, -3.0, -4.0).finished();
  const VecX full = dut->to_model(q_chain, q_model);
  for (int p = 0; p < n; ++p) {
    const std::string joint = model->joint(model->position_joints()[static_cast<size_t>(p)]).name;
    const auto it = std::find(names.begin(), names.end(), joint);
    const double expected = it == names.end() ? q_model[p] : q_chain[it - names.begin()];
    EXPECT_EQ(full[p], expected) << joint;
  }
  EXPECT_EQ(dut->from_model(full), q_chain);
  // The in-place forms give the same answers.
  VecX in_place = q_model;
  dut->write_into_model(q_chain, in_place);
  EXPECT_EQ(in_place, full);
  VecX read(4);
  dut->read_from_model(full, read);
  EXPECT_EQ(read, q_chain);
}

TEST(KinematicChain, WrongSizedConfigurationsAreClearErrors) {
  const auto model = test::branchy();
  const auto dut = KinematicChain::extract(model, "l2", "finger_b");
  auto message_of = [](auto&& f) {
    try {
      f();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    ADD_FAILURE() << "expected InvalidArgument";
    return std::string();
  };
  const VecX q_model = model->neutral_configuration();
  EXPECT_EQ(message_of([&] { (void)dut->to_model(VecX::Zero(3), q_model); }),
            "KinematicChain::to_model: the chain l2 -> finger_b has 4 variables, q_chain has 3 "
            "values");
  EXPECT_EQ(message_of([&] { (void)dut->to_model(VecX::Zero(4), VecX::Zero(5)); }),
            "KinematicChain::to_model: the model 'branchy' has 6 positions, q_model has 5 values");
  EXPECT_EQ(
      message_of([&] { (void)dut->from_model(VecX::Zero(7)); }),
      "KinematicChain::from_model: the model 'branchy' has 6 positions, q_model has 7 values");
  VecX small(2), full = q_model;
  EXPECT_EQ(message_of([&] { dut->read_from_model(full, small); }),
            "KinematicChain::read_from_model: the chain l2 -> finger_b has 4 variables, q_chain "
            "has 2 values");
  EXPECT_EQ(message_of([&] { dut->write_into_model(VecX::Zero(4), small); }),
            "KinematicChain::write_into_model: the model 'branchy' has 6 positions, q_model has 2 "
            "values");
}

TEST(KinematicChain, BadLinksAreClearErrors) {
  const auto model = test::branchy();
  try {
    (void)KinematicChain::extract(model, "base", "nope");
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("no link named 'nope'"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)KinematicChain::extract(model, "l2", "l2"), InvalidArgument);
}

}  // namespace
// A turntable (z) carrying a 0.3 m arm with an elbow (y) and a 0.2 m forearm: the TCP is at most
// 0.3 + 0.2 cos(q2) from the base axis, 0.5 m at q2 = 0, which the samples come within 1e-6 of.
TEST(SampledReach, IsTheLargestDistanceFromTheFirstAxis) {
  const auto model = load_urdf_string(R"(<robot name="reach">
  <link name="base"/><link name="arm"/><link name="forearm"/><link name="tcp"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="1"/></joint>
  <joint name="j2" type="revolute"><parent link="arm"/><child link="forearm"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="t" type="fixed"><parent link="forearm"/><child link="tcp"/><origin xyz="0.2 0 0"/></joint>
</robot>)",
                                      "reach.urdf");
  const auto chain = KinematicChain::extract(model, "base", "tcp");
  const double reach = sampled_reach(*chain);
  EXPECT_LE(reach, 0.5 + 1e-12);
  EXPECT_NEAR(reach, 0.5, 1e-6);
  EXPECT_LE(sampled_reach(*chain, 100), reach);  // the first 100 of the same draws
  EXPECT_EQ(sampled_reach(*chain, 0), 0.0);
}

}  // namespace armkit
