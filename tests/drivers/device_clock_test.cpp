// The device clock on the host's time line: the lower envelope of the arrival offsets.

#include "armkit/drivers/device_clock.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "armkit/core/error.hpp"

namespace armkit {
namespace {

TEST(DeviceClock, TakesTheFastestArrivalsOffset) {
  DeviceClock clock;
  EXPECT_FALSE(clock.valid());
  EXPECT_EQ(clock.offset(), 0.0);
  // The device counts from 0 while the host is at 100 s; frames take 1 ms to 4 ms.
  const double delays[] = {0.003, 0.004, 0.001, 0.002, 0.004, 0.003};
  for (int k = 0; k < 6; ++k) clock.observe(0.01 * k, 100.0 + 0.01 * k + delays[k]);
  EXPECT_TRUE(clock.valid());
  EXPECT_NEAR(clock.offset(), 100.001, 1e-12);
  EXPECT_NEAR(clock.host_time(0.05), 100.051, 1e-12);
}

TEST(DeviceClock, AStalledDeviceShowsAsOlderReadingsNotAsANewOffset) {
  DeviceClock clock;
  for (int k = 0; k < 100; ++k) clock.observe(0.01 * k, 5.0 + 0.01 * k + 0.001);
  // The device stops for 80 ms, then catches up: its stamps arrive late.
  for (int k = 100; k < 110; ++k) clock.observe(0.01 * k, 5.0 + 0.01 * k + 0.081);
  EXPECT_NEAR(clock.offset(), 5.001, 1e-12);
  // A reading stamped 1.09 s, read at host 6.171 s, was taken 80 ms before its arrival.
  EXPECT_NEAR(6.171 - clock.host_time(1.09), 0.08, 1e-9);
}

TEST(DeviceClock, FollowsDriftOverTheWindowAndRestartsWithTheDevice) {
  DeviceClock clock(1.0);
  clock.observe(0.0, 10.000);  // a fast frame, then slower ones for longer than the window
  for (int k = 1; k <= 150; ++k) clock.observe(0.01 * k, 10.0 + 0.01 * k + 0.002);
  EXPECT_NEAR(clock.offset(), 10.002, 1e-12) << "the fast frame has left the window";
  // The device restarts: its clock goes back to 0, and the old offset no longer applies.
  clock.observe(0.0, 20.0);
  EXPECT_NEAR(clock.offset(), 20.0, 1e-12);
  clock.observe(std::nan(""), 21.0);
  clock.observe(0.01, HUGE_VAL);
  EXPECT_NEAR(clock.offset(), 20.0, 1e-12) << "non-finite times are ignored";
  clock.reset();
  EXPECT_FALSE(clock.valid());
}

TEST(DeviceClock, RejectsABadWindow) {
  for (const double w : {0.0, -1.0, std::nan(""), HUGE_VAL})
    EXPECT_THROW(DeviceClock{w}, InvalidArgument) << w;
}

}  // namespace
}  // namespace armkit
