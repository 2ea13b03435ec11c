// The IK plugin loader (armkit/bench/ik_plugin.hpp): its errors name the library and the cause.
#include "armkit/bench/ik_plugin.hpp"

#include <gtest/gtest.h>

#include "armkit/core/error.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

KinematicChainPtr mega6_chain() {
  return KinematicChain::extract(load_robot(test::source_dir() / "robots/mega6/mega6.urdf"),
                                 "base_link", "tool0");
}

TEST(IkPlugin, MissingFileIsAFileErrorWithThePath) {
  const std::string msg =
      test::message_of<FileError>([] { bench::load_ik_plugin("no/such/plugin.so"); });
  EXPECT_NE(msg.find("no/such/plugin.so"), std::string::npos) << msg;
}

TEST(IkPlugin, LibraryWithoutTheEntryIsRejectedByName) {
  const std::string msg =
      test::message_of<InvalidArgument>([] { bench::load_ik_plugin(IK_PLUGIN_NO_ENTRY); });
  EXPECT_NE(msg.find(IK_PLUGIN_NO_ENTRY), std::string::npos) << msg;
  EXPECT_NE(msg.find("armkit_ik_plugin_v1"), std::string::npos) << msg;
}

TEST(IkPlugin, WrongAbiVersionIsRejected) {
  const std::string msg =
      test::message_of<InvalidArgument>([] { bench::load_ik_plugin(IK_PLUGIN_ABI_99); });
  EXPECT_NE(msg.find(IK_PLUGIN_ABI_99), std::string::npos) << msg;
  EXPECT_NE(msg.find("ABI version 99"), std::string::npos) << msg;
}

TEST(IkPlugin, JointCountMismatchWithTheChainIsRejected) {
  const bench::IkSolverEntry e = bench::load_ik_plugin(IK_PLUGIN_3_JOINTS);
  EXPECT_EQ(e.name, "fake");
  const std::string msg = test::message_of<InvalidArgument>([&] { e.make(mega6_chain()); });
  EXPECT_NE(msg.find(IK_PLUGIN_3_JOINTS), std::string::npos) << msg;
  EXPECT_NE(msg.find("3 joints"), std::string::npos) << msg;
  EXPECT_NE(msg.find("has 6"), std::string::npos) << msg;
}

TEST(IkPlugin, SpecNameOverridesThePluginsName) {
  const bench::IkSolverEntry e =
      bench::load_ik_plugin_spec(std::string(IK_PLUGIN_6_JOINTS) + ":mine");
  EXPECT_EQ(e.name, "mine");
  const std::unique_ptr<IkSolver> solver = e.make(mega6_chain());
  EXPECT_EQ(solver->name(), "mine");
  const IkResult r = solver->solve(Pose::Identity(), solver->chain().neutral());
  EXPECT_EQ(r.status, IkStatus::kNoSolutionInBudget);
  EXPECT_EQ(bench::load_ik_plugin_spec(IK_PLUGIN_6_JOINTS).name, "fake");
}

}  // namespace
}  // namespace armkit
