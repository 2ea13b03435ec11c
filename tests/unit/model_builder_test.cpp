// RobotModelBuilder used directly: the structural checks it promises, and the derived quantities
// (lookups, limits, neutral configuration, tree order, mass) of the model it builds.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "armkit/model/moveit_scene.hpp"
#include "armkit/model/robot_model.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

using test::message_of;

constexpr double kInf = std::numeric_limits<double>::infinity();

Link make_link(const std::string& name, double mass = 0.0) {
  Link l;
  l.name = name;
  if (mass > 0.0) {
    Inertial in;
    in.mass = mass;
    in.inertia = Mat3::Identity() * 1e-3;
    l.inertial = in;
  }
  return l;
}

Joint make_joint(const std::string& name, JointType type, double lower = 0.0, double upper = 0.0) {
  Joint j;
  j.name = name;
  j.type = type;
  j.limits.lower = lower;
  j.limits.upper = upper;
  j.limits.velocity = 1.0;
  return j;
}

// A branching tree, with joints added children-first so that insertion order is not tree order:
//
//   base -j_torso (revolute)- torso -+- j_left (cont.) - left - j_left_tool (fixed) - left_tool
//                                    +- j_right (prism.) - right - j_right_wrist (rev.) - wrist
RobotModelPtr branching_tree() {
  RobotModelBuilder b("branchy", "code");
  b.add_link(make_link("wrist", 0.25));
  b.add_link(make_link("left_tool"));
  b.add_link(make_link("right", 0.5));
  b.add_link(make_link("left", 1.0));
  b.add_link(make_link("torso", 4.0));
  b.add_link(make_link("base", 10.0));
  b.add_joint(make_joint("j_right_wrist", JointType::kRevolute, -1.0, 3.0), "right", "wrist");
  b.add_joint(make_joint("j_left_tool", JointType::kFixed), "left", "left_tool");
  b.add_joint(make_joint("j_right", JointType::kPrismatic, 0.1, 0.5), "torso", "right");
  b.add_joint(make_joint("j_left", JointType::kContinuous), "torso", "left");
  b.add_joint(make_joint("j_torso", JointType::kRevolute, -2.0, 2.0), "base", "torso");
  return b.build();
}

TEST(RobotModelBuilder, LinkThatIsTheChildOfTwoJointsIsRejected) {
  RobotModelBuilder dut("twice", "arm.urdf");
  dut.add_link(make_link("base"), {"arm.urdf", 2});
  dut.add_link(make_link("link1"), {"arm.urdf", 3});
  dut.add_link(make_link("link2"), {"arm.urdf", 4});
  dut.add_joint(make_joint("j1", JointType::kFixed), "base", "link1", {}, {"arm.urdf", 5});
  dut.add_joint(make_joint("j2", JointType::kFixed), "link1", "link2", {}, {"arm.urdf", 6});
  dut.add_joint(make_joint("j3", JointType::kFixed), "base", "link2", {}, {"arm.urdf", 7});
  try {
    (void)dut.build();
    FAIL() << "expected ParseError";
  } catch (const ParseError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("arm.urdf:7: ", 0), 0u) << message;
    EXPECT_NE(message.find("joint 'j3'"), std::string::npos) << message;
    EXPECT_NE(message.find("link 'link2' is already the child of joint 'j2'"), std::string::npos)
        << message;
    EXPECT_EQ(e.where().line, 7);
  }
}

TEST(RobotModel, LinkAndJointLookups) {
  const auto dut = branching_tree();
  EXPECT_EQ(dut->link(dut->root_link()).name, "base");
  for (int i = 0; i < dut->num_links(); ++i) {
    EXPECT_EQ(dut->link_index(dut->link(i).name), i);
    EXPECT_EQ(dut->find_link(dut->link(i).name), i);
  }
  for (int i = 0; i < dut->num_joints(); ++i) EXPECT_EQ(dut->joint_index(dut->joint(i).name), i);
  EXPECT_EQ(dut->link(dut->link_index("wrist")).parent_joint, dut->joint_index("j_right_wrist"));
  EXPECT_EQ(dut->link(dut->link_index("base")).parent_joint, -1);

  EXPECT_FALSE(dut->find_link("tip").has_value());
  EXPECT_FALSE(dut->find_joint("j_tip").has_value());
  try {
    (void)dut->link_index("tip");
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("robot 'branchy'"), std::string::npos) << message;
    EXPECT_NE(message.find("no link named 'tip'"), std::string::npos) << message;
  }
  try {
    (void)dut->joint_index("j_tip");
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("no joint named 'j_tip'"), std::string::npos) << e.what();
  }
}

TEST(RobotModel, LimitsAndNeutralConfiguration) {
  const auto dut = branching_tree();
  // Positions are numbered in insertion order of the movable, non-mimic joints.
  ASSERT_EQ(dut->num_positions(), 4);
  std::vector<std::string> names;
  for (int ji : dut->position_joints()) names.push_back(dut->joint(ji).name);
  EXPECT_EQ(names, (std::vector<std::string>{"j_right_wrist", "j_right", "j_left", "j_torso"}));

  const VecX lower = dut->lower_limits();
  const VecX upper = dut->upper_limits();
  EXPECT_EQ(lower, (VecX(4) << -1.0, 0.1, -kInf, -2.0).finished());
  EXPECT_EQ(upper, (VecX(4) << 3.0, 0.5, kInf, 2.0).finished());

  const VecX neutral = dut->neutral_configuration();
  ASSERT_EQ(neutral.size(), 4);
  EXPECT_DOUBLE_EQ(neutral[0], 1.0);
  EXPECT_DOUBLE_EQ(neutral[1], 0.3);
  EXPECT_EQ(neutral[2], 0.0) << "continuous joints rest at 0";
  EXPECT_DOUBLE_EQ(neutral[3], 0.0);
  EXPECT_TRUE(neutral.allFinite());
  EXPECT_TRUE((neutral.array() >= lower.array()).all() && (neutral.array() <= upper.array()).all());
}

TEST(RobotModel, TopologicalJointsPutParentsBeforeChildren) {
  const auto dut = branching_tree();
  const std::vector<int>& topo = dut->topological_joints();
  ASSERT_EQ(topo.size(), static_cast<size_t>(dut->num_joints()));
  std::vector<int> sorted = topo;
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < dut->num_joints(); ++i) EXPECT_EQ(sorted[static_cast<size_t>(i)], i);

  // Every joint comes after the joint whose child is its parent link.
  for (size_t k = 0; k < topo.size(); ++k) {
    const Joint& j = dut->joint(topo[k]);
    SCOPED_TRACE(j.name);
    const int parent_joint = dut->link(j.parent_link).parent_joint;
    if (parent_joint < 0) {
      EXPECT_EQ(j.parent_link, dut->root_link());
      continue;
    }
    const auto at = std::find(topo.begin(), topo.end(), parent_joint);
    ASSERT_NE(at, topo.end());
    EXPECT_LT(static_cast<size_t>(at - topo.begin()), k);
  }
  EXPECT_EQ(dut->joint(topo.front()).name, "j_torso");

  // The links' child lists agree with the joints.
  for (int ji = 0; ji < dut->num_joints(); ++ji) {
    const auto& children = dut->link(dut->joint(ji).parent_link).child_joints;
    EXPECT_NE(std::find(children.begin(), children.end(), ji), children.end());
    EXPECT_EQ(dut->link(dut->joint(ji).child_link).parent_joint, ji);
  }
}

TEST(RobotModel, TotalMassSumsTheLinks) {
  const auto dut = branching_tree();
  EXPECT_DOUBLE_EQ(dut->total_mass(), 10.0 + 4.0 + 1.0 + 0.5 + 0.25);
  EXPECT_FALSE(dut->link(dut->link_index("left_tool")).inertial.has_value());

  RobotModelBuilder massless("massless");
  massless.add_link(make_link("only"));
  EXPECT_EQ(massless.build()->total_mass(), 0.0);
}

TEST(GeometryFactories, FillTheFieldsTheLoadersFill) {
  const Pose X = pose_from_xyz_rpy(Vec3(0.1, -0.2, 0.3), Vec3(0.0, 0.5, 0.0));
  const Geometry box = Geometry::box(Vec3(0.3, 0.2, 0.1), X);
  EXPECT_EQ(box.type, GeometryType::kBox);
  EXPECT_EQ(box.size, Vec3(0.3, 0.2, 0.1));
  EXPECT_TRUE(box.X_LG.isApprox(X));
  const Geometry cyl = Geometry::cylinder(0.05, 0.4);
  EXPECT_EQ(cyl.type, GeometryType::kCylinder);
  EXPECT_EQ(cyl.size, Vec3(0.05, 0.4, 0.0));  // (radius, length, 0), as the URDF loader writes it
  EXPECT_TRUE(cyl.X_LG.isApprox(Pose::Identity()));
  const Geometry ball = Geometry::sphere(0.07);
  EXPECT_EQ(ball.type, GeometryType::kSphere);
  EXPECT_EQ(ball.size, Vec3(0.07, 0.0, 0.0));
  const std::filesystem::path stl =
      std::filesystem::path(ARMKIT_TEST_SOURCE_DIR) / "tests" / "data" / "junk_mesh.stl";
  const Geometry mesh = Geometry::mesh(stl, Vec3(0.001, 0.001, 0.002), X);
  EXPECT_EQ(mesh.type, GeometryType::kMesh);
  EXPECT_EQ(mesh.mesh_uri, stl.string());
  EXPECT_EQ(mesh.mesh_path, std::filesystem::absolute(stl).lexically_normal().string());
  EXPECT_EQ(mesh.mesh_scale, Vec3(0.001, 0.001, 0.002));
  EXPECT_TRUE(mesh.X_LG.isApprox(X));
  // What the factories build passes the model builder's own checks.
  RobotModelBuilder b("r");
  Link l = make_link("base");
  l.collisions = {box, cyl, ball, mesh};
  b.add_link(l);
  EXPECT_EQ(b.build()->link(0).collisions.size(), 4u);
}

TEST(GeometryFactories, BadSizesAreClearErrors) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(message_of<InvalidArgument>([] { (void)Geometry::box(Vec3(0.3, 0.0, 0.1)); }),
            "Geometry::box: edge lengths must be positive, finite and at most 1000 m, found (0.3, "
            "0, 0.1)");
  EXPECT_EQ(message_of<InvalidArgument>([&] { (void)Geometry::box(Vec3(nan, 1, 1)); }),
            "Geometry::box: edge lengths must be positive, finite and at most 1000 m, found (nan, "
            "1, 1)");
  EXPECT_EQ(message_of<InvalidArgument>([] { (void)Geometry::box(Vec3(1, 1, 2000)); }),
            "Geometry::box: edge lengths must be positive, finite and at most 1000 m, found (1, 1, "
            "2000)");
  EXPECT_EQ(message_of<InvalidArgument>([] { (void)Geometry::cylinder(-0.1, 0.5); }),
            "Geometry::cylinder: radius and length must be positive, finite and at most 1000 m, "
            "found radius -0.1, length 0.5");
  EXPECT_EQ(message_of<InvalidArgument>([] { (void)Geometry::cylinder(0.1, kInf); }),
            "Geometry::cylinder: radius and length must be positive, finite and at most 1000 m, "
            "found radius 0.1, length inf");
  EXPECT_EQ(message_of<InvalidArgument>([] { (void)Geometry::sphere(0.0); }),
            "Geometry::sphere: radius must be positive, finite and at most 1000 m, found 0");
  Pose bad = Pose::Identity();
  bad.translation().x() = nan;
  EXPECT_EQ(message_of<InvalidArgument>([&] { (void)Geometry::sphere(0.1, bad); }),
            "Geometry::sphere: X_LG is not finite (NaN or inf)");
  EXPECT_EQ(message_of<InvalidArgument>([] { (void)Geometry::mesh(""); }),
            "Geometry::mesh: empty file name");
  EXPECT_EQ(message_of<InvalidArgument>([] { (void)Geometry::mesh("arm.stl", Vec3(1, -1, 1)); }),
            "Geometry::mesh: scale must be in (0, 1000] on every axis, found (1, -1, 1)");
  EXPECT_EQ(message_of<FileError>([] { (void)Geometry::mesh("no_such_dir/arm.stl"); }),
            "Geometry::mesh: no_such_dir/arm.stl: no such mesh file");
}

TEST(SceneObjectDescription, SingleHoldsOneShapeOnTheObjectFrame) {
  const Pose X_WO = pose_from_xyz_rpy(Vec3(0.5, 0.0, 0.2), Vec3(0.0, 0.0, 0.3));
  const Pose X_OG = pose_from_xyz_rpy(Vec3(0.0, 0.0, 0.05), Vec3::Zero());
  const auto dut =
      SceneObjectDescription::single("table", Geometry::box(Vec3(1.0, 0.6, 0.02), X_OG), X_WO);
  EXPECT_EQ(dut.id, "table");
  EXPECT_TRUE(dut.X_WO.isApprox(X_WO));
  ASSERT_EQ(dut.shapes.size(), 1u);
  EXPECT_EQ(dut.shapes[0].type, GeometryType::kBox);
  EXPECT_TRUE(dut.shapes[0].X_LG.isApprox(X_OG));
  EXPECT_TRUE(SceneObjectDescription::single("ball", Geometry::sphere(0.1))
                  .X_WO.isApprox(Pose::Identity()));
  EXPECT_EQ(message_of<InvalidArgument>(
                [] { (void)SceneObjectDescription::single("", Geometry::sphere(0.1)); }),
            "SceneObjectDescription::single: empty object id");
  Pose bad = Pose::Identity();
  bad.linear()(0, 0) = kInf;
  EXPECT_EQ(message_of<InvalidArgument>(
                [&] { (void)SceneObjectDescription::single("ball", Geometry::sphere(0.1), bad); }),
            "SceneObjectDescription::single: object 'ball': X_WO is not finite (NaN or inf)");
}

}  // namespace
}  // namespace armkit
