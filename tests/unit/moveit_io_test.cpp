// MoveIt files: planning scenes (both object layouts, primitive dimension order, quaternions,
// meshes, the allowed collision matrix), motion-plan requests and SRDF. Bad input is reported as
// "scene.yaml:LINE:COLUMN: <field>: ..." (YAML) or "robot.srdf:LINE: ..." (SRDF); the expected
// line is the one of the test input that carries the marker comment "# here" / "<!-- here -->".

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "armkit/model/moveit_scene.hpp"
#include "armkit/model/srdf.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

namespace fs = std::filesystem;

using test::line_of;
using test::parse_error_of;

const SceneObjectDescription* find_object(const PlanningSceneDescription& s,
                                          const std::string& id) {
  for (const auto& o : s.objects)
    if (o.id == id) return &o;
  return nullptr;
}

Quat quat_xyzw(double x, double y, double z, double w) {
  return Quat(w, x, y, z).normalized();
}

// ---- planning scenes ----------------------------------------------------------------------------

// The older layout (MotionBenchMaker box_*): primitive poses are world poses, no object pose. Keys
// in any order, primitive types in either case, MoveIt's extra top-level fields present.
constexpr const char* kWorldPosesScene = R"(fixed_frame_transforms:
  - transform:
      rotation: [0, 0, 0, 1]
      translation: [0, 0, 0]
    child_frame_id: world
link_padding: []
robot_model_name: ur5_robotiq85
robot_state:
  joint_state:
    position: [0.5, -1, 0]
    name: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint]
name: ""
world:
  collision_objects:
    - id: Can1
      primitives:
        - type: cylinder
          dimensions: [0.14, 0.03]
      primitive_poses:
        - position: [0.3, 0.6, 0.4]
          orientation: [0, 0, 0.4169084736582255, 0.908948471912445]
    - primitive_poses:
        - orientation: [0, 0, 0, 1]
          position: [1, 2, 3]
      primitives:
        - dimensions: [0.7, 0.6, 0.04]
          type: BOX
      id: base
)";

TEST(MoveitScene, WorldPoseLayout) {
  const auto s = load_moveit_scene_string(kWorldPosesScene, "scene.yaml");
  EXPECT_EQ(s.source_file, "scene.yaml");
  EXPECT_EQ(s.robot_model_name, "ur5_robotiq85");
  EXPECT_EQ(s.name, "");
  ASSERT_EQ(s.objects.size(), 2u);
  const auto* can = find_object(s, "Can1");
  const auto* base = find_object(s, "base");
  ASSERT_TRUE(can && base);
  EXPECT_TRUE(can->X_WO.isApprox(Pose::Identity()));
  EXPECT_TRUE(base->X_WO.isApprox(Pose::Identity()));
  ASSERT_EQ(base->shapes.size(), 1u);
  const Geometry& box = base->shapes[0];
  EXPECT_EQ(box.type, GeometryType::kBox);
  EXPECT_TRUE(box.size.isApprox(Vec3(0.7, 0.6, 0.04)));
  EXPECT_TRUE(box.X_LG.translation().isApprox(Vec3(1, 2, 3)));
  ASSERT_EQ(can->shapes.size(), 1u);
  EXPECT_TRUE(can->shapes[0].X_LG.translation().isApprox(Vec3(0.3, 0.6, 0.4)));
  EXPECT_TRUE(can->shapes[0].X_LG.linear().isApprox(
      quat_xyzw(0, 0, 0.4169084736582255, 0.908948471912445).toRotationMatrix(), 1e-12));
  EXPECT_EQ(base->where.file, "scene.yaml");
  EXPECT_EQ(can->where.line, line_of(kWorldPosesScene, "- id: Can1"));
  ASSERT_EQ(s.joint_positions.size(), 3u);
  EXPECT_DOUBLE_EQ(s.joint_positions.at("shoulder_pan_joint"), 0.5);
  EXPECT_DOUBLE_EQ(s.joint_positions.at("shoulder_lift_joint"), -1.0);
  EXPECT_TRUE(s.allowed_pairs.empty());
}

// The newer layout (MotionBenchMaker table_pick_*): an object pose, shape poses relative to it.
TEST(MoveitScene, ObjectPoseLayout) {
  const std::string yaml = R"(world:
  collision_objects:
    - pose:
        orientation: [0, 0, 0.7071067811865476, 0.7071067811865476]
        position: [1, 0, 0.5]
      id: table_top
      primitive_poses:
        - position: [0.2, 0, 0.7]
          orientation: [0, 0, 0, 1]
        - position: [0, 0, 0]
          orientation: [0, 0, 0, 1]
      primitives:
        - type: Box
          dimensions: [1.2, 2, 0.04]
        - type: SPHERE
          dimensions: [0.1]
name: tables
)";
  const auto s = load_moveit_scene_string(yaml, "scene.yaml");
  EXPECT_EQ(s.name, "tables");
  ASSERT_EQ(s.objects.size(), 1u);
  const auto& o = s.objects[0];
  EXPECT_TRUE(o.X_WO.translation().isApprox(Vec3(1, 0, 0.5)));
  ASSERT_EQ(o.shapes.size(), 2u);
  EXPECT_TRUE(o.shapes[0].X_LG.translation().isApprox(Vec3(0.2, 0, 0.7)));
  // The shape in the world: rotated 90° about z by the object pose.
  const Pose X_WG = o.X_WO * o.shapes[0].X_LG;
  EXPECT_TRUE(X_WG.translation().isApprox(Vec3(1, 0.2, 1.2), 1e-12));
  EXPECT_EQ(o.shapes[1].type, GeometryType::kSphere);
  EXPECT_TRUE(o.shapes[1].size.isApprox(Vec3(0.1, 0, 0)));
}

TEST(MoveitScene, CylinderDimensionsAreHeightThenRadius) {
  const auto s = load_moveit_scene_string(kWorldPosesScene, "scene.yaml");
  const Geometry& cyl = find_object(s, "Can1")->shapes.at(0);
  EXPECT_EQ(cyl.type, GeometryType::kCylinder);
  EXPECT_DOUBLE_EQ(cyl.size.x(), 0.03);  // radius
  EXPECT_DOUBLE_EQ(cyl.size.y(), 0.14);  // length
  EXPECT_DOUBLE_EQ(cyl.size.z(), 0.0);
}

TEST(MoveitScene, QuaternionsAreXyzwAndNormalised) {
  const std::string yaml = R"(world:
  collision_objects:
    - id: a
      pose: {position: [0, 0, 0], orientation: [0, 0, 2, 0]}
      primitives: [{type: box, dimensions: [1, 1, 1]}]
      primitive_poses: [{position: [1, 0, 0], orientation: {x: 0, y: 0, z: 3, w: 3}}]
)";
  const auto s = load_moveit_scene_string(yaml, "scene.yaml");
  const auto& o = s.objects.at(0);
  // [0, 0, 2, 0] is a half turn about z (w is last), scaled by 2.
  const Mat3 Rz180 = Eigen::AngleAxisd(std::numbers::pi, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(o.X_WO.linear().isApprox(Rz180, 1e-12));
  const Mat3 Rz90 = Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(o.shapes.at(0).X_LG.linear().isApprox(Rz90, 1e-12));
  EXPECT_NEAR(o.shapes[0].X_LG.linear().determinant(), 1.0, 1e-12);
}

TEST(MoveitScene, AllowedCollisionMatrixPairsSortedOnce) {
  const std::string yaml = R"(allowed_collision_matrix:
  entry_names: [c, a, b]
  entry_values:
    - [true, true, false]
    - [true, false, false]
    - [true, false, false]
)";
  const auto s = load_moveit_scene_string(yaml, "scene.yaml");
  // c-a is allowed in both rows; b-c only in one; the diagonal c-c is not a pair.
  const std::vector<std::pair<std::string, std::string>> expected = {{"a", "c"}, {"b", "c"}};
  EXPECT_EQ(s.allowed_pairs, expected);
  EXPECT_TRUE(s.objects.empty());
}

TEST(MoveitScene, MeshResourceResolvedAgainstBaseDir) {
  const fs::path dir = fs::temp_directory_path() / "armkit_moveit_io_test";
  fs::create_directories(dir / "meshes");
  std::ofstream(dir / "meshes" / "part.stl") << "solid part\nendsolid part\n";
  const std::string yaml = R"(world:
  collision_objects:
    - id: part
      meshes:
        - resource: meshes/part.stl
          scale: [0.001, 0.002, 0.003]
        - resource: meshes/part.stl
          scale: 2
      mesh_poses:
        - position: [0, 0, 1]
          orientation: [0, 0, 0, 1]
        - position: [0, 0, 2]
          orientation: [0, 0, 0, 1]
)";
  const auto s = load_moveit_scene_string(yaml, "scene.yaml", dir);
  const auto& shapes = s.objects.at(0).shapes;
  ASSERT_EQ(shapes.size(), 2u);
  EXPECT_EQ(shapes[0].type, GeometryType::kMesh);
  EXPECT_EQ(shapes[0].mesh_uri, "meshes/part.stl");
  EXPECT_TRUE(fs::equivalent(shapes[0].mesh_path, dir / "meshes" / "part.stl"));
  EXPECT_TRUE(fs::path(shapes[0].mesh_path).is_absolute());
  EXPECT_TRUE(shapes[0].mesh_scale.isApprox(Vec3(0.001, 0.002, 0.003)));
  EXPECT_TRUE(shapes[1].mesh_scale.isApprox(Vec3(2, 2, 2)));
  EXPECT_TRUE(shapes[1].X_LG.translation().isApprox(Vec3(0, 0, 2)));
  // Not found beside another folder: an error at the resource.
  const std::string msg =
      parse_error_of([&] { return load_moveit_scene_string(yaml, "scene.yaml", dir / "meshes"); });
  EXPECT_NE(msg.find("scene.yaml:5:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("resource"), std::string::npos) << msg;
  fs::remove_all(dir);
}

struct ErrorCase {
  const char* what;
  std::string yaml;  // the line with "# here" is where the error is expected
  const char* field;
};

TEST(MoveitScene, MalformedScenesNameFileLineColumnAndField) {
  const std::string head = "world:\n  collision_objects:\n    - id: obj\n";
  const std::vector<ErrorCase> cases = {
      // A misspelt key is an error: "wrld" would drop every obstacle without a word.
      {"misspelt world", "wrld:  # here\n  collision_objects: []\n", "unknown key 'wrld'"},
      {"a key twice", "name: a\nname: b  # here\n", "key 'name' appears twice"},
      {"misspelt object key", head + "      primitivs: []  # here\n", "unknown key 'primitivs'"},
      {"box with two dimensions",
       head + "      primitives:\n        - type: box\n          dimensions: [1, 2]  # here\n"
              "      primitive_poses: [{position: [0, 0, 0], orientation: [0, 0, 0, 1]}]\n",
       "primitives[0].dimensions"},
      {"cylinder with three dimensions",
       head +
           "      primitives:\n        - type: CYLINDER\n          dimensions: [1, 2, 3]  # here\n"
           "      primitive_poses: [{position: [0, 0, 0], orientation: [0, 0, 0, 1]}]\n",
       "[height, radius]"},
      {"negative size",
       head + "      primitives:\n        - type: box\n          dimensions: [1, -2, 3]  # here\n"
              "      primitive_poses: [{position: [0, 0, 0], orientation: [0, 0, 0, 1]}]\n",
       "dimensions[1]: must be > 0"},
      {"size beyond 1000 m",
       head +
           "      primitives:\n        - type: box\n          dimensions: [1, 1e308, 1]  # here\n"
           "      primitive_poses: [{position: [0, 0, 0], orientation: [0, 0, 0, 1]}]\n",
       "dimensions[1]: must be at most 1000 m"},
      {"zero radius",
       head + "      primitives:\n        - type: sphere\n          dimensions: [0]  # here\n"
              "      primitive_poses: [{position: [0, 0, 0], orientation: [0, 0, 0, 1]}]\n",
       "dimensions[0]: must be > 0"},
      {"NaN size",
       head + "      primitives:\n        - type: box\n          dimensions: [.nan, 1, 1]  # here\n"
              "      primitive_poses: [{position: [0, 0, 0], orientation: [0, 0, 0, 1]}]\n",
       "dimensions[0]: expected a finite number"},
      {"NaN position",
       head +
           "      primitives: [{type: box, dimensions: [1, 1, 1]}]\n"
           "      primitive_poses: [{position: [0, .nan, 0], orientation: [0, 0, 0, 1]}]  # here\n",
       "primitive_poses[0].position[1]"},
      {"unknown type",
       head + "      primitives:\n        - type: pyramid  # here\n          dimensions: [1]\n"
              "      primitive_poses: [{position: [0, 0, 0], orientation: [0, 0, 0, 1]}]\n",
       "type: unknown primitive type 'pyramid'"},
      {"cone",
       head + "      primitives:\n        - type: cone  # here\n          dimensions: [1, 1]\n"
              "      primitive_poses: [{position: [0, 0, 0], orientation: [0, 0, 0, 1]}]\n",
       "CONE primitives are not supported"},
      {"more primitives than poses",
       head + "      primitives: [{type: box, dimensions: [1, 1, 1]}, {type: sphere, dimensions: "
              "[1]}]\n      primitive_poses:\n"
              "        - {position: [0, 0, 0], orientation: [0, 0, 0, 1]}  # here\n",
       "2 primitives but 1 primitive_poses"},
      {"zero quaternion",
       head + "      primitives: [{type: box, dimensions: [1, 1, 1]}]\n"
              "      primitive_poses: [{position: [0, 0, 0], orientation: [0, 0, 0, 0]}]  # here\n",
       "primitive_poses[0].orientation: the quaternion [x, y, z, w] is zero"},
      {"zero object quaternion",
       head + "      pose: {position: [0, 0, 0], orientation: [0, 0, 0, 0]}  # here\n",
       "pose.orientation"},
      {"quaternion of three numbers",
       head + "      pose:\n        orientation: [0, 0, 1]  # here\n", "pose.orientation"},
      {"remove operation", head + "      operation: REMOVE  # here\n", "operation: 'REMOVE'"},
      {"inline mesh",
       head + "      meshes:\n        - vertices: [[0, 0, 0], [1, 0, 0], [0, 1, 0]]  # here\n"
              "          triangles: [[0, 1, 2]]\n"
              "      mesh_poses: [{position: [0, 0, 0], orientation: [0, 0, 0, 1]}]\n",
       "meshes[0].vertices: inline meshes"},
      {"object without id", "world:\n  collision_objects:\n    - primitives: []  # here\n",
       "missing field 'id'"},
      {"collision_objects not a list", "world:\n  collision_objects: 5  # here\n",
       "world.collision_objects: expected a list"},
      {"duplicate id", head + "    - id: obj  # here\n", "id 'obj' is used by an earlier object"},
      {"joint_state lengths differ",
       "robot_state:\n  joint_state:\n    name: [a, b]\n    position: [1]  # here\n",
       "robot_state.joint_state: 2 names but 1 positions"},
      {"joint position not a number",
       "robot_state:\n  joint_state:\n    name: [a]\n    position: [one]  # here\n",
       "robot_state.joint_state.position[0]"},
      {"ACM row of the wrong length",
       "allowed_collision_matrix:\n  entry_names: [a, b]\n  entry_values:\n"
       "    - [false, true]\n    - [true]  # here\n",
       "allowed_collision_matrix.entry_values[1]: expected a list of 2"},
      {"ACM with too few rows",
       "allowed_collision_matrix:\n  entry_names: [a, b]\n  entry_values:\n"
       "    - [false, true]  # here\n",
       "1 rows for 2 entry_names"},
      {"ACM value not a boolean",
       "allowed_collision_matrix:\n  entry_names: [a]\n  entry_values:\n    - [maybe]  # here\n",
       "entry_values[0][0]: expected true or false"},
      {"invalid YAML", "world:\n  collision_objects: [a, b\n  name: x  # here\n", "invalid YAML"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string msg =
        parse_error_of([&] { return load_moveit_scene_string(c.yaml, "scene.yaml"); });
    const std::string at = "scene.yaml:" + std::to_string(line_of(c.yaml, "# here")) + ":";
    EXPECT_EQ(msg.rfind(at, 0), 0u) << "expected '" << at << "...', got: " << msg;
    EXPECT_NE(msg.find(c.field), std::string::npos) << "expected '" << c.field << "' in: " << msg;
  }
}

TEST(MoveitScene, UnreadableFileIsAFileError) {
  EXPECT_THROW(load_moveit_scene("/nonexistent/armkit/scene.yaml"), FileError);
  EXPECT_THROW(load_srdf("/nonexistent/armkit/robot.srdf"), FileError);
}

// ---- SRDF ---------------------------------------------------------------------------------------

constexpr const char* kSrdf = R"(<?xml version="1.0" ?>
<robot name="arm">
  <group name="manipulator">
    <chain base_link="base_link" tip_link="tool0"/>
  </group>
  <group name="hand">
    <link name="finger_a"/>
    <link name="finger_b"/>
    <joint name="finger_joint"/>
    <passive_joint name="finger_joint2"/>
  </group>
  <group name="arm_hand">
    <group name="manipulator"/>
    <group name="hand"/>
  </group>
  <group_state name="home" group="manipulator">
    <joint name="j1" value="0"/>
    <joint name="j2" value=" -1.57 "/>
  </group_state>
  <virtual_joint name="vj" type="fixed" parent_frame="world" child_link="base_link"/>
  <end_effector name="eef" parent_link="tool0" group="hand"/>
  <disable_collisions link1="base_link" link2="l1" reason="Adjacent"/>
  <disable_collisions link1="l1" link2="l3"/>
</robot>
)";

TEST(Srdf, GroupsStatesAndDisabledPairs) {
  const Srdf s = load_srdf_string(kSrdf, "robot.srdf");
  EXPECT_EQ(s.robot_name, "arm");
  EXPECT_EQ(s.source_file, "robot.srdf");
  ASSERT_EQ(s.groups.size(), 3u);
  const SrdfGroup* m = s.find_group("manipulator");
  ASSERT_NE(m, nullptr);
  ASSERT_EQ(m->chains.size(), 1u);
  EXPECT_EQ(m->chains[0].base_link, "base_link");
  EXPECT_EQ(m->chains[0].tip_link, "tool0");
  EXPECT_EQ(m->where.line, 3);
  const SrdfGroup* hand = s.find_group("hand");
  ASSERT_NE(hand, nullptr);
  EXPECT_EQ(hand->links, (std::vector<std::string>{"finger_a", "finger_b"}));
  EXPECT_EQ(hand->joints, (std::vector<std::string>{"finger_joint"}));
  EXPECT_EQ(s.find_group("arm_hand")->subgroups, (std::vector<std::string>{"manipulator", "hand"}));
  EXPECT_EQ(s.find_group("nope"), nullptr);
  ASSERT_EQ(s.group_states.size(), 1u);
  EXPECT_EQ(s.group_states[0].name, "home");
  EXPECT_EQ(s.group_states[0].group, "manipulator");
  EXPECT_DOUBLE_EQ(s.group_states[0].values.at("j2"), -1.57);
  ASSERT_EQ(s.disabled_collisions.size(), 2u);
  EXPECT_EQ(s.disabled_collisions[0].reason, "Adjacent");
  EXPECT_EQ(s.disabled_collisions[1].reason, "");
  EXPECT_EQ(s.disabled_collisions[1].link2, "l3");
  EXPECT_EQ(s.disabled_collisions[1].where.line, line_of(kSrdf, "link1=\"l1\""));
  // passive_joint inside a group, virtual_joint, end_effector.
  ASSERT_EQ(s.ignored.size(), 3u);
  EXPECT_EQ(s.ignored[0].rfind("robot.srdf:10: <passive_joint>", 0), 0u) << s.ignored[0];
  EXPECT_NE(s.ignored[1].find("<virtual_joint> ignored"), std::string::npos) << s.ignored[1];
}

TEST(Srdf, MalformedFilesNameFileLineAndAttribute) {
  const std::vector<ErrorCase> cases = {
      // tinyxml2 reports the element left open.
      {"malformed XML", "<robot name=\"a\">\n  <group name=\"g\">  <!-- here -->\n</robot>\n",
       "malformed XML"},
      {"wrong root", "<?xml version=\"1.0\"?>\n<urdf name=\"a\"/>  <!-- here -->\n", "<robot>"},
      {"group without name", "<robot>\n  <group>  <!-- here -->\n  </group>\n</robot>\n", "'name'"},
      {"group with empty name", "<robot>\n  <group name=\"\"/>  <!-- here -->\n</robot>\n",
       "empty attribute 'name'"},
      {"chain without tip_link",
       "<robot>\n  <group name=\"g\">\n    <chain base_link=\"b\"/>  <!-- here -->\n  </group>\n"
       "</robot>\n",
       "'tip_link'"},
      {"disable_collisions without link2",
       "<robot>\n  <disable_collisions link1=\"a\" reason=\"Never\"/>  <!-- here -->\n</robot>\n",
       "'link2'"},
      {"group_state without group",
       "<robot>\n  <group_state name=\"home\">  <!-- here -->\n  </group_state>\n</robot>\n",
       "'group'"},
      {"group_state joint without value",
       "<robot>\n  <group_state name=\"home\" group=\"g\">\n    <joint name=\"j\"/>  <!-- here "
       "-->\n"
       "  </group_state>\n</robot>\n",
       "'value'"},
      {"group_state value not a number",
       "<robot>\n  <group_state name=\"home\" group=\"g\">\n"
       "    <joint name=\"j\" value=\"abc\"/>  <!-- here -->\n  </group_state>\n</robot>\n",
       "value: expected a finite number, found 'abc'"},
      {"group_state value infinite",
       "<robot>\n  <group_state name=\"home\" group=\"g\">\n"
       "    <joint name=\"j\" value=\"inf\"/>  <!-- here -->\n  </group_state>\n</robot>\n",
       "expected a finite number"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string msg = parse_error_of([&] { return load_srdf_string(c.yaml, "robot.srdf"); });
    const std::string at = "robot.srdf:" + std::to_string(line_of(c.yaml, "<!-- here -->")) + ": ";
    EXPECT_EQ(msg.rfind(at, 0), 0u) << "expected '" << at << "...', got: " << msg;
    EXPECT_NE(msg.find(c.field), std::string::npos) << "expected '" << c.field << "' in: " << msg;
  }
}

TEST(Srdf, SubgroupCycleIsAnErrorNamingTheGroups) {
  const std::string xml = R"(<robot name="branchy">
  <group name="arm"><group name="wrist"/></group>
  <group name="wrist"><group name="hand"/></group>
  <group name="hand">
    <joint name="spin"/>
    <group name="arm"/>  <!-- here -->
  </group>
</robot>
)";
  const std::string msg = parse_error_of([&] { return load_srdf_string(xml, "robot.srdf"); });
  const std::string at = "robot.srdf:" + std::to_string(line_of(xml, "<!-- here -->")) + ": ";
  EXPECT_EQ(msg.rfind(at, 0), 0u) << "expected '" << at << "...', got: " << msg;
  EXPECT_NE(msg.find("group 'arm' includes itself ('arm' -> 'wrist' -> 'hand' -> 'arm')"),
            std::string::npos)
      << msg;
}

// ---- SRDF against the robot model (test::branchy: base-l1-l2-l3-l4-l5, then tool, finger_a and
// finger_b on three branches of l5) -----------------------------------------------------------

/// The message of the ParseError from loading `xml` and validating it against test::branchy.
std::string srdf_error(const std::string& xml) {
  const RobotModelPtr model = test::branchy();
  return parse_error_of([&] { (void)validate_srdf(*model, load_srdf_string(xml, "robot.srdf")); });
}

/// The error is at the line marked "<!-- here -->" and contains every one of `parts`.
void expect_srdf_error(const std::string& xml, const std::vector<std::string>& parts) {
  const std::string msg = srdf_error(xml);
  const std::string at = "robot.srdf:" + std::to_string(line_of(xml, "<!-- here -->")) + ": ";
  EXPECT_EQ(msg.rfind(at, 0), 0u) << "expected '" << at << "...', got: " << msg;
  for (const auto& p : parts)
    EXPECT_NE(msg.find(p), std::string::npos) << "expected '" << p << "' in: " << msg;
}

TEST(Srdf, ValidSrdfPassesTheModelChecksWithoutWarnings) {
  const std::string xml = R"(<robot name="branchy">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
  <group name="wrist"><chain base_link="l3" tip_link="l5"/></group>
  <group name="hand"><joint name="finger_a_joint"/><link name="finger_b"/></group>
  <group name="arm_hand"><group name="arm"/><group name="hand"/></group>
  <group_state name="home" group="arm"><joint name="j1" value="0"/></group_state>
</robot>
)";
  const Srdf s = load_srdf_string(xml, "robot.srdf");
  EXPECT_EQ(s.where.line, 1);
  EXPECT_EQ(s.find_group("arm")->chains[0].where.line, 2);
  EXPECT_EQ(s.find_group("hand")->joints_where.at(0).line, 4);
  EXPECT_EQ(s.find_group("hand")->links_where.at(0).line, 4);
  EXPECT_EQ(s.find_group("arm_hand")->subgroups_where.at(1).line, 5);
  EXPECT_EQ(s.group_states[0].values_where.at("j1").line, 6);
  std::vector<std::string> warnings;
  EXPECT_NO_THROW(warnings = validate_srdf(*test::branchy(), s));
  EXPECT_TRUE(warnings.empty()) << warnings.front();
}

TEST(Srdf, ReversedChainIsAnErrorAskingForBaseToTip) {
  expect_srdf_error(R"(<robot name="branchy">
  <group name="arm">
    <chain base_link="tool" tip_link="base"/>  <!-- here -->
  </group>
</robot>
)",
                    {"group 'arm'", R"(<chain base_link="tool" tip_link="base">)",
                     "runs from the tip up to the base", "'base' is an ancestor of 'tool'",
                     R"(base_link="base" tip_link="tool")"});
}

TEST(Srdf, ChainBetweenTwoBranchesIsAnError) {
  expect_srdf_error(R"(<robot name="branchy">
  <group name="arm">
    <chain base_link="tool" tip_link="finger_a"/>  <!-- here -->
  </group>
</robot>
)",
                    {"group 'arm'", "'tool' and 'finger_a' are not on one branch",
                     "they meet at 'l5'", "expected base_link to be an ancestor of tip_link"});
}

TEST(Srdf, ChainFromALinkToItselfIsAnError) {
  expect_srdf_error(R"(<robot name="branchy">
  <group name="arm">
    <chain base_link="l2" tip_link="l2"/>  <!-- here -->
  </group>
</robot>
)",
                    {"group 'arm'", "same base_link and tip_link"});
}

TEST(Srdf, ChainLinkTheRobotLacksIsAnErrorAtTheChain) {
  expect_srdf_error(R"(<robot name="branchy">
  <group name="arm">
    <joint name="j1"/>
    <chain base_link="base" tip_link="no_link"/>  <!-- here -->
  </group>
</robot>
)",
                    {"group 'arm'", "link 'no_link', which robot 'branchy' does not have"});
}

TEST(Srdf, EmptyGroupIsAnError) {
  expect_srdf_error(R"(<robot name="branchy">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
  <group name="manipulator"/>  <!-- here -->
</robot>
)",
                    {"group 'manipulator' is empty", "<chain>, <joint>, <link> or <group>"});
  // Only elements armkit ignores: still empty.
  expect_srdf_error(R"(<robot name="branchy">
  <group name="manipulator">  <!-- here -->
    <passive_joint name="j1"/>
  </group>
</robot>
)",
                    {"group 'manipulator' is empty"});
}

TEST(Srdf, DuplicateGroupIsAnErrorAtTheSecond) {
  expect_srdf_error(R"(<robot name="branchy">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
  <group name="hand"><joint name="finger_a_joint"/></group>
  <group name="arm"><joint name="j1"/></group>  <!-- here -->
</robot>
)",
                    {"group 'arm' is defined twice", "first at robot.srdf:2"});
}

TEST(Srdf, UnknownSubgroupOrStateGroupIsAnError) {
  expect_srdf_error(R"(<robot name="branchy">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
  <group name="both">
    <group name="arm"/>
    <group name="hand"/>  <!-- here -->
  </group>
</robot>
)",
                    {"group 'both' includes group 'hand', which the SRDF does not define",
                     "(groups: arm, both)"});
  expect_srdf_error(R"(<robot name="branchy">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
  <group_state name="home" group="manipulator">  <!-- here -->
    <joint name="j1" value="0"/>
  </group_state>
</robot>
)",
                    {"group_state 'home' is for group 'manipulator'", "(groups: arm)"});
}

TEST(Srdf, GroupOrStateJointTheRobotLacksIsAnError) {
  expect_srdf_error(R"(<robot name="branchy">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
  <group name="hand">
    <joint name="finger_a_joint"/>
    <joint name="nojoint"/>  <!-- here -->
  </group>
</robot>
)",
                    {"group 'hand' names joint 'nojoint', which robot 'branchy' does not have"});
  expect_srdf_error(R"(<robot name="branchy">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
  <group_state name="home" group="arm">
    <joint name="j1" value="0"/>
    <joint name="nojoint" value="0"/>  <!-- here -->
    <joint name="j2" value="0"/>
  </group_state>
</robot>
)",
                    {"group_state 'home' names joint 'nojoint', which robot 'branchy' does not "
                     "have"});
}

TEST(Srdf, GroupLinkTheRobotLacksIsAnError) {
  expect_srdf_error(R"(<robot name="branchy">
  <group name="hand">
    <link name="finger_a"/>
    <link name="finger_c"/>  <!-- here -->
  </group>
</robot>
)",
                    {"group 'hand' names link 'finger_c', which robot 'branchy' does not have"});
}

TEST(Srdf, OtherRobotNameIsAWarningNotAnError) {
  const std::string xml = R"(<?xml version="1.0" ?>
<robot name="panda">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
</robot>
)";
  std::vector<std::string> warnings;
  ASSERT_NO_THROW(warnings = validate_srdf(*test::branchy(), load_srdf_string(xml, "robot.srdf")));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].rfind("robot.srdf:2: ", 0), 0u) << warnings[0];
  EXPECT_NE(warnings[0].find("robot 'panda'"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("(branchy.urdf) is robot 'branchy'"), std::string::npos)
      << warnings[0];
  // No name: nothing to compare.
  const Srdf unnamed = load_srdf_string(
      "<robot>\n  <group name=\"arm\"><joint name=\"j1\"/></group>\n</robot>\n", "robot.srdf");
  EXPECT_TRUE(validate_srdf(*test::branchy(), unnamed).empty());
}

}  // namespace
}  // namespace armkit
