// Internal to the lattice detector: the ordered assignment of a column's
// peaks to its rows (the dynamic programme of the matcher), on plain arrays.
#pragma once

#include "lattice_model.h"

#include <opencv2/core/hal/intrin.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <vector>

namespace activelight::vision {

// std::lower_bound(v.begin(), v.end(), key) of sorted `v` (its one index
// where the values reach `key`), walked to from index `at`.
inline size_t lowerBoundFrom(std::span<const float> v, size_t at, float key)
{
    while (at > 0 && !(v[at - 1] < key)) {
        --at;
    }
    while (at < v.size() && v[at] < key) {
        ++at;
    }
    return at;
}

// The run of peaks a row may match, row after row in path order over sorted
// peak positions: [first, last) are the peaks within maxShiftRows row
// spacings of the row's position.
struct PeakRun {
    size_t begin = 0;
    size_t middle = 0;
    size_t first = 0;
    size_t last = 0;

    // From below the run by a margin: its first peak is the first allowed
    // one before the row's position (or the first at or after it), its end
    // the first one after that not allowed. Sorted positions make that rise
    // then fall (rounding is monotone), so each bound is the one index where
    // its test changes: found by walking from the previous row's (the rows
    // come in path order, so it moves by about one peak), the index a binary
    // search gives.
    void advance(std::span<const float> peakT, float rowT, float rowGap, float maxShiftRows)
    {
        const size_t k = peakT.size();
        const float reach = 2.0F * maxShiftRows * rowGap + 1.0F;
        begin = lowerBoundFrom(peakT, begin, rowT - reach);
        middle = lowerBoundFrom(peakT, std::max(middle, begin), rowT);
        // A match of the row to a peak at t is allowed within maxShiftRows.
        const auto reachable = [&](size_t p) { return std::abs(peakT[p] - rowT) / rowGap <= maxShiftRows; };
        // First reachable in [begin, middle), else middle.
        first = std::clamp(first, begin, middle);
        while (first > begin && reachable(first - 1)) {
            --first;
        }
        while (first < middle && !reachable(first)) {
            ++first;
        }
        // First not reachable in [middle, k), else k.
        last = std::clamp(last, middle, k);
        while (last > middle && !reachable(last - 1)) {
            --last;
        }
        while (last < k && reachable(last)) {
            ++last;
        }
    }
};

// Four bytes, 0xff in lane i where bit i of `bits` (a v_signmask) is set.
inline std::uint32_t laneBytes(int bits)
{
    static constexpr std::uint32_t kLanes[16] = {
        0x00000000U, 0x000000ffU, 0x0000ff00U, 0x0000ffffU, 0x00ff0000U, 0x00ff00ffU, 0x00ffff00U, 0x00ffffffU,
        0xff000000U, 0xff0000ffU, 0xff00ff00U, 0xff00ffffU, 0xffff0000U, 0xffff00ffU, 0xffffff00U, 0xffffffffU,
    };
    return kLanes[bits & 15];
}

// The options of cells j = p + 1 of a row at `rowT` (row spacing `rowGap`,
// 3 sigma of position noise `noise3`, skip cost `skip`) that do not depend
// on the cells to their left, for each of `count` peaks at t[p], reached
// from the cells up[] of the row above: matching the row to peak p, up[p] +
// shiftCost * shift + displacedCost * min(1, z^2) with shift = |t - rowT| /
// rowGap and z = (t - rowT) / noise3, allowed where shift <= maxShiftRows,
// against skipping the row, up[p + 1] + skip. out[p] is the cheaper (the
// match on a tie), how[p] its move (2 match, 0 skip the row); several peaks
// at a time, the same expressions as the scalar ones.
inline void matchRun(const float* t, const float* up, size_t count, float rowT, float rowGap, float noise3,
                     float skip, const MatchParams& params, float* out, std::uint8_t* how)
{
    constexpr float kUnset = std::numeric_limits<float>::max();
    size_t p = 0;
#if CV_SIMD128
    const cv::v_float32x4 vRowT = cv::v_setall_f32(rowT);
    const cv::v_float32x4 vGap = cv::v_setall_f32(rowGap);
    const cv::v_float32x4 vNoise = cv::v_setall_f32(noise3);
    const cv::v_float32x4 vReach = cv::v_setall_f32(params.maxShiftRows);
    const cv::v_float32x4 vShiftCost = cv::v_setall_f32(params.shiftCost);
    const cv::v_float32x4 vDisplaced = cv::v_setall_f32(params.displacedCost);
    const cv::v_float32x4 vSkip = cv::v_setall_f32(skip);
    const cv::v_float32x4 vOne = cv::v_setall_f32(1.0F);
    const cv::v_float32x4 vUnset = cv::v_setall_f32(kUnset);
    for (; p + 4 <= count; p += 4) {
        const cv::v_float32x4 shiftPx = cv::v_load(t + p) - vRowT;
        const cv::v_float32x4 shift = cv::v_abs(shiftPx) / vGap;
        const cv::v_float32x4 z = shiftPx / vNoise;
        const cv::v_float32x4 zz = z * z;
        // std::min(1, zz): zz where zz < 1, else 1 (also for a NaN).
        const cv::v_float32x4 displaced = cv::v_select(zz < vOne, zz, vOne);
        const cv::v_float32x4 cost = (cv::v_load(up + p) + vShiftCost * shift) + vDisplaced * displaced;
        const cv::v_float32x4 match = cv::v_select(shift <= vReach, cost, vUnset);
        const cv::v_float32x4 rowSkip = cv::v_load(up + p + 1) + vSkip;
        const cv::v_float32x4 takeSkip = rowSkip < match;
        cv::v_store(out + p, cv::v_select(takeSkip, rowSkip, match));
        const std::uint32_t matched = ~laneBytes(cv::v_signmask(takeSkip)) & 0x02020202U;
        std::memcpy(how + p, &matched, sizeof matched);
    }
#endif
    for (; p < count; ++p) {
        const float shiftPx = t[p] - rowT;
        const float shift = std::abs(shiftPx) / rowGap;
        const float z = shiftPx / noise3;
        const float cost = up[p] + params.shiftCost * shift + params.displacedCost * std::min(1.0F, z * z);
        const float match = shift <= params.maxShiftRows ? cost : kUnset;
        const float rowSkip = up[p + 1] + skip;
        const bool takeSkip = rowSkip < match;
        out[p] = takeSkip ? rowSkip : match;
        how[p] = takeSkip ? 0 : 2;
    }
}

// A row of the programme from its cells' own options: cell[j] = min(option[j],
// cell[j - 1] + skipPeak[j - 1]) for j = 0..count-1 (no cell before the first),
// move[j] = 1 where leaving peak j - 1 over is strictly cheaper, else
// optionMove[j]. The chain of cells, one after the other.
inline void leaveOverChain(const float* option, const std::uint8_t* optionMove, const float* skipPeak,
                           size_t count, float* cell, std::uint8_t* move)
{
    float left = std::numeric_limits<float>::infinity();
    for (size_t j = 0; j < count; ++j) {
        const float c = j > 0 ? left + skipPeak[j - 1] : left;
        const bool leave = c < option[j];
        left = leave ? c : option[j];
        cell[j] = left;
        move[j] = leave ? 1 : optionMove[j];
    }
}

// The same row in closed form: with prefix[j] the sum of skipPeak[0..j-1],
// cell[j] = prefix[j] + min over l <= j of (option[l] - prefix[l]), and
// leaving peak j - 1 over is cheaper where the minimum over l < j is below
// option[j] - prefix[j]. The minima are a prefix minimum (no chain of
// additions), four cells at a time. Equal to leaveOverChain in exact
// arithmetic; the float sums differ from the chain's by their rounding (a
// few units in the last place of the row's largest cost). Every array holds
// `count` rounded up to a multiple of four entries (the lanes beyond count
// are computed and ignored: a minimum only reaches later cells).
inline void leaveOverScan(const float* option, const std::uint8_t* optionMove, const float* prefix,
                          size_t count, float* cell, std::uint8_t* move)
{
    size_t j = 0;
#if CV_SIMD128
    const cv::v_float32x4 vInf = cv::v_setall_f32(std::numeric_limits<float>::infinity());
    cv::v_float32x4 carry = vInf;
    for (; j < count; j += 4) {
        const cv::v_float32x4 s = cv::v_load(prefix + j);
        const cv::v_float32x4 d = cv::v_load(option + j) - s;
        // Inclusive prefix minimum of the four lanes, then of the row so far.
        const cv::v_float32x4 m1 = cv::v_min(d, cv::v_extract<3>(vInf, d));
        const cv::v_float32x4 m2 = cv::v_min(m1, cv::v_extract<2>(vInf, m1));
        const cv::v_float32x4 inclusive = cv::v_min(m2, carry);
        const cv::v_float32x4 exclusive = cv::v_extract<3>(carry, inclusive);
        carry = cv::v_setall_f32(cv::v_extract_n<3>(inclusive));
        cv::v_store(cell + j, inclusive + s);
        const std::uint32_t leave = laneBytes(cv::v_signmask(exclusive < d));
        std::uint32_t own = 0;
        std::memcpy(&own, optionMove + j, sizeof own);
        const std::uint32_t moves = (own & ~leave) | (leave & 0x01010101U);
        std::memcpy(move + j, &moves, sizeof moves);
    }
#else
    float best = std::numeric_limits<float>::infinity();
    for (; j < count; ++j) {
        const float d = option[j] - prefix[j];
        const bool leave = best < d;
        best = leave ? best : d;
        cell[j] = best + prefix[j];
        move[j] = leave ? 1 : optionMove[j];
    }
#endif
}

// Walks an assignment's moves (one per cell, rows of `stride`; 0 the row
// skipped, 1 the peak left over, 2 the row matched to the peak) back from
// the cell of m rows and k peaks, calling take(r, p) for every row r matched
// to peak p (from the last row back).
template <typename Moves, typename Take>
void traceAssignment(const Moves& move, size_t stride, size_t m, size_t k, Take&& take)
{
    size_t i = m;
    size_t j = k;
    while (i > 0 || j > 0) {
        const std::uint8_t mv = move[i * stride + j];
        if (mv == 2) {
            take(i - 1, j - 1);
            --i;
            --j;
        } else if (mv == 1) {
            --j;
        } else {
            --i;
        }
    }
}

// How each row of assignOrdered is filled (the same programme either way).
enum class AssignRows : std::uint8_t {
    kClosedForm,  // leaveOverScan
    kChain,       // leaveOverChain
};

// Ordered assignment of a column's peaks (positions peakT along the path, in
// path order, and the cost of leaving each over, skipPeak) to its rows
// (positions rowT, spacings rowGap, 3 sigma of position noise noise3, skip
// costs skipRow): every row may be skipped (missing dot), every peak left
// over (stray light), and a match costs a little per row spacing of shift
// plus up to displacedCost for a displacement beyond the row's scatter. Each
// cell takes the cheapest of: the row matched to the peak, the row skipped,
// the peak left over; on a tie the first in that order. take(r, p) is
// called for every row r that takes a peak p (from the last row back).
template <typename Take>
void assignOrdered(std::span<const float> rowT, std::span<const float> rowGap, std::span<const float> skipRow,
                   std::span<const float> noise3, std::span<const float> peakT, std::span<const float> skipPeak,
                   const MatchParams& params, AssignRows how, Take&& take)
{
    const size_t m = rowT.size();
    const size_t k = peakT.size();
    const size_t w = k + 1;
    // Rows padded to whole blocks of four cells.
    const size_t stride = (w + 3) / 4 * 4;
    thread_local std::vector<float> cost;
    thread_local std::vector<std::uint8_t> move;  // 0 skip row, 1 skip peak, 2 match
    thread_local std::vector<float> prefix;
    thread_local std::vector<float> position;
    thread_local std::vector<float> option;
    thread_local std::vector<std::uint8_t> optionMove;
    cost.resize((m + 1) * stride);
    move.resize((m + 1) * stride);
    prefix.assign(stride, 0.0F);
    for (size_t j = 1; j <= k; ++j) {
        prefix[j] = prefix[j - 1] + skipPeak[j - 1];
    }
    for (size_t j = k + 1; j < stride; ++j) {
        prefix[j] = prefix[k];
    }
    // Peaks beyond the last lie beyond every row's reach.
    position.assign(stride, std::numeric_limits<float>::infinity());
    std::copy(peakT.begin(), peakT.end(), position.begin());
    option.resize(stride + 1);
    optionMove.resize(stride + 1);
    optionMove[0] = 0;  // the others are written row by row
    // The first row: every peak left over.
    std::copy(prefix.begin(), prefix.end(), cost.begin());
    std::fill_n(move.begin(), stride, std::uint8_t{1});
    move[0] = 0;
    for (size_t i = 1; i <= m; ++i) {
        const size_t r = i - 1;
        const float* up = cost.data() + r * stride;
        float* row = cost.data() + i * stride;
        std::uint8_t* moveRow = move.data() + i * stride;
        // Every peak's match, allowed or not, against skipping the row: a
        // peak beyond the row's reach takes the skip, as if it were never
        // considered (the unset maximum loses to every finite cost).
        option[0] = up[0] + skipRow[r];
        matchRun(position.data(), up, stride, rowT[r], rowGap[r], noise3[r], skipRow[r], params, option.data() + 1,
                 optionMove.data() + 1);
        if (how == AssignRows::kClosedForm) {
            leaveOverScan(option.data(), optionMove.data(), prefix.data(), w, row, moveRow);
        } else {
            leaveOverChain(option.data(), optionMove.data(), skipPeak.data(), w, row, moveRow);
            std::fill(row + w, row + stride, std::numeric_limits<float>::max());
        }
    }
    traceAssignment(move, stride, m, k, take);
}

// match[r] = the peak row r takes, or -1.
inline void assignOrdered(std::span<const float> rowT, std::span<const float> rowGap,
                          std::span<const float> skipRow, std::span<const float> noise3,
                          std::span<const float> peakT, std::span<const float> skipPeak,
                          const MatchParams& params, AssignRows how, std::vector<int>& match)
{
    match.assign(rowT.size(), -1);
    assignOrdered(rowT, rowGap, skipRow, noise3, peakT, skipPeak, params, how,
                  [&](size_t r, size_t p) { match[r] = static_cast<int>(p); });
}

}  // namespace activelight::vision
