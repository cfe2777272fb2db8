// Tests of the CamShift detector's own MeanShift/CamShift over the sparse
// laser probability: the same windows and boxes as OpenCV's, the same
// moments as cv::moments, the same hue back-projection as cv::cvtColor.
#include "camshift_detector.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <array>
#include <vector>

namespace activelight::vision {
namespace {

using detail::SparseProbability;

// A probability image of Gaussian blobs (values 0..255) on zero.
cv::Mat blobs(cv::Size size, int count, std::uint64_t seed)
{
    cv::Mat img = cv::Mat::zeros(size, CV_8UC1);
    cv::RNG rng(seed);
    for (int i = 0; i < count; ++i) {
        const cv::Point c(rng.uniform(0, size.width), rng.uniform(0, size.height));
        const int r = rng.uniform(1, 6);
        cv::circle(img, c, r, cv::Scalar(rng.uniform(40, 256)), cv::FILLED, cv::LINE_AA);
    }
    return img;
}

SparseProbability sparseOf(const cv::Mat& dense)
{
    SparseProbability s;
    s.assign(dense);
    return s;
}

TEST(CamShiftWindow, MomentsEqualOpenCvMoments)
{
    const cv::Mat img = blobs({200, 150}, 120, 3);
    const SparseProbability s = sparseOf(img);
    EXPECT_EQ(s.count(), static_cast<size_t>(cv::countNonZero(img)));
    cv::RNG rng(5);
    for (int i = 0; i < 200; ++i) {
        const int x = rng.uniform(-20, 200);
        const int y = rng.uniform(-20, 150);
        const cv::Rect r(x, y, rng.uniform(1, 120), rng.uniform(1, 100));
        const cv::Rect clipped = r & cv::Rect(0, 0, img.cols, img.rows);
        const detail::WindowMoments m = s.moments(r, true);
        if (clipped.empty()) {
            EXPECT_EQ(m.m00, 0);
            continue;
        }
        const cv::Moments cvm = cv::moments(img(clipped), false);
        EXPECT_EQ(static_cast<double>(m.m00), cvm.m00) << r;
        EXPECT_EQ(static_cast<double>(m.m10), cvm.m10) << r;
        EXPECT_EQ(static_cast<double>(m.m01), cvm.m01) << r;
        EXPECT_EQ(static_cast<double>(m.m20), cvm.m20) << r;
        EXPECT_EQ(static_cast<double>(m.m11), cvm.m11) << r;
        EXPECT_EQ(static_cast<double>(m.m02), cvm.m02) << r;
        const detail::WindowMoments first = s.moments(r, false);
        EXPECT_EQ(first.m10, m.m10);
        EXPECT_EQ(first.m20, 0);
    }
}

TEST(CamShiftWindow, RowSumsCoverAnyRun)
{
    const cv::Mat img = blobs({90, 40}, 30, 8);
    const SparseProbability s = sparseOf(img);
    for (int y = 0; y < img.rows; ++y) {
        for (int from = -3; from < img.cols; from += 7) {
            const int to = from + 11;
            double s0 = 0.0;
            double s1 = 0.0;
            double s2 = 0.0;
            double s3 = 0.0;
            for (int x = std::max(0, from); x < std::min(to, img.cols); ++x) {
                const double v = img.at<std::uint8_t>(y, x);
                s0 += v;
                s1 += v * x;
                s2 += v * x * x;
                s3 += v * x * x * x;
            }
            const SparseProbability::RowSums r = s.rowSums(y, from, to);
            EXPECT_EQ(static_cast<double>(r.s0), s0);
            EXPECT_EQ(static_cast<double>(r.s1), s1);
            EXPECT_EQ(static_cast<double>(r.s2), s2);
            EXPECT_NEAR(r.s3, s3, 1e-9 * std::max(1.0, s3));
        }
    }
    EXPECT_EQ(s.rowSums(-1, 0, 90).s0, 0);
    EXPECT_EQ(s.rowSums(40, 0, 90).s0, 0);

    // Consecutive runs at once, as the soft tiles ask for them.
    const std::array<int, 6> cuts{-4, 10, 10, 33, 61, 95};
    std::array<SparseProbability::RowSums, 5> runs{};
    for (int y = 0; y < img.rows; ++y) {
        s.rowRuns(y, cuts, runs);
        for (size_t k = 0; k < runs.size(); ++k) {
            const SparseProbability::RowSums one = s.rowSums(y, cuts[k], cuts[k + 1]);
            EXPECT_EQ(runs[k].s0, one.s0) << y << " " << k;
            EXPECT_EQ(runs[k].s1, one.s1) << y << " " << k;
            EXPECT_EQ(runs[k].s2, one.s2) << y << " " << k;
            EXPECT_DOUBLE_EQ(runs[k].s3, one.s3) << y << " " << k;
        }
    }
    std::array<SparseProbability::RowSums, 2> tooFew{};
    EXPECT_THROW(s.rowRuns(0, cuts, tooFew), cv::Exception);
}

void expectSameAsOpenCv(const cv::Mat& prob, cv::Rect start, int iterations, double eps)
{
    const SparseProbability s = sparseOf(prob);
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, iterations, eps);

    cv::Rect ours = start;
    cv::Rect theirs = start;
    EXPECT_EQ(detail::meanShift(s, ours, term), cv::meanShift(prob, theirs, term)) << start;
    EXPECT_EQ(ours, theirs) << start;

    ours = start;
    theirs = start;
    const cv::RotatedRect a = detail::camShift(s, ours, term);
    const cv::RotatedRect b = cv::CamShift(prob, theirs, term);
    EXPECT_EQ(ours, theirs) << start;
    EXPECT_NEAR(a.center.x, b.center.x, 1e-3) << start;
    EXPECT_NEAR(a.center.y, b.center.y, 1e-3) << start;
    EXPECT_NEAR(a.size.width, b.size.width, 1e-3) << start;
    EXPECT_NEAR(a.size.height, b.size.height, 1e-3) << start;
    EXPECT_NEAR(a.angle, b.angle, 1e-3) << start;
}

TEST(CamShiftWindow, SameWindowsAndBoxesAsOpenCvOnBlobs)
{
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
        const cv::Mat prob = blobs({240, 180}, 40 + 20 * static_cast<int>(seed), seed);
        cv::RNG rng(seed + 100);
        for (int i = 0; i < 12; ++i) {
            const cv::Rect start(rng.uniform(-10, 200), rng.uniform(-10, 150), rng.uniform(8, 120),
                                 rng.uniform(8, 100));
            if ((start & cv::Rect(0, 0, prob.cols, prob.rows)).empty()) {
                continue;
            }
            expectSameAsOpenCv(prob, start, 1 + i % 10, i % 2 == 0 ? 1.5 : 0.5);
        }
    }
}

// The detector's case: the hue back-projection of a rendered laser pattern
// inside its segmentation, tracked from a window that vibration moved.
TEST(CamShiftWindow, SameAsOpenCvOnRenderedPattern)
{
    using namespace activelight::vision::testing;
    for (const Scene& scene : {flat(), box(), trench(), shifted(flat(), {3.0F, -2.0F})}) {
        const cv::Mat frame = render(scene);
        cv::Mat hsv;
        cv::cvtColor(frame, hsv, cv::COLOR_BGR2HSV);
        cv::Mat mask;
        cv::inRange(frame, cv::Scalar(0, 0, 120), cv::Scalar(255, 255, 255), mask);
        std::array<std::uint8_t, 180> lut{};
        for (size_t h = 0; h < lut.size(); ++h) {
            lut[h] = static_cast<std::uint8_t>(h < 15 || h > 165 ? 255 - h / 2 : h % 3 == 0 ? 20 : 0);
        }
        cv::Mat dense = cv::Mat::zeros(frame.size(), CV_8UC1);
        for (int y = 0; y < frame.rows; ++y) {
            for (int x = 0; x < frame.cols; ++x) {
                if (mask.at<std::uint8_t>(y, x) != 0) {
                    dense.at<std::uint8_t>(y, x) = lut[hsv.at<cv::Vec3b>(y, x)[0]];
                }
            }
        }
        SparseProbability s;
        detail::maskedHueBackProjection(frame, mask, lut, s);
        EXPECT_EQ(s.count(), static_cast<size_t>(cv::countNonZero(dense)));
        for (int y = 0; y < frame.rows; ++y) {
            const cv::Moments m = cv::moments(dense.row(y), false);
            const SparseProbability::RowSums r = s.rowSums(y, 0, frame.cols);
            ASSERT_EQ(static_cast<double>(r.s0), m.m00) << y;
            ASSERT_EQ(static_cast<double>(r.s1), m.m10) << y;
            ASSERT_EQ(static_cast<double>(r.s2), m.m20) << y;
        }
        ASSERT_GT(s.count(), 1000U);
        for (const cv::Rect start : {cv::Rect(60, 40, 200, 160), cv::Rect(40, 70, 150, 120),
                                     cv::Rect(150, 20, 160, 200)}) {
            expectSameAsOpenCv(dense, start, 10, 1.5);
        }
    }
}

TEST(CamShiftWindow, HueBackProjectionMatchesCvtColorOnRandomColours)
{
    cv::Mat bgr(256, 256, CV_8UC3);
    cv::RNG(17).fill(bgr, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
    // Greys and near-greys too: hue 0 and the smallest spreads.
    for (int x = 0; x < 256; ++x) {
        bgr.at<cv::Vec3b>(0, x) = cv::Vec3b(static_cast<std::uint8_t>(x), static_cast<std::uint8_t>(x),
                                            static_cast<std::uint8_t>(x));
        bgr.at<cv::Vec3b>(1, x) = cv::Vec3b(static_cast<std::uint8_t>(x), static_cast<std::uint8_t>(x),
                                            static_cast<std::uint8_t>(std::min(255, x + 1)));
    }
    cv::Mat mask(bgr.size(), CV_8UC1);
    cv::RNG(18).fill(mask, cv::RNG::UNIFORM, 0, 2);
    mask *= 255;
    mask.row(0).setTo(255);
    mask.row(1).setTo(255);
    cv::Mat hsv;
    cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
    std::array<std::uint8_t, 180> lut{};
    for (size_t h = 0; h < lut.size(); ++h) {
        lut[h] = static_cast<std::uint8_t>(h + 1);  // one value per hue: the hue can be read back
    }
    SparseProbability s;
    // A region narrower than the image and not a multiple of 16 wide.
    const cv::Rect roi(3, 0, 250, 256);
    detail::maskedHueBackProjection(bgr(roi), mask(roi), lut, s);
    int mismatches = 0;
    for (int y = 0; y < roi.height; ++y) {
        for (int x = 0; x < roi.width; ++x) {
            const bool on = mask.at<std::uint8_t>(y, x + roi.x) != 0;
            const int expected = on ? hsv.at<cv::Vec3b>(y, x + roi.x)[0] + 1 : 0;
            mismatches += s.rowSums(y, x, x + 1).s0 != expected ? 1 : 0;
        }
    }
    EXPECT_EQ(mismatches, 0);
}

TEST(CamShiftWindow, EmptyAndOutsideWindowsFindNothing)
{
    const SparseProbability s = sparseOf(blobs({100, 80}, 20, 4));
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 1.5);
    cv::Rect outside(150, 10, 20, 20);
    EXPECT_EQ(detail::meanShift(s, outside, term), 0);
    EXPECT_TRUE(outside.empty());
    cv::Rect empty(10, 10, 0, 5);
    const cv::RotatedRect box = detail::camShift(s, empty, term);
    EXPECT_TRUE(empty.empty());
    EXPECT_EQ(box.size.area(), 0.0F);
    // No laser at all: the window stays where it was.
    const SparseProbability none = sparseOf(cv::Mat::zeros(80, 100, CV_8UC1));
    cv::Rect w(10, 10, 30, 30);
    EXPECT_EQ(detail::meanShift(none, w, term), 0);
    EXPECT_EQ(w, cv::Rect(10, 10, 30, 30));
    EXPECT_EQ(detail::camShift(none, w, term).size.area(), 0.0F);
}

TEST(CamShiftWindow, RejectsMalformedInput)
{
    SparseProbability s;
    EXPECT_THROW(s.assign(cv::Mat::zeros(10, 10, CV_8UC3)), cv::Exception);
    EXPECT_THROW(s.reset({70000, 2}), cv::Exception);
    s.reset({10, 1});
    const std::array<std::uint16_t, 2> cols{1, 2};
    const std::array<std::uint8_t, 1> vals{3};
    EXPECT_THROW(s.appendRow(cols, vals), cv::Exception);  // sizes differ
    const std::array<std::uint8_t, 2> two{3, 4};
    s.appendRow(cols, two);
    EXPECT_THROW(s.appendRow(cols, two), cv::Exception);  // more rows than the image has
    SparseProbability out;
    EXPECT_THROW(detail::maskedHueBackProjection(cv::Mat::zeros(4, 4, CV_8UC3),
                                                 cv::Mat::zeros(4, 5, CV_8UC1), {}, out),
                 cv::Exception);
}

}  // namespace
}  // namespace activelight::vision
