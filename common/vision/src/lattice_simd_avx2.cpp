// AVX2 kernels of the lattice detector, compiled with -mavx2 (no FMA, no
// contraction) and called only where the CPU has AVX2 (lattice_simd.h). This
// source includes no header with inline code besides the intrinsics, so no
// AVX2-compiled copy of a shared inline function can be linked in place of
// the baseline one.
#include "lattice_simd.h"

#include <immintrin.h>

namespace activelight::vision::avx2 {

namespace {

// `w` where it is positive, else 0 (std::max(w, 0.0F), as SpotScorer::score).
float positivePart(float w)
{
    return w < 0.0F ? 0.0F : w;
}

}  // namespace

void scoreRow(const float weights[3], float offset, const std::uint8_t* bgr, int count, float* out)
{
    // SpotScorer::score per lane: linear = ((w0 b + w1 g) + w2 r) + offset;
    // where red is clipped (>= 250) max(linear, core) as std::max takes it
    // (linear unless linear < core), core = ((w2 255 + w1+ g) + w0+ b) + offset.
    const __m256 w0 = _mm256_set1_ps(weights[0]);
    const __m256 w1 = _mm256_set1_ps(weights[1]);
    const __m256 w2 = _mm256_set1_ps(weights[2]);
    const __m256 off = _mm256_set1_ps(offset);
    const __m256 w0Pos = _mm256_set1_ps(positivePart(weights[0]));
    const __m256 w1Pos = _mm256_set1_ps(positivePart(weights[1]));
    const __m256 clipped = _mm256_set1_ps(weights[2] * 255.0F);
    const __m256 saturated = _mm256_set1_ps(250.0F);
    // Eight BGR pixels are 24 bytes: bytes 0-15 in `lo`, 16-23 in `hi`; each
    // channel's bytes gathered into the low 8 bytes of one register.
    const __m128i bLo = _mm_setr_epi8(0, 3, 6, 9, 12, 15, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
    const __m128i bHi = _mm_setr_epi8(-1, -1, -1, -1, -1, -1, 2, 5, -1, -1, -1, -1, -1, -1, -1, -1);
    const __m128i gLo = _mm_setr_epi8(1, 4, 7, 10, 13, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
    const __m128i gHi = _mm_setr_epi8(-1, -1, -1, -1, -1, 0, 3, 6, -1, -1, -1, -1, -1, -1, -1, -1);
    const __m128i rLo = _mm_setr_epi8(2, 5, 8, 11, 14, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
    const __m128i rHi = _mm_setr_epi8(-1, -1, -1, -1, -1, 1, 4, 7, -1, -1, -1, -1, -1, -1, -1, -1);
    // Inlined (called twice): out of line it reloads every constant per block.
    auto block = [&](int x) __attribute__((always_inline)) {
        const std::uint8_t* p = bgr + 3 * x;
        const __m128i lo = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
        const __m128i hi = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p + 16));
        auto channel = [&](const __m128i& fromLo, const __m128i& fromHi) {
            const __m128i bytes = _mm_or_si128(_mm_shuffle_epi8(lo, fromLo), _mm_shuffle_epi8(hi, fromHi));
            return _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(bytes));
        };
        const __m256 b = channel(bLo, bHi);
        const __m256 g = channel(gLo, gHi);
        const __m256 r = channel(rLo, rHi);
        const __m256 linear =
            _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(w0, b), _mm256_mul_ps(w1, g)), _mm256_mul_ps(w2, r)),
                          off);
        const __m256 isClipped = _mm256_cmp_ps(r, saturated, _CMP_GE_OQ);
        if (_mm256_movemask_ps(isClipped) == 0) {
            _mm256_storeu_ps(out + x, linear);  // no clipped red among the 8 (most pixels)
            return;
        }
        const __m256 core =
            _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(clipped, _mm256_mul_ps(w1Pos, g)), _mm256_mul_ps(w0Pos, b)), off);
        const __m256 larger = _mm256_blendv_ps(linear, core, _mm256_cmp_ps(linear, core, _CMP_LT_OQ));
        _mm256_storeu_ps(out + x, _mm256_blendv_ps(linear, larger, isClipped));
    };
    int x = 0;
    for (; x + 8 <= count; x += 8) {
        block(x);
    }
    if (x < count && count >= 8) {
        block(count - 8);  // the last 8 again: the overlap gets the same values
        return;
    }
    for (; x < count; ++x) {
        const std::uint8_t* p = bgr + 3 * x;
        const float b = p[0];
        const float g = p[1];
        const float r = p[2];
        const float linear = weights[0] * b + weights[1] * g + weights[2] * r + offset;
        if (p[2] < 250) {
            out[x] = linear;
            continue;
        }
        const float core = weights[2] * 255.0F + positivePart(weights[1]) * g + positivePart(weights[0]) * b + offset;
        out[x] = linear < core ? core : linear;
    }
}

int centroidRow(const float* scores, int x0, int x1, int y, int step, float floor, double sums[3])
{
    const __m256 floorV = _mm256_set1_ps(floor);
    const __m256 zero = _mm256_setzero_ps();
    const __m256 eight = _mm256_set1_ps(8.0F);
    const __m256 yv = _mm256_set1_ps(static_cast<float>(y));
    // Lanes off the sampling grid (x - x0 not a multiple of step) count nothing.
    const int odd = step == 1 ? -1 : 0;
    const int even = step <= 2 ? -1 : 0;
    const __m256 onGrid = _mm256_castsi256_ps(_mm256_setr_epi32(-1, odd, even, odd, -1, odd, even, odd));
    const auto fx = static_cast<float>(x0);
    __m256 xv = _mm256_setr_ps(fx, fx + 1.0F, fx + 2.0F, fx + 3.0F, fx + 4.0F, fx + 5.0F, fx + 6.0F, fx + 7.0F);
    __m256d accW = _mm256_setzero_pd();
    __m256d accX = _mm256_setzero_pd();
    __m256d accY = _mm256_setzero_pd();
    auto widen = [](const __m256& v) {
        return _mm256_add_pd(_mm256_cvtps_pd(_mm256_castps256_ps128(v)), _mm256_cvtps_pd(_mm256_extractf128_ps(v, 1)));
    };
    int x = x0;
    for (; x + 8 <= x1; x += 8, xv = _mm256_add_ps(xv, eight)) {
        __m256 v = _mm256_sub_ps(_mm256_loadu_ps(scores + x), floorV);
        const __m256 laser = _mm256_and_ps(_mm256_cmp_ps(v, zero, _CMP_GT_OQ), onGrid);
        if (_mm256_movemask_ps(laser) == 0) {
            continue;  // background, most of the box
        }
        v = _mm256_and_ps(v, laser);
        accW = _mm256_add_pd(accW, widen(v));
        accX = _mm256_add_pd(accX, widen(_mm256_mul_ps(v, xv)));
        accY = _mm256_add_pd(accY, widen(_mm256_mul_ps(v, yv)));
    }
    auto total = [](const __m256d& a) {
        const __m128d pair = _mm_add_pd(_mm256_castpd256_pd128(a), _mm256_extractf128_pd(a, 1));
        return _mm_cvtsd_f64(_mm_add_sd(pair, _mm_unpackhi_pd(pair, pair)));
    };
    sums[0] += total(accW);
    sums[1] += total(accX);
    sums[2] += total(accY);
    return x;
}

void cauchyWeights(const float* dx, const float* dy, const float* wk, std::size_t m, float tx, float ty, double h2,
                   double* w)
{
    const __m128 txv = _mm_set1_ps(tx);
    const __m128 tyv = _mm_set1_ps(ty);
    const __m256d one = _mm256_set1_pd(1.0);
    const __m256d h2v = _mm256_set1_pd(h2);
    std::size_t k = 0;
    for (; k + 4 <= m; k += 4) {
        const __m256d rx = _mm256_cvtps_pd(_mm_sub_ps(_mm_loadu_ps(dx + k), txv));
        const __m256d ry = _mm256_cvtps_pd(_mm_sub_ps(_mm_loadu_ps(dy + k), tyv));
        const __m256d r2 = _mm256_add_pd(_mm256_mul_pd(rx, rx), _mm256_mul_pd(ry, ry));
        const __m256d d = _mm256_add_pd(one, _mm256_div_pd(r2, h2v));
        _mm256_storeu_pd(w + k, _mm256_div_pd(_mm256_cvtps_pd(_mm_loadu_ps(wk + k)), d));
    }
    for (; k < m; ++k) {
        const double rx = dx[k] - tx;
        const double ry = dy[k] - ty;
        w[k] = wk[k] / (1.0 + (rx * rx + ry * ry) / h2);
    }
}

}  // namespace activelight::vision::avx2
