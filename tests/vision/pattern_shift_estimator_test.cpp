// Tests of MeanShift pattern-shift estimation on synthetic laser masks.
#include "activelight/vision/pattern_shift.h"
#include "activelight/vision/segmentation.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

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

// The same answer as want, step for step, and within a pixel of the true shift.
void expectSameEstimateNear(const PatternShift& got, const PatternShift& want, cv::Point2f by)
{
    EXPECT_EQ(got.shift, want.shift) << by;
    EXPECT_EQ(got.votes, want.votes) << by;
    EXPECT_EQ(got.iterations, want.iterations) << by;
    EXPECT_NEAR(got.shift.x, by.x, 1.0F) << by;
    EXPECT_NEAR(got.shift.y, by.y, 1.0F) << by;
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

// An estimator keeps scratch between frames (the spots' MeanShift paths, which
// a second robust round reuses): over a sequence of shifted frames with and
// without obstacles, each estimate equals a fresh estimator's on that frame.
TEST(PatternShiftEstimator, EstimatesDoNotDependOnEarlierFrames)
{
    PatternShiftEstimator reused = estimatorFor(flat());
    const std::vector<std::pair<Scene, cv::Point2f>> frames{
        {flat(), {2.6F, -1.4F}}, {trench(), {-3.2F, 2.7F}}, {box(), {0.4F, 0.6F}},
        {flat(), {-1.5F, -3.5F}}, {trench(), {3.5F, 3.4F}}, {flat(), {2.6F, -1.4F}}};
    int seed = 20;
    for (const auto& [scene, by] : frames) {
        Scene s = shifted(scene, by);
        s.seed = static_cast<std::uint64_t>(seed++);
        const cv::Mat mask = laserMask(s);
        const PatternShift a = reused.estimate(mask);
        PatternShiftEstimator fresh = estimatorFor(flat());
        const PatternShift b = fresh.estimate(mask);
        ASSERT_TRUE(a.valid);
        expectSameEstimateNear(a, b, by);
    }
}

// The estimator as specified, written plainly (cv::moments for every window,
// every spot's MeanShift run in full in both robust rounds): the reference
// for the estimator's shortcuts (SIMD window sums, a second round reusing
// the paths its spots settled along in the first).
PatternShift referenceEstimate(const cv::Mat& reference, cv::Rect window, const cv::Mat& mask,
                               const PatternShiftParams& p)
{
    const auto centroid = [](const cv::Mat& m, cv::Rect w, cv::Point2f& c) {
        w &= cv::Rect(0, 0, m.cols, m.rows);
        if (w.empty()) {
            return false;
        }
        const cv::Moments mo = cv::moments(m(w), true);
        if (mo.m00 <= 0.0) {
            return false;
        }
        c = {static_cast<float>((mo.m10 + w.x * mo.m00) / mo.m00),
             static_cast<float>((mo.m01 + w.y * mo.m00) / mo.m00)};
        return true;
    };
    PatternShift out;
    cv::Point2f refCentroid;
    EXPECT_TRUE(centroid(reference, window, refCentroid));
    cv::Point2f d{0.0F, 0.0F};
    const auto limit = static_cast<float>(p.maxShiftPx);
    for (int it = 0; it < p.maxIterations; ++it) {
        const cv::Point offset(cvRound(d.x), cvRound(d.y));
        cv::Point2f c;
        if (!centroid(mask, window + offset, c)) {
            return out;
        }
        const cv::Point2f next(std::clamp(c.x - refCentroid.x, -limit, limit),
                               std::clamp(c.y - refCentroid.y, -limit, limit));
        ++out.iterations;
        d = next;
        if (cvRound(next.x) == offset.x && cvRound(next.y) == offset.y) {
            break;
        }
    }
    out.valid = true;
    out.shift = d;
    const std::vector<cv::Point2f> spots = separatedSpotCentres(reference, window);
    cv::Point2f prior = d;
    for (int round = 0; round < 2; ++round) {
        std::vector<cv::Point2f> votes;
        for (size_t i = 0; i < spots.size(); ++i) {
            float nearest = 1e9F;
            for (size_t j = 0; j < spots.size(); ++j) {
                if (i != j) {
                    const cv::Point2f e = spots[i] - spots[j];
                    nearest = std::min(nearest, std::sqrt(e.dot(e)));
                }
            }
            const int r = std::max(1, static_cast<int>(0.45F * std::min(nearest, 40.0F)));
            cv::Point2f c = spots[i] + prior;
            bool found = false;
            for (int it = 0; it < 5; ++it) {
                const cv::Rect w(cvRound(c.x) - r, cvRound(c.y) - r, 2 * r + 1, 2 * r + 1);
                cv::Point2f next;
                if (!centroid(mask, w, next)) {
                    break;
                }
                found = true;
                const bool settled = cvRound(next.x) == cvRound(c.x) && cvRound(next.y) == cvRound(c.y);
                c = next;
                if (settled) {
                    break;
                }
            }
            if (found) {
                votes.push_back(c - spots[i]);
            }
        }
        if (votes.size() < 3) {
            break;
        }
        std::vector<float> xs;
        std::vector<float> ys;
        for (const auto& v : votes) {
            xs.push_back(v.x);
            ys.push_back(v.y);
        }
        const auto mid = static_cast<long>(votes.size() / 2);
        std::nth_element(xs.begin(), xs.begin() + mid, xs.end());
        std::nth_element(ys.begin(), ys.begin() + mid, ys.end());
        cv::Point2f m{xs[static_cast<size_t>(mid)], ys[static_cast<size_t>(mid)]};
        int support = 0;
        for (int it = 0; it < p.maxIterations; ++it) {
            cv::Point2f sum{0.0F, 0.0F};
            int n = 0;
            for (const auto& v : votes) {
                const cv::Point2f e = v - m;
                if (e.dot(e) <= p.bandwidthPx * p.bandwidthPx) {
                    sum += v;
                    ++n;
                }
            }
            ++out.iterations;
            if (n == 0) {
                break;
            }
            const cv::Point2f next = sum / static_cast<float>(n);
            support = n;
            const cv::Point2f step = next - m;
            m = next;
            if (step.dot(step) < 1e-4F) {
                break;
            }
        }
        if (support < 3) {
            break;
        }
        out.shift = m;
        out.votes = support;
        const cv::Point2f moved = m - prior;
        prior = m;
        if (moved.dot(moved) < 0.25F) {
            break;
        }
    }
    return out;
}

// Frames whose centroid an obstacle or extra laser drags off the pattern's
// shift, so the robust stage runs its second round: the estimate is the
// reference's, to the last bit.
TEST(PatternShiftEstimator, EqualsThePlainReferenceWhenTheSecondRoundRuns)
{
    const cv::Mat reference = laserMask(flat());
    const cv::Rect window(40, 40, 240, 200);
    PatternShiftParams p;
    p.bandwidthPx = 1.5F;
    PatternShiftEstimator e(p);
    ASSERT_TRUE(e.setReference(reference, window));
    int secondRounds = 0;
    int seed = 40;
    for (const Scene& scene : {flat(), box(), trench()}) {
        for (const cv::Point2f by : {cv::Point2f{0.0F, 0.0F}, cv::Point2f{2.4F, -1.6F},
                                     cv::Point2f{-3.3F, 2.2F}}) {
            Scene s = shifted(scene, by);
            s.seed = static_cast<std::uint64_t>(seed++);
            cv::Mat mask = laserMask(s);
            // Extra laser in a corner of the window (a reflection, a red
            // stone): it drags the centroid by several pixels.
            cv::rectangle(mask, cv::Rect(45, 45, 12, 10), cv::Scalar(255), cv::FILLED);
            const PatternShift got = e.estimate(mask);
            const PatternShift want = referenceEstimate(reference, window, mask, p);
            ASSERT_TRUE(got.valid);
            expectSameEstimateNear(got, want, by);
            // The centroid stage alone is off by more than half a pixel.
            PatternShiftParams centroidOnly = p;
            centroidOnly.robust = false;
            PatternShiftEstimator c(centroidOnly);
            ASSERT_TRUE(c.setReference(reference, window));
            const cv::Point2f off = c.estimate(mask).shift - got.shift;
            secondRounds += off.dot(off) >= 0.25F ? 1 : 0;
        }
    }
    EXPECT_GE(secondRounds, 6);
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
