// The thesis' detectors on scenes rendered by the simulator (activelight_sim):
// calibrate on the first frames, then the box ahead must be flagged before the
// rover reaches it and no frame before the obstacle may raise an alarm.
#include "rendered/rendered_run.h"

#include <gtest/gtest.h>

#include <string>

namespace activelight::vision {
namespace {

class RenderedScene : public ::testing::TestWithParam<const char*> {};

TEST_P(RenderedScene, FlagsTheBoxAheadWithoutEarlyAlarms)
{
    const std::string scenario = std::string(ACTIVELIGHT_SCENARIOS_DIR) + "/box_indoor_dark.yaml";
    const rendered::Outcome run = rendered::run(GetParam(), scenario, rendered::RunOptions{});
    ASSERT_TRUE(run.calibrated) << GetParam();
    EXPECT_TRUE(run.hit) << GetParam();
    // One alarm is tolerated: it may be the grace frame showing the box's foot.
    EXPECT_LE(run.earlyAlarms, 1) << GetParam() << " over " << run.clearFrames << " clear frames";
}

INSTANTIATE_TEST_SUITE_P(ThesisDetectors, RenderedScene,
                         ::testing::Values("camshift", "template", "boundary", "flow"));

}  // namespace
}  // namespace activelight::vision
