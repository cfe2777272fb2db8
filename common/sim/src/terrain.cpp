// Procedural ground: hashed lattice noise octaves (smooth across windows),
// per-surface height and albedo recipes, red distractors and level cells.
#include "activelight/sim/terrain.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace activelight::sim {

namespace {

constexpr double kHeightStep = 0.01;  // metres between height samples
constexpr double kMaxRoughness = 0.07; // |roughness| stays below the 0.08 m obstacle threshold

std::uint64_t mix64(std::uint64_t z)
{
    z += 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

// Per-sample white noise in [-1, 1], aligned to the world sample grid.
void addWhiteNoise(cv::Mat& dst, double x0, double y0, double step, std::uint32_t seed, float amplitude)
{
    const auto i0 = static_cast<std::int64_t>(std::llround(x0 / step));
    const auto j0 = static_cast<std::int64_t>(std::llround(y0 / step));
    for (int j = 0; j < dst.rows; ++j) {
        float* row = dst.ptr<float>(j);
        for (int i = 0; i < dst.cols; ++i) {
            row[i] += amplitude * static_cast<float>(2.0 * hashUnit(seed, i0 + i, j0 + j) - 1.0);
        }
    }
}

cv::Mat zeros(const cv::Mat& like) { return cv::Mat::zeros(like.size(), CV_32F); }

float smoothstep(float a, float b, float x)
{
    const float t = std::clamp((x - a) / (b - a), 0.0F, 1.0F);
    return t * t * (3.0F - 2.0F * t);
}

// Rock coverage in [0, 1] for mud_rock (same function at every sampling step).
cv::Mat rockMask(const cv::Mat& like, double x0, double y0, double step, std::uint32_t seed)
{
    cv::Mat r = zeros(like);
    addNoiseOctave(r, x0, y0, step, 0.11, seed + 71, 1.0F);
    addNoiseOctave(r, x0, y0, step, 0.045, seed + 72, 0.5F);
    cv::Mat m(r.size(), CV_32F);
    for (int j = 0; j < r.rows; ++j) {
        for (int i = 0; i < r.cols; ++i) {
            m.at<float>(j, i) = smoothstep(0.30F, 0.50F, r.at<float>(j, i));
        }
    }
    return m;
}

// Sand ripple phase field (same function at every sampling step).
cv::Mat rippleField(const cv::Mat& like, double x0, double y0, double step, std::uint32_t seed)
{
    cv::Mat warp = zeros(like);
    addNoiseOctave(warp, x0, y0, step, 0.4, seed + 81, 4.0F);
    cv::Mat out(like.size(), CV_32F);
    for (int j = 0; j < out.rows; ++j) {
        const double y = y0 + (j + 0.5) * step;
        for (int i = 0; i < out.cols; ++i) {
            const double x = x0 + (i + 0.5) * step;
            out.at<float>(j, i) = static_cast<float>(
                std::sin(2.0 * M_PI * (0.94 * x + 0.34 * y) / 0.07 + warp.at<float>(j, i)));
        }
    }
    return out;
}

}  // namespace

double hashUnit(std::uint32_t seed, std::int64_t a, std::int64_t b)
{
    const std::uint64_t h = mix64(mix64(static_cast<std::uint64_t>(seed) * 0x100000001B3ULL ^
                                        static_cast<std::uint64_t>(a)) ^
                                  (static_cast<std::uint64_t>(b) * 0x9E3779B97F4A7C15ULL));
    return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

void addNoiseOctave(cv::Mat& dst, double x0, double y0, double step, double cellM, std::uint32_t seed,
                    float amplitude)
{
    if (cellM < 2.0 * step) {
        addWhiteNoise(dst, x0, y0, step, seed, amplitude);
        return;
    }
    const auto ix0 = static_cast<std::int64_t>(std::floor(x0 / cellM)) - 2;
    const auto iy0 = static_cast<std::int64_t>(std::floor(y0 / cellM)) - 2;
    const int nx = static_cast<int>(std::ceil((x0 + dst.cols * step) / cellM) - static_cast<double>(ix0)) + 3;
    const int ny = static_cast<int>(std::ceil((y0 + dst.rows * step) / cellM) - static_cast<double>(iy0)) + 3;
    cv::Mat lattice(ny, nx, CV_32F);
    for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
            lattice.at<float>(j, i) = static_cast<float>(2.0 * hashUnit(seed, ix0 + i, iy0 + j) - 1.0);
        }
    }
    const double k = step / cellM;
    const cv::Matx23d m(k, 0.0, (x0 + 0.5 * step) / cellM - static_cast<double>(ix0), 0.0, k,
                        (y0 + 0.5 * step) / cellM - static_cast<double>(iy0));
    cv::Mat sampled;
    cv::warpAffine(lattice, sampled, m, dst.size(), cv::INTER_CUBIC | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
    cv::scaleAdd(sampled, amplitude, dst, dst);
}

SurfaceModel surfaceModel(Surface s)
{
    switch (s) {
    case Surface::Indoor:
        return {{0.47F, 0.49F, 0.52F}, 0.80, 0.001};
    case Surface::Road:
        return {{0.19F, 0.19F, 0.20F}, 0.35, 0.004};
    case Surface::Grass:
        return {{0.09F, 0.30F, 0.13F}, 0.22, 0.015};
    case Surface::Sand:
        return {{0.40F, 0.53F, 0.64F}, 0.65, 0.010};
    case Surface::MudRock:
        return {{0.12F, 0.17F, 0.23F}, 0.40, 0.030};
    }
    return {{0.4F, 0.4F, 0.4F}, 0.5, 0.005};
}

Terrain::Terrain(Surface surface, std::uint32_t seed, double distractorsPer10m2, double texelM)
    : surface_(surface), model_(surfaceModel(surface)), seed_(seed), distractors_(distractorsPer10m2),
      texel_(texelM)
{
}

void Terrain::ensure(double x0, double x1, double y0, double y1)
{
    if (!heights_.empty() && x0 >= x0_ && x1 <= x1_ && y0 >= y0_ && y1 <= y1_) {
        return;
    }
    constexpr double kMargin = 1.5;
    constexpr double kSnap = 0.5;
    generate(std::floor((x0 - kMargin) / kSnap) * kSnap, std::ceil((x1 + kMargin) / kSnap) * kSnap,
             std::floor((y0 - kMargin) / kSnap) * kSnap, std::ceil((y1 + kMargin) / kSnap) * kSnap);
}

void Terrain::generateHeights(cv::Mat& h, double x0, double y0, double step) const
{
    h = cv::Mat::zeros(h.size(), CV_32F);
    const std::uint32_t s = seed_ * 7919U + 11U;
    switch (surface_) {
    case Surface::Indoor:
        addNoiseOctave(h, x0, y0, step, 0.5, s + 1, 0.0005F);
        break;
    case Surface::Road:
        addNoiseOctave(h, x0, y0, step, 0.05, s + 1, 0.0015F);
        addNoiseOctave(h, x0, y0, step, 0.4, s + 2, 0.0025F);
        break;
    case Surface::Grass:
        addNoiseOctave(h, x0, y0, step, 0.03, s + 1, 0.006F);
        addNoiseOctave(h, x0, y0, step, 0.12, s + 2, 0.007F);
        addNoiseOctave(h, x0, y0, step, 0.8, s + 3, 0.012F);
        break;
    case Surface::Sand: {
        addNoiseOctave(h, x0, y0, step, 0.3, s + 1, 0.006F);
        addNoiseOctave(h, x0, y0, step, 1.2, s + 2, 0.012F);
        cv::scaleAdd(rippleField(h, x0, y0, step, seed_), 0.003, h, h);
        break;
    }
    case Surface::MudRock: {
        addNoiseOctave(h, x0, y0, step, 0.4, s + 1, 0.010F);
        addNoiseOctave(h, x0, y0, step, 1.5, s + 2, 0.014F);
        cv::Mat bumps = zeros(h);
        addNoiseOctave(bumps, x0, y0, step, 0.05, s + 3, 0.3F);
        bumps += 0.7;
        cv::Mat rocks = rockMask(h, x0, y0, step, seed_).mul(bumps);
        cv::scaleAdd(rocks, 0.035, h, h);
        break;
    }
    }
    cv::min(h, kMaxRoughness, h);
    cv::max(h, -kMaxRoughness, h);
}

void Terrain::generate(double x0, double x1, double y0, double y1)
{
    x0_ = x0;
    x1_ = x1;
    y0_ = y0;
    y1_ = y1;
    ++regenerations_;
    heights_.create(static_cast<int>(std::lround((y1 - y0) / kHeightStep)),
                    static_cast<int>(std::lround((x1 - x0) / kHeightStep)), CV_32F);
    generateHeights(heights_, x0, y0, kHeightStep);
    // Relief shading from the height gradient (light from the front left, above).
    cv::Mat gx, gy;
    cv::Sobel(heights_, gx, CV_32F, 1, 0, 3, 1.0 / (8.0 * kHeightStep));
    cv::Sobel(heights_, gy, CV_32F, 0, 1, 3, 1.0 / (8.0 * kHeightStep));
    cv::Mat shade = 1.0 - 0.9 * (0.5 * gx + 0.6 * gy);
    cv::min(shade, 1.5, shade);
    cv::max(shade, 0.45, shade);
    cv::Mat shadeTex;
    const cv::Size texSize(static_cast<int>(std::lround((x1 - x0) / texel_)),
                           static_cast<int>(std::lround((y1 - y0) / texel_)));
    cv::resize(shade, shadeTex, texSize, 0, 0, cv::INTER_LINEAR);
    generateTexture(shadeTex, x0, y0);
    paintDistractors(x0, y0);
}

void Terrain::generateTexture(const cv::Mat& shade, double x0, double y0)
{
    const double st = texel_;
    const std::uint32_t s = seed_ * 104729U + 5U;
    cv::Mat tone = cv::Mat::zeros(shade.size(), CV_32F);   // multiplicative brightness variation
    cv::Mat mix = cv::Mat::zeros(shade.size(), CV_32F);    // weight of the secondary colour
    cv::Vec3f second = model_.baseBgr;
    switch (surface_) {
    case Surface::Indoor:
        addNoiseOctave(tone, x0, y0, st, 0.03, s + 1, 0.04F);
        addNoiseOctave(tone, x0, y0, st, 0.15, s + 2, 0.05F);
        addNoiseOctave(tone, x0, y0, st, 0.0, s + 3, 0.03F);
        break;
    case Surface::Road:
        addNoiseOctave(tone, x0, y0, st, 0.0, s + 1, 0.30F);
        addNoiseOctave(tone, x0, y0, st, 0.012, s + 2, 0.15F);
        addNoiseOctave(tone, x0, y0, st, 0.25, s + 3, 0.08F);
        addNoiseOctave(tone, x0, y0, st, 1.0, s + 4, 0.06F);
        break;
    case Surface::Grass:
        addNoiseOctave(tone, x0, y0, st, 0.0, s + 1, 0.35F);
        addNoiseOctave(tone, x0, y0, st, 0.012, s + 2, 0.30F);
        addNoiseOctave(tone, x0, y0, st, 0.06, s + 3, 0.20F);
        addNoiseOctave(mix, x0, y0, st, 0.3, s + 4, 1.0F);
        addNoiseOctave(mix, x0, y0, st, 0.1, s + 5, 0.5F);
        second = {0.10F, 0.16F, 0.22F};  // bare soil
        break;
    case Surface::Sand:
        addNoiseOctave(tone, x0, y0, st, 0.0, s + 1, 0.10F);
        addNoiseOctave(tone, x0, y0, st, 0.02, s + 2, 0.06F);
        addNoiseOctave(tone, x0, y0, st, 0.6, s + 3, 0.08F);
        cv::scaleAdd(rippleField(tone, x0, y0, st, seed_), 0.06, tone, tone);
        break;
    case Surface::MudRock:
        addNoiseOctave(tone, x0, y0, st, 0.0, s + 1, 0.10F);
        addNoiseOctave(tone, x0, y0, st, 0.02, s + 2, 0.15F);
        addNoiseOctave(tone, x0, y0, st, 0.3, s + 3, 0.12F);
        mix = rockMask(tone, x0, y0, st, seed_);
        second = {0.30F, 0.31F, 0.33F};  // stones
        break;
    }
    const bool grass = surface_ == Surface::Grass;
    const bool indoor = surface_ == Surface::Indoor;
    texture_.create(shade.size(), CV_8UC3);
    for (int j = 0; j < texture_.rows; ++j) {
        const double y = y0 + (j + 0.5) * st;
        auto* out = texture_.ptr<cv::Vec3b>(j);
        for (int i = 0; i < texture_.cols; ++i) {
            const double x = x0 + (i + 0.5) * st;
            float m = mix.at<float>(j, i);
            if (grass) {
                m = smoothstep(0.45F, 0.65F, m);
            }
            cv::Vec3f a = (1.0F - m) * model_.baseBgr + m * second;
            float k = (1.0F + tone.at<float>(j, i)) * shade.at<float>(j, i);
            if (indoor) {
                // 30 cm linoleum tiles with their own tone and dark grout.
                const double tx = std::floor(x / 0.3), ty = std::floor(y / 0.3);
                k *= static_cast<float>(0.94 + 0.12 * hashUnit(seed_ + 3, static_cast<std::int64_t>(tx),
                                                               static_cast<std::int64_t>(ty)));
                if (x / 0.3 - tx < 0.012 || y / 0.3 - ty < 0.012) {
                    k *= 0.55F;
                }
            }
            for (int c = 0; c < 3; ++c) {
                out[i][c] = cv::saturate_cast<uchar>(a[c] * std::max(0.0F, k) * kAlbedoScale);
            }
        }
    }
}

void Terrain::paintDistractors(double x0, double y0)
{
    if (distractors_ <= 0.0) {
        return;
    }
    // A Poisson-like number per 1 m cell, positions hashed from the cell: the
    // same stones and leaves appear whatever the window.
    const int cx0 = static_cast<int>(std::floor(x0)), cy0 = static_cast<int>(std::floor(y0));
    const int cx1 = static_cast<int>(std::ceil(x0 + texture_.cols * texel_));
    const int cy1 = static_cast<int>(std::ceil(y0 + texture_.rows * texel_));
    const double perCell = distractors_ / 10.0;
    for (int cy = cy0; cy < cy1; ++cy) {
        for (int cx = cx0; cx < cx1; ++cx) {
            const int n = static_cast<int>(std::floor(perCell + hashUnit(seed_ + 91, cx, cy)));
            for (int k = 0; k < n; ++k) {
                const double px = cx + hashUnit(seed_ + 92 + k, cx, cy);
                const double py = cy + hashUnit(seed_ + 192 + k, cx, cy);
                const double radius = 0.015 + 0.035 * hashUnit(seed_ + 292 + k, cx, cy);
                const bool leaf = hashUnit(seed_ + 392 + k, cx, cy) < 0.5;
                const cv::Scalar colour = leaf ? cv::Scalar(0.05, 0.10, 0.42) * kAlbedoScale
                                               : cv::Scalar(0.10, 0.12, 0.36) * kAlbedoScale;
                const cv::Point2d c((px - x0) / texel_ - 0.5, (py - y0) / texel_ - 0.5);
                const cv::Size2d axes(radius / texel_, (leaf ? 0.55 : 0.8) * radius / texel_);
                cv::ellipse(texture_, cv::RotatedRect(c, axes * 2.0, static_cast<float>(
                                                          360.0 * hashUnit(seed_ + 492 + k, cx, cy))),
                            colour, cv::FILLED, cv::LINE_AA);
            }
        }
    }
}

double Terrain::level(double x, double y) const
{
    double l = 0.0;
    for (const auto& c : cells_) {
        if (x >= c.x0 && x < c.x1 && y >= c.y0 && y < c.y1) {
            l = std::min(l, c.level);
        }
    }
    return l;
}

double Terrain::height(double x, double y) const
{
    double rough = 0.0;
    const double u = (x - x0_) / kHeightStep - 0.5;
    const double v = (y - y0_) / kHeightStep - 0.5;
    if (!heights_.empty() && u >= 0.0 && v >= 0.0 && u < heights_.cols - 1 && v < heights_.rows - 1) {
        const int i = static_cast<int>(u), j = static_cast<int>(v);
        const double fu = u - i, fv = v - j;
        const float* r0 = heights_.ptr<float>(j);
        const float* r1 = heights_.ptr<float>(j + 1);
        rough = (1 - fv) * ((1 - fu) * r0[i] + fu * r0[i + 1]) + fv * ((1 - fu) * r1[i] + fu * r1[i + 1]);
    }
    return rough + (cells_.empty() ? 0.0 : level(x, y));
}

cv::Vec3f Terrain::albedo(double x, double y) const
{
    const int i = static_cast<int>(std::floor((x - x0_) / texel_));
    const int j = static_cast<int>(std::floor((y - y0_) / texel_));
    if (texture_.empty() || i < 0 || j < 0 || i >= texture_.cols || j >= texture_.rows) {
        return model_.baseBgr;
    }
    const cv::Vec3b t = texture_.at<cv::Vec3b>(j, i);
    return cv::Vec3f(t[0], t[1], t[2]) * (1.0F / kAlbedoScale);
}

}  // namespace activelight::sim
