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

// Local maxima of the path's profile (max score across the band), refined to
// sub-pixel centroids.
void findPathPeaks(const cv::Mat& frame, const LatticeModel& model, const ColumnPath& path,
                   int column, cv::Point2f motion, const MatchParams& params, std::vector<Peak>& peaks)
{
    const size_t n = path.pos.size();
    const int band = static_cast<int>(std::ceil(model.bandHalf));
    thread_local std::vector<float> profile;
    thread_local std::vector<cv::Point> where;
    profile.assign(n, -std::numeric_limits<float>::max());
    where.assign(n, cv::Point(-1, -1));
    for (size_t s = 0; s < n; ++s) {
        const cv::Point2f p = path.pos[s] + motion;
        for (int k = -band; k <= band; ++k) {
            const int x = cvRound(p.x + path.normal[s].x * static_cast<float>(k));
            const int y = cvRound(p.y + path.normal[s].y * static_cast<float>(k));
            if (x < 0 || y < 0 || x >= frame.cols || y >= frame.rows) {
                continue;
            }
            const float v = model.scorer.score(frame.ptr<std::uint8_t>(y) + 3 * x);
            if (v > profile[s]) {
                profile[s] = v;
                where[s] = cv::Point(x, y);
            }
        }
    }
    peaks.clear();
    size_t row = 0;
    for (size_t s = 1; s + 1 < n; ++s) {
        const auto t = static_cast<float>(s);
        while (row + 1 < path.rows.size() && std::abs(path.rowT[row + 1] - t) < std::abs(path.rowT[row] - t)) {
            ++row;
        }
        const DotModel& dot = model.dots[static_cast<size_t>(path.rows[row] * model.cols + column)];
        const float threshold = params.spotThreshold * dot.peak;
        if (profile[s] < threshold || profile[s] < profile[s - 1] || profile[s] <= profile[s + 1]) {
            continue;
        }
        // Rows closer than a centroid window need the peak fit (see refineCentroid).
        const CentroidMethod method =
            dot.rowSpacing < 2.0F * static_cast<float>(model.halfWindow) + 2.5F ? CentroidMethod::GaussianPeak : CentroidMethod::Moments;
        const auto c = refineCentroid(frame, model.scorer, cv::Point2f(where[s]), model.halfWindow, 0.5F * threshold, method);
        if (!c) {
            continue;
        }
        const cv::Point2f d = c->center - (path.pos[s] + motion);
        if (std::abs(d.dot(path.normal[s])) > model.bandHalf + 1.0F) {
            continue;
        }
        const Peak peak{t + d.dot(path.tangent[s]), c->center, c->peak};
        if (!peaks.empty() && std::abs(peaks.back().t - peak.t) < 0.6F) {
            if (peak.strength > peaks.back().strength) {
                peaks.back() = peak;
            }
            continue;
        }
        peaks.push_back(peak);
    }
    std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) { return a.t < b.t; });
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
                const DotModel& dot = model.dots[static_cast<size_t>(path.rows[i] * model.cols + column)];
                const float shift = std::abs(peaks[j].t - path.rowT[i]) / dot.rowSpacing;
                if (shift <= params.maxShiftRows) {
                    const float c = here + params.shiftCost * shift;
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

}  // namespace

void matchFrame(const cv::Mat& frameBgr, const LatticeModel& model, cv::Point2f motion,
                const MatchParams& params, FrameMatch& out)
{
    const size_t n = model.dots.size();
    out.measured.resize(n);
    out.found.assign(n, 0);
    out.peak.assign(n, 0.0F);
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
                                     model.patternBox + cv::Point(cvRound(motion.x), cvRound(motion.y)));
        if (!c) {
            return motion;
        }
        const cv::Point2f next = *c - model.meanShiftRef;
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

}  // namespace activelight::vision
