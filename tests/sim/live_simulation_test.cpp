// LiveSimulation: the agent's sim:// source.
#include "activelight/sim/live_simulation.h"

#include <gtest/gtest.h>

using namespace activelight;
using namespace activelight::sim;

TEST(LiveSimulation, OpensShippedDemoAndSteps)
{
    auto sim = LiveSimulation::open("demo");
    ASSERT_TRUE(sim) << sim.error();
    LiveSimulation& s = **sim;
    EXPECT_EQ(s.width(), 320);
    EXPECT_GT(s.fps(), 0.0);
    const auto f = s.step(0.1);
    EXPECT_EQ(f.bgr.cols, 320);
    ASSERT_GT(f.jpeg.size(), 100U);
    EXPECT_EQ(static_cast<unsigned char>(f.jpeg[0]), 0xFF);
    EXPECT_EQ(static_cast<unsigned char>(f.jpeg[1]), 0xD8);
    EXPECT_NEAR(f.timeS, 0.1, 1e-12);
    EXPECT_FALSE(f.truth.obstacle);
    EXPECT_EQ(s.rig().rows * s.rig().cols, 400);
}

TEST(LiveSimulation, DrivingTowardsTheBoxEventuallyStrikesItAndStoppingHolds)
{
    auto sim = LiveSimulation::open("demo");
    ASSERT_TRUE(sim) << sim.error();
    (*sim)->setMotion(2.0, 0.0);
    bool struck = false;
    for (int i = 0; i < 40 && !struck; ++i) {
        struck = (*sim)->step(0.1).truth.obstacle;
    }
    ASSERT_TRUE(struck);
    (*sim)->setMotion(0.0, 0.0);
    const auto a = (*sim)->step(0.5);
    const auto b = (*sim)->step(0.5);
    ASSERT_TRUE(a.truth.distanceM && b.truth.distanceM);
    EXPECT_NEAR(*a.truth.distanceM, *b.truth.distanceM, 0.02);  // standing still
}

TEST(LiveSimulation, SetCameraValidatesAndResizes)
{
    auto sim = LiveSimulation::open("demo");
    ASSERT_TRUE(sim) << sim.error();
    const Status bad = (*sim)->setCamera(800, 600, 10, 30, 100);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.message().find("800x600"), std::string::npos);
    EXPECT_FALSE((*sim)->setCamera(320, 240, 60, 30, 100));
    EXPECT_FALSE((*sim)->setCamera(320, 240, 10, 130, 100));
    EXPECT_FALSE((*sim)->setCamera(320, 240, 10, 30, -1));
    ASSERT_TRUE((*sim)->setCamera(640, 480, 15, 50, 60));
    EXPECT_EQ((*sim)->width(), 640);
    EXPECT_DOUBLE_EQ((*sim)->fps(), 15.0);
    const auto f = (*sim)->step(1.0 / 15);
    EXPECT_EQ(f.bgr.rows, 480);
    EXPECT_EQ((*sim)->rig().width, 640);
}

TEST(LiveSimulation, UnknownScenarioIsAnError)
{
    auto sim = LiveSimulation::open("no_such_scenario_anywhere");
    ASSERT_FALSE(sim);
    EXPECT_NE(sim.error().find("no_such_scenario_anywhere"), std::string::npos);
}
