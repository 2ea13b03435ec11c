// Bad input that was once accepted as something else or left the reader with an exception of a
// library (issue 30): each is now a ParseError naming the file and line.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "armkit/model/load.hpp"
#include "armkit/model/moveit_scene.hpp"
#include "armkit/plan/plan_io.hpp"
#include "armkit/task/scenario.hpp"
#include "json.hpp"
#include "test_support.hpp"
#include "yaml.hpp"

namespace armkit {
namespace {

using test::parse_error_of;

TEST(InputBounds, AListAsAMappingKeyIsAParseError) {
  const std::string text = "a: 1\n[x, y]: 2\n";
  const YAML::Node root = detail::yaml::load_text(text, "f.yaml");
  EXPECT_EQ(parse_error_of([&] { detail::yaml::check_keys("f.yaml", root, "top", {"a"}); }),
            "f.yaml:2:1: top: expected a name as key, found a list");
}

TEST(InputBounds, AJsonNumberBeyondADoubleNamesItsLine) {
  EXPECT_EQ(
      parse_error_of([] { return detail::parse_json("{\n  \"a\": [1,\n 1e999]}", "p.json"); }),
      "p.json:3: number 1e999 is beyond the range of a double");
}

TEST(InputBounds, AQuaternionOfHugeComponentsKeepsItsRotation) {
  const std::string yaml = R"(world:
  collision_objects:
    - id: a
      pose: {position: [0, 0, 0], orientation: [0, 0, 1e154, 1e154]}
      primitives: [{type: box, dimensions: [1, 1, 1]}]
      primitive_poses: [{position: [1, 0, 0]}]
)";
  const auto s = load_moveit_scene_string(yaml, "scene.yaml");
  const Mat3 Rz90 = Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(s.objects.at(0).X_WO.linear().isApprox(Rz90, 1e-12)) << s.objects.at(0).X_WO.linear();
}

TEST(InputBounds, ANegativeDhAccelerationIsAnError) {
  const std::string yaml = R"(name: one
joints:
  - {type: revolute, a: 0.1, alpha: 0, d: 0, lower: -1, upper: 1, velocity: 1,
     acceleration: -5}
)";
  EXPECT_EQ(parse_error_of([&] { return load_dh_yaml_string(yaml, "arm.yaml"); }),
            "arm.yaml:4:20: joints[0].acceleration: must be > 0, found -5");
}

// Counts whose cost grows with their square are capped before the work starts.
TEST(InputBounds, AnElementWithTooManyAttributesIsRefusedFast) {
  std::string attrs;
  for (int i = 0; i < 100000; ++i) attrs += " a" + std::to_string(i) + "=\"1\"";
  const std::string urdf = "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n  <link name=\"base\"" +
                           attrs + "/>\n</robot>\n";
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(parse_error_of([&] { return load_urdf_string(urdf, "r.urdf"); }),
            "r.urdf:3: an element with more than 1000 attributes");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
}

TEST(InputBounds, AMoveitSceneOfTooManyShapesIsRefused) {
  std::string yaml = "world:\n  collision_objects:\n";
  for (int i = 0; i < 2001; ++i)
    yaml += "    - {id: s" + std::to_string(i) +
            ", primitives: [{type: sphere, dimensions: [0.01]}], primitive_poses: [{position: "
            "[1, 0, 0]}]}\n";
  EXPECT_EQ(parse_error_of([&] { return load_moveit_scene_string(yaml, "scene.yaml"); }),
            "scene.yaml:2003:7: world.collision_objects[2000]: more than 2000 shapes in the "
            "scene");
}

TEST(InputBounds, AScenarioOfTooManyShapesIsRefused) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("armkit_input_bounds_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::string yaml = "name: many\nrobot: {file: mega6}\nscene:\n";
  for (int i = 0; i < 2001; ++i) yaml += "  - {id: s" + std::to_string(i) + ", sphere: 0.01}\n";
  yaml += "objects: []\ntasks: []\n";
  const auto file = dir / "many.yaml";
  std::ofstream(file) << yaml;
  const std::vector<std::string> problems = check_scenario(file);
  std::filesystem::remove_all(dir);
  ASSERT_FALSE(problems.empty());
  EXPECT_NE(problems.front().find("many.yaml:4:3: scene: more than 2000 shapes"), std::string::npos)
      << problems.front();
}

// ---- messages name the place, in short numbers -------------------------------------------------

TEST(InputBounds, APlanErrorNamesTheLineOfItsSegment) {
  const std::string text = R"({"format": "armkit_plan", "version": 1, "success": true,
 "robot": {"file": "r.urdf", "base_link": "b", "tip_link": "t", "joint_names": ["j"]},
 "segments": [
  {"kind": "bogus"}
 ]})";
  EXPECT_EQ(parse_error_of([&] { return plan_from_json(text, "p.json"); }),
            "p.json:4: segment 0: kind 'bogus': expected transit, approach, lift, place, retreat "
            "or path");
  EXPECT_EQ(detail::json_line(text, {"segments", std::size_t{0}, "kind"}), 4);
  const std::string bad_tool = R"({"format": "armkit_plan", "version": 1, "success": true,
 "robot": {"file": "r.urdf", "base_link": "b", "tip_link": "t", "joint_names": ["j"]},
 "tool": {"tcp_xyz": [0, 0], "tcp_rpy": [0, 0, 0]},
 "segments": [{"kind": "transit"}]})";
  EXPECT_EQ(parse_error_of([&] { return plan_from_json(bad_tool, "p.json"); }),
            "p.json:3: tool.tcp_xyz: expected an array of 3 numbers");
  EXPECT_EQ(detail::json_line(text, {"robot", "tip_link"}), 2);
}

TEST(InputBounds, ANulByteInYamlIsBinaryData) {
  EXPECT_EQ(parse_error_of([] {
              return detail::yaml::load_text(std::string("a: 1\nb: x\0\n", 11), "f.yaml");
            }),
            "f.yaml:2: binary data (a NUL byte): not a YAML text file");
}

TEST(InputBounds, AUrdfdomRejectionNamesTheLineOfTheValue) {
  const std::string urdf = R"(<?xml version="1.0"?>
<robot name="r">
  <link name="base"/>
  <link name="arm"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <calibration rising="abc"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
)";
  const std::string e = parse_error_of([&] { return load_urdf_string(urdf, "r.urdf"); });
  EXPECT_EQ(e.rfind("r.urdf:7: urdfdom rejected the file: ", 0), 0u) << e;
}

TEST(InputBounds, NumbersInMessagesAreShort) {
  const std::string urdf = R"(<?xml version="1.0"?>
<robot name="r">
  <link name="base"/>
  <link name="arm"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="1e300" upper="-1" effort="1" velocity="1"/>
  </joint>
</robot>
)";
  EXPECT_EQ(parse_error_of([&] { return load_urdf_string(urdf, "r.urdf"); }),
            "r.urdf:5: joint 'j1': lower limit 1e+300 is greater than upper limit -1");
}

}  // namespace
}  // namespace armkit
