// The calibration's check of the reference lattice against the rig's
// projected beams (checkReferencesAgainstRig): blocks of columns indexed a
// row off move onto the rig's field, lone outliers and a consistent lattice
// stay. And the beams' shift -> height and range tables: the lookup from
// the flat-ground entry equals a plain interpolation.
#include "lattice_model.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace activelight::vision {
namespace {

constexpr int kSide = 20;

std::size_t dotIndex(int r, int c)
{
    return static_cast<std::size_t>(r * kSide + c);
}

// References on the rig's flat-ground points, moved by a mounting error the
// rig does not know (a translation and a slight scale about the centre).
struct Lattice {
    LatticeModel model;
    std::vector<cv::Point2f> truth;
};

Lattice latticeOnTheRig(const RigCalibration& rig)
{
    auto ground = rigGroundPoints(rig, cv::Size(320, 240));
    EXPECT_TRUE(ground.hasValue()) << ground.error();
    Lattice l;
    l.model.rows = kSide;
    l.model.cols = kSide;
    l.model.dots.resize(static_cast<std::size_t>(kSide * kSide));
    for (int r = 0; r < kSide; ++r) {
        for (int c = 0; c < kSide; ++c) {
            const cv::Point2f g = (*ground)[dotIndex(r, c)];
            const cv::Point2f ref = cv::Point2f(1.5F, -2.0F) + g + 0.01F * (g - cv::Point2f(160.0F, 120.0F));
            l.truth.push_back(ref);
            DotModel& dot = l.model.dots[dotIndex(r, c)];
            dot.ref = ref;
            dot.valid = true;
            dot.detectRate = 1.0F;
        }
    }
    // Spacing and lattice steps as the calibration measures them (the steps
    // in the near half of the rows).
    estimateEpipolarFromLattice(l.model, true);
    return l;
}

float pixelDistance(cv::Point2f a, cv::Point2f b)
{
    return static_cast<float>(cv::norm(a - b));
}

TEST(LatticeReferences, ABlockOfColumnsIndexedARowOffMovesOntoTheRigsBeams)
{
    const RigCalibration rig = test::makeRig(320, 240);
    Lattice l = latticeOnTheRig(rig);
    // Columns 3-6 indexed one row over: each reference on the next row's
    // spot, the last row of the block left without a spot.
    for (int c = 3; c <= 6; ++c) {
        for (int r = 0; r + 1 < kSide; ++r) {
            l.model.dots[dotIndex(r, c)].ref = l.truth[dotIndex(r + 1, c)];
        }
        l.model.dots[dotIndex(kSide - 1, c)].valid = false;
    }
    // A lone reference a row off (a spot on texture): not a block.
    l.model.dots[dotIndex(12, 14)].ref = l.truth[dotIndex(13, 14)];
    const int moved = checkReferencesAgainstRig(l.model, rig, cv::Size(320, 240));
    // A reference counts as a row off when it lies within a third of a row
    // spacing of one lattice step (as measured in the near half) from the
    // field, so the farthest rows, whose spacing perspective shrinks most,
    // may stay. Every block dot is either on its own beam or where it was,
    // all of the near half moves, and most of the block.
    int onBeam = 0;
    for (int c = 3; c <= 6; ++c) {
        for (int r = 0; r + 1 < kSide; ++r) {
            const cv::Point2f ref = l.model.dots[dotIndex(r, c)].ref;
            const bool fixed = pixelDistance(ref, l.truth[dotIndex(r, c)]) < 0.5F;
            onBeam += fixed ? 1 : 0;
            EXPECT_TRUE(fixed || pixelDistance(ref, l.truth[dotIndex(r + 1, c)]) < 1e-3F) << r << "," << c;
            EXPECT_TRUE(fixed || r >= kSide / 2) << r << "," << c;
        }
        EXPECT_FALSE(l.model.dots[dotIndex(kSide - 1, c)].valid);
    }
    EXPECT_EQ(moved, onBeam);
    EXPECT_GE(onBeam, 4 * 15);
    EXPECT_LT(pixelDistance(l.model.dots[dotIndex(12, 14)].ref, l.truth[dotIndex(13, 14)]), 1e-3F);
    EXPECT_LT(pixelDistance(l.model.dots[dotIndex(0, 0)].ref, l.truth[dotIndex(0, 0)]), 1e-3F);
}

TEST(LatticeReferences, AConsistentLatticeIsLeftAlone)
{
    const RigCalibration rig = test::makeRig(320, 240);
    Lattice l = latticeOnTheRig(rig);
    EXPECT_EQ(checkReferencesAgainstRig(l.model, rig, cv::Size(320, 240)), 0);
    for (std::size_t i = 0; i < l.truth.size(); ++i) {
        EXPECT_LT(pixelDistance(l.model.dots[i].ref, l.truth[i]), 1e-3F) << i;
    }
}

// Linear interpolation as a sort-and-search would do it: the first entry
// above `x` by std::upper_bound over the whole table.
float interpolatedByUpperBound(const std::vector<float>& xs, const std::vector<float>& ys, float x)
{
    if (x <= xs.front()) {
        return ys.front();
    }
    if (x >= xs.back()) {
        return ys.back();
    }
    const auto k = static_cast<std::size_t>(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin());
    const float f = (x - xs[k - 1]) / std::max(xs[k] - xs[k - 1], 1e-6F);
    return ys[k - 1] + f * (ys[k] - ys[k - 1]);
}

TEST(LatticeBeamTables, HeightAndRangeEqualAPlainInterpolationFromAnyStart)
{
    // A beam's table: unevenly spaced shifts (perspective), 0 at the flat ground.
    DotModel dot;
    const int ground = 60;
    for (int k = 0; k < 150; ++k) {
        const float t = static_cast<float>(k - ground);
        dot.shiftTable.push_back(0.08F * t + 0.0007F * t * std::abs(t));
        dot.heightTable.push_back(0.01F * t);
        dot.rangeTable.push_back(3.0F - 0.004F * t + 0.00002F * t * t);
    }
    std::vector<float> shifts;
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> any(dot.shiftTable.front() - 2.0F, dot.shiftTable.back() + 2.0F);
    std::uniform_real_distribution<float> near(-1.0F, 1.0F);
    for (int k = 0; k < 400; ++k) {
        shifts.push_back(any(rng));
        shifts.push_back(near(rng));
    }
    // On the entries and just beside them, at both ends too.
    for (const float e : dot.shiftTable) {
        shifts.insert(shifts.end(), {e, std::nextafter(e, -1e9F), std::nextafter(e, 1e9F)});
    }
    for (const std::size_t start : {std::size_t{0}, std::size_t{17}, std::size_t{ground}, std::size_t{149}, std::size_t{500}}) {
        dot.groundIndex = start;
        for (const float s : shifts) {
            ASSERT_EQ(heightFromShift(dot, s, true), interpolatedByUpperBound(dot.shiftTable, dot.heightTable, s))
                << "start " << start << " shift " << s;
            ASSERT_EQ(rangeFromShift(dot, s), interpolatedByUpperBound(dot.shiftTable, dot.rangeTable, s))
                << "start " << start << " shift " << s;
        }
    }
}

}  // namespace
}  // namespace activelight::vision
