// Reference-lattice indexing: identities under rotation, shift, perspective,
// missing dots and stray detections.
#include "activelight/vision/lattice.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace activelight::vision {
namespace {

// A perspective-like lattice: rows closer together far away (top of the
// image), columns converging upwards; row 0 at the bottom, column 0 left.
cv::Point2f latticePoint(int r, int c, float angleDeg, cv::Point2f offset)
{
    const float y = 200.0F - 6.0F * static_cast<float>(r) + 0.06F * static_cast<float>(r * r);
    const float scale = 1.0F - 0.012F * static_cast<float>(r);
    const float x = 10.0F * (static_cast<float>(c) - 9.5F) * scale;
    const float a = angleDeg * 3.14159265F / 180.0F;
    const cv::Point2f centre(0.0F, 140.0F);
    const cv::Point2f d(x - centre.x, y - centre.y);
    return centre + cv::Point2f(d.x * std::cos(a) - d.y * std::sin(a), d.x * std::sin(a) + d.y * std::cos(a)) + offset;
}

struct Case {
    float angle;
    cv::Point2f offset;
};

class LatticeIndexRecovery : public ::testing::TestWithParam<Case> {};

TEST_P(LatticeIndexRecovery, RecoversIdentities)
{
    const Case param = GetParam();
    std::mt19937 rng(42);
    std::normal_distribution<float> jitter(0.0F, 0.15F);
    std::vector<cv::Point2f> spots;
    std::vector<std::pair<int, int>> truth;
    for (int r = 0; r < 20; ++r) {
        for (int c = 0; c < 20; ++c) {
            // Imperfect detection: a few dots missing, inside and on the border.
            if ((r == 7 && c == 4) || (r == 12 && c == 15) || (r == 0 && c == 10) || (r == 19 && c == 3)) {
                continue;
            }
            spots.push_back(latticePoint(r, c, param.angle, param.offset) + cv::Point2f(jitter(rng), jitter(rng)));
            truth.emplace_back(r, c);
        }
    }
    // Stray detections well away from the lattice positions.
    spots.push_back(latticePoint(5, 5, param.angle, param.offset) + cv::Point2f(4.8F, 2.6F));
    spots.push_back(latticePoint(25, 2, param.angle, param.offset) + cv::Point2f(30.0F, -15.0F));
    spots.push_back(param.offset + cv::Point2f(400.0F, 20.0F));

    const auto index = indexLattice(spots, 20, 20);
    ASSERT_TRUE(index.hasValue()) << index.error();
    ASSERT_EQ(index->rows, 20);
    ASSERT_EQ(index->cols, 20);
    int correct = 0;
    for (size_t k = 0; k < truth.size(); ++k) {
        const auto [r, c] = truth[k];
        const size_t i = static_cast<size_t>(r * 20 + c);
        if (index->found[i] && std::hypot(index->position[i].x - spots[k].x, index->position[i].y - spots[k].y) < 1e-3F) {
            ++correct;
        }
    }
    EXPECT_EQ(correct, static_cast<int>(truth.size()));
    EXPECT_FALSE(index->found[7 * 20 + 4]);
}

INSTANTIATE_TEST_SUITE_P(RotatedShifted, LatticeIndexRecovery,
                         ::testing::Values(Case{0.0F, {160.0F, 0.0F}}, Case{12.0F, {150.0F, 10.0F}},
                                           Case{-25.0F, {170.0F, -20.0F}}, Case{35.0F, {200.0F, 5.0F}}));

TEST(LatticeIndex, SmallerVisiblePatternIsIndexedFromZero)
{
    std::vector<cv::Point2f> spots;
    for (int r = 0; r < 8; ++r) {
        for (int c = 0; c < 6; ++c) {
            spots.push_back(latticePoint(r, c, 0.0F, {200.0F, 0.0F}));
        }
    }
    const auto index = indexLattice(spots, 20, 20);
    ASSERT_TRUE(index.hasValue()) << index.error();
    EXPECT_EQ(index->rows, 8);
    EXPECT_EQ(index->cols, 6);
    EXPECT_NEAR(index->position[0].x, spots[0].x, 1e-4F);
    EXPECT_NEAR(index->position[0].y, spots[0].y, 1e-4F);
}

TEST(LatticeIndex, TooFewSpotsIsAnError)
{
    const std::vector<cv::Point2f> spots{{1, 1}, {2, 2}, {3, 3}};
    const auto index = indexLattice(spots, 20, 20);
    ASSERT_FALSE(index.hasValue());
    EXPECT_NE(index.error().find("laser spots"), std::string::npos);
}

}  // namespace
}  // namespace activelight::vision
