// Tests of the reduction of the background-subtracted view before encoding.
#include "activelight/agent/pipeline.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

namespace activelight::agent {
namespace {

TEST(SegmentedView, NarrowEnoughOrNoLimitIsPassedThroughUnchanged)
{
    const cv::Mat image(240, 320, CV_8UC1, cv::Scalar(7));
    cv::Mat buffer;
    const cv::Mat same = reduceToWidth(image, 320, buffer);
    EXPECT_EQ(same.data, image.data);
    const cv::Mat wide(480, 640, CV_8UC1, cv::Scalar(7));
    EXPECT_EQ(reduceToWidth(wide, 0, buffer).data, wide.data);
    EXPECT_TRUE(buffer.empty());
}

TEST(SegmentedView, ReducedByTheSmallestWholeFactorWithinTheWidth)
{
    cv::Mat buffer;
    EXPECT_EQ(reduceToWidth(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), 320, buffer).size(), cv::Size(320, 240));
    // 1024 / 320: a factor of 3 would leave 341 columns, so 4.
    EXPECT_EQ(reduceToWidth(cv::Mat(768, 1024, CV_8UC1, cv::Scalar(0)), 320, buffer).size(), cv::Size(256, 192));
    EXPECT_EQ(reduceToWidth(cv::Mat(480, 640, CV_8UC3, cv::Scalar(0, 0, 0)), 400, buffer).size(),
              cv::Size(320, 240));
    EXPECT_EQ(reduceToWidth(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), 640, buffer).size(), cv::Size(640, 480));
}

TEST(SegmentedView, ReductionAveragesEachBlock)
{
    // One bright 2x2 block stays a pixel of the same value; a single bright
    // pixel becomes a quarter of it; the black background stays black.
    cv::Mat image(480, 640, CV_8UC1, cv::Scalar(0));
    image(cv::Rect(100, 60, 2, 2)).setTo(200);
    image.at<std::uint8_t>(301, 401) = 200;
    cv::Mat buffer;
    const cv::Mat view = reduceToWidth(image, 320, buffer);
    ASSERT_EQ(view.size(), cv::Size(320, 240));
    EXPECT_EQ(view.at<std::uint8_t>(30, 50), 200);
    EXPECT_EQ(view.at<std::uint8_t>(150, 200), 50);
    EXPECT_EQ(cv::countNonZero(view), 2);
    // The buffer is reused for the next frame of the same size.
    const std::uint8_t* pixels = buffer.data;
    (void)reduceToWidth(image, 320, buffer);
    EXPECT_EQ(buffer.data, pixels);
}

}  // namespace
}  // namespace activelight::agent
