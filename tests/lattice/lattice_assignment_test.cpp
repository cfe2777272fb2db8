// The column assignment of the lattice matcher: where the rows' own cheapest
// options provably give the DP's choice, the DP's remaining rows are not
// filled; the match must be the one the full DP gives, bit for bit, on
// random columns (packed far rows with merged spots, missing dots, stray
// peaks, runs displaced together, exact ties) and on rendered frames.
#include "activelight/vision/lattice.h"
#include "lattice_model.h"
#include "lattice_pipeline.h"
#include "lattice_settings.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace activelight::vision {
namespace {

// One column of `rows` dots along image y: far rows (path order first)
// packed 2.5 px apart, opening to 7 px at the near end.
LatticeModel columnModel(int rows, std::mt19937& rng)
{
    LatticeModel model;
    model.rows = rows;
    model.cols = 1;
    model.dots.resize(static_cast<size_t>(rows));
    std::uniform_real_distribution<float> unit(0.0F, 1.0F);
    ColumnPath path;
    float y = 40.0F;
    for (int i = 0; i < rows; ++i) {
        // Lattice row 0 is the near one, last in path (image y) order.
        const int row = rows - 1 - i;
        DotModel& dot = model.dots[static_cast<size_t>(row)];
        dot.valid = true;
        dot.peak = 0.5F + unit(rng);
        dot.detectRate = unit(rng) < 0.8F ? 1.0F : unit(rng);
        dot.positionNoise = 0.25F + 0.5F * unit(rng);
        path.rows.push_back(row);
        path.rowT.push_back(y);
        y += 2.5F + 4.5F * static_cast<float>(i) / static_cast<float>(rows - 1);
    }
    for (size_t i = 0; i < path.rowT.size(); ++i) {
        const float before = i > 0 ? path.rowT[i] - path.rowT[i - 1] : path.rowT[i + 1] - path.rowT[i];
        const float after = i + 1 < path.rowT.size() ? path.rowT[i + 1] - path.rowT[i] : before;
        path.rowGap.push_back(0.5F * (before + after));
    }
    model.columns.push_back(path);
    return model;
}

// Spots near the dots (some missing, some merged with their neighbour, a
// run displaced together), stray peaks, in path order.
std::vector<PathPeak> columnPeaks(const LatticeModel& model, std::mt19937& rng)
{
    const ColumnPath& path = model.columns.front();
    std::uniform_real_distribution<float> unit(0.0F, 1.0F);
    std::normal_distribution<float> jitter(0.0F, 1.0F);
    const float common = 3.0F * (unit(rng) - 0.5F);  // a coarse motion off by up to 1.5 px
    const size_t runFrom = static_cast<size_t>(unit(rng) * static_cast<float>(path.rows.size()));
    const size_t runTo = runFrom + static_cast<size_t>(unit(rng) * 6.0F);
    const float runShift = unit(rng) < 0.3F ? 2.0F + 6.0F * unit(rng) : 0.0F;
    const float scatter = 0.2F + unit(rng);
    std::vector<PathPeak> peaks;
    for (size_t i = 0; i < path.rows.size(); ++i) {
        const DotModel& dot = model.dots[static_cast<size_t>(path.rows[i])];
        if (unit(rng) < 0.12F) {
            continue;  // missing
        }
        float t = path.rowT[i] + common + scatter * jitter(rng);
        if (i >= runFrom && i < runTo) {
            t += runShift;
        }
        if (i + 1 < path.rows.size() && path.rowGap[i] < 3.5F && unit(rng) < 0.3F) {
            t = 0.5F * (path.rowT[i] + path.rowT[i + 1]) + common;  // two far spots seen as one
            ++i;
        }
        peaks.push_back({t, cv::Point2f(10.0F + 0.1F * jitter(rng), t), dot.peak * (0.3F + unit(rng))});
    }
    const int strays = static_cast<int>(unit(rng) * 5.0F);
    for (int s = 0; s < strays; ++s) {
        const float t = path.rowT.front() - 5.0F + unit(rng) * (path.rowT.back() - path.rowT.front() + 10.0F);
        peaks.push_back({t, cv::Point2f(10.0F, t), 0.2F + 0.6F * unit(rng)});
    }
    std::sort(peaks.begin(), peaks.end(), [](const PathPeak& a, const PathPeak& b) { return a.t < b.t; });
    return peaks;
}

FrameMatch emptyMatch(size_t n)
{
    FrameMatch match;
    match.measured.assign(n, cv::Point2f(-1.0F, -1.0F));
    match.found.assign(n, 0);
    match.peak.assign(n, 0.0F);
    match.lit.assign(n, 0);
    return match;
}

void expectSameMatch(const FrameMatch& a, const FrameMatch& b, int trial)
{
    ASSERT_EQ(a.found, b.found) << "trial " << trial;
    for (size_t d = 0; d < a.found.size(); ++d) {
        ASSERT_EQ(a.measured[d].x, b.measured[d].x) << "trial " << trial << " dot " << d;
        ASSERT_EQ(a.measured[d].y, b.measured[d].y) << "trial " << trial << " dot " << d;
        ASSERT_EQ(a.peak[d], b.peak[d]) << "trial " << trial << " dot " << d;
    }
}

TEST(LatticeAssignment, RowOptionsGiveTheFullDpsMatchOnRandomColumns)
{
    std::mt19937 rng(17);
    const MatchParams params;
    MatchParams exhaustive;
    exhaustive.exhaustiveAssignment = true;
    int shortened = 0;
    int full = 0;
    constexpr int kTrials = 4000;
    for (int trial = 0; trial < kTrials; ++trial) {
        const LatticeModel model = columnModel(12 + trial % 9, rng);
        const std::vector<PathPeak> peaks = columnPeaks(model, rng);
        FrameMatch reference = emptyMatch(model.dots.size());
        FrameMatch match = emptyMatch(model.dots.size());
        ASSERT_TRUE(assignPathPeaks(model, model.columns.front(), 0, peaks, exhaustive, reference));
        const bool ranFully = assignPathPeaks(model, model.columns.front(), 0, peaks, params, match);
        (ranFully ? full : shortened) += 1;
        expectSameMatch(reference, match, trial);
    }
    // Both ways are exercised: most columns end early, the rest need the whole DP.
    EXPECT_GT(shortened, kTrials / 4);
    EXPECT_GT(full, kTrials / 20);
}

TEST(LatticeAssignment, TiesAndRunsDisplacedTogetherStayWithTheDp)
{
    std::mt19937 rng(3);
    MatchParams exhaustive;
    exhaustive.exhaustiveAssignment = true;
    // Two neighbouring dots exactly as far from one peak, with equal skip
    // costs: the DP's first-in-order rule decides, which a bound on the
    // options cannot see.
    LatticeModel model = columnModel(6, rng);
    ColumnPath& path = model.columns.front();
    for (int row : path.rows) {
        DotModel& dot = model.dots[static_cast<size_t>(row)];
        dot.detectRate = 1.0F;
        dot.positionNoise = 0.5F;
        dot.peak = 1.0F;
    }
    path.rowT = {40.0F, 43.0F, 50.0F, 57.0F, 64.0F, 71.0F};
    path.rowGap = {3.0F, 5.0F, 7.0F, 7.0F, 7.0F, 7.0F};
    std::vector<PathPeak> peaks{{41.5F, {10.0F, 41.5F}, 1.0F}, {50.0F, {10.0F, 50.0F}, 1.0F},
                                {57.0F, {10.0F, 57.0F}, 1.0F}, {64.0F, {10.0F, 64.0F}, 1.0F},
                                {71.0F, {10.0F, 71.0F}, 1.0F}};
    FrameMatch reference = emptyMatch(model.dots.size());
    FrameMatch match = emptyMatch(model.dots.size());
    ASSERT_TRUE(assignPathPeaks(model, path, 0, peaks, exhaustive, reference));
    assignPathPeaks(model, path, 0, peaks, MatchParams{}, match);
    expectSameMatch(reference, match, 0);
    // The same column with every spot displaced by two and a half rows.
    for (PathPeak& peak : peaks) {
        peak.t += 16.0F;
        peak.center.y += 16.0F;
    }
    reference = emptyMatch(model.dots.size());
    match = emptyMatch(model.dots.size());
    ASSERT_TRUE(assignPathPeaks(model, path, 0, peaks, exhaustive, reference));
    assignPathPeaks(model, path, 0, peaks, MatchParams{}, match);
    expectSameMatch(reference, match, 1);
}

TEST(LatticeAssignment, MatchFrameEqualsTheFullDpOnRenderedFrames)
{
    const RigCalibration rig = test::makeRig(320, 240);
    std::vector<cv::Mat> calibration;
    for (int i = 0; i < 6; ++i) {
        test::RenderOptions o;
        o.seed = 40U + static_cast<unsigned>(i);
        o.jpegQuality = 70;
        calibration.push_back(test::renderScene(rig, test::flatGround(), o));
    }
    const LatticeSettings settings = parseLatticeSettings(defaultValues(latticeDescriptors()));
    auto calibrated = calibrateLattice(CalibrationInput{calibration, settings, &rig});
    ASSERT_TRUE(calibrated.hasValue());
    const LatticeModel& model = calibrated->model;
    MatchParams exhaustive = settings.match;
    exhaustive.exhaustiveAssignment = true;
    for (int i = 0; i < 6; ++i) {
        test::RenderOptions o;
        o.seed = 90U + static_cast<unsigned>(i);
        o.jpegQuality = 70;
        o.shift = cv::Point2f(2.5F * std::sin(1.3F * static_cast<float>(i)), 2.5F * std::cos(0.7F * static_cast<float>(i)));
        auto field = test::withRoughness(test::flatGround(), 0.01, static_cast<unsigned>(i));
        if (i % 2 == 1) {
            field = test::withBox(field, 2.5, 2.8, -0.2, 0.1, 0.15);
        }
        const cv::Mat frame = test::renderScene(rig, field, o);
        // At the true shift, a pixel and a half off it and a row off it.
        for (const cv::Point2f motion : {o.shift, o.shift + cv::Point2f(1.5F, -1.0F), o.shift + model.rowStep}) {
            ScorePlane plane(frame, model.scorer);
            FrameMatch reference;
            FrameMatch match;
            matchFrame(plane, model, motion, exhaustive, reference);
            matchFrame(plane, model, motion, settings.match, match);
            expectSameMatch(reference, match, i);
            EXPECT_EQ(reference.lit, match.lit);
        }
    }
}

}  // namespace
}  // namespace activelight::vision
