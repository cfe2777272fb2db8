// The lattice detector's run-time kernel choice (lattice_simd.h): the AVX2
// kernels give the same bits as the baseline ones, kernel by kernel and for
// the detector's whole answer; ACTIVELIGHT_LATTICE_SIMD values are parsed.
#include "activelight/vision/detector.h"
#include "activelight/vision/lattice.h"
#include "lattice_select.h"
#include "lattice_simd.h"
#include "synthetic_scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace activelight::vision {
namespace {

// Selects a kernel set for one scope.
class SimdScope {
public:
    explicit SimdScope(LatticeSimd simd) : before_(setLatticeSimd(simd)) {}
    ~SimdScope() { setLatticeSimd(before_); }
    SimdScope(const SimdScope&) = delete;
    SimdScope& operator=(const SimdScope&) = delete;

private:
    LatticeSimd before_;
};

bool sameBits(float a, float b)
{
    return std::memcmp(&a, &b, sizeof a) == 0;
}

std::vector<float> scoredRow(LatticeSimd simd, const SpotScorer& scorer, const std::uint8_t* pixels, int count)
{
    const SimdScope scope(simd);
    std::vector<float> row(static_cast<size_t>(count) + 1, -1234.5F);
    scoreRow(scorer, pixels, count, row.data());
    return row;
}

TEST(LatticeSimd, SelectsWhatTheCpuRuns)
{
    {
        const SimdScope scope(LatticeSimd::kAvx2);
        EXPECT_EQ(latticeSimd(), latticeAvx2Available() ? LatticeSimd::kAvx2 : LatticeSimd::kBaseline);
    }
    const SimdScope scope(LatticeSimd::kBaseline);
    EXPECT_EQ(latticeSimd(), LatticeSimd::kBaseline);
}

TEST(LatticeSimd, EnvironmentValuesAreParsed)
{
    LatticeSimd simd = LatticeSimd::kAvx2;
    ASSERT_TRUE(parseLatticeSimd("baseline", true, simd));
    EXPECT_EQ(simd, LatticeSimd::kBaseline);
    ASSERT_TRUE(parseLatticeSimd("avx2", true, simd));
    EXPECT_EQ(simd, LatticeSimd::kAvx2);
    ASSERT_TRUE(parseLatticeSimd("avx2", false, simd));
    EXPECT_EQ(simd, LatticeSimd::kBaseline);  // asked for, not available
    ASSERT_TRUE(parseLatticeSimd("auto", true, simd));
    EXPECT_EQ(simd, LatticeSimd::kAvx2);
    ASSERT_TRUE(parseLatticeSimd("", false, simd));
    EXPECT_EQ(simd, LatticeSimd::kBaseline);
    simd = LatticeSimd::kAvx2;
    EXPECT_FALSE(parseLatticeSimd("sse9", true, simd));
    EXPECT_FALSE(parseLatticeSimd("Baseline", true, simd));
    EXPECT_EQ(simd, LatticeSimd::kAvx2);  // left alone
}

// Every length (SIMD blocks, the overlapping last block, scalar rows), any
// start within a pixel row, scorers of any sign (also zero and negative
// zero weights), red clipped at random and at 250 exactly: the kernels'
// scores have the scalar score's bits and nothing is written past the row.
TEST(LatticeSimd, ScoreRowKernelsGiveTheScalarBits)
{
    const std::vector<SpotScorer> scorers{defaultSpotScorer(),
                                          SpotScorer{cv::Vec3f(0.013F, -0.0071F, 0.0093F), -0.77F},
                                          SpotScorer{cv::Vec3f(-0.004F, 0.021F, 0.0052F), 0.31F},
                                          SpotScorer{cv::Vec3f(0.0F, -0.0F, 0.02F), -0.0F},
                                          SpotScorer{cv::Vec3f(-0.5F, -0.5F, 1.0F), -3.0F}};
    std::mt19937 rng(41);
    std::uniform_int_distribution<int> byte(0, 255);
    std::uniform_int_distribution<int> high(245, 255);
    constexpr int kMax = 90;
    std::vector<std::uint8_t> pixels(3 * (kMax + 7));
    for (size_t i = 0; i < pixels.size(); ++i) {
        const bool red = i % 3 == 2;
        pixels[i] = static_cast<std::uint8_t>(red && i % 4 == 1 ? high(rng) : byte(rng));
    }
    pixels[3 * 20 + 2] = 250;
    for (const SpotScorer& scorer : scorers) {
        for (int start = 0; start < 7; start += 3) {
            const std::uint8_t* row = pixels.data() + 3 * start;
            for (int count = 0; count <= kMax; ++count) {
                const std::vector<float> base = scoredRow(LatticeSimd::kBaseline, scorer, row, count);
                const std::vector<float> avx2 = scoredRow(LatticeSimd::kAvx2, scorer, row, count);
                for (int x = 0; x < count; ++x) {
                    const float scalar = scorer.score(row + 3 * x);
                    const auto ux = static_cast<size_t>(x);
                    ASSERT_TRUE(sameBits(base[ux], scalar)) << "baseline, count " << count << " x " << x;
                    ASSERT_TRUE(sameBits(avx2[ux], scalar)) << "avx2, count " << count << " x " << x;
                }
                EXPECT_EQ(base[static_cast<size_t>(count)], -1234.5F);
                EXPECT_EQ(avx2[static_cast<size_t>(count)], -1234.5F);
            }
        }
    }
}

// The AVX2 centroid sums over whole blocks plus the scalar rest of the row
// equal the pixel-by-pixel sums, for each sampling step and grid origin.
TEST(LatticeSimd, CentroidRowEqualsPixelByPixelSums)
{
    if (!latticeAvx2Available()) {
        GTEST_SKIP() << "the CPU has no AVX2";
    }
    std::mt19937 rng(43);
    std::uniform_real_distribution<float> score(-0.5F, 2.0F);
    std::vector<float> scores(200);
    for (float& s : scores) {
        s = score(rng);
    }
    constexpr float kFloor = 0.35F;
    for (const int step : {1, 2, 4}) {
        for (int x0 = 0; x0 < 9; ++x0) {
            for (int x1 = x0; x1 <= 200; x1 += 13) {
                const int y = 17 + x1;
                double sums[3] = {0.0, 0.0, 0.0};
                int x = avx2::centroidRow(scores.data(), x0, x1, y, step, kFloor, sums);
                ASSERT_EQ((x - x0) % 8, 0);
                ASSERT_LE(x1 - x, 7);
                for (; x < x1; x += step) {
                    const float v = scores[static_cast<size_t>(x)] - kFloor;
                    if (v > 0.0F) {
                        sums[0] += v;
                        sums[1] += v * x;
                        sums[2] += v * y;
                    }
                }
                double expected[3] = {0.0, 0.0, 0.0};
                for (int k = x0; k < x1; k += step) {
                    const float v = scores[static_cast<size_t>(k)] - kFloor;
                    if (v > 0.0F) {
                        expected[0] += v;
                        expected[1] += v * k;
                        expected[2] += v * y;
                    }
                }
                for (int i = 0; i < 3; ++i) {
                    ASSERT_EQ(sums[i], expected[i]) << "step " << step << " x0 " << x0 << " x1 " << x1 << " sum " << i;
                }
            }
        }
    }
}

// The AVX2 Cauchy weights equal the scalar expression per dot (every count
// 0-40 for the four-wide blocks and the rest), and robustTranslation gives
// the same bits on both kernel sets.
TEST(LatticeSimd, CauchyWeightsAndRobustTranslationAgree)
{
    std::mt19937 rng(47);
    std::normal_distribution<float> offset(0.0F, 2.0F);
    std::uniform_real_distribution<float> weight(0.1F, 4.0F);
    if (latticeAvx2Available()) {
        std::vector<float> dx(40);
        std::vector<float> dy(40);
        std::vector<float> wk(40);
        for (size_t i = 0; i < dx.size(); ++i) {
            dx[i] = offset(rng);
            dy[i] = offset(rng);
            wk[i] = weight(rng);
        }
        const float tx = 0.37F;
        const float ty = -1.21F;
        const double h2 = 1.3 * 1.3;
        for (size_t m = 0; m <= dx.size(); ++m) {
            std::vector<double> w(m + 1, -7.0);
            avx2::cauchyWeights(dx.data(), dy.data(), wk.data(), m, tx, ty, h2, w.data());
            for (size_t k = 0; k < m; ++k) {
                const double rx = dx[k] - tx;
                const double ry = dy[k] - ty;
                ASSERT_EQ(w[k], wk[k] / (1.0 + (rx * rx + ry * ry) / h2)) << "m " << m << " k " << k;
            }
            EXPECT_EQ(w[m], -7.0);  // nothing written past m
        }
    }
    for (const size_t n : {3U, 7U, 57U, 400U}) {
        std::vector<cv::Point2f> reference;
        std::vector<cv::Point2f> measured;
        std::vector<float> weights;
        for (size_t i = 0; i < n; ++i) {
            reference.emplace_back(static_cast<float>(i % 20) * 14.0F, static_cast<float>(i / 20) * 6.0F);
            const bool outlier = i % 9 == 4;
            measured.push_back(reference.back() + cv::Point2f(1.7F + 0.05F * offset(rng), -0.8F + 0.05F * offset(rng)) +
                               (outlier ? cv::Point2f(0.0F, 7.0F) : cv::Point2f(0.0F, 0.0F)));
            weights.push_back(i % 11 == 5 ? 0.0F : weight(rng));
        }
        cv::Point2f results[2];
        for (const LatticeSimd simd : {LatticeSimd::kBaseline, LatticeSimd::kAvx2}) {
            const SimdScope scope(simd);
            const auto t = robustTranslation(reference, measured, weights, 1.0F);
            ASSERT_TRUE(t.has_value());
            results[simd == LatticeSimd::kAvx2 ? 1 : 0] = *t;
        }
        EXPECT_TRUE(sameBits(results[0].x, results[1].x) && sameBits(results[0].y, results[1].y)) << "n " << n;
        EXPECT_NEAR(results[0].x, 1.7F, 0.2F);
        EXPECT_NEAR(results[0].y, -0.8F, 0.2F);
    }
}

struct Answers {
    std::vector<Detection> detections;
};

// Calibrates and runs the detector with one kernel set on frames like the
// benchmark's (JPEG, shaken, rough ground, boxes, one with saturated spots).
Answers runDetector(LatticeSimd simd, int width)
{
    const SimdScope scope(simd);
    const RigCalibration rig = test::makeRig(width, width * 3 / 4);
    auto created = createDetector("lattice");
    EXPECT_TRUE(created.hasValue());
    auto detector = std::move(*created);
    EXPECT_TRUE(detector->setRigCalibration(rig).isOk());
    std::vector<cv::Mat> calibration;
    for (int i = 0; i < 8; ++i) {
        test::RenderOptions o;
        o.seed = 500U + static_cast<unsigned>(i);
        o.jpegQuality = 70;
        calibration.push_back(test::renderScene(rig, test::flatGround(), o));
    }
    const Status status = detector->calibrate(calibration);
    EXPECT_TRUE(status.isOk()) << status.message();
    Answers out;
    for (int i = 0; i < 6; ++i) {
        test::RenderOptions o;
        o.seed = 600U + static_cast<unsigned>(i);
        o.jpegQuality = 70;
        o.spotGain = i == 4 ? 3.0 : 1.0;
        o.shift = cv::Point2f(3.0F * std::sin(0.9F * static_cast<float>(i)), 3.0F * std::cos(1.7F * static_cast<float>(i)));
        auto field = test::withRoughness(test::flatGround(), 0.01, static_cast<unsigned>(i));
        if (i % 3 == 2) {
            field = test::withBox(field, 2.5, 2.8, -0.2, 0.1, 0.15);
        }
        out.detections.push_back(detector->detect(test::renderScene(rig, field, o)));
    }
    return out;
}

void expectSameBits(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b, const char* what)
{
    ASSERT_EQ(a.size(), b.size()) << what;
    for (size_t i = 0; i < a.size(); ++i) {
        ASSERT_TRUE(sameBits(a[i].x, b[i].x) && sameBits(a[i].y, b[i].y)) << what << " " << i;
    }
}

TEST(LatticeSimd, DetectorAnswersAreTheSameOnBothKernelSets)
{
    if (!latticeAvx2Available()) {
        GTEST_SKIP() << "the CPU has no AVX2";
    }
    for (const int width : {320, 640}) {
        const Answers base = runDetector(LatticeSimd::kBaseline, width);
        const Answers avx2 = runDetector(LatticeSimd::kAvx2, width);
        ASSERT_EQ(base.detections.size(), avx2.detections.size());
        int obstacles = 0;
        for (size_t f = 0; f < base.detections.size(); ++f) {
            SCOPED_TRACE(testing::Message() << "width " << width << " frame " << f);
            const Detection& a = base.detections[f];
            const Detection& b = avx2.detections[f];
            ASSERT_TRUE(a.ready);
            EXPECT_EQ(a.obstacle, b.obstacle);
            obstacles += a.obstacle ? 1 : 0;
            EXPECT_EQ(a.kind, b.kind);
            EXPECT_TRUE(sameBits(a.confidence, b.confidence));
            ASSERT_EQ(a.distanceM.has_value(), b.distanceM.has_value());
            if (a.distanceM) {
                EXPECT_TRUE(sameBits(*a.distanceM, *b.distanceM));
            }
            EXPECT_EQ(a.side, b.side);
            ASSERT_EQ(a.regions.size(), b.regions.size());
            for (size_t r = 0; r < a.regions.size(); ++r) {
                EXPECT_TRUE(sameBits(a.regions[r].x, b.regions[r].x) && sameBits(a.regions[r].y, b.regions[r].y) &&
                            sameBits(a.regions[r].width, b.regions[r].width) &&
                            sameBits(a.regions[r].height, b.regions[r].height));
            }
            EXPECT_TRUE(sameBits(a.pose.shift.x, b.pose.shift.x) && sameBits(a.pose.shift.y, b.pose.shift.y));
            EXPECT_TRUE(sameBits(a.pose.center.x, b.pose.center.x) && sameBits(a.pose.center.y, b.pose.center.y));
            ASSERT_EQ(a.dots.height.size(), 400U);
            ASSERT_EQ(a.dots.height.size(), b.dots.height.size());
            for (size_t i = 0; i < a.dots.height.size(); ++i) {
                ASSERT_TRUE(sameBits(a.dots.height[i], b.dots.height[i])) << "dot " << i;
            }
            EXPECT_EQ(a.dots.state, b.dots.state);
            EXPECT_EQ(a.dots.hazard, b.dots.hazard);
            expectSameBits(a.dots.reference, b.dots.reference, "reference");
            expectSameBits(a.dots.measured, b.dots.measured, "measured");
        }
        EXPECT_GE(obstacles, 1) << "the boxes are part of the comparison";
    }
}


// nthSmallest against std::nth_element on a copy, bit for bit, on every
// rank: uniform, clustered (the translation's offsets), few distinct values
// with both zeros, sorted, reversed, all equal, NaN at random places; the
// input is left as it was.
TEST(LatticeSelect, NthSmallestGivesNthElementsBits)
{
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> uniform(-3.0F, 3.0F);
    std::normal_distribution<float> clustered(1.25F, 0.02F);
    const float few[] = {-0.0F, 0.0F, 0.5F, -0.5F, 1.0F, 0.0F, -0.0F};
    auto bits = [](float v) {
        std::uint32_t b = 0;
        std::memcpy(&b, &v, sizeof b);
        return b;
    };
    std::vector<float> scratch;
    int checked = 0;
    int zeros = 0;
    for (int shape = 0; shape < 7; ++shape) {
        for (const int length : {1, 2, 3, 5, 8, 15, 16, 17, 31, 33, 64, 100, 257, 401}) {
            const auto n = static_cast<size_t>(length);
            for (int trial = 0; trial < 6; ++trial) {
                std::vector<float> values(n);
                for (size_t i = 0; i < n; ++i) {
                    switch (shape) {
                    case 0: values[i] = uniform(rng); break;
                    case 1: values[i] = clustered(rng); break;
                    case 2: values[i] = few[rng() % 7]; break;
                    case 3: values[i] = static_cast<float>(i) * 0.25F - 2.0F; break;
                    case 4: values[i] = 9.0F - static_cast<float>(i); break;
                    case 5: values[i] = trial % 2 == 0 ? 0.75F : -0.0F; break;
                    default:
                        values[i] = rng() % 9 == 0 ? std::numeric_limits<float>::quiet_NaN() : uniform(rng);
                        break;
                    }
                }
                const std::vector<float> before = values;
                const size_t step = n > 40 ? n / 13 : 1;
                for (size_t k = 0; k < n; k += step) {
                    std::vector<float> copy = values;
                    std::nth_element(copy.begin(), copy.begin() + static_cast<long>(k), copy.end());
                    const float got = nthSmallest(values, k, scratch);
                    ASSERT_EQ(bits(got), bits(copy[k])) << "shape " << shape << " n " << n << " k " << k;
                    zeros += copy[k] == 0.0F ? 1 : 0;
                    ++checked;
                }
                for (size_t i = 0; i < n; ++i) {
                    ASSERT_EQ(bits(values[i]), bits(before[i]));
                }
            }
        }
    }
    EXPECT_GT(checked, 3000);
    EXPECT_GT(zeros, 100);
}

}  // namespace
}  // namespace activelight::vision
