// The template detector's direct correlation over small search windows
// (src/template_match.h) against cv::matchTemplate, measure by measure.
#include "synthetic_scene.h"
#include "template_match_check.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace activelight::vision {
namespace {

using namespace activelight::vision::testing;

cv::Mat randomImage(cv::Size size, cv::RNG& rng, int low = 0, int high = 256)
{
    cv::Mat m(size, CV_8UC1);
    rng.fill(m, cv::RNG::UNIFORM, cv::Scalar::all(low), cv::Scalar::all(high));
    return m;
}

TEST(TemplateMatch, SameAsMatchTemplateOnRandomImages)
{
    cv::RNG rng(7);
    // Widths below, at and past one and several 16-pixel steps; results from
    // a single position to 21 x 21.
    const std::vector<cv::Size> templates{{1, 1},   {5, 3},   {16, 9},  {17, 17},
                                          {31, 40}, {64, 20}, {97, 61}, {211, 130}};
    for (const cv::Size t : templates) {
        for (const int r : {0, 1, 4, 10}) {
            const cv::Mat image = randomImage({t.width + 2 * r, t.height + 2 * r}, rng);
            const cv::Mat templ = randomImage(t, rng);
            expectSameAsMatchTemplate(image, templ,
                                      std::to_string(t.width) + "x" + std::to_string(t.height) +
                                          " r" + std::to_string(r));
        }
    }
}

TEST(TemplateMatch, SameAsMatchTemplateOnSparseBlurredSpots)
{
    cv::RNG rng(11);
    cv::Mat image = cv::Mat::zeros(140, 190, CV_8UC1);
    for (int i = 0; i < 150; ++i) {
        cv::circle(image, {rng.uniform(0, 190), rng.uniform(0, 140)}, rng.uniform(1, 4),
                   cv::Scalar(255), cv::FILLED);
    }
    cv::GaussianBlur(image, image, cv::Size(), 2.5);
    const cv::Mat templ = image(cv::Rect(6, 5, 178, 131)).clone();
    expectSameAsMatchTemplate(image, templ, "spots");
    // A non-continuous view of a larger image, as the detector's search window is.
    expectSameAsMatchTemplate(image(cv::Rect(2, 1, 186, 138)), templ, "spots, view");
}

TEST(TemplateMatch, SameAsMatchTemplateOnDegenerateWindows)
{
    cv::RNG rng(3);
    const cv::Size t(37, 23);
    const cv::Mat zeros = cv::Mat::zeros(t.height + 8, t.width + 8, CV_8UC1);
    const cv::Mat noise = randomImage(zeros.size(), rng);
    // Laser only in part of the image: some windows are empty.
    cv::Mat half = zeros.clone();
    noise(cv::Rect(0, 0, 20, zeros.rows)).copyTo(half(cv::Rect(0, 0, 20, zeros.rows)));
    const cv::Mat constant(zeros.size(), CV_8UC1, cv::Scalar(90));
    const cv::Mat saturated(zeros.size(), CV_8UC1, cv::Scalar(255));
    const std::vector<std::pair<std::string, cv::Mat>> images{
        {"zero image", zeros}, {"noise", noise}, {"half empty", half},
        {"constant", constant}, {"saturated", saturated}};
    const std::vector<std::pair<std::string, cv::Mat>> templates{
        {"zero template", cv::Mat::zeros(t, CV_8UC1)},
        {"constant template", cv::Mat(t, CV_8UC1, cv::Scalar(200))},
        {"noise template", randomImage(t, rng)},
        {"saturated template", cv::Mat(t, CV_8UC1, cv::Scalar(255))}};
    for (const auto& [iName, image] : images) {
        for (const auto& [tName, templ] : templates) {
            expectSameAsMatchTemplate(image, templ, iName + " / " + tName);
        }
    }
}

TEST(TemplateMatch, ExactOnLargeSaturatedPatterns)
{
    // 640 x 480 of 255 with a dimmer template: sums far beyond 32 bits.
    const cv::Mat image(480, 640, CV_8UC1, cv::Scalar(255));
    cv::Mat templ(472, 632, CV_8UC1, cv::Scalar(255));
    templ(cv::Rect(0, 0, 316, 472)).setTo(cv::Scalar(128));
    detail::DirectTemplateMatcher direct;
    direct.setTemplate(templ);
    cv::Mat r;
    direct.match(image, cv::TM_CCORR_NORMED, r);
    const double n = 472.0 * 632.0;
    const double cross = 255.0 * (128.0 * n / 2 + 255.0 * n / 2);
    const double expected = cross / std::sqrt(255.0 * 255.0 * n * (128.0 * 128.0 * n / 2 + 255.0 * 255.0 * n / 2));
    ASSERT_EQ(r.size(), cv::Size(9, 9));
    for (int y = 0; y < r.rows; ++y) {
        for (int x = 0; x < r.cols; ++x) {
            EXPECT_NEAR(r.at<float>(y, x), expected, 1e-6);
        }
    }
    direct.match(image, cv::TM_SQDIFF_NORMED, r);
    const double sq = 127.0 * 127.0 * n / 2;
    EXPECT_NEAR(r.at<float>(4, 4), sq / std::sqrt(255.0 * 255.0 * n * (128.0 * 128.0 * n / 2 + 255.0 * 255.0 * n / 2)), 1e-6);
}

TEST(TemplateMatch, SameAsMatchTemplateOnSyntheticFrames)
{
    const cv::Mat reference = render(flat());
    std::vector<cv::Mat> frames{render(flat()), render(box()), render(trench())};
    for (const cv::Point2f by : {cv::Point2f(1.5F, -1.0F), cv::Point2f(-3.0F, 2.5F)}) {
        frames.push_back(render(shifted(flat(), by)));
        frames.push_back(render(shifted(box(), by)));
    }
    for (const int r : {1, 4, 8}) {
        expectSameOnFrames(reference, frames, r, "synthetic, radius " + std::to_string(r));
    }
    Scene wide = flat();
    wide.size = {640, 480};
    Scene wideBox = box();
    wideBox.size = wide.size;
    expectSameOnFrames(render(wide), {render(wideBox), render(shifted(wide, {2.0F, 1.0F}))}, 6,
                       "synthetic 640x480");
}

TEST(TemplateMatch, UsedOnlyWhereCheaperThanTheDft)
{
    using detail::DirectTemplateMatcher;
    EXPECT_TRUE(DirectTemplateMatcher::cheaperThanDft({208, 128}, {200, 120}));
    EXPECT_TRUE(DirectTemplateMatcher::cheaperThanDft({200, 120}, {200, 120}));
    EXPECT_TRUE(DirectTemplateMatcher::cheaperThanDft({215, 135}, {200, 120}));   // 16 x 16
    EXPECT_FALSE(DirectTemplateMatcher::cheaperThanDft({216, 135}, {200, 120}));  // 17 x 16
    EXPECT_FALSE(DirectTemplateMatcher::cheaperThanDft({300, 220}, {200, 120}));
    EXPECT_FALSE(DirectTemplateMatcher::cheaperThanDft({100, 100}, {200, 120}));
}

}  // namespace
}  // namespace activelight::vision
