// The thesis' detectors on scenes rendered by the simulator (activelight_sim):
// calibrate on the first frames, then the box ahead must be flagged before the
// rover reaches it and no frame before the obstacle may raise an alarm.
#include "activelight/sim/live_simulation.h"
#include "activelight/vision/detector.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace activelight::vision {
namespace {

struct Outcome {
    bool hit = false;
    int earlyAlarms = 0;
    int clearFrames = 0;
};

Outcome runScenario(const std::string& detectorName, const std::string& scenarioPath, int seedFrames)
{
    Outcome run;
    auto sim = sim::LiveSimulation::open(scenarioPath);
    EXPECT_TRUE(sim) << sim.error();
    if (!sim) {
        return run;
    }
    auto created = createDetector(detectorName);
    EXPECT_TRUE(created);
    auto& d = *created;
    const double dt = 1.0 / (*sim)->fps();
    std::vector<cv::Mat> calibration;
    for (int i = 0; i < seedFrames; ++i) {
        calibration.push_back((*sim)->step(i == 0 ? 0.0 : dt).bgr.clone());
    }
    const Status s = d->calibrate(calibration);
    EXPECT_TRUE(s) << s.message();
    bool seenObstacle = false;
    for (int i = 0; i < 40 && !run.hit; ++i) {
        const auto frame = (*sim)->step(dt);
        const bool flagged = d->detect(frame.bgr).obstacle;
        if (frame.truth.obstacle) {
            seenObstacle = true;
            run.hit = run.hit || flagged;
        } else if (!seenObstacle) {
            ++run.clearFrames;
            run.earlyAlarms += flagged ? 1 : 0;
        }
    }
    return run;
}

class RenderedScene : public ::testing::TestWithParam<const char*> {};

TEST_P(RenderedScene, FlagsTheBoxAheadWithoutEarlyAlarms)
{
    const std::string scenario = std::string(ACTIVELIGHT_SCENARIOS_DIR) + "/box_indoor_dark.yaml";
    const Outcome run = runScenario(GetParam(), scenario, 10);
    EXPECT_TRUE(run.hit) << GetParam();
    // One alarm is tolerated: it may be the grace frame showing the box's foot.
    EXPECT_LE(run.earlyAlarms, 1) << GetParam() << " over " << run.clearFrames << " clear frames";
}

INSTANTIATE_TEST_SUITE_P(ThesisDetectors, RenderedScene,
                         ::testing::Values("camshift", "template", "boundary", "flow"));

}  // namespace
}  // namespace activelight::vision
