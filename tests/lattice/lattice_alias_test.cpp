// Whole-step errors of the lattice detector and the rules against chance
// findings: a stray row beside the pattern must not shift the dot identities
// the rig calibration fixes, and where flat ground shows many mismatched
// dots small clusters of them are no obstacle. (A pitch jump of two row
// spacings on rendered rough ground: lattice_rendered_tests.)
#include "activelight/vision/detector.h"
#include "activelight/vision/lattice_hazard.h"
#include "activelight/vision/rig_calibration.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace activelight::vision {
namespace {

using test::RenderOptions;

// Where beam (r, c) lands on flat ground in the image.
cv::Point2f beamPixel(const RigCalibration& rig, int r, int c)
{
    const cv::Vec3d& d = rig.beamDirections[static_cast<size_t>(r * rig.cols + c)];
    const cv::Vec3d ground = rig.laserOrigin + d * (-rig.laserOrigin[2] / d[2]);
    cv::Point2d q;
    EXPECT_TRUE(projectToImage(rig, ground, q));
    return {static_cast<float>(q.x), static_cast<float>(q.y)};
}

// A copy of the near row's spots one row spacing nearer (where no beam
// lands): a row of stray peaks, as a tile edge or a band of light gives.
void addStrayRowBelowNearRow(const RigCalibration& rig, cv::Mat& frame)
{
    const cv::Mat source = frame.clone();
    for (int c = 0; c < rig.cols; ++c) {
        const cv::Point2f p0 = beamPixel(rig, 0, c);
        const cv::Point2f step = p0 - beamPixel(rig, 1, c);
        const int sx = cvRound(p0.x);
        const int sy = cvRound(p0.y);
        const int dx = cvRound(step.x);
        const int dy = cvRound(step.y);
        for (int y = sy - 2; y <= sy + 2; ++y) {
            for (int x = sx - 2; x <= sx + 2; ++x) {
                const int ty = y + dy;
                const int tx = x + dx;
                if (y < 0 || x < 0 || y >= frame.rows || x >= frame.cols || ty < 0 || tx < 0 || ty >= frame.rows ||
                    tx >= frame.cols) {
                    continue;
                }
                const cv::Vec3b s = source.at<cv::Vec3b>(y, x);
                cv::Vec3b& t = frame.at<cv::Vec3b>(ty, tx);
                for (int k = 0; k < 3; ++k) {
                    t[k] = std::max(t[k], s[k]);
                }
            }
        }
    }
}

std::vector<cv::Mat> calibrationFrames(const RigCalibration& rig, const RenderOptions& base, bool strayRow)
{
    std::vector<cv::Mat> frames;
    for (int i = 0; i < 8; ++i) {
        RenderOptions o = base;
        o.seed = 100U + static_cast<unsigned>(i);
        o.shift = cv::Point2f(0.6F * std::sin(1.3F * static_cast<float>(i)), 0.6F * std::cos(0.7F * static_cast<float>(i)));
        cv::Mat frame = test::renderScene(rig, test::flatGround(), o);
        if (strayRow) {
            addStrayRowBelowNearRow(rig, frame);
        }
        frames.push_back(frame);
    }
    return frames;
}

std::unique_ptr<Detector> calibrated(const RigCalibration& rig, const std::vector<cv::Mat>& frames)
{
    auto detector = createDetector("lattice").value();
    EXPECT_TRUE(detector->setRigCalibration(rig).isOk());
    const Status status = detector->calibrate(frames);
    EXPECT_TRUE(status.isOk()) << status.message();
    return detector;
}

TEST(LatticeAlias, StrayRowBesideThePatternDoesNotShiftTheIdentities)
{
    // The far row is invisible and a row of stray peaks lies one spacing
    // below the near row: the frame shows 20 evenly spaced rows, the indexing
    // takes the stray row for row 0, and the shape of the lattice fits the
    // rig's pattern a row over almost as well as in place. The rig says where
    // the dots land: the identities follow it, the stray row is dropped.
    const RigCalibration rig = test::makeRig(320, 240);
    const RenderOptions dimFar{.dimFromRow = 19, .dimGain = 0.0};
    auto detector = calibrated(rig, calibrationFrames(rig, dimFar, true));
    cv::Mat frame = test::renderScene(rig, test::flatGround(), RenderOptions{.seed = 7, .dimFromRow = 19, .dimGain = 0.0});
    addStrayRowBelowNearRow(rig, frame);
    const Detection d = detector->detect(frame);
    ASSERT_EQ(d.dots.rows, 20);
    for (int c = 0; c < 20; ++c) {
        const cv::Point2f beam = beamPixel(rig, 0, c);
        const cv::Point2f ref = d.dots.reference[static_cast<size_t>(c)];
        EXPECT_LT(std::hypot(ref.x - beam.x, ref.y - beam.y), 1.5F) << "column " << c;
    }
    EXPECT_FALSE(d.obstacle);
    // Without the stray row and with the far row lit, the same rig reads the
    // same references.
    auto clean = calibrated(rig, calibrationFrames(rig, RenderOptions{}, false));
    const Detection e = clean->detect(test::renderScene(rig, test::flatGround(), RenderOptions{.seed = 7}));
    for (int c = 0; c < 20; ++c) {
        const cv::Point2f a = d.dots.reference[static_cast<size_t>(c)];
        const cv::Point2f b = e.dots.reference[static_cast<size_t>(c)];
        EXPECT_LT(std::hypot(a.x - b.x, a.y - b.y), 1.5F) << "column " << c;
    }
}

// A flat grid with every dot found, three connected dots raised just above
// the threshold.
HazardGrid gridWithSmallCluster()
{
    HazardGrid g;
    g.rows = 20;
    g.cols = 20;
    const size_t n = 400;
    g.height.assign(n, 0.0F);
    g.state.assign(n, DotState::Found);
    g.valid.assign(n, 1);
    g.u.resize(n);
    g.v.resize(n);
    for (size_t i = 0; i < n; ++i) {
        g.u[i] = -0.5F + 0.05F * static_cast<float>(i % 20);
        g.v[i] = 2.0F + 0.05F * static_cast<float>(i / 20);
    }
    for (const size_t i : {size_t{10 * 20 + 8}, size_t{10 * 20 + 9}, size_t{11 * 20 + 9}}) {
        g.height[i] = 0.08F;
    }
    return g;
}

TEST(LatticeAlias, ChanceClusterSizeFollowsTheOutlierRate)
{
    EXPECT_EQ(chanceClusterSize(0.0F, 400, 2), 2);
    EXPECT_EQ(chanceClusterSize(0.001F, 400, 2), 2);
    EXPECT_EQ(chanceClusterSize(0.0F, 400, 3), 3);
    int previous = 2;
    for (const float rate : {0.003F, 0.01F, 0.03F, 0.1F}) {
        const int k = chanceClusterSize(rate, 340, 2);
        EXPECT_GE(k, previous) << rate;
        // The expected number of chance clusters of that size is small.
        previous = k;
    }
    EXPECT_GE(chanceClusterSize(0.0165F, 340, 2), 4);
    EXPECT_LE(chanceClusterSize(1.0F, 340, 2), 8);
}

TEST(LatticeAlias, ManyFlatGroundOutliersNeedLargerFindings)
{
    HazardParams p;
    p.heightThreshold = 0.065F;
    p.stepThreshold = 0.065F;
    HazardGrid g = gridWithSmallCluster();
    EXPECT_TRUE(evaluateHazards(g, p).obstacle);
    // Where 2 % of the calibration frames' dots were mismatched, three such
    // dots side by side happen by chance in about every frame.
    g.outlierRate = 0.02F;
    EXPECT_FALSE(evaluateHazards(g, p).obstacle);
    // A real obstacle of a dozen dots still alarms.
    for (int r = 12; r < 15; ++r) {
        for (int c = 4; c < 8; ++c) {
            g.height[static_cast<size_t>(r * 20 + c)] = 0.12F;
        }
    }
    EXPECT_TRUE(evaluateHazards(g, p).obstacle);
}

TEST(LatticeAlias, ManyOutliersInTheFrameItselfNeedLargerFindings)
{
    HazardParams p;
    p.heightThreshold = 0.065F;
    p.stepThreshold = 0.065F;
    // The calibration frames were clean (outlier rate 0), but this frame
    // has twelve scattered dots mismatched by more than the threshold (3 %
    // of its dots): three of them side by side are then no longer unlikely.
    HazardGrid g = gridWithSmallCluster();
    for (const int r : {2, 5, 16, 18}) {
        for (const int c : {1, 10, 15}) {
            g.height[static_cast<size_t>(r * 20 + c)] = (r + c) % 2 == 0 ? 0.08F : -0.08F;
        }
    }
    p.frameOutlierRate = false;
    EXPECT_TRUE(evaluateHazards(g, p).obstacle);
    p.frameOutlierRate = true;
    EXPECT_FALSE(evaluateHazards(g, p).obstacle);
    // The same cluster in a frame without the scattered outliers alarms:
    // a finding's own dots do not raise its bar.
    EXPECT_TRUE(evaluateHazards(gridWithSmallCluster(), p).obstacle);
    // A real obstacle of a dozen dots alarms among the scattered outliers.
    for (int r = 12; r < 15; ++r) {
        for (int c = 4; c < 8; ++c) {
            g.height[static_cast<size_t>(r * 20 + c)] = 0.12F;
        }
    }
    EXPECT_TRUE(evaluateHazards(g, p).obstacle);
}

// Dots matched to a peak beside their epipolar line (HazardGrid::offLine)
// are no evidence, but mismatches of the frame: where they read beyond
// their threshold they count among its outliers, so a small cluster among
// a dozen of them needs more support; reading ground they do not; and next
// to the finding they do not raise its bar (relief splits the spots at its
// edges).
TEST(LatticeAlias, MatchesBesideTheLineCountAmongTheFrameOutliers)
{
    HazardParams p;
    p.heightThreshold = 0.065F;
    p.stepThreshold = 0.065F;
    const auto besideTheLine = [](HazardGrid& g, const std::vector<int>& dots, float height) {
        g.offLine.assign(400, 0);
        for (const int i : dots) {
            const auto k = static_cast<size_t>(i);
            g.offLine[k] = 1;
            g.valid[k] = 0;
            g.state[k] = DotState::Missing;
            g.height[k] = height;
        }
    };
    std::vector<int> scattered;
    for (const int r : {2, 5, 16, 18}) {
        for (const int c : {1, 10, 15}) {
            scattered.push_back(r * 20 + c);
        }
    }
    HazardGrid g = gridWithSmallCluster();
    besideTheLine(g, scattered, -0.3F);
    EXPECT_FALSE(evaluateHazards(g, p).obstacle);
    p.frameOutlierRate = false;
    EXPECT_TRUE(evaluateHazards(g, p).obstacle);
    p.frameOutlierRate = true;
    besideTheLine(g, scattered, 0.01F);
    EXPECT_TRUE(evaluateHazards(g, p).obstacle);
    // The same number of them around the cluster (rows 9-12, columns 7-10).
    std::vector<int> around;
    for (int r = 9; r <= 12; ++r) {
        for (int c = 7; c <= 10; ++c) {
            const int i = r * 20 + c;
            if (i != 10 * 20 + 8 && i != 10 * 20 + 9 && i != 11 * 20 + 9) {
                around.push_back(i);
            }
        }
    }
    HazardGrid h = gridWithSmallCluster();
    besideTheLine(h, around, -0.3F);
    EXPECT_TRUE(evaluateHazards(h, p).obstacle);
}

}  // namespace
}  // namespace activelight::vision
