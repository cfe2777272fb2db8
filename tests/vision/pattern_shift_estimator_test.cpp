// Tests of MeanShift pattern-shift estimation on synthetic laser masks.
#include "activelight/vision/pattern_shift.h"
#include "activelight/vision/segmentation.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>

namespace activelight::vision {
namespace {

using namespace activelight::vision::testing;

cv::Mat laserMask(const Scene& s)
{
    auto seg = createSegmenter(SegmentationParams{});
    EXPECT_TRUE(seg);
    cv::Mat mask;
    (*seg)->segment(render(s), cv::Rect(0, 0, s.size.width, s.size.height), mask);
    return mask;
}

PatternShiftEstimator estimatorFor(const Scene& s, PatternShiftParams p = {})
{
    PatternShiftEstimator e(p);
    const Status st = e.setReference(laserMask(s), cv::Rect(40, 40, 240, 200));
    EXPECT_TRUE(st) << st.message();
    return e;
}

TEST(PatternShiftEstimator, RecoversKnownShiftsWithinAPixel)
{
    auto e = estimatorFor(flat());
    for (const cv::Point2f by : {cv::Point2f{0.0F, 0.0F}, cv::Point2f{3.0F, -2.0F},
                                 cv::Point2f{-2.5F, 3.5F}, cv::Point2f{1.0F, 4.0F},
                                 cv::Point2f{-4.0F, -1.5F}, cv::Point2f{4.5F, 3.0F}}) {
        Scene s = shifted(flat(), by);
        s.seed = 9;
        const PatternShift r = e.estimate(laserMask(s));
        ASSERT_TRUE(r.valid);
        EXPECT_NEAR(r.shift.x, by.x, 1.0F) << "shift " << by;
        EXPECT_NEAR(r.shift.y, by.y, 1.0F) << "shift " << by;
    }
}

TEST(PatternShiftEstimator, RobustStageIgnoresAnObstacle)
{
    auto e = estimatorFor(flat());
    Scene s = shifted(trench(), {2.0F, -3.0F});
    const PatternShift r = e.estimate(laserMask(s));
    ASSERT_TRUE(r.valid);
    EXPECT_NEAR(r.shift.x, 2.0F, 1.0F);
    EXPECT_NEAR(r.shift.y, -3.0F, 1.0F);
    EXPECT_GT(r.votes, 200);
}

TEST(PatternShiftEstimator, InvalidWithoutReferenceOrLaser)
{
    PatternShiftEstimator e;
    EXPECT_FALSE(e.estimate(cv::Mat::zeros(240, 320, CV_8UC1)).valid);
    EXPECT_FALSE(e.setReference(cv::Mat::zeros(240, 320, CV_8UC1), cv::Rect(0, 0, 320, 240)));
    auto ok = estimatorFor(flat());
    EXPECT_FALSE(ok.estimate(cv::Mat::zeros(240, 320, CV_8UC1)).valid);
    EXPECT_FALSE(ok.estimate(cv::Mat::zeros(100, 100, CV_8UC1)).valid);
}

}  // namespace
}  // namespace activelight::vision
