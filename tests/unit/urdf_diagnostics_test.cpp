// URDF loading: every kind of bad input is reported as "arm.urdf:LINE: <what was expected and
// found>", and valid files give the model the file describes (limits, frames, inertials, meshes,
// warnings). Each test builds its URDF as a string; the expected line is computed from that string.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "armkit/model/load.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();

using test::line_of;
using test::parse_error_of;

void expect_message(const std::string& message, const std::string& prefix,
                    std::initializer_list<std::string> words) {
  EXPECT_EQ(message.rfind(prefix, 0), 0u)
      << "message: " << message << "\nexpected prefix: " << prefix;
  for (const auto& w : words)
    EXPECT_NE(message.find(w), std::string::npos) << "message: " << message << "\nmissing: " << w;
}

// Loads `xml` as "arm.urdf" and checks that it fails at the line of `offending` with all `words`.
void expect_urdf_error(const std::string& xml, const std::string& offending,
                       std::initializer_list<std::string> words, const fs::path& base_dir = {},
                       const LoadOptions& options = {}) {
  const std::string prefix = "arm.urdf:" + std::to_string(line_of(xml, offending)) + ": ";
  const std::string message =
      parse_error_of([&] { (void)load_urdf_string(xml, "arm.urdf", base_dir, options); });
  expect_message(message, prefix, words);
}

// A folder under the system temp directory, removed with its contents at the end of the test.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("armkit_urdf_test_" + std::string(info->test_suite_name()) + "_" + info->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const fs::path& path() const { return path_; }

  // Writes `content` to `relative` (creating folders) and returns the absolute path.
  fs::path write(const fs::path& relative, const std::string& content) const {
    const fs::path p = path_ / relative;
    fs::create_directories(p.parent_path());
    std::ofstream out(p, std::ios::binary);
    out << content;
    return p;
  }

 private:
  fs::path path_;
};

// A valid arm: revolute, continuous and prismatic joints (3 positions), a fixed flange and a finger
// that mimics the prismatic joint. link1's inertial frame is yawed by 90°.
const std::string kArm = R"(<?xml version="1.0"?>
<robot name="arm3">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.1"/></geometry>
    </visual>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 1.5707963267948966"/>
      <mass value="1.5"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/>
    </inertial>
    <collision>
      <geometry><cylinder radius="0.05" length="0.3"/></geometry>
    </collision>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0.3 -0.2 0.1"/>
      <mass value="1"/>
      <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0005" izz="0.025"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.04"/></geometry>
    </visual>
  </link>
  <link name="slider">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="tool0"/>
  <link name="finger"/>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 2"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="1.5"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.3 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" velocity="2"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="link2"/>
    <child link="slider"/>
    <origin xyz="0.25 0 0" rpy="0 0.4 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" effort="100" velocity="0.5"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="slider"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
  <joint name="finger_joint" type="prismatic">
    <parent link="tool0"/>
    <child link="finger"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
    <mimic joint="slide" multiplier="0.5" offset="0.01"/>
  </joint>
</robot>
)";

// A two-link arm whose `JOINT` placeholder is replaced by the joint under test (parent base, child
// link1).
std::string one_joint(const std::string& joint) {
  return "<robot name=\"r\">\n"
         "  <link name=\"base\"/>\n"
         "  <link name=\"link1\"/>\n" +
         joint + "</robot>\n";
}

// ---- malformed documents ---------------------------------------------------------------------

TEST(UrdfDiagnostics, MalformedXmlNamesTheLineOfTheUnclosedTag) {
  const std::string xml = R"(<robot name="r">
  <link name="base">
    <visual>
      <geometry><box size="1 1 1"/></geometry>
  </link>
</robot>
)";
  // <visual> is never closed; the message points at it, not at the </link> that exposes it.
  expect_urdf_error(xml, "<visual>", {"malformed XML", "visual"});
}

// Empty, blank and binary files, and faults tinyxml2 reports by code, are put in words; no
// "ErrorID" or "XML_ERROR" reaches the user.
TEST(UrdfDiagnostics, EmptyBinaryAndMalformedFilesAreSaidInWords) {
  struct Case {
    std::string xml;
    std::string prefix;
    std::vector<std::string> words;
  };
  const std::vector<Case> cases{
      {"", "arm.urdf: ", {"the file is empty"}},
      {"  \n\t\n", "arm.urdf: ", {"the file is empty"}},
      {std::string("<robot name=\"r\">\n\x7f\x45\x4c\x46\x00\x01</robot>", 31),
       "arm.urdf:2: ",
       {"binary data", "not an XML text file"}},
      {"<robot name=\"r\">\n  <link name=\"a\">\n  <joint",
       "arm.urdf:3: ",
       {"not closed", "<joint>"}},
      {"<robot name=\"r\">\n  <link name=a/>\n</robot>\n", "arm.urdf:2: ", {"attribute", "<link>"}},
      {"<robot name=\"r\">\n  <link name=\"a\"></lnk>\n</robot>\n",
       "arm.urdf:2: ",
       {"closing tag", "<link>"}},
      {"<robot name=\"r\">\n<!-- open\n</robot>\n", "arm.urdf:2: ", {"comment", "-->"}},
  };
  for (const auto& c : cases) {
    const std::string message =
        parse_error_of([&] { (void)load_urdf_string(c.xml, "arm.urdf", {}, {}); });
    EXPECT_EQ(message.rfind(c.prefix, 0), 0u) << message;
    for (const auto& w : c.words) EXPECT_NE(message.find(w), std::string::npos) << message;
    EXPECT_EQ(message.find("ErrorID"), std::string::npos) << message;
    EXPECT_EQ(message.find("XML_ERROR"), std::string::npos) << message;
  }
}

TEST(UrdfDiagnostics, RootElementMustBeRobot) {
  const std::string xml = R"(<?xml version="1.0"?>
<!-- not a robot -->
<model name="r">
  <link name="base"/>
</model>
)";
  expect_urdf_error(xml, "<model", {"expected <robot> as the root element", "<model>"});
}

// ---- structure -------------------------------------------------------------------------------

TEST(UrdfDiagnostics, UnknownParentLink) {
  const std::string xml = one_joint(R"(  <joint name="elbow" type="fixed">
    <parent link="link9"/>
    <child link="link1"/>
  </joint>
)");
  expect_urdf_error(xml, "<joint name=\"elbow\"",
                    {"joint 'elbow'", "parent link 'link9' does not exist"});
}

TEST(UrdfDiagnostics, UnknownChildLink) {
  const std::string xml = one_joint(R"(  <joint name="elbow" type="fixed">
    <parent link="base"/>
    <child link="lnik1"/>
  </joint>
)");
  expect_urdf_error(xml, "<joint name=\"elbow\"",
                    {"joint 'elbow'", "child link 'lnik1' does not exist"});
}

TEST(UrdfDiagnostics, CycleOfJoints) {
  // a → b → c → a: every link has a parent, so there is no root.
  const std::string ring = R"(<robot name="r">
  <link name="a"/>
  <link name="b"/>
  <link name="c"/>
  <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="bc" type="fixed"><parent link="b"/><child link="c"/></joint>
  <joint name="ca" type="fixed"><parent link="c"/><child link="a"/></joint>
</robot>
)";
  expect_urdf_error(ring, "<joint name=\"ab\"", {"cycle"});

  // A root exists, but b ⇄ c is a cycle off to the side that the root never reaches.
  const std::string side = R"(<robot name="r">
  <link name="base"/>
  <link name="a"/>
  <link name="b"/>
  <link name="c"/>
  <joint name="base_a" type="fixed"><parent link="base"/><child link="a"/></joint>
  <joint name="bc" type="fixed"><parent link="b"/><child link="c"/></joint>
  <joint name="cb" type="fixed"><parent link="c"/><child link="b"/></joint>
</robot>
)";
  expect_urdf_error(side, "<link name=\"b\"", {"link 'b'", "cycle", "'base'"});
}

TEST(UrdfDiagnostics, TwoRootLinks) {
  const std::string xml = R"(<robot name="r">
  <link name="base"/>
  <link name="link1"/>
  <link name="table"/>
  <joint name="j1" type="fixed"><parent link="base"/><child link="link1"/></joint>
</robot>
)";
  expect_urdf_error(xml, "<link name=\"table\"", {"several root links", "'base'", "'table'"});
}

TEST(UrdfDiagnostics, DuplicateLinkName) {
  const std::string xml = R"(<robot name="r">
  <link name="base"/>
  <link name="link1"/>
  <link name="link1" />
  <joint name="j1" type="fixed"><parent link="base"/><child link="link1"/></joint>
</robot>
)";
  expect_urdf_error(xml, "<link name=\"link1\" />", {"duplicate link name 'link1'"});
}

TEST(UrdfDiagnostics, DuplicateJointName) {
  const std::string xml = R"(<robot name="r">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <joint name="j1" type="fixed"><parent link="base"/><child link="link1"/></joint>
  <joint name="j1" type="fixed" ><parent link="link1"/><child link="link2"/></joint>
</robot>
)";
  expect_urdf_error(xml, "<joint name=\"j1\" type=\"fixed\" >", {"duplicate joint name 'j1'"});
}

// ---- numbers ---------------------------------------------------------------------------------

TEST(UrdfDiagnostics, NanInOriginXyz) {
  const std::string xml = one_joint(R"(  <joint name="j1" type="fixed">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 nan 0" rpy="0 0 0"/>
  </joint>
)");
  expect_urdf_error(xml, "<origin",
                    {"joint 'j1'", "<origin xyz=", "expected finite numbers", "'nan'"});
}

TEST(UrdfDiagnostics, HugeOriginXyz) {
  // Lengths beyond 1000 m are errors: sizes near the largest double overflow the checker.
  const std::string xml = one_joint(R"(  <joint name="j1" type="fixed">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 1e308 0" rpy="0 0 0"/>
  </joint>
)");
  expect_urdf_error(xml, "<origin", {"joint 'j1'", "<origin xyz=", "'1e308' is beyond 1000"});
}

TEST(UrdfDiagnostics, InfInLimit) {
  const std::string xml = one_joint(R"(  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="inf" effort="1" velocity="1"/>
  </joint>
)");
  expect_urdf_error(xml, "<limit",
                    {"joint 'j1'", "<limit upper=", "expected finite numbers", "'inf'"});
}

TEST(UrdfDiagnostics, NonNumberInAxis) {
  const std::string xml = one_joint(R"(  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 abc 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
)");
  expect_urdf_error(xml, "<axis", {"joint 'j1'", "<axis xyz=", "'abc' is not a number"});
}

TEST(UrdfDiagnostics, WrongCountOfNumbers) {
  const std::string xml = one_joint(R"(  <joint name="j1" type="fixed">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="1 2"/>
  </joint>
)");
  expect_urdf_error(xml, "<origin", {"joint 'j1'", "expected 3 number(s), found 2"});
}

// ---- joint content ---------------------------------------------------------------------------

TEST(UrdfDiagnostics, LowerGreaterThanUpper) {
  const std::string xml = one_joint(R"(  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="1" upper="-1" effort="1" velocity="1"/>
  </joint>
)");
  expect_urdf_error(xml, "<joint name=\"j1\"",
                    {"joint 'j1'", "lower limit 1", "greater than upper limit -1"});
}

TEST(UrdfDiagnostics, ZeroAxis) {
  const std::string xml = one_joint(R"(  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
)");
  expect_urdf_error(xml, "<joint name=\"j1\"", {"joint 'j1'", "axis is zero", "non-zero"});
}

TEST(UrdfDiagnostics, RevoluteJointWithoutLimit) {
  const std::string xml = one_joint(R"(  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
  </joint>
)");
  expect_urdf_error(xml, "<joint name=\"j1\"", {"joint 'j1'", "revolute joint needs <limit"});
}

TEST(UrdfDiagnostics, FloatingJointIsNotSupported) {
  const std::string xml = one_joint(R"(  <joint name="free" type="floating">
    <parent link="base"/>
    <child link="link1"/>
  </joint>
)");
  expect_urdf_error(
      xml, "<joint name=\"free\"",
      {"joint 'free'", "'floating' is not supported", "revolute, continuous, prismatic or fixed"});
}

TEST(UrdfDiagnostics, UnknownJointType) {
  const std::string xml = one_joint(R"(  <joint name="j1" type="revolut">
    <parent link="base"/>
    <child link="link1"/>
  </joint>
)");
  expect_urdf_error(
      xml, "<joint name=\"j1\"",
      {"joint 'j1'", "unknown joint type 'revolut'", "revolute, continuous, prismatic or fixed"});
}

TEST(UrdfDiagnostics, MimicNamingAMissingJoint) {
  const std::string xml = R"(<robot name="r">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <joint name="j1" type="prismatic">
    <parent link="base"/><child link="link1"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="prismatic">
    <parent link="link1"/><child link="link2"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
    <mimic joint="ghost"/>
  </joint>
</robot>
)";
  expect_urdf_error(xml, "<joint name=\"j2\"",
                    {"joint 'j2'", "mimic", "'ghost'", "does not exist"});
}

TEST(UrdfDiagnostics, MimicOfAMimic) {
  const std::string xml = R"(<robot name="r">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <joint name="j1" type="prismatic">
    <parent link="base"/><child link="link1"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="prismatic">
    <parent link="link1"/><child link="link2"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
    <mimic joint="j1"/>
  </joint>
  <joint name="j3" type="prismatic">
    <parent link="link2"/><child link="link3"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
    <mimic joint="j2"/>
  </joint>
</robot>
)";
  expect_urdf_error(xml, "<joint name=\"j3\"", {"joint 'j3'", "master 'j2'", "not itself a mimic"});
}

// ---- link content ----------------------------------------------------------------------------

std::string one_link(const std::string& link_body) {
  return "<robot name=\"r\">\n  <link name=\"base\">\n" + link_body + "  </link>\n</robot>\n";
}

TEST(UrdfDiagnostics, NegativeMass) {
  const std::string xml = one_link(R"(    <inertial>
      <mass value="-1"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
)");
  expect_urdf_error(xml, "<link name=\"base\"", {"link 'base'", "mass must be >= 0 kg", "-1"});
}

TEST(UrdfDiagnostics, InertiaNotPositiveDefinite) {
  const std::string xml = one_link(R"(    <inertial>
      <mass value="1"/>
      <inertia ixx="-1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
)");
  expect_urdf_error(xml, "<link name=\"base\"",
                    {"link 'base'", "inertia is not positive definite", "principal moments -1"});
}

TEST(UrdfDiagnostics, MissingMeshFile) {
  TempDir dir;
  const std::string xml = one_link(R"(    <visual>
      <geometry><mesh filename="meshes/missing.stl"/></geometry>
    </visual>
)");
  LoadOptions strict;
  strict.require_meshes = true;
  expect_urdf_error(xml, "<mesh", {"link 'base'", "visual mesh 'meshes/missing.stl'", "not found"},
                    dir.path(), strict);

  LoadOptions lenient;
  lenient.require_meshes = false;
  const auto dut = load_urdf_string(xml, "arm.urdf", dir.path(), lenient);
  ASSERT_EQ(dut->link(0).visuals.size(), 1u);
  EXPECT_EQ(dut->link(0).visuals[0].type, GeometryType::kMesh);
  EXPECT_EQ(dut->link(0).visuals[0].mesh_uri, "meshes/missing.stl");
  EXPECT_EQ(dut->link(0).visuals[0].mesh_path, "");
}

TEST(UrdfDiagnostics, EmptyMeshFile) {
  TempDir dir;
  dir.write("meshes/empty.stl", "");
  ASSERT_EQ(fs::file_size(dir.path() / "meshes/empty.stl"), 0u);
  const std::string xml = one_link(R"(    <collision>
      <geometry><mesh filename="meshes/empty.stl"/></geometry>
    </collision>
)");
  expect_urdf_error(xml, "<mesh", {"link 'base'", "collision mesh 'meshes/empty.stl'", "empty"},
                    dir.path());

  LoadOptions lenient;
  lenient.require_meshes = false;
  const auto dut = load_urdf_string(xml, "arm.urdf", dir.path(), lenient);
  ASSERT_EQ(dut->link(0).collisions.size(), 1u);
  EXPECT_EQ(dut->link(0).collisions[0].mesh_path, "");
}

// ---- valid files -----------------------------------------------------------------------------

TEST(UrdfLoad, ValidArmHasTheJointsLimitsAndFramesOfTheFile) {
  const auto dut = load_urdf_string(kArm, "arm.urdf");
  EXPECT_EQ(dut->name(), "arm3");
  EXPECT_EQ(dut->num_links(), 6);
  EXPECT_EQ(dut->num_joints(), 5);
  EXPECT_EQ(dut->num_positions(), 3);
  EXPECT_EQ(dut->link(dut->root_link()).name, "base_link");
  EXPECT_EQ(dut->provenance().source_file, "arm.urdf");
  EXPECT_TRUE(dut->provenance().warnings.empty());

  const Joint& shoulder = dut->joint(dut->joint_index("shoulder"));
  EXPECT_EQ(shoulder.type, JointType::kRevolute);
  EXPECT_EQ(shoulder.limits.lower, -2.5);
  EXPECT_EQ(shoulder.limits.upper, 2.5);
  EXPECT_EQ(shoulder.limits.effort, 30.0);
  EXPECT_EQ(shoulder.limits.velocity, 1.5);
  EXPECT_EQ(shoulder.damping, 0.1);
  EXPECT_EQ(shoulder.friction, 0.2);
  EXPECT_TRUE(shoulder.axis.isApprox(Vec3::UnitZ(), 1e-15)) << "axis 0 0 2 is normalized";
  EXPECT_TRUE(shoulder.X_PJ.translation().isApprox(Vec3(0, 0, 0.1)));
  EXPECT_EQ(dut->link(shoulder.parent_link).name, "base_link");
  EXPECT_EQ(dut->link(shoulder.child_link).name, "link1");

  const Joint& elbow = dut->joint(dut->joint_index("elbow"));
  EXPECT_EQ(elbow.type, JointType::kContinuous);
  EXPECT_EQ(elbow.limits.lower, -kInf);
  EXPECT_EQ(elbow.limits.upper, kInf);
  EXPECT_EQ(elbow.limits.velocity, 2.0);
  const Mat3 Rx90 = Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitX()).toRotationMatrix();
  EXPECT_LT((elbow.X_PJ.linear() - Rx90).norm(), 1e-12);
  EXPECT_LT((elbow.X_PJ.translation() - Vec3(0.3, 0, 0)).norm(), 1e-15);

  const Joint& slide = dut->joint(dut->joint_index("slide"));
  EXPECT_EQ(slide.type, JointType::kPrismatic);
  EXPECT_EQ(slide.limits.lower, 0.0);
  EXPECT_EQ(slide.limits.upper, 0.2);

  const Joint& flange = dut->joint(dut->joint_index("flange"));
  EXPECT_EQ(flange.type, JointType::kFixed);
  EXPECT_EQ(flange.position_index, -1);

  const Joint& finger = dut->joint(dut->joint_index("finger_joint"));
  EXPECT_TRUE(finger.is_mimic());
  EXPECT_EQ(finger.mimic.master, dut->joint_index("slide"));
  EXPECT_EQ(finger.mimic.multiplier, 0.5);
  EXPECT_EQ(finger.mimic.offset, 0.01);
  EXPECT_EQ(finger.position_index, -1);

  EXPECT_EQ(dut->position_joints(),
            (std::vector<int>{dut->joint_index("shoulder"), dut->joint_index("elbow"),
                              dut->joint_index("slide")}));
  EXPECT_EQ(dut->lower_limits(), (VecX(3) << -2.5, -kInf, 0.0).finished());
  EXPECT_EQ(dut->upper_limits(), (VecX(3) << 2.5, kInf, 0.2).finished());
  EXPECT_DOUBLE_EQ(dut->total_mass(), 2.0 + 1.5 + 1.0 + 0.5);

  const Link& base = dut->link(dut->link_index("base_link"));
  ASSERT_EQ(base.visuals.size(), 1u);
  EXPECT_EQ(base.visuals[0].type, GeometryType::kBox);
  EXPECT_EQ(base.visuals[0].size, Vec3(0.2, 0.2, 0.1));
  EXPECT_EQ(base.visuals[0].X_LG.translation(), Vec3(0, 0, 0.05));
  const Link& link1 = dut->link(dut->link_index("link1"));
  ASSERT_EQ(link1.collisions.size(), 1u);
  EXPECT_EQ(link1.collisions[0].type, GeometryType::kCylinder);
  EXPECT_EQ(link1.collisions[0].size, Vec3(0.05, 0.3, 0.0));
  EXPECT_FALSE(dut->link(dut->link_index("tool0")).inertial.has_value());
}

TEST(UrdfLoad, InertiaIsRotatedIntoTheLinkFrame) {
  const auto dut = load_urdf_string(kArm, "arm.urdf");
  // Inertial frame yawed by +90°: its x axis is the link's y axis, so ixx=1 becomes I_yy and iyy=2
  // becomes I_xx.
  const auto& in1 = dut->link(dut->link_index("link1")).inertial;
  ASSERT_TRUE(in1.has_value());
  EXPECT_EQ(in1->mass, 1.5);
  EXPECT_LT((in1->com - Vec3(0.1, 0, 0)).norm(), 1e-15);
  const Mat3 expected = Vec3(2.0, 1.0, 3.0).asDiagonal();
  EXPECT_LT((in1->inertia - expected).norm(), 1e-12) << in1->inertia;

  // General rpy: I_L = R I_I Rᵀ with R = Rz(yaw) Ry(pitch) Rx(roll) (a yaw of 90° alone cannot tell
  // R from Rᵀ); the trace is invariant.
  const auto& in2 = dut->link(dut->link_index("link2")).inertial;
  ASSERT_TRUE(in2.has_value());
  Mat3 I_I;
  I_I << 0.02, 0.001, -0.002, 0.001, 0.03, 0.0005, -0.002, 0.0005, 0.025;
  const Mat3 R = (Eigen::AngleAxisd(0.1, Vec3::UnitZ()) * Eigen::AngleAxisd(-0.2, Vec3::UnitY()) *
                  Eigen::AngleAxisd(0.3, Vec3::UnitX()))
                     .toRotationMatrix();
  EXPECT_LT((in2->inertia - R * I_I * R.transpose()).norm(), 1e-14);
  EXPECT_NEAR(in2->inertia.trace(), 0.075, 1e-15);
  EXPECT_LT((in2->inertia - in2->inertia.transpose()).norm(), 1e-15);
}

TEST(UrdfLoad, MeshUrisAreResolvedForPackageFileAndRelativeForms) {
  TempDir dir;
  const fs::path pkg_mesh = dir.write("ws/my_pkg/meshes/a.stl", "solid a\nendsolid a\n");
  const fs::path abs_mesh = dir.write("elsewhere/b.stl", "solid b\nendsolid b\n");
  const fs::path rel_mesh = dir.write("robot/meshes/c.stl", "solid c\nendsolid c\n");
  const std::string xml = one_link(R"(    <visual>
      <geometry><mesh filename="package://my_pkg/meshes/a.stl" scale="0.001 0.001 0.001"/></geometry>
    </visual>
    <visual>
      <geometry><mesh filename="file://)" +
                                   abs_mesh.string() + R"("/></geometry>
    </visual>
    <collision>
      <geometry><mesh filename="meshes/c.stl"/></geometry>
    </collision>
)");
  LoadOptions options;
  options.package_path = {dir.path() / "ws"};
  const auto dut = load_urdf_string(xml, "arm.urdf", dir.path() / "robot", options);
  const Link& base = dut->link(0);
  ASSERT_EQ(base.visuals.size(), 2u);
  ASSERT_EQ(base.collisions.size(), 1u);
  EXPECT_EQ(base.visuals[0].mesh_uri, "package://my_pkg/meshes/a.stl");
  EXPECT_EQ(base.visuals[0].mesh_scale, Vec3(0.001, 0.001, 0.001));
  EXPECT_EQ(base.collisions[0].mesh_uri, "meshes/c.stl");
  const std::pair<const Geometry*, fs::path> cases[] = {
      {&base.visuals[0], pkg_mesh}, {&base.visuals[1], abs_mesh}, {&base.collisions[0], rel_mesh}};
  for (const auto& [g, expected] : cases) {
    SCOPED_TRACE(g->mesh_uri);
    EXPECT_EQ(g->type, GeometryType::kMesh);
    ASSERT_FALSE(g->mesh_path.empty());
    EXPECT_TRUE(fs::path(g->mesh_path).is_absolute()) << g->mesh_path;
    EXPECT_TRUE(fs::equivalent(g->mesh_path, expected)) << g->mesh_path << " vs " << expected;
  }

  // Without a package path, package:// is found when the URDF lives inside the package.
  const auto inside = load_urdf_string(one_link(R"(    <visual>
      <geometry><mesh filename="package://my_pkg/meshes/a.stl"/></geometry>
    </visual>
)"),
                                       "arm.urdf", dir.path() / "ws" / "my_pkg" / "urdf");
  ASSERT_FALSE(inside->link(0).visuals[0].mesh_path.empty());
  EXPECT_TRUE(fs::equivalent(inside->link(0).visuals[0].mesh_path, pkg_mesh));
}

TEST(UrdfLoad, PositionIndicesFollowFileOrderNotTreeOrder) {
  // The joint nearer the tip comes first in the file.
  const std::string xml = R"(<robot name="r">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <joint name="j_tip" type="continuous"><parent link="link2"/><child link="link3"/></joint>
  <joint name="j_fixed" type="fixed"><parent link="link1"/><child link="link2"/></joint>
  <joint name="j_root" type="revolute">
    <parent link="base"/><child link="link1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
)";
  const auto dut = load_urdf_string(xml, "arm.urdf");
  ASSERT_EQ(dut->num_joints(), 3);
  EXPECT_EQ(dut->joint(0).name, "j_tip");
  EXPECT_EQ(dut->joint(1).name, "j_fixed");
  EXPECT_EQ(dut->joint(2).name, "j_root");
  EXPECT_EQ(dut->joint(0).position_index, 0);
  EXPECT_EQ(dut->joint(1).position_index, -1);
  EXPECT_EQ(dut->joint(2).position_index, 1);
  EXPECT_EQ(dut->position_joints(), (std::vector<int>{0, 2}));
  EXPECT_EQ(dut->topological_joints(), (std::vector<int>{2, 1, 0}));
}

// ---- accepted with a warning -----------------------------------------------------------------

// True when some warning starts with `prefix` and contains `words`.
bool has_warning(const RobotModel& model, const std::string& prefix, const std::string& words) {
  for (const auto& w : model.provenance().warnings)
    if (w.rfind(prefix, 0) == 0 && w.find(words) != std::string::npos) return true;
  return false;
}

std::string warnings_of(const RobotModel& model) {
  std::string all;
  for (const auto& w : model.provenance().warnings) all += w + "\n";
  return all;
}

// A revolute joint j1 with these <limit> effort and velocity attributes.
std::string joint_with_limit(const std::string& effort, const std::string& velocity) {
  return one_joint(R"(  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <limit lower="-1" upper="1" effort=")" +
                   effort + "\" velocity=\"" + velocity + R"("/>
  </joint>
)");
}

// Loads `xml` as arm.urdf and expects one warning, at the joint's line, holding `words`.
RobotModelPtr expect_joint_warning(const std::string& xml, const std::string& words) {
  auto dut = load_urdf_string(xml, "arm.urdf");
  EXPECT_EQ(dut->provenance().warnings.size(), 1u) << warnings_of(*dut);
  EXPECT_TRUE(has_warning(*dut, "arm.urdf:" + std::to_string(line_of(xml, "<joint")) + ": ", words))
      << warnings_of(*dut);
  return dut;
}

TEST(UrdfWarnings, NegativeEffortIsTakenAsNotGiven) {
  const auto dut = expect_joint_warning(joint_with_limit("-1", "1"),
                                        "joint 'j1': negative effort limit taken as not given");
  EXPECT_EQ(dut->joint(0).limits.effort, 0.0);
  EXPECT_EQ(dut->joint(0).limits.velocity, 1.0);
}

// velocity="0" is written, not missing: said at the joint's line, unless a limits file gives the
// velocity.
TEST(UrdfWarnings, ZeroVelocityIsTakenAsNotGiven) {
  const std::string xml = joint_with_limit("1", "0");
  const auto dut = expect_joint_warning(xml, "joint 'j1': velocity limit 0 taken as not given");
  EXPECT_EQ(dut->joint(0).limits.velocity, 0.0);

  TempDir dir;
  LoadOptions options;
  options.limits_file = dir.write("arm.joint_limits.yaml", R"(joint_limits:
  j1:
    has_velocity_limits: true
    max_velocity: 0.5
)");
  const auto given = load_urdf_string(xml, "arm.urdf", {}, options);
  EXPECT_EQ(given->joint(0).limits.velocity, 0.5);
  EXPECT_TRUE(given->provenance().warnings.empty()) << warnings_of(*given);
}

TEST(UrdfWarnings, PointMassWithoutRotationalInertia) {
  // Both spellings: no <inertia> element at all, and an all-zero one.
  for (const std::string& inertia :
       {std::string(),
        std::string(R"(      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
)")}) {
    const std::string xml = one_link(R"(    <inertial>
      <mass value="0.3"/>
)" + inertia + R"(    </inertial>
)");
    SCOPED_TRACE(xml);
    const auto dut = load_urdf_string(xml, "arm.urdf");
    ASSERT_TRUE(dut->link(0).inertial.has_value());
    EXPECT_EQ(dut->link(0).inertial->mass, 0.3);
    EXPECT_EQ(dut->link(0).inertial->inertia, Mat3::Zero());
    ASSERT_EQ(dut->provenance().warnings.size(), 1u) << warnings_of(*dut);
    EXPECT_TRUE(has_warning(*dut, "arm.urdf:" + std::to_string(line_of(xml, "<link")) + ": ",
                            "link 'base': inertial: mass without rotational inertia (point mass)"))
        << warnings_of(*dut);
  }
}

TEST(UrdfWarnings, MimicOnAFixedJointIsIgnored) {
  const std::string xml = R"(<robot name="r">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="bracket" type="fixed">
    <parent link="link1"/><child link="link2"/>
    <mimic joint="j1"/>
  </joint>
</robot>
)";
  const auto dut = load_urdf_string(xml, "arm.urdf");
  const Joint& bracket = dut->joint(dut->joint_index("bracket"));
  EXPECT_FALSE(bracket.is_mimic());
  EXPECT_EQ(dut->num_positions(), 1);
  ASSERT_EQ(dut->provenance().warnings.size(), 1u) << warnings_of(*dut);
  EXPECT_TRUE(has_warning(
      *dut, "arm.urdf:" + std::to_string(line_of(xml, "<joint name=\"bracket\"")) + ": ",
      "joint 'bracket': mimic on a fixed joint is ignored"))
      << warnings_of(*dut);
}

// ---- acceleration limits ---------------------------------------------------------------------

TEST(UrdfAcceleration, SidecarLimitsFileSetsAccelerationAndVelocity) {
  TempDir dir;
  const fs::path limits = dir.write("arm.joint_limits.yaml", R"(joint_limits:
  shoulder:
    has_acceleration_limits: true
    max_acceleration: 4.5
  slide:
    has_velocity_limits: true
    max_velocity: 0.25
    has_acceleration_limits: true
    max_acceleration: 0.75
)");
  LoadOptions options;
  options.limits_file = limits;
  const auto dut = load_urdf_string(kArm, "arm.urdf", {}, options);

  const JointLimits& shoulder = dut->joint(dut->joint_index("shoulder")).limits;
  EXPECT_EQ(shoulder.acceleration, 4.5);
  EXPECT_EQ(shoulder.acceleration_source, AccelerationSource::kSidecar);
  EXPECT_EQ(shoulder.velocity, 1.5) << "the sidecar gives no velocity for shoulder";

  const JointLimits& slide = dut->joint(dut->joint_index("slide")).limits;
  EXPECT_EQ(slide.acceleration, 0.75);
  EXPECT_EQ(slide.acceleration_source, AccelerationSource::kSidecar);
  EXPECT_EQ(slide.velocity, 0.25);

  const JointLimits& elbow = dut->joint(dut->joint_index("elbow")).limits;
  EXPECT_EQ(elbow.acceleration, kDefaultAngularAcceleration);
  EXPECT_EQ(elbow.acceleration_source, AccelerationSource::kDefault);

  EXPECT_NE(dut->provenance().acceleration_note.find(limits.string()), std::string::npos)
      << dut->provenance().acceleration_note;
}

TEST(UrdfAcceleration, SidecarNamingAnUnknownJointIsAnError) {
  TempDir dir;
  const std::string yaml = R"(joint_limits:
  shoulder:
    max_acceleration: 4.5
  sholder:
    max_acceleration: 3.0
)";
  const fs::path limits = dir.write("joint_limits.yaml", yaml);
  LoadOptions options;
  options.limits_file = limits;
  const std::string message =
      parse_error_of([&] { (void)load_urdf_string(kArm, "arm.urdf", {}, options); });
  // The error is in the sidecar, at the line of the unknown joint's key.
  expect_message(message, limits.string() + ":" + std::to_string(line_of(yaml, "sholder:")) + ":",
                 {"'sholder'", "which the robot does not have"});
}

TEST(UrdfAcceleration, DefaultsWithoutSidecar) {
  const auto dut = load_urdf_string(kArm, "arm.urdf");
  for (const Joint& j : dut->joints()) {
    SCOPED_TRACE(j.name);
    if (!j.is_movable()) continue;
    const double expected =
        j.type == JointType::kPrismatic ? kDefaultLinearAcceleration : kDefaultAngularAcceleration;
    EXPECT_EQ(j.limits.acceleration, expected);
    EXPECT_EQ(j.limits.acceleration_source, AccelerationSource::kDefault);
  }
  EXPECT_EQ(dut->joint(dut->joint_index("shoulder")).limits.acceleration,
            kDefaultAngularAcceleration);
  EXPECT_EQ(dut->joint(dut->joint_index("slide")).limits.acceleration, kDefaultLinearAcceleration);
}

// ---- round trip ------------------------------------------------------------------------------

TEST(UrdfRoundTrip, ToUrdfThenLoadGivesTheSameModel) {
  const auto original = load_urdf_string(kArm, "arm.urdf");
  const std::string text = to_urdf(*original);
  const auto dut = load_urdf_string(text, "exported.urdf");

  ASSERT_EQ(dut->num_links(), original->num_links());
  ASSERT_EQ(dut->num_joints(), original->num_joints());
  EXPECT_EQ(dut->name(), original->name());
  EXPECT_EQ(dut->num_positions(), original->num_positions());
  EXPECT_EQ(dut->link(dut->root_link()).name, original->link(original->root_link()).name);

  for (const Joint& a : original->joints()) {
    SCOPED_TRACE(a.name);
    const auto bi = dut->find_joint(a.name);
    ASSERT_TRUE(bi.has_value());
    const Joint& b = dut->joint(*bi);
    EXPECT_EQ(b.type, a.type);
    EXPECT_EQ(dut->link(b.parent_link).name, original->link(a.parent_link).name);
    EXPECT_EQ(dut->link(b.child_link).name, original->link(a.child_link).name);
    EXPECT_LT((b.X_PJ.matrix() - a.X_PJ.matrix()).cwiseAbs().maxCoeff(), 1e-12);
    if (a.is_movable()) {
      EXPECT_LT((b.axis - a.axis).norm(), 1e-15);
    }
    EXPECT_EQ(b.limits.lower, a.limits.lower);
    EXPECT_EQ(b.limits.upper, a.limits.upper);
    EXPECT_EQ(b.limits.velocity, a.limits.velocity);
    EXPECT_EQ(b.limits.effort, a.limits.effort);
    EXPECT_EQ(b.limits.acceleration, a.limits.acceleration);
    EXPECT_EQ(b.damping, a.damping);
    EXPECT_EQ(b.friction, a.friction);
    EXPECT_EQ(b.is_mimic(), a.is_mimic());
    if (a.is_mimic()) {
      EXPECT_EQ(dut->joint(b.mimic.master).name, original->joint(a.mimic.master).name);
      EXPECT_EQ(b.mimic.multiplier, a.mimic.multiplier);
      EXPECT_EQ(b.mimic.offset, a.mimic.offset);
    }
  }
  for (const Link& a : original->links()) {
    SCOPED_TRACE(a.name);
    const auto bi = dut->find_link(a.name);
    ASSERT_TRUE(bi.has_value());
    const Link& b = dut->link(*bi);
    ASSERT_EQ(b.inertial.has_value(), a.inertial.has_value());
    if (a.inertial) {
      EXPECT_EQ(b.inertial->mass, a.inertial->mass);
      EXPECT_LT((b.inertial->com - a.inertial->com).norm(), 1e-12);
      EXPECT_LT((b.inertial->inertia - a.inertial->inertia).cwiseAbs().maxCoeff(), 1e-12);
    }
    ASSERT_EQ(b.visuals.size(), a.visuals.size());
    ASSERT_EQ(b.collisions.size(), a.collisions.size());
    for (size_t i = 0; i < a.visuals.size(); ++i) {
      EXPECT_EQ(b.visuals[i].type, a.visuals[i].type);
      EXPECT_EQ(b.visuals[i].size, a.visuals[i].size);
      EXPECT_LT((b.visuals[i].X_LG.matrix() - a.visuals[i].X_LG.matrix()).cwiseAbs().maxCoeff(),
                1e-12);
    }
    for (size_t i = 0; i < a.collisions.size(); ++i) {
      EXPECT_EQ(b.collisions[i].type, a.collisions[i].type);
      EXPECT_EQ(b.collisions[i].size, a.collisions[i].size);
    }
  }
  EXPECT_EQ(dut->total_mass(), original->total_mass());
}

}  // namespace
}  // namespace armkit

namespace armkit {
namespace {

TEST(UrdfDiagnostics, LimitWithoutEffortNamesTheLimitLine) {
  const std::string xml = R"(<robot name="arm">
  <link name="a"/>
  <link name="b"/>
  <joint name="j" type="revolute">
    <parent link="a"/>
    <child link="b"/>
    <limit lower="0" upper="1" velocity="1"/>
  </joint>
</robot>
)";
  try {
    (void)load_urdf_string(xml, "arm.urdf");
    FAIL() << "expected ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("arm.urdf:7: ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("'effort'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace armkit
