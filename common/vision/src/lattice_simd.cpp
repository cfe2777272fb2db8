// Run-time choice of the lattice detector's kernels (lattice_simd.h).
#include "lattice_simd.h"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace activelight::vision {

namespace {

bool cpuRunsAvx2()
{
#if defined(ACTIVELIGHT_LATTICE_AVX2)
    // Also checks that the operating system saves the AVX registers.
    return __builtin_cpu_supports("avx2") != 0;
#else
    return false;
#endif
}

LatticeSimd initialSimd()
{
    const bool available = latticeAvx2Available();
    LatticeSimd simd = available ? LatticeSimd::kAvx2 : LatticeSimd::kBaseline;
    const char* value = std::getenv("ACTIVELIGHT_LATTICE_SIMD");
    if (value != nullptr && !parseLatticeSimd(value, available, simd)) {
        std::fprintf(stderr,
                     "activelight: ACTIVELIGHT_LATTICE_SIMD=\"%s\" is not one of baseline, avx2, auto; "
                     "choosing automatically\n",
                     value);
        simd = available ? LatticeSimd::kAvx2 : LatticeSimd::kBaseline;
    }
    return simd;
}

std::atomic<LatticeSimd>& simdInUse()
{
    static std::atomic<LatticeSimd> simd{initialSimd()};
    return simd;
}

}  // namespace

bool latticeAvx2Available()
{
    static const bool available = cpuRunsAvx2();
    return available;
}

bool parseLatticeSimd(const char* value, bool avx2Available, LatticeSimd& out)
{
    if (std::strcmp(value, "baseline") == 0) {
        out = LatticeSimd::kBaseline;
        return true;
    }
    if (std::strcmp(value, "avx2") == 0 || std::strcmp(value, "auto") == 0 || value[0] == '\0') {
        out = avx2Available ? LatticeSimd::kAvx2 : LatticeSimd::kBaseline;
        return true;
    }
    return false;
}

LatticeSimd latticeSimd()
{
    return simdInUse().load(std::memory_order_relaxed);
}

LatticeSimd setLatticeSimd(LatticeSimd simd)
{
    if (simd == LatticeSimd::kAvx2 && !latticeAvx2Available()) {
        simd = LatticeSimd::kBaseline;
    }
    return simdInUse().exchange(simd, std::memory_order_relaxed);
}

}  // namespace activelight::vision
