// The column path's profile read four rows at a time (lattice_path_sample.h)
// against the row-by-row reading: the path's x at four positions, the band
// extremes of four rows, the profile's local maxima.
#include "lattice_path_sample.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace activelight::vision {
namespace {

// The row-by-row listing of the maxima (the reading's loop before the lanes).
std::vector<int> maximaOneByOne(const std::vector<float>& profile, const std::vector<int>& where)
{
    std::vector<int> out;
    const auto n = static_cast<int>(profile.size());
    for (int s = 1; s + 1 < n; ++s) {
        const auto us = static_cast<size_t>(s);
        if (where[us] != kPathOutside && !(profile[us] < profile[us - 1]) && !(profile[us] <= profile[us + 1])) {
            out.push_back(s);
        }
    }
    return out;
}

TEST(LatticePathSample, MaximaListedAsOneByOne)
{
    std::mt19937 rng(17);
    // Few distinct levels: plateaus, rises onto a plateau and ties are common.
    std::uniform_int_distribution<int> level(0, 5);
    std::uniform_int_distribution<int> outside(0, 9);
    size_t listed = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        const int n = trial % 40;
        std::vector<float> profile(static_cast<size_t>(n));
        std::vector<int> where(static_cast<size_t>(n));
        for (int s = 0; s < n; ++s) {
            profile[static_cast<size_t>(s)] = 0.25F * static_cast<float>(level(rng)) - 0.5F;
            where[static_cast<size_t>(s)] = outside(rng) == 0 ? kPathOutside : (outside(rng) < 5 ? kPathUnsearched : s);
        }
        std::vector<int> maxima(static_cast<size_t>(std::max(0, n - 2)));
        const size_t count = listPathMaxima(profile.data(), where.data(), n, maxima.data());
        maxima.resize(count);
        ASSERT_EQ(maxima, maximaOneByOne(profile, where)) << "trial " << trial << ", " << n << " samples";
        listed += count;
    }
    EXPECT_GT(listed, 20000U);
}

TEST(LatticePathSample, PathXAtPositionInterpolatesAndClamps)
{
    const std::vector<float> x{10.0F, 12.0F, 11.0F};
    EXPECT_EQ(pathXAtPosition(x.data(), 3, 5.0F, 5.0F), 10.0F);
    EXPECT_EQ(pathXAtPosition(x.data(), 3, 5.0F, 5.5F), 11.0F);
    EXPECT_EQ(pathXAtPosition(x.data(), 3, 5.0F, 6.25F), 11.75F);
    EXPECT_EQ(pathXAtPosition(x.data(), 3, 5.0F, 2.0F), 10.0F);   // before the first sample
    EXPECT_EQ(pathXAtPosition(x.data(), 3, 5.0F, 7.0F), 11.0F);   // the last
    EXPECT_EQ(pathXAtPosition(x.data(), 3, 5.0F, 40.0F), 11.0F);  // beyond it
    EXPECT_EQ(pathXAtPosition(x.data(), 1, 5.0F, 5.7F), 10.0F);   // a path of one sample
}

#if CV_SIMD128

TEST(LatticePathSample, PathXOfFourPositionsGivesTheScalarBits)
{
    std::mt19937 rng(23);
    std::uniform_real_distribution<float> jitter(-0.6F, 0.6F);
    std::uniform_real_distribution<float> motion(-40.0F, 40.0F);
    std::uniform_int_distribution<int> length(1, 60);
    std::uniform_int_distribution<int> start(-70, 300);
    for (int trial = 0; trial < 20000; ++trial) {
        const int count = length(rng);
        std::vector<float> x(static_cast<size_t>(count) + 4);
        float at = 100.0F + 10.0F * jitter(rng);
        for (float& v : x) {
            v = at;
            at += jitter(rng);
        }
        const auto tFirst = static_cast<float>(start(rng));
        const float my = motion(rng);
        // Four consecutive image rows as the reading places them (one apart),
        // and, every fourth trial, positions near whole samples either side.
        const int y0 = start(rng);
        float positions[4];
        for (int k = 0; k < 4; ++k) {
            positions[k] = static_cast<float>(y0 + k) - my;
            if (trial % 4 == 3) {
                positions[k] = std::nextafter(tFirst + static_cast<float>(y0 % 50 + k),
                                              k % 2 == 0 ? -1e9F : 1e9F);
            }
        }
        float lanes[4];
        cv::v_store(lanes, pathXAtPositions(x.data(), count, tFirst, cv::v_load(positions)));
        for (int k = 0; k < 4; ++k) {
            const float expected = pathXAtPosition(x.data(), count, tFirst, positions[k]);
            ASSERT_EQ(std::bit_cast<std::uint32_t>(lanes[k]), std::bit_cast<std::uint32_t>(expected))
                << "trial " << trial << " lane " << k << " at " << positions[k];
        }
    }
}

TEST(LatticePathSample, BandExtremesOfFourRowsAsRowByRow)
{
    std::mt19937 rng(29);
    std::uniform_int_distribution<int> level(-3, 12);
    std::uniform_int_distribution<int> offset(0, 20);
    std::uniform_real_distribution<float> fine(-1.0F, 2.0F);
    std::vector<std::vector<float>> rowData(4, std::vector<float>(40));
    for (int trial = 0; trial < 20000; ++trial) {
        const int width = 4 + trial % 5;  // 4 to 8
        const float* rows[4];
        int starts[4];
        for (int k = 0; k < 4; ++k) {
            for (float& v : rowData[static_cast<size_t>(k)]) {
                // Coarse levels (ties, zeros) or fine values.
                v = trial % 2 == 0 ? 0.25F * static_cast<float>(level(rng)) : fine(rng);
            }
            rows[k] = rowData[static_cast<size_t>(k)].data();
            starts[k] = offset(rng);
        }
        cv::v_float32x4 best;
        cv::v_float32x4 least;
        bandExtremesOfFour(rows, starts, width, best, least);
        float hi[4];
        float lo[4];
        cv::v_store(hi, best);
        cv::v_store(lo, least);
        for (int k = 0; k < 4; ++k) {
            const float* band = rows[k] + starts[k];
            EXPECT_EQ(hi[k], *std::max_element(band, band + width)) << "trial " << trial << " row " << k;
            EXPECT_EQ(lo[k], *std::min_element(band, band + width)) << "trial " << trial << " row " << k;
        }
    }
}

#endif

}  // namespace
}  // namespace activelight::vision
