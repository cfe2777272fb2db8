// Tests of MeanShift pattern-shift estimation on synthetic laser masks.
#include "activelight/vision/pattern_shift.h"
#include "activelight/vision/segmentation.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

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

// cv::moments(mask(r), true) for the rectangle maskMoments clips r to.
void expectMomentsOf(const cv::Mat& mask, cv::Rect r)
{
    const MaskMoments m = maskMoments(mask, r);
    const cv::Rect clipped = r & cv::Rect(0, 0, mask.cols, mask.rows);
    if (clipped.empty()) {
        EXPECT_EQ(m.count, 0) << r;
        EXPECT_EQ(m.sumX, 0) << r;
        EXPECT_EQ(m.sumY, 0) << r;
        return;
    }
    const cv::Moments mo = cv::moments(mask(clipped), true);
    EXPECT_EQ(static_cast<double>(m.count), mo.m00) << mask.size() << " " << r;
    EXPECT_EQ(static_cast<double>(m.sumX - clipped.x * m.count), mo.m10) << mask.size() << " " << r;
    EXPECT_EQ(static_cast<double>(m.sumY - clipped.y * m.count), mo.m01) << mask.size() << " " << r;
}

TEST(MaskMoments, EqualsOpenCvBinaryMomentsOnRandomMasks)
{
    cv::RNG rng(7);
    // Widths below one SIMD step, around it, a 320/640 frame, and rows longer
    // than one 255-step group (4080 px); laser densities sparse to full.
    for (const cv::Size size : {cv::Size(5, 7), cv::Size(16, 3), cv::Size(17, 9), cv::Size(33, 20),
                                cv::Size(320, 240), cv::Size(640, 48), cv::Size(5000, 3)}) {
        for (const double density : {0.02, 0.3, 1.0}) {
            cv::Mat values(size, CV_8UC1);
            rng.fill(values, cv::RNG::UNIFORM, 0, 256);
            cv::Mat mask;
            cv::threshold(values, mask, 255.0 * (1.0 - density) - 0.5, 255, cv::THRESH_BINARY);
            if (density >= 1.0) {
                mask.setTo(1);  // any non-zero value counts, not only 255
            }
            expectMomentsOf(mask, cv::Rect(0, 0, size.width, size.height));
            for (int k = 0; k < 60; ++k) {
                const int x = rng.uniform(-5, size.width + 2);
                const int y = rng.uniform(-5, size.height + 2);
                const int w = rng.uniform(0, std::min(size.width, 70) + 8);
                const int h = rng.uniform(0, size.height + 3);
                expectMomentsOf(mask, cv::Rect(x, y, w, h));
            }
            // Every start column near the right edge, every short width.
            for (int x = std::max(0, size.width - 20); x < size.width; ++x) {
                for (int w = 1; x + w <= size.width && w <= 20; ++w) {
                    expectMomentsOf(mask, cv::Rect(x, 0, w, size.height));
                }
            }
        }
    }
}

TEST(MaskMoments, SubMatrixAndWrongType)
{
    cv::Mat mask = cv::Mat::zeros(50, 60, CV_8UC1);
    cv::rectangle(mask, cv::Rect(10, 12, 25, 7), cv::Scalar(255), cv::FILLED);
    const cv::Mat inner = mask(cv::Rect(5, 6, 40, 30));  // not continuous
    const MaskMoments m = maskMoments(inner, cv::Rect(0, 0, 40, 30));
    EXPECT_EQ(m.count, 25 * 7);
    EXPECT_EQ(m.sumX, 7 * (5 + 29) * 25 / 2);  // columns 5..29 of the sub-matrix
    EXPECT_EQ(m.sumY, 25 * (6 + 12) * 7 / 2);  // rows 6..12
    expectMomentsOf(inner, cv::Rect(3, 2, 30, 20));
    const MaskMoments none = maskMoments(cv::Mat::ones(10, 10, CV_16UC1), cv::Rect(0, 0, 10, 10));
    EXPECT_EQ(none.count, 0);
}

}  // namespace
}  // namespace activelight::vision
