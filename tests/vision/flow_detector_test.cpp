// Tests of the optical-flow detector on synthetic dot-matrix scenes.
#include "detector_scenarios.h"

namespace activelight::vision {
namespace {

using namespace activelight::vision::testing;

// The box's kind is not checked: flow on the periodic lattice aliases (the
// thesis: "noisy and not reliable"); flagging it is what counts here.
TEST(FlowDetector, FlagsBoxAndTrenchQuietOnFlat)
{
    expectThesisScenarios("flow", false, {}, false);
}

TEST(FlowDetector, FlagsBoxAndTrenchQuietOnFlatUnderVibration)
{
    expectThesisScenarios("flow", true, {}, false);
}

TEST(FlowDetector, RejectsAFeaturelessReference)
{
    auto d = createDetector("flow");
    ASSERT_TRUE(d);
    std::vector<cv::Mat> dark(3, cv::Mat(240, 320, CV_8UC3, cv::Scalar(20, 20, 20)));
    const Status s = (*d)->calibrate(dark);
    EXPECT_FALSE(s);
    EXPECT_NE(s.message().find("flow"), std::string::npos);
    EXPECT_FALSE((*d)->calibrated());
    EXPECT_FALSE((*d)->detect(dark[0]).ready);
}

TEST(FlowDetector, RecalibratesWhenSegmentationChanges)
{
    auto d = calibratedDetector("flow");
    ASSERT_TRUE(d->setParams({{"segment.method", std::string("hsv")}}).empty());
    EXPECT_TRUE(d->calibrated());
    EXPECT_FALSE(d->detect(render(flat())).obstacle);
    EXPECT_TRUE(d->detect(render(trench())).obstacle);
}

}  // namespace
}  // namespace activelight::vision
