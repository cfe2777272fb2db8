// Internal to the lattice detector: the reading of a column path's profile
// (one sample per image row, the largest and smallest score of the path's
// band across it) four rows at a time, and the listing of the profile's
// local maxima four samples at a time; each gives the bits of the
// row-by-row reading.
#pragma once

#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <cstddef>

namespace activelight::vision {

// Profile samples without a band (beyond the frame), and those whose band
// maximum has not been located yet.
inline constexpr int kPathOutside = -1;
inline constexpr int kPathUnsearched = -2;

// x of a path of `count` samples x[0..count), at reference positions
// tFirst, tFirst + 1, ..., at position `at`: linear between its samples,
// the end samples beyond them.
inline float pathXAtPosition(const float* x, int count, float tFirst, float at)
{
    const float u = std::clamp(at - tFirst, 0.0F, static_cast<float>(count - 1));
    const int k = static_cast<int>(u);
    if (k >= count - 1) {
        return x[count - 1];
    }
    const float f = u - static_cast<float>(k);
    return x[k] + f * (x[k + 1] - x[k]);
}

// Lists in order the samples s in [1, n - 1) of a profile that are local
// maxima (not below the sample before, above the one after) with a band
// (where[s] != kPathOutside); returns how many. `maxima` holds n - 2.
inline std::size_t listPathMaxima(const float* profile, const int* where, int n, int* maxima)
{
    std::size_t count = 0;
    int s = 1;
#if CV_SIMD128
    // Four samples at a time: the lanes that are maxima, lowest first.
    const cv::v_int32x4 outside = cv::v_setall_s32(kPathOutside);
    for (; s + 4 < n; s += 4) {
        const cv::v_float32x4 here = cv::v_load(profile + s);
        const int below = cv::v_signmask(here < cv::v_load(profile + s - 1));
        const int notAbove = cv::v_signmask(here <= cv::v_load(profile + s + 1));
        const int beyond = cv::v_signmask(cv::v_load(where + s) == outside);
        auto lanes = static_cast<unsigned>(~(below | notAbove | beyond) & 0xF);
        while (lanes != 0) {
            maxima[count++] = s + __builtin_ctz(lanes);
            lanes &= lanes - 1;
        }
    }
#endif
    // The rest one by one (without a branch per sample: whether a sample is
    // a maximum is as good as random to a branch predictor).
    for (; s + 1 < n; ++s) {
        maxima[count] = s;
        const bool inside = where[s] != kPathOutside;
        const bool rises = !(profile[s] < profile[s - 1]);
        const bool falls = !(profile[s] <= profile[s + 1]);
        count += (inside & rises & falls) ? 1U : 0U;
    }
    return count;
}

#if CV_SIMD128

// pathXAtPosition of four positions: in lanes (std::clamp as its two
// comparisons, the truncation, the same subtraction, product and sum)
// where they fall on consecutive samples k, k + 1, k + 2, k + 3 with
// k + 3 before the last sample, as the positions of four consecutive
// image rows do but where a rounding puts two of them on one sample;
// else position by position.
inline cv::v_float32x4 pathXAtPositions(const float* x, int count, float tFirst, const cv::v_float32x4& at)
{
    const cv::v_float32x4 zero = cv::v_setzero_f32();
    const cv::v_float32x4 last = cv::v_setall_f32(static_cast<float>(count - 1));
    const cv::v_int32x4 steps(0, 1, 2, 3);
    const cv::v_float32x4 rel = at - cv::v_setall_f32(tFirst);
    const cv::v_float32x4 u = cv::v_select(rel < zero, zero, cv::v_select(last < rel, last, rel));
    const cv::v_int32x4 index = cv::v_trunc(u);
    const int k = cv::v_extract_n<0>(index);
    if (k >= 0 && k + 3 < count - 1 && cv::v_check_all(index == cv::v_setall_s32(k) + steps)) {
        const cv::v_float32x4 a = cv::v_load(x + k);
        const cv::v_float32x4 b = cv::v_load(x + k + 1);
        return a + (u - cv::v_cvt_f32(index)) * (b - a);
    }
    float lanes[4];
    cv::v_store(lanes, at);
    return cv::v_float32x4(pathXAtPosition(x, count, tFirst, lanes[0]), pathXAtPosition(x, count, tFirst, lanes[1]),
                           pathXAtPosition(x, count, tFirst, lanes[2]), pathXAtPosition(x, count, tFirst, lanes[3]));
}

// The largest (`best`) and smallest (`least`) score of each of four
// bands rows[i][starts[i], starts[i] + width), 4 <= width <= 8: each
// row's two loads of four (overlapping where width < 8) give its lanes'
// extremes, and the four rows' vectors transposed the rows'. A maximum or
// minimum of finite values is the same value in any order.
inline void bandExtremesOfFour(const float* const rows[4], const int starts[4], int width, cv::v_float32x4& best,
                               cv::v_float32x4& least)
{
    cv::v_float32x4 hi[4];
    cv::v_float32x4 lo[4];
#pragma GCC unroll 4
    for (int k = 0; k < 4; ++k) {
        const cv::v_float32x4 a = cv::v_load(rows[k] + starts[k]);
        const cv::v_float32x4 b = cv::v_load(rows[k] + starts[k] + width - 4);
        hi[k] = cv::v_max(a, b);
        lo[k] = cv::v_min(a, b);
    }
    cv::v_float32x4 t0;
    cv::v_float32x4 t1;
    cv::v_float32x4 t2;
    cv::v_float32x4 t3;
    cv::v_transpose4x4(hi[0], hi[1], hi[2], hi[3], t0, t1, t2, t3);
    best = cv::v_max(cv::v_max(t0, t1), cv::v_max(t2, t3));
    cv::v_transpose4x4(lo[0], lo[1], lo[2], lo[3], t0, t1, t2, t3);
    least = cv::v_min(cv::v_min(t0, t1), cv::v_min(t2, t3));
}

#endif

}  // namespace activelight::vision
