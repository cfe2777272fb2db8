// Per-frame work of the lattice detector: coarse rig motion (MeanShift or
// phase correlation) and the ordered matching of spots to dots along each
// column's search path.
#include "lattice_assign.h"
#include "lattice_model.h"
#include "lattice_path_sample.h"
#include "lattice_peak_fit.h"
#include "lattice_simd.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace activelight::vision {

namespace {

struct Peak {
    float t = 0.0F;       // arc position along the path
    cv::Point2f center;   // sub-pixel image position
    float strength = 0.0F;
};

std::vector<float>& pathProfile()
{
    thread_local std::vector<float> profile;
    return profile;
}

// Reference position along the path (t, the motion-compensated image y) of
// every profile sample.
std::vector<float>& pathPositions()
{
    thread_local std::vector<float> positions;
    return positions;
}

// Offset of a Gaussian's peak from the middle of three samples (a0 highest);
// a two-sample plateau (saturated core) gives its middle. The three
// logarithms at once (fastLog, within a few 1e-7 of ln).
float peakOffset(float am, float a0, float ap)
{
    constexpr float kTiny = 1e-3F;
#if CV_SIMD128
    const cv::v_float32x4 logs = fastLog(cv::v_float32x4(std::max(am, kTiny), std::max(a0, kTiny),
                                                         std::max(ap, kTiny), 1.0F));
    float l[4];
    cv::v_store(l, logs);
    const float lm = l[0];
    const float l0 = l[1];
    const float lp = l[2];
#else
    const float lm = fastLog(std::max(am, kTiny));
    const float l0 = fastLog(std::max(a0, kTiny));
    const float lp = fastLog(std::max(ap, kTiny));
#endif
    const float denominator = lm - 2.0F * l0 + lp;
    if (denominator >= -1e-6F) {
        return 0.0F;
    }
    return std::clamp(0.5F * (lm - lp) / denominator, -0.5F, 0.5F);
}

// x of the path at reference position t (linear between its samples).
float pathXAt(const ColumnPath& path, float t)
{
    const float s = std::clamp(t - static_cast<float>(path.yStart), 0.0F, static_cast<float>(path.x.size() - 1));
    const auto k = static_cast<size_t>(s);
    if (k + 1 >= path.x.size()) {
        return path.x.back();
    }
    const float f = s - static_cast<float>(k);
    return path.x[k] + f * (path.x[k + 1] - path.x[k]);
}

// Profile samples without a band (beyond the frame), and those whose
// band maximum has not been located yet.
constexpr int kOutside = kPathOutside;
constexpr int kUnsearched = kPathUnsearched;

// The first pixel of row[x0, x1) (x1 - x0 >= 4) whose score equals `best`,
// the band's largest.
int firstMaxAt(const float* row, int x0, int x1, float best)
{
#if CV_SIMD128
    const cv::v_float32x4 top = cv::v_setall_f32(best);
    for (int at = x0;; at += 4) {
        const int base = std::min(at, x1 - 4);
        const int lanes = cv::v_signmask(cv::v_load(row + base) == top);
        if (lanes != 0) {
            // The first lane at or after `at` (earlier lanes of an overlapping load were checked).
            const int shifted = lanes >> (at - base);
            if (shifted != 0) {
                return at + __builtin_ctz(static_cast<unsigned>(shifted));
            }
        }
    }
#else
    for (int x = x0; x < x1; ++x) {
        if (row[x] == best) {
            return x;
        }
    }
    return x0;
#endif
}

// Local maxima along the path of the brightest score across the band (one
// sample per image row): sub-pixel y from a three-point Gaussian fit, which
// neighbouring dots of a packed column do not pull, sub-pixel x from the
// centroid across the band. The path is placed by the common motion: a
// reference point p lies at p + motion + deform * (p - origin) in the image.
void findPathPeaks(ScorePlane& plane, const LatticeModel& model, const ColumnPath& path,
                   int column, cv::Point2f motion, const cv::Matx22f& deform, const MatchParams& params,
                   const cv::Rect& covered, std::vector<Peak>& peaks)
{
    const int band = static_cast<int>(std::ceil(model.bandHalf));
    const cv::Point2f o = model.deformOrigin;
    const float yScale = 1.0F + deform(1, 1);
    auto imageY = [&](float t) {
        return t + motion.y + deform(1, 0) * (pathXAt(path, t) - o.x) + deform(1, 1) * (t - o.y);
    };
    const auto tFirst = static_cast<float>(path.yStart);
    const float tLast = tFirst + static_cast<float>(path.x.size()) - 1.0F;
    const int yFirst = cvCeil(imageY(tFirst));
    const int n = std::max(0, cvFloor(imageY(tLast)) - yFirst + 1);
    std::vector<float>& profile = pathProfile();
    std::vector<float>& position = pathPositions();
    thread_local std::vector<float> floor;
    thread_local std::vector<int> where;
    thread_local std::vector<int> bandStart;
    float t = tFirst;
    // Without shear (the default: no deformation) the x term of the inverse
    // is zero and its path lookup can be skipped. The deformation and the
    // path are read into locals (the stores below could alias them); every
    // expression is evaluated as written, so the samples are the same bits.
    const float d00 = deform(0, 0);
    const float d01 = deform(0, 1);
    const float d10 = deform(1, 0);
    const float d11 = deform(1, 1);
    const bool sheared = d10 != 0.0F;
    // (The path's index through int: the same whole number, without the
    // conversions to and from a 64-bit unsigned.)
    const float* pathX = path.x.data();
    const auto pathSize = static_cast<int>(path.x.size());
    auto xAt = [&](float at) { return pathXAtPosition(pathX, pathSize, tFirst, at); };  // pathXAt
    const float mx = motion.x;
    const float my = motion.y;
    const float ox = o.x;
    const float oy = o.y;
    const int planeRows = plane.rows();
    const int planeCols = plane.cols();
    // Without any deformation (the default) the terms below are zeros and a
    // division by one: t = y - my and xc = round(xr + mx), the same bits.
    // Then every band and centroid the column reads lies within
    // round(path x + mx) +- (band + 2); where that and the samples' rows lie
    // inside the box the plane has scored (`covered`, within the frame), the
    // rows are read directly and no sample is beyond the frame.
    const bool plain = !sheared && d00 == 0.0F && d01 == 0.0F && d11 == 0.0F;
    const bool direct = plain && cvFloor(path.xMin + mx) - band - 3 >= covered.x &&
                        cvCeil(path.xMax + mx) + band + 3 < covered.x + covered.width && yFirst >= covered.y &&
                        yFirst + n <= covered.y + covered.height;
    // Read directly with bands of at least four pixels (the SIMD reading),
    // every sample writes all five of its entries below: their initial
    // values are never read, and the vectors are only sized.
    const auto size = static_cast<size_t>(n);
#if CV_SIMD128
    const bool overwritten = direct && 2 * band + 1 >= 4;
#else
    const bool overwritten = false;
#endif
    if (overwritten) {
        profile.resize(size);
        position.resize(size);
        floor.resize(size);
        where.resize(size);
    } else {
        profile.assign(size, 0.0F);
        position.assign(size, 0.0F);
        floor.assign(size, 0.0F);
        where.assign(size, kOutside);
    }
    bandStart.resize(size);
    float* profileOut = profile.data();
    float* positionOut = position.data();
    float* floorOut = floor.data();
    int* whereOut = where.data();
    int* bandOut = bandStart.data();
    auto sampleAll = [&](auto directTag) {
        constexpr bool kDirect = decltype(directTag)::value;
        for (int s = 0; s < n; ++s) {
            const int y = yFirst + s;
            int xc = 0;
            const float* row = nullptr;
            if constexpr (kDirect) {
                t = static_cast<float>(y) - my;
                positionOut[s] = t;
                xc = cvRound(xAt(t) + mx);
                row = plane.scoredRow(y);
            } else {
                // Inverse of imageY from the previous sample's x (x changes slowly along a path).
                const float shear = sheared ? d10 * (xAt(t) - ox) : 0.0F;
                t = (static_cast<float>(y) - my - shear + d11 * oy) / yScale;
                positionOut[s] = t;
                const float xr = xAt(t);
                xc = cvRound(xr + mx + d00 * (xr - ox) + d01 * (t - oy));
                if (y < 0 || y >= planeRows || xc - band < 0 || xc + band >= planeCols) {
                    continue;
                }
                row = plane.row(y, xc - band, xc + band + 1);
            }
            const int x0 = xc - band;
            const int x1 = xc + band + 1;
            // The band's largest score (its first pixel on ties) and its smallest.
#if CV_SIMD128
            if (x1 - x0 >= 4) {
                // Two loads of four cover the band (overlapping when it is shorter than eight).
                const cv::v_float32x4 a = cv::v_load(row + x0);
                const cv::v_float32x4 b = cv::v_load(row + x1 - 4);
                cv::v_float32x4 hi = cv::v_max(a, b);
                cv::v_float32x4 lo = cv::v_min(a, b);
                for (int x = x0 + 4; x + 4 < x1; x += 4) {
                    const cv::v_float32x4 c = cv::v_load(row + x);
                    hi = cv::v_max(hi, c);
                    lo = cv::v_min(lo, c);
                }
                const float best = cv::v_reduce_max(hi);
                floorOut[s] = cv::v_reduce_min(lo);
                bandOut[s] = x0;
                if (best != 0.0F) {
                    // A nonzero maximum has the bits of its pixel; where it
                    // lies is looked up for the peaks alone.
                    profileOut[s] = best;
                    whereOut[s] = kUnsearched;
                    continue;
                }
                whereOut[s] = firstMaxAt(row, x0, x1, best);
                profileOut[s] = row[whereOut[s]];
                continue;
            }
#endif
            float best = -std::numeric_limits<float>::max();
            float worst = std::numeric_limits<float>::max();
            for (int x = x0; x < x1; ++x) {
                const float v = row[x];
                if (v > best) {
                    best = v;
                    whereOut[s] = x;
                }
                worst = std::min(worst, v);
            }
            profileOut[s] = best;
            floorOut[s] = worst;
        }
    };
#if CV_SIMD128
    // Read directly with a band of at most eight pixels (band <= 3, as
    // bandHalf's clamp keeps it): four samples (image rows) at a time, in
    // the bits of the row-by-row reading (lattice_path_sample.h); rows
    // whose band maximum is zero get their first maximal pixel as there.
    if (overwritten && 2 * band + 1 <= 8) {
        const int width = 2 * band + 1;
        const cv::v_int32x4 steps(0, 1, 2, 3);
        const cv::v_float32x4 shiftX = cv::v_setall_f32(mx);
        const cv::v_float32x4 shiftY = cv::v_setall_f32(my);
        int s = 0;
        for (; s + 4 <= n; s += 4) {
            const cv::v_float32x4 at = cv::v_cvt_f32(cv::v_setall_s32(yFirst + s) + steps) - shiftY;
            cv::v_store(positionOut + s, at);
            int starts[4];
            cv::v_store(starts, cv::v_round(pathXAtPositions(pathX, pathSize, tFirst, at) + shiftX) -
                                    cv::v_setall_s32(band));
            const float* rows[4];
#pragma GCC unroll 4
            for (int k = 0; k < 4; ++k) {
                rows[k] = plane.scoredRow(yFirst + s + k);
            }
            cv::v_float32x4 best;
            cv::v_float32x4 least;
            bandExtremesOfFour(rows, starts, width, best, least);
            cv::v_store(profileOut + s, best);
            cv::v_store(floorOut + s, least);
            cv::v_store(bandOut + s, cv::v_load(starts));
            cv::v_store(whereOut + s, cv::v_setall_s32(kUnsearched));
            const int zeros = cv::v_signmask(best == cv::v_setzero_f32());
            for (int k = 0; zeros != 0 && k < 4; ++k) {
                if (((zeros >> k) & 1) != 0) {
                    whereOut[s + k] = firstMaxAt(rows[k], starts[k], starts[k] + width, 0.0F);
                    profileOut[s + k] = rows[k][whereOut[s + k]];
                }
            }
        }
        // The last rows one by one.
        for (; s < n; ++s) {
            const int y = yFirst + s;
            const float at = static_cast<float>(y) - my;
            positionOut[s] = at;
            const int x0 = cvRound(xAt(at) + mx) - band;
            const float* row = plane.scoredRow(y);
            const cv::v_float32x4 a = cv::v_load(row + x0);
            const cv::v_float32x4 b = cv::v_load(row + x0 + width - 4);
            const float best = cv::v_reduce_max(cv::v_max(a, b));
            floorOut[s] = cv::v_reduce_min(cv::v_min(a, b));
            bandOut[s] = x0;
            if (best != 0.0F) {
                profileOut[s] = best;
                whereOut[s] = kUnsearched;
            } else {
                whereOut[s] = firstMaxAt(row, x0, x0 + width, best);
                profileOut[s] = row[whereOut[s]];
            }
        }
    } else
#endif
    if (direct) {
        sampleAll(std::true_type{});
    } else {
        sampleAll(std::false_type{});
    }
    peaks.clear();
    // The local maxima first, then visited in path order.
    thread_local std::vector<int> maxima;
    maxima.resize(static_cast<size_t>(std::max(0, n - 2)));
    const size_t count = listPathMaxima(profile.data(), where.data(), n, maxima.data());
    size_t row = 0;
    for (size_t m = 0; m < count; ++m) {
        const int s = maxima[m];
        const auto us = static_cast<size_t>(s);
        const float yRef = position[us];
        while (row + 1 < path.rows.size() && std::abs(path.rowT[row + 1] - yRef) < std::abs(path.rowT[row] - yRef)) {
            ++row;
        }
        const DotModel& dot = model.dots[static_cast<size_t>(path.rows[row] * model.cols + column)];
        const float level = std::min({floor[us - 1], floor[us], floor[us + 1]});
        const float strength = profile[us] - level;
        if (strength < params.spotThreshold * dot.peak) {
            continue;
        }
        const float offset = peakOffset(profile[us - 1] - level, strength, profile[us + 1] - level);
        const int y = yFirst + s;
        if (where[us] == kUnsearched) {
            const int x0 = bandStart[us];
            where[us] = firstMaxAt(plane.scoredRow(y), x0, x0 + 2 * band + 1, profile[us]);
        }
        const int xPeak = where[us];
        const int xLo = std::max(0, xPeak - 2);
        const int xHi = std::min(plane.cols() - 1, xPeak + 2);
        const float* scores = direct ? plane.scoredRow(y) : plane.row(y, xLo, xHi + 1);
        const float xSub = spanCentroidX(scores, xLo, xHi, level, 0.3F * strength, static_cast<float>(xPeak));
        const float ySub = static_cast<float>(y) + offset;
        // One spot whose top is split by noise gives two maxima closer than
        // any two dots of the column: keep the stronger.
        const Peak peak{yRef + offset / yScale, cv::Point2f(xSub, ySub), strength};
        if (!peaks.empty() && peak.t - peaks.back().t < 0.4F * path.rowGap[row]) {
            if (peak.strength > peaks.back().strength) {
                peaks.back() = peak;
            }
            continue;
        }
        peaks.push_back(peak);
    }
}

// Ordered assignment of peaks to the path's rows: every row may be skipped
// (missing dot), every peak left over (stray light), and a match costs a
// little per row spacing of shift. The small shift cost lets a whole run of
// dots shifted by more than a row keep its identities.
void assignPeaks(const LatticeModel& model, const ColumnPath& path, int column,
                 const std::vector<Peak>& peaks, const MatchParams& params, FrameMatch& out, size_t firstPeak)
{
    const size_t m = path.rows.size();
    const size_t k = peaks.size();
    if (m == 0) {
        return;
    }
    float refPeak = 0.0F;
    for (int r : path.rows) {
        refPeak += model.dots[static_cast<size_t>(r * model.cols + column)].peak;
    }
    refPeak = std::max(refPeak / static_cast<float>(std::max<size_t>(1, m)), 1e-3F);
    // Per-row and per-peak terms once, not per cell.
    thread_local std::vector<float> skipRow;
    thread_local std::vector<float> noise3;
    thread_local std::vector<float> skipPeak;
    thread_local std::vector<float> peakT;
    skipRow.resize(m);
    noise3.resize(m);
    for (size_t i = 0; i < m; ++i) {
        const DotModel& dot = model.dots[static_cast<size_t>(path.rows[i] * model.cols + column)];
        skipRow[i] = params.skipCost * std::max(0.2F, dot.detectRate);
        noise3[i] = 3.0F * dot.positionNoise;
    }
    skipPeak.resize(k);
    peakT.resize(k);
    for (size_t j = 0; j < k; ++j) {
        skipPeak[j] = params.skipCost * std::min(1.0F, peaks[j].strength / refPeak);
        peakT[j] = peaks[j].t;
    }
    auto take = [&](size_t i, size_t j) {
        const auto d = static_cast<size_t>(path.rows[i] * model.cols + column);
        out.measured[d] = peaks[j].center;
        out.found[d] = 1;
        out.peak[d] = peaks[j].strength;
        out.peakTaken[firstPeak + j] = 1;
    };
    if (!params.followRuns) {
        assignOrdered(path.rowT, path.rowGap, skipRow, noise3, peakT, skipPeak, params, AssignRows::kClosedForm,
                      take);
        return;
    }
    // Following runs, a match's cost depends on the move of the cell it
    // comes from: the cells one after the other.
    const size_t w = k + 1;
    thread_local std::vector<float> cost;
    thread_local std::vector<std::uint8_t> move;  // 0 skip row, 1 skip peak, 2 match
    cost.resize((m + 1) * w);
    move.resize((m + 1) * w);
    const bool sortedPeaks = std::is_sorted(peakT.begin(), peakT.end());
    cost[0] = 0.0F;
    for (size_t j = 1; j <= k; ++j) {
        cost[j] = cost[j - 1] + skipPeak[j - 1];
        move[j] = 1;
    }
    PeakRun run;
    for (size_t i = 1; i <= m; ++i) {
        const size_t r = i - 1;
        const float* up = cost.data() + r * w;
        float* row = cost.data() + i * w;
        std::uint8_t* moveRow = move.data() + i * w;
        const float rowT = path.rowT[r];
        const float rowGap = path.rowGap[r];
        const float skip = skipRow[r];
        size_t first = 0;
        size_t last = k;
        if (sortedPeaks) {
            run.advance(peakT, rowT, rowGap, params.maxShiftRows);
            first = run.first;
            last = run.last;
        }
        row[0] = up[0] + skip;
        moveRow[0] = 0;
        float left = row[0];
        auto settle = [&](size_t j, float best, std::uint8_t how) {
            const float c = left + skipPeak[j - 1];
            if (c < best) {
                best = c;
                how = 1;
            }
            row[j] = best;
            moveRow[j] = how;
            left = best;
        };
        const size_t runStart = std::min(first, k);
        const size_t runEnd = std::max(runStart, std::min(last, k));
        for (size_t j = 1; j <= runStart; ++j) {
            settle(j, up[j] + skip, 0);
        }
        const float noise = noise3[r];
        for (size_t j = runStart + 1; j <= runEnd; ++j) {
            float best = std::numeric_limits<float>::max();
            std::uint8_t how = 0;
            const size_t p = j - 1;
            const float shiftPx = peakT[p] - rowT;
            const float shift = std::abs(shiftPx) / rowGap;
            if (shift <= params.maxShiftRows) {
                float z = shiftPx / noise;
                if (r > 0 && p > 0 && move[r * w + p] == 2) {
                    const DotModel& dot = model.dots[static_cast<size_t>(path.rows[r] * model.cols + column)];
                    const DotModel& prev = model.dots[static_cast<size_t>(path.rows[r - 1] * model.cols + column)];
                    const float change = shiftPx - (peaks[p - 1].t - path.rowT[r - 1]);
                    const float zChange = change / (3.0F * std::hypot(dot.positionNoise, prev.positionNoise));
                    z = std::abs(zChange) < std::abs(z) ? zChange : z;
                }
                best = up[p] + params.shiftCost * shift + params.displacedCost * std::min(1.0F, z * z);
                how = 2;
            }
            const float c = up[j] + skip;
            if (c < best) {
                best = c;
                how = 0;
            }
            settle(j, best, how);
        }
        for (size_t j = runEnd + 1; j <= k; ++j) {
            settle(j, up[j] + skip, 0);
        }
    }
    traceAssignment(move, w, m, k, take);
}

// Unmatched dots: is the profile around the expected position still bright?
void markLit(const LatticeModel& model, const ColumnPath& path, int column, const MatchParams& params,
             FrameMatch& out)
{
    const std::vector<float>& profile = pathProfile();
    const std::vector<float>& position = pathPositions();
    for (size_t i = 0; i < path.rows.size(); ++i) {
        const auto d = static_cast<size_t>(path.rows[i] * model.cols + column);
        if (out.found[d]) {
            continue;
        }
        const float half = 0.5F * path.rowGap[i] + 0.5F;
        const auto lo = std::lower_bound(position.begin(), position.end(), path.rowT[i] - half) - position.begin();
        const auto hi = std::upper_bound(position.begin(), position.end(), path.rowT[i] + half) - position.begin();
        float best = 0.0F;
        for (auto s = lo; s < hi; ++s) {
            best = std::max(best, profile[static_cast<size_t>(s)]);
        }
        out.lit[d] = best >= params.spotThreshold * model.dots[d].peak ? 1 : 0;
    }
}

}  // namespace

void matchFrame(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f motion,
                const MatchParams& params, FrameMatch& out, const cv::Matx22f& deform)
{
    ScorePlane plane(frameBgr, model.scorer);
    matchFrame(plane, model, motion, params, out, deform);
}

void matchFrame(ScorePlane& plane, const LatticeModel& model, cv::Point2f motion,
                const MatchParams& params, FrameMatch& out, const cv::Matx22f& deform, int coarseColumns)
{
    const size_t n = model.dots.size();
    out.measured.resize(n);
    out.found.assign(n, 0);
    out.peak.assign(n, 0.0F);
    out.lit.assign(n, 0);
    out.deform = deform;

    for (size_t d = 0; d < n; ++d) {
        out.measured[d] = expectedPosition(model, d, motion, deform);
    }
    // Whole rows at once (SIMD) rather than band by band; one pixel more on
    // every side for the rounding of the motion.
    const cv::Rect box = model.pathBox + cv::Point(cvRound(motion.x), cvRound(motion.y));
    const cv::Rect covered =
        cv::Rect(box.x - 1, box.y - 1, box.width + 2, box.height + 2) & cv::Rect(0, 0, plane.cols(), plane.rows());
    plane.cover(covered);
    thread_local std::vector<Peak> peaks;
    out.peakCenter.clear();
    out.peakStrength.clear();
    out.peakTaken.clear();
    out.columnPeaks.assign(static_cast<size_t>(model.cols) + 1, 0);
    for (int c = 0; c < model.cols; ++c) {
        const ColumnPath& path = model.columns[static_cast<size_t>(c)];
        const size_t first = out.peakCenter.size();
        out.columnPeaks[static_cast<size_t>(c)] = static_cast<int>(first);
        if (path.rows.empty() || !coarseColumn(c, model.cols, coarseColumns)) {
            continue;
        }
        findPathPeaks(plane, model, path, c, motion, deform, params, covered, peaks);
        for (const Peak& p : peaks) {
            out.peakCenter.push_back(p.center);
            out.peakStrength.push_back(p.strength);
        }
        out.peakTaken.resize(out.peakCenter.size(), 0);
        assignPeaks(model, path, c, peaks, params, out, first);
        markLit(model, path, c, params, out);
    }
    out.columnPeaks[static_cast<size_t>(model.cols)] = static_cast<int>(out.peakCenter.size());
}

namespace {

// Shift along the dot's line (pixels) at which its beam reaches forward
// distance `range`, searched from the flat ground's entry towards raised
// surfaces; NaN where the beam's table does not reach it.
float shiftAtRange(const DotModel& dot, float range)
{
    // Upwards from the ground a beam's points come nearer the rover: the
    // ranges fall, so the entry is found by bisection.
    const std::vector<float>& s = dot.shiftTable;
    const std::vector<float>& x = dot.rangeTable;
    size_t lo = dot.groundIndex;
    size_t hi = s.size() - 1;
    if (lo >= hi || !(x[lo] >= range) || !(x[hi] <= range)) {
        return std::numeric_limits<float>::quiet_NaN();
    }
    while (hi - lo > 1) {
        const size_t mid = (lo + hi) / 2;
        (x[mid] >= range ? lo : hi) = mid;
    }
    const float a = x[lo];
    const float b = x[hi];
    return a != b ? s[lo] + (s[hi] - s[lo]) * (range - a) / (b - a) : s[lo];
}

}  // namespace

int matchFaces(const LatticeModel& model, cv::Point2f motion, FrameMatch& match)
{
    if (!model.metric || match.columnPeaks.size() != static_cast<size_t>(model.cols) + 1) {
        return 0;
    }
    const float acrossTol = std::max(1.0F, 3.0F * model.acrossNoise);
    int changed = 0;
    for (int c = 0; c < model.cols; ++c) {
        const ColumnPath& path = model.columns[static_cast<size_t>(c)];
        const auto m = static_cast<int>(path.rows.size());
        const auto first = static_cast<size_t>(match.columnPeaks[static_cast<size_t>(c)]);
        const int k = match.columnPeaks[static_cast<size_t>(c) + 1] - static_cast<int>(first);
        if (m < kFaceBeams || k < kFaceBeams) {
            continue;
        }
        const cv::Point2f* center = match.peakCenter.data() + first;
        const float* strength = match.peakStrength.data() + first;
        const std::uint8_t* takenBy = match.peakTaken.data() + first;
        int taken = 0;
        for (int j = 0; j < k; ++j) {
            taken += takenBy[j] ? 1 : 0;
        }
        if (taken >= k) {
            continue;  // every peak is some row's already
        }
        auto dotAt = [&](int i) { return static_cast<size_t>(path.rows[static_cast<size_t>(i)] * model.cols + c); };
        float foundStrength = 0.0F;
        for (int i = 0; i < m; ++i) {
            foundStrength += match.found[dotAt(i)] ? match.peak[dotAt(i)] : 0.0F;
        }
        // Rows outside a run over path rows [rowLo, rowHi] whose peaks span
        // image rows [yLo, yHi] keep their match where it lies beyond the run
        // in the same order.
        auto keeps = [&](int i, int rowLo, float yLo, float yHi) {
            const size_t d = dotAt(i);
            return match.found[d] && (i < rowLo ? match.measured[d].y < yLo : match.measured[d].y > yHi);
        };
        // Spot strength the rows explain with a run there.
        auto explained = [&](int rowLo, int rowHi, int peakLo, int peakHi) {
            float sum = 0.0F;
            float yLo = std::numeric_limits<float>::max();
            float yHi = -yLo;
            for (int j = peakLo; j <= peakHi; ++j) {
                sum += strength[j];
                yLo = std::min(yLo, center[j].y);
                yHi = std::max(yHi, center[j].y);
            }
            for (int i = 0; i < m; ++i) {
                if ((i < rowLo || i > rowHi) && keeps(i, rowLo, yLo, yHi)) {
                    sum += match.peak[dotAt(i)];
                }
            }
            return sum;
        };
        // Farther beams lie the other way along the path than `raised`.
        const int step = model.dots[dotAt(m / 2)].raised.y > 0.0F ? -1 : 1;
        // Residuals of peak p on path row i: along the row's line from
        // its place, and across it.
        auto offsets = [&](int i, int p) {
            const size_t d = dotAt(i);
            const DotModel& dot = model.dots[d];
            const cv::Point2f v = center[p] - expectedPosition(model, d, motion, match.deform);
            return std::pair<float, float>(v.dot(dot.raised), v.x * -dot.raised.y + v.y * dot.raised.x);
        };
        // A run takes consecutive peaks from its base on, and must take one
        // the match left over: the last such peak in the run's direction
        // bounds where a base can lie.
        int lastLeft = -1;
        for (int j = 0; j < k; ++j) {
            if (!takenBy[j] && (lastLeft < 0 || (step < 0 ? j < lastLeft : j > lastLeft))) {
                lastLeft = j;
            }
        }
        int bestBase = -1;
        int bestPeak = -1;
        int bestLength = 0;
        float bestGain = 0.0F;
        // Rows and peaks both come in image-y order along the path. A base
        // lies within a row of its place, between it and the nearer row's
        // place (a face beyond the nearer row's ground point puts the base's
        // spot short of that row's place, where the face's foot would be):
        // for each peak the rows whose places are next to it.
        thread_local std::vector<cv::Point2f> places;
        thread_local std::vector<float> frontRanges;
        places.resize(static_cast<size_t>(m));
        frontRanges.assign(static_cast<size_t>(m), std::numeric_limits<float>::quiet_NaN());
        for (int i = 0; i < m; ++i) {
            places[static_cast<size_t>(i)] = expectedPosition(model, dotAt(i), motion, match.deform);
        }
        int next = 0;  // first row whose place lies below the peak in the image
        for (int j0 = 0; j0 < k; ++j0) {
            while (next < m && places[static_cast<size_t>(next)].y <= center[j0].y) {
                ++next;
            }
            if (step < 0 ? j0 < lastLeft : j0 > lastLeft) {
                continue;
            }
            for (int i0 = std::max(0, next - 2); i0 <= std::min(m - 1, next + 1); ++i0) {
                const DotModel& base = model.dots[dotAt(i0)];
                const int nearer = i0 - step;
                const bool hasFront = nearer >= 0 && nearer < m;
                if (base.shiftTable.empty() || (hasFront && model.dots[dotAt(nearer)].shiftTable.empty())) {
                    continue;
                }
                const cv::Point2f place = places[static_cast<size_t>(i0)];
                const float maxAlong =
                    hasFront ? (places[static_cast<size_t>(nearer)] - place).dot(base.raised) + kFaceTolerancePx
                             : base.shiftTable.back();
                const float along = (center[j0] - place).dot(base.raised);
                if (!(along > kFaceTolerancePx) || along > maxAlong) {
                    continue;
                }
                const float across = offsets(i0, j0).second;
                if (std::abs(across) > acrossTol) {
                    continue;
                }
                const float baseRange = rangeFromShift(base, along);
                // The face stands beyond the nearer row's ground point (within
                // the tolerance: that beam may meet its foot): the nearer
                // beams land on the ground before it.
                if (hasFront) {
                    float& frontRange = frontRanges[static_cast<size_t>(i0)];
                    if (std::isnan(frontRange)) {
                        frontRange = rangeFromShift(model.dots[dotAt(nearer)], kFaceTolerancePx);
                    }
                    if (!(frontRange < baseRange)) {
                        continue;
                    }
                }
                float rangeSum = baseRange;
                float range = baseRange;
                int length = 1;
                for (int i = i0 + step, j = j0 + step; i >= 0 && i < m && j >= 0 && j < k; i += step, j += step) {
                    const DotModel& dot = model.dots[dotAt(i)];
                    const float predicted = shiftAtRange(dot, range);
                    if (!std::isfinite(predicted)) {
                        break;
                    }
                    const auto [a, x] = offsets(i, j);
                    if (std::abs(a - predicted) > kFaceTolerancePx || std::abs(x) > acrossTol) {
                        break;
                    }
                    // A vertical face keeps one range; the mean of the run's
                    // follows a curved or leaning one without drifting a pixel a row.
                    rangeSum += rangeFromShift(dot, a);
                    ++length;
                    range = rangeSum / static_cast<float>(length);
                }
                if (length < kFaceBeams) {
                    continue;
                }
                const int i1 = i0 + step * (length - 1);
                const int j1 = j0 + step * (length - 1);
                bool leaves = false;  // a peak of the run the match left over
                for (int j = std::min(j0, j1); j <= std::max(j0, j1); ++j) {
                    leaves = leaves || !takenBy[j];
                }
                const float gain =
                    explained(std::min(i0, i1), std::max(i0, i1), std::min(j0, j1), std::max(j0, j1)) - foundStrength;
                if (leaves && gain > bestGain) {
                    bestBase = i0;
                    bestPeak = j0;
                    bestLength = length;
                    bestGain = gain;
                }
            }
        }
        if (bestBase < 0) {
            continue;
        }
        // The run's rows take its peaks (the column then explains more of
        // its peaks as beams); rows outside it matched to one of them, or
        // beyond it in the other order, give theirs up.
        const int lastRow = bestBase + step * (bestLength - 1);
        const int lastPeak = bestPeak + step * (bestLength - 1);
        const int peakLo = std::min(bestPeak, lastPeak);
        const int peakHi = std::max(bestPeak, lastPeak);
        const int rowLo = std::min(bestBase, lastRow);
        const int rowHi = std::max(bestBase, lastRow);
        float yLo = std::numeric_limits<float>::max();
        float yHi = -yLo;
        for (int j = peakLo; j <= peakHi; ++j) {
            yLo = std::min(yLo, center[j].y);
            yHi = std::max(yHi, center[j].y);
        }
        for (int i = 0; i < m; ++i) {
            const size_t d = dotAt(i);
            if (i >= rowLo && i <= rowHi) {
                const int p = bestPeak + (i - bestBase);
                match.measured[d] = center[p];
                match.found[d] = 1;
                match.peak[d] = strength[p];
                match.lit[d] = 0;
                continue;
            }
            if (!match.found[d]) {
                continue;
            }
            if (!keeps(i, rowLo, yLo, yHi)) {
                match.found[d] = 0;
                match.lit[d] = 1;
                match.measured[d] = expectedPosition(model, d, motion, match.deform);
            }
        }
        ++changed;
    }
    return changed;
}

std::optional<cv::Point2f> scoreCentroid(const cv::Mat& frameBgr, const LatticeModel& model, cv::Rect box)
{
    ScorePlane plane(frameBgr, model.scorer);
    return scoreCentroid(plane, box);
}

namespace {

// Only clearly laser pixels pull the MeanShift window: a third of a mean spot's score.
constexpr float kCentroidFloor = 0.35F;

// Sums of v = score - kCentroidFloor (where positive), v * x and v * y over a
// window's sampling grid (every `step`-th pixel from its origin).
struct CentroidSums {
    double sw = 0.0;
    double sx = 0.0;
    double sy = 0.0;
    // Every sum is exact (see centroidSums), so sums of parts give the same bits.
    bool exact = false;
};

int centroidSampleStep(const ScorePlane& plane)
{
    return std::max(1, plane.cols() / 320);
}

// Whether every sum over `box` is exact: below 2^27 even if every sample
// had the scorer's largest possible score.
bool exactCentroidSums(const ScorePlane& plane, cv::Rect box)
{
    const int step = centroidSampleStep(plane);
    const SpotScorer& scorer = plane.scorer();
    const double maxScore = 255.0 * (std::max(scorer.weights[0], 0.0F) + std::max(scorer.weights[1], 0.0F) +
                                     std::max(scorer.weights[2], 0.0F)) +
                            scorer.offset;
    const double samples = static_cast<double>(box.width) * box.height / (static_cast<double>(step) * step) + 1.0;
    const double maxTotal =
        samples * std::max(0.0, maxScore - kCentroidFloor) * std::max(1, std::max(box.x + box.width, box.y + box.height));
    return maxTotal < 134217728.0;  // 2^27
}

// `box` is clipped to the frame.
CentroidSums centroidSums(ScorePlane& plane, cv::Rect box)
{
    constexpr float kFloor = kCentroidFloor;
    const int step = centroidSampleStep(plane);
    CentroidSums out;
    double sw = 0.0;
    double sx = 0.0;
    double sy = 0.0;
    // Whole rows are summed in SIMD blocks (8 pixels with AVX2, else 4), even
    // with step 2. Every term
    // (v, v * x, v * y, as floats) is a multiple of 2^-25: v = score - 0.35
    // with score > 0.35, x and y integers. Sums of such terms below 2^27
    // are exact in double, so any summation order gives the same bits as
    // the pixel-by-pixel loop; the SIMD sums are used when the largest
    // possible total stays below that.
    const int x1 = box.x + box.width;
    out.exact = exactCentroidSums(plane, box);
    const bool useAvx2 = latticeSimd() == LatticeSimd::kAvx2;
    for (int y = box.y; y < box.y + box.height; y += step) {
        const float* scores = plane.row(y, box.x, x1);
        int x = box.x;
        if (useAvx2 && 4 % step == 0 && out.exact) {
            double sums[3] = {sw, sx, sy};
            x = avx2::centroidRow(scores, x, x1, y, step, kFloor, sums);
            sw = sums[0];
            sx = sums[1];
            sy = sums[2];
        }
#if CV_SIMD128 && CV_SIMD128_64F
        else if (4 % step == 0 && out.exact) {
            const cv::v_float32x4 floor = cv::v_setall_f32(kFloor);
            const cv::v_float32x4 zero = cv::v_setzero_f32();
            const cv::v_float32x4 four = cv::v_setall_f32(4.0F);
            const cv::v_float32x4 yv = cv::v_setall_f32(static_cast<float>(y));
            // Lanes off the sampling grid (step 2: every other pixel) count nothing.
            const cv::v_float32x4 lane(1.0F, step == 1 ? 1.0F : 0.0F, step <= 2 ? 1.0F : 0.0F, step == 1 ? 1.0F : 0.0F);
            const cv::v_float32x4 onGrid = lane == cv::v_setall_f32(1.0F);
            cv::v_float32x4 xv(static_cast<float>(x), static_cast<float>(x + 1), static_cast<float>(x + 2),
                               static_cast<float>(x + 3));
            cv::v_float64x2 accW = cv::v_setzero_f64();
            cv::v_float64x2 accX = cv::v_setzero_f64();
            cv::v_float64x2 accY = cv::v_setzero_f64();
            for (; x + 4 <= x1; x += 4, xv += four) {
                cv::v_float32x4 v = cv::v_load(scores + x) - floor;
                const cv::v_float32x4 laser = (v > zero) & onGrid;
                if (!cv::v_check_any(laser)) {
                    continue;  // background, most of the box
                }
                v = cv::v_select(laser, v, zero);
                const cv::v_float32x4 vx = v * xv;
                const cv::v_float32x4 vy = v * yv;
                accW += cv::v_cvt_f64(v) + cv::v_cvt_f64_high(v);
                accX += cv::v_cvt_f64(vx) + cv::v_cvt_f64_high(vx);
                accY += cv::v_cvt_f64(vy) + cv::v_cvt_f64_high(vy);
            }
            sw += cv::v_reduce_sum(accW);
            sx += cv::v_reduce_sum(accX);
            sy += cv::v_reduce_sum(accY);
        }
#endif
        for (; x < x1; x += step) {
            const float v = scores[x] - kFloor;
            if (v > 0.0F) {
                sw += v;
                sx += v * x;
                sy += v * y;
            }
        }
    }
    out.sw = sw;
    out.sx = sx;
    out.sy = sy;
    return out;
}

// Adds (sign +1) or takes away (-1) the sums over `part` of the window
// sampling grid anchored at `anchor`; every term as in centroidSums.
void addCentroidPart(ScorePlane& plane, cv::Rect part, cv::Point anchor, int step, double sign, CentroidSums& m)
{
    if (part.width <= 0 || part.height <= 0) {
        return;
    }
    auto firstOnGrid = [step](int from, int origin) { return from + ((origin - from) % step + step) % step; };
    const int x0 = firstOnGrid(part.x, anchor.x);
    const int x1 = part.x + part.width;
    for (int y = firstOnGrid(part.y, anchor.y); y < part.y + part.height; y += step) {
        const float* scores = plane.row(y, part.x, x1);
        for (int x = x0; x < x1; x += step) {
            const float v = scores[x] - kCentroidFloor;
            if (v > 0.0F) {
                m.sw += sign * v;
                m.sx += sign * (v * x);
                m.sy += sign * (v * y);
            }
        }
    }
}

// The moments of window `next` from those of `previous` (both clipped to
// the frame): the strips `previous` covers and `next` does not taken away,
// those `next` covers and `previous` does not added. Exact sums only, on
// the same sampling grid, and only while most of the window stays; else the
// whole window again.
CentroidSums movedCentroidSums(ScorePlane& plane, const CentroidSums& before, cv::Rect previous, cv::Rect next)
{
    const int step = centroidSampleStep(plane);
    const cv::Rect common = previous & next;
    if (!before.exact || (previous.x - next.x) % step != 0 || (previous.y - next.y) % step != 0 ||
        2 * static_cast<long>(common.area()) <= static_cast<long>(next.area())) {
        return centroidSums(plane, next);
    }
    if (!exactCentroidSums(plane, next)) {
        return centroidSums(plane, next);
    }
    CentroidSums out;
    out.sw = before.sw;
    out.sx = before.sx;
    out.sy = before.sy;
    out.exact = true;
    const cv::Point anchor = next.tl();
    // Rows of `from` above and below `common`, then the parts of its middle rows left and right of it.
    auto outside = [&](cv::Rect from, double sign) {
        addCentroidPart(plane, cv::Rect(from.x, from.y, from.width, common.y - from.y), anchor, step, sign, out);
        addCentroidPart(plane, cv::Rect(from.x, common.br().y, from.width, from.br().y - common.br().y), anchor, step, sign,
                out);
        addCentroidPart(plane, cv::Rect(from.x, common.y, common.x - from.x, common.height), anchor, step, sign, out);
        addCentroidPart(plane, cv::Rect(common.br().x, common.y, from.br().x - common.br().x, common.height), anchor, step,
                sign, out);
    };
    outside(previous, -1.0);
    outside(next, 1.0);
    return out;
}

}  // namespace

std::optional<cv::Point2f> scoreCentroid(ScorePlane& plane, cv::Rect box)
{
    box &= cv::Rect(0, 0, plane.cols(), plane.rows());
    const CentroidSums m = centroidSums(plane, box);
    if (m.sw <= 0.0) {
        return std::nullopt;
    }
    return cv::Point2f(static_cast<float>(m.sx / m.sw), static_cast<float>(m.sy / m.sw));
}

cv::Point2f meanShiftMotion(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f start)
{
    ScorePlane plane(frameBgr, model.scorer);
    return meanShiftMotion(plane, model, start);
}

cv::Point2f meanShiftMotion(ScorePlane& plane, const LatticeModel& model, cv::Point2f start)
{
    cv::Point2f motion = start;
    const cv::Rect frame(0, 0, plane.cols(), plane.rows());
    cv::Rect previous;
    CentroidSums sums;
    for (int iteration = 0; iteration < 5; ++iteration) {
        const cv::Rect box = (model.nearBox + cv::Point(cvRound(motion.x), cvRound(motion.y))) & frame;
        if (iteration > 0 && box == previous) {
            // The same window gives the same centroid, i.e. the same motion again: settled.
            break;
        }
        // scoreCentroid(plane, box), from the last window's sums where they are exact.
        sums = iteration == 0 ? centroidSums(plane, box) : movedCentroidSums(plane, sums, previous, box);
        previous = box;
        if (sums.sw <= 0.0) {
            return motion;
        }
        cv::Point2f next = cv::Point2f(static_cast<float>(sums.sx / sums.sw), static_cast<float>(sums.sy / sums.sw)) -
                           model.meanShiftRef;
        // A window that loses dots (a precipice) runs away: bound the step.
        const cv::Point2f step = next - start;
        const float length = std::hypot(step.x, step.y);
        if (length > model.maxMotionStep) {
            next = start + step * (model.maxMotionStep / length);
        }
        const bool settled = std::hypot(next.x - motion.x, next.y - motion.y) < 0.25F;
        motion = next;
        if (settled) {
            break;
        }
    }
    return motion;
}

cv::Point2f phaseMotion(const cv::Mat& frameBgr, const LatticeModel& model)
{
    if (model.phaseRef.empty() || (model.phaseBox & cv::Rect(0, 0, frameBgr.cols, frameBgr.rows)) != model.phaseBox) {
        return {0.0F, 0.0F};
    }
    const cv::Mat patch = scoreImage(frameBgr(model.phaseBox), model.scorer);
    const cv::Point2d shift = cv::phaseCorrelate(model.phaseRef, patch, model.phaseWindow);
    return cv::Point2f(static_cast<float>(shift.x), static_cast<float>(shift.y)) + model.phaseOffset;
}

namespace {

// The largest score of pixel (x, y) and its four neighbours, which cover a
// sub-pixel position rounded to (x, y); (x, y) is at least one pixel inside
// the plane. rowAt(y, x0, x1) gives row y scored at least over [x0, x1); the
// row is read first, then the one below and the one above.
template <typename RowAt>
float crossMaxOf(RowAt&& rowAt, int x, int y)
{
    const float* c = rowAt(y, x - 1, x + 2);
    float v = c[x];
    v = std::max(v, c[x + 1]);
    v = std::max(v, c[x - 1]);
    v = std::max(v, rowAt(y + 1, x, x + 1)[x]);
    v = std::max(v, rowAt(y - 1, x, x + 1)[x]);
    return v;
}

// Scoring the rows on demand.
float crossMax(ScorePlane& plane, int x, int y)
{
    return crossMaxOf([&](int r, int x0, int x1) { return plane.row(r, x0, x1); }, x, y);
}

// For a neighbourhood the plane has already scored, read directly.
float scoredCrossMax(const ScorePlane& plane, int x, int y)
{
    return crossMaxOf([&](int r, int /*x0*/, int /*x1*/) { return plane.scoredRow(r); }, x, y);
}

// latticeEvidence with each valid dot's deformation term deform * (ref -
// origin) given (the same for every candidate motion of resolveAlias);
// nullptr for a zero deformation, whose terms are zeros: adding them
// changes no position. Minus infinity once the terms read plus the largest
// possible term (1) for each dot not read yet cannot pass `bar`, with room
// for the rounding of the float sum (as packedEvidenceAbove); the sum in
// dot order where it can.
float evidenceWithDeformation(ScorePlane& plane, const LatticeModel& model, cv::Point2f motion,
                              const std::vector<cv::Point2f>* deformed,
                              float bar = -std::numeric_limits<float>::infinity())
{
    // The rounded positions first; the neighbourhoods inside the frame's
    // interior are scored as one box (whole rows, SIMD) and read directly:
    // the same scores, in the same order, as reading them one by one.
    thread_local std::vector<cv::Point> at;
    at.resize(model.dots.size());
    int x0 = plane.cols();
    int y0 = plane.rows();
    int x1 = -1;
    int y1 = -1;
    size_t valid = 0;
    for (size_t i = 0; i < model.dots.size(); ++i) {
        if (!model.dots[i].valid) {
            continue;
        }
        ++valid;
        cv::Point2f p = model.dots[i].ref + motion;
        if (deformed != nullptr) {
            p += (*deformed)[i];
        }
        at[i] = cv::Point(cvRound(p.x), cvRound(p.y));
        if (at[i].x >= 1 && at[i].y >= 1 && at[i].x + 1 < plane.cols() && at[i].y + 1 < plane.rows()) {
            x0 = std::min(x0, at[i].x - 1);
            x1 = std::max(x1, at[i].x + 1);
            y0 = std::min(y0, at[i].y - 1);
            y1 = std::max(y1, at[i].y + 1);
        }
    }
    if (x0 <= x1) {
        plane.cover(cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1));
    }
    const auto count = static_cast<double>(valid);
    // (terms read) + (dots not read) - count, against bar - slack - count.
    const double limit = static_cast<double>(bar) - (count * count * 0x1p-23 + 1e-3) - count;
    double reach = 0.0;
    float sum = 0.0F;
    for (size_t i = 0; i < model.dots.size(); ++i) {
        const DotModel& dot = model.dots[i];
        if (!dot.valid) {
            continue;
        }
        const int x = at[i].x;
        const int y = at[i].y;
        float best = -0.5F;
        if (x >= 1 && y >= 1 && x + 1 < plane.cols() && y + 1 < plane.rows()) {
            best = std::clamp(scoredCrossMax(plane, x, y) / dot.peak, -0.5F, 1.0F);
        }
        sum += best;
        reach += static_cast<double>(best) - 1.0;
        if (reach <= limit) {
            return -std::numeric_limits<float>::infinity();
        }
    }
    return sum;
}

// The valid dots of latticeEvidence packed for resolveAlias's nine
// placements: reference, deformation term (none: zero deformation) and
// calibration peak, in dot order.
struct PackedEvidenceDots {
    std::vector<float> refX;
    std::vector<float> refY;
    std::vector<float> defX;
    std::vector<float> defY;
    std::vector<float> peak;
    // Packed indices, the pattern's outer rows and columns first (where a
    // whole-step alias loses laser), and each dot's term of one placement.
    std::vector<std::uint32_t> order;
    std::vector<float> term;
};

// Reads the packed dots' terms of latticeEvidence, the same operations as
// evidenceWithDeformation. Neighbourhoods inside `covered` (a box the plane
// has scored, within the frame's interior) are read directly, the others
// through ScorePlane::row.
class PackedEvidenceTerms {
public:
    PackedEvidenceTerms(ScorePlane& plane, const PackedEvidenceDots& dots, const cv::Rect& covered)
        : plane_(plane),
          dots_(dots),
          cols_(plane.cols()),
          rows_(plane.rows()),
          cx0_(covered.x + 1),
          cx1_(covered.x + covered.width - 1),
          cy0_(covered.y + 1),
          cy1_(covered.y + covered.height - 1),
          deformed_(!dots.defX.empty())
    {
    }

    float operator()(size_t i, cv::Point2f motion) const
    {
        float px = dots_.refX[i] + motion.x;
        float py = dots_.refY[i] + motion.y;
        if (deformed_) {
            px += dots_.defX[i];
            py += dots_.defY[i];
        }
        const int x = cvRound(px);
        const int y = cvRound(py);
        if (x >= cx0_ && x < cx1_ && y >= cy0_ && y < cy1_) {
            return std::clamp(scoredCrossMax(plane_, x, y) / dots_.peak[i], -0.5F, 1.0F);
        }
        if (x >= 1 && y >= 1 && x + 1 < cols_ && y + 1 < rows_) {
            return std::clamp(crossMax(plane_, x, y) / dots_.peak[i], -0.5F, 1.0F);
        }
        return -0.5F;
    }

private:
    ScorePlane& plane_;
    const PackedEvidenceDots& dots_;
    int cols_;
    int rows_;
    int cx0_;
    int cx1_;
    int cy0_;
    int cy1_;
    bool deformed_;
};

// evidenceWithDeformation over the packed dots: the terms summed in dot order.
float packedEvidence(ScorePlane& plane, const PackedEvidenceDots& dots, cv::Point2f motion, const cv::Rect& covered)
{
    const PackedEvidenceTerms terms(plane, dots, covered);
    float sum = 0.0F;
    for (size_t i = 0; i < dots.peak.size(); ++i) {
        sum += terms(i, motion);
    }
    return sum;
}

// packedEvidence at `motion` where it can exceed `bar`, else minus infinity.
// The terms are read in dots.order, and the placement is given up once the
// terms read plus the largest possible term (1) for every dot not read yet
// cannot pass `bar`, with room for the rounding of the float sum (within
// n^2 * 2^-24 of the exact sum for n terms of magnitude at most 1). A
// placement read to the end is summed in dot order, as packedEvidence does:
// the same value.
float packedEvidenceAbove(ScorePlane& plane, PackedEvidenceDots& dots, cv::Point2f motion, const cv::Rect& covered,
                          float bar)
{
    const PackedEvidenceTerms terms(plane, dots, covered);
    const size_t n = dots.peak.size();
    dots.term.resize(n);
    const double count = static_cast<double>(n);
    const double slack = count * count * 0x1p-23 + 1e-3;
    // (terms read) + (dots not read) - n, against bar - slack - n.
    const double limit = static_cast<double>(bar) - slack - count;
    double reach = 0.0;
    for (const std::uint32_t i : dots.order) {
        const float t = terms(i, motion);
        dots.term[i] = t;
        reach += static_cast<double>(t) - 1.0;
        if (reach <= limit) {
            return -std::numeric_limits<float>::infinity();
        }
    }
    float sum = 0.0F;
    for (size_t i = 0; i < n; ++i) {
        sum += dots.term[i];
    }
    return sum;
}

// Each dot's deformation term, or nullptr for a zero deformation.
const std::vector<cv::Point2f>* deformationTerms(const LatticeModel& model, const cv::Matx22f& deform)
{
    if (deform == cv::Matx22f::zeros()) {
        return nullptr;
    }
    thread_local std::vector<cv::Point2f> deformed;
    deformed.resize(model.dots.size());
    for (size_t i = 0; i < model.dots.size(); ++i) {
        deformed[i] = deform * (model.dots[i].ref - model.deformOrigin);
    }
    return &deformed;
}

}  // namespace

float latticeEvidence(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f motion,
                      const cv::Matx22f& deform)
{
    ScorePlane plane(frameBgr, model.scorer);
    return latticeEvidence(plane, model, motion, deform);
}

float latticeEvidence(ScorePlane& plane, const LatticeModel& model, cv::Point2f motion, const cv::Matx22f& deform)
{
    return evidenceWithDeformation(plane, model, motion, deformationTerms(model, deform));
}

float latticeEvidenceAbove(ScorePlane& plane, const LatticeModel& model, cv::Point2f motion,
                           const cv::Matx22f& deform, float bar)
{
    return evidenceWithDeformation(plane, model, motion, deformationTerms(model, deform), bar);
}

std::optional<RigMotion> robustRigMotion(std::span<const cv::Point2f> reference,
                                         std::span<const cv::Point2f> measured,
                                         std::span<const float> weights, cv::Point2f origin,
                                         float scalePx, float priorPx)
{
    const auto seed = robustTranslation(reference, measured, weights, scalePx);
    if (!seed) {
        return std::nullopt;
    }
    RigMotion motion;
    motion.shift = *seed;
    if (priorPx <= 0.0F) {
        return motion;
    }
    const size_t n = std::min({reference.size(), measured.size(), weights.size()});
    double sw = 0.0;
    double sr = 0.0;
    for (size_t i = 0; i < n; ++i) {
        if (weights[i] > 0.0F) {
            const cv::Point2f u = reference[i] - origin;
            sw += weights[i];
            sr += weights[i] * static_cast<double>(u.dot(u));
        }
    }
    if (sw <= 0.0 || sr <= 0.0) {
        return motion;
    }
    const double h = std::max(scalePx, 1e-3F);
    // Gaussian prior on each linear coefficient with the standard deviation
    // that moves a dot at the RMS distance by `priorPx`, against residuals
    // of about the robust scale: a ridge on the normal equations.
    const double ridge = h * h * (sr / sw) / (static_cast<double>(priorPx) * priorPx);
    for (int iteration = 0; iteration < 8; ++iteration) {
        cv::Matx33d ata = cv::Matx33d::zeros();
        cv::Vec3d bx(0, 0, 0);
        cv::Vec3d by(0, 0, 0);
        for (size_t i = 0; i < n; ++i) {
            if (weights[i] <= 0.0F) {
                continue;
            }
            const cv::Point2f d = measured[i] - reference[i];
            const cv::Point2f r = d - motion.displacement(reference[i], origin);
            const double q = static_cast<double>(r.dot(r)) / (h * h);
            const double w = weights[i] / (1.0 + q);
            const cv::Point2f u = reference[i] - origin;
            const cv::Vec3d b(1.0, u.x, u.y);
            ata += w * (b * b.t());
            bx += w * d.x * b;
            by += w * d.y * b;
        }
        ata(1, 1) += ridge;
        ata(2, 2) += ridge;
        cv::Vec3d x;
        cv::Vec3d y;
        if (!cv::solve(ata, bx, x, cv::DECOMP_CHOLESKY) || !cv::solve(ata, by, y, cv::DECOMP_CHOLESKY)) {
            break;
        }
        RigMotion next;
        next.shift = cv::Point2f(static_cast<float>(x[0]), static_cast<float>(y[0]));
        next.linear = cv::Matx22f(static_cast<float>(x[1]), static_cast<float>(x[2]), static_cast<float>(y[1]),
                                  static_cast<float>(y[2]));
        const float change = std::hypot(next.shift.x - motion.shift.x, next.shift.y - motion.shift.y);
        motion = next;
        if (change < 1e-3F) {
            break;
        }
    }
    return motion;
}

cv::Point2f resolveAlias(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f motion, float margin,
                         const cv::Matx22f& deform)
{
    ScorePlane plane(frameBgr, model.scorer);
    return resolveAlias(plane, model, motion, margin, deform);
}

cv::Point2f resolveAlias(ScorePlane& plane, const LatticeModel& model, cv::Point2f motion, float margin,
                         const cv::Matx22f& deform)
{
    const std::vector<cv::Point2f>* deformed = deformationTerms(model, deform);
    thread_local PackedEvidenceDots dots;
    dots.refX.clear();
    dots.refY.clear();
    dots.defX.clear();
    dots.defY.clear();
    dots.peak.clear();
    // Rings of the grid from its border inwards, for the order of the terms.
    thread_local std::vector<int> ring;
    ring.clear();
    int rings = 0;
    int r = 0;
    int c = 0;
    for (size_t i = 0; i < model.dots.size(); ++i) {
        if (model.dots[i].valid) {
            dots.refX.push_back(model.dots[i].ref.x);
            dots.refY.push_back(model.dots[i].ref.y);
            if (deformed != nullptr) {
                dots.defX.push_back((*deformed)[i].x);
                dots.defY.push_back((*deformed)[i].y);
            }
            dots.peak.push_back(model.dots[i].peak);
            ring.push_back(std::min({r, model.rows - 1 - r, c, model.cols - 1 - c}));
            rings = std::max(rings, ring.back() + 1);
        }
        // (r, c) = (i / cols, i % cols) of the next dot.
        if (++c == model.cols) {
            c = 0;
            ++r;
        }
    }
    thread_local std::vector<std::uint32_t> ringStart;
    ringStart.assign(static_cast<size_t>(rings) + 1, 0);
    for (const int k : ring) {
        ++ringStart[static_cast<size_t>(k) + 1];
    }
    for (size_t k = 1; k < ringStart.size(); ++k) {
        ringStart[k] += ringStart[k - 1];
    }
    dots.order.resize(ring.size());
    for (size_t i = 0; i < ring.size(); ++i) {
        dots.order[ringStart[static_cast<size_t>(ring[i])]++] = static_cast<std::uint32_t>(i);
    }
    // Every neighbourhood the nine placements read, scored at once (whole
    // rows, SIMD) and then read directly: the box of the deformed references
    // moved by the farthest candidates, two pixels more for the rounding,
    // within the frame's interior (the neighbourhoods at its edge are not read).
    float minX = std::numeric_limits<float>::max();
    float minY = minX;
    float maxX = -minX;
    float maxY = -minX;
    for (size_t i = 0; i < dots.peak.size(); ++i) {
        const float x = deformed != nullptr ? dots.refX[i] + dots.defX[i] : dots.refX[i];
        const float y = deformed != nullptr ? dots.refY[i] + dots.defY[i] : dots.refY[i];
        minX = std::min(minX, x);
        maxX = std::max(maxX, x);
        minY = std::min(minY, y);
        maxY = std::max(maxY, y);
    }
    cv::Rect covered;
    const float reachX = std::abs(model.colStep.x) + std::abs(model.rowStep.x);
    const float reachY = std::abs(model.colStep.y) + std::abs(model.rowStep.y);
    const float x0 = std::max(0.0F, minX + motion.x - reachX - 2.0F);
    const float y0 = std::max(0.0F, minY + motion.y - reachY - 2.0F);
    const float x1 = std::min(static_cast<float>(plane.cols()), maxX + motion.x + reachX + 3.0F);
    const float y1 = std::min(static_cast<float>(plane.rows()), maxY + motion.y + reachY + 3.0F);
    if (x0 < x1 && y0 < y1) {
        covered = cv::Rect(cvFloor(x0), cvFloor(y0), cvCeil(x1) - cvFloor(x0), cvCeil(y1) - cvFloor(y0)) &
                  cv::Rect(0, 0, plane.cols(), plane.rows());
        plane.cover(covered);
    }
    const float here = packedEvidence(plane, dots, motion, covered);
    float best = here + margin;
    cv::Point2f chosen = motion;
    for (int dr = -1; dr <= 1; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
            if (dr == 0 && dc == 0) {
                continue;
            }
            const cv::Point2f candidate = motion + static_cast<float>(dc) * model.colStep + static_cast<float>(dr) * model.rowStep;
            const float e = packedEvidenceAbove(plane, dots, candidate, covered, best);
            if (e > best) {
                best = e;
                chosen = candidate;
            }
        }
    }
    return chosen;
}

}  // namespace activelight::vision
