// Spot scoring and sub-pixel centroids on synthetic Gaussian spots.
#include "activelight/vision/lattice.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>

namespace activelight::vision {
namespace {

cv::Mat spotImage(const std::vector<cv::Point2f>& centres, double sigma, double noise, cv::Vec3f colour,
                  unsigned seed)
{
    cv::Mat img(120, 160, CV_32FC3, cv::Scalar(30, 35, 40));
    for (int y = 0; y < img.rows; ++y) {
        for (int x = 0; x < img.cols; ++x) {
            for (const auto& c : centres) {
                const double d2 = (x - c.x) * (x - c.x) + (y - c.y) * (y - c.y);
                img.at<cv::Vec3f>(y, x) += colour * static_cast<float>(std::exp(-d2 / (2 * sigma * sigma)));
            }
        }
    }
    if (noise > 0) {
        cv::Mat n(img.size(), CV_32FC3);
        cv::RNG rng(seed);
        rng.fill(n, cv::RNG::NORMAL, 0.0, noise);
        img += n;
    }
    cv::Mat out;
    img.convertTo(out, CV_8UC3);
    return out;
}

std::vector<cv::Point2f> randomCentres(unsigned seed, int n)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> ux(10.0F, 150.0F);
    std::uniform_real_distribution<float> uy(10.0F, 110.0F);
    std::vector<cv::Point2f> out;
    while (static_cast<int>(out.size()) < n) {
        const cv::Point2f p(ux(rng), uy(rng));
        bool apart = true;
        for (const auto& q : out) {
            apart = apart && std::hypot(p.x - q.x, p.y - q.y) > 14.0F;
        }
        if (apart) {
            out.push_back(p);
        }
    }
    return out;
}

TEST(LatticeSpots, CentroidIsSubPixelWithoutNoise)
{
    const auto centres = randomCentres(3, 30);
    // Grey-level float rendering then 8-bit quantisation: the only error source.
    const cv::Mat img = spotImage(centres, 1.2, 0.0, cv::Vec3f(40, 40, 200), 1);
    float worst = 0.0F;
    for (const auto& c : centres) {
        const auto found = refineCentroid(img, defaultSpotScorer(), c + cv::Point2f(0.8F, -0.7F), 3, 5.0F);
        ASSERT_TRUE(found.has_value());
        worst = std::max(worst, std::hypot(found->center.x - c.x, found->center.y - c.y));
    }
    EXPECT_LE(worst, 0.1F);
}

TEST(LatticeSpots, CentroidStaysAccurateWithNoise)
{
    const auto centres = randomCentres(5, 30);
    const cv::Mat img = spotImage(centres, 1.2, 3.0, cv::Vec3f(40, 40, 200), 2);
    double sum = 0.0;
    for (const auto& c : centres) {
        const auto found = refineCentroid(img, defaultSpotScorer(), c, 3, 5.0F);
        ASSERT_TRUE(found.has_value());
        sum += std::hypot(found->center.x - c.x, found->center.y - c.y);
    }
    EXPECT_LE(sum / static_cast<double>(centres.size()), 0.25);
}

TEST(LatticeSpots, CentroidRejectsEmptyWindow)
{
    const cv::Mat img = spotImage({}, 1.2, 2.0, cv::Vec3f(40, 40, 200), 3);
    EXPECT_FALSE(refineCentroid(img, defaultSpotScorer(), cv::Point2f(50, 50), 3, 20.0F).has_value());
    EXPECT_FALSE(refineCentroid(img, defaultSpotScorer(), cv::Point2f(1, 1), 3, 0.0F).has_value());
}

TEST(LatticeSpots, FindsAllSpotsAndLearnsScorer)
{
    const auto centres = randomCentres(7, 25);
    const cv::Mat img = spotImage(centres, 1.2, 2.0, cv::Vec3f(40, 40, 200), 4);
    const auto spots = findSpots(img, defaultSpotScorer());
    EXPECT_EQ(spots.size(), centres.size());
    std::vector<cv::Point2f> found;
    for (const auto& s : spots) {
        found.push_back(s.center);
    }
    const SpotScorer learned = learnSpotScorer(img, found);
    // Normalised: background about 0, spot centres about 1.
    const cv::Vec3b background = img.at<cv::Vec3b>(5, 5);
    EXPECT_NEAR(learned.score(&background[0]), 0.0F, 0.3F);
    EXPECT_GT(learned.weights[2], 0.0F);
}

TEST(LatticeSpots, DesaturatedSpotsAreStillFound)
{
    const auto centres = randomCentres(9, 25);
    // Colour level 10: the spots are almost grey, only brighter.
    const cv::Mat img = spotImage(centres, 1.2, 2.0, cv::Vec3f(60, 60, 75), 5);
    const auto first = findSpots(img, defaultSpotScorer());
    std::vector<cv::Point2f> found;
    for (const auto& s : first) {
        found.push_back(s.center);
    }
    const SpotScorer learned = learnSpotScorer(img, found);
    EXPECT_EQ(findSpots(img, learned).size(), centres.size());
}

TEST(LatticeSpots, SaturatedWhiteCoreScoresHigh)
{
    const cv::Mat img = spotImage(randomCentres(11, 25), 1.2, 2.0, cv::Vec3f(40, 40, 200), 6);
    const auto spots = findSpots(img, defaultSpotScorer());
    std::vector<cv::Point2f> found;
    for (const auto& s : spots) {
        found.push_back(s.center);
    }
    const SpotScorer learned = learnSpotScorer(img, found);
    const cv::Vec3b white(255, 255, 255);
    const cv::Vec3b red(40, 40, 230);
    EXPECT_GE(learned.score(&white[0]), 0.5F * learned.score(&red[0]));
}

TEST(LatticeSpots, ScoreRowEqualsScalarScore)
{
    // Learned scorers have any signs; saturated red (>= 250) takes the
    // white-core branch. Every length covers the SIMD body and the tail.
    const std::vector<SpotScorer> scorers{defaultSpotScorer(), SpotScorer{cv::Vec3f(0.013F, -0.0071F, 0.0093F), -0.77F},
                                          SpotScorer{cv::Vec3f(-0.004F, 0.021F, 0.0052F), 0.31F}};
    std::mt19937 rng(17);
    std::uniform_int_distribution<int> byte(0, 255);
    std::uniform_int_distribution<int> high(245, 255);
    std::vector<std::uint8_t> pixels(3 * 70);
    for (size_t i = 0; i < pixels.size(); ++i) {
        pixels[i] = static_cast<std::uint8_t>(i % 3 == 2 && i % 2 == 0 ? high(rng) : byte(rng));
    }
    for (const SpotScorer& scorer : scorers) {
        for (int count = 0; count <= 70; ++count) {
            std::vector<float> row(static_cast<size_t>(count) + 1, -1234.5F);
            scoreRow(scorer, pixels.data(), count, row.data());
            for (int x = 0; x < count; ++x) {
                ASSERT_EQ(row[static_cast<size_t>(x)], scorer.score(pixels.data() + 3 * x)) << "count " << count << " x " << x;
            }
            EXPECT_EQ(row[static_cast<size_t>(count)], -1234.5F);  // nothing written past the row
        }
    }
}

TEST(LatticeSpots, ScoreRowEqualsScalarScoreWhereOneRedIsClipped)
{
    // Most 16-pixel blocks of a frame have no clipped red (< 250) and take the
    // linear score alone; one clipped red anywhere in a block (also at 250
    // exactly) needs the white-core branch for that pixel.
    const SpotScorer scorer{cv::Vec3f(0.013F, 0.0171F, 0.0093F), -0.77F};
    std::mt19937 rng(23);
    std::uniform_int_distribution<int> byte(0, 255);
    std::uniform_int_distribution<int> unclipped(0, 249);
    constexpr int kCount = 53;
    for (int clipped = -1; clipped < kCount; ++clipped) {
        std::vector<std::uint8_t> pixels(3 * kCount);
        for (int x = 0; x < kCount; ++x) {
            pixels[static_cast<size_t>(3 * x)] = static_cast<std::uint8_t>(byte(rng));
            pixels[static_cast<size_t>(3 * x + 1)] = static_cast<std::uint8_t>(byte(rng));
            pixels[static_cast<size_t>(3 * x + 2)] = static_cast<std::uint8_t>(unclipped(rng));
        }
        if (clipped >= 0) {
            pixels[static_cast<size_t>(3 * clipped + 2)] = static_cast<std::uint8_t>(clipped % 2 == 0 ? 250 : 253);
        }
        std::vector<float> row(kCount, -1234.5F);
        scoreRow(scorer, pixels.data(), kCount, row.data());
        for (int x = 0; x < kCount; ++x) {
            ASSERT_EQ(row[static_cast<size_t>(x)], scorer.score(pixels.data() + 3 * x)) << "clipped " << clipped << " x " << x;
        }
    }
}

TEST(LatticeSpots, RobustTranslationIgnoresOutliers)
{
    std::vector<cv::Point2f> ref;
    std::vector<cv::Point2f> meas;
    std::vector<float> w;
    for (int i = 0; i < 50; ++i) {
        ref.emplace_back(static_cast<float>(i), static_cast<float>(2 * i));
        const bool outlier = i % 5 == 0;
        meas.push_back(ref.back() + cv::Point2f(1.5F, -2.25F) + (outlier ? cv::Point2f(0.0F, 9.0F) : cv::Point2f(0, 0)));
        w.push_back(1.0F);
    }
    const auto t = robustTranslation(ref, meas, w, 1.0F);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(t->x, 1.5F, 0.05F);
    EXPECT_NEAR(t->y, -2.25F, 0.2F);
}

}  // namespace
}  // namespace activelight::vision
