// The MotionBenchMaker problems in the shared data (planning scenes and motion-plan requests) and
// the SRDFs of their robots load, and agree with the robots' URDFs.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>

#include "armkit/model/moveit_scene.hpp"
#include "armkit/model/srdf.hpp"
#include "armkit/planning/moveit_request.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {
namespace fs = std::filesystem;

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

// The URDF of a MotionBenchMaker robot folder ("ur5" -> robots/vamp_ur5/ur5.urdf).
RobotModelPtr robot_of(const std::string& robot) {
  return load_urdf(test::shared_dir() / "robots" / ("vamp_" + robot) / (robot + ".urdf"));
}

TEST(MoveitShared, EveryMbmSceneAndRequestLoads) {
  const fs::path dir = test::shared_dir() / "problems" / "mbm";
  if (!fs::is_directory(dir)) GTEST_SKIP() << "skipped: " << dir << " not found";
  std::map<std::string, RobotModelPtr> robots;
  int scenes = 0, requests = 0, objects = 0, shapes = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    const std::string name = entry.path().filename().string();
    const std::string robot = entry.path().parent_path().parent_path().filename().string();
    SCOPED_TRACE(entry.path().string());
    if (!robots.count(robot)) {
      ASSERT_NO_THROW(robots[robot] = robot_of(robot)) << robot;
    }
    const RobotModel& model = *robots[robot];
    const std::size_t dof = robot == "panda" ? 7 : 6;
    if (starts_with(name, "scene")) {
      ++scenes;
      PlanningSceneDescription s;
      ASSERT_NO_THROW(s = load_moveit_scene(entry.path()));
      EXPECT_GT(s.objects.size(), 0u);
      EXPECT_FALSE(s.robot_model_name.empty());
      EXPECT_GE(s.joint_positions.size(), dof);
      EXPECT_FALSE(s.allowed_pairs.empty());
      objects += static_cast<int>(s.objects.size());
      for (const auto& o : s.objects) {
        EXPECT_FALSE(o.shapes.empty()) << o.id;
        shapes += static_cast<int>(o.shapes.size());
        for (const auto& g : o.shapes) EXPECT_GT(g.size.x(), 0.0) << o.id;
      }
      for (const auto& [joint, q] : s.joint_positions)
        EXPECT_TRUE(model.find_joint(joint)) << "scene names joint '" << joint << "'";
    } else if (starts_with(name, "request")) {
      ++requests;
      MotionPlanRequestDescription r;
      ASSERT_NO_THROW(r = load_motion_plan_request(entry.path()));
      EXPECT_FALSE(r.group_name.empty());
      EXPECT_EQ(r.goal.size(), dof);
      EXPECT_GE(r.start.size(), dof);
      for (const auto& [joint, q] : r.goal) {
        EXPECT_TRUE(model.find_joint(joint)) << "goal names joint '" << joint << "'";
        EXPECT_TRUE(r.start.count(joint)) << "start state lacks goal joint '" << joint << "'";
      }
    }
  }
  EXPECT_GE(scenes, 600);
  EXPECT_EQ(scenes, requests);
  std::cout << "loaded " << scenes << " scenes (" << objects << " objects, " << shapes
            << " shapes) and " << requests << " requests\n";
}

TEST(MoveitShared, BothSrdfsLoadAndNameLinksOfTheirUrdf) {
  struct Case {
    std::string robot, arm_group;
    std::size_t groups;
  };
  for (const Case& c : {Case{"ur5", "manipulator", 2}, Case{"panda", "panda_arm", 3}}) {
    const fs::path dir = test::shared_dir() / "robots" / ("vamp_" + c.robot);
    const fs::path file = dir / (c.robot + ".srdf");
    if (!fs::is_regular_file(file)) GTEST_SKIP() << "skipped: " << file << " not found";
    SCOPED_TRACE(file.string());
    Srdf s;
    ASSERT_NO_THROW(s = load_srdf(file));
    const auto model = robot_of(c.robot);
    EXPECT_EQ(s.groups.size(), c.groups);
    const SrdfGroup* arm = s.find_group(c.arm_group);
    ASSERT_NE(arm, nullptr);
    ASSERT_EQ(arm->chains.size(), 1u);
    EXPECT_TRUE(model->find_link(arm->chains[0].base_link)) << arm->chains[0].base_link;
    EXPECT_TRUE(model->find_link(arm->chains[0].tip_link)) << arm->chains[0].tip_link;
    EXPECT_GT(s.group_states.size(), 0u);
    EXPECT_GT(s.disabled_collisions.size(), 20u);
    for (const auto& p : s.disabled_collisions) {
      EXPECT_TRUE(model->find_link(p.link1)) << p.link1 << " line " << p.where.line;
      EXPECT_TRUE(model->find_link(p.link2)) << p.link2 << " line " << p.where.line;
    }
    for (const auto& st : s.group_states) {
      EXPECT_NE(s.find_group(st.group), nullptr) << st.name;
      for (const auto& [joint, q] : st.values) EXPECT_TRUE(model->find_joint(joint)) << joint;
    }
    std::cout << file.filename().string() << ": " << s.groups.size() << " groups, "
              << s.group_states.size() << " states, " << s.disabled_collisions.size()
              << " disabled pairs, " << s.ignored.size() << " elements ignored\n";
  }
}

}  // namespace
}  // namespace armkit
