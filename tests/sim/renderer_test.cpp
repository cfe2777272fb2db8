// Photometry and determinism of rendered frames.
#include "activelight/sim/renderer.h"
#include "activelight/sim/rig.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

using namespace activelight;
using namespace activelight::sim;

namespace {

Scenario flat(Lighting lighting)
{
    Scenario s;
    s.surface = Surface::Indoor;
    s.lighting = lighting;
    s.speedKmh = 0.0;
    s.durationS = 1.0;
    s.vibration = 0.0;
    return s;
}

// Independent blob count: threshold the red channel, 8-connected components.
std::vector<cv::Point2d> blobs(const cv::Mat& bgr, int threshold)
{
    std::vector<cv::Mat> ch;
    cv::split(bgr, ch);
    cv::Mat mask = ch[2] > threshold, labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8);
    std::vector<cv::Point2d> out;
    for (int i = 1; i < n; ++i) {
        if (stats.at<int>(i, cv::CC_STAT_AREA) >= 2) {
            out.emplace_back(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
        }
    }
    return out;
}

std::vector<cv::Point2d> flatDots(const vision::RigCalibration& rig)
{
    std::vector<cv::Point2d> px;
    for (int i = 0; i < rig.rows * rig.cols; ++i) {
        cv::Vec3d g;
        cv::Point2d p;
        if (flatGroundHit(rig, i, g) && vision::projectToImage(rig, g, p)) {
            px.push_back(p);
        }
    }
    return px;
}

cv::Mat jpegRoundTrip(const cv::Mat& bgr, int quality)
{
    std::vector<uchar> buf;
    cv::imencode(".jpg", bgr, buf, {cv::IMWRITE_JPEG_QUALITY, quality});
    return cv::imdecode(buf, cv::IMREAD_COLOR);
}

// Mean red at the dots minus mean red half-way between columns, over the background level.
double spotContrast(const cv::Mat& bgr, const vision::RigCalibration& rig)
{
    const auto dots = flatDots(rig);
    double spot = 0, gap = 0;
    int n = 0;
    for (int r = 0; r < rig.rows; ++r) {
        for (int c = 0; c + 1 < rig.cols; ++c) {
            const cv::Point2d a = dots[static_cast<size_t>(r * rig.cols + c)];
            const cv::Point2d b = dots[static_cast<size_t>(r * rig.cols + c + 1)];
            const cv::Point2d m = 0.5 * (a + b);
            spot += bgr.at<cv::Vec3b>(cvRound(a.y), cvRound(a.x))[2];
            gap += bgr.at<cv::Vec3b>(cvRound(m.y), cvRound(m.x))[2];
            ++n;
        }
    }
    return (spot - gap) / std::max(1.0, gap);
}

double meanSaturationAtDots(const cv::Mat& bgr, const vision::RigCalibration& rig)
{
    cv::Mat hsv;
    cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
    double sum = 0;
    const auto dots = flatDots(rig);
    for (const auto& p : dots) {
        // a pixel off the saturated core, where the colour shows
        sum += hsv.at<cv::Vec3b>(cvRound(p.y) - 1, cvRound(p.x) + 1)[1];
    }
    return sum / static_cast<double>(dots.size());
}

}  // namespace

TEST(Renderer, DarkFlatSceneShows400SeparableSpotsAtTheRigPositions)
{
    Renderer r(flat(Lighting::Dark));
    const RenderedFrame f = r.render();
    const auto found = blobs(f.bgr, 130);
    EXPECT_EQ(found.size(), 400U);
    // Each blob sits on the closed-form flat-ground projection of one beam.
    const auto expected = flatDots(r.rig());
    ASSERT_EQ(expected.size(), 400U);
    int matched = 0;
    for (const auto& e : expected) {
        double best = 1e9;
        for (const auto& b : found) {
            best = std::min(best, cv::norm(b - e));
        }
        matched += best < 0.6 ? 1 : 0;
    }
    EXPECT_GE(matched, 396);
    // Still separable after the thesis' default compression (30 -> quality 70).
    EXPECT_EQ(blobs(jpegRoundTrip(f.bgr, 70), 130).size(), 400U);
}

TEST(Renderer, DaylightLowersSpotContrast)
{
    Renderer dark(flat(Lighting::Dark));
    Renderer day(flat(Lighting::Daylight));
    const double cDark = spotContrast(dark.render().bgr, dark.rig());
    const double cDay = spotContrast(day.render().bgr, day.rig());
    EXPECT_GT(cDark, 2.0);
    EXPECT_GT(cDay, 0.0);  // still there, just weak
    EXPECT_LT(cDay, 0.25 * cDark);
}

TEST(Renderer, FullCompressionDegradesTheImage)
{
    Scenario s = flat(Lighting::Neon);
    s.camera.noise = 0.0;  // compare compression artefacts, not sensor noise
    Renderer r(s);
    const cv::Mat f = r.render().bgr;
    const double err70 = cv::norm(f, jpegRoundTrip(f, 70), cv::NORM_L1) / static_cast<double>(f.total());
    const double err1 = cv::norm(f, jpegRoundTrip(f, 1), cv::NORM_L1) / static_cast<double>(f.total());
    EXPECT_GT(err1, 1.3 * err70);
    EXPECT_LT(blobs(jpegRoundTrip(f, 1), 140).size(), 360U);
}

TEST(Renderer, ColourLevelTenDesaturates)
{
    Scenario s = flat(Lighting::Neon);
    Renderer full(s);
    s.camera.colourLevel = 10;
    Renderer grey(s);
    const double satFull = meanSaturationAtDots(full.render().bgr, full.rig());
    const double satGrey = meanSaturationAtDots(grey.render().bgr, grey.rig());
    EXPECT_GT(satFull, 50.0);
    EXPECT_LT(satGrey, 0.2 * satFull);
}

TEST(Renderer, SameScenarioAndSeedGiveSameBytes)
{
    Scenario s;
    s.surface = Surface::MudRock;
    s.lighting = Lighting::Neon;
    s.obstacle.type = ObstacleType::Cylinder;
    s.obstacle.distanceM = 3.2;
    s.camera.motionBlur = true;
    Renderer a(s), b(s);
    s.seed = 2;
    Renderer c(s);
    bool differs = false;
    for (int i = 0; i < 6; ++i) {
        a.advance(0.2);
        b.advance(0.2);
        c.advance(0.2);
        const RenderedFrame fa = a.render(), fb = b.render(), fc = c.render();
        EXPECT_EQ(cv::norm(fa.bgr, fb.bgr, cv::NORM_INF), 0.0) << "frame " << i;
        std::vector<uchar> ja, jb;
        cv::imencode(".jpg", fa.bgr, ja, {cv::IMWRITE_JPEG_QUALITY, 70});
        cv::imencode(".jpg", fb.bgr, jb, {cv::IMWRITE_JPEG_QUALITY, 70});
        EXPECT_EQ(ja, jb);
        EXPECT_EQ(fa.truth.obstacle, fb.truth.obstacle);
        differs = differs || cv::norm(fa.bgr, fc.bgr, cv::NORM_INF) > 0.0;
    }
    EXPECT_TRUE(differs);
}

TEST(Renderer, VibrationMovesThePatternMoreWhenFasterAndRougher)
{
    auto spread = [](Surface surface, double kmh) {
        Scenario s;
        s.surface = surface;
        s.speedKmh = kmh;
        s.durationS = 100.0;
        const int n = 40;
        // Spread of one dot's image row over time.
        Renderer q(s);
        std::vector<double> ys;
        for (int i = 0; i < n; ++i) {
            q.advance(0.2);
            ys.push_back(q.render().beams[210].pixel.y);
        }
        double mean = 0;
        for (double y : ys) {
            mean += y / n;
        }
        double var = 0;
        for (double y : ys) {
            var += (y - mean) * (y - mean) / n;
        }
        return std::sqrt(var);
    };
    const double slowRoad = spread(Surface::Road, 2.0);
    const double fastRock = spread(Surface::MudRock, 10.0);
    EXPECT_GT(slowRoad, 0.05);
    EXPECT_GT(fastRock, 3.0 * slowRoad);
}
