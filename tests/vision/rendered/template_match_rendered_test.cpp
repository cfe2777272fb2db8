// The template detector's direct correlation (src/template_match.h) against
// cv::matchTemplate on frames rendered by the simulator (activelight_sim).
#include "../template_match_check.h"
#include "activelight/sim/live_simulation.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace activelight::vision {
namespace {

using namespace activelight::vision::testing;

class RenderedTemplateMatch : public ::testing::TestWithParam<const char*> {};

TEST_P(RenderedTemplateMatch, SameAsMatchTemplate)
{
    const std::string path = std::string(ACTIVELIGHT_SCENARIOS_DIR) + "/" + GetParam();
    auto sim = sim::LiveSimulation::open(path);
    ASSERT_TRUE(sim) << sim.error();
    const double dt = 1.0 / (*sim)->fps();
    const cv::Mat reference = (*sim)->step(0.0).bgr.clone();
    // Frames across the approach, the obstacle ahead included.
    std::vector<cv::Mat> frames;
    for (int i = 1; i <= 40; ++i) {
        const auto frame = (*sim)->step(dt);
        if (i % 5 == 0) {
            frames.push_back(frame.bgr.clone());
        }
    }
    for (const int r : {2, 5}) {
        expectSameOnFrames(reference, frames, r,
                           std::string(GetParam()) + ", radius " + std::to_string(r));
    }
}

INSTANTIATE_TEST_SUITE_P(Scenarios, RenderedTemplateMatch,
                         ::testing::Values("box_indoor_dark.yaml", "precipice_sand_night.yaml"));

}  // namespace
}  // namespace activelight::vision
