// A link that closes in the middle of a motion: the execution stops at once with the hardware's
// reason, and the report says how far it got (docs/reliability.md, "link closed mid-motion").

#include <gtest/gtest.h>

#include "armkit/execution/rig.hpp"
#include "armkit/plan/plan_io.hpp"
#include "test_support.hpp"

namespace armkit {
namespace {

// Forwards to the simulated arm until `reads` readings were taken, then fails as a driver whose
// port went away does.
class LinkCutAfter : public HardwareInterface {
 public:
  LinkCutAfter(std::unique_ptr<HardwareInterface> inner, int good_reads)
      : inner_(std::move(inner)), reads_left_(good_reads) {}
  const std::vector<std::string>& joint_names() const override { return inner_->joint_names(); }
  bool truth(TruthState& out) const override { return inner_->truth(out); }
  int reads = 0;

 protected:
  void on_configure() override { inner_->configure(); }
  void on_activate() override { inner_->activate(); }
  void on_deactivate() override { inner_->deactivate(); }
  bool on_read(JointState& state) override {
    ++reads;
    if (reads_left_-- <= 0) {
      set_error("link lost (the port closed)");
      return false;
    }
    return inner_->read(state);
  }
  bool on_write(const JointCommand& command, double period_s) override {
    return inner_->write(command, period_s);
  }
  bool on_set_gripper(bool closed, double mass_kg, const Vec3& p_tip_com) override {
    return inner_->set_gripper(closed, mass_kg, p_tip_com);
  }

 private:
  std::unique_ptr<HardwareInterface> inner_;
  int reads_left_;
};

TEST(LinkLoss, AnExecutionStopsAtOnceWithTheHardwaresReason) {
  const auto dir = test::source_dir();
  const auto plan_file = dir / "fuzz" / "seeds" / "plan" / "one_segment.plan.json";
  if (!std::filesystem::exists(plan_file)) GTEST_SKIP() << "skipped: " << plan_file << " not found";
  Plan plan = read_plan_file(plan_file);
  plan.robot_file = (dir / "robots" / "mega6" / "mega6.urdf").string();
  ExecutionRig rig = make_rig(plan);
  auto cut = std::make_unique<LinkCutAfter>(std::move(rig.hardware), 800);
  LinkCutAfter* link = cut.get();
  rig.hardware = std::move(cut);
  const ExecutionReport r = execute(plan, rig);
  EXPECT_FALSE(r.completed);
  EXPECT_EQ(r.fault, "hardware: link lost (the port closed)");
  EXPECT_EQ(link->reads, 801) << "no reading is attempted after the failed one";
  // 1 kHz: 0.5 s of preroll, then 0.3 s into the 0.73 s motion.
  EXPECT_NEAR(r.duration_s, 0.8, 0.01);
}

}  // namespace
}  // namespace armkit
