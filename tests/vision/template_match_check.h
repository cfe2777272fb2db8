// Checks of the template detector's direct correlation (src/template_match.h)
// against cv::matchTemplate, shared by the synthetic and rendered tests.
#pragma once

#include "activelight/vision/segmentation.h"
#include "template_match.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace activelight::vision::testing {

struct MatchMeasure {
    int method;
    const char* name;
};

inline const std::vector<MatchMeasure>& matchMeasures()
{
    static const std::vector<MatchMeasure> m{{cv::TM_SQDIFF_NORMED, "sqdiff_normed"},
                                             {cv::TM_CCORR_NORMED, "ccorr_normed"},
                                             {cv::TM_CCOEFF_NORMED, "ccoeff_normed"}};
    return m;
}

// matchTemplate works in single-precision DFTs; the direct sums are exact,
// so the two differ by float rounding only.
constexpr double kMatchTolerance = 2e-4;

// Every normalised measure of `templ` over `image`: same result size, every
// value within kMatchTolerance of cv::matchTemplate's, and the same best
// score (the location may differ only between offsets scoring the same).
inline void expectSameAsMatchTemplate(const cv::Mat& image, const cv::Mat& templ,
                                      const std::string& what)
{
    detail::DirectTemplateMatcher direct;
    direct.setTemplate(templ);
    for (const auto& m : matchMeasures()) {
        SCOPED_TRACE(what + ", " + m.name);
        cv::Mat expected;
        cv::Mat actual;
        cv::matchTemplate(image, templ, expected, m.method);
        direct.match(image, m.method, actual);
        ASSERT_EQ(actual.size(), expected.size());
        ASSERT_EQ(actual.type(), CV_32F);
        double worst = 0.0;
        cv::Point where;
        for (int y = 0; y < actual.rows; ++y) {
            for (int x = 0; x < actual.cols; ++x) {
                const double d = std::abs(actual.at<float>(y, x) - expected.at<float>(y, x));
                if (d > worst) {
                    worst = d;
                    where = {x, y};
                }
            }
        }
        EXPECT_LE(worst, kMatchTolerance)
            << "at " << where.x << "," << where.y << ": " << actual.at<float>(where) << " vs "
            << expected.at<float>(where);
        double eMin = 0.0;
        double eMax = 0.0;
        double aMin = 0.0;
        double aMax = 0.0;
        cv::Point eMinL;
        cv::Point eMaxL;
        cv::Point aMinL;
        cv::Point aMaxL;
        cv::minMaxLoc(expected, &eMin, &eMax, &eMinL, &eMaxL);
        cv::minMaxLoc(actual, &aMin, &aMax, &aMinL, &aMaxL);
        const bool sq = m.method == cv::TM_SQDIFF_NORMED;
        const cv::Point aBest = sq ? aMinL : aMaxL;
        const cv::Point eBest = sq ? eMinL : eMaxL;
        EXPECT_NEAR(sq ? aMin : aMax, sq ? eMin : eMax, kMatchTolerance);
        EXPECT_NEAR(expected.at<float>(aBest), expected.at<float>(eBest), 2 * kMatchTolerance);
    }
}

// A segmented, blurred laser mask as the template detector matches it.
inline cv::Mat blurredMask(Segmenter& segmenter, const cv::Mat& frame, double sigma)
{
    cv::Mat mask;
    segmenter.segment(frame, cv::Rect(0, 0, frame.cols, frame.rows), mask);
    cv::Mat blurred;
    cv::GaussianBlur(mask, blurred, cv::Size(), sigma);
    return blurred;
}

// The reference pattern's box in `reference` matched over that box grown by
// `radius` in each of `frames`, as the detector does.
inline void expectSameOnFrames(const cv::Mat& reference, const std::vector<cv::Mat>& frames,
                               int radius, const std::string& what)
{
    SegmentationParams p;
    p.method = "rgb";
    auto seg = createSegmenter(p);
    ASSERT_TRUE(seg) << seg.error();
    const double sigma = 3.0;
    const cv::Mat ref = blurredMask(**seg, reference, sigma);
    const cv::Rect all(0, 0, ref.cols, ref.rows);
    cv::Rect box = cv::boundingRect(ref);
    ASSERT_GT(box.area(), 0) << what << ": no laser in the reference";
    box = cv::Rect(box.x + radius, box.y + radius, box.width - 2 * radius,
                   box.height - 2 * radius) & all;
    const cv::Rect search =
        cv::Rect(box.x - radius, box.y - radius, box.width + 2 * radius, box.height + 2 * radius) &
        all;
    const cv::Mat templ = ref(box).clone();
    for (size_t i = 0; i < frames.size(); ++i) {
        const cv::Mat now = blurredMask(**seg, frames[i], sigma);
        expectSameAsMatchTemplate(now(search), templ, what + " frame " + std::to_string(i));
    }
}

}  // namespace activelight::vision::testing
