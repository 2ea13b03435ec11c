// Scenarios on the shared robots (ARMKIT_SHARED_DIR): skipped when the shared data is absent.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "armkit/task/pick_place.hpp"
#include "armkit/task/scenario.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

namespace fs = std::filesystem;

// UR5 shelf: boxes square to the shelf, 9.8° and 10.3° off the direction from the base. Before
// the grasps came from the faces, the fingers closed to 57.8 and 58.1 mm on these 50 mm boxes.
TEST(SharedScenario, Ur5ShelfClosesOnEveryBoxAtItsWidth) {
  if (!fs::exists(test::shared_dir() / "robots" / "ur5" / "ur5.urdf"))
    GTEST_SKIP() << "skipped: " << (test::shared_dir() / "robots" / "ur5") << " not found";
  // The scenario names its robot through ${ARMKIT_SHARED_DIR}: the same folder as the test's.
  ::setenv("ARMKIT_SHARED_DIR", test::shared_dir().c_str(), 0);
  const fs::path f = test::source_dir() / "scenarios" / "shared" / "ur5_shelf.yaml";
  ASSERT_TRUE(check_scenario(f).empty()) << ::testing::PrintToString(check_scenario(f));
  std::vector<std::string> warnings;
  ScenarioPlanOptions po;
  po.warnings = &warnings;
  const Plan plan = plan_scenario(load_scenario(f), po);
  ASSERT_TRUE(plan.success) << (plan.failure ? plan.failure->stage + ": " + plan.failure->reason
                                             : "");
  EXPECT_TRUE(warnings.empty()) << ::testing::PrintToString(warnings);
  int closes = 0;
  for (const auto& seg : plan.segments)
    if (seg.event.type == GripperEvent::Type::kClose) {
      ++closes;
      EXPECT_LT(std::abs(seg.event.gap - 0.05), 1e-3) << seg.object << ": " << seg.event.gap;
    }
  EXPECT_EQ(closes, 2);
}

}  // namespace
}  // namespace armkit

#include "armkit/model/load.hpp"

namespace armkit {
namespace {

// Without robot.tip, a Panda plans its 7 arm joints: the default tip is no finger.
TEST(SharedScenario, PandaDefaultTipIsNoFinger) {
  const fs::path urdf = test::shared_dir() / "robots" / "franka_panda" / "fer_with_hand.urdf";
  if (!fs::exists(urdf)) GTEST_SKIP() << "skipped: " << urdf << " not found";
  const ScenarioJoints j = scenario_joints(*load_robot(urdf));
  EXPECT_EQ(j.tip, "fer_hand_tcp");
  EXPECT_EQ(j.planned.size(), 7u) << ::testing::PrintToString(j.planned);
  EXPECT_EQ(j.others, std::vector<std::string>{"fer_finger_joint1"});
}

}  // namespace
}  // namespace armkit
