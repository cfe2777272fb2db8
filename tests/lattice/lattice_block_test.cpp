// Heavily block-coded frames (JPEG quality of about 6 or less): the block
// quantiser found from the frames' own 8x8 block means, the cell light
// evidence and the missing-dot rule confined to one column.
#include "activelight/vision/detector.h"
#include "activelight/vision/lattice_hazard.h"
#include "lattice_pipeline.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <vector>

namespace activelight::vision {
namespace {

using test::RenderOptions;

std::vector<cv::Mat> flatBlockFrames(const RigCalibration& rig, int quality, int count)
{
    std::vector<cv::Mat> frames;
    for (int i = 0; i < count; ++i) {
        RenderOptions o{.spotSigmaPx = 2.0, .spotGain = 1.5, .jpegQuality = quality};
        o.seed = 500U + static_cast<unsigned>(i);
        o.shift = cv::Point2f(0.4F * std::sin(1.1F * static_cast<float>(i)), 0.4F * std::cos(0.9F * static_cast<float>(i)));
        frames.push_back(test::renderScene(rig, test::flatGround(), o));
    }
    return frames;
}

cv::Mat jpegRoundTrip(const cv::Mat& frame, int quality)
{
    std::vector<uchar> bytes;
    cv::imencode(".jpg", frame, bytes, {cv::IMWRITE_JPEG_QUALITY, quality});
    return cv::imdecode(bytes, cv::IMREAD_COLOR);
}

TEST(LatticeBlockCoding, QuantiserFoundOnlyInHeavilyCodedFrames)
{
    const RigCalibration rig = test::makeRig(320, 240);
    const cv::Rect all(0, 0, 320, 240);
    // Quality 1: every coefficient quantised with 255 or more, block means
    // on 128 + k x 32 grey levels (libjpeg's quality 1 DC step).
    const auto coarse = flatBlockFrames(rig, 1, 3);
    const float step = blockCodedStep(coarse, all);
    EXPECT_GE(step, kHeavyBlockStep);
    EXPECT_NEAR(step, 32.0F, 0.2F);
    EXPECT_GE(blockMeanCoherence(std::span<const cv::Mat>(&coarse[0], 1), all, step), kBlockCoded);
    for (const int quality : {0, 30, 70}) {
        const auto frames = flatBlockFrames(rig, quality, 3);
        EXPECT_EQ(blockCodedStep(frames, all), 0.0F) << "quality " << quality;
        EXPECT_LT(blockMeanCoherence(std::span<const cv::Mat>(&frames[0], 1), all, 32.0F), kBlockCoded)
            << "quality " << quality;
    }
    // A uniform surface at quality 1 has one block mean, which lies on some
    // lattice by chance: not taken for a quantiser.
    const cv::Mat uniform = jpegRoundTrip(cv::Mat(240, 320, CV_8UC3, cv::Scalar(90, 90, 90)), 1);
    EXPECT_EQ(blockCodedStep(std::span<const cv::Mat>(&uniform, 1), all), 0.0F);
}

TEST(LatticeBlockCoding, CellLightIsTheMeanScoreAroundTheDot)
{
    LatticeModel model;
    model.rows = 1;
    model.cols = 1;
    model.colSpacing = 8.0F;
    model.dots.resize(1);
    model.dots[0].rowSpacing = 8.0F;
    cv::Mat frame(40, 40, CV_8UC3, cv::Scalar(0, 0, 0));
    // The default score is the red level: a red square filling the 5x5 cell
    // (a quarter of the 8 px spacings either side of the centre), half of it
    // when the cell is moved by 2.5 px.
    frame(cv::Rect(18, 18, 5, 5)).setTo(cv::Scalar(0, 0, 200));
    ScorePlane plane(frame, model.scorer);
    EXPECT_FLOAT_EQ(cellLight(plane, model, 0, cv::Point2f(20.0F, 20.0F)), 200.0F);
    EXPECT_FLOAT_EQ(cellLight(plane, model, 0, cv::Point2f(30.0F, 20.0F)), 0.0F);
    EXPECT_NEAR(cellLight(plane, model, 0, cv::Point2f(22.0F, 20.0F)), 120.0F, 1e-3F);
    EXPECT_TRUE(std::isnan(cellLight(plane, model, 0, cv::Point2f(1.0F, 20.0F))));
}

HazardGrid flatBlockGrid()
{
    HazardGrid g;
    g.rows = 8;
    g.cols = 8;
    const size_t n = 64;
    g.height.assign(n, 0.0F);
    g.state.assign(n, DotState::Found);
    g.valid.assign(n, 1);
    for (int r = 0; r < 8; ++r) {
        for (int c = 0; c < 8; ++c) {
            g.u.push_back(static_cast<float>(c));
            g.v.push_back(static_cast<float>(r));
        }
    }
    return g;
}

TEST(LatticeBlockCoding, MissingStripeAlongOneColumnOfABlockCodedFrameIsNoObstacle)
{
    const HazardParams params{};
    for (const bool blockCoded : {false, true}) {
        // Four rows of one column and one dot of the next column beside the
        // last: the trace of a column of blocks losing its coefficients.
        HazardGrid stripe = flatBlockGrid();
        stripe.blockCoded = blockCoded;
        for (int r = 3; r <= 6; ++r) {
            stripe.state[static_cast<size_t>(r * 8 + 4)] = DotState::Missing;
        }
        stripe.state[static_cast<size_t>(6 * 8 + 5)] = DotState::Missing;
        EXPECT_EQ(evaluateHazards(stripe, params).obstacle, !blockCoded) << blockCoded;
        // Two beams wide over two rows: a shadow.
        HazardGrid shadow = stripe;
        shadow.state[static_cast<size_t>(5 * 8 + 5)] = DotState::Missing;
        EXPECT_TRUE(evaluateHazards(shadow, params).obstacle) << blockCoded;
        HazardGrid square = flatBlockGrid();
        square.blockCoded = blockCoded;
        for (const int i : {2 * 8 + 2, 2 * 8 + 3, 3 * 8 + 2, 3 * 8 + 3}) {
            square.state[static_cast<size_t>(i)] = DotState::Missing;
        }
        EXPECT_TRUE(evaluateHazards(square, params).obstacle) << blockCoded;
    }
}

// Spots of twice the usual width on the mottled synthetic ground at JPEG
// quality 1: about three quarters of the dots are lost as spots. Without
// the cell light evidence the 30 cm box was found in none of the 5 frames
// (its displaced spots are lost with the others), with it in all 5; no
// alarm in the 10 clear frames either way.
TEST(LatticeBlockCoding, QuietAndDetectsAtJpegQualityOne)
{
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = createDetector("lattice").value();
    ASSERT_TRUE(detector->setRigCalibration(rig).isOk());
    ASSERT_TRUE(detector->calibrate(flatBlockFrames(rig, 1, 8)).isOk());
    int alarms = 0;
    for (unsigned k = 0; k < 10; ++k) {
        RenderOptions o{.spotSigmaPx = 2.0, .spotGain = 1.5, .jpegQuality = 1};
        o.seed = 700U + k;
        alarms += detector->detect(test::renderScene(rig, test::flatGround(), o)).obstacle ? 1 : 0;
    }
    std::printf("quality 1: %d alarms in 10 clear frames\n", alarms);
    EXPECT_LE(alarms, 1) << "of 10 clear frames";
    int found = 0;
    for (unsigned k = 0; k < 5; ++k) {
        RenderOptions o{.spotSigmaPx = 2.0, .spotGain = 1.5, .jpegQuality = 1};
        o.seed = 800U + k;
        const auto box = test::withBox(test::flatGround(), 2.4, 2.8, -0.2, 0.2, 0.3);
        found += detector->detect(test::renderScene(rig, box, o)).obstacle ? 1 : 0;
    }
    std::printf("quality 1: box found in %d of 5 frames\n", found);
    EXPECT_GE(found, 4) << "of 5 box frames";
}

// Without a rig, spot indexing of the same frames finds about 73 of the
// 400 spots per frame; every valid dot is still watched by its cell's
// light, so the calibration is not refused as a corner of the pattern
// (fewer than a quarter of the dots found) and stays quiet on clear frames.
TEST(LatticeBlockCoding, WithoutARigHeavilyCodedFramesCountEveryCell)
{
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = createDetector("lattice").value();
    const Status status = detector->calibrate(flatBlockFrames(rig, 1, 8));
    ASSERT_TRUE(status.isOk()) << status.message();
    int alarms = 0;
    for (unsigned k = 0; k < 10; ++k) {
        RenderOptions o{.spotSigmaPx = 2.0, .spotGain = 1.5, .jpegQuality = 1};
        o.seed = 700U + k;
        const Detection d = detector->detect(test::renderScene(rig, test::flatGround(), o));
        EXPECT_TRUE(d.ready);
        alarms += d.obstacle ? 1 : 0;
    }
    EXPECT_LE(alarms, 1) << "of 10 clear frames";
}

}  // namespace
}  // namespace activelight::vision
