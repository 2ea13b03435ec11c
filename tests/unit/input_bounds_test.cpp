// Bad input that was once accepted as something else or left the reader with an exception of a
// library (issue 30): each is now a ParseError naming the file and line.
#include <gtest/gtest.h>

#include <numbers>
#include <string>

#include "armkit/model/load.hpp"
#include "armkit/model/moveit_scene.hpp"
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

}  // namespace
}  // namespace armkit
