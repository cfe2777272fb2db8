// Tests of the segmentation methods on hand-made images with known laser pixels.
#include "activelight/vision/segmentation.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <utility>
#include <vector>

namespace activelight::vision {
namespace {

// Dark ground with: a red pixel of hue ~2, one of hue ~177 (both ends of the
// wrap), a saturated white core inside a red ring, a lone white pixel far
// from any red, a green pixel and a dim red one.
struct Handmade {
    cv::Mat image{40, 40, CV_8UC3, cv::Scalar(30, 35, 40)};
    cv::Mat laser{40, 40, CV_8UC1, cv::Scalar(0)};
    Handmade()
    {
        const auto set = [&](int x, int y, cv::Scalar bgr, bool isLaser) {
            image.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(bgr[0]),
                                                  static_cast<uchar>(bgr[1]),
                                                  static_cast<uchar>(bgr[2]));
            laser.at<uchar>(y, x) = isLaser ? 255 : 0;
        };
        set(5, 5, {20, 30, 230}, true);    // hue ~2
        set(8, 5, {45, 20, 230}, true);    // hue ~177 (a touch of blue)
        for (int y = 19; y <= 23; ++y) {   // red ring around a white core
            for (int x = 19; x <= 23; ++x) {
                set(x, y, {40, 40, 235}, true);
            }
        }
        set(21, 21, {255, 255, 255}, true);
        set(20, 21, {235, 240, 255}, true);
        set(35, 35, {250, 250, 250}, false);  // white, far from red
        set(30, 5, {40, 200, 40}, false);     // green
        set(5, 30, {10, 10, 50}, false);      // dim red
    }
};

cv::Mat run(const SegmentationParams& p, const cv::Mat& image)
{
    auto s = createSegmenter(p);
    EXPECT_TRUE(s) << s.error();
    cv::Mat mask;
    (*s)->segment(image, cv::Rect(0, 0, image.cols, image.rows), mask);
    return mask;
}

int mismatches(const cv::Mat& a, const cv::Mat& b)
{
    cv::Mat diff;
    cv::compare(a, b, diff, cv::CMP_NE);
    return cv::countNonZero(diff);
}

TEST(Segmenter, HsvFindsRedAcrossTheWrapAndWhiteCores)
{
    Handmade h;
    EXPECT_EQ(mismatches(run(SegmentationParams{}, h.image), h.laser), 0);
}

TEST(Segmenter, HsvWithoutWhiteCoresLeavesHoles)
{
    Handmade h;
    SegmentationParams p;
    p.whiteCores = false;
    const cv::Mat m = run(p, h.image);
    EXPECT_EQ(m.at<uchar>(21, 21), 0);
    EXPECT_EQ(m.at<uchar>(5, 5), 255);
}

TEST(Segmenter, HsvRangeWithoutWrapExcludesTheOtherEnd)
{
    Handmade h;
    SegmentationParams p;
    p.hueLow = 0;
    p.hueHigh = 10;
    p.whiteCores = false;  // the bright pixel next to red would count as a core
    const cv::Mat m = run(p, h.image);
    EXPECT_EQ(m.at<uchar>(5, 5), 255);
    EXPECT_EQ(m.at<uchar>(5, 8), 0);
}

TEST(Segmenter, RgbDominance)
{
    Handmade h;
    SegmentationParams p;
    p.method = "rgb";
    EXPECT_EQ(mismatches(run(p, h.image), h.laser), 0);
}

TEST(Segmenter, GlobalThresholdOnRed)
{
    Handmade h;
    SegmentationParams p;
    p.method = "threshold";
    p.thresholdAuto = false;
    p.thresholdLevel = 200;
    const cv::Mat m = run(p, h.image);
    EXPECT_EQ(m.at<uchar>(5, 5), 255);
    EXPECT_EQ(m.at<uchar>(35, 35), 255);  // brightness alone cannot tell white from laser
    EXPECT_EQ(m.at<uchar>(5, 30), 0);
}

TEST(Segmenter, ThresholdLearnsItsLevel)
{
    Handmade h;
    SegmentationParams p;
    p.method = "threshold";
    auto s = createSegmenter(p);
    ASSERT_TRUE(s);
    const std::vector<cv::Mat> refs{h.image};
    ASSERT_TRUE((*s)->learn(refs));
    cv::Mat m;
    (*s)->segment(h.image, cv::Rect(0, 0, 40, 40), m);
    EXPECT_EQ(m.at<uchar>(5, 5), 255);
    EXPECT_EQ(m.at<uchar>(0, 0), 0);
}

TEST(Segmenter, AdaptiveThreshold)
{
    Handmade h;
    SegmentationParams p;
    p.method = "adaptive";
    const cv::Mat m = run(p, h.image);
    EXPECT_EQ(m.at<uchar>(5, 5), 255);
    EXPECT_EQ(m.at<uchar>(0, 0), 0);
    EXPECT_EQ(m.at<uchar>(5, 30), 0);
}

// The hsv method works pixel by pixel without an HSV image: it must give
// exactly the mask of cv::cvtColor + cv::inRange, on every colour, for a
// wrapping and a plain hue range.
TEST(Segmenter, HsvMatchesOpenCvConversionOnEveryColour)
{
    cv::Mat image(256, 256, CV_8UC3);
    cv::RNG rng(7);
    rng.fill(image, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
    cv::Mat hsv;
    cv::cvtColor(image, hsv, cv::COLOR_BGR2HSV);
    for (const auto& [low, high] : {std::pair{165, 12}, std::pair{3, 40}}) {
        SegmentationParams p;
        p.whiteCores = false;
        p.hueLow = low;
        p.hueHigh = high;
        p.satMin = 60;
        p.valMin = 70;
        cv::Mat expected;
        if (low > high) {
            cv::Mat upper;
            cv::inRange(hsv, cv::Scalar(low, p.satMin, p.valMin), cv::Scalar(179, 255, 255), expected);
            cv::inRange(hsv, cv::Scalar(0, p.satMin, p.valMin), cv::Scalar(high, 255, 255), upper);
            expected |= upper;
        } else {
            cv::inRange(hsv, cv::Scalar(low, p.satMin, p.valMin), cv::Scalar(high, 255, 255), expected);
        }
        ASSERT_GT(cv::countNonZero(expected), 1000);
        EXPECT_EQ(mismatches(run(p, image), expected), 0) << "hue " << low << ".." << high;
    }
}

// Ground of one ambient colour with sensor noise, and 3x3 laser spots that
// add `laser` to the red channel every 10 px.
struct AmbientScene {
    cv::Mat image;
    cv::Mat laser;
    AmbientScene(cv::Scalar ground, double noise, int added, std::uint64_t seed = 3)
        : image(120, 160, CV_8UC3, ground), laser(120, 160, CV_8UC1, cv::Scalar(0))
    {
        for (int y = 5; y + 2 < image.rows; y += 10) {
            for (int x = 5; x + 2 < image.cols; x += 10) {
                const cv::Rect spot(x, y, 3, 3);
                image(spot) += cv::Scalar(0, 0, added);
                laser(spot).setTo(255);
            }
        }
        cv::Mat n(image.size(), CV_16SC3);
        cv::RNG(seed).fill(n, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(noise));
        cv::Mat wide;
        image.convertTo(wide, CV_16SC3);
        wide += n;
        wide.convertTo(image, CV_8UC3);
    }
};

cv::Mat learnedMask(const SegmentationParams& p, const cv::Mat& image)
{
    auto s = createSegmenter(p);
    EXPECT_TRUE(s) << s.error();
    const std::vector<cv::Mat> refs{image};
    EXPECT_TRUE((*s)->learn(refs));
    cv::Mat mask;
    (*s)->segment(image, cv::Rect(0, 0, image.cols, image.rows), mask);
    return mask;
}

// The same faint laser on dark, bright grey (daylight) and orange (dusk)
// ground: the contrast rule finds the spots on each (a stray noise pixel in
// a thousand tolerated); the hsv rule's
// fixed floors miss them on grey ground and take the orange ground for laser.
TEST(Segmenter, ContrastFindsFaintLaserUnderAnyAmbientLight)
{
    SegmentationParams contrast;
    contrast.method = "contrast";
    contrast.whiteCores = false;
    SegmentationParams hsv;
    hsv.whiteCores = false;
    for (const cv::Scalar& ground : {cv::Scalar(20, 25, 30), cv::Scalar(110, 110, 110),
                                    cv::Scalar(60, 100, 160)}) {
        const AmbientScene scene(ground, 2.0, 45);
        EXPECT_LE(mismatches(learnedMask(contrast, scene.image), scene.laser),
                  static_cast<int>(scene.image.total() / 1000))
            << "ground " << ground;
    }
    const AmbientScene grey(cv::Scalar(110, 110, 110), 2.0, 45);
    EXPECT_EQ(cv::countNonZero(learnedMask(hsv, grey.image)), 0);
    const AmbientScene orange(cv::Scalar(60, 100, 160), 2.0, 45);
    EXPECT_GT(cv::countNonZero(learnedMask(hsv, orange.image)), orange.image.total() / 2);
}

// The margin follows the reference frames' noise: noisy ground does not
// turn into laser specks, and spots well above the noise are still found.
TEST(Segmenter, ContrastMarginFollowsTheNoise)
{
    SegmentationParams p;
    p.method = "contrast";
    p.whiteCores = false;
    const AmbientScene noisy(cv::Scalar(100, 100, 100), 8.0, 90);
    const cv::Mat mask = learnedMask(p, noisy.image);
    cv::Mat falseLaser;
    cv::bitwise_and(mask, ~noisy.laser, falseLaser);
    EXPECT_LT(cv::countNonZero(falseLaser), static_cast<int>(noisy.image.total() / 200));
    cv::Mat found;
    cv::bitwise_and(mask, noisy.laser, found);
    EXPECT_GT(cv::countNonZero(found), 9 * cv::countNonZero(noisy.laser) / 10);
}

// The contrast rule is its definition, computed with whole-image OpenCV
// operations: redness r - max(g, b), minus its opening over block x block px,
// above the level (2 x k before learning), plus white pixels next to laser
// ones; on random colours, in an ROI whose width is no multiple of 16.
TEST(Segmenter, ContrastMatchesItsDefinitionOnRandomColours)
{
    cv::Mat image(61, 83, CV_8UC3);
    cv::RNG(11).fill(image, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
    const cv::Rect roi(3, 2, 77, 57);
    const cv::Mat part = image(roi);
    std::vector<cv::Mat> bgr;
    cv::split(part, bgr);
    cv::Mat b;
    cv::Mat g;
    cv::Mat r;
    bgr[0].convertTo(b, CV_16S);
    bgr[1].convertTo(g, CV_16S);
    bgr[2].convertTo(r, CV_16S);
    const cv::Mat redness = r - cv::max(g, b);
    SegmentationParams p;
    p.method = "contrast";
    cv::Mat ambient;
    cv::morphologyEx(redness, ambient, cv::MORPH_OPEN,
                     cv::getStructuringElement(cv::MORPH_RECT,
                                               cv::Size(p.contrastBlock, p.contrastBlock)),
                     cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
    cv::Mat laser;
    cv::compare(redness - ambient, 2.0 * p.contrastK, laser, cv::CMP_GT);
    for (const bool white : {false, true}) {
        p.whiteCores = white;
        cv::Mat expected = cv::Mat::zeros(image.size(), CV_8UC1);
        cv::Mat inside = expected(roi);
        laser.copyTo(inside);
        if (white) {
            cv::Mat bright;
            cv::compare(cv::max(cv::max(bgr[0], bgr[1]), bgr[2]), p.whiteMin, bright, cv::CMP_GE);
            cv::Mat near;
            const int k = 2 * p.whiteReach + 1;
            cv::dilate(laser, near, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)));
            inside |= bright & near;
        }
        auto s = createSegmenter(p);
        ASSERT_TRUE(s);
        cv::Mat mask;
        (*s)->segment(image, roi, mask);
        ASSERT_GT(cv::countNonZero(expected), 100);
        EXPECT_EQ(mismatches(mask, expected), 0) << "white cores " << white;
    }
}

// The contrast rule on ordinary scenes (the ground's redness within -128..127,
// computed on 8 bits) and on ground redder or greener than that (16 bits):
// the same mask as the definition, computed with 16-bit OpenCV calls.
TEST(Segmenter, ContrastMatchesItsDefinitionOnScenesAndExtremeGround)
{
    using namespace activelight::vision::testing;
    const auto definition = [](const cv::Mat& part, const SegmentationParams& p) {
        std::vector<cv::Mat> bgr;
        cv::split(part, bgr);
        cv::Mat b;
        cv::Mat g;
        cv::Mat r;
        bgr[0].convertTo(b, CV_16S);
        bgr[1].convertTo(g, CV_16S);
        bgr[2].convertTo(r, CV_16S);
        const cv::Mat redness = r - cv::max(g, b);
        cv::Mat ambient;
        cv::morphologyEx(redness, ambient, cv::MORPH_OPEN,
                         cv::getStructuringElement(cv::MORPH_RECT,
                                                   cv::Size(p.contrastBlock, p.contrastBlock)),
                         cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
        cv::Mat laser;
        cv::compare(redness - ambient, 2.0 * p.contrastK, laser, cv::CMP_GT);
        return laser;
    };
    const cv::Mat dark = render(flat());
    cv::Mat daylight;
    dark.convertTo(daylight, CV_8UC3, 0.25, 110.0);
    // Ground far redder (redness 170) and far greener (-180) than 127,
    // with strong laser spots on it.
    cv::Mat red(240, 320, CV_8UC3, cv::Scalar(20, 30, 200));
    cv::Mat green(240, 320, CV_8UC3, cv::Scalar(30, 210, 20));
    for (cv::Mat* m : {&red, &green}) {
        for (int i = 0; i < 40; ++i) {
            cv::circle(*m, cv::Point(20 + 7 * i, 40 + 4 * i), 2, cv::Scalar(10, 10, 255), cv::FILLED);
        }
        cv::Mat noise(m->size(), CV_8UC3);
        cv::RNG(3).fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(3));
        cv::add(*m, noise, *m);
    }
    SegmentationParams p;
    p.method = "contrast";
    p.whiteCores = false;
    const cv::Rect roi(5, 7, 301, 220);
    for (const cv::Mat* image : std::vector<const cv::Mat*>{&dark, &daylight, &red, &green}) {
        auto s = createSegmenter(p);
        ASSERT_TRUE(s);
        cv::Mat mask;
        (*s)->segment(*image, roi, mask);
        const cv::Mat expected = definition((*image)(roi), p);
        ASSERT_GT(cv::countNonZero(expected), 50);
        EXPECT_EQ(mismatches(mask(roi), expected), 0);
        EXPECT_EQ(cv::countNonZero(mask), cv::countNonZero(mask(roi)));
    }
}

TEST(Segmenter, ContrastBlockMustBeOdd)
{
    SegmentationParams p;
    const auto errors = applySegmentationValues(p, {{"segment.contrast.block", std::int64_t{8}}});
    ASSERT_EQ(errors.size(), 1U);
    EXPECT_EQ(errors[0].name, "segment.contrast.block");
}

TEST(Segmenter, BackProjectionLearnsLaserColour)
{
    Handmade h;
    SegmentationParams p;
    p.method = "backproject";
    auto s = createSegmenter(p);
    ASSERT_TRUE(s);
    const std::vector<cv::Mat> refs{h.image};
    ASSERT_TRUE((*s)->learn(refs));
    cv::Mat m;
    (*s)->segment(h.image, cv::Rect(0, 0, 40, 40), m);
    EXPECT_EQ(mismatches(m, h.laser), 0);
    EXPECT_FALSE((*s)->lastHsv().empty());
}

TEST(Segmenter, BackProjectionNeedsLaserInTheReference)
{
    auto s = createSegmenter(SegmentationParams{.method = "backproject"});
    ASSERT_TRUE(s);
    const std::vector<cv::Mat> refs{cv::Mat(20, 20, CV_8UC3, cv::Scalar(30, 30, 30))};
    EXPECT_FALSE((*s)->learn(refs));
}

TEST(Segmenter, WritesOnlyInsideTheRoi)
{
    Handmade h;
    cv::Mat mask(40, 40, CV_8UC1, cv::Scalar(7));
    auto s = createSegmenter(SegmentationParams{});
    ASSERT_TRUE(s);
    (*s)->segment(h.image, cv::Rect(0, 0, 10, 10), mask);
    EXPECT_EQ(mask.at<uchar>(5, 5), 255);
    EXPECT_EQ(mask.at<uchar>(21, 21), 7);
    (*s)->segment(h.image, cv::Rect(-5, -5, 100, 100), mask);  // clipped, no crash
    EXPECT_EQ(mask.at<uchar>(21, 21), 255);
}

TEST(Segmenter, ParametersValidateAndNameTheirRange)
{
    SegmentationParams p;
    auto errors = applySegmentationValues(p, {{"segment.hsv.hue_low", std::int64_t{180}}});
    ASSERT_EQ(errors.size(), 1U);
    EXPECT_NE(errors[0].message.find("[0, 179]"), std::string::npos);
    errors = applySegmentationValues(p, {{"segment.adaptive.block_size", std::int64_t{8}}});
    ASSERT_EQ(errors.size(), 1U);
    EXPECT_NE(errors[0].message.find("odd"), std::string::npos);
    errors = applySegmentationValues(p, {{"segment.method", std::string("magic")}});
    ASSERT_EQ(errors.size(), 1U);
    EXPECT_NE(errors[0].message.find("backproject"), std::string::npos);
    EXPECT_TRUE(applySegmentationValues(p, {{"segment.rgb.u", 2.0}}).empty());
    EXPECT_DOUBLE_EQ(p.rgbU, 2.0);
    EXPECT_FALSE(createSegmenter(SegmentationParams{.method = "magic"}));
    EXPECT_EQ(describeSegmentationParams().size(), segmentationValues(p).size());
}

}  // namespace
}  // namespace activelight::vision
