// Laser spot scoring, sub-pixel centroids and whole-frame spot finding for the
// lattice detector.
#include "activelight/vision/lattice.h"
#include "lattice_select.h"
#include "lattice_simd.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>

namespace activelight::vision {

namespace {

// Mean of the lower half of a window's border: the local background level,
// robust to the tails of neighbouring dots that reach into the border.
float borderLevel(const cv::Mat& frame, const SpotScorer& scorer, int x0, int y0, int size)
{
    std::array<float, 64> values{};
    int n = 0;
    auto add = [&](int x, int y) {
        if (n < static_cast<int>(values.size())) {
            values[static_cast<size_t>(n++)] = scorer.score(frame.ptr<std::uint8_t>(y) + 3 * x);
        }
    };
    for (int i = 0; i < size; ++i) {
        add(x0 + i, y0);
        add(x0 + i, y0 + size - 1);
    }
    for (int i = 1; i + 1 < size; ++i) {
        add(x0, y0 + i);
        add(x0 + size - 1, y0 + i);
    }
    const int half = std::max(1, n / 2);
    std::nth_element(values.begin(), values.begin() + half, values.begin() + n);
    float sum = 0.0F;
    for (int i = 0; i < half; ++i) {
        sum += values[static_cast<size_t>(i)];
    }
    return sum / static_cast<float>(half);
}

struct WindowMoments {
    double sw = 0.0;
    double sx = 0.0;
    double sy = 0.0;
    float peak = 0.0F;
};

WindowMoments windowMoments(const cv::Mat& frame, const SpotScorer& scorer, int x0, int y0,
                            int size)
{
    constexpr int kMaxSize = 15;
    std::array<float, kMaxSize * kMaxSize> v{};
    const float level = borderLevel(frame, scorer, x0, y0, size);
    WindowMoments m;
    for (int j = 0; j < size; ++j) {
        const std::uint8_t* row = frame.ptr<std::uint8_t>(y0 + j) + 3 * x0;
        for (int i = 0; i < size; ++i) {
            const float s = scorer.score(row + 3 * i) - level;
            v[static_cast<size_t>(j * size + i)] = s;
            m.peak = std::max(m.peak, s);
        }
    }
    // A floor at a tenth of the peak keeps background noise from pulling the centre.
    const float floor = 0.1F * m.peak;
    for (int j = 0; j < size; ++j) {
        for (int i = 0; i < size; ++i) {
            const float w = v[static_cast<size_t>(j * size + i)] - floor;
            if (w > 0.0F) {
                m.sw += w;
                m.sx += w * i;
                m.sy += w * j;
            }
        }
    }
    return m;
}

}  // namespace

cv::Mat scoreImage(const cv::Mat& bgr, const SpotScorer& scorer)
{
    cv::Mat floating;
    bgr.convertTo(floating, CV_32FC3);
    cv::Mat score;
    cv::transform(floating, score,
                  cv::Matx14f(scorer.weights[0], scorer.weights[1], scorer.weights[2], scorer.offset));
    return score;
}

void scoreRow(const SpotScorer& scorer, const std::uint8_t* bgr, int count, float* out)
{
    if (latticeSimd() == LatticeSimd::kAvx2) {
        const float weights[3] = {scorer.weights[0], scorer.weights[1], scorer.weights[2]};
        avx2::scoreRow(weights, scorer.offset, bgr, count, out);
        return;
    }
    int x = 0;
#if CV_SIMD128
    // The same products and sums in the same order as SpotScorer::score (no
    // fused multiply-add), so every lane equals the scalar result.
    const cv::v_float32x4 w0 = cv::v_setall_f32(scorer.weights[0]);
    const cv::v_float32x4 w1 = cv::v_setall_f32(scorer.weights[1]);
    const cv::v_float32x4 w2 = cv::v_setall_f32(scorer.weights[2]);
    const cv::v_float32x4 offset = cv::v_setall_f32(scorer.offset);
    const cv::v_float32x4 w0Pos = cv::v_setall_f32(std::max(scorer.weights[0], 0.0F));
    const cv::v_float32x4 w1Pos = cv::v_setall_f32(std::max(scorer.weights[1], 0.0F));
    const cv::v_float32x4 clipped = cv::v_setall_f32(scorer.weights[2] * 255.0F);
    const cv::v_float32x4 saturated = cv::v_setall_f32(static_cast<float>(SpotScorer::kSaturated));
    const cv::v_uint8x16 saturated8 = cv::v_setall_u8(SpotScorer::kSaturated);
    auto toFloat = [](const cv::v_uint8x16& v, cv::v_float32x4 (&f)[4]) {
        cv::v_uint16x8 lo;
        cv::v_uint16x8 hi;
        cv::v_expand(v, lo, hi);
        cv::v_uint32x4 a;
        cv::v_uint32x4 b;
        cv::v_expand(lo, a, b);
        f[0] = cv::v_cvt_f32(cv::v_reinterpret_as_s32(a));
        f[1] = cv::v_cvt_f32(cv::v_reinterpret_as_s32(b));
        cv::v_expand(hi, a, b);
        f[2] = cv::v_cvt_f32(cv::v_reinterpret_as_s32(a));
        f[3] = cv::v_cvt_f32(cv::v_reinterpret_as_s32(b));
    };
    for (; x + 16 <= count; x += 16) {
        cv::v_uint8x16 b8;
        cv::v_uint8x16 g8;
        cv::v_uint8x16 r8;
        cv::v_load_deinterleave(bgr + 3 * x, b8, g8, r8);
        cv::v_float32x4 b[4];
        cv::v_float32x4 g[4];
        cv::v_float32x4 r[4];
        toFloat(b8, b);
        toFloat(g8, g);
        toFloat(r8, r);
        if (!cv::v_check_any(r8 >= saturated8)) {
            // No clipped red among the 16 (most pixels): the score is the linear term.
            for (int k = 0; k < 4; ++k) {
                cv::v_store(out + x + 4 * k, w0 * b[k] + w1 * g[k] + w2 * r[k] + offset);
            }
            continue;
        }
        for (int k = 0; k < 4; ++k) {
            const cv::v_float32x4 linear = w0 * b[k] + w1 * g[k] + w2 * r[k] + offset;
            const cv::v_float32x4 core = clipped + w1Pos * g[k] + w0Pos * b[k] + offset;
            // std::max(linear, core) as the scalar score takes it (linear unless linear < core).
            const cv::v_float32x4 larger = cv::v_select(linear < core, core, linear);
            const cv::v_float32x4 v = cv::v_select(r[k] < saturated, linear, larger);
            cv::v_store(out + x + 4 * k, v);
        }
    }
#endif
    for (; x < count; ++x) {
        out[x] = scorer.score(bgr + 3 * x);
    }
}

SpotScorer defaultSpotScorer()
{
    return SpotScorer{cv::Vec3f(-0.25F, -0.25F, 1.0F), 0.0F};
}

SpotScorer learnSpotScorer(const cv::Mat& frameBgr, std::span<const cv::Point2f> spots)
{
    const SpotScorer fallback = defaultSpotScorer();
    if (frameBgr.empty() || frameBgr.type() != CV_8UC3 || spots.size() < 8) {
        return fallback;
    }
    cv::Mat mask(frameBgr.size(), CV_8U, cv::Scalar(0));
    std::vector<cv::Vec3d> spotSamples;
    for (const auto& p : spots) {
        const cv::Point c(cvRound(p.x), cvRound(p.y));
        cv::circle(mask, c, 3, cv::Scalar(255), cv::FILLED);
        const std::array<cv::Point, 5> taps{c, c + cv::Point(1, 0), c - cv::Point(1, 0),
                                            c + cv::Point(0, 1), c - cv::Point(0, 1)};
        for (const auto& t : taps) {
            if (t.inside(cv::Rect(0, 0, frameBgr.cols, frameBgr.rows))) {
                const auto px = frameBgr.at<cv::Vec3b>(t);
                spotSamples.emplace_back(px[0], px[1], px[2]);
            }
        }
    }
    std::vector<cv::Vec3d> background;
    for (int y = 0; y < frameBgr.rows; y += 3) {
        for (int x = 0; x < frameBgr.cols; x += 3) {
            if (mask.at<std::uint8_t>(y, x) == 0) {
                const auto px = frameBgr.at<cv::Vec3b>(y, x);
                background.emplace_back(px[0], px[1], px[2]);
            }
        }
    }
    if (spotSamples.size() < 20 || background.size() < 20) {
        return fallback;
    }
    auto meanCov = [](const std::vector<cv::Vec3d>& s, cv::Vec3d& mean, cv::Matx33d& cov) {
        mean = cv::Vec3d(0, 0, 0);
        for (const auto& v : s) {
            mean += v;
        }
        mean *= 1.0 / static_cast<double>(s.size());
        cov = cv::Matx33d::zeros();
        for (const auto& v : s) {
            const cv::Vec3d d = v - mean;
            cov += d * d.t();
        }
        cov *= 1.0 / static_cast<double>(s.size());
    };
    cv::Vec3d muS;
    cv::Vec3d muB;
    cv::Matx33d covS;
    cv::Matx33d covB;
    meanCov(spotSamples, muS, covS);
    meanCov(background, muB, covB);
    const cv::Vec3d diff = muS - muB;
    // Regularised so a near-constant background (dark room) does not blow up one channel.
    const cv::Matx33d pooled = covS + covB + cv::Matx33d::eye() * 4.0;
    cv::Vec3d w = pooled.inv() * diff;
    if (w[2] <= 0.0) {
        return fallback;
    }
    // A white (saturated) core must still score at least half of a pure red one.
    const double others = w[0] + w[1];
    if (others < -0.5 * w[2]) {
        const double scale = (-0.5 * w[2]) / others;
        w[0] *= scale;
        w[1] *= scale;
    }
    const double contrast = w.dot(diff);
    if (!(contrast > 1e-9)) {
        return fallback;
    }
    w *= 1.0 / contrast;
    SpotScorer scorer;
    scorer.weights = cv::Vec3f(static_cast<float>(w[0]), static_cast<float>(w[1]),
                               static_cast<float>(w[2]));
    scorer.offset = static_cast<float>(-w.dot(muB));
    return scorer;
}

namespace {

// Offset of a Gaussian's peak from the middle of three samples (a0 highest).
float gaussianOffset(float am, float a0, float ap)
{
    constexpr float kTiny = 1e-3F;
    const float lm = std::log(std::max(am, kTiny));
    const float l0 = std::log(std::max(a0, kTiny));
    const float lp = std::log(std::max(ap, kTiny));
    const float denominator = lm - 2.0F * l0 + lp;
    if (denominator >= -1e-6F) {
        return 0.0F;  // flat top (saturated): no curvature to fit
    }
    return std::clamp(0.5F * (lm - lp) / denominator, -0.5F, 0.5F);
}

std::optional<Centroid> gaussianPeak(const cv::Mat& frame, const SpotScorer& scorer, cv::Point2f guess,
                                     int halfSize, float minContrast)
{
    // No climbing: in a packed column the brighter pixel nearby may be the
    // neighbouring spot; the caller passes a local maximum.
    const int x = cvRound(guess.x);
    const int y = cvRound(guess.y);
    const int reach = halfSize + 1;
    auto inside = [&](int px, int py) {
        return px - reach >= 0 && py - reach >= 0 && px + reach < frame.cols && py + reach < frame.rows;
    };
    auto at = [&](int px, int py) { return scorer.score(frame.ptr<std::uint8_t>(py) + 3 * px); };
    if (!inside(x, y)) {
        return std::nullopt;
    }
    const float level = borderLevel(frame, scorer, x - reach, y - reach, 2 * reach + 1);
    const float a0 = at(x, y) - level;
    if (a0 < minContrast) {
        return std::nullopt;
    }
    const float dx = gaussianOffset(at(x - 1, y) - level, a0, at(x + 1, y) - level);
    const float dy = gaussianOffset(at(x, y - 1) - level, a0, at(x, y + 1) - level);
    return Centroid{cv::Point2f(static_cast<float>(x) + dx, static_cast<float>(y) + dy), a0};
}

}  // namespace

std::optional<Centroid> refineCentroid(const cv::Mat& frameBgr, const SpotScorer& scorer,
                                       cv::Point2f guess, int halfSize, float minContrast, CentroidMethod method)
{
    if (halfSize < 1 || halfSize > 7 || frameBgr.type() != CV_8UC3) {
        return std::nullopt;
    }
    if (method == CentroidMethod::GaussianPeak) {
        return gaussianPeak(frameBgr, scorer, guess, halfSize, minContrast);
    }
    const int size = 2 * halfSize + 1;
    cv::Point2f center = guess;
    for (int iteration = 0; iteration < 4; ++iteration) {
        const int cx = cvRound(center.x);
        const int cy = cvRound(center.y);
        const int x0 = cx - halfSize;
        const int y0 = cy - halfSize;
        if (x0 < 0 || y0 < 0 || x0 + size > frameBgr.cols || y0 + size > frameBgr.rows) {
            return std::nullopt;
        }
        const WindowMoments m = windowMoments(frameBgr, scorer, x0, y0, size);
        if (m.peak < minContrast || m.sw <= 0.0) {
            return std::nullopt;
        }
        const cv::Point2f next(static_cast<float>(x0 + m.sx / m.sw),
                               static_cast<float>(y0 + m.sy / m.sw));
        const bool settled = std::abs(next.x - static_cast<float>(cx)) <= 0.5F &&
                             std::abs(next.y - static_cast<float>(cy)) <= 0.5F;
        center = next;
        if (settled) {
            return Centroid{center, m.peak};
        }
    }
    return std::nullopt;
}

std::vector<Centroid> findSpots(const cv::Mat& frameBgr, const SpotScorer& scorer)
{
    std::vector<Centroid> spots;
    if (frameBgr.empty() || frameBgr.type() != CV_8UC3) {
        return spots;
    }
    const cv::Mat score = scoreImage(frameBgr, scorer);
    const int k = std::max(7, (std::min(frameBgr.cols, frameBgr.rows) / 24) | 1);
    cv::Mat background;
    cv::blur(score, background, cv::Size(k, k));
    cv::Mat tophat = score - background;
    cv::GaussianBlur(tophat, tophat, cv::Size(3, 3), 0.7);

    std::vector<float> values(tophat.begin<float>(), tophat.end<float>());
    const size_t mid = values.size() / 2;
    std::nth_element(values.begin(), values.begin() + static_cast<long>(mid), values.end());
    const float median = values[mid];
    for (auto& v : values) {
        v = std::abs(v - median);
    }
    std::nth_element(values.begin(), values.begin() + static_cast<long>(mid), values.end());
    const float sigma = 1.4826F * values[mid];
    double maxVal = 0.0;
    cv::minMaxLoc(tophat, nullptr, &maxVal);
    const float threshold =
        std::max({median + 6.0F * sigma, 0.08F * static_cast<float>(maxVal), 1e-3F});

    cv::Mat dilated;
    cv::dilate(tophat, dilated, cv::Mat());
    std::vector<cv::Point> peaks;
    for (int y = 2; y + 2 < tophat.rows; ++y) {
        const float* t = tophat.ptr<float>(y);
        const float* d = dilated.ptr<float>(y);
        for (int x = 2; x + 2 < tophat.cols; ++x) {
            if (t[x] >= threshold && t[x] >= d[x]) {
                peaks.emplace_back(x, y);
            }
        }
    }
    for (const auto& p : peaks) {
        // The window must not reach the next spot: dense far rows get small windows.
        int nearestSq = 100;
        for (const auto& q : peaks) {
            const int d2 = (q.x - p.x) * (q.x - p.x) + (q.y - p.y) * (q.y - p.y);
            if (d2 > 0 && d2 < nearestSq) {
                nearestSq = d2;
            }
        }
        const int half = std::clamp(static_cast<int>(0.5 * std::sqrt(static_cast<double>(nearestSq))), 1, 3);
        const auto c = refineCentroid(frameBgr, scorer, cv::Point2f(p), half, 0.5F * threshold);
        if (!c) {
            continue;
        }
        // Plateaus (saturated cores) give several maxima for one spot: keep one.
        const bool duplicate = std::any_of(spots.begin(), spots.end(), [&](const Centroid& s) {
            return std::hypot(s.center.x - c->center.x, s.center.y - c->center.y) < 1.2F;
        });
        if (!duplicate) {
            spots.push_back(*c);
        }
    }
    return spots;
}

std::optional<cv::Point2f> robustTranslation(std::span<const cv::Point2f> reference,
                                             std::span<const cv::Point2f> measured,
                                             std::span<const float> weights, float scalePx)
{
    // Called several times per frame: the buffers are kept per thread, so the
    // steady state allocates nothing.
    thread_local std::vector<float> dx;
    thread_local std::vector<float> dy;
    thread_local std::vector<float> wk;
    thread_local std::vector<float> scratch;
    dx.clear();
    dy.clear();
    wk.clear();
    const size_t n = std::min({reference.size(), measured.size(), weights.size()});
    for (size_t i = 0; i < n; ++i) {
        if (weights[i] > 0.0F) {
            dx.push_back(measured[i].x - reference[i].x);
            dy.push_back(measured[i].y - reference[i].y);
            wk.push_back(weights[i]);
        }
    }
    if (dx.size() < 3) {
        return std::nullopt;
    }
    auto median = [](const std::vector<float>& v) { return nthSmallest(v, v.size() / 2, scratch); };
    cv::Point2f t(median(dx), median(dy));
    const float h = std::max(scalePx, 1e-3F);
    const double h2 = static_cast<double>(h) * h;
    const size_t m = dx.size();
    // With AVX2 the weights (two divisions each) are computed four at a
    // time, the same expression per dot, and summed in the same order.
    thread_local std::vector<double> weight;
    const bool useAvx2 = latticeSimd() == LatticeSimd::kAvx2;
    if (useAvx2) {
        weight.resize(m);
    }
    for (int iteration = 0; iteration < 6; ++iteration) {
        double sw = 0.0;
        double sx = 0.0;
        double sy = 0.0;
        if (useAvx2) {
            avx2::cauchyWeights(dx.data(), dy.data(), wk.data(), m, t.x, t.y, h2, weight.data());
            for (size_t k = 0; k < m; ++k) {
                const double w = weight[k];
                sw += w;
                sx += w * dx[k];
                sy += w * dy[k];
            }
        } else {
            for (size_t k = 0; k < m; ++k) {
                const double rx = dx[k] - t.x;
                const double ry = dy[k] - t.y;
                // Cauchy weights: a dot several scales off (an obstacle) barely pulls.
                const double w = wk[k] / (1.0 + (rx * rx + ry * ry) / h2);
                sw += w;
                sx += w * dx[k];
                sy += w * dy[k];
            }
        }
        if (sw <= 0.0) {
            break;
        }
        const cv::Point2f next(static_cast<float>(sx / sw), static_cast<float>(sy / sw));
        // The same translation again gives the same weights and sums, i.e.
        // itself in every later iteration.
        const bool settled = next == t;
        t = next;
        if (settled) {
            break;
        }
    }
    return t;
}

}  // namespace activelight::vision
