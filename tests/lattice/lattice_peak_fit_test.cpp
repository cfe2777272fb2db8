// The spot fits' arithmetic (lattice_peak_fit.h): the logarithm's error
// against the double logarithm over the range of positive normal floats, its
// vector form against the scalar one; the centroid across the path against
// the exact weighted mean.
#include "lattice_peak_fit.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace activelight::vision {
namespace {

// |fastLog(x) - ln x| in units of 1e-7 where |ln x| < 1, of 1e-7 |ln x|
// elsewhere.
double excess(float x)
{
    const double exact = std::log(static_cast<double>(x));
    const double error = std::abs(static_cast<double>(fastLog(x)) - exact);
    return error / (1e-7 * std::max(1.0, std::abs(exact)));
}

TEST(LatticeLog, ErrorBound)
{
    double worst = 0.0;
    // Every eighth float in [0.5, 2) (the reduced interval and both sides of
    // the sqrt(2) split).
    for (std::int32_t bits = std::bit_cast<std::int32_t>(0.5F); bits < std::bit_cast<std::int32_t>(2.0F); bits += 8) {
        worst = std::max(worst, excess(std::bit_cast<float>(bits)));
    }
    // Log-spaced over [1e-30, 1e30], and the spot scores' range (1e-3 up).
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> exponent(-30.0, 30.0);
    for (int i = 0; i < 200000; ++i) {
        worst = std::max(worst, excess(static_cast<float>(std::pow(10.0, exponent(rng)))));
    }
    for (float x = 1e-3F; x < 300.0F; x *= 1.0001F) {
        worst = std::max(worst, excess(x));
    }
    EXPECT_LE(worst, 1.0);
    // Exact where the reduction leaves nothing: ln 1 = 0.
    EXPECT_EQ(fastLog(1.0F), 0.0F);
}

TEST(LatticeLog, ClosestToLnOfAFewValues)
{
    for (const double x : {1e-3, 0.01, 0.3, 0.7071, 0.99, 1.01, 1.4142, 1.5, 2.0, 3.0, 10.0, 255.0, 1e6}) {
        EXPECT_NEAR(fastLog(static_cast<float>(x)), std::log(x), 1e-7 * std::max(1.0, std::abs(std::log(x)))) << x;
    }
}

#if CV_SIMD128
TEST(LatticeLog, VectorFormGivesTheScalarBits)
{
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> exponent(-20.0, 20.0);
    for (int i = 0; i < 100000; ++i) {
        float in[4];
        for (float& v : in) {
            v = static_cast<float>(std::pow(10.0, exponent(rng)));
        }
        float out[4];
        cv::v_store(out, fastLog(cv::v_load(in)));
        for (int lane = 0; lane < 4; ++lane) {
            ASSERT_EQ(std::bit_cast<std::uint32_t>(out[lane]), std::bit_cast<std::uint32_t>(fastLog(in[lane])))
                << in[lane];
        }
    }
}
#endif

// The exact centroid (double sums) of the weights max(0, (s - level) - cut3).
double exactCentroid(const std::vector<float>& row, int xLo, int xHi, float level, float cut3, double fallback)
{
    double sw = 0.0;
    double sx = 0.0;
    for (int x = xLo; x <= xHi; ++x) {
        const double w = std::max(0.0, static_cast<double>((row[static_cast<size_t>(x)] - level) - cut3));
        sw += w;
        sx += w * x;
    }
    return sw > 0.0 ? sx / sw : fallback;
}

TEST(LatticePeakCentroid, WithinAFewUnitsOfTheExactCentroid)
{
    std::mt19937 rng(21);
    std::uniform_real_distribution<float> unit(0.0F, 1.0F);
    std::vector<float> row(2100);
    int fallbacks = 0;
    for (int trial = 0; trial < 200000; ++trial) {
        const int width = 1 + trial % 9;  // 1 to 9 pixels: both the vector and the scalar spans
        const int xLo = static_cast<int>(unit(rng) * 2000.0F);
        const int xHi = xLo + width - 1;
        const float scale = trial % 3 == 0 ? 1.0F : 300.0F;
        for (int x = xLo; x <= xHi; ++x) {
            row[static_cast<size_t>(x)] = scale * unit(rng);
        }
        const float level = 0.1F * scale * unit(rng);
        const float cut3 = 0.3F * scale * unit(rng);
        const float got = spanCentroidX(row.data(), xLo, xHi, level, cut3, -1.0F);
        const double want = exactCentroid(row, xLo, xHi, level, cut3, -1.0);
        fallbacks += want < 0.0 ? 1 : 0;
        ASSERT_NEAR(got, want, 4e-7 * std::max(1.0, std::abs(want))) << "trial " << trial << " width " << width;
    }
    EXPECT_GT(fallbacks, 0);
}

TEST(LatticePeakCentroid, CountsEveryPixelOnce)
{
    // One pixel above the cut at each place of spans of 4 to 8 pixels: the
    // centroid is that pixel (the two loads overlap on the shorter spans).
    for (int width = 4; width <= 8; ++width) {
        for (int at = 0; at < width; ++at) {
            std::vector<float> row(32, 0.0F);
            row[static_cast<size_t>(10 + at)] = 5.0F;
            EXPECT_EQ(spanCentroidX(row.data(), 10, 10 + width - 1, 0.0F, 1.0F, -1.0F), static_cast<float>(10 + at))
                << width << " " << at;
        }
        // Equal weights: the middle of the span.
        std::vector<float> flat(32, 2.0F);
        EXPECT_FLOAT_EQ(spanCentroidX(flat.data(), 10, 10 + width - 1, 0.0F, 1.0F, -1.0F),
                        10.0F + 0.5F * static_cast<float>(width - 1));
        // Nothing above the cut: the fallback.
        EXPECT_EQ(spanCentroidX(flat.data(), 10, 10 + width - 1, 0.5F, 1.5F, 7.0F), 7.0F);
    }
}

}  // namespace
}  // namespace activelight::vision
