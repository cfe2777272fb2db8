// The first estimate of the common motion from a few columns
// (vibration.coarse_columns): the columns are spread evenly over the
// pattern, a match of those columns only leaves the others' dots unfound and
// finds the same dots in its own columns as a match of every column, and the
// motion refined from those columns' dots lies as near the frame's shift as
// the motion refined from every column does, from coarse motions a few pixels
// off; the frame's final motion and found dots do not depend on it. The
// distances beyond which a refined motion is matched again
// (vibration.rematch_px, vibration.coarse_rematch_px, after an alias move
// vibration.alias_rematch_px) are settings; with vibration.coarse_trust_px a
// first estimate the full match's refinement moves too far is replaced by
// the estimate without it.
#include "activelight/vision/detector.h"
#include "activelight/vision/params.h"
#include "lattice_pipeline.h"
#include "lattice_settings.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

namespace activelight::vision {
namespace {

using test::RenderOptions;

LatticeSettings settingsWith(int coarseColumns)
{
    ParamValues values = defaultValues(latticeDescriptors());
    values["vibration.coarse_columns"] = static_cast<std::int64_t>(coarseColumns);
    return parseLatticeSettings(values);
}

std::vector<int> chosen(int cols, int coarseColumns)
{
    std::vector<int> out;
    for (int c = 0; c < cols; ++c) {
        if (coarseColumn(c, cols, coarseColumns)) {
            out.push_back(c);
        }
    }
    return out;
}

TEST(LatticeCoarse, ColumnsSpreadEvenlyOverThePattern)
{
    EXPECT_EQ(chosen(20, 4), (std::vector<int>{2, 7, 12, 17}));
    EXPECT_EQ(chosen(20, 5), (std::vector<int>{2, 6, 10, 14, 18}));
    EXPECT_EQ(chosen(7, 3), (std::vector<int>{1, 3, 5}));
    EXPECT_EQ(chosen(3, 1), (std::vector<int>{1}));
    // Off, or as many columns as the pattern has: every column.
    EXPECT_EQ(chosen(6, 0).size(), 6U);
    EXPECT_EQ(chosen(6, 6).size(), 6U);
    EXPECT_EQ(chosen(6, 9).size(), 6U);
    for (int cols = 2; cols <= 40; ++cols) {
        for (int n = 1; n < cols; ++n) {
            const std::vector<int> c = chosen(cols, n);
            ASSERT_EQ(static_cast<int>(c.size()), n) << cols << " columns, " << n;
            // Gaps between chosen columns differ by at most one, and the
            // columns left over at both edges by at most one gap.
            const int gap = cols / n;
            for (size_t i = 1; i < c.size(); ++i) {
                EXPECT_GE(c[i] - c[i - 1], gap) << cols << " columns, " << n;
                EXPECT_LE(c[i] - c[i - 1], gap + 1) << cols << " columns, " << n;
            }
            EXPECT_LE(std::abs(c.front() - (cols - 1 - c.back())), 1) << cols << " columns, " << n;
        }
    }
}

struct Scene {
    RigCalibration rig = test::makeRig(320, 240);
    LatticeModel model;
};

const Scene& calibratedScene()
{
    static const Scene scene = [] {
        Scene s;
        std::vector<cv::Mat> frames;
        for (int i = 0; i < 8; ++i) {
            RenderOptions o;
            o.seed = 200U + static_cast<unsigned>(i);
            o.jpegQuality = 70;
            frames.push_back(test::renderScene(s.rig, test::flatGround(), o));
        }
        auto calibrated = calibrateLattice(CalibrationInput{frames, settingsWith(0), &s.rig});
        EXPECT_TRUE(calibrated.hasValue()) << calibrated.error();
        if (calibrated.hasValue()) {
            s.model = std::move(calibrated->model);
        }
        return s;
    }();
    return scene;
}

// A rough clear frame shaken by `shift`.
cv::Mat shakenFrame(const Scene& scene, cv::Point2f shift, unsigned seed)
{
    RenderOptions o;
    o.seed = seed;
    o.jpegQuality = 70;
    o.shift = shift;
    return test::renderScene(scene.rig, test::withRoughness(test::flatGround(), 0.01, seed), o);
}

TEST(LatticeCoarse, MatchOfAFewColumnsFindsTheirDotsAsAMatchOfEveryColumn)
{
    const Scene& scene = calibratedScene();
    const LatticeModel& model = scene.model;
    ASSERT_EQ(model.cols, 20);
    const cv::Mat frame = shakenFrame(scene, cv::Point2f(1.4F, -2.1F), 31);
    ScorePlane plane(frame, model.scorer);
    const cv::Point2f motion(0.6F, -1.2F);
    FrameMatch every;
    FrameMatch few;
    matchFrame(plane, model, motion, MatchParams{}, every);
    matchFrame(plane, model, motion, MatchParams{}, few, cv::Matx22f::zeros(), 4);
    int found = 0;
    for (int c = 0; c < model.cols; ++c) {
        const bool taken = coarseColumn(c, model.cols, 4);
        const auto k = static_cast<size_t>(c);
        if (taken) {
            EXPECT_EQ(few.columnPeaks[k + 1] - few.columnPeaks[k], every.columnPeaks[k + 1] - every.columnPeaks[k]);
        } else {
            EXPECT_EQ(few.columnPeaks[k + 1], few.columnPeaks[k]) << "column " << c;
        }
        for (int r = 0; r < model.rows; ++r) {
            const auto d = static_cast<size_t>(r * model.cols + c);
            if (!taken) {
                EXPECT_EQ(few.found[d], 0) << "dot " << d;
                continue;
            }
            EXPECT_EQ(few.found[d], every.found[d]) << "dot " << d;
            if (every.found[d]) {
                ++found;
                EXPECT_EQ(few.measured[d], every.measured[d]) << "dot " << d;
                EXPECT_EQ(few.peak[d], every.peak[d]) << "dot " << d;
            }
        }
    }
    // Most of the four columns' 80 dots are found.
    EXPECT_GE(found, 70);
}

TEST(LatticeCoarse, FewColumnsRecoverTheShiftFromACoarseMotionOff)
{
    const Scene& scene = calibratedScene();
    const LatticeModel& model = scene.model;
    const LatticeSettings coarse = settingsWith(4);
    const LatticeSettings every = settingsWith(0);
    const std::vector<cv::Point2f> shifts{{2.2F, -1.7F}, {-2.8F, 0.9F}, {0.4F, 2.6F}};
    // Coarse motions off as MeanShift's often are: 1-3 px, mostly across the
    // columns (along them a few pixels more reach the neighbouring row's
    // spots, a whole row off, which the alias checks after the refinement
    // resolve; from there every column's refinement is no nearer either).
    const std::vector<cv::Point2f> offsets{{2.5F, 1.5F}, {-3.0F, 0.8F}, {1.2F, -1.4F}, {-1.6F, -1.1F}};
    for (size_t s = 0; s < shifts.size(); ++s) {
        const cv::Mat frame = shakenFrame(scene, shifts[s], 40U + static_cast<unsigned>(s));
        ScorePlane plane(frame, model.scorer);
        for (const cv::Point2f offset : offsets) {
            const cv::Point2f start = shifts[s] + offset;
            FrameMatch few;
            const auto fromFew = coarseColumnMotion(plane, model, coarse, start, few);
            ASSERT_TRUE(fromFew.has_value()) << "shift " << shifts[s] << " from " << start;
            // The motion refined from every column's match at the same start.
            FrameMatch all;
            matchFrame(plane, model, start, every.match, all);
            cv::Point2f fromAll = start;
            refineWithMatch(plane, model, every, fromAll, all);
            const cv::Point2f e = fromFew->shift - shifts[s];
            const cv::Point2f eAll = fromAll - shifts[s];
            EXPECT_LT(std::hypot(e.x, e.y), 0.15F) << "shift " << shifts[s] << " from " << start;
            EXPECT_LT(std::hypot(e.x, e.y), std::hypot(eAll.x, eAll.y) + 0.1F)
                << "shift " << shifts[s] << " from " << start;
            // The frame's final motion and dots do not depend on it.
            FrameMatch finalFew;
            FrameMatch finalAll;
            const cv::Point2f withFew = matchWithMotion(plane, model, coarse, start, finalFew, true);
            const cv::Point2f withAll = matchWithMotion(plane, model, every, start, finalAll, true);
            const cv::Point2f d = withFew - withAll;
            EXPECT_LT(std::hypot(d.x, d.y), 0.1F) << "shift " << shifts[s] << " from " << start;
            int foundFew = 0;
            int foundAll = 0;
            for (size_t i = 0; i < model.dots.size(); ++i) {
                foundFew += finalFew.found[i] && model.dots[i].valid ? 1 : 0;
                foundAll += finalAll.found[i] && model.dots[i].valid ? 1 : 0;
            }
            EXPECT_NEAR(foundFew, foundAll, 4) << "shift " << shifts[s] << " from " << start;
        }
    }
}

TEST(LatticeCoarse, RematchDistancesAreSettings)
{
    const LatticeSettings defaults = settingsWith(0);
    EXPECT_FLOAT_EQ(defaults.rematchPx, kRematchPx);
    EXPECT_FLOAT_EQ(defaults.coarseRematchPx, kRematchPx);
    ParamValues values = defaultValues(latticeDescriptors());
    values["vibration.rematch_px"] = 0.35;
    values["vibration.coarse_rematch_px"] = 0.0;
    const LatticeSettings lower = parseLatticeSettings(values);
    EXPECT_FLOAT_EQ(lower.rematchPx, 0.35F);
    EXPECT_FLOAT_EQ(lower.coarseRematchPx, 0.0F);

    auto detector = createDetector("lattice").value();
    EXPECT_TRUE(detector->setParams({{"vibration.rematch_px", 0.5}, {"vibration.coarse_rematch_px", 0.0}}).empty());
    EXPECT_DOUBLE_EQ(asDouble(detector->params().at("vibration.rematch_px")), 0.5);
    // A re-match at every refinement would never settle; beyond a few
    // pixels a refined motion is no longer near the match it came from.
    for (const double bad : {0.0, -0.5, 6.0}) {
        const auto errors = detector->setParams({{"vibration.rematch_px", bad}});
        ASSERT_EQ(errors.size(), 1U) << bad;
        EXPECT_EQ(errors[0].name, "vibration.rematch_px");
    }
    for (const double bad : {-0.1, 6.0}) {
        const auto errors = detector->setParams({{"vibration.coarse_rematch_px", bad}});
        ASSERT_EQ(errors.size(), 1U) << bad;
        EXPECT_EQ(errors[0].name, "vibration.coarse_rematch_px");
    }
    EXPECT_DOUBLE_EQ(asDouble(detector->params().at("vibration.rematch_px")), 0.5);
}

TEST(LatticeCoarse, AliasRematchAndTrustAreSettings)
{
    const LatticeSettings defaults = settingsWith(0);
    EXPECT_FLOAT_EQ(defaults.aliasRematchPx, kRematchPx);
    EXPECT_FLOAT_EQ(defaults.coarseTrustPx, 0.0F);
    ParamValues values = defaultValues(latticeDescriptors());
    values["vibration.alias_rematch_px"] = 0.1;
    values["vibration.coarse_trust_px"] = 2.0;
    const LatticeSettings set = parseLatticeSettings(values);
    EXPECT_FLOAT_EQ(set.aliasRematchPx, 0.1F);
    EXPECT_FLOAT_EQ(set.coarseTrustPx, 2.0F);
    // The other re-match distances are not touched.
    EXPECT_FLOAT_EQ(set.rematchPx, kRematchPx);
    EXPECT_FLOAT_EQ(set.coarseRematchPx, kRematchPx);

    auto detector = createDetector("lattice").value();
    for (const double bad : {0.0, -0.5, 6.0}) {
        const auto errors = detector->setParams({{"vibration.alias_rematch_px", bad}});
        ASSERT_EQ(errors.size(), 1U) << bad;
        EXPECT_EQ(errors[0].name, "vibration.alias_rematch_px");
    }
    for (const double bad : {-0.1, 21.0}) {
        const auto errors = detector->setParams({{"vibration.coarse_trust_px", bad}});
        ASSERT_EQ(errors.size(), 1U) << bad;
        EXPECT_EQ(errors[0].name, "vibration.coarse_trust_px");
    }
}

bool sameMatch(const FrameMatch& a, const FrameMatch& b)
{
    return a.found == b.found && a.measured == b.measured;
}

// vibration.coarse_trust_px: where the refinement of every column's match,
// made at the few columns' motion, moves that motion by more than the
// trust distance, the frame is matched exactly as without the few columns
// (every column at the coarse motion, re-matches beyond 0.75 px); within it,
// as with them. Starts 1-7 px off the frame's shift, each checked with a
// trust distance below and above its own refinement's move.
TEST(LatticeCoarse, AnUntrustedFirstEstimateGivesTheFullEstimate)
{
    const Scene& scene = calibratedScene();
    const LatticeModel& model = scene.model;
    LatticeSettings few = settingsWith(7);
    few.rematchPx = 0.35F;
    LatticeSettings full = settingsWith(0);
    const cv::Point2f shift(0.7F, -1.6F);
    const cv::Mat frame = shakenFrame(scene, shift, 61);
    ScorePlane plane(frame, model.scorer);
    int differing = 0;
    for (const cv::Point2f offset : {cv::Point2f(6.5F, 0.5F), cv::Point2f(-6.0F, -1.0F), cv::Point2f(4.5F, 3.0F),
                                     cv::Point2f(-3.5F, 4.0F), cv::Point2f(2.0F, -5.5F), cv::Point2f(-1.0F, 1.2F),
                                     cv::Point2f(5.0F, -4.0F), cv::Point2f(-7.0F, 2.5F)}) {
        const cv::Point2f start = shift + offset;
        FrameMatch scratch;
        const auto coarse = coarseColumnMotion(plane, model, few, start, scratch);
        if (!coarse || std::hypot(coarse->shift.x - start.x, coarse->shift.y - start.y) <= few.coarseRematchPx) {
            continue;  // every column is matched at the start either way
        }
        // How far the refinement of every column's match at the few
        // columns' motion moves it (one pass: no re-match within 5 px).
        matchFrame(plane, model, coarse->shift, few.match, scratch, coarse->linear);
        LatticeSettings once = few;
        once.rematchPx = 5.0F;
        cv::Point2f refined = coarse->shift;
        refineWithMatch(plane, model, once, refined, scratch);
        const float moved = std::hypot(refined.x - coarse->shift.x, refined.y - coarse->shift.y);
        if (moved < 0.2F) {
            continue;
        }
        FrameMatch withFew;
        const cv::Point2f atFew = matchWithMotion(plane, model, few, start, withFew, true);
        FrameMatch withFull;
        const cv::Point2f atFull = matchWithMotion(plane, model, full, start, withFull, true);
        differing += sameMatch(withFew, withFull) && atFew == atFull ? 0 : 1;

        LatticeSettings distrusted = few;
        distrusted.coarseTrustPx = 0.5F * moved;
        FrameMatch m;
        EXPECT_EQ(matchWithMotion(plane, model, distrusted, start, m, true), atFull) << "from " << start;
        EXPECT_TRUE(sameMatch(m, withFull)) << "from " << start;

        LatticeSettings trusted = few;
        trusted.coarseTrustPx = 2.0F * moved;
        EXPECT_EQ(matchWithMotion(plane, model, trusted, start, m, true), atFew) << "from " << start;
        EXPECT_TRUE(sameMatch(m, withFew)) << "from " << start;
    }
    // Starts where the two estimates end in different matches: only there
    // can the guard be told from its absence.
    EXPECT_GE(differing, 2);
}

TEST(LatticeCoarse, ALowerRematchDistanceMatchesAgainNearerTheRefinedMotion)
{
    const Scene& scene = calibratedScene();
    const LatticeModel& model = scene.model;
    const LatticeSettings usual = settingsWith(0);
    ParamValues values = defaultValues(latticeDescriptors());
    values["vibration.rematch_px"] = 0.3;
    const LatticeSettings close = parseLatticeSettings(values);
    const cv::Point2f shift(1.3F, -0.8F);
    const cv::Mat frame = shakenFrame(scene, shift, 52);
    ScorePlane plane(frame, model.scorer);
    // Starts a third to two thirds of a pixel off the shift: the refinement
    // moves them by less than the usual 0.75 px and more than 0.3 px.
    int between = 0;
    for (const cv::Point2f offset : {cv::Point2f(0.45F, 0.2F), cv::Point2f(-0.5F, 0.3F), cv::Point2f(0.3F, -0.55F),
                                     cv::Point2f(-0.4F, -0.4F), cv::Point2f(0.6F, 0.1F), cv::Point2f(-0.2F, 0.6F)}) {
        const cv::Point2f start = shift + offset;
        FrameMatch atStart;
        matchFrame(plane, model, start, usual.match, atStart);
        FrameMatch once = atStart;
        cv::Point2f refined = start;
        refineWithMatch(plane, model, usual, refined, once);
        const float moved = std::hypot(refined.x - start.x, refined.y - start.y);
        if (moved <= 0.35F || moved >= 0.7F) {
            continue;
        }
        FrameMatch atRefined;
        matchFrame(plane, model, refined, usual.match, atRefined);
        if (sameMatch(atRefined, atStart)) {
            continue;  // the two motions read the same peaks
        }
        ++between;
        // The usual distance keeps the match made at the start.
        EXPECT_TRUE(sameMatch(once, atStart)) << "from " << start;
        // The lower one matches again at the refined motion.
        FrameMatch again = atStart;
        cv::Point2f last = start;
        refineWithMatch(plane, model, close, last, again);
        EXPECT_FALSE(sameMatch(again, atStart)) << "from " << start;
        EXPECT_LT(std::hypot(last.x - shift.x, last.y - shift.y), 0.2F) << "from " << start;
    }
    EXPECT_GE(between, 2);
}

}  // namespace
}  // namespace activelight::vision
