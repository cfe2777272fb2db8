// Exact order statistics of small float arrays for the lattice detector's
// per-frame medians (the robust translation's start, the plane fit's scale).
#pragma once

#include <algorithm>
#include <cstddef>
#include <span>
#include <vector>

namespace activelight::vision {

// The value std::nth_element(first, first + k, last) leaves at first + k for
// a copy of `values` (the (k + 1)-th smallest; k < values.size()), without
// reordering `values`. `scratch` is working storage (resized as needed).
//
// std::nth_element's partitions take a data-dependent branch per comparison,
// about half of them mispredicted on unordered data. Here each partition
// writes every element to both ends of a buffer and advances the end it
// belongs to by a comparison result (no branch per element): elements below
// the pivot, equal to it, above it. The (k + 1)-th smallest is a value, and
// every float that compares equal to a nonzero, non-NaN value has its bits,
// so the answer is the bits nth_element returns. Two cases are left to
// std::nth_element on a copy of `values` in their order, as the callers did:
// a NaN anywhere (it compares unordered with everything, and where it ends
// up depends on the algorithm), and a zero answer (+0 and -0 compare equal,
// and which of them lands at k depends on the algorithm).
inline float nthSmallest(std::span<const float> values, std::size_t k, std::vector<float>& scratch)
{
    const std::size_t n = values.size();
    auto byNthElement = [&]() {
        scratch.assign(values.begin(), values.end());
        std::nth_element(scratch.begin(), scratch.begin() + static_cast<long>(k), scratch.end());
        return scratch[k];
    };
    bool ordered = true;
    for (const float v : values) {
        ordered &= v == v;
    }
    if (!ordered) {
        return byNthElement();
    }
    scratch.resize(2 * n);
    float* buffers[2] = {scratch.data(), scratch.data() + n};
    const float* from = values.data();
    std::size_t count = n;
    std::size_t rank = k;
    constexpr std::size_t kCounted = 8;
    // Expected about 2n element steps; a pathological order that keeps
    // choosing extreme pivots gives up after a bounded number of passes.
    for (int pass = 0; pass < 64; ++pass) {
        if (count <= kCounted) {
            // The element with fewer than rank + 1 values below it and at
            // least rank + 1 at or below it.
            for (std::size_t i = 0; i < count; ++i) {
                const float x = from[i];
                std::size_t below = 0;
                std::size_t atOrBelow = 0;
                for (std::size_t j = 0; j < count; ++j) {
                    below += from[j] < x ? 1U : 0U;
                    atOrBelow += from[j] <= x ? 1U : 0U;
                }
                if (below <= rank && rank < atOrBelow) {
                    return x != 0.0F ? x : byNthElement();
                }
            }
            break;  // not reached: some element has the rank
        }
        const float a = from[0];
        const float b = from[count / 2];
        const float c = from[count - 1];
        const float pivot = std::max(std::min(a, b), std::min(std::max(a, b), c));
        float* to = buffers[pass & 1];
        std::size_t lo = 0;
        std::size_t hi = 0;
        for (std::size_t i = 0; i < count; ++i) {
            const float x = from[i];
            to[lo] = x;
            to[count - 1 - hi] = x;
            lo += x < pivot ? 1U : 0U;
            hi += pivot < x ? 1U : 0U;
        }
        if (rank < lo) {
            from = to;
            count = lo;
        } else if (rank >= count - hi) {
            rank -= count - hi;
            from = to + (count - hi);
            count = hi;
        } else {
            return pivot != 0.0F ? pivot : byNthElement();
        }
    }
    return byNthElement();
}

}  // namespace activelight::vision
