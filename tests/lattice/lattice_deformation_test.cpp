// The deformation of the common motion (vibration.deform_trial_px): where
// the calibration frames show the pattern deforming (a rig pitched and
// rolled by several degrees between frames stretches the rows' spacing and
// turns the rows), the calibration that fits the deformation in every frame
// finds clearly more dots and is kept, with its references in the frames'
// mean pose; where the rig only translates the pattern, the translation is
// kept. Live frames of a deforming calibration keep a deformation only where
// it puts clearly more reliable dots on their spots: a box on steady ground
// is matched with the translation. (On these synthetic frames the live trial
// is not seen to win: the live frames shaken alike find as many dots either
// way; the runs where it does are in docs/lattice.md.)
#include "activelight/vision/params.h"
#include "lattice_pipeline.h"
#include "lattice_settings.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <vector>

namespace activelight::vision {
namespace {

using test::RenderOptions;

LatticeSettings trialSettings(double priorPx)
{
    ParamValues values = defaultValues(latticeDescriptors());
    values["vibration.deform_trial_px"] = priorPx;
    return parseLatticeSettings(values);
}

// Ten flat frames of the rig shaken by `pitchDeg` and `rollDeg` (alternating
// in sign and size from frame to frame) and shifted by a pixel or so.
std::vector<cv::Mat> shakenFrames(const RigCalibration& rig, double pitchDeg, double rollDeg)
{
    std::vector<cv::Mat> frames;
    for (int i = 0; i < 10; ++i) {
        const double a = std::sin(1.3 * i + 0.4);
        const double b = std::cos(0.9 * i);
        const RigCalibration shaken = test::shakeRig(rig, pitchDeg * a * M_PI / 180.0, rollDeg * b * M_PI / 180.0, 0.0);
        RenderOptions o;
        o.seed = 500U + static_cast<unsigned>(i);
        frames.push_back(test::renderScene(shaken, test::flatGround(), o));
    }
    return frames;
}

TEST(LatticeDeformation, CalibrationKeepsTheDeformationOnlyWhereItFindsClearlyMoreDots)
{
    const RigCalibration rig = test::makeRig(320, 240);
    const LatticeSettings off = trialSettings(0.0);
    const LatticeSettings on = trialSettings(3.0);
    // Translated only: the translation explains the frames.
    {
        const std::vector<cv::Mat> frames = shakenFrames(rig, 0.0, 0.0);
        const auto chosen = calibrateLattice(CalibrationInput{frames, on, &rig});
        ASSERT_TRUE(chosen.hasValue()) << chosen.error();
        EXPECT_FALSE(chosen->model.deforms);
    }
    // Pitched by up to 6 and rolled by up to 4.8 degrees between frames.
    const std::vector<cv::Mat> frames = shakenFrames(rig, 6.0, 4.8);
    const auto translation = calibrateLattice(CalibrationInput{frames, off, &rig});
    const auto chosen = calibrateLattice(CalibrationInput{frames, on, &rig});
    ASSERT_TRUE(translation.hasValue()) << translation.error();
    ASSERT_TRUE(chosen.hasValue()) << chosen.error();
    EXPECT_FALSE(translation->model.deforms);
    ASSERT_TRUE(chosen->model.deforms);
    EXPECT_GE(expectedDots(chosen->model), expectedDots(translation->model) + 10.0F);

    const LatticeModel& model = chosen->model;
    // A box on steady ground, matched with the deforming model: relief
    // leaves dots off their spots, but no deformation puts clearly more of
    // them back, so the translation is kept.
    const cv::Mat box = test::renderScene(rig, test::withBox(test::flatGround(), 2.6, 2.9, -0.15, 0.15, 0.15),
                                          RenderOptions{.seed = 78});
    FrameMatch boxMatch;
    matchWithMotion(box, model, on, meanShiftMotion(box, model, cv::Point2f(0.0F, 0.0F)), boxMatch);
    EXPECT_TRUE(boxMatch.deform == cv::Matx22f::zeros());
}

}  // namespace
}  // namespace activelight::vision
