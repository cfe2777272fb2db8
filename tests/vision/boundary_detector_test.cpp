// Tests of the boundary-masking detector on synthetic dot-matrix scenes.
#include "detector_scenarios.h"

namespace activelight::vision {
namespace {

using namespace activelight::vision::testing;

// A box inside the pattern only moves spots off their places: boundary
// masking flags it but, as in the thesis, cannot always tell it from a trench.
TEST(BoundaryDetector, FlagsBoxAndTrenchQuietOnFlat)
{
    expectThesisScenarios("boundary", false, {}, false);
}

TEST(BoundaryDetector, FlagsBoxAndTrenchQuietOnFlatUnderVibration)
{
    expectThesisScenarios("boundary", true, {}, false);
}

TEST(BoundaryDetector, SpotsClimbingOutOfThePatternArePositive)
{
    // A wall at the far edge: the far rows climb above the pattern into the ring.
    auto d = calibratedDetector("boundary");
    Scene s;
    s.block = {0, 2, 4, 15, -2.5F, false};
    const Detection det = d->detect(render(s));
    ASSERT_TRUE(det.obstacle);
    EXPECT_EQ(det.kind, ObstacleKind::Positive);
    ASSERT_FALSE(det.regions.empty());
    EXPECT_LE(det.regions[0].y + det.regions[0].height, dotCentre(s, 0, 10).y);
}

TEST(BoundaryDetector, WithoutCompensationAShiftReadsAsObstacle)
{
    auto d = calibratedDetector("boundary", {{"vibration.meanshift", false}});
    const float column = dotCentre(flat(), 10, 1).x - dotCentre(flat(), 10, 0).x;
    EXPECT_TRUE(d->detect(render(shifted(flat(), {0.5F * column, 0.0F}))).obstacle);
}

}  // namespace
}  // namespace activelight::vision
