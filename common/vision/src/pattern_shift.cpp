// MeanShift pattern-shift estimation: a centroid stage (the thesis' MeanShift
// on the laser mass) followed by a robust mode search over spot displacements.
#include "activelight/vision/pattern_shift.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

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

std::vector<cv::Point2f> separatedSpotCentres(const cv::Mat& mask, cv::Rect roi)
{
    // Peaks of the smoothed mask: two touching spots still give two peaks,
    // and isolated noise pixels never reach half height.
    std::vector<cv::Point2f> out;
    const cv::Rect r = roi & cv::Rect(0, 0, mask.cols, mask.rows);
    if (r.empty()) {
        return out;
    }
    cv::Mat smooth;
    cv::GaussianBlur(mask(r), smooth, cv::Size(5, 5), 1.0);
    cv::Mat peaks;
    cv::dilate(smooth, peaks, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    struct Peak {
        int value;
        cv::Point2f at;
    };
    std::vector<Peak> found;
    for (int y = 1; y + 1 < smooth.rows; ++y) {
        const std::uint8_t* s = smooth.ptr<std::uint8_t>(y);
        const std::uint8_t* d = peaks.ptr<std::uint8_t>(y);
        for (int x = 1; x + 1 < smooth.cols; ++x) {
            if (s[x] < 128 || s[x] != d[x]) {
                continue;
            }
            double w = 0.0;
            double sx = 0.0;
            double sy = 0.0;
            for (int dy = -1; dy <= 1; ++dy) {
                for (int dx = -1; dx <= 1; ++dx) {
                    const double v = smooth.at<std::uint8_t>(y + dy, x + dx);
                    w += v;
                    sx += v * (x + dx);
                    sy += v * (y + dy);
                }
            }
            found.push_back({s[x], {static_cast<float>(sx / w) + static_cast<float>(r.x),
                                    static_cast<float>(sy / w) + static_cast<float>(r.y)}});
        }
    }
    // Plateaus give neighbouring equal peaks: keep the strongest of any pair
    // closer than 2.5 px.
    std::stable_sort(found.begin(), found.end(),
                     [](const Peak& a, const Peak& b) { return a.value > b.value; });
    for (const auto& p : found) {
        const bool near = std::any_of(out.begin(), out.end(), [&](const cv::Point2f& q) {
            const cv::Point2f d = q - p.at;
            return d.dot(d) < 6.25F;
        });
        if (!near) {
            out.push_back(p.at);
        }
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
    spots_ = separatedSpotCentres(referenceMask, window_);
    // Each spot's window stays inside half the distance to its nearest
    // neighbour, so it never reaches the next spot of the lattice.
    spotRadius_.assign(spots_.size(), 1);
    for (size_t i = 0; i < spots_.size(); ++i) {
        float nearest = 1e9F;
        for (size_t j = 0; j < spots_.size(); ++j) {
            if (i != j) {
                const cv::Point2f d = spots_[i] - spots_[j];
                nearest = std::min(nearest, std::sqrt(d.dot(d)));
            }
        }
        spotRadius_[i] = std::max(1, static_cast<int>(0.45F * std::min(nearest, 40.0F)));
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
    // Binary first moments by hand: cv::moments(binary) thresholds a copy of
    // the window first, and most of the window is empty ground.
    std::int64_t n = 0;
    std::int64_t sx = 0;
    std::int64_t sy = 0;
    for (int y = w.y; y < w.y + w.height; ++y) {
        const std::uint8_t* row = mask.ptr<std::uint8_t>(y);
        int rowN = 0;
        int rowX = 0;
        int x = w.x;
#if CV_SIMD128
        // 16 pixels at a time: laser flags (0/1) and flag x column, summed
        // exactly in integers (x < 65536 - 16, checked below).
        if (w.x + w.width < 65520) {
            const cv::v_uint8x16 zero = cv::v_setzero_u8();
            const cv::v_uint8x16 one = cv::v_setall_u8(1);
            const cv::v_uint16x8 sixteen = cv::v_setall_u16(16);
            cv::v_uint16x8 xLo(0, 1, 2, 3, 4, 5, 6, 7);
            cv::v_uint16x8 xHi(8, 9, 10, 11, 12, 13, 14, 15);
            const cv::v_uint16x8 start = cv::v_setall_u16(static_cast<std::uint16_t>(x));
            xLo += start;
            xHi += start;
            cv::v_uint32x4 accN = cv::v_setzero_u32();
            cv::v_uint32x4 accX = cv::v_setzero_u32();
            for (; x + 16 <= w.x + w.width; x += 16) {
                const cv::v_uint8x16 on = (cv::v_load(row + x) != zero) & one;
                cv::v_uint16x8 onLo;
                cv::v_uint16x8 onHi;
                cv::v_expand(on, onLo, onHi);
                cv::v_uint32x4 a;
                cv::v_uint32x4 b;
                cv::v_expand(onLo + onHi, a, b);
                accN += a + b;
                cv::v_expand(onLo * xLo, a, b);
                accX += a + b;
                cv::v_expand(onHi * xHi, a, b);
                accX += a + b;
                xLo += sixteen;
                xHi += sixteen;
            }
            rowN = static_cast<int>(cv::v_reduce_sum(accN));
            rowX = static_cast<int>(cv::v_reduce_sum(accX));
        }
#endif
        for (; x < w.x + w.width; ++x) {
            const int on = row[x] != 0 ? 1 : 0;
            rowN += on;
            rowX += on * x;
        }
        sx += rowX;
        n += rowN;
        sy += rowN * y;
    }
    if (n == 0) {
        return false;
    }
    centroid = {static_cast<float>(static_cast<double>(sx) / static_cast<double>(n)),
                static_cast<float>(static_cast<double>(sy) / static_cast<double>(n))};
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
    if (params_.robust && spots_.size() >= 3) {
        // Spot windows start at the centroid stage's estimate; a second round
        // starts at the first mode, which pulls the estimate off any drag an
        // obstacle's missing or added mass put on the centroid.
        cv::Point2f prior = d;
        for (int round = 0; round < 2; ++round) {
            cv::Point2f mode;
            const int support = robustMode(mask, prior, mode, out.iterations);
            if (support < 3) {
                break;
            }
            out.shift = mode;
            out.votes = support;
            const cv::Point2f moved = mode - prior;
            prior = mode;
            if (moved.dot(moved) < 0.25F) {
                break;
            }
        }
    }
    return out;
}

int PatternShiftEstimator::robustMode(const cv::Mat& mask, cv::Point2f prior, cv::Point2f& mode,
                                      int& iterations)
{
    votes_.clear();
    const cv::Rect area(0, 0, mask.cols, mask.rows);
    for (size_t i = 0; i < spots_.size(); ++i) {
        const int r = spotRadius_[i];
        cv::Point2f c = spots_[i] + prior;
        bool found = false;
        for (int it = 0; it < 5; ++it) {  // per-spot MeanShift
            const cv::Rect w = cv::Rect(cvRound(c.x) - r, cvRound(c.y) - r, 2 * r + 1, 2 * r + 1) & area;
            // Tiny windows: a plain loop is far cheaper than cv::moments.
            int n = 0;
            int sx = 0;
            int sy = 0;
            for (int y = w.y; y < w.y + w.height; ++y) {
                const std::uint8_t* row = mask.ptr<std::uint8_t>(y);
                for (int x = w.x; x < w.x + w.width; ++x) {
                    if (row[x] != 0) {
                        ++n;
                        sx += x;
                        sy += y;
                    }
                }
            }
            if (n == 0) {
                break;
            }
            const cv::Point2f next(static_cast<float>(sx) / static_cast<float>(n),
                                   static_cast<float>(sy) / static_cast<float>(n));
            found = true;
            const bool settled = cvRound(next.x) == cvRound(c.x) && cvRound(next.y) == cvRound(c.y);
            c = next;
            if (settled) {
                break;
            }
        }
        if (found) {
            votes_.push_back(c - spots_[i]);
        }
    }
    if (votes_.size() < 3) {
        return 0;
    }
    // MeanShift in displacement space (flat kernel of radius bandwidth),
    // started at the component-wise median vote.
    xs_.clear();
    ys_.clear();
    for (const auto& v : votes_) {
        xs_.push_back(v.x);
        ys_.push_back(v.y);
    }
    const auto mid = static_cast<long>(votes_.size() / 2);
    std::nth_element(xs_.begin(), xs_.begin() + mid, xs_.end());
    std::nth_element(ys_.begin(), ys_.begin() + mid, ys_.end());
    cv::Point2f m{xs_[static_cast<size_t>(mid)], ys_[static_cast<size_t>(mid)]};
    const float h2 = params_.bandwidthPx * params_.bandwidthPx;
    int support = 0;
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
        ++iterations;
        if (n == 0) {
            break;
        }
        const cv::Point2f next = sum / static_cast<float>(n);
        support = n;
        const cv::Point2f step = next - m;
        m = next;
        if (step.dot(step) < 1e-4F) {
            break;
        }
    }
    mode = m;
    return support;
}

}  // namespace activelight::vision
