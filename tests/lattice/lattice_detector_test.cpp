// The lattice detector end to end on ray-cast synthetic scenes: calibration,
// quiet flat and rough ground, vibration removal, box/trench/precipice, and
// metric heights and distances with the rig calibration.
#include "activelight/vision/detector.h"
#include "activelight/vision/rig_calibration.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

namespace activelight::vision {
namespace {

using test::HeightField;
using test::RenderOptions;

struct Rig {
    RigCalibration rig;
    std::unique_ptr<Detector> detector;
};

Rig calibratedRig(int width, bool metric, RenderOptions base = {})
{
    Rig out{test::makeRig(width, width * 3 / 4), nullptr};
    auto created = createDetector("lattice");
    EXPECT_TRUE(created.hasValue());
    out.detector = std::move(*created);
    if (metric) {
        EXPECT_TRUE(out.detector->setRigCalibration(out.rig).isOk());
    }
    std::vector<cv::Mat> frames;
    for (int i = 0; i < 8; ++i) {
        RenderOptions o = base;
        o.seed = 100U + static_cast<unsigned>(i);
        o.shift = cv::Point2f(0.6F * std::sin(1.3F * static_cast<float>(i)), 0.6F * std::cos(0.7F * static_cast<float>(i)));
        frames.push_back(test::renderScene(out.rig, test::flatGround(), o));
    }
    const Status status = out.detector->calibrate(frames);
    EXPECT_TRUE(status.isOk()) << status.message();
    return out;
}

Detection detectScene(Rig& rig, const HeightField& field, RenderOptions options = {})
{
    return rig.detector->detect(test::renderScene(rig.rig, field, options));
}

TEST(LatticeDetector, NotReadyBeforeCalibration)
{
    auto detector = createDetector("lattice").value();
    EXPECT_FALSE(detector->calibrated());
    EXPECT_FALSE(detector->detect(cv::Mat(240, 320, CV_8UC3, cv::Scalar(0))).ready);
    const std::vector<cv::Mat> blank{cv::Mat(240, 320, CV_8UC3, cv::Scalar(20, 20, 20))};
    const Status status = detector->calibrate(blank);
    EXPECT_FALSE(status.isOk());
    EXPECT_NE(status.message().find("laser"), std::string::npos);
}

TEST(LatticeDetector, FindsEveryDotOnFlatGround)
{
    Rig rig = calibratedRig(320, false);
    const Detection d = detectScene(rig, test::flatGround(), RenderOptions{.seed = 7});
    ASSERT_TRUE(d.ready);
    EXPECT_FALSE(d.obstacle);
    ASSERT_EQ(d.dots.rows, 20);
    ASSERT_EQ(d.dots.cols, 20);
    int found = 0;
    for (auto s : d.dots.state) {
        found += s == DotState::Found ? 1 : 0;
    }
    EXPECT_GE(found, 390);
    EXPECT_FALSE(d.stages.empty());
    EXPECT_GT(d.detectMs, 0.0);
}

TEST(LatticeDetector, FlagsBoxAsPositive)
{
    for (bool metric : {false, true}) {
        Rig rig = calibratedRig(320, metric);
        const Detection d = detectScene(rig, test::withBox(test::flatGround(), 2.6, 2.9, -0.15, 0.15, 0.15));
        EXPECT_TRUE(d.obstacle) << "metric " << metric;
        EXPECT_EQ(d.kind, ObstacleKind::Positive) << "metric " << metric;
        EXPECT_EQ(d.side, "center");
        EXPECT_FALSE(d.regions.empty());
    }
}

}  // namespace
}  // namespace activelight::vision
