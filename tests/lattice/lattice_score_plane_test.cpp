// The per-frame score plane shared by the lattice detector's stages: every
// score it hands out equals SpotScorer::score, whatever the order of the
// requests, and the MeanShift centroid over it equals the pixel-by-pixel sum.
#include "activelight/vision/lattice.h"
#include "lattice_model.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace activelight::vision {
namespace {

// Random BGR pixels with every tenth red value clipped (the white-core branch).
cv::Mat randomPlaneFrame(int cols, int rows, unsigned seed)
{
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> byte(0, 255);
    cv::Mat frame(rows, cols, CV_8UC3);
    for (int y = 0; y < rows; ++y) {
        for (int x = 0; x < cols; ++x) {
            cv::Vec3b& p = frame.at<cv::Vec3b>(y, x);
            p = cv::Vec3b(static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng)),
                          static_cast<std::uint8_t>(byte(rng) % 10 == 0 ? 252 : byte(rng)));
        }
    }
    return frame;
}

TEST(LatticeScorePlane, RowsEqualScalarScoreInAnyRequestOrder)
{
    const cv::Mat frame = randomPlaneFrame(97, 23, 5);
    const SpotScorer scorer{cv::Vec3f(0.013F, -0.0071F, 0.0093F), -0.77F};
    ScorePlane plane(frame, scorer);
    std::mt19937 rng(9);
    std::uniform_int_distribution<int> row(0, frame.rows - 1);
    std::uniform_int_distribution<int> at(-20, frame.cols + 20);
    std::uniform_int_distribution<int> length(0, 40);
    for (int k = 0; k < 400; ++k) {
        const int y = row(rng);
        const int x0 = at(rng);
        const int x1 = x0 + length(rng);
        const float* scores = plane.row(y, x0, x1);
        for (int x = std::max(0, x0); x < std::min(frame.cols, x1); ++x) {
            ASSERT_EQ(scores[x], scorer.score(frame.ptr<std::uint8_t>(y) + 3 * x)) << "request " << k << " x " << x;
        }
    }
    // One interval per row, each pixel scored once.
    EXPECT_LE(plane.scoredPixels(), static_cast<long>(frame.rows) * frame.cols);
    plane.cover(cv::Rect(-5, -5, frame.cols + 10, frame.rows + 10));
    EXPECT_EQ(plane.scoredPixels(), static_cast<long>(frame.rows) * frame.cols);
    const long covered = plane.scoredPixels();
    for (int y = 0; y < frame.rows; ++y) {
        const float* scores = plane.row(y, 0, frame.cols);
        for (int x = 0; x < frame.cols; ++x) {
            ASSERT_EQ(scores[x], scorer.score(frame.ptr<std::uint8_t>(y) + 3 * x));
        }
    }
    EXPECT_EQ(plane.scoredPixels(), covered);  // nothing scored twice
    // A new frame forgets the old scores.
    const cv::Mat other = randomPlaneFrame(97, 23, 6);
    plane.reset(other, scorer);
    EXPECT_EQ(plane.scoredPixels(), 0);
    EXPECT_EQ(plane.row(3, 10, 30)[17], scorer.score(other.ptr<std::uint8_t>(3) + 3 * 17));
}

// The centroid as the MeanShift stage defines it: pixels above a third of a
// mean spot's score, weighted by the excess, every `step`-th row and column.
cv::Point2f centroidPixelByPixel(const cv::Mat& frame, const SpotScorer& scorer, cv::Rect box)
{
    const int step = std::max(1, frame.cols / 320);
    double sw = 0.0;
    double sx = 0.0;
    double sy = 0.0;
    for (int y = box.y; y < box.y + box.height; y += step) {
        for (int x = box.x; x < box.x + box.width; x += step) {
            const float v = scorer.score(frame.ptr<std::uint8_t>(y) + 3 * x) - 0.35F;
            if (v > 0.0F) {
                sw += v;
                sx += v * x;
                sy += v * y;
            }
        }
    }
    return {static_cast<float>(sx / sw), static_cast<float>(sy / sw)};
}

TEST(LatticeScorePlane, CentroidEqualsPixelByPixelSum)
{
    // Scores of a learned scorer (about 0..1.5) and of a raw one (0..255,
    // too large for the exact SIMD sums), at one and two pixels per step.
    const std::vector<SpotScorer> scorers{SpotScorer{cv::Vec3f(-0.0012F, -0.0021F, 0.0061F), -0.3F},
                                          SpotScorer{cv::Vec3f(-0.25F, -0.25F, 1.0F), 0.0F}};
    for (const int cols : {320, 640}) {
        const cv::Mat frame = randomPlaneFrame(cols, cols * 3 / 4, static_cast<unsigned>(cols));
        for (const SpotScorer& scorer : scorers) {
            for (const cv::Rect box : {cv::Rect(13, 20, cols - 40, cols / 4), cv::Rect(0, 1, cols, 37), cv::Rect(7, 9, 3, 5)}) {
                ScorePlane plane(frame, scorer);
                const auto c = scoreCentroid(plane, box);
                ASSERT_TRUE(c.has_value());
                const cv::Point2f expected = centroidPixelByPixel(frame, scorer, box);
                EXPECT_EQ(c->x, expected.x) << cols << " box at " << box.x << "," << box.y;
                EXPECT_EQ(c->y, expected.y) << cols << " box at " << box.x << "," << box.y;
            }
        }
    }
}

// resolveAlias gives up alias placements that cannot win before reading all
// their dots; its choice must be the one the full evidence of every
// placement gives (latticeEvidence, the first of the nine in its order that
// beats the current motion by the margin, or a later one beating that).
// latticeEvidence (which scores the box its neighbourhoods lie in first and
// then reads them directly) equals the sum, in dot order, of each valid dot's
// clipped best score of its pixel and the four beside it from the whole
// frame's scores, -0.5 for a dot at or beyond the frame's edge; also on a
// plane that has already scored other parts of the frame.
TEST(LatticeScorePlane, LatticeEvidenceEqualsEachDotsScoreSummed)
{
    const cv::Mat frame = randomPlaneFrame(120, 90, 9);
    LatticeModel model;
    model.rows = 9;
    model.cols = 11;
    model.scorer = SpotScorer{cv::Vec3f(0.013F, -0.0071F, 0.0093F), -0.77F};
    model.deformOrigin = cv::Point2f(60.0F, 45.0F);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> jitter(-0.5F, 0.5F);
    std::uniform_real_distribution<float> peak(0.6F, 1.4F);
    for (int r = 0; r < model.rows; ++r) {
        for (int c = 0; c < model.cols; ++c) {
            DotModel dot;
            // The lattice reaches past the frame's left, top and bottom edges.
            dot.ref = cv::Point2f(-4.0F + 11.5F * static_cast<float>(c) + jitter(rng),
                                  -1.0F + 11.0F * static_cast<float>(r) + jitter(rng));
            dot.valid = (r + 2 * c) % 7 != 0;
            dot.peak = peak(rng);
            model.dots.push_back(dot);
        }
    }
    cv::Mat scores(frame.size(), CV_32F);
    for (int y = 0; y < frame.rows; ++y) {
        for (int x = 0; x < frame.cols; ++x) {
            scores.at<float>(y, x) = model.scorer.score(frame.ptr<std::uint8_t>(y) + 3 * x);
        }
    }
    // A deformation, and none (the zero terms are not added).
    for (const cv::Matx22f deform : {cv::Matx22f(0.01F, -0.02F, 0.015F, 0.005F), cv::Matx22f::zeros()}) {
        for (const cv::Point2f motion : {cv::Point2f(0.0F, 0.0F), cv::Point2f(1.3F, -0.6F), cv::Point2f(-2.5F, 3.5F)}) {
            float expected = 0.0F;
            for (size_t i = 0; i < model.dots.size(); ++i) {
                const DotModel& dot = model.dots[i];
                if (!dot.valid) {
                    continue;
                }
                const cv::Point2f p = expectedPosition(model, i, motion, deform);
                const int x = cvRound(p.x);
                const int y = cvRound(p.y);
                float term = -0.5F;
                if (x >= 1 && y >= 1 && x + 1 < frame.cols && y + 1 < frame.rows) {
                    const float best = std::max({scores.at<float>(y, x), scores.at<float>(y, x + 1), scores.at<float>(y, x - 1),
                                                 scores.at<float>(y + 1, x), scores.at<float>(y - 1, x)});
                    term = std::clamp(best / dot.peak, -0.5F, 1.0F);
                }
                expected += term;
            }
            EXPECT_EQ(latticeEvidence(frame, model, motion, deform), expected);
            ScorePlane plane(frame, model.scorer);
            plane.cover(cv::Rect(30, 20, 40, 30));
            (void)plane.row(70, 100, 110);
            EXPECT_EQ(latticeEvidence(plane, model, motion, deform), expected);
            // Compared with a bar: the same answer, and the same value where it can pass.
            for (const float offset : {-30.0F, -1.0F, -0.01F, 0.0F, 0.01F, 1.0F, 30.0F}) {
                const float bar = expected + offset;
                const float above = latticeEvidenceAbove(plane, model, motion, deform, bar);
                EXPECT_EQ(above > bar, expected > bar) << "offset " << offset;
                if (std::isfinite(above)) {
                    EXPECT_EQ(above, expected) << "offset " << offset;
                }
            }
        }
    }
}

TEST(LatticeScorePlane, AliasChoiceEqualsFullEvidenceOfEveryPlacement)
{
    LatticeModel model;
    model.rows = 12;
    model.cols = 14;
    // Normalised as a learned score: about 1 at a spot, at most 0.25 between spots.
    model.scorer = SpotScorer{cv::Vec3f(-0.00125F, -0.00125F, 0.005F), -0.05F};
    model.colStep = cv::Point2f(13.0F, 0.4F);
    model.rowStep = cv::Point2f(-0.3F, -9.0F);
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> jitter(-0.4F, 0.4F);
    std::uniform_real_distribution<float> peak(0.6F, 1.4F);
    for (int r = 0; r < model.rows; ++r) {
        for (int c = 0; c < model.cols; ++c) {
            DotModel dot;
            dot.ref = cv::Point2f(40.0F + 13.0F * static_cast<float>(c) + jitter(rng),
                                  150.0F - 9.0F * static_cast<float>(r) + jitter(rng));
            dot.valid = (r * 7 + c * 3) % 11 != 0;  // some dots never seen
            dot.peak = peak(rng);
            model.dots.push_back(dot);
        }
    }
    // Spots of the lattice moved by `truth`, some of them dark, over noise.
    const auto render = [&](cv::Point2f truth, unsigned seed) {
        cv::Mat frame = randomPlaneFrame(320, 240, seed);
        frame.convertTo(frame, CV_8UC3, 0.2);
        std::mt19937 drop(seed);
        for (const DotModel& dot : model.dots) {
            if (drop() % 6 != 0) {
                const cv::Point p(cvRound(dot.ref.x + truth.x), cvRound(dot.ref.y + truth.y));
                cv::circle(frame, p, 1, cv::Scalar(20, 30, 230), cv::FILLED);
            }
        }
        return frame;
    };
    int aliasesChosen = 0;
    for (unsigned seed = 1; seed <= 6; ++seed) {
        const cv::Point2f truth(static_cast<float>(seed) - 3.0F, 2.0F - 0.7F * static_cast<float>(seed));
        const cv::Mat frame = render(truth, seed);
        for (const cv::Point2f off : {cv::Point2f(0.0F, 0.0F), model.colStep, -model.rowStep, model.colStep + model.rowStep,
                                      cv::Point2f(0.6F, -0.4F)}) {
            for (const float margin : {0.0F, 1.0F, 3.0F, 40.0F}) {
                // No deformation (its zero terms are not added), and a small one.
                for (const cv::Matx22f deform : {cv::Matx22f::zeros(), cv::Matx22f(0.004F, -0.003F, 0.002F, 0.005F)}) {
                    const cv::Point2f motion = truth + off;
                    ScorePlane plane(frame, model.scorer);
                    const cv::Point2f chosen = resolveAlias(plane, model, motion, margin, deform);
                    float best = latticeEvidence(frame, model, motion, deform) + margin;
                    cv::Point2f expected = motion;
                    for (int dr = -1; dr <= 1; ++dr) {
                        for (int dc = -1; dc <= 1; ++dc) {
                            if (dr == 0 && dc == 0) {
                                continue;
                            }
                            const cv::Point2f candidate =
                                motion + static_cast<float>(dc) * model.colStep + static_cast<float>(dr) * model.rowStep;
                            const float e = latticeEvidence(frame, model, candidate, deform);
                            if (e > best) {
                                best = e;
                                expected = candidate;
                            }
                        }
                    }
                    EXPECT_EQ(chosen.x, expected.x) << "seed " << seed << " margin " << margin;
                    EXPECT_EQ(chosen.y, expected.y) << "seed " << seed << " margin " << margin;
                    aliasesChosen += chosen != motion ? 1 : 0;
                }
            }
        }
    }
    // The frames exercise both answers: aliases that win and that lose.
    EXPECT_GT(aliasesChosen, 20);
    EXPECT_LT(aliasesChosen, 2 * 6 * 5 * 4 - 20);
}

}  // namespace
}  // namespace activelight::vision
