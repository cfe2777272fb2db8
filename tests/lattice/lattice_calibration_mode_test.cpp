// What a calibrated detector says it calibrated as (Detector::calibrationInfo):
// the lattice's spot lattice (indexed from the spots, or the rig's pattern
// placed on the frames), heavily block-coded frames, a weak pattern; a thesis
// detector's reference; nothing before calibration.
#include "activelight/vision/detector.h"
#include "activelight/vision/rig_calibration.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <set>
#include <string>
#include <vector>

namespace activelight::vision {
namespace {

using test::RenderOptions;

// Ten flat frames, each moved by a small vibration shift; below gain 1 the
// spots are faint on textured ground with sensor noise and JPEG (daylight).
std::vector<cv::Mat> modeCalibrationFrames(const RigCalibration& rig, double gain, int jpegQuality)
{
    std::vector<cv::Mat> frames;
    for (int i = 0; i < 10; ++i) {
        RenderOptions o;
        o.spotGain = gain;
        o.noiseSigma = gain < 1.0 ? 4.0 : 2.0;
        o.jpegQuality = jpegQuality;
        o.seed = 1300U + static_cast<unsigned>(i);
        o.shift = cv::Point2f(0.7F * std::sin(1.1F * static_cast<float>(i)), 0.9F * std::cos(0.6F * static_cast<float>(i)));
        if (jpegQuality == 1) {
            o.spotSigmaPx = 2.0;
            o.spotGain = 1.5;
        }
        frames.push_back(test::renderScene(rig, test::flatGround(), o));
    }
    return frames;
}

std::unique_ptr<Detector> latticeWithRig(const RigCalibration& rig)
{
    auto detector = createDetector("lattice").value();
    EXPECT_TRUE(detector->setRigCalibration(rig).isOk());
    return detector;
}

TEST(CalibrationMode, NamesAreDistinctAndOnlyTheWeakModesAreDegraded)
{
    std::set<std::string> names;
    for (CalibrationMode mode : {CalibrationMode::None, CalibrationMode::Reference, CalibrationMode::SpotLattice,
                                 CalibrationMode::RigLattice, CalibrationMode::BlockCoded, CalibrationMode::WeakPattern}) {
        names.insert(std::string(calibrationModeName(mode)));
        const bool weak = mode == CalibrationMode::BlockCoded || mode == CalibrationMode::WeakPattern;
        EXPECT_EQ(degradedCalibration(mode), weak) << calibrationModeName(mode);
    }
    EXPECT_EQ(names.size(), 6U);
    EXPECT_EQ(calibrationModeName(CalibrationMode::WeakPattern), "weak_pattern");
    EXPECT_EQ(calibrationModeName(CalibrationMode::SpotLattice), "spot_lattice");
}

TEST(CalibrationMode, UncalibratedDetectorsReportNone)
{
    for (const std::string& name : detectorNames()) {
        auto detector = createDetector(name).value();
        const CalibrationInfo info = detector->calibrationInfo();
        EXPECT_EQ(info.mode, CalibrationMode::None) << name;
        EXPECT_EQ(info.validDots, 0) << name;
        EXPECT_FALSE(info.summary.empty()) << name;
    }
    // A failed calibration leaves none too (no laser at all).
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = latticeWithRig(rig);
    ASSERT_FALSE(detector->calibrate(modeCalibrationFrames(rig, 0.0, 70)).isOk());
    EXPECT_EQ(detector->calibrationInfo().mode, CalibrationMode::None);
}

TEST(CalibrationMode, ThesisDetectorsReportTheirReference)
{
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = createDetector("camshift").value();
    ASSERT_TRUE(detector->calibrate(modeCalibrationFrames(rig, 1.0, 0)).isOk());
    const CalibrationInfo info = detector->calibrationInfo();
    EXPECT_EQ(info.mode, CalibrationMode::Reference);
    EXPECT_FALSE(degradedCalibration(info.mode));
    EXPECT_EQ(info.patternDots, 0);
    EXPECT_NE(info.summary.find("camshift"), std::string::npos) << info.summary;
}

TEST(CalibrationMode, ClearSpotsReportTheSpotLatticeIndexedFromTheSpots)
{
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = latticeWithRig(rig);
    ASSERT_TRUE(detector->calibrate(modeCalibrationFrames(rig, 1.0, 0)).isOk());
    const CalibrationInfo info = detector->calibrationInfo();
    EXPECT_EQ(info.mode, CalibrationMode::SpotLattice) << info.summary;
    EXPECT_FALSE(degradedCalibration(info.mode));
    EXPECT_EQ(info.patternDots, 400);
    EXPECT_GE(info.validDots, 380);
    EXPECT_LE(info.reliableDots, info.validDots);
    EXPECT_GE(info.reliableDots, 360);
    EXPECT_NE(info.summary.find("indexed from the spots"), std::string::npos) << info.summary;
    EXPECT_NE(info.summary.find("heights in metres"), std::string::npos) << info.summary;

    // Without a rig: the same mode, heights not in metres, no distance.
    auto plain = createDetector("lattice").value();
    ASSERT_TRUE(plain->calibrate(modeCalibrationFrames(rig, 1.0, 0)).isOk());
    const CalibrationInfo unscaled = plain->calibrationInfo();
    EXPECT_EQ(unscaled.mode, CalibrationMode::SpotLattice);
    EXPECT_NE(unscaled.summary.find("no distance"), std::string::npos) << unscaled.summary;
}

TEST(CalibrationMode, FaintSpotsOnTexturedGroundReportTheRigsPlacement)
{
    // A fifth of the normal brightness: too few spots to index, the rig's
    // pattern placed on the frames matches them dot by dot.
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = latticeWithRig(rig);
    ASSERT_TRUE(detector->calibrate(modeCalibrationFrames(rig, 0.2, 70)).isOk());
    const CalibrationInfo info = detector->calibrationInfo();
    EXPECT_EQ(info.mode, CalibrationMode::RigLattice) << info.summary;
    EXPECT_FALSE(degradedCalibration(info.mode));
    EXPECT_GT(info.validDots, 0);
    EXPECT_NE(info.summary.find("the rig's pattern placed"), std::string::npos) << info.summary;
}

TEST(CalibrationMode, DotsOnlyInTheMeanReportAWeakPattern)
{
    // A tenth of the normal brightness: the dots stand out only in the mean
    // of the frames.
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = latticeWithRig(rig);
    ASSERT_TRUE(detector->calibrate(modeCalibrationFrames(rig, 0.1, 70)).isOk());
    const CalibrationInfo info = detector->calibrationInfo();
    EXPECT_EQ(info.mode, CalibrationMode::WeakPattern) << info.summary;
    EXPECT_TRUE(degradedCalibration(info.mode));
    EXPECT_EQ(info.patternDots, 400);
    EXPECT_GT(info.validDots, 0);
    EXPECT_EQ(info.reliableDots, 0);
    EXPECT_NE(info.summary.find("no heights, no distance, no kind"), std::string::npos) << info.summary;
    EXPECT_NE(info.summary.find("3x3"), std::string::npos) << info.summary;
    // A new rig uncalibrates a weak pattern: none again.
    ASSERT_TRUE(detector->setRigCalibration(rig).isOk());
    EXPECT_EQ(detector->calibrationInfo().mode, CalibrationMode::None);
}

TEST(CalibrationMode, HeavilyBlockCodedFramesReportBlockCoding)
{
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = createDetector("lattice").value();
    ASSERT_TRUE(detector->calibrate(modeCalibrationFrames(rig, 1.0, 1)).isOk());
    const CalibrationInfo info = detector->calibrationInfo();
    EXPECT_EQ(info.mode, CalibrationMode::BlockCoded) << info.summary;
    EXPECT_TRUE(degradedCalibration(info.mode));
    EXPECT_NE(info.summary.find("block-coded"), std::string::npos) << info.summary;
    // The same scene at JPEG quality 70 is an ordinary spot lattice.
    auto clearer = createDetector("lattice").value();
    ASSERT_TRUE(clearer->calibrate(modeCalibrationFrames(rig, 1.0, 70)).isOk());
    EXPECT_EQ(clearer->calibrationInfo().mode, CalibrationMode::SpotLattice);
}

}  // namespace
}  // namespace activelight::vision
