// Calibration under weak laser light: where the spots barely stand out of a
// textured, brightly lit ground the whole-frame spot search finds too few of
// them to index the lattice, and the rig's pattern placed on the frames'
// spot evidence still calibrates; where they do not stand out at all, the
// calibration fails and says so; a rig calibration of another pattern is
// refused rather than fitted.
#include "activelight/vision/detector.h"
#include "activelight/vision/lattice.h"
#include "activelight/vision/rig_calibration.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace activelight::vision {
namespace {

using test::RenderOptions;

cv::Point2f beamPixel(const RigCalibration& rig, size_t beam)
{
    const cv::Vec3d& d = rig.beamDirections[beam];
    const cv::Vec3d ground = rig.laserOrigin + d * (-rig.laserOrigin[2] / d[2]);
    cv::Point2d q;
    EXPECT_TRUE(projectToImage(rig, ground, q));
    return {static_cast<float>(q.x), static_cast<float>(q.y)};
}

// Daylight-like frames: faint spots on the textured ground with sensor noise
// and JPEG, the rig shaking by a pixel or so between frames.
RenderOptions weakLight(double gain, unsigned seed)
{
    RenderOptions o;
    o.spotGain = gain;
    o.noiseSigma = 4.0;
    o.jpegQuality = 70;
    o.seed = seed;
    return o;
}

std::vector<cv::Mat> calibrationFrames(const RigCalibration& rig, double gain)
{
    std::vector<cv::Mat> frames;
    for (int i = 0; i < 10; ++i) {
        RenderOptions o = weakLight(gain, 300U + static_cast<unsigned>(i));
        o.shift = cv::Point2f(0.7F * std::sin(1.1F * static_cast<float>(i)), 0.9F * std::cos(0.6F * static_cast<float>(i)));
        frames.push_back(test::renderScene(rig, test::flatGround(), o));
    }
    return frames;
}

// Ten flat frames at `gain`, each moved by a small vibration shift: how many
// alarm; every answer must be ready.
int flatFrameAlarms(Detector& detector, const RigCalibration& rig, double gain)
{
    int alarms = 0;
    for (unsigned s = 0; s < 10; ++s) {
        RenderOptions o = weakLight(gain, 500U + s);
        o.shift = cv::Point2f(0.8F * std::cos(0.9F * static_cast<float>(s)), 0.8F * std::sin(1.3F * static_cast<float>(s)));
        const Detection d = detector.detect(test::renderScene(rig, test::flatGround(), o));
        EXPECT_TRUE(d.ready);
        alarms += d.obstacle ? 1 : 0;
    }
    return alarms;
}

std::unique_ptr<Detector> detectorWithRig(const RigCalibration& rig)
{
    auto detector = createDetector("lattice").value();
    EXPECT_TRUE(detector->setRigCalibration(rig).isOk());
    return detector;
}

// Five frames at `gain` with a 30 cm box filling the middle of the pattern
// (2.4-2.9 m ahead): how many are flagged.
int boxFramesFlagged(Detector& detector, const RigCalibration& rig, double gain)
{
    const auto box = test::withBox(test::flatGround(), 2.4, 2.9, -0.2, 0.2, 0.3);
    int flagged = 0;
    for (unsigned s = 0; s < 5; ++s) {
        flagged += detector.detect(test::renderScene(rig, box, weakLight(gain, 70U + s))).obstacle ? 1 : 0;
    }
    return flagged;
}

TEST(LatticeCalibration, FaintSpotsOnTexturedGroundCalibrateFromTheRig)
{
    // Spots at a fifth of the normal brightness on the textured ground: the
    // whole-frame search (threshold from the frame's noise, texture included)
    // finds a few dozen of the 400, too few to index the lattice, while
    // nearly every dot stands out of the ground right around it.
    const RigCalibration rig = test::makeRig(320, 240);
    const auto frames = calibrationFrames(rig, 0.2);
    EXPECT_LT(findSpots(frames[0], defaultSpotScorer()).size(), 60U);
    auto detector = detectorWithRig(rig);
    const Status status = detector->calibrate(frames);
    ASSERT_TRUE(status.isOk()) << status.message();
    // The references lie on the beams' ground points, and flat ground is quiet.
    int alarms = 0;
    for (unsigned s = 0; s < 10; ++s) {
        const Detection d = detector->detect(test::renderScene(rig, test::flatGround(), weakLight(0.2, 50U + s)));
        alarms += d.obstacle ? 1 : 0;
        if (s > 0) {
            continue;
        }
        ASSERT_EQ(d.dots.reference.size(), rig.beamDirections.size());
        int onBeam = 0;
        int found = 0;
        for (size_t i = 0; i < d.dots.reference.size(); ++i) {
            const cv::Point2f b = beamPixel(rig, i);
            onBeam += std::hypot(b.x - d.dots.reference[i].x, b.y - d.dots.reference[i].y) <= 1.5F ? 1 : 0;
            // Matched (found or weak: the first frame after calibration,
            // whose faint spots are no stronger than the texture's peaks).
            found += d.dots.state[i] == DotState::Found || d.dots.state[i] == DotState::Weak ? 1 : 0;
        }
        EXPECT_GE(onBeam, 380);
        EXPECT_GE(found, 340);
    }
    EXPECT_LE(alarms, 1);
    // A 30 cm box filling the middle of the pattern is seen in most frames
    // (3 of 5; a 15 cm box 0.3 m deep in none: under this light its edge
    // dots are as noisy as its height, see docs/lattice.md).
    EXPECT_GE(boxFramesFlagged(*detector, rig, 0.2), 2);
}

TEST(LatticeCalibration, InvisibleSpotsFailWithTheReason)
{
    // Texture alone (no laser), and spots at under a sixtieth of the normal
    // brightness, which stand out in the mean of the ten frames no more
    // often than the places between the dots do: no calibration, and the
    // error says why, naming both rates and the chance of them.
    const RigCalibration rig = test::makeRig(320, 240);
    for (double gain : {0.0, 0.015}) {
        auto detector = detectorWithRig(rig);
        const Status status = detector->calibrate(calibrationFrames(rig, gain));
        ASSERT_FALSE(status.isOk()) << gain;
        EXPECT_NE(status.message().find("not visible"), std::string::npos) << status.message();
        EXPECT_FALSE(detector->detect(calibrationFrames(rig, gain)[0]).obstacle);
        EXPECT_FALSE(detector->detect(calibrationFrames(rig, gain)[0]).ready);
        EXPECT_NE(status.message().find("in the mean of the 10 frames"), std::string::npos) << status.message();
        EXPECT_NE(status.message().find("places between them"), std::string::npos) << status.message();
        EXPECT_NE(status.message().find("chance of that from the ground alone"), std::string::npos) << status.message();
        EXPECT_EQ(status.message().find("too faint"), std::string::npos) << status.message();
    }
}

TEST(LatticeCalibration, SpotsThatStandOutMoreOftenThanTheGroundAreJudgedInGroups)
{
    // At a fortieth of the normal brightness 2-3 % of the spots stand out
    // in the mean of the ten frames (refused while a quarter was needed
    // there), but the places between the dots stand out far less often
    // (held-out dots 11 of 400 against 2 of 1482 places: chance about 2e-6):
    // the pattern is in the mean, judged as a weak pattern, quiet on flat
    // frames.
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = detectorWithRig(rig);
    const Status status = detector->calibrate(calibrationFrames(rig, 0.025));
    ASSERT_TRUE(status.isOk()) << status.message();
    EXPECT_EQ(flatFrameAlarms(*detector, rig, 0.025), 0);
}

TEST(LatticeCalibration, SpotsAQuarterOfWhichStandOutInTheMeanAreJudgedInGroups)
{
    // At a twentieth of the normal brightness about 29 % of the spots stand
    // out in the mean of the ten frames (failed calibration while half were
    // needed there): judged as a weak pattern, quiet on flat frames.
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = detectorWithRig(rig);
    const Status status = detector->calibrate(calibrationFrames(rig, 0.05));
    ASSERT_TRUE(status.isOk()) << status.message();
    EXPECT_EQ(flatFrameAlarms(*detector, rig, 0.05), 0);
}

TEST(LatticeCalibration, SpotsOnlyTheMeanOfTheFramesShowAreJudgedInGroups)
{
    // At a tenth of the normal brightness 12-19 % of the spots stand out in
    // a single frame, 82-93 % in the mean of the ten: the spots are there
    // but too faint to match one at a time (this failed calibration
    // before). The detector calibrates on the mean and judges groups of
    // 3x3 dots against it: quiet on flat frames, a 30 cm box filling the
    // middle of the pattern (its dots' light gone from their places) seen.
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = detectorWithRig(rig);
    const Status status = detector->calibrate(calibrationFrames(rig, 0.1));
    ASSERT_TRUE(status.isOk()) << status.message();
    EXPECT_EQ(flatFrameAlarms(*detector, rig, 0.1), 0);
    const auto box = test::withBox(test::flatGround(), 2.4, 2.9, -0.2, 0.2, 0.3);
    int boxFrames = 0;
    for (unsigned s = 0; s < 5; ++s) {
        const Detection d = detector->detect(test::renderScene(rig, box, weakLight(0.1, 70U + s)));
        boxFrames += d.obstacle ? 1 : 0;
        if (d.obstacle) {
            EXPECT_FALSE(d.regions.empty());
        }
    }
    EXPECT_GE(boxFrames, 3);
}

// Five frames at `gain` whose beams from `fromRow` on land with their spots
// `brighter` times as bright (a face turned to the laser takes its light at
// near-normal incidence, the ground at a grazing one), every spot at its
// ground place: how many are flagged, each flag on light gained.
int brightBandFramesFlagged(Detector& detector, const RigCalibration& rig, double gain, int fromRow, double brighter)
{
    int flagged = 0;
    for (unsigned s = 0; s < 5; ++s) {
        RenderOptions o = weakLight(gain, 80U + s);
        o.dimFromRow = fromRow;
        o.dimGain = brighter;
        const Detection d = detector.detect(test::renderScene(rig, test::flatGround(), o));
        EXPECT_TRUE(d.ready);
        if (d.obstacle) {
            ++flagged;
            EXPECT_EQ(d.rule, "light_gained");
            EXPECT_EQ(d.kind, ObstacleKind::Positive);
            EXPECT_FALSE(d.regions.empty());
        }
    }
    return flagged;
}

TEST(LatticeCalibration, AWeakPatternSeesLightGainedByABlockOfDots)
{
    // At a tenth of the normal brightness the dots stand out only in the
    // mean of the calibration frames. Spots three times as bright over the
    // far four rows (80 dots, each at its place: no light lost anywhere)
    // are judged against the calibration mean as blocks of dots gaining
    // light (5 of 5 frames); judged on light lost alone
    // (lattice.weak_light_gained off, as before) none is flagged. Flat
    // frames stay quiet either way.
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = detectorWithRig(rig);
    const auto frames = calibrationFrames(rig, 0.1);
    ASSERT_TRUE(detector->calibrate(frames).isOk());
    EXPECT_NE(detector->calibrationInfo().summary.find("light lost or gained"), std::string::npos)
        << detector->calibrationInfo().summary;
    EXPECT_EQ(flatFrameAlarms(*detector, rig, 0.1), 0);
    EXPECT_GE(brightBandFramesFlagged(*detector, rig, 0.1, 16, 3.0), 4);
    auto lostOnly = detectorWithRig(rig);
    ASSERT_TRUE(lostOnly->setParams({{"lattice.weak_light_gained", false}}).empty());
    ASSERT_TRUE(lostOnly->calibrate(frames).isOk());
    EXPECT_EQ(brightBandFramesFlagged(*lostOnly, rig, 0.1, 16, 3.0), 0);
    EXPECT_EQ(flatFrameAlarms(*lostOnly, rig, 0.1), 0);
}

TEST(LatticeCalibration, ANewRigAfterAWeakPatternCalibrationNeedsANewCalibration)
{
    // The weak pattern's references are the rig's dots placed on the mean of
    // the calibration frames; another rig's tables cannot be applied to them.
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = detectorWithRig(rig);
    const auto frames = calibrationFrames(rig, 0.1);
    ASSERT_TRUE(detector->calibrate(frames).isOk());
    const cv::Mat flat = test::renderScene(rig, test::flatGround(), weakLight(0.1, 900U));
    ASSERT_TRUE(detector->detect(flat).ready);
    ASSERT_TRUE(detector->setRigCalibration(rig).isOk());
    EXPECT_FALSE(detector->calibrated());
    EXPECT_FALSE(detector->detect(flat).ready);
    ASSERT_TRUE(detector->calibrate(frames).isOk());
    EXPECT_TRUE(detector->detect(flat).ready);
    // A normal calibration keeps working under a new rig (its tables are
    // applied to the references).
    auto strong = detectorWithRig(rig);
    ASSERT_TRUE(strong->calibrate(calibrationFrames(rig, 1.0)).isOk());
    ASSERT_TRUE(strong->setRigCalibration(rig).isOk());
    EXPECT_TRUE(strong->calibrated());
}


TEST(LatticeCalibration, RigOfAnotherPatternIsRefused)
{
    // Frames of the normal rig, weak enough that the spot indexing fails,
    // with a rig calibration whose pattern is half as wide and reaches
    // farther: placing it on the frames' evidence must not pass its dots off
    // as these.
    const RigCalibration rig = test::makeRig(320, 240);
    RigCalibration other = rig;
    other.beamDirections.clear();
    for (int r = 0; r < other.rows; ++r) {
        for (int c = 0; c < other.cols; ++c) {
            const cv::Vec3d ground(2.2 + 1.5 * r / 19.0, 0.25 - 0.5 * c / 19.0, 0.0);
            other.beamDirections.push_back(cv::normalize(ground - other.laserOrigin));
        }
    }
    const auto frames = calibrationFrames(rig, 0.2);
    auto detector = detectorWithRig(other);
    const Status status = detector->calibrate(frames);
    EXPECT_FALSE(status.isOk());
    // In the mean of the frames a fifth of its dots land on real spots, far
    // more than chance, but so do 4 % of the places between its dots: the
    // real pattern's light lies between them too.
    EXPECT_NE(status.message().find("the rig's pattern is not the one in view"), std::string::npos) << status.message();
    // The right rig calibrates the same frames.
    EXPECT_TRUE(detectorWithRig(rig)->calibrate(frames).isOk());
}

// Ten flat calibration frames whose first shows the spots at `first` of the
// normal brightness and the other nine at `rest` (the daylight on the
// ground changing while the rover drives).
std::vector<cv::Mat> unevenCalibrationFrames(const RigCalibration& rig, double first, double rest)
{
    std::vector<cv::Mat> frames;
    for (int i = 0; i < 10; ++i) {
        RenderOptions o = weakLight(i == 0 ? first : rest, 300U + static_cast<unsigned>(i));
        o.shift = cv::Point2f(0.7F * std::sin(1.1F * static_cast<float>(i)), 0.9F * std::cos(0.6F * static_cast<float>(i)));
        frames.push_back(test::renderScene(rig, test::flatGround(), o));
    }
    return frames;
}

TEST(LatticeCalibration, ARigPlacementThatMatchesTooFewDotsIsJudgedInGroups)
{
    // One frame at three tenths of the normal brightness puts the rig's
    // pattern where half its dots stand out, but matched frame by frame in
    // the other nine (a tenth) the lattice keeps two or three valid dots: a
    // detector watching almost nothing (it answered clear on everything).
    // The pattern is judged as a weak one instead, by groups of dots
    // against the mean of the frames, which shows the dots: quiet on flat
    // frames, the 30 cm box seen (in 1 of its 5 frames: the bright frame
    // widens the spread the groups are judged against; none before).
    const RigCalibration rig = test::makeRig(320, 240);
    auto detector = detectorWithRig(rig);
    const Status status = detector->calibrate(unevenCalibrationFrames(rig, 0.3, 0.1));
    ASSERT_TRUE(status.isOk()) << status.message();
    const CalibrationInfo info = detector->calibrationInfo();
    EXPECT_EQ(info.mode, CalibrationMode::WeakPattern) << info.summary;
    EXPECT_EQ(flatFrameAlarms(*detector, rig, 0.1), 0);
    EXPECT_GE(boxFramesFlagged(*detector, rig, 0.1), 1);
}

TEST(LatticeCalibration, ALatticeWithNoValidDotInViewIsRefusedWithoutThrowing)
{
    // Nine frames at under a tenth of the brightness after one at a
    // quarter: the matched lattice ends without a valid dot in the frame.
    // Calibration fails with a reason (it threw from the phase correlation
    // set-up on an empty patch before) and the detector answers not ready.
    const RigCalibration rig = test::makeRig(320, 240);
    for (double first : {0.2, 0.25}) {
        auto detector = detectorWithRig(rig);
        const auto frames = unevenCalibrationFrames(rig, first, 0.08);
        Status status = Status::ok();
        EXPECT_NO_THROW(status = detector->calibrate(frames)) << first;
        EXPECT_FALSE(status.isOk()) << first;
        EXPECT_FALSE(status.message().empty());
        EXPECT_EQ(status.message().find("340282"), std::string::npos) << status.message();
        Detection d;
        EXPECT_NO_THROW(d = detector->detect(frames[1]));
        EXPECT_FALSE(d.ready);
        EXPECT_FALSE(d.obstacle);
    }
}

// The thesis rig's pattern cut to its 6x6 beams nearest the rover's left.
RigCalibration cornerRig()
{
    const RigCalibration full = test::makeRig(320, 240);
    RigCalibration corner = full;
    corner.rows = 6;
    corner.cols = 6;
    corner.beamDirections.clear();
    for (int r = 0; r < corner.rows; ++r) {
        for (int c = 0; c < corner.cols; ++c) {
            corner.beamDirections.push_back(full.beamDirections[static_cast<size_t>(r * full.cols + c)]);
        }
    }
    return corner;
}

TEST(LatticeCalibration, ACornerOfThePatternIsRefusedWithTheReason)
{
    // Without a rig the pattern is lattice.rows x lattice.cols (20x20): the
    // frames show only 36 of its dots, so the detector would watch under a
    // tenth of the ground it is meant to. It refuses, says why, and answers
    // "not ready" instead of "clear".
    const RigCalibration corner = cornerRig();
    std::vector<cv::Mat> frames;
    for (int i = 0; i < 10; ++i) {
        RenderOptions o;
        o.seed = 40U + static_cast<unsigned>(i);
        frames.push_back(test::renderScene(corner, test::flatGround(), o));
    }
    auto detector = createDetector("lattice").value();
    const Status status = detector->calibrate(frames);
    ASSERT_FALSE(status.isOk());
    EXPECT_NE(status.message().find("watches only 36 of the pattern's 400 dots"), std::string::npos)
        << status.message();
    EXPECT_FALSE(detector->calibrated());
    EXPECT_FALSE(detector->detect(frames[0]).ready);
    // Told that the pattern is 6x6, the same frames calibrate.
    ASSERT_TRUE(detector->setParams({{"lattice.rows", 6.0}, {"lattice.cols", 6.0}}).empty());
    const Status six = detector->calibrate(frames);
    EXPECT_TRUE(six.isOk()) << six.message();
    // So they do with the 6x6 rig itself.
    EXPECT_TRUE(detectorWithRig(corner)->calibrate(frames).isOk());
}

}  // namespace
}  // namespace activelight::vision
