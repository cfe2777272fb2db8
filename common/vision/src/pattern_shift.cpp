// MeanShift pattern-shift estimation: a centroid stage (the thesis' MeanShift
// on the laser mass) followed by a robust mode search over spot displacements.
#include "activelight/vision/pattern_shift.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace activelight::vision {

std::vector<cv::Point2f> spotCentres(const cv::Mat& mask, cv::Rect roi, int minArea,
                                     cv::Mat& labels, cv::Mat& stats, cv::Mat& centroids)
{
    std::vector<cv::Point2f> out;
    const cv::Rect r = roi & cv::Rect(0, 0, mask.cols, mask.rows);
    if (r.empty()) {
        return out;
    }
    const int n = cv::connectedComponentsWithStats(mask(r), labels, stats, centroids, 8, CV_32S);
    out.reserve(static_cast<size_t>(std::max(0, n - 1)));
    for (int i = 1; i < n; ++i) {
        if (stats.at<int>(i, cv::CC_STAT_AREA) < minArea) {
            continue;
        }
        out.emplace_back(static_cast<float>(centroids.at<double>(i, 0)) + static_cast<float>(r.x),
                         static_cast<float>(centroids.at<double>(i, 1)) + static_cast<float>(r.y));
    }
    return out;
}

PatternShiftEstimator::PatternShiftEstimator(PatternShiftParams params) : params_(params) {}

Status PatternShiftEstimator::setReference(const cv::Mat& referenceMask, cv::Rect window)
{
    if (referenceMask.empty() || referenceMask.type() != CV_8UC1) {
        return Status::error("pattern shift: reference mask must be a non-empty 8UC1 image");
    }
    frameSize_ = referenceMask.size();
    window_ = window & cv::Rect(0, 0, frameSize_.width, frameSize_.height);
    if (window_.empty() || !windowCentroid(referenceMask, {0, 0}, referenceCentroid_)) {
        window_ = {};
        return Status::error("pattern shift: no laser pixels in the reference window");
    }
    spots_ = spotCentres(referenceMask, window_, 1, labels_, stats_, centroids_);
    cellSize_ = static_cast<float>(std::max(4, params_.maxShiftPx));
    gridCols_ = static_cast<int>(std::ceil(static_cast<float>(frameSize_.width) / cellSize_)) + 1;
    gridRows_ = static_cast<int>(std::ceil(static_cast<float>(frameSize_.height) / cellSize_)) + 1;
    grid_.assign(static_cast<size_t>(gridCols_ * gridRows_), {});
    for (int i = 0; i < static_cast<int>(spots_.size()); ++i) {
        const auto& s = spots_[static_cast<size_t>(i)];
        const int cx = std::clamp(static_cast<int>(s.x / cellSize_), 0, gridCols_ - 1);
        const int cy = std::clamp(static_cast<int>(s.y / cellSize_), 0, gridRows_ - 1);
        grid_[static_cast<size_t>(cy * gridCols_ + cx)].push_back(i);
    }
    return Status::ok();
}

bool PatternShiftEstimator::windowCentroid(const cv::Mat& mask, cv::Point offset,
                                           cv::Point2f& centroid) const
{
    const cv::Rect w = (window_ + offset) & cv::Rect(0, 0, mask.cols, mask.rows);
    if (w.empty()) {
        return false;
    }
    const cv::Moments m = cv::moments(mask(w), true);
    if (m.m00 <= 0.0) {
        return false;
    }
    centroid = {static_cast<float>(m.m10 / m.m00) + static_cast<float>(w.x),
                static_cast<float>(m.m01 / m.m00) + static_cast<float>(w.y)};
    return true;
}

PatternShift PatternShiftEstimator::estimate(const cv::Mat& mask)
{
    PatternShift out;
    if (!hasReference() || mask.size() != frameSize_ || mask.type() != CV_8UC1) {
        return out;
    }
    // Stage 1: flat-kernel MeanShift of the window over the laser mass.
    cv::Point2f d{0.0F, 0.0F};
    const float limit = static_cast<float>(params_.maxShiftPx);
    for (int it = 0; it < params_.maxIterations; ++it) {
        const cv::Point offset(cvRound(d.x), cvRound(d.y));
        cv::Point2f c;
        if (!windowCentroid(mask, offset, c)) {
            return out;
        }
        cv::Point2f next = c - referenceCentroid_;
        next.x = std::clamp(next.x, -limit, limit);
        next.y = std::clamp(next.y, -limit, limit);
        ++out.iterations;
        const bool settled = cvRound(next.x) == offset.x && cvRound(next.y) == offset.y;
        d = next;
        if (settled) {
            break;
        }
    }
    out.valid = true;
    out.shift = d;
    if (params_.robust && !spots_.empty()) {
        out.shift = robustMode(mask, d, out);
    }
    return out;
}

cv::Point2f PatternShiftEstimator::robustMode(const cv::Mat& mask, cv::Point2f start,
                                              PatternShift& out)
{
    const int pad = params_.maxShiftPx;
    const cv::Rect search(window_.x - pad, window_.y - pad, window_.width + 2 * pad,
                          window_.height + 2 * pad);
    const auto found = spotCentres(mask, search, 1, labels_, stats_, centroids_);
    // Each spot votes for its displacement to the nearest reference spot,
    // given the centroid stage's estimate as prior.
    votes_.clear();
    const float reach2 = cellSize_ * cellSize_;
    for (const auto& q : found) {
        const cv::Point2f p = q - start;
        const int cx = static_cast<int>(p.x / cellSize_);
        const int cy = static_cast<int>(p.y / cellSize_);
        float best = reach2;
        int bestIndex = -1;
        for (int gy = std::max(0, cy - 1); gy <= std::min(gridRows_ - 1, cy + 1); ++gy) {
            for (int gx = std::max(0, cx - 1); gx <= std::min(gridCols_ - 1, cx + 1); ++gx) {
                for (int i : grid_[static_cast<size_t>(gy * gridCols_ + gx)]) {
                    const cv::Point2f diff = p - spots_[static_cast<size_t>(i)];
                    const float d2 = diff.dot(diff);
                    if (d2 < best) {
                        best = d2;
                        bestIndex = i;
                    }
                }
            }
        }
        if (bestIndex >= 0) {
            votes_.push_back(q - spots_[static_cast<size_t>(bestIndex)]);
        }
    }
    if (votes_.size() < 3) {
        return start;
    }
    // MeanShift in displacement space (flat kernel of radius bandwidth),
    // started at the component-wise median vote, which lies in the main mode
    // even when the centroid stage was dragged by an obstacle.
    std::vector<float> xs;
    std::vector<float> ys;
    xs.reserve(votes_.size());
    ys.reserve(votes_.size());
    for (const auto& v : votes_) {
        xs.push_back(v.x);
        ys.push_back(v.y);
    }
    const auto mid = static_cast<long>(votes_.size() / 2);
    std::nth_element(xs.begin(), xs.begin() + mid, xs.end());
    std::nth_element(ys.begin(), ys.begin() + mid, ys.end());
    cv::Point2f m{xs[static_cast<size_t>(mid)], ys[static_cast<size_t>(mid)]};
    const float h2 = params_.bandwidthPx * params_.bandwidthPx;
    for (int it = 0; it < params_.maxIterations; ++it) {
        cv::Point2f sum{0.0F, 0.0F};
        int n = 0;
        for (const auto& v : votes_) {
            const cv::Point2f diff = v - m;
            if (diff.dot(diff) <= h2) {
                sum += v;
                ++n;
            }
        }
        ++out.iterations;
        if (n == 0) {
            break;
        }
        const cv::Point2f next = sum / static_cast<float>(n);
        out.votes = n;
        const cv::Point2f step = next - m;
        m = next;
        if (step.dot(step) < 1e-4F) {
            break;
        }
    }
    return out.votes > 0 ? m : start;
}

}  // namespace activelight::vision
