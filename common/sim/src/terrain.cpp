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

// Cheap 32-bit integer hash (lowbias32) for per-texel values.
std::uint32_t hash32(std::uint32_t x)
{
    x ^= x >> 16;
    x *= 0x7feb352dU;
    x ^= x >> 15;
    x *= 0x846ca68bU;
    x ^= x >> 16;
    return x;
}

// Per-sample white noise in [-1, 1], aligned to the world sample grid.
void addWhiteNoise(cv::Mat& dst, double x0, double y0, double step, std::uint32_t seed, float amplitude)
{
    const auto i0 = static_cast<std::uint32_t>(std::llround(x0 / step));
    const auto j0 = static_cast<std::uint32_t>(std::llround(y0 / step));
    const float k = 2.0F * amplitude / 4294967296.0F;
    for (int j = 0; j < dst.rows; ++j) {
        float* row = dst.ptr<float>(j);
        const std::uint32_t rowKey = hash32(seed ^ hash32(j0 + static_cast<std::uint32_t>(j)));
        for (int i = 0; i < dst.cols; ++i) {
            row[i] += static_cast<float>(hash32(rowKey + (i0 + static_cast<std::uint32_t>(i)) * 0x9E3779B9U)) * k -
                      amplitude;
        }
    }
}

float smoothstep(float a, float b, float x)
{
    const float t = std::clamp((x - a) / (b - a), 0.0F, 1.0F);
    return t * t * (3.0F - 2.0F * t);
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
                    float amplitude, cv::Mat& scratch)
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
    cv::warpAffine(lattice, scratch, m, dst.size(), cv::INTER_CUBIC | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
    cv::scaleAdd(scratch, amplitude, dst, dst);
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

void Terrain::ensure(double x0, double x1, double y0, double y1, double headingX, double headingY)
{
    if (!heights_.empty() && x0 >= x0_ && x1 <= x1_ && y0 >= y0_ && y1 <= y1_) {
        return;
    }
    // Extra room in the direction of travel: fewer regenerations while driving.
    constexpr double kMargin = 0.4;
    constexpr double kAhead = 2.0;
    constexpr double kSnap = 0.5;
    x0 -= kMargin - std::min(0.0, kAhead * headingX);
    x1 += kMargin + std::max(0.0, kAhead * headingX);
    y0 -= kMargin - std::min(0.0, kAhead * headingY);
    y1 += kMargin + std::max(0.0, kAhead * headingY);
    generate(std::floor(x0 / kSnap) * kSnap, std::ceil(x1 / kSnap) * kSnap, std::floor(y0 / kSnap) * kSnap,
             std::ceil(y1 / kSnap) * kSnap);
}

cv::Mat Terrain::buffer(int slot, cv::Size size, int type)
{
    cv::Mat& back = backing_[static_cast<size_t>(slot)];
    if (back.type() != type || back.cols < size.width || back.rows < size.height) {
        back.create(std::max(size.height, back.rows), std::max(size.width, back.cols), type);
    }
    return back(cv::Rect(cv::Point(0, 0), size));
}

void Terrain::octave(cv::Mat& dst, double x0, double y0, double step, double cellM, std::uint32_t seed,
                     float amplitude)
{
    cv::Mat scratch = buffer(kScratch, dst.size(), CV_32F);
    addNoiseOctave(dst, x0, y0, step, cellM, seed, amplitude, scratch);
}

void Terrain::generateHeights(cv::Mat& h, double x0, double y0)
{
    const double step = kHeightStep;
    h.setTo(0.0);
    const std::uint32_t s = seed_ * 7919U + 11U;
    // Fields the texture reuses (coarse features computed once, at height resolution).
    feature_ = buffer(kFeature, h.size(), CV_32F);
    feature_.setTo(0.0);
    switch (surface_) {
    case Surface::Indoor:
        octave(h, x0, y0, step, 0.5, s + 1, 0.0005F);
        break;
    case Surface::Road:
        octave(h, x0, y0, step, 0.05, s + 1, 0.0015F);
        octave(h, x0, y0, step, 0.4, s + 2, 0.0025F);
        break;
    case Surface::Grass:
        octave(h, x0, y0, step, 0.03, s + 1, 0.006F);
        octave(h, x0, y0, step, 0.12, s + 2, 0.007F);
        octave(h, x0, y0, step, 0.8, s + 3, 0.012F);
        break;
    case Surface::Sand: {
        octave(h, x0, y0, step, 0.3, s + 1, 0.006F);
        octave(h, x0, y0, step, 1.2, s + 2, 0.012F);
        // Wind ripples: 7 cm crests, bent by a slow warp field.
        cv::Mat warp = buffer(kWork, h.size(), CV_32F);
        warp.setTo(0.0);
        octave(warp, x0, y0, step, 0.4, seed_ + 81, 4.0F);
        for (int j = 0; j < h.rows; ++j) {
            const double y = y0 + (j + 0.5) * step;
            float* f = feature_.ptr<float>(j);
            const float* w = warp.ptr<float>(j);
            for (int i = 0; i < h.cols; ++i) {
                const double x = x0 + (i + 0.5) * step;
                f[i] = static_cast<float>(std::sin(2.0 * M_PI * (0.94 * x + 0.34 * y) / 0.07 + w[i]));
            }
        }
        cv::scaleAdd(feature_, 0.003, h, h);
        break;
    }
    case Surface::MudRock: {
        octave(h, x0, y0, step, 0.4, s + 1, 0.010F);
        octave(h, x0, y0, step, 1.5, s + 2, 0.014F);
        // Stones: a thresholded noise field gives their outline, a finer one their relief.
        cv::Mat r = buffer(kWork, h.size(), CV_32F);
        r.setTo(0.0);
        octave(r, x0, y0, step, 0.11, seed_ + 71, 1.0F);
        octave(r, x0, y0, step, 0.045, seed_ + 72, 0.5F);
        for (int j = 0; j < h.rows; ++j) {
            const float* rr = r.ptr<float>(j);
            float* f = feature_.ptr<float>(j);
            for (int i = 0; i < h.cols; ++i) {
                f[i] = smoothstep(0.30F, 0.50F, rr[i]);
            }
        }
        r.setTo(0.7);
        octave(r, x0, y0, step, 0.05, s + 3, 0.3F);
        cv::Mat rocks = r.mul(feature_);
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
    const cv::Size hs(static_cast<int>(std::lround((x1 - x0) / kHeightStep)),
                      static_cast<int>(std::lround((y1 - y0) / kHeightStep)));
    heights_ = buffer(kHeights, hs, CV_32F);
    generateHeights(heights_, x0, y0);
    // Relief shading from the height gradient (light from the front left, above),
    // plus the coarse tone octaves, all at height resolution, upsampled once.
    cv::Mat gx = buffer(kGradX, hs, CV_32F), gy = buffer(kGradY, hs, CV_32F);
    cv::Sobel(heights_, gx, CV_32F, 1, 0, 3, 1.0 / (8.0 * kHeightStep));
    cv::Sobel(heights_, gy, CV_32F, 0, 1, 3, 1.0 / (8.0 * kHeightStep));
    cv::Mat coarse = buffer(kCoarse, hs, CV_32F);
    cv::addWeighted(gx, -0.45, gy, -0.54, 1.0, coarse);
    cv::min(coarse, 1.5, coarse);
    cv::max(coarse, 0.45, coarse);
    generateTexture(coarse, x0, y0);
    paintDistractors(x0, y0);
}

void Terrain::generateTexture(cv::Mat& shade, double x0, double y0)
{
    const double st = texel_;
    const double hst = kHeightStep;
    const std::uint32_t s = seed_ * 104729U + 5U;
    const cv::Size hs = shade.size();
    const cv::Size ts(static_cast<int>(std::lround((x1_ - x0_) / st)), static_cast<int>(std::lround((y1_ - y0_) / st)));
    // Coarse tone (multiplicative, at height resolution) and fine tone (texel resolution).
    cv::Mat coarseTone = buffer(kWork, hs, CV_32F);
    coarseTone.setTo(1.0);
    cv::Mat fine = buffer(kFine, ts, CV_32F);
    fine.setTo(0.0);
    cv::Mat mixCoarse = buffer(kGradX, hs, CV_32F);
    mixCoarse.setTo(0.0);
    cv::Vec3f second = model_.baseBgr;
    switch (surface_) {
    case Surface::Indoor:
        octave(fine, x0, y0, st, 0.03, s + 1, 0.04F);
        octave(coarseTone, x0, y0, hst, 0.15, s + 2, 0.05F);
        octave(fine, x0, y0, st, 0.0, s + 3, 0.03F);
        break;
    case Surface::Road:
        octave(fine, x0, y0, st, 0.0, s + 1, 0.30F);
        octave(fine, x0, y0, st, 0.012, s + 2, 0.15F);
        octave(coarseTone, x0, y0, hst, 0.25, s + 3, 0.08F);
        octave(coarseTone, x0, y0, hst, 1.0, s + 4, 0.06F);
        break;
    case Surface::Grass:
        octave(fine, x0, y0, st, 0.0, s + 1, 0.35F);
        octave(fine, x0, y0, st, 0.012, s + 2, 0.30F);
        octave(coarseTone, x0, y0, hst, 0.06, s + 3, 0.20F);
        octave(mixCoarse, x0, y0, hst, 0.3, s + 4, 1.0F);
        octave(mixCoarse, x0, y0, hst, 0.1, s + 5, 0.5F);
        for (int j = 0; j < hs.height; ++j) {
            float* m = mixCoarse.ptr<float>(j);
            for (int i = 0; i < hs.width; ++i) {
                m[i] = smoothstep(0.45F, 0.65F, m[i]);
            }
        }
        second = {0.10F, 0.16F, 0.22F};  // bare soil
        break;
    case Surface::Sand:
        octave(fine, x0, y0, st, 0.0, s + 1, 0.10F);
        octave(fine, x0, y0, st, 0.02, s + 2, 0.06F);
        octave(coarseTone, x0, y0, hst, 0.6, s + 3, 0.08F);
        cv::scaleAdd(feature_, 0.06, coarseTone, coarseTone);
        break;
    case Surface::MudRock:
        octave(fine, x0, y0, st, 0.0, s + 1, 0.10F);
        octave(fine, x0, y0, st, 0.02, s + 2, 0.15F);
        octave(coarseTone, x0, y0, hst, 0.3, s + 3, 0.12F);
        feature_.copyTo(mixCoarse);
        second = {0.30F, 0.31F, 0.33F};  // stones
        break;
    }
    shade = shade.mul(coarseTone);
    cv::Mat k = buffer(kScratch, ts, CV_32F), mix = buffer(kCoarseUp, ts, CV_32F);
    cv::resize(shade, k, ts, 0, 0, cv::INTER_LINEAR);
    cv::resize(mixCoarse, mix, ts, 0, 0, cv::INTER_LINEAR);
    composeTexture(k, fine, mix, second, x0, y0);
}

void Terrain::composeTexture(const cv::Mat& k, const cv::Mat& fine, const cv::Mat& mix, const cv::Vec3f& second,
                             double x0, double y0)
{
    const bool indoor = surface_ == Surface::Indoor;
    const double st = texel_;
    texture_ = buffer8(k.size());
    const cv::Vec3f a0 = model_.baseBgr * kAlbedoScale, a1 = second * kAlbedoScale;
    for (int j = 0; j < texture_.rows; ++j) {
        const double y = y0 + (j + 0.5) * st;
        auto* out = texture_.ptr<cv::Vec3b>(j);
        const float* kk = k.ptr<float>(j);
        const float* ff = fine.ptr<float>(j);
        const float* mm = mix.ptr<float>(j);
        const double ty = std::floor(y / 0.3);
        const bool groutY = y / 0.3 - ty < 0.012;
        for (int i = 0; i < texture_.cols; ++i) {
            float gain = std::max(0.0F, kk[i] * (1.0F + ff[i]));
            if (indoor) {
                // 30 cm linoleum tiles with their own tone and dark grout.
                const double x = x0 + (i + 0.5) * st;
                const double tx = std::floor(x / 0.3);
                const std::uint32_t key = hash32(seed_ * 31U + hash32(static_cast<std::uint32_t>(
                                                     static_cast<std::int32_t>(tx)) ^ hash32(static_cast<std::uint32_t>(
                                                     static_cast<std::int32_t>(ty)) + 0x51ED27U)));
                gain *= 0.94F + 0.12F * static_cast<float>(key) / 4294967296.0F;
                if (groutY || x / 0.3 - tx < 0.012) {
                    gain *= 0.55F;
                }
            }
            const float m = mm[i];
            for (int c = 0; c < 3; ++c) {
                out[i][c] = cv::saturate_cast<uchar>(((1.0F - m) * a0[c] + m * a1[c]) * gain);
            }
        }
    }
}

cv::Mat Terrain::buffer8(cv::Size size)
{
    if (textureBacking_.cols < size.width || textureBacking_.rows < size.height) {
        textureBacking_.create(std::max(size.height, textureBacking_.rows), std::max(size.width, textureBacking_.cols),
                               CV_8UC3);
    }
    return textureBacking_(cv::Rect(cv::Point(0, 0), size));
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
