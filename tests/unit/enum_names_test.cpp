// Enum name tables (armkit/core/enum_names.hpp) and the to_string / *_from_string functions of the
// layers built on them: every name both ways, the fallbacks, and the parsers' messages word for
// word.

#include "armkit/core/enum_names.hpp"

#include <gtest/gtest.h>

#include <string>

#include "armkit/control/controller.hpp"
#include "armkit/control/hardware_interface.hpp"
#include "armkit/control/safety.hpp"
#include "armkit/core/error.hpp"
#include "armkit/model/robot_model.hpp"
#include "armkit/plan/plan.hpp"
#include "armkit/trajectory/time_parameterization.hpp"

namespace armkit {
namespace {

enum class Color { kRed, kGreen, kBlue, kUnnamed };

constexpr EnumName<Color> kColorNames[] = {
    {Color::kRed, "red"}, {Color::kGreen, "green"}, {Color::kBlue, "blue"}, {Color::kRed, "rouge"}};

// The lookups are constant expressions.
static_assert(enum_from_name(kColorNames, "green") == Color::kGreen);
static_assert(std::string_view(enum_name(kColorNames, Color::kBlue, "?")) == "blue");

TEST(EnumNames, NameOfEveryValueAndBack) {
  for (Color c : {Color::kRed, Color::kGreen, Color::kBlue}) {
    const char* name = enum_name(kColorNames, c, "?");
    EXPECT_EQ(enum_from_name(kColorNames, name), c) << name;
  }
}

TEST(EnumNames, FirstEntryNamesAValueLaterOnesAreAliases) {
  EXPECT_STREQ(enum_name(kColorNames, Color::kRed, "?"), "red");
  EXPECT_EQ(enum_from_name(kColorNames, "rouge"), Color::kRed);
}

TEST(EnumNames, ValueWithoutEntryGivesTheFallback) {
  EXPECT_STREQ(enum_name(kColorNames, Color::kUnnamed, "unknown"), "unknown");
  EXPECT_STREQ(enum_name(kColorNames, static_cast<Color>(42), "?"), "?");
}

TEST(EnumNames, UnknownNameIsNulloptAndMatchingIsExact) {
  for (const char* name : {"", "Red", "red ", "gree", "greens"})
    EXPECT_FALSE(enum_from_name(kColorNames, name).has_value()) << "'" << name << "'";
}

TEST(EnumNames, NamesTextListsTheTableInOrder) {
  constexpr EnumName<Color> one[] = {{Color::kRed, "red"}};
  constexpr EnumName<Color> two[] = {{Color::kRed, "red"}, {Color::kBlue, "blue"}};
  EXPECT_EQ(enum_names_text(one), "red");
  EXPECT_EQ(enum_names_text(two), "red or blue");
  EXPECT_EQ(enum_names_text(kColorNames), "red, green, blue or rouge");
}

TEST(EnumNames, IntegerKeysForCEnums) {
  constexpr EnumName<int> states[] = {{0, "zero"}, {3, "three"}};
  EXPECT_STREQ(enum_name(states, 3, "unknown"), "three");
  EXPECT_STREQ(enum_name(states, 1, "unknown"), "unknown");
}

// The layers' names are part of file formats and messages: pinned here.

TEST(EnumNames, SegmentKind) {
  const std::pair<SegmentKind, const char*> names[] = {
      {SegmentKind::kTransit, "transit"}, {SegmentKind::kApproach, "approach"},
      {SegmentKind::kLift, "lift"},       {SegmentKind::kPlace, "place"},
      {SegmentKind::kRetreat, "retreat"}, {SegmentKind::kPath, "path"}};
  for (const auto& [kind, name] : names) {
    EXPECT_STREQ(to_string(kind), name);
    EXPECT_EQ(segment_kind_from_string(name), kind) << name;
  }
  EXPECT_FALSE(segment_kind_from_string("Transit").has_value());
  EXPECT_STREQ(to_string(static_cast<SegmentKind>(99)), "transit");
}

TEST(EnumNames, ControllerKindAcceptsAliasesAndSaysWhatItExpects) {
  EXPECT_STREQ(to_string(ControllerKind::kOpenLoop), "open-loop");
  EXPECT_STREQ(to_string(ControllerKind::kPid), "pid");
  EXPECT_STREQ(to_string(ControllerKind::kHybrid), "hybrid");
  for (const char* name : {"open-loop", "open_loop", "openloop"})
    EXPECT_EQ(controller_kind_from_string(name), ControllerKind::kOpenLoop) << name;
  EXPECT_EQ(controller_kind_from_string("pid"), ControllerKind::kPid);
  EXPECT_EQ(controller_kind_from_string("hybrid"), ControllerKind::kHybrid);
  try {
    controller_kind_from_string("lqr");
    FAIL() << "nothing thrown";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "controller 'lqr': expected open-loop, pid or hybrid");
  }
}

TEST(EnumNames, StatesAndStatuses) {
  EXPECT_STREQ(to_string(HardwareState::kUnconfigured), "unconfigured");
  EXPECT_STREQ(to_string(HardwareState::kInactive), "inactive");
  EXPECT_STREQ(to_string(HardwareState::kActive), "active");
  EXPECT_STREQ(to_string(HardwareState::kFinalized), "finalized");
  EXPECT_STREQ(to_string(static_cast<HardwareState>(99)), "?");
  EXPECT_STREQ(to_string(SafetyState::kOk), "ok");
  EXPECT_STREQ(to_string(static_cast<SafetyState>(99)), "unknown");
  EXPECT_STREQ(to_string(static_cast<Fault>(3)), "unknown");  // a mask of two faults is no fault
  EXPECT_STREQ(to_string(TimingStatus::kSuccess), "success");
  EXPECT_STREQ(to_string(TimingStatus::kNotOptimal), "not_optimal");
  EXPECT_STREQ(to_string(TimingStatus::kFailed), "failed");
  EXPECT_STREQ(to_string(static_cast<TimingStatus>(99)), "unknown");
  EXPECT_STREQ(to_string(JointType::kRevolute), "revolute");
  EXPECT_STREQ(to_string(JointType::kContinuous), "continuous");
  EXPECT_STREQ(to_string(JointType::kPrismatic), "prismatic");
  EXPECT_STREQ(to_string(JointType::kFixed), "fixed");
  EXPECT_STREQ(to_string(static_cast<JointType>(99)), "?");
}

}  // namespace
}  // namespace armkit
