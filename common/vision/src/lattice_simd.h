// Run-time choice of the lattice detector's data-parallel kernels (the colour
// score of a row, the MeanShift centroid sums, the Cauchy weights of the
// robust translation), as OpenCV dispatches its
// own: the baseline build (x86-64: SSE2 through OpenCV's universal
// intrinsics) everywhere, AVX2 versions where the CPU has AVX2. Both give
// the same bits: the same products and sums in the same order per pixel, no
// fused multiply-add (the AVX2 source is compiled with -mavx2 alone and
// -ffp-contract=off), and sums reordered only where they are exact.
#pragma once

#include <cstddef>
#include <cstdint>

namespace activelight::vision {

enum class LatticeSimd {
    kBaseline,  // the build's own instruction set (OpenCV's 128-bit intrinsics or scalar)
    kAvx2,      // 256-bit kernels, chosen when the CPU supports AVX2
};

// Whether this build has the AVX2 kernels and the CPU runs them.
bool latticeAvx2Available();

// The kernels in use. First use: AVX2 where available, unless the
// environment variable ACTIVELIGHT_LATTICE_SIMD is "baseline" (then always
// the baseline kernels); "avx2" or "auto" (or unset) choose automatically;
// any other value is reported on stderr and the automatic choice is used.
LatticeSimd latticeSimd();

// Selects the kernels (tests, benchmarks); kAvx2 where it is not available
// selects kBaseline. Returns the choice in use before.
LatticeSimd setLatticeSimd(LatticeSimd simd);

// Parses an ACTIVELIGHT_LATTICE_SIMD value: false for an unknown one.
bool parseLatticeSimd(const char* value, bool avx2Available, LatticeSimd& out);

namespace avx2 {

// SpotScorer::score of `count` BGR pixels into `out` (lattice.h scoreRow).
void scoreRow(const float weights[3], float offset, const std::uint8_t* bgr, int count, float* out);

// Adds to sums[0..2] the sums of v = scores[x] - floor (where v > 0), v * x
// and v * y over x = x0, x0 + step, ... of whole blocks of 8 pixels from x0
// (step 1, 2 or 4; each product as a float, as the scalar loop takes it),
// and returns the x after the last block (the caller finishes the row).
// Exact only where every partial sum is (centroidSums' condition).
int centroidRow(const float* scores, int x0, int x1, int y, int step, float floor, double sums[3]);

// The Cauchy weights of robustTranslation: w[k] = wk[k] / (1 + (rx^2 + ry^2)
// / h2) with rx = dx[k] - tx, ry = dy[k] - ty (float differences, then
// double), k < m; each as the scalar expression, four at a time.
void cauchyWeights(const float* dx, const float* dy, const float* wk, std::size_t m, float tx, float ty, double h2,
                   double* w);

}  // namespace avx2

}  // namespace activelight::vision
