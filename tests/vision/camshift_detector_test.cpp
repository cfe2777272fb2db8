// Tests of the CamShift detector on synthetic dot-matrix scenes.
#include "detector_scenarios.h"

namespace activelight::vision {
namespace {

using namespace activelight::vision::testing;

// Every single frame is judged here (persistence 1); the default of two
// frames in a row is checked below. The synthetic ground carries a strongly
// red-varying texture that stays put while vibration moves the pattern over
// it: the thesis' hsv rule ignores that texture, the default contrast rule
// does not (see the low-contrast tests below for what contrast is for).
TEST(CamShiftDetector, FlagsBoxAndTrenchQuietOnFlat)
{
    expectThesisScenarios("camshift", false, {{"detector.persistence", std::int64_t{1}},
                                              {"segment.method", std::string("hsv")}});
}

TEST(CamShiftDetector, FlagsBoxAndTrenchQuietOnFlatUnderVibration)
{
    expectThesisScenarios("camshift", true, {{"detector.persistence", std::int64_t{1}},
                                             {"segment.method", std::string("hsv")}});
}

// Daylight on bright grey ground: the laser only tints the ground pink.
cv::Mat daylight(const cv::Mat& dark)
{
    cv::Mat out;
    dark.convertTo(out, CV_8UC3, 0.25, 110.0);
    return out;
}

std::vector<cv::Mat> daylightCalibration()
{
    std::vector<cv::Mat> frames;
    for (const auto& f : calibrationFrames(flat())) {
        frames.push_back(daylight(f));
    }
    return frames;
}

TEST(CamShiftDetector, DefaultSegmentationCalibratesUnderDaylight)
{
    const auto frames = daylightCalibration();
    auto hsv = createDetector("camshift");
    ASSERT_TRUE(hsv);
    ASSERT_TRUE((*hsv)->setParams({{"segment.method", std::string("hsv")}}).empty());
    EXPECT_FALSE((*hsv)->calibrate(frames));

    auto d = createDetector("camshift");
    ASSERT_TRUE(d);
    EXPECT_EQ(asString((*d)->params().at("segment.method")), "contrast");
    ASSERT_TRUE((*d)->setParams({{"detector.persistence", std::int64_t{1}}}).empty());
    const Status s = (*d)->calibrate(frames);
    ASSERT_TRUE(s) << s.message();
    for (std::uint64_t seed = 77; seed < 81; ++seed) {
        Scene flatScene = flat();
        flatScene.seed = seed;
        EXPECT_FALSE((*d)->detect(daylight(render(flatScene))).obstacle) << seed;
        Scene boxScene = box();
        boxScene.seed = seed;
        EXPECT_TRUE((*d)->detect(daylight(render(boxScene))).obstacle) << seed;
    }
}

TEST(CamShiftDetector, NeedsTwoDeformedFramesInARowByDefault)
{
    auto d = calibratedDetector("camshift");
    EXPECT_FALSE(d->detect(render(trench())).obstacle);
    EXPECT_FALSE(d->detect(render(flat())).obstacle);
    EXPECT_FALSE(d->detect(render(trench())).obstacle);
    const Detection second = d->detect(render(trench()));
    EXPECT_TRUE(second.obstacle);
    EXPECT_EQ(second.kind, ObstacleKind::Negative);
}

// Persistence follows the deformation: two deformed frames in a row count
// only when the second one's deformation lies where the first one's did (the
// same or a neighbouring tile), so deformations that appear in a different
// place every frame, as segmentation noise does, are not an obstacle.
TEST(CamShiftDetector, PersistenceNeedsTheDeformationInOnePlace)
{
    const auto boxAt = [](int row0, int col0) {
        Scene s;
        s.block = {row0, row0 + 3, col0, col0 + 3, -0.7F, false};
        return s;
    };
    // hsv: the synthetic ground's red texture is not read as deformation.
    auto d = calibratedDetector("camshift", {{"segment.method", std::string("hsv")}});
    EXPECT_FALSE(d->detect(render(boxAt(12, 1))).obstacle);
    EXPECT_FALSE(d->detect(render(boxAt(12, 15))).obstacle) << "elsewhere than the last frame's";
    EXPECT_TRUE(d->detect(render(boxAt(12, 15))).obstacle);
    EXPECT_TRUE(d->detect(render(boxAt(11, 15))).obstacle) << "a deformation moving on";
}

TEST(CamShiftDetector, NotReadyBeforeCalibration)
{
    auto d = createDetector("camshift");
    ASSERT_TRUE(d);
    EXPECT_FALSE((*d)->calibrated());
    EXPECT_FALSE((*d)->detect(render(flat())).ready);
}

TEST(CamShiftDetector, ReportsPoseAndTimings)
{
    auto d = calibratedDetector("camshift");
    const Detection det = d->detect(render(flat()));
    EXPECT_NEAR(det.pose.center.x, 160.0F, 10.0F);
    EXPECT_GT(det.pose.size.area(), 1000.0F);
    EXPECT_FALSE(det.stages.empty());
    EXPECT_GT(det.detectMs, 0.0);
    EXPECT_EQ(d->lastSegmented().size(), cv::Size(320, 240));
}

TEST(CamShiftDetector, VibrationOffMissesShiftsAsDeformation)
{
    // Without MeanShift compensation a shifted pattern reads as a moved
    // centre: the thesis' failure mode, kept selectable.
    auto d = calibratedDetector("camshift", {{"vibration.meanshift", false},
                                             {"detector.persistence", std::int64_t{1}}});
    const Detection det = d->detect(render(shifted(flat(), {0.0F, 8.0F})));
    EXPECT_TRUE(det.obstacle);
}

// The sparse back-projection indexes columns with 16 bits: a wider pattern
// region is refused at calibration with a clear error, not mid-frame.
TEST(CamShiftDetector, RefusesPatternRegionsWiderThanItsColumnIndex)
{
    std::vector<cv::Mat> frames;
    cv::RNG rng(9);
    for (int i = 0; i < 4; ++i) {
        cv::Mat f(24, 65600, CV_8UC3, cv::Scalar(30, 35, 40));
        cv::Mat noise(f.size(), CV_8UC3);
        rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(2));
        cv::add(f, noise, f);
        for (const int x : {20, 60, 100, 32000, 65480, 65560}) {
            cv::circle(f, cv::Point(x, 12), 2, cv::Scalar(40, 40, 230), cv::FILLED);
        }
        frames.push_back(f);
    }
    auto d = createDetector("camshift");
    ASSERT_TRUE(d);
    const Status s = (*d)->calibrate(frames);
    ASSERT_FALSE(s);
    EXPECT_NE(s.message().find("65534"), std::string::npos) << s.message();
    EXPECT_FALSE((*d)->calibrated());
}

TEST(CamShiftDetector, RejectsBadParameters)
{
    auto d = createDetector("camshift");
    ASSERT_TRUE(d);
    const auto errors = (*d)->setParams({{"camshift.tiles", std::int64_t{9}}, {"camshift.size_change", 3.0}});
    ASSERT_EQ(errors.size(), 1U);
    EXPECT_EQ(errors[0].name, "camshift.tiles");
    EXPECT_NE(errors[0].message.find("[1, 6]"), std::string::npos);
    EXPECT_DOUBLE_EQ(asDouble((*d)->params().at("camshift.size_change")), 5.0);
}

}  // namespace
}  // namespace activelight::vision
