// Rig geometry against closed form.
#include "activelight/sim/rig.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace activelight;
using namespace activelight::sim;

TEST(Rig, CentreColumnHitsNearAndFarRowsOnFlatGround)
{
    RigParams p;
    p.cols = 21;  // odd: a centre column straight ahead
    const vision::RigCalibration rig = buildRig(p, 320, 240);
    ASSERT_EQ(rig.beamDirections.size(), 21U * 20U);
    cv::Vec3d g;
    ASSERT_TRUE(flatGroundHit(rig, 10, g));  // row 0, centre column
    EXPECT_NEAR(g[0], p.patternNear, 1e-9);
    EXPECT_NEAR(g[1], 0.0, 1e-9);
    ASSERT_TRUE(flatGroundHit(rig, 19 * 21 + 10, g));
    EXPECT_NEAR(g[0], p.patternFar, 1e-9);
}

TEST(Rig, PatternWidthAtCentreMatchesParameter)
{
    RigParams p;
    const vision::RigCalibration rig = buildRig(p, 320, 240);
    // Central beam plane: direction cosine a gives y = a h / (sqrt(1-a^2) sin(delta)).
    const double centre = 0.5 * (p.patternNear + p.patternFar);
    const double delta = std::atan2(p.laserHeight, centre - p.laserX);
    const double k = p.patternWidth * std::sin(delta) / (2.0 * p.laserHeight);
    const double aMax = k / std::sqrt(1.0 + k * k);
    const cv::Vec3d d = rig.beamDirections[0];  // row 0, leftmost
    EXPECT_NEAR(d[1], aMax, 1e-9);               // its lateral direction cosine
    EXPECT_GT(d[1], 0.0);                        // column 0 is on the left (+y)
}

TEST(Rig, RowsDenseNearSparseFar)
{
    const vision::RigCalibration rig = buildRig(RigParams{}, 320, 240);
    cv::Vec3d a, b, c, d;
    ASSERT_TRUE(flatGroundHit(rig, 0, a));
    ASSERT_TRUE(flatGroundHit(rig, 20, b));
    ASSERT_TRUE(flatGroundHit(rig, 18 * 20, c));
    ASSERT_TRUE(flatGroundHit(rig, 19 * 20, d));
    EXPECT_GT(d[0] - c[0], 1.5 * (b[0] - a[0]));
}

TEST(Rig, WholeFlatPatternInsideImageAndSeparable)
{
    for (int w : {320, 640, 1024}) {
        const vision::RigCalibration rig = buildRig(RigParams{}, w, w * 3 / 4);
        double minRowGap = 1e9, minColGap = 1e9;
        std::vector<cv::Point2d> px(rig.beamDirections.size());
        for (size_t i = 0; i < px.size(); ++i) {
            cv::Vec3d g;
            ASSERT_TRUE(flatGroundHit(rig, static_cast<int>(i), g));
            ASSERT_TRUE(vision::projectToImage(rig, g, px[i]));
            EXPECT_GT(px[i].x, 0.0);
            EXPECT_LT(px[i].x, rig.width);
            EXPECT_GT(px[i].y, 0.0);
            EXPECT_LT(px[i].y, rig.height);
        }
        for (int r = 0; r < rig.rows; ++r) {
            for (int c = 0; c < rig.cols; ++c) {
                const auto& p = px[static_cast<size_t>(r * rig.cols + c)];
                if (c + 1 < rig.cols) {
                    minColGap = std::min(minColGap, cv::norm(px[static_cast<size_t>(r * rig.cols + c + 1)] - p));
                }
                if (r + 1 < rig.rows) {
                    // far rows are higher in the image (smaller y)
                    EXPECT_LT(px[static_cast<size_t>((r + 1) * rig.cols + c)].y, p.y);
                    minRowGap = std::min(minRowGap, cv::norm(px[static_cast<size_t>((r + 1) * rig.cols + c)] - p));
                }
            }
        }
        const double scale = w / 320.0;
        EXPECT_GT(minRowGap, 4.5 * scale) << w;
        EXPECT_GT(minColGap, 8.0 * scale) << w;
    }
}

TEST(Rig, CalibrationFileRoundTrips)
{
    const vision::RigCalibration rig = buildRig(RigParams{}, 640, 480);
    const std::string path = ::testing::TempDir() + "/sim_rig.json";
    ASSERT_TRUE(vision::saveRigCalibration(rig, path));
    auto back = vision::loadRigCalibration(path);
    ASSERT_TRUE(back) << back.error();
    EXPECT_NEAR(back->fx, rig.fx, 1e-9);
    EXPECT_EQ(back->rows, 20);
    EXPECT_NEAR(cv::norm(back->beamDirections[37] - rig.beamDirections[37]), 0.0, 1e-9);
    EXPECT_NEAR(cv::norm(back->cameraPosition - rig.cameraPosition), 0.0, 1e-12);
}
