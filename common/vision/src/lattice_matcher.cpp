// Per-frame work of the lattice detector: coarse rig motion (MeanShift or
// phase correlation) and the ordered matching of spots to dots along each
// column's search path.
#include "lattice_model.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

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

// Offset of a Gaussian's peak from the middle of three samples (a0 highest);
// a two-sample plateau (saturated core) gives its middle.
float peakOffset(float am, float a0, float ap)
{
    constexpr float kTiny = 1e-3F;
    const float lm = std::log(std::max(am, kTiny));
    const float l0 = std::log(std::max(a0, kTiny));
    const float lp = std::log(std::max(ap, kTiny));
    const float denominator = lm - 2.0F * l0 + lp;
    if (denominator >= -1e-6F) {
        return 0.0F;
    }
    return std::clamp(0.5F * (lm - lp) / denominator, -0.5F, 0.5F);
}

// Local maxima along the path of the brightest score across the band (one
// sample per image row): sub-pixel y from a three-point Gaussian fit, which
// neighbouring dots of a packed column do not pull, sub-pixel x from the
// centroid across the band.
void findPathPeaks(const cv::Mat& frame, const LatticeModel& model, const ColumnPath& path,
                   int column, cv::Point2f motion, const MatchParams& params, std::vector<Peak>& peaks)
{
    const int n = static_cast<int>(path.x.size());
    const int band = static_cast<int>(std::ceil(model.bandHalf));
    const int dy = cvRound(motion.y);
    std::vector<float>& profile = pathProfile();
    thread_local std::vector<float> floor;
    thread_local std::vector<int> where;
    profile.assign(static_cast<size_t>(n), 0.0F);
    floor.assign(static_cast<size_t>(n), 0.0F);
    where.assign(static_cast<size_t>(n), -1);
    for (int s = 0; s < n; ++s) {
        const int y = path.yStart + s + dy;
        const int xc = cvRound(path.x[static_cast<size_t>(s)] + motion.x);
        if (y < 0 || y >= frame.rows || xc - band < 0 || xc + band >= frame.cols) {
            continue;
        }
        const std::uint8_t* row = frame.ptr<std::uint8_t>(y);
        float best = -std::numeric_limits<float>::max();
        float worst = std::numeric_limits<float>::max();
        for (int x = xc - band; x <= xc + band; ++x) {
            const float v = model.scorer.score(row + 3 * x);
            if (v > best) {
                best = v;
                where[static_cast<size_t>(s)] = x;
            }
            worst = std::min(worst, v);
        }
        profile[static_cast<size_t>(s)] = best;
        floor[static_cast<size_t>(s)] = worst;
    }
    peaks.clear();
    size_t row = 0;
    for (int s = 1; s + 1 < n; ++s) {
        const auto us = static_cast<size_t>(s);
        if (where[us] < 0 || profile[us] < profile[us - 1] || profile[us] <= profile[us + 1]) {
            continue;
        }
        const float yRef = static_cast<float>(path.yStart + s);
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
        const int y = path.yStart + s + dy;
        const int xPeak = where[us];
        const std::uint8_t* pixels = frame.ptr<std::uint8_t>(y);
        double sw = 0.0;
        double sx = 0.0;
        for (int x = std::max(0, xPeak - 2); x <= std::min(frame.cols - 1, xPeak + 2); ++x) {
            const float w = model.scorer.score(pixels + 3 * x) - level - 0.3F * strength;
            if (w > 0.0F) {
                sw += w;
                sx += w * x;
            }
        }
        const float xSub = sw > 0.0 ? static_cast<float>(sx / sw) : static_cast<float>(xPeak);
        const float ySub = static_cast<float>(y) + offset;
        // One spot whose top is split by noise gives two maxima closer than
        // any two dots of the column: keep the stronger.
        const Peak peak{ySub - motion.y, cv::Point2f(xSub, ySub), strength};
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
                 const std::vector<Peak>& peaks, const MatchParams& params, FrameMatch& out)
{
    const size_t m = path.rows.size();
    const size_t k = peaks.size();
    if (m == 0) {
        return;
    }
    const size_t w = k + 1;
    thread_local std::vector<float> cost;
    thread_local std::vector<std::uint8_t> move;  // 0 skip row, 1 skip peak, 2 match
    cost.assign((m + 1) * w, std::numeric_limits<float>::max());
    move.assign((m + 1) * w, 0);
    float refPeak = 0.0F;
    for (int r : path.rows) {
        refPeak += model.dots[static_cast<size_t>(r * model.cols + column)].peak;
    }
    refPeak = std::max(refPeak / static_cast<float>(std::max<size_t>(1, m)), 1e-3F);
    cost[0] = 0.0F;
    for (size_t i = 0; i <= m; ++i) {
        for (size_t j = 0; j <= k; ++j) {
            const float here = cost[i * w + j];
            if (here == std::numeric_limits<float>::max()) {
                continue;
            }
            if (i < m) {
                const DotModel& dot = model.dots[static_cast<size_t>(path.rows[i] * model.cols + column)];
                const float c = here + params.skipCost * std::max(0.2F, dot.detectRate);
                if (c < cost[(i + 1) * w + j]) {
                    cost[(i + 1) * w + j] = c;
                    move[(i + 1) * w + j] = 0;
                }
            }
            if (j < k) {
                const float c = here + params.skipCost * std::min(1.0F, peaks[j].strength / refPeak);
                if (c < cost[i * w + j + 1]) {
                    cost[i * w + j + 1] = c;
                    move[i * w + j + 1] = 1;
                }
            }
            if (i < m && j < k) {
                const float shiftPx = peaks[j].t - path.rowT[i];
                const float shift = std::abs(shiftPx) / path.rowGap[i];
                if (shift <= params.maxShiftRows) {
                    const DotModel& dot = model.dots[static_cast<size_t>(path.rows[i] * model.cols + column)];
                    float z = shiftPx / (3.0F * dot.positionNoise);
                    if (params.followRuns && i > 0 && j > 0 && move[i * w + j] == 2) {
                        const DotModel& prev = model.dots[static_cast<size_t>(path.rows[i - 1] * model.cols + column)];
                        const float change = shiftPx - (peaks[j - 1].t - path.rowT[i - 1]);
                        const float zChange = change / (3.0F * std::hypot(dot.positionNoise, prev.positionNoise));
                        z = std::abs(zChange) < std::abs(z) ? zChange : z;
                    }
                    const float c = here + params.shiftCost * shift + params.displacedCost * std::min(1.0F, z * z);
                    if (c < cost[(i + 1) * w + j + 1]) {
                        cost[(i + 1) * w + j + 1] = c;
                        move[(i + 1) * w + j + 1] = 2;
                    }
                }
            }
        }
    }
    size_t i = m;
    size_t j = k;
    while (i > 0 || j > 0) {
        const std::uint8_t mv = move[i * w + j];
        if (mv == 2) {
            const auto d = static_cast<size_t>(path.rows[i - 1] * model.cols + column);
            out.measured[d] = peaks[j - 1].center;
            out.found[d] = 1;
            out.peak[d] = peaks[j - 1].strength;
            --i;
            --j;
        } else if (mv == 1) {
            --j;
        } else {
            --i;
        }
    }
}

// Unmatched dots: is the profile around the expected position still bright?
void markLit(const LatticeModel& model, const ColumnPath& path, int column, const MatchParams& params,
             FrameMatch& out)
{
    const std::vector<float>& profile = pathProfile();
    for (size_t i = 0; i < path.rows.size(); ++i) {
        const auto d = static_cast<size_t>(path.rows[i] * model.cols + column);
        if (out.found[d]) {
            continue;
        }
        const float half = 0.5F * path.rowGap[i];
        const int lo = std::max(0, cvFloor(path.rowT[i] - half) - path.yStart);
        const int hi = std::min(static_cast<int>(profile.size()) - 1, cvCeil(path.rowT[i] + half) - path.yStart);
        float best = 0.0F;
        for (int s = lo; s <= hi; ++s) {
            best = std::max(best, profile[static_cast<size_t>(s)]);
        }
        out.lit[d] = best >= params.spotThreshold * model.dots[d].peak ? 1 : 0;
    }
}

}  // namespace

void matchFrame(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f motion,
                const MatchParams& params, FrameMatch& out)
{
    const size_t n = model.dots.size();
    out.measured.resize(n);
    out.found.assign(n, 0);
    out.peak.assign(n, 0.0F);
    out.lit.assign(n, 0);

    for (size_t d = 0; d < n; ++d) {
        out.measured[d] = model.dots[d].ref + motion;
    }
    thread_local std::vector<Peak> peaks;
    for (int c = 0; c < model.cols; ++c) {
        const ColumnPath& path = model.columns[static_cast<size_t>(c)];
        if (path.rows.empty()) {
            continue;
        }
        findPathPeaks(frameBgr, model, path, c, motion, params, peaks);
        assignPeaks(model, path, c, peaks, params, out);
        markLit(model, path, c, params, out);
    }
}

std::optional<cv::Point2f> scoreCentroid(const cv::Mat& frameBgr, const LatticeModel& model, cv::Rect box)
{
    // Only clearly laser pixels pull the window: a third of a mean spot's score.
    constexpr float kFloor = 0.35F;
    const int step = std::max(1, frameBgr.cols / 320);
    box &= cv::Rect(0, 0, frameBgr.cols, frameBgr.rows);
    double sw = 0.0;
    double sx = 0.0;
    double sy = 0.0;
    for (int y = box.y; y < box.y + box.height; y += step) {
        const std::uint8_t* row = frameBgr.ptr<std::uint8_t>(y);
        for (int x = box.x; x < box.x + box.width; x += step) {
            const float v = model.scorer.score(row + 3 * x) - kFloor;
            if (v > 0.0F) {
                sw += v;
                sx += v * x;
                sy += v * y;
            }
        }
    }
    if (sw <= 0.0) {
        return std::nullopt;
    }
    return cv::Point2f(static_cast<float>(sx / sw), static_cast<float>(sy / sw));
}

cv::Point2f meanShiftMotion(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f start)
{
    cv::Point2f motion = start;
    for (int iteration = 0; iteration < 5; ++iteration) {
        const auto c = scoreCentroid(frameBgr, model,
                                     model.nearBox + cv::Point(cvRound(motion.x), cvRound(motion.y)));
        if (!c) {
            return motion;
        }
        cv::Point2f next = *c - model.meanShiftRef;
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

float latticeEvidence(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f motion)
{
    float sum = 0.0F;
    for (const DotModel& dot : model.dots) {
        if (!dot.valid) {
            continue;
        }
        const int x = cvRound(dot.ref.x + motion.x);
        const int y = cvRound(dot.ref.y + motion.y);
        float best = -0.5F;
        if (x >= 1 && y >= 1 && x + 1 < frameBgr.cols && y + 1 < frameBgr.rows) {
            // The pixel and its four neighbours cover the sub-pixel position.
            const int offsets[5][2] = {{0, 0}, {1, 0}, {-1, 0}, {0, 1}, {0, -1}};
            float v = -std::numeric_limits<float>::max();
            for (const auto& o : offsets) {
                v = std::max(v, model.scorer.score(frameBgr.ptr<std::uint8_t>(y + o[1]) + 3 * (x + o[0])));
            }
            best = std::clamp(v / dot.peak, -0.5F, 1.0F);
        }
        sum += best;
    }
    return sum;
}

cv::Point2f resolveAlias(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f motion, float margin)
{
    const float here = latticeEvidence(frameBgr, model, motion);
    float best = here + margin;
    cv::Point2f chosen = motion;
    for (int dr = -1; dr <= 1; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
            if (dr == 0 && dc == 0) {
                continue;
            }
            const cv::Point2f candidate = motion + static_cast<float>(dc) * model.colStep + static_cast<float>(dr) * model.rowStep;
            const float e = latticeEvidence(frameBgr, model, candidate);
            if (e > best) {
                best = e;
                chosen = candidate;
            }
        }
    }
    return chosen;
}

}  // namespace activelight::vision
