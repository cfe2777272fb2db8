// Tests of the frame pipeline the thesis' four detectors share
// (detail::ThesisDetector::detect): readiness checks, stage order, timing.
#include "detector_scenarios.h"

namespace activelight::vision {
namespace {

using namespace activelight::vision::testing;

class ThesisDetector : public ::testing::TestWithParam<const char*> {};

TEST_P(ThesisDetector, TimesSegmentShiftAndDecideInOrder)
{
    auto d = calibratedDetector(GetParam());
    ASSERT_NE(d, nullptr);
    const Detection det = d->detect(render(box()));
    ASSERT_TRUE(det.ready);
    ASSERT_GE(det.stages.size(), 3U);
    EXPECT_EQ(det.stages.front().stage, "segment");
    EXPECT_EQ(det.stages[1].stage, "shift");
    EXPECT_EQ(det.stages.back().stage, "decide");
    double sum = 0.0;
    for (const auto& s : det.stages) {
        EXPECT_GE(s.ms, 0.0) << s.stage;
        sum += s.ms;
    }
    EXPECT_GE(det.detectMs + 1e-9, sum);
}

TEST_P(ThesisDetector, FramesOfAnotherSizeOrTypeAreNotReady)
{
    auto d = calibratedDetector(GetParam());
    ASSERT_NE(d, nullptr);
    for (const cv::Mat& bad : {cv::Mat(), cv::Mat(120, 160, CV_8UC3, cv::Scalar::all(0)),
                               cv::Mat(240, 320, CV_8UC1, cv::Scalar::all(0))}) {
        const Detection det = d->detect(bad);
        EXPECT_FALSE(det.ready);
        EXPECT_FALSE(det.obstacle);
        EXPECT_TRUE(det.stages.empty());
    }
    EXPECT_TRUE(d->detect(render(flat())).ready);
}

TEST_P(ThesisDetector, ConfidenceStaysBelowOneHalfOnFlatGround)
{
    auto d = calibratedDetector(GetParam());
    ASSERT_NE(d, nullptr);
    const Detection det = d->detect(render(flat()));
    EXPECT_FALSE(det.obstacle);
    EXPECT_LT(det.confidence, 0.5F);
}

// Once calibrated only the pattern's region is segmented; laser seen
// elsewhere in the last reference frame must not linger in the view.
TEST_P(ThesisDetector, SegmentedViewIsEmptyOutsideThePatternRegion)
{
    auto frames = calibrationFrames(flat());
    const cv::Rect corner(2, 2, 14, 14);
    cv::rectangle(frames.back(), corner, cv::Scalar(40, 40, 240), cv::FILLED);
    auto created = createDetector(GetParam());
    ASSERT_TRUE(created);
    auto& d = *created;
    const Status s = d->calibrate(frames);
    ASSERT_TRUE(s) << s.message();
    ASSERT_TRUE(d->detect(render(flat())).ready);
    const cv::Mat view = d->lastSegmented();
    ASSERT_EQ(view.size(), frames.front().size());
    EXPECT_EQ(cv::countNonZero(view(corner)), 0);
    EXPECT_GT(cv::countNonZero(view), 1000);
}

// Asked for a narrower view, the detector reduces its mask by the same whole
// factor and block average as reduceToWidth; 0 keeps the frame size.
TEST_P(ThesisDetector, SegmentedViewReducedOnRequest)
{
    auto created = createDetector(GetParam());
    ASSERT_TRUE(created);
    auto& d = *created;
    const auto frames = calibrationFrames(flat());
    const Status s = d->calibrate(frames);
    ASSERT_TRUE(s) << s.message();
    ASSERT_TRUE(d->detect(render(flat())).ready);
    const cv::Mat full = d->lastSegmented(0);
    ASSERT_EQ(full.size(), frames.front().size());
    const int half = full.cols / 2;
    const cv::Mat reduced = d->lastSegmented(half);
    ASSERT_EQ(reduced.size(), cv::Size(full.cols / 2, full.rows / 2));
    cv::Mat buffer;
    EXPECT_EQ(cv::norm(reduced, reduceToWidth(full, half, buffer), cv::NORM_INF), 0.0);
    EXPECT_GT(cv::countNonZero(reduced), 250);
    // No wider than asked: the full view, not one shared with the detector.
    const cv::Mat same = d->lastSegmented(full.cols);
    EXPECT_EQ(cv::norm(same, full, cv::NORM_INF), 0.0);
    EXPECT_NE(same.data, d->lastSegmented(full.cols).data);
}

INSTANTIATE_TEST_SUITE_P(All, ThesisDetector,
                         ::testing::Values("camshift", "flow", "boundary", "template"));

}  // namespace
}  // namespace activelight::vision
