// The lattice detector end to end on ray-cast synthetic scenes: calibration,
// quiet flat and rough ground, vibration removal, box/trench/precipice, and
// metric heights and distances with the rig calibration.
#include "activelight/vision/detector.h"
#include "activelight/vision/rig_calibration.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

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
    EXPECT_TRUE(d.rule.empty());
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
        // The rule that fired, as the hazard rules name it.
        const std::vector<std::string> rules = {"missing_near", "missing_cluster", "height", "step", "range"};
        EXPECT_NE(std::find(rules.begin(), rules.end(), d.rule), rules.end()) << "rule '" << d.rule << "'";
        EXPECT_EQ(d.side, "center");
        EXPECT_FALSE(d.regions.empty());
        if (metric) {
            ASSERT_TRUE(d.distanceM.has_value());
            EXPECT_NEAR(*d.distanceM, 2.6F, 0.15F);
        } else {
            EXPECT_FALSE(d.distanceM.has_value());
        }
    }
}

TEST(LatticeDetector, FlagsBoxOnTheLeft)
{
    Rig rig = calibratedRig(320, true);
    const Detection d = detectScene(rig, test::withBox(test::flatGround(), 2.4, 2.7, 0.25, 0.6, 0.12));
    EXPECT_TRUE(d.obstacle);
    EXPECT_EQ(d.kind, ObstacleKind::Positive);
    EXPECT_EQ(d.side, "left");
}

TEST(LatticeDetector, FlagsTrenchAsNegative)
{
    for (bool metric : {false, true}) {
        Rig rig = calibratedRig(320, metric);
        const Detection d = detectScene(rig, test::withTrench(test::flatGround(), 2.5, 2.8, 0.2));
        EXPECT_TRUE(d.obstacle) << "metric " << metric;
        EXPECT_EQ(d.kind, ObstacleKind::Negative) << "metric " << metric;
        EXPECT_FALSE(metric != d.distanceM.has_value()) << "metric " << metric;
    }
}

TEST(LatticeDetector, TrenchDistanceIsItsNearEdge)
{
    // The obstacle distance of a trench is its near edge (where the rover
    // would drop in), not the far wall the dots beyond the edge land on.
    Rig rig = calibratedRig(320, true);
    for (const double edge : {2.3, 2.5, 2.65}) {
        for (const double depth : {0.1, 0.3}) {
            const Detection d = detectScene(rig, test::withTrench(test::flatGround(), edge, edge + 0.3, depth));
            EXPECT_TRUE(d.obstacle) << edge << " " << depth;
            if (edge + 0.3 < 2.9) {
                // (Dots piled up on a far wall at the pattern's far end read as a
                // face: kind positive, docs/lattice.md.)
                EXPECT_EQ(d.kind, ObstacleKind::Negative) << edge << " " << depth;
            }
            ASSERT_TRUE(d.distanceM.has_value()) << edge << " " << depth;
            EXPECT_NEAR(*d.distanceM, edge, 0.15) << edge << " " << depth;
        }
    }
}

// Far-row dots whose own spots are gone from a frame (too faint there),
// with spot-like light two rows beyond the pattern's far end and 3 px beside
// their column lines (a copy of a real spot: a lit stone, a tile edge). The
// matching takes that light for the dots, which then read far below ground
// side by side in a row: the far-row false alarms of other mountings
// (docs/lattice.md, "Other mountings: far-row false alarms"). A spot a
// surface displaces stays on its epipolar line, so such matches are no
// evidence; with lattice.beside_line off they alarm as a hole, and so does
// the same light on the lines (beams landing on a floor 25 cm down).
TEST(LatticeDetector, MatchesBesideTheLineBeyondTheFarRowAreNoEvidence)
{
    struct Case {
        bool besideLine;
        float besidePx;
    };
    // The same light on the lines (spots on a floor 25 cm below) is a hole either way.
    for (const Case k : {Case{true, 2.0F}, Case{false, 2.0F}, Case{true, 0.0F}}) {
        const bool besideLine = k.besideLine;
        Rig rig = calibratedRig(320, true);
        ASSERT_TRUE(rig.detector->setParams({{"lattice.beside_line", besideLine}}).empty());
        const cv::Mat clear = test::renderScene(rig.rig, test::flatGround(), RenderOptions{.seed = 11});
        const Detection before = rig.detector->detect(clear);
        ASSERT_EQ(before.dots.reference.size(), 400U);
        EXPECT_FALSE(before.obstacle);
        const cv::Mat dark =
            test::renderScene(rig.rig, test::flatGround(), RenderOptions{.seed = 11, .dimFromRow = 19, .dimGain = 0.0});
        cv::Mat frame = clear.clone();
        const auto at = [&](int r, int c) {
            const auto i = static_cast<size_t>(r * 20 + c);
            return before.dots.reference[i] + before.pose.shift;
        };
        const auto patch = [](cv::Point2f p, int half) {
            return cv::Rect(cvRound(p.x) - half, cvRound(p.y) - half, 2 * half + 1, 2 * half + 1);
        };
        // Where beam (19, c) lands on a floor `depth` below the ground: on its epipolar line.
        const auto below = [&](int c, double depth) {
            const cv::Vec3d& dir = rig.rig.beamDirections[static_cast<size_t>(19 * 20 + c)];
            const cv::Vec3d point = rig.rig.laserOrigin + dir * ((-depth - rig.rig.laserOrigin[2]) / dir[2]);
            cv::Point2d pixel;
            EXPECT_TRUE(projectToImage(rig.rig, point, pixel));
            return cv::Point2f(pixel);
        };
        for (const int c : {5, 6, 7}) {
            const cv::Point2f far = at(19, c);
            dark(patch(far, 2)).copyTo(frame(patch(far, 2)));
            const cv::Point2f line = below(c, 0.25) - below(c, 0.0);
            const cv::Point2f beside = cv::Point2f(-line.y, line.x) * (k.besidePx / std::hypot(line.x, line.y));
            const cv::Point2f stray = far + line + beside;
            const cv::Point offset(cvRound(stray.x - far.x), cvRound(stray.y - far.y));
            clear(patch(far, 1)).copyTo(frame(patch(far, 1) + offset));
        }
        const Detection d = rig.detector->detect(frame);
        if (besideLine && k.besidePx > 0.0F) {
            EXPECT_FALSE(d.obstacle);
            for (const int c : {5, 6, 7}) {
                EXPECT_NE(d.dots.state[static_cast<size_t>(19 * 20 + c)], DotState::Found) << c;
            }
        } else {
            EXPECT_TRUE(d.obstacle) << besideLine << " " << k.besidePx;
            EXPECT_EQ(d.kind, ObstacleKind::Negative) << besideLine << " " << k.besidePx;
        }
    }
}

TEST(LatticeDetector, FlagsPrecipiceAsNegative)
{
    for (bool metric : {false, true}) {
        Rig rig = calibratedRig(320, metric);
        const Detection d = detectScene(rig, test::withPrecipice(test::flatGround(), 2.6));
        EXPECT_TRUE(d.obstacle) << "metric " << metric;
        EXPECT_EQ(d.kind, ObstacleKind::Negative) << "metric " << metric;
        if (metric) {
            ASSERT_TRUE(d.distanceM.has_value());
            EXPECT_NEAR(*d.distanceM, 2.6F, 0.15F);
        }
    }
}

TEST(LatticeDetector, QuietOnRoughClearTerrainAndGentleSlope)
{
    Rig rig = calibratedRig(320, true);
    for (unsigned seed = 1; seed <= 4; ++seed) {
        const Detection d = detectScene(rig, test::withRoughness(test::flatGround(), 0.02, seed),
                                        RenderOptions{.seed = 40U + seed});
        EXPECT_FALSE(d.obstacle) << "seed " << seed;
    }
    EXPECT_FALSE(detectScene(rig, test::withSlope(test::flatGround(), 0.04, 0.02)).obstacle);
}

TEST(LatticeDetector, RemovesKnownVibrationShifts)
{
    Rig rig = calibratedRig(320, true);
    const cv::Point2f zero = detectScene(rig, test::flatGround()).pose.shift;
    for (const cv::Point2f shift : {cv::Point2f(3.0F, 0.0F), cv::Point2f(-2.0F, 2.5F), cv::Point2f(1.2F, -3.3F)}) {
        const Detection d = detectScene(rig, test::flatGround(), RenderOptions{.shift = shift, .seed = 9});
        EXPECT_FALSE(d.obstacle) << shift;
        EXPECT_NEAR(d.pose.shift.x - zero.x, shift.x, 0.2F) << shift;
        EXPECT_NEAR(d.pose.shift.y - zero.y, shift.y, 0.2F) << shift;
    }
    // A shaken frame with an obstacle is still an obstacle.
    const Detection d = detectScene(rig, test::withBox(test::flatGround(), 2.6, 2.9, -0.15, 0.15, 0.15),
                                    RenderOptions{.shift = cv::Point2f(2.0F, -2.0F)});
    EXPECT_TRUE(d.obstacle);
}

// RMS height of the found dots (metres above the fitted plane).
double flatHeightRms(const Detection& d)
{
    double sum = 0.0;
    int count = 0;
    for (size_t i = 0; i < d.dots.height.size(); ++i) {
        if (d.dots.state[i] == DotState::Found) {
            sum += static_cast<double>(d.dots.height[i]) * d.dots.height[i];
            ++count;
        }
    }
    return count > 0 ? std::sqrt(sum / count) : 1e9;
}

TEST(LatticeDetector, RemovesPitchRollAndBounceOfTheRig)
{
    // The whole rig shaken as on rough ground: besides moving the pattern,
    // pitch and bounce change the row spacing (far rows move more than near
    // ones) and roll tilts the rows. Flat ground must still read flat.
    Rig rig = calibratedRig(320, true);
    struct Shake {
        double pitchDeg;
        double rollDeg;
        double bounceM;
    };
    for (const Shake s : {Shake{1.5, 0.0, 0.0}, Shake{-1.5, 0.0, 0.0}, Shake{1.0, 1.0, 0.0}, Shake{-0.8, -1.2, 0.03},
                          Shake{0.0, 0.0, -0.05}}) {
        const RigCalibration shaken = test::shakeRig(rig.rig, s.pitchDeg * M_PI / 180.0, s.rollDeg * M_PI / 180.0, s.bounceM);
        const Detection d = rig.detector->detect(test::renderScene(shaken, test::flatGround(), RenderOptions{.seed = 11}));
        const std::string what = "pitch " + std::to_string(s.pitchDeg) + " roll " + std::to_string(s.rollDeg) +
                                 " bounce " + std::to_string(s.bounceM);
        EXPECT_FALSE(d.obstacle) << what;
        EXPECT_GE(std::count(d.dots.state.begin(), d.dots.state.end(), DotState::Found), 380) << what;
        EXPECT_LE(flatHeightRms(d), 0.02) << what;
    }
    // A shaken frame with an obstacle is still an obstacle.
    const RigCalibration shaken = test::shakeRig(rig.rig, 1.2 * M_PI / 180.0, -0.8 * M_PI / 180.0, 0.0);
    const Detection d = rig.detector->detect(
        test::renderScene(shaken, test::withBox(test::flatGround(), 2.6, 2.9, -0.15, 0.15, 0.15), RenderOptions{}));
    EXPECT_TRUE(d.obstacle);
    EXPECT_EQ(d.kind, ObstacleKind::Positive);
}

TEST(LatticeDetector, CalibratedFlatHeightsAreAccurate)
{
    Rig rig = calibratedRig(320, true);
    double sum = 0.0;
    int count = 0;
    for (unsigned seed = 1; seed <= 3; ++seed) {
        const Detection d = detectScene(rig, test::flatGround(), RenderOptions{.seed = 60U + seed});
        ASSERT_TRUE(d.dots.metric);
        for (size_t i = 0; i < d.dots.height.size(); ++i) {
            if (d.dots.state[i] == DotState::Found) {
                sum += static_cast<double>(d.dots.height[i]) * d.dots.height[i];
                ++count;
            }
        }
    }
    ASSERT_GT(count, 1000);
    EXPECT_LE(std::sqrt(sum / count), 0.02);
}

// The beams' flat-ground image positions of test::makeRig (row-major).
std::vector<cv::Point2f> flatBeamPixels(const RigCalibration& rig)
{
    std::vector<cv::Point2f> out;
    for (int r = 0; r < rig.rows; ++r) {
        for (int c = 0; c < rig.cols; ++c) {
            cv::Point2d px;
            EXPECT_TRUE(projectToImage(rig, cv::Vec3d(2.0 + r / 19.0, 0.5 - c / 19.0, 0.0), px));
            out.emplace_back(static_cast<float>(px.x), static_cast<float>(px.y));
        }
    }
    return out;
}

// A ground showing laser-coloured glints between rows 8-15 in every frame
// (calibration frames included), at `gain` of a spot, about one beam in
// three.
std::vector<std::pair<cv::Point2f, double>> glints(const RigCalibration& rig, unsigned seed, double gain)
{
    const std::vector<cv::Point2f> beams = flatBeamPixels(rig);
    cv::RNG rng(seed);
    std::vector<std::pair<cv::Point2f, double>> out;
    for (int r = 8; r < 15; ++r) {
        for (int c = 0; c < rig.cols; ++c) {
            const cv::Point2f a = beams[static_cast<size_t>(r * rig.cols + c)];
            const cv::Point2f b = beams[static_cast<size_t>((r + 1) * rig.cols + c)];
            if (rng.uniform(0.0, 1.0) < 0.35) {
                out.emplace_back(a + (b - a) * static_cast<float>(rng.uniform(0.4, 0.6)), gain);
            }
        }
    }
    return out;
}

Rig calibratedOnGlints(float weakMatchRate)
{
    Rig out{test::makeRig(640, 480), createDetector("lattice").value()};
    EXPECT_TRUE(out.detector->setParams({{"lattice.weak_match_rate", static_cast<double>(weakMatchRate)}}).empty());
    EXPECT_TRUE(out.detector->setRigCalibration(out.rig).isOk());
    std::vector<cv::Mat> frames;
    for (int i = 0; i < 8; ++i) {
        RenderOptions o{.spotSigmaPx = 0.5};
        o.seed = 100U + static_cast<unsigned>(i);
        o.shift = cv::Point2f(0.6F * std::sin(1.3F * static_cast<float>(i)), 0.6F * std::cos(0.7F * static_cast<float>(i)));
        o.strays = glints(out.rig, 500U + static_cast<unsigned>(i), 0.7);
        frames.push_back(test::renderScene(out.rig, test::flatGround(), o));
    }
    const Status status = out.detector->calibrate(frames);
    EXPECT_TRUE(status.isOk()) << status.message();
    return out;
}

TEST(LatticeDetector, AMatchNoClearerThanTheGroundsGlintsCarriesNoHeight)
{
    // A far dot's spot is gone (absorbed by a dark patch); a fainter glint
    // of the ground lies a third of a row gap beyond its place, where the
    // dot's match takes it. The calibration frames showed such glints near
    // the far rows, so the match is kept (the neighbours keep their spots)
    // but its height is no measurement.
    const int hidden = 11 * 20 + 10;
    for (const float rate : {0.01F, 0.0F}) {
        Rig rig = calibratedOnGlints(rate);
        const std::vector<cv::Point2f> beams = flatBeamPixels(rig.rig);
        const cv::Point2f own = beams[static_cast<size_t>(hidden)];
        const cv::Point2f next = beams[static_cast<size_t>(hidden + 20)];
        RenderOptions o{.spotSigmaPx = 0.5, .seed = 77};
        o.hiddenBeams = {hidden};
        o.strays = {{own + (next - own) * 0.3F, 0.45}};
        const Detection d = detectScene(rig, test::flatGround(), o);
        ASSERT_TRUE(d.ready);
        ASSERT_EQ(d.dots.state.size(), 400U);
        EXPECT_FALSE(d.obstacle);
        int weak = 0;
        int found = 0;
        for (const DotState s : d.dots.state) {
            weak += s == DotState::Weak ? 1 : 0;
            found += s == DotState::Found ? 1 : 0;
        }
        if (rate > 0.0F) {
            EXPECT_EQ(d.dots.state[static_cast<size_t>(hidden)], DotState::Weak);
            // Dots on their own spots keep their heights.
            EXPECT_LE(weak, 4);
            EXPECT_GE(found, 390);
            EXPECT_EQ(d.dots.state[static_cast<size_t>(hidden - 1)], DotState::Found);
            EXPECT_EQ(d.dots.state[static_cast<size_t>(hidden + 1)], DotState::Found);
            // The same glint at the same place in the next frame stays with
            // the pattern as a spot does (texture moves with the ground):
            // with lattice.weak_match_persistence it is taken for one.
            const Detection again = detectScene(rig, test::flatGround(), o);
            EXPECT_EQ(again.dots.state[static_cast<size_t>(hidden)], DotState::Found);
            EXPECT_TRUE(rig.detector->setParams({{"lattice.weak_match_persistence", false}}).empty());
            const Detection third = detectScene(rig, test::flatGround(), o);
            EXPECT_EQ(third.dots.state[static_cast<size_t>(hidden)], DotState::Weak);
        } else {
            // Off: every match is a measurement, the glint's included.
            EXPECT_EQ(weak, 0);
            EXPECT_EQ(d.dots.state[static_cast<size_t>(hidden)], DotState::Found);
        }
    }
}

TEST(LatticeDetector, TheFirstFrameAfterCalibrationIsJudgedAgainstTheReference)
{
    // The first live frame's far spots (rows 8 and beyond) are half as
    // bright as on the calibration frames, fainter than the ground's glints
    // there, but on their own places. The first frame has no previous frame
    // to persist against; the calibration frames saw each spot at its
    // reference, so a dot matched there carries its height. Off
    // (lattice.weak_first_from_reference false), nearly every far dot of the
    // first frame is weak; the next frame vouches for them either way. A
    // new calibration starts again from the reference.
    const auto countStates = [](const Detection& d, DotState state) {
        int n = 0;
        for (size_t i = 8 * 20; i < d.dots.state.size(); ++i) {
            n += d.dots.state[i] == state ? 1 : 0;
        }
        return n;
    };
    for (const bool fromReference : {true, false}) {
        Rig rig = calibratedOnGlints(0.01F);
        EXPECT_TRUE(rig.detector->setParams({{"lattice.weak_first_from_reference", fromReference}})
                        .empty());
        RenderOptions o{.spotSigmaPx = 0.5, .seed = 79, .dimFromRow = 8, .dimGain = 0.5};
        for (int run = 0; run < 2; ++run) {
            const Detection first = detectScene(rig, test::flatGround(), o);
            ASSERT_TRUE(first.ready);
            ASSERT_EQ(first.dots.state.size(), 400U);
            EXPECT_FALSE(first.obstacle);
            const int weakFirst = countStates(first, DotState::Weak);
            if (fromReference) {
                EXPECT_LE(weakFirst, 5) << "run " << run;
                EXPECT_GE(countStates(first, DotState::Found), 200) << "run " << run;
            } else {
                EXPECT_GE(weakFirst, 100) << "run " << run;
            }
            const Detection next = detectScene(rig, test::flatGround(), o);
            EXPECT_LE(countStates(next, DotState::Weak), 5) << "run " << run;
            EXPECT_FALSE(next.obstacle);
            // Calibrated again: the previous frame is forgotten.
            std::vector<cv::Mat> frames;
            for (int i = 0; i < 8; ++i) {
                RenderOptions c{.spotSigmaPx = 0.5};
                c.seed = 200U + static_cast<unsigned>(i);
                c.shift = cv::Point2f(0.6F * std::cos(1.1F * static_cast<float>(i)),
                                      0.6F * std::sin(0.9F * static_cast<float>(i)));
                c.strays = glints(rig.rig, 600U + static_cast<unsigned>(i), 0.7);
                frames.push_back(test::renderScene(rig.rig, test::flatGround(), c));
            }
            ASSERT_TRUE(rig.detector->calibrate(frames).isOk());
        }
    }
}

// Rows 10-12, columns 8..lastCol lose their spots; half a row gap nearer
// than each lies a glint, faint (0.45) except in brightCol (as bright as a
// spot; -1 = none).
RenderOptions glintBlock(const Rig& rig, int lastCol, int brightCol)
{
    const std::vector<cv::Point2f> beams = flatBeamPixels(rig.rig);
    RenderOptions o{.spotSigmaPx = 0.5, .seed = 78};
    for (int r = 10; r <= 12; ++r) {
        for (int c = 8; c <= lastCol; ++c) {
            const int b = r * 20 + c;
            o.hiddenBeams.push_back(b);
            const cv::Point2f own = beams[static_cast<size_t>(b)];
            const cv::Point2f nearer = beams[static_cast<size_t>(b - 20)];
            o.strays.emplace_back(own + (nearer - own) * 0.5F, c == brightCol ? 1.0 : 0.45);
        }
    }
    return o;
}

TEST(LatticeDetector, WeakMatchesAreNoEvidenceWhenSet)
{
    // Nine neighbouring far dots lose their spots; half a row gap nearer
    // than each lies a faint glint, where the matches take them: read as
    // heights the block is raised ground. The glints are no clearer than
    // the ground's (the calibration frames showed as strong ones there), so
    // with lattice.weak_no_evidence the rules leave them out.
    for (const bool noEvidence : {false, true}) {
        Rig rig = calibratedOnGlints(0.01F);
        // Thresholds this scene's 3.5 cm reach (flat dots read 2 mm).
        EXPECT_TRUE(rig.detector
                        ->setParams({{"lattice.weak_no_evidence", noEvidence},
                                     {"lattice.height_threshold", 0.02},
                                     {"lattice.step_threshold", 0.02},
                                     {"lattice.range_threshold", 0.03}})
                        .empty());
        const RenderOptions o = glintBlock(rig, 10, -1);
        const Detection d = detectScene(rig, test::flatGround(), o);
        ASSERT_TRUE(d.ready);
        // Off, the rules judge the weak matches as found dots, exactly as
        // without weak matches: the block alarms.
        EXPECT_EQ(d.obstacle, !noEvidence) << d.rule;
        int weak = 0;
        for (int r = 10; r <= 12; ++r) {
            for (int c = 8; c <= 10; ++c) {
                weak += d.dots.state[static_cast<size_t>(r * 20 + c)] == DotState::Weak ? 1 : 0;
            }
        }
        EXPECT_GE(weak, 7);
    }
}

TEST(LatticeDetector, WeakMatchesBesideAFoundDeviationAreEvidenceWhenSet)
{
    // The block of the test above, widened by a column whose glints are as
    // bright as a spot: those three matches are found dots, raised like the
    // block, but one column alone is no relief. With
    // lattice.weak_no_evidence the weak block is left out and nothing
    // alarms; with lattice.weak_support the weak dots beside the bright
    // column read the same side of the ground and are evidence again.
    for (const double support : {0.0, 0.5}) {
        Rig rig = calibratedOnGlints(0.01F);
        EXPECT_TRUE(rig.detector
                        ->setParams({{"lattice.weak_no_evidence", true},
                                     {"lattice.weak_support", support},
                                     {"lattice.height_threshold", 0.02},
                                     {"lattice.step_threshold", 0.02},
                                     {"lattice.range_threshold", 0.03}})
                        .empty());
        const RenderOptions o = glintBlock(rig, 11, 11);
        const Detection d = detectScene(rig, test::flatGround(), o);
        ASSERT_TRUE(d.ready);
        int weak = 0;
        int brightFound = 0;
        for (int r = 10; r <= 12; ++r) {
            for (int c = 8; c <= 10; ++c) {
                weak += d.dots.state[static_cast<size_t>(r * 20 + c)] == DotState::Weak ? 1 : 0;
            }
            brightFound += d.dots.state[static_cast<size_t>(r * 20 + 11)] == DotState::Found ? 1 : 0;
        }
        EXPECT_GE(weak, 7);
        EXPECT_EQ(brightFound, 3);
        EXPECT_EQ(d.obstacle, support > 0.0) << d.rule;
    }
}

TEST(LatticeDetector, WeakMatchSettingsAreValidated)
{
    auto detector = createDetector("lattice").value();
    EXPECT_DOUBLE_EQ(asDouble(detector->params().at("lattice.weak_match_rate")), 0.01);
    EXPECT_EQ(detector->setParams({{"lattice.weak_match_rate", -0.01}}).size(), 1U);
    EXPECT_EQ(detector->setParams({{"lattice.weak_match_rate", 0.6}}).size(), 1U);
    EXPECT_EQ(detector->setParams({{"lattice.weak_match_rate", std::string("high")}}).size(), 1U);
    EXPECT_TRUE(detector->setParams({{"lattice.weak_match_rate", 0.0}}).empty());
    EXPECT_DOUBLE_EQ(asDouble(detector->params().at("lattice.weak_match_rate")), 0.0);
    EXPECT_TRUE(asBool(detector->params().at("lattice.weak_match_persistence")));
    EXPECT_TRUE(asBool(detector->params().at("lattice.weak_first_from_reference")));
    EXPECT_EQ(detector->setParams({{"lattice.weak_first_from_reference", 2.0}}).size(), 1U);
    EXPECT_TRUE(asBool(detector->params().at("lattice.weak_no_evidence")));
    EXPECT_EQ(detector->setParams({{"lattice.weak_match_persistence", std::string("often")}}).size(), 1U);
    EXPECT_EQ(detector->setParams({{"lattice.weak_no_evidence", std::string("yes")}}).size(), 1U);
    EXPECT_DOUBLE_EQ(asDouble(detector->params().at("lattice.weak_support")), 1.0);
    EXPECT_EQ(detector->setParams({{"lattice.weak_support", -0.1}}).size(), 1U);
    EXPECT_EQ(detector->setParams({{"lattice.weak_support", 2.5}}).size(), 1U);
}

TEST(LatticeDetector, CalibratedBoxHeightMatchesTruth)
{
    Rig rig = calibratedRig(320, true);
    // Extended relief needs the matcher to follow displaced runs (off by
    // default: on textured ground it slips onto stray peaks more often).
    ASSERT_TRUE(rig.detector->setParams({{"lattice.follow_runs", true}}).empty());
    std::vector<double> truth;
    const cv::Mat frame = test::renderScene(rig.rig, test::withBox(test::flatGround(), 2.3, 3.2, -0.3, 0.3, 0.05),
                                            RenderOptions{}, &truth);
    const Detection d = rig.detector->detect(frame);
    int compared = 0;
    int accurate = 0;
    // Interior dots of a low (5 cm) box top; the dots on its near edge may be
    // matched to their ground neighbour (an open problem, docs/lattice.md).
    // Heights are above the fitted ground plane, which the box top does not move.
    auto onBox = [&](size_t i, int dr, int dc) {
        const int r = static_cast<int>(i) / 20 + dr;
        const int c = static_cast<int>(i) % 20 + dc;
        return r >= 0 && r < 20 && c >= 0 && c < 20 && std::isfinite(truth[static_cast<size_t>(r * 20 + c)]) &&
               truth[static_cast<size_t>(r * 20 + c)] > 0.04;
    };
    for (size_t i = 0; i < truth.size(); ++i) {
        if (onBox(i, 0, 0) && onBox(i, -1, 0) && onBox(i, 1, 0) && d.dots.state[i] == DotState::Found) {
            accurate += std::abs(d.dots.height[i] - truth[i]) <= 0.02 ? 1 : 0;
            ++compared;
        }
    }
    EXPECT_GT(compared, 20);
    EXPECT_GE(accurate, compared * 9 / 10) << accurate << " of " << compared;
}

TEST(LatticeDetector, SpotsStackedOnAFaceAreCountedOntoTheirBeams)
{
    // The beams striking a vertical face land at its range: their spots
    // stack along the column closer than the ground rows (camera above the
    // laser), and a dot-by-dot match takes a farther beam's spot for each
    // dot, so the face reads as ground up to where the borrowed spots run
    // out and the distance comes from its top. Counted in order onto their
    // beams, the face's dots read their heights and the distance its range.
    for (const bool faces : {true, false}) {
        Rig rig = calibratedRig(640, true);
        ASSERT_TRUE(rig.detector->setParams({{"lattice.face_match", faces}}).empty());
        std::vector<double> truth;
        const cv::Mat frame = test::renderScene(
            rig.rig, test::withBox(test::flatGround(), 2.2, 3.5, -0.2, 0.2, 0.6), RenderOptions{.seed = 11}, &truth);
        const Detection d = rig.detector->detect(frame);
        int onFace = 0;
        int right = 0;
        for (size_t i = 0; i < truth.size(); ++i) {
            if (std::isfinite(truth[i]) && truth[i] > 0.08) {
                ++onFace;
                right += d.dots.state[i] == DotState::Found && std::abs(d.dots.height[i] - truth[i]) <= 0.03 ? 1 : 0;
            }
        }
        ASSERT_GT(onFace, 40);
        ASSERT_TRUE(d.obstacle) << "faces " << faces;
        ASSERT_TRUE(d.distanceM.has_value());
        std::printf("faces %d: %d of %d face dots within 3 cm, distance %.3f m\n", faces ? 1 : 0, right, onFace,
                    static_cast<double>(*d.distanceM));
        if (faces) {
            // 65 of 104 (31 matched dot by dot); the rest are the face's
            // edge columns and its top rows, whose spots merge.
            EXPECT_GE(right, onFace / 2) << right << " of " << onFace;
            EXPECT_NEAR(*d.distanceM, 2.2, 0.05);
        }
    }
}

TEST(LatticeDetector, ReferenceLatticeIsSmoothUnderWeakJpegSpots)
{
    // Weak spots under JPEG blocking: in some calibration frames dots lock
    // onto a block edge or the neighbouring row. The reference lattice must
    // still be where the beams land on flat ground (up to the common pose).
    for (const RenderOptions& weak : {RenderOptions{.spotGain = 0.5, .jpegQuality = 60, .noiseSigma = 4.0},
                                     RenderOptions{.spotGain = 0.7, .jpegQuality = 50, .noiseSigma = 3.0}}) {
        Rig rig = calibratedRig(320, true, weak);
        const Detection d = detectScene(rig, test::flatGround(), weak);
        ASSERT_EQ(d.dots.reference.size(), rig.rig.beamDirections.size());
        std::vector<cv::Point2f> offset;
        for (size_t b = 0; b < rig.rig.beamDirections.size(); ++b) {
            const cv::Vec3d& dir = rig.rig.beamDirections[b];
            const cv::Vec3d ground = rig.rig.laserOrigin + dir * (-rig.rig.laserOrigin[2] / dir[2]);
            cv::Point2d q;
            ASSERT_TRUE(projectToImage(rig.rig, ground, q));
            offset.push_back(d.dots.reference[b] - cv::Point2f(static_cast<float>(q.x), static_cast<float>(q.y)));
        }
        std::vector<float> xs;
        std::vector<float> ys;
        for (const auto& o : offset) {
            xs.push_back(o.x);
            ys.push_back(o.y);
        }
        std::nth_element(xs.begin(), xs.begin() + static_cast<long>(xs.size() / 2), xs.end());
        std::nth_element(ys.begin(), ys.begin() + static_cast<long>(ys.size() / 2), ys.end());
        const cv::Point2f pose(xs[xs.size() / 2], ys[ys.size() / 2]);
        int off = 0;
        for (const auto& o : offset) {
            off += std::hypot(o.x - pose.x, o.y - pose.y) > 1.0F ? 1 : 0;
        }
        EXPECT_LE(off, 10) << "gain " << weak.spotGain << " jpeg " << weak.jpegQuality;
    }
}

// Sensitivity against quietness under weak spots with JPEG blocking
// (docs/lattice.md, known problems): a 15 cm box 0.3 m deep at 2.2, 2.4 and
// 2.6 m in five frames each, and 20 clear frames of the same scenes. The
// flickering far dots have a high calibration noise, so the far box is not
// found in every frame. Measured: 3+3 of 10 frames at 2.2 m, 0+1 at 2.4 m,
// 1+0 at 2.6 m (8 of 30), one alarm in the 20 clear frames; the floors sit
// at or just below, so a change that trades sensitivity for quietness fails
// here instead of passing silently. Traded so far (docs/lattice.md, "False
// alarms: the frame's own noise, columns displaced together"): 18 -> 15 of
// 30 when findings were weighed against the frame's own outlier rate (the
// box frames show 4-9 dots beyond their threshold scattered over the weak
// far rows, so two-dot findings there are what chance gives), 15 -> 11
// when a finding needed two neighbouring columns displaced the same way
// (the box's weak edges were partly columns displaced opposite ways),
// 11 -> 10 when the two sides of the plane of a finding were judged apart,
// 10 -> 8 (2.4 m: 2+1 -> 0+1) when dots matched beside their epipolar line
// became no evidence and counted among the frame's outliers (its weak far
// rows hold many such mismatches, so the box's findings need more dots).
TEST(LatticeDetector, WeakSpotSensitivityAndQuietness)
{
    struct Floor {
        double near;
        int found;
    };
    int clearAlarms = 0;
    int boxFound = 0;
    for (const RenderOptions& weak : {RenderOptions{.spotGain = 0.5, .jpegQuality = 60, .noiseSigma = 4.0},
                                     RenderOptions{.spotGain = 0.7, .jpegQuality = 50, .noiseSigma = 3.0}}) {
        Rig rig = calibratedRig(320, true, weak);
        for (unsigned k = 0; k < 10; ++k) {
            RenderOptions o = weak;
            o.seed = 300U + k;
            clearAlarms += detectScene(rig, test::flatGround(), o).obstacle ? 1 : 0;
        }
        for (const Floor floor : {Floor{2.2, 3}, Floor{2.4, 0}, Floor{2.6, 0}}) {
            int found = 0;
            for (unsigned k = 0; k < 5; ++k) {
                RenderOptions o = weak;
                o.seed = 400U + k;
                const auto box = test::withBox(test::flatGround(), floor.near, floor.near + 0.3, -0.15, 0.15, 0.15);
                found += detectScene(rig, box, o).obstacle ? 1 : 0;
            }
            std::printf("gain %.1f jpeg %d: box at %.1f m found in %d of 5 frames\n", weak.spotGain, weak.jpegQuality,
                        floor.near, found);
            EXPECT_GE(found, floor.found) << "gain " << weak.spotGain << " at " << floor.near << " m";
            boxFound += found;
        }
    }
    std::printf("box found in %d of 30 frames, %d alarms in 20 clear frames\n", boxFound, clearAlarms);
    EXPECT_GE(boxFound, 8);
    EXPECT_LE(clearAlarms, 2);
}

TEST(LatticeDetector, DimFarRowsAreGrownFromTheRig)
{
    // The far four rows are too dim for the frame-wide spot search that
    // indexes the lattice, but bright enough to match against their own
    // calibration peak. Without a rig the model stops at the rows it
    // indexed; with one it is grown to the rig's pattern and the dim rows
    // are measured too.
    const RenderOptions dim{.dimFromRow = 16, .dimGain = 0.14};
    Rig uncalibrated = calibratedRig(320, false, dim);
    EXPECT_LT(detectScene(uncalibrated, test::flatGround(), dim).dots.rows, 20);
    Rig rig = calibratedRig(320, true, dim);
    for (unsigned seed = 1; seed <= 3; ++seed) {
        RenderOptions o = dim;
        o.seed = 20U + seed;
        const Detection d = detectScene(rig, test::flatGround(), o);
        ASSERT_EQ(d.dots.rows, 20);
        EXPECT_FALSE(d.obstacle) << "seed " << seed;
        // Matched: found, or weak (matched, its height not vouched for:
        // the dim spots are no stronger than the texture's peaks).
        int farFound = 0;
        for (size_t i = 16 * 20; i < d.dots.state.size(); ++i) {
            farFound += d.dots.state[i] == DotState::Found || d.dots.state[i] == DotState::Weak ? 1 : 0;
        }
        EXPECT_GE(farFound, 40) << "seed " << seed;
    }
}

TEST(LatticeDetector, WorksAt640x480)
{
    Rig rig = calibratedRig(640, true);
    EXPECT_FALSE(detectScene(rig, test::flatGround()).obstacle);
    const Detection d = detectScene(rig, test::withBox(test::flatGround(), 2.6, 2.9, -0.15, 0.15, 0.15));
    EXPECT_TRUE(d.obstacle);
    EXPECT_EQ(d.kind, ObstacleKind::Positive);
}

TEST(LatticeDetector, ToleratesJpegAndLowColourLevel)
{
    for (const RenderOptions& harsh : {RenderOptions{.jpegQuality = 70}, RenderOptions{.colourLevel = 10}}) {
        Rig rig = calibratedRig(320, true, harsh);
        RenderOptions o = harsh;
        o.seed = 77;
        EXPECT_FALSE(detectScene(rig, test::flatGround(), o).obstacle) << harsh.jpegQuality << " " << harsh.colourLevel;
        EXPECT_TRUE(detectScene(rig, test::withBox(test::flatGround(), 2.6, 2.9, -0.15, 0.15, 0.15), o).obstacle)
            << harsh.jpegQuality << " " << harsh.colourLevel;
    }
}

TEST(LatticeDetector, ParamsAreValidatedAndApplied)
{
    auto detector = createDetector("lattice").value();
    const auto descriptors = detector->describeParams();
    ASSERT_FALSE(descriptors.empty());
    EXPECT_TRUE(std::any_of(descriptors.begin(), descriptors.end(),
                            [](const ParamDescriptor& d) { return d.name == "lattice.step_threshold" && d.group == "Lattice"; }));
    EXPECT_TRUE(std::any_of(descriptors.begin(), descriptors.end(),
                            [](const ParamDescriptor& d) { return d.group == "Vibration"; }));
    const auto errors = detector->setParams({{"lattice.step_threshold", 5.0}, {"vibration.method", std::string("meanshift")}});
    ASSERT_EQ(errors.size(), 1U);
    EXPECT_EQ(errors[0].name, "lattice.step_threshold");
    EXPECT_TRUE(detector->setParams({{"lattice.step_threshold", 0.1}, {"vibration.method", std::string("phase")}}).empty());
    EXPECT_DOUBLE_EQ(asDouble(detector->params().at("lattice.step_threshold")), 0.1);
    EXPECT_FALSE(detector->setParams({{"no.such", 1.0}}).empty());
}

TEST(LatticeDetector, EveryVibrationMethodStaysQuietAndDetects)
{
    for (const char* method : {"meanshift", "phase", "previous", "none"}) {
        Rig rig = calibratedRig(320, true);
        ASSERT_TRUE(rig.detector->setParams({{"vibration.method", std::string(method)}}).empty());
        EXPECT_FALSE(detectScene(rig, test::flatGround(), RenderOptions{.shift = cv::Point2f(1.5F, 1.0F)}).obstacle) << method;
        EXPECT_TRUE(detectScene(rig, test::withBox(test::flatGround(), 2.6, 2.9, -0.15, 0.15, 0.15)).obstacle) << method;
    }
}

TEST(LatticeDetector, RejectsMismatchedRig)
{
    auto detector = createDetector("lattice").value();
    RigCalibration rig = test::makeRig(320, 240);
    rig.beamDirections.pop_back();
    EXPECT_FALSE(detector->setRigCalibration(rig).isOk());
}

TEST(LatticeDetector, SegmentedImageShowsTheDots)
{
    Rig rig = calibratedRig(320, false);
    const Detection d = detectScene(rig, test::flatGround());
    const cv::Mat seg = rig.detector->lastSegmented();
    ASSERT_EQ(seg.size(), cv::Size(320, 240));
    const cv::Point p(cvRound(d.dots.measured[5 * 20 + 5].x), cvRound(d.dots.measured[5 * 20 + 5].y));
    EXPECT_GT(seg.at<std::uint8_t>(p), 100);
    EXPECT_EQ(seg.at<std::uint8_t>(5, 5), 0);
}

// A reduced view is scored on block-averaged colour at the reduced size; the
// score being affine in the colour, it must match scoring at full size and
// then reducing, up to the clipping of negative scores and rounding.
TEST(LatticeDetector, SegmentedImageReducedOnRequest)
{
    for (const int width : {320, 640}) {
        Rig rig = calibratedRig(width, false);
        const Detection d = detectScene(rig, test::withBox(test::flatGround(), 2.6, 2.9, -0.15, 0.15, 0.15));
        const cv::Mat full = rig.detector->lastSegmented(0);
        ASSERT_EQ(full.size(), cv::Size(width, width * 3 / 4));
        EXPECT_EQ(cv::norm(full, rig.detector->lastSegmented(), cv::NORM_INF), 0.0);
        EXPECT_EQ(cv::norm(full, rig.detector->lastSegmented(width), cv::NORM_INF), 0.0);
        for (const int maxWidth : {width / 2, width / 3}) {
            const cv::Mat reduced = rig.detector->lastSegmented(maxWidth);
            cv::Mat buffer;
            const cv::Mat expected = reduceToWidth(full, maxWidth, buffer);
            ASSERT_EQ(reduced.size(), expected.size()) << width << " " << maxWidth;
            ASSERT_LE(reduced.cols, maxWidth);
            cv::Mat diff;
            cv::absdiff(reduced, expected, diff);
            const double bright = cv::mean(expected, expected > 30)[0];
            EXPECT_LT(cv::mean(diff)[0], 2.0) << width << " " << maxWidth;
            EXPECT_LT(cv::mean(diff, expected > 30)[0], 0.1 * bright) << width << " " << maxWidth;
            // Every dot still shows where its block is.
            const int f = width / expected.cols;
            for (const cv::Point2f& m : d.dots.measured) {
                const cv::Point p(cvFloor(m.x / static_cast<float>(f)), cvFloor(m.y / static_cast<float>(f)));
                if (m.x >= 0.0F && m.y >= 0.0F && p.x < expected.cols && p.y < expected.rows &&
                    expected.at<std::uint8_t>(p) > 60) {
                    EXPECT_GT(reduced.at<std::uint8_t>(p), 30) << width << " " << maxWidth << " " << p;
                }
            }
        }
    }
}

}  // namespace
}  // namespace activelight::vision
