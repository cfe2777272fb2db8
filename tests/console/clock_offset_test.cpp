// ClockOffsetEstimator: NTP-style offset from the fastest recent round trip.
#include "activelight/console/clock_offset.h"

#include <gtest/gtest.h>

namespace activelight::console {
namespace {

TEST(ClockOffsetEstimator, SymmetricRoundTripGivesTheExactOffset)
{
    ClockOffsetEstimator e;
    EXPECT_FALSE(e.hasEstimate());
    // Console sends at 1000, agent (clock +500) answers at its 1500 + 10, console receives at 1020.
    e.addSample(1000, 1510, 1020);
    ASSERT_TRUE(e.hasEstimate());
    EXPECT_EQ(e.offsetUs(), 500);
    EXPECT_EQ(e.roundTripUs(), 20);
    EXPECT_EQ(e.toAgentClock(2000), 2500);
}

TEST(ClockOffsetEstimator, PrefersTheFastestRoundTrip)
{
    ClockOffsetEstimator e;
    e.addSample(0, 900, 1000);      // slow, asymmetric: offset estimate 400
    e.addSample(2000, 2510, 2020);  // fast: 500
    e.addSample(3000, 3300, 3800);  // slow again
    EXPECT_EQ(e.offsetUs(), 500);
    EXPECT_EQ(e.roundTripUs(), 20);
}

TEST(ClockOffsetEstimator, ForgetsSamplesOutsideTheWindow)
{
    ClockOffsetEstimator e(2);
    e.addSample(0, 100, 10);      // fast but old
    e.addSample(100, 1250, 200);  // offset 1100, rtt 100
    e.addSample(300, 1450, 400);  // offset 1100, rtt 100
    EXPECT_EQ(e.roundTripUs(), 100);
    EXPECT_EQ(e.offsetUs(), 1100);
}

TEST(ClockOffsetEstimator, IgnoresSamplesWhereTheClockSteppedBack)
{
    ClockOffsetEstimator e;
    e.addSample(1000, 5000, 900);
    EXPECT_FALSE(e.hasEstimate());
    e.reset();
    EXPECT_EQ(e.offsetUs(), 0);
}

}  // namespace
}  // namespace activelight::console
