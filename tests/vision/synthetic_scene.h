// Test helper: draws the laser dot matrix on a dark, textured ground, with a
// box (a block of dots displaced upward), a trench (dots missing or displaced
// down), vibration (the whole pattern shifted) and sensor noise.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <vector>

namespace activelight::vision::testing {

struct Block {
    int row0 = 0;
    int row1 = -1;  // inclusive; row1 < row0 means none
    int col0 = 0;
    int col1 = -1;
    float dy = 0.0F;       // displacement in spot spacings (negative = up)
    bool missing = false;  // dots vanish instead of moving
    bool contains(int r, int c) const { return r >= row0 && r <= row1 && c >= col0 && c <= col1; }
};

struct Scene {
    cv::Size size{320, 240};
    int rows = 20;
    int cols = 20;
    cv::Point2f shift{0.0F, 0.0F};  // vibration, pixels
    Block block;
    bool whiteCores = true;
    double noise = 4.0;             // Gaussian sensor noise, grey levels
    std::uint64_t seed = 1;
};

// Centre of dot (r, c) on flat ground: far rows (r = 0) at the top, denser.
inline cv::Point2f dotCentre(const Scene& s, int r, int c)
{
    const float t = static_cast<float>(r) / static_cast<float>(s.rows - 1);
    const float h = static_cast<float>(s.size.height);
    const float w = static_cast<float>(s.size.width);
    const float y = h * (0.25F + 0.62F * t * (0.8F + 0.2F * t));
    const float halfWidth = w * (0.26F + 0.16F * t);
    const float u = static_cast<float>(c) / static_cast<float>(s.cols - 1) - 0.5F;
    return {w * 0.5F + 2.0F * u * halfWidth, y};
}

inline float rowSpacing(const Scene& s, int r)
{
    const int r1 = r + 1 < s.rows ? r + 1 : r - 1;
    return std::abs(dotCentre(s, r1, 0).y - dotCentre(s, r, 0).y);
}

inline cv::Mat render(const Scene& s)
{
    cv::Mat img(s.size, CV_8UC3);
    cv::RNG rng(s.seed);
    // Ground: dark brownish texture that is stable between frames.
    cv::Mat texture(s.size / 8, CV_8UC3);
    cv::RNG fixed(12345);
    fixed.fill(texture, cv::RNG::UNIFORM, cv::Scalar(25, 30, 38), cv::Scalar(45, 55, 65));
    cv::resize(texture, img, s.size, 0, 0, cv::INTER_LINEAR);
    for (int r = 0; r < s.rows; ++r) {
        for (int c = 0; c < s.cols; ++c) {
            cv::Point2f p = dotCentre(s, r, c) + s.shift;
            if (s.block.contains(r, c)) {
                if (s.block.missing) {
                    continue;
                }
                p.y += s.block.dy * rowSpacing(s, r);
            }
            const float t = static_cast<float>(r) / static_cast<float>(s.rows - 1);
            const int radius = t < 0.5F ? 2 : 3;
            const cv::Point centre(cvRound(p.x * 16.0F), cvRound(p.y * 16.0F));
            cv::circle(img, centre, radius * 16, cv::Scalar(40, 40, 230), cv::FILLED, cv::LINE_AA, 4);
            if (s.whiteCores && radius >= 3) {
                cv::circle(img, centre, 16, cv::Scalar(250, 250, 255), cv::FILLED, cv::LINE_AA, 4);
            }
        }
    }
    if (s.noise > 0.0) {
        cv::Mat n(s.size, CV_16SC3);
        rng.fill(n, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(s.noise));
        cv::Mat wide;
        img.convertTo(wide, CV_16SC3);
        wide += n;
        wide.convertTo(img, CV_8UC3);
    }
    return img;
}

// Flat-ground calibration frames with independent noise.
inline std::vector<cv::Mat> calibrationFrames(Scene s, int n = 10)
{
    std::vector<cv::Mat> frames;
    for (int i = 0; i < n; ++i) {
        s.seed = 1000 + static_cast<std::uint64_t>(i);
        frames.push_back(render(s));
    }
    return frames;
}

inline Scene flat() { return {}; }

inline Scene box()
{
    Scene s;
    s.block = {2, 6, 7, 12, -0.7F, false};
    return s;
}

inline Scene trench()
{
    Scene s;
    s.block = {9, 13, 6, 13, 0.0F, true};
    return s;
}

inline Scene shifted(Scene s, cv::Point2f by)
{
    s.shift = by;
    return s;
}

}  // namespace activelight::vision::testing
