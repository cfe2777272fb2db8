// The distance describeHazard reports for hand-made hazard grids: which
// dots may set it.
#include "activelight/vision/detection.h"
#include "activelight/vision/lattice_hazard.h"
#include "lattice_model.h"
#include "lattice_pipeline.h"

#include <gtest/gtest.h>

#include <vector>

namespace activelight::vision {
namespace {

constexpr int kRows = 8;
constexpr int kCols = 4;
constexpr float kThreshold = 0.065F;

// Rows 0..7 on the ground at x = 1.5, 1.75, ... 3.25 m, 10 px apart in the
// image; a dot's shift along `raised` reads a point 0.02 m nearer per pixel.
LatticeModel metricModel()
{
    LatticeModel m;
    m.rows = kRows;
    m.cols = kCols;
    m.metric = true;
    m.dots.resize(static_cast<size_t>(kRows * kCols));
    for (int r = 0; r < kRows; ++r) {
        for (int c = 0; c < kCols; ++c) {
            DotModel& d = m.dots[static_cast<size_t>(r * kCols + c)];
            d.ref = cv::Point2f(20.0F + 10.0F * static_cast<float>(c), 200.0F - 10.0F * static_cast<float>(r));
            d.valid = true;
            d.groundX = 1.5F + 0.25F * static_cast<float>(r);
            d.groundY = 0.3F - 0.2F * static_cast<float>(c);
            d.shiftTable = {0.0F, 20.0F};
            d.heightTable = {0.0F, 0.5F};
            d.rangeTable = {d.groundX, d.groundX - 0.4F};
            d.groundIndex = 0;
        }
    }
    return m;
}

struct Scene {
    LatticeModel model = metricModel();
    HazardGrid grid;
    HazardResult result;
    FrameMatch match;

    Scene()
    {
        const auto n = static_cast<size_t>(kRows * kCols);
        grid.rows = kRows;
        grid.cols = kCols;
        grid.height.assign(n, 0.0F);
        grid.state.assign(n, DotState::Found);
        grid.valid.assign(n, 1);
        result.obstacle = true;
        result.hazard.assign(n, 0);
        result.residual.assign(n, 0.0F);
        match.measured.resize(n);
        match.found.assign(n, 1);
        for (size_t i = 0; i < n; ++i) {
            match.measured[i] = model.dots[i].ref;
        }
    }
    void missing(int r, int c)
    {
        const auto i = static_cast<size_t>(r * kCols + c);
        grid.state[i] = DotState::Missing;
        match.found[i] = 0;
        result.hazard[i] = 1;
    }
    // Raised by `px` along its line (0.02 m nearer per pixel).
    void raised(int r, int c, float px)
    {
        const auto i = static_cast<size_t>(r * kCols + c);
        match.measured[i] = model.dots[i].ref + px * model.dots[i].raised;
        result.residual[i] = 0.025F * px;
        grid.height[i] = result.residual[i];
        result.hazard[i] = 1;
    }
    float distance(bool beyondGround) const
    {
        Detection out;
        describeHazard(model, grid, result, match, kThreshold, beyondGround, out);
        return out.distanceM.value_or(-1.0F);
    }
};

// The near row lost while the rows beyond it read ground, a face standing
// at row 6: the lost dots are no edge the beams fall off, the face sets the
// distance (row 6's ground 3.0 m, raised 5 px: 2.9 m).
TEST(LatticeDistance, LostNearDotsBeforeGroundDoNotSetTheDistance)
{
    Scene s;
    s.missing(0, 1);
    s.missing(0, 2);
    s.missing(1, 2);
    for (int c = 0; c < kCols; ++c) {
        s.raised(6, c, 5.0F);
        s.raised(7, c, 8.0F);
    }
    EXPECT_NEAR(s.distance(true), 2.9F, 1e-4F);
    EXPECT_NEAR(s.distance(false), 1.5F, 1e-4F);
}

// The beams beyond an edge are all lost (a precipice): the edge sets the
// distance as before.
TEST(LatticeDistance, LostDotsWithNothingFoundBeyondSetTheDistance)
{
    Scene s;
    for (int r = 3; r < kRows; ++r) {
        s.missing(r, 1);
        s.missing(r, 2);
    }
    s.raised(7, 3, 5.0F);
    s.raised(6, 3, 5.0F);
    EXPECT_NEAR(s.distance(true), 0.5F * (2.25F + 2.0F), 1e-4F);
}

// A gap of lost dots in the middle of a column, found ground on both
// sides: its near edge sets the distance, not the face beyond it.
TEST(LatticeDistance, LostDotsBetweenGroundRowsSetTheDistance)
{
    Scene s;
    s.missing(2, 1);
    s.missing(2, 2);
    for (int c = 0; c < kCols; ++c) {
        s.raised(6, c, 5.0F);
    }
    EXPECT_NEAR(s.distance(true), 0.5F * (2.0F + 1.75F), 1e-4F);
}

// Lost near dots before ground and nothing else in the hazard: they still
// give the distance (a detection keeps one).
TEST(LatticeDistance, LostNearDotsBeforeGroundAloneStillGiveADistance)
{
    Scene s;
    s.missing(0, 1);
    s.missing(0, 2);
    s.missing(1, 2);
    EXPECT_NEAR(s.distance(true), 1.5F, 1e-4F);
}

}  // namespace
}  // namespace activelight::vision
