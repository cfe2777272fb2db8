// Internal to the lattice detector: the arithmetic of a spot's sub-pixel fit
// along the column paths: a natural logarithm of bounded error for the
// Gaussian fit of the profile (four values at a time), the centroid across
// the path in float vectors.
#pragma once

#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <bit>
#include <cstdint>

namespace activelight::vision {

// ln(x) for positive, finite, normal x (not checked): x = 2^e * m with m in
// [sqrt(1/2), sqrt(2)), ln(x) = e ln 2 + ln(m), ln(1 + f) by the odd-order
// minimax polynomial of the Cephes library's logf on that interval (its
// error about 1e-7 relative). Against the double logarithm, over every
// float in [1e-30, 1e30]: at most 4.7e-8 absolute where |ln x| < 1 and
// 8.2e-8 relative elsewhere (LatticeLog.ErrorBound checks 1e-7). Each step is one float
// operation, written alike in both forms: without fused multiply-add
// contraction (the project's flags) the scalar and vector forms give the
// same bits.
namespace fastlog {

inline constexpr float kP0 = 7.0376836292E-2F;
inline constexpr float kP1 = -1.1514610310E-1F;
inline constexpr float kP2 = 1.1676998740E-1F;
inline constexpr float kP3 = -1.2420140846E-1F;
inline constexpr float kP4 = 1.4249322787E-1F;
inline constexpr float kP5 = -1.6668057665E-1F;
inline constexpr float kP6 = 2.0000714765E-1F;
inline constexpr float kP7 = -2.4999993993E-1F;
inline constexpr float kP8 = 3.3333331174E-1F;
// ln 2 = kLn2High + kLn2Low, kLn2High with few bits (e * kLn2High is exact).
inline constexpr float kLn2High = 0.693359375F;
inline constexpr float kLn2Low = -2.12194440E-4F;
inline constexpr float kSqrtHalf2 = 1.41421356237F;

}  // namespace fastlog

inline float fastLog(float x)
{
    using namespace fastlog;
    const auto bits = std::bit_cast<std::int32_t>(x);
    std::int32_t e = (bits >> 23) - 127;
    float m = std::bit_cast<float>((bits & 0x007fffff) | 0x3f800000);
    if (m > kSqrtHalf2) {
        m = m * 0.5F;
        e += 1;
    }
    const float f = m - 1.0F;
    const float z = f * f;
    float y = kP0;
    y = y * f + kP1;
    y = y * f + kP2;
    y = y * f + kP3;
    y = y * f + kP4;
    y = y * f + kP5;
    y = y * f + kP6;
    y = y * f + kP7;
    y = y * f + kP8;
    y = y * f;
    y = y * z;
    const auto fe = static_cast<float>(e);
    y = y + fe * kLn2Low;
    y = y - 0.5F * z;
    float r = f + y;
    r = r + fe * kLn2High;
    return r;
}

#if CV_SIMD128
// fastLog of each lane.
inline cv::v_float32x4 fastLog(const cv::v_float32x4& x)
{
    using namespace fastlog;
    const cv::v_int32x4 bits = cv::v_reinterpret_as_s32(x);
    cv::v_int32x4 e = (bits >> 23) - cv::v_setall_s32(127);
    cv::v_float32x4 m =
        cv::v_reinterpret_as_f32((bits & cv::v_setall_s32(0x007fffff)) | cv::v_setall_s32(0x3f800000));
    const cv::v_float32x4 high = m > cv::v_setall_f32(kSqrtHalf2);
    m = cv::v_select(high, m * cv::v_setall_f32(0.5F), m);
    e = e - cv::v_reinterpret_as_s32(high);  // the mask is -1 where set
    const cv::v_float32x4 f = m - cv::v_setall_f32(1.0F);
    const cv::v_float32x4 z = f * f;
    cv::v_float32x4 y = cv::v_setall_f32(kP0);
    y = y * f + cv::v_setall_f32(kP1);
    y = y * f + cv::v_setall_f32(kP2);
    y = y * f + cv::v_setall_f32(kP3);
    y = y * f + cv::v_setall_f32(kP4);
    y = y * f + cv::v_setall_f32(kP5);
    y = y * f + cv::v_setall_f32(kP6);
    y = y * f + cv::v_setall_f32(kP7);
    y = y * f + cv::v_setall_f32(kP8);
    y = y * f;
    y = y * z;
    const cv::v_float32x4 fe = cv::v_cvt_f32(e);
    y = y + fe * cv::v_setall_f32(kLn2Low);
    y = y - cv::v_setall_f32(0.5F) * z;
    cv::v_float32x4 r = f + y;
    r = r + fe * cv::v_setall_f32(kLn2High);
    return r;
}
#endif

// The x centroid of row[xLo..xHi] (xLo <= xHi) weighted by the part of each
// score above the cut, w = max(0, (row[x] - level) - cut3), or `fallback`
// where no pixel is above it. Float sums (four pixels at a time for spans
// of 4 to 8 pixels, the spots' five): within a few 1e-7 of the exact
// centroid relative to x.
inline float spanCentroidX(const float* row, int xLo, int xHi, float level, float cut3, float fallback)
{
#if CV_SIMD128
    if (xHi - xLo >= 3 && xHi - xLo <= 7) {
        const cv::v_float32x4 vLevel = cv::v_setall_f32(level);
        const cv::v_float32x4 vCut = cv::v_setall_f32(cut3);
        const cv::v_float32x4 zero = cv::v_setzero_f32();
        const cv::v_float32x4 lanes(0.0F, 1.0F, 2.0F, 3.0F);
        // Two loads of four cover the span; the second one's pixels the
        // first has counted weigh nothing.
        const cv::v_float32x4 xa = cv::v_setall_f32(static_cast<float>(xLo)) + lanes;
        const cv::v_float32x4 xb = cv::v_setall_f32(static_cast<float>(xHi - 3)) + lanes;
        const cv::v_float32x4 wa = cv::v_max((cv::v_load(row + xLo) - vLevel) - vCut, zero);
        const cv::v_float32x4 beyond = xb > cv::v_setall_f32(static_cast<float>(xLo + 3));
        const cv::v_float32x4 wb = cv::v_max((cv::v_load(row + xHi - 3) - vLevel) - vCut, zero) & beyond;
        const float sw = cv::v_reduce_sum(wa + wb);
        const float sx = cv::v_reduce_sum(wa * xa + wb * xb);
        return sw > 0.0F ? sx / sw : fallback;
    }
#endif
    float sw = 0.0F;
    float sx = 0.0F;
    for (int x = xLo; x <= xHi; ++x) {
        const float w = std::max((row[x] - level) - cut3, 0.0F);
        sw += w;
        sx += w * static_cast<float>(x);
    }
    return sw > 0.0F ? sx / sw : fallback;
}

}  // namespace activelight::vision
