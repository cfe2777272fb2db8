// Identities voted over the calibration frames (voteLatticeIdentities,
// lattice.vote_identities): a ridge of soil under one beam column in one
// calibration frame shears that frame's walk, and the links voted over the
// other frames (each change also shown by the rig's geometry) put the
// calibration right; a link the geometry does not show is left as indexed.
#include "activelight/vision/lattice.h"
#include "lattice_model.h"
#include "lattice_pipeline.h"
#include "lattice_settings.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace activelight::vision {
namespace {

constexpr int kVoteSide = 20;

LatticeIndex indexOf(const cv::Mat& frame)
{
    const auto coarse = findSpots(frame, defaultSpotScorer());
    std::vector<cv::Point2f> centres;
    for (const auto& s : coarse) {
        centres.push_back(s.center);
    }
    const SpotScorer scorer = learnSpotScorer(frame, centres);
    const auto refined = findSpots(frame, scorer);
    if (refined.size() >= coarse.size()) {
        centres.clear();
        for (const auto& s : refined) {
            centres.push_back(s.center);
        }
    }
    auto index = indexLattice(centres, kVoteSide, kVoteSide);
    EXPECT_TRUE(index.hasValue());
    return index ? *index : LatticeIndex{};
}

// Per column of `index`: the most common row offset of its spots against
// the beams (the nearest projected beam of the same column).
std::vector<int> columnOffsets(const LatticeIndex& index, const std::vector<cv::Point2f>& beams)
{
    std::vector<int> out;
    for (int c = 0; c < index.cols; ++c) {
        std::vector<int> count(2 * kVoteSide + 1, 0);
        for (int r = 0; r < index.rows; ++r) {
            const auto k = static_cast<size_t>(r * index.cols + c);
            if (index.found[k] == 0) {
                continue;
            }
            int best = -1;
            float bestD = 1e9F;
            for (int b = 0; b < kVoteSide * kVoteSide; ++b) {
                const float d = static_cast<float>(cv::norm(beams[static_cast<size_t>(b)] - index.position[k]));
                if (d < bestD) {
                    bestD = d;
                    best = b;
                }
            }
            ++count[static_cast<size_t>(best / kVoteSide - r + kVoteSide)];
        }
        out.push_back(static_cast<int>(std::max_element(count.begin(), count.end()) - count.begin()) - kVoteSide);
    }
    return out;
}

// Ground y (m, rover frame) of beam column `col`.
double columnGroundY(const RigCalibration& rig, int col)
{
    const cv::Vec3d d = rig.beamDirections[static_cast<size_t>(10 * kVoteSide + col)];
    return (rig.laserOrigin + d * (-rig.laserOrigin[2] / d[2]))[1];
}

// Calibration frames of flat ground with the rig shaking by a pixel or so;
// in the first one a ridge of soil 3 cm high lies under beam column 14: its
// spots sit a fraction of a row off their flat-ground places, the walk
// still takes them for column 14 and, stepping on from them, indexes the
// near rows of each further column one more row off.
std::vector<cv::Mat> ridgeFrames(const RigCalibration& rig)
{
    std::vector<cv::Mat> frames;
    const double y = columnGroundY(rig, 14);
    for (int f = 0; f < 10; ++f) {
        test::RenderOptions o;
        o.seed = static_cast<unsigned>(11 + f);
        o.shift = cv::Point2f(0.4F * static_cast<float>((f * 7) % 5 - 2), 0.5F * static_cast<float>((f * 3) % 5 - 2));
        const auto field = f == 0 ? test::withBox(test::flatGround(), 1.5, 3.5, y - 0.02, y + 0.02, 0.03) : test::flatGround();
        frames.push_back(test::renderScene(rig, field, o));
    }
    return frames;
}

// Valid references on their own beam (within 0.35 row gaps of its
// projection at the frames' mean shift).
int onOwnBeams(const LatticeModel& model, const std::vector<cv::Point2f>& beams, cv::Point2f meanShift, int& valid)
{
    int right = 0;
    valid = 0;
    for (int r = 0; r < model.rows; ++r) {
        for (int c = 0; c < model.cols; ++c) {
            const auto k = static_cast<size_t>(r * model.cols + c);
            if (!model.dots[k].valid) {
                continue;
            }
            ++valid;
            const cv::Point2f b = beams[k] + meanShift;
            const int nr = r + 1 < model.rows ? r + 1 : r - 1;
            const float gap = static_cast<float>(cv::norm(beams[static_cast<size_t>(nr * model.cols + c)] - beams[k]));
            right += cv::norm(model.dots[k].ref - b) <= 0.35F * gap ? 1 : 0;
        }
    }
    return right;
}

TEST(LatticeVote, ARidgeUnderOneColumnShearsOneFramesWalk)
{
    const RigCalibration rig = test::makeRig(320, 240);
    auto beams = rigGroundPoints(rig, cv::Size(320, 240));
    ASSERT_TRUE(beams.hasValue());
    const std::vector<cv::Mat> frames = ridgeFrames(rig);
    // The premise: the first frame's walk indexes columns 15-19 one, two,
    // ... rows off; the other frames' walks are right.
    const std::vector<int> first = columnOffsets(indexOf(frames[0]), *beams);
    ASSERT_EQ(first.size(), 20U);
    int sheared = 0;
    for (int c = 15; c < 20; ++c) {
        sheared += first[static_cast<size_t>(c)] != first[0] ? 1 : 0;
    }
    EXPECT_GE(sheared, 4);
    const std::vector<int> other = columnOffsets(indexOf(frames[1]), *beams);
    EXPECT_EQ(std::count(other.begin(), other.end(), other[0]), 20);
}

LatticeSettings voteSettings(bool vote)
{
    ParamValues values = defaultValues(latticeDescriptors());
    values["lattice.vote_identities"] = vote;
    return parseLatticeSettings(values);
}

TEST(LatticeVote, LinksVotedOverTheCalibrationFramesPutTheShearRight)
{
    const RigCalibration rig = test::makeRig(320, 240);
    auto beams = rigGroundPoints(rig, cv::Size(320, 240));
    ASSERT_TRUE(beams.hasValue());
    const std::vector<cv::Mat> frames = ridgeFrames(rig);
    cv::Point2f meanShift(0.0F, 0.0F);
    for (int f = 0; f < 10; ++f) {
        meanShift += 0.1F * cv::Point2f(0.4F * static_cast<float>((f * 7) % 5 - 2), 0.5F * static_cast<float>((f * 3) % 5 - 2));
    }
    for (bool vote : {false, true}) {
        const LatticeSettings settings = voteSettings(vote);
        const CalibrationInput input{frames, settings, &rig};
        auto result = calibrateLattice(input);
        ASSERT_TRUE(result.hasValue()) << result.error();
        int valid = 0;
        const int right = onOwnBeams(result->model, *beams, meanShift, valid);
        if (vote) {
            EXPECT_GE(valid, 390);
            EXPECT_GE(right, valid - 5);
        } else {
            // One frame's walk alone: the shear survives the passes.
            EXPECT_LT(right, valid - 50);
        }
    }
}

// A link the frames vote for but the geometry does not show stays.
TEST(LatticeVote, ALinkTheGeometryDoesNotShowStays)
{
    // Spots of a plain 20 x 20 grid; the base has columns 15-19 a row off.
    const auto spot = [](int r, int c) { return cv::Point2f(40.0F + 12.0F * static_cast<float>(c), 200.0F - 7.0F * static_cast<float>(r)); };
    LatticeIndex right;
    right.rows = kVoteSide;
    right.cols = kVoteSide;
    for (int r = 0; r < kVoteSide; ++r) {
        for (int c = 0; c < kVoteSide; ++c) {
            right.position.push_back(spot(r, c));
            right.found.push_back(1);
        }
    }
    LatticeIndex base = right;
    for (int r = 0; r < kVoteSide; ++r) {
        for (int c = 15; c < kVoteSide; ++c) {
            const auto k = static_cast<size_t>(r * kVoteSide + c);
            base.found[k] = r + 1 < kVoteSide ? 1 : 0;
            base.position[k] = spot(r + 1, c);
        }
    }
    std::vector<LatticeIndex> others(5, right);
    for (size_t f = 0; f < others.size(); ++f) {
        for (auto& p : others[f].position) {
            p += cv::Point2f(0.3F * static_cast<float>(f), -0.2F * static_cast<float>(f));
        }
    }
    // Without geometry the vote moves the 95 spots of columns 15-19 a row up.
    LatticeIndex voted = base;
    EXPECT_EQ(voteLatticeIdentities(voted, others, kVoteSide, kVoteSide), 95);
    ASSERT_EQ(voted.rows, kVoteSide);
    ASSERT_EQ(voted.cols, kVoteSide);
    int placed = 0;
    for (int r = 0; r < kVoteSide; ++r) {
        for (int c = 0; c < kVoteSide; ++c) {
            const auto k = static_cast<size_t>(r * kVoteSide + c);
            if (voted.found[k] != 0) {
                ++placed;
                EXPECT_LT(cv::norm(voted.position[k] - spot(r, c)), 1e-3) << r << " " << c;
            }
        }
    }
    EXPECT_EQ(placed, 395);
    // Geometry that shows every link as indexed: nothing changes.
    const auto n = static_cast<size_t>(kVoteSide * kVoteSide);
    const LatticeLinks asIndexed{std::vector<float>(n, 0.0F), std::vector<float>(n, 0.0F)};
    LatticeIndex kept = base;
    EXPECT_EQ(voteLatticeIdentities(kept, others, kVoteSide, kVoteSide, &asIndexed), 0);
    EXPECT_EQ(kept.position, base.position);
    // Geometry that shows the links into column 15 a row off: they change.
    LatticeLinks shown = asIndexed;
    for (int r = 0; r < kVoteSide; ++r) {
        shown.across[static_cast<size_t>(r * kVoteSide + 14)] = 1.0F;
    }
    LatticeIndex moved = base;
    EXPECT_EQ(voteLatticeIdentities(moved, others, kVoteSide, kVoteSide, &shown), 95);
    EXPECT_EQ(moved.position, voted.position);
}

}  // namespace
}  // namespace activelight::vision
