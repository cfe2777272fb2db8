// Hazard rules on hand-made height grids.
#include "activelight/vision/lattice_hazard.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

namespace activelight::vision {
namespace {

// A 20x20 metric grid: rows 0..19 at x = 2..3 m, columns at y = 0.5..-0.5 m.
HazardGrid flatGrid(float noise = 0.0F, unsigned seed = 1)
{
    HazardGrid g;
    g.rows = 20;
    g.cols = 20;
    std::mt19937 rng(seed);
    std::normal_distribution<float> n(0.0F, noise > 0.0F ? noise : 1.0F);
    for (int r = 0; r < 20; ++r) {
        for (int c = 0; c < 20; ++c) {
            g.u.push_back(2.0F + static_cast<float>(r) / 19.0F);
            g.v.push_back(0.5F - static_cast<float>(c) / 19.0F);
            g.height.push_back(noise > 0.0F ? n(rng) : 0.0F);
            g.state.push_back(DotState::Found);
            g.valid.push_back(1);
        }
    }
    return g;
}

size_t at(int r, int c)
{
    return static_cast<size_t>(r * 20 + c);
}

TEST(LatticeHazard, FlatNoisyGroundIsQuiet)
{
    for (unsigned seed = 1; seed <= 20; ++seed) {
        const auto result = evaluateHazards(flatGrid(0.01F, seed), HazardParams{});
        EXPECT_FALSE(result.obstacle) << "seed " << seed << " rule " << result.rule;
    }
}

TEST(LatticeHazard, SlopeDoesNotAlarm)
{
    HazardGrid g = flatGrid(0.005F);
    for (size_t i = 0; i < g.height.size(); ++i) {
        g.height[i] += 0.25F * (g.u[i] - 2.0F) + 0.1F * g.v[i];  // 14 degrees up, 6 across
    }
    const auto result = evaluateHazards(g, HazardParams{});
    EXPECT_FALSE(result.obstacle) << result.rule;
    EXPECT_NEAR(result.planeB, 0.25F, 0.02F);
}

TEST(LatticeHazard, SlopeAlarmsWithoutPlaneFit)
{
    HazardGrid g = flatGrid();
    for (size_t i = 0; i < g.height.size(); ++i) {
        g.height[i] += 0.25F * (g.u[i] - 2.0F);
    }
    HazardParams p;
    p.fitPlane = false;
    EXPECT_TRUE(evaluateHazards(g, p).obstacle);
}

TEST(LatticeHazard, StepAlarmsAsPositive)
{
    HazardGrid g = flatGrid(0.005F);
    for (int r = 14; r < 20; ++r) {
        for (int c = 8; c < 12; ++c) {
            g.height[at(r, c)] = 0.12F;
        }
    }
    const auto result = evaluateHazards(g, HazardParams{});
    EXPECT_TRUE(result.obstacle);
    EXPECT_EQ(result.kind, ObstacleKind::Positive);
    EXPECT_TRUE(result.hazard[at(15, 9)]);
    EXPECT_FALSE(result.hazard[at(2, 2)]);
}

TEST(LatticeHazard, SingleOutlierDotIsNotAnObstacle)
{
    HazardGrid g = flatGrid(0.005F);
    g.height[at(10, 10)] = 0.3F;
    EXPECT_FALSE(evaluateHazards(g, HazardParams{}).obstacle);
}

// A step finding is weighed against the frame's own steps: a small cluster
// of dots each within the height threshold but a step above their
// neighbours alarms on clean ground, and not where a dozen neighbour pairs
// elsewhere in the frame differ by as much (far-row matches a fraction of
// a row off on rough ground), whose heights are all within the height
// threshold, so the height outlier rate does not see them.
TEST(LatticeHazard, StepFindingsAreWeighedAgainstTheFrameOwnSteps)
{
    HazardParams p;
    p.heightThreshold = 0.065F;
    p.stepThreshold = 0.05F;
    const auto withCluster = [] {
        HazardGrid g = flatGrid();
        for (const auto& [r, c] : {std::pair{10, 8}, std::pair{10, 9}, std::pair{11, 9}}) {
            g.height[at(r, c)] = 0.055F;
        }
        return g;
    };
    HazardGrid g = withCluster();
    auto result = evaluateHazards(g, p);
    ASSERT_TRUE(result.obstacle);
    EXPECT_EQ(result.rule, "step");
    // Twelve pairs of neighbours 6 cm apart (each 3 cm off the ground, on
    // opposite sides: no finding of their own).
    for (const int r : {2, 5, 15, 17}) {
        for (const int c : {1, 12, 16}) {
            g.height[at(r, c)] = 0.03F;
            g.height[at(r, c + 1)] = -0.03F;
        }
    }
    p.stepOutlierRate = false;
    EXPECT_TRUE(evaluateHazards(g, p).obstacle);
    p.stepOutlierRate = true;
    result = evaluateHazards(g, p);
    EXPECT_FALSE(result.obstacle) << result.rule;
    // Only with the frame's own outlier rate.
    p.frameOutlierRate = false;
    EXPECT_TRUE(evaluateHazards(g, p).obstacle);
    p.frameOutlierRate = true;
    // The cluster's own steps do not raise its bar.
    EXPECT_TRUE(evaluateHazards(withCluster(), p).obstacle);
    // A real obstacle of a dozen dots alarms among the pairs.
    for (int r = 12; r < 15; ++r) {
        for (int c = 4; c < 8; ++c) {
            g.height[at(r, c)] = 0.12F;
        }
    }
    EXPECT_TRUE(evaluateHazards(g, p).obstacle);
}

TEST(LatticeHazard, MissingNearDotsAlarmAsNegative)
{
    HazardGrid g = flatGrid(0.005F);
    g.state[at(0, 5)] = DotState::Missing;
    g.state[at(0, 6)] = DotState::Missing;
    const auto result = evaluateHazards(g, HazardParams{});
    EXPECT_TRUE(result.obstacle);
    EXPECT_EQ(result.kind, ObstacleKind::Negative);
    EXPECT_EQ(result.rule, "missing_near");
}

TEST(LatticeHazard, MissingFarRowsAlarm)
{
    HazardGrid g = flatGrid(0.005F);
    for (int r = 16; r < 20; ++r) {
        for (int c = 0; c < 20; ++c) {
            g.state[at(r, c)] = DotState::Missing;
        }
    }
    const auto result = evaluateHazards(g, HazardParams{});
    EXPECT_TRUE(result.obstacle);
    EXPECT_EQ(result.kind, ObstacleKind::Negative);
}

TEST(LatticeHazard, IsolatedMissingDotIsInterpolated)
{
    HazardGrid g = flatGrid(0.005F);
    g.state[at(8, 8)] = DotState::Missing;
    g.state[at(0, 3)] = DotState::Missing;
    interpolateMissing(g, 0.065F);
    EXPECT_EQ(g.state[at(8, 8)], DotState::Interpolated);
    EXPECT_NEAR(g.height[at(8, 8)], 0.0F, 0.01F);
    EXPECT_FALSE(evaluateHazards(g, HazardParams{}).obstacle);
}

// Two neighbouring dots missing at the grid's edge (a stone hides two near
// dots from the camera) with every dot around them found on the ground are
// estimated from those dots; with a dot of the ring missing (the shadow
// behind a face), raised (a face beside them) or a third dot missing, they
// stay evidence and the near-row rule alarms.
TEST(LatticeHazard, TwoMissingDotsAtTheEdgeWithGroundAllAroundAreInterpolated)
{
    const auto pairAt = [](int r0, int c0, int r1, int c1) {
        HazardGrid g = flatGrid(0.005F);
        g.state[at(r0, c0)] = DotState::Missing;
        g.state[at(r1, c1)] = DotState::Missing;
        return g;
    };
    for (const auto& [r0, c0, r1, c1] : {std::array<int, 4>{0, 9, 0, 10}, std::array<int, 4>{19, 0, 19, 1},
                                         std::array<int, 4>{6, 0, 7, 0}, std::array<int, 4>{12, 19, 13, 19}}) {
        HazardGrid g = pairAt(r0, c0, r1, c1);
        interpolateMissing(g, 0.065F);
        EXPECT_EQ(g.state[at(r0, c0)], DotState::Interpolated) << r0 << "," << c0;
        EXPECT_EQ(g.state[at(r1, c1)], DotState::Interpolated) << r1 << "," << c1;
        EXPECT_NEAR(g.height[at(r0, c0)], 0.0F, 0.01F);
        EXPECT_FALSE(evaluateHazards(g, HazardParams{}).obstacle) << r0 << "," << c0;
    }
    HazardGrid shadow = pairAt(0, 9, 0, 10);
    shadow.state[at(1, 10)] = DotState::Missing;
    HazardGrid face = pairAt(0, 9, 0, 10);
    face.height[at(1, 10)] = 0.12F;
    HazardGrid three = pairAt(0, 9, 0, 10);
    three.state[at(0, 11)] = DotState::Missing;
    for (HazardGrid* g : {&shadow, &face, &three}) {
        interpolateMissing(*g, 0.065F);
        EXPECT_EQ(g->state[at(0, 9)], DotState::Missing);
        EXPECT_EQ(g->state[at(0, 10)], DotState::Missing);
        const auto result = evaluateHazards(*g, HazardParams{});
        EXPECT_TRUE(result.obstacle);
        EXPECT_EQ(result.rule, "missing_near");
    }
}

TEST(LatticeHazard, MissingDotBesideAStepStaysEvidence)
{
    HazardGrid g = flatGrid();
    for (int c = 0; c < 20; ++c) {
        g.height[at(9, c)] = 0.2F;
    }
    g.state[at(8, 8)] = DotState::Missing;
    interpolateMissing(g, 0.065F);
    EXPECT_EQ(g.state[at(8, 8)], DotState::Missing);
}

TEST(LatticeHazard, InvalidDotsAreNeverEvidence)
{
    HazardGrid g = flatGrid(0.005F);
    for (int c = 0; c < 20; ++c) {
        g.state[at(0, c)] = DotState::Missing;
        g.valid[at(0, c)] = 0;
    }
    EXPECT_FALSE(evaluateHazards(g, HazardParams{}).obstacle);
}

TEST(LatticeHazard, NoisyDotsGetHigherThresholds)
{
    HazardGrid g = flatGrid(0.005F);
    g.height[at(12, 4)] = 0.08F;
    g.height[at(12, 5)] = 0.08F;
    EXPECT_TRUE(evaluateHazards(g, HazardParams{}).obstacle);
    g.noise.assign(g.height.size(), 0.03F);  // 5 x 3 cm = 15 cm per-dot thresholds
    HazardParams p;
    p.rangeThreshold = 0.2F;
    EXPECT_FALSE(evaluateHazards(g, p).obstacle);
}

TEST(LatticeHazard, RangeNeedsCoherentRelief)
{
    // A low bump and a hollow (each under the height and step thresholds)
    // spread the heights past the max-min threshold: relief.
    HazardGrid g = flatGrid(0.003F);
    for (const auto& [r, c] : {std::pair{10, 4}, {10, 5}, {11, 4}, {11, 5}}) {
        g.height[at(r, c)] = 0.055F;
    }
    for (const auto& [r, c] : {std::pair{14, 12}, {14, 13}, {15, 12}, {15, 13}}) {
        g.height[at(r, c)] = -0.055F;
    }
    const auto relief = evaluateHazards(g, HazardParams{});
    EXPECT_TRUE(relief.obstacle);
    EXPECT_EQ(relief.rule, "range");
    // Dots that scattered that much during calibration (weak spots flickering
    // between peaks) do not count at those heights.
    g.noise.assign(g.height.size(), 0.003F);
    for (const auto& [r, c] : {std::pair{10, 4}, {10, 5}, {11, 4}, {11, 5}, {14, 12}, {14, 13}, {15, 12}, {15, 13}}) {
        g.noise[at(r, c)] = 0.02F;
    }
    EXPECT_FALSE(evaluateHazards(g, HazardParams{}).obstacle);
    // The same heights on isolated dots scattered over the grid (weak spots
    // matched to the wrong peak) are no obstacle.
    HazardGrid s = flatGrid(0.003F);
    int k = 0;
    for (const auto& [r, c] : {std::pair{2, 3}, {5, 9}, {8, 15}, {11, 1}, {13, 7}, {16, 12}, {18, 4}, {19, 17}}) {
        s.height[at(r, c)] = (k++ % 2 == 0) ? 0.055F : -0.055F;
    }
    const auto scattered = evaluateHazards(s, HazardParams{});
    EXPECT_FALSE(scattered.obstacle) << scattered.rule;
}

TEST(LatticeHazard, FindingsNeedAReliableDot)
{
    // A 2x2 patch 10 cm high: relief when any of its dots was seen in nearly
    // every calibration frame, not when all four flickered (weak spots
    // matched to stray light now and then).
    HazardGrid g = flatGrid(0.003F);
    g.reliable.assign(g.height.size(), 1);
    for (const auto& [r, c] : {std::pair{16, 8}, {16, 9}, {17, 8}, {17, 9}}) {
        g.height[at(r, c)] = 0.10F;
        g.reliable[at(r, c)] = 0;
    }
    EXPECT_FALSE(evaluateHazards(g, HazardParams{}).obstacle);
    g.reliable[at(16, 9)] = 1;
    EXPECT_TRUE(evaluateHazards(g, HazardParams{}).obstacle);
    g.reliable.pop_back();
    EXPECT_FALSE(evaluateHazards(g, HazardParams{}).obstacle);  // malformed
}

TEST(LatticeHazard, BelowGroundFindingsNeedNeighboursInARow)
{
    // Far-row dots matched rows off onto stray light beyond the pattern read
    // 0.2-0.45 m below the ground, alone or as diagonal neighbours in
    // consecutive rows: no obstacle.
    HazardGrid stray = flatGrid(0.003F);
    stray.height[at(18, 13)] = -0.12F;
    stray.height[at(19, 12)] = -0.45F;
    stray.height[at(13, 6)] = -0.18F;
    stray.height[at(14, 7)] = -0.19F;
    stray.height[at(15, 6)] = -0.18F;
    const auto scattered = evaluateHazards(stray, HazardParams{});
    EXPECT_FALSE(scattered.obstacle) << scattered.rule;
    // Two neighbouring beams of one row dropping as far: a hole, a trench.
    HazardGrid hole = flatGrid(0.003F);
    hole.height[at(19, 12)] = -0.30F;
    hole.height[at(19, 13)] = -0.28F;
    const auto dropped = evaluateHazards(hole, HazardParams{});
    EXPECT_TRUE(dropped.obstacle);
    EXPECT_EQ(dropped.kind, ObstacleKind::Negative);
    // A trench across the far rows.
    HazardGrid trench = flatGrid(0.003F);
    for (int c = 0; c < 20; ++c) {
        trench.height[at(17, c)] = -0.12F;
        trench.height[at(18, c)] = -0.13F;
    }
    EXPECT_EQ(evaluateHazards(trench, HazardParams{}).kind, ObstacleKind::Negative);
    // Relief above the ground in a diagonal pair still counts.
    HazardGrid bump = flatGrid(0.003F);
    bump.height[at(18, 13)] = 0.12F;
    bump.height[at(19, 12)] = 0.15F;
    const auto raised = evaluateHazards(bump, HazardParams{});
    EXPECT_TRUE(raised.obstacle);
    EXPECT_EQ(raised.kind, ObstacleKind::Positive);
}

TEST(LatticeHazard, NarrowBelowGroundStripeAlongTheColumnsIsNoObstacle)
{
    // Two neighbouring column paths matched a row off over five rows (the
    // far rows of mud_rock at dusk, indoor daylight): their dots read 5-20
    // cm low together, side by side in pairs only.
    HazardGrid stripe = flatGrid(0.003F);
    for (int r = 13; r <= 17; ++r) {
        stripe.height[at(r, 5)] = -0.15F - 0.01F * static_cast<float>(r - 13);
        stripe.height[at(r, 6)] = -0.12F;
    }
    const auto slid = evaluateHazards(stripe, HazardParams{});
    EXPECT_FALSE(slid.obstacle) << slid.rule;
    // A short hole two beams wide (two rows) still counts ...
    HazardGrid hole = flatGrid(0.003F);
    for (int r = 13; r <= 14; ++r) {
        hole.height[at(r, 5)] = -0.15F;
        hole.height[at(r, 6)] = -0.12F;
    }
    const auto dropped = evaluateHazards(hole, HazardParams{});
    EXPECT_TRUE(dropped.obstacle);
    EXPECT_EQ(dropped.kind, ObstacleKind::Negative);
    // ... and so does a long one three beams wide.
    HazardGrid wide = flatGrid(0.003F);
    for (int r = 13; r <= 17; ++r) {
        for (int c = 5; c <= 7; ++c) {
            wide.height[at(r, c)] = -0.12F;
        }
    }
    const auto long3 = evaluateHazards(wide, HazardParams{});
    EXPECT_TRUE(long3.obstacle);
    EXPECT_EQ(long3.kind, ObstacleKind::Negative);
}

TEST(LatticeHazard, ColumnsDisplacedOppositeWaysAreNoObstacle)
{
    // A column path slid a row onto stray peaks over four rows (12-21 cm
    // low), with the neighbouring column's dot beside it slid the other
    // way (+10 cm): indoor daylight, tile edges and faint dots.
    HazardGrid slid = flatGrid(0.003F);
    for (int r = 13; r <= 16; ++r) {
        slid.height[at(r, 5)] = -0.12F - 0.03F * static_cast<float>(r - 13);
    }
    slid.height[at(15, 6)] = 0.10F;
    HazardParams p;
    p.reliefAcrossColumns = false;
    EXPECT_TRUE(evaluateHazards(slid, p).obstacle);
    p.reliefAcrossColumns = true;
    const auto columns = evaluateHazards(slid, p);
    EXPECT_FALSE(columns.obstacle) << columns.rule;
    // Two columns raised together are relief, also as a pair side by side ...
    HazardGrid raised = flatGrid(0.003F);
    for (int r = 13; r <= 16; ++r) {
        raised.height[at(r, 5)] = 0.12F;
        raised.height[at(r, 6)] = 0.10F;
    }
    const auto box = evaluateHazards(raised, p);
    EXPECT_TRUE(box.obstacle);
    EXPECT_EQ(box.kind, ObstacleKind::Positive);
    HazardGrid pair = flatGrid(0.003F);
    pair.height[at(14, 8)] = 0.12F;
    pair.height[at(14, 9)] = 0.11F;
    EXPECT_TRUE(evaluateHazards(pair, p).obstacle);
    // A raised dot beside the slid column does not make the lowered dots
    // relief: each side of the plane is judged on its own, and below the
    // plane two neighbouring columns over four rows are the stripe of two
    // column paths slid together (NarrowBelowGroundStripe...) ...
    slid.height[at(16, 6)] = -0.12F;
    const auto mixed = evaluateHazards(slid, p);
    EXPECT_FALSE(mixed.obstacle) << mixed.rule;
    // ... but three neighbouring beams of a row as low are a hole's edge.
    slid.height[at(16, 7)] = -0.12F;
    EXPECT_TRUE(evaluateHazards(slid, p).obstacle);
}

TEST(LatticeHazard, RangeRuleTrimsTheExtremeDots)
{
    // The max-min rule takes the trim-th smallest and largest height
    // (trim = min_hazard_dots - 1) as a sort puts them: `trim` isolated dots
    // far above and as many far below the plane are left out, one more on
    // each side spreads the heights past the threshold, and the coherent
    // low bump (under the height and step thresholds) is then the finding.
    // Trims from 1 to 11 (a short scan and nth_element for the larger).
    std::vector<std::pair<int, int>> isolated;
    for (int r = 0; r <= 10; r += 2) {
        for (int c = 0; c < 20; c += 2) {
            isolated.emplace_back(r, c);
        }
    }
    for (int trim = 1; trim <= 11; ++trim) {
        HazardParams p;
        p.minHazardDots = trim + 1;
        for (const int extremes : {trim, trim + 1}) {
            HazardGrid g = flatGrid();
            for (int r = 14; r < 18; ++r) {
                for (int c = 12; c < 16; ++c) {
                    g.height[at(r, c)] = 0.051F;
                }
            }
            for (int k = 0; k < 2 * extremes; ++k) {
                const auto [r, c] = isolated[static_cast<size_t>(k)];
                g.height[at(r, c)] = k % 2 == 0 ? 0.3F + 0.01F * static_cast<float>(k) : -0.3F - 0.01F * static_cast<float>(k);
            }
            const HazardResult result = evaluateHazards(g, p);
            if (extremes == trim) {
                EXPECT_FALSE(result.obstacle) << "trim " << trim << ": " << result.rule;
            } else {
                EXPECT_TRUE(result.obstacle) << "trim " << trim;
                EXPECT_EQ(result.rule, "range") << "trim " << trim;
                EXPECT_EQ(result.hazard[at(15, 13)], 1) << "trim " << trim;
                EXPECT_EQ(result.hazard[at(0, 0)], 0) << "trim " << trim;
            }
        }
    }
}

TEST(LatticeHazard, MalformedGridIsQuiet)
{
    HazardGrid g = flatGrid();
    g.height.pop_back();
    EXPECT_FALSE(evaluateHazards(g, HazardParams{}).obstacle);
}

}  // namespace
}  // namespace activelight::vision
