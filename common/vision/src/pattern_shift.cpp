// MeanShift pattern-shift estimation: a centroid stage (the thesis' MeanShift
// on the laser mass) followed by a robust mode search over spot displacements.
#include "activelight/vision/pattern_shift.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace activelight::vision {

namespace {

#if CV_SIMD128
// The sum over the lanes of lane number x count.
inline std::int64_t laneWeighted(const cv::v_uint8x16& c)
{
    cv::v_uint16x8 lo;
    cv::v_uint16x8 hi;
    cv::v_expand(c, lo, hi);
    const cv::v_int16x8 lanesLo(0, 1, 2, 3, 4, 5, 6, 7);
    const cv::v_int16x8 lanesHi(8, 9, 10, 11, 12, 13, 14, 15);
    return cv::v_reduce_sum(cv::v_dotprod(cv::v_reinterpret_as_s16(lo), lanesLo) +
                            cv::v_dotprod(cv::v_reinterpret_as_s16(hi), lanesHi));
}
#endif

// Adds row[from, to)'s non-zero pixels to n and their columns to sx; `cols`
// is the row's length, which no load passes.
void addMaskRow(const std::uint8_t* row, int from, int to, int cols, std::int64_t& n,
                std::int64_t& sx)
{
    int x = from;
#if CV_SIMD128
    const cv::v_uint8x16 zero = cv::v_setzero_u8();
    const cv::v_uint8x16 one = cv::v_setall_u8(1);
    // Sixteen pixels a step. Every lane counts its laser pixels (c) and adds
    // that running count up after each step (q): over the steps k of a group,
    // sum k * on = steps * count - sum q, so the columns' sum needs no
    // multiplication per step. At most 255 steps a group: no lane overflows
    // (c <= 255, q <= 255 * 255).
    while (to - x >= 16) {
        const int steps = std::min((to - x) / 16, 255);
        cv::v_uint8x16 c = zero;
        cv::v_uint16x8 qLo = cv::v_setzero_u16();
        cv::v_uint16x8 qHi = cv::v_setzero_u16();
        for (int k = 0; k < steps; ++k) {
            c = c + ((cv::v_load(row + x + 16 * k) != zero) & one);
            cv::v_uint16x8 lo;
            cv::v_uint16x8 hi;
            cv::v_expand(c, lo, hi);
            qLo = qLo + lo;
            qHi = qHi + hi;
        }
        const std::int64_t count = cv::v_reduce_sum(c);
        const std::int64_t lanes = laneWeighted(c);
        const std::int64_t q = static_cast<std::int64_t>(cv::v_reduce_sum(qLo)) +
                               static_cast<std::int64_t>(cv::v_reduce_sum(qHi));
        n += count;
        sx += x * count + lanes + 16 * (steps * count - q);
        x += 16 * steps;
    }
    // The last (or only) pixels: one load of the sixteen that end the row
    // there, or start at x, lanes outside [x, to) masked off.
    if (x < to && cols >= 16) {
        const int base = std::min(x, cols - 16);
        const cv::v_uint8x16 lane(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
        const cv::v_uint8x16 keep =
            (lane >= cv::v_setall_u8(static_cast<std::uint8_t>(x - base))) &
            (lane < cv::v_setall_u8(static_cast<std::uint8_t>(to - base)));
        const cv::v_uint8x16 on = (cv::v_load(row + base) != zero) & keep;
        const std::int64_t count = cv::v_reduce_sum(on & one);
        n += count;
        sx += base * count + cv::v_reduce_sum(on & lane);
        x = to;
    }
#endif
    for (; x < to; ++x) {
        const int on = row[x] != 0 ? 1 : 0;
        n += on;
        sx += on * x;
    }
}

#if CV_SIMD128
// Sixteen 0xFF then sixteen 0: the sixteen bytes from kLaneEdge + 16 - k keep
// the lanes below k.
alignas(16) constexpr std::array<std::uint8_t, 32> kLaneEdge = {
    255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255, 255,
    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};

// A small window (a spot's: at most 16 wide and 15 high) inside a mask at
// least 16 wide: one load a row, the lanes outside the window masked off.
// Per lane, the laser pixels so far (c) and the sum of c after every row (q)
// stay in 8 bits (at most 15 x 15); over the rows k, sum k * on =
// rows * count - sum q, so everything is reduced once, at the end.
inline MaskMoments smallWindowMoments(const cv::Mat& mask, cv::Rect r)
{
    const int base = std::min(r.x, mask.cols - 16);
    const cv::v_uint8x16 zero = cv::v_setzero_u8();
    const cv::v_uint8x16 keep =
        cv::v_load(kLaneEdge.data() + 16 - (r.x + r.width - base)) &
        ~cv::v_load(kLaneEdge.data() + 16 - (r.x - base)) & cv::v_setall_u8(1);
    cv::v_uint8x16 c = zero;
    cv::v_uint8x16 q = zero;
    const std::uint8_t* p = mask.ptr<std::uint8_t>(r.y) + base;
    for (int k = 0; k < r.height; ++k, p += mask.step) {
        c = c + (keep & ~(cv::v_load(p) == zero));
        q = q + c;
    }
    MaskMoments m;
    m.count = cv::v_reduce_sum(c);
    m.sumX = base * m.count + laneWeighted(c);
    m.sumY = r.y * m.count + r.height * m.count - static_cast<std::int64_t>(cv::v_reduce_sum(q));
    return m;
}
#endif

// maskMoments for an 8UC1 mask and a window inside it.
inline MaskMoments momentsInside(const cv::Mat& mask, cv::Rect r)
{
#if CV_SIMD128
    if (r.width > 0 && r.width <= 16 && r.height > 0 && r.height <= 15 && mask.cols >= 16) {
        return smallWindowMoments(mask, r);
    }
#endif
    MaskMoments m;
    for (int y = r.y; y < r.y + r.height; ++y) {
        std::int64_t n = 0;
        std::int64_t sx = 0;
        addMaskRow(mask.ptr<std::uint8_t>(y), r.x, r.x + r.width, mask.cols, n, sx);
        m.count += n;
        m.sumX += sx;
        m.sumY += n * y;
    }
    return m;
}

// Adds (sign 1) or removes (-1) the moments of a \ b (a and b inside the
// mask): the parts of a above, below, left and right of their overlap.
void addDifference(const cv::Mat& mask, cv::Rect a, cv::Rect b, int sign, MaskMoments& m)
{
    const cv::Rect i = a & b;
    const auto add = [&](cv::Rect r) {
        if (r.width <= 0 || r.height <= 0) {
            return;
        }
        const MaskMoments part = momentsInside(mask, r);
        m.count += sign * part.count;
        m.sumX += sign * part.sumX;
        m.sumY += sign * part.sumY;
    };
    if (i.empty()) {
        add(a);
        return;
    }
    add({a.x, a.y, a.width, i.y - a.y});
    add({a.x, i.y + i.height, a.width, a.y + a.height - i.y - i.height});
    add({a.x, i.y, i.x - a.x, i.height});
    add({i.x + i.width, i.y, a.x + a.width - i.x - i.width, i.height});
}

}  // namespace

MaskMoments maskMoments(const cv::Mat& mask, cv::Rect r)
{
    if (mask.type() != CV_8UC1) {
        return {};
    }
    return momentsInside(mask, r & cv::Rect(0, 0, mask.cols, mask.rows));
}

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
                                           cv::Point2f& centroid, WindowSums* last) const
{
    const cv::Rect w = (window_ + offset) & cv::Rect(0, 0, mask.cols, mask.rows);
    if (w.empty()) {
        return false;
    }
    // Binary first moments by hand: cv::moments(binary) thresholds a copy of
    // the window first, and most of the window is empty ground. A window
    // that moved a little from the last one: the last one's sums, less the
    // strips it left, plus the strips it entered (exact integers all).
    MaskMoments m;
    if (last != nullptr && last->valid && 2 * (w & last->window).area() > w.area()) {
        m = last->moments;
        addDifference(mask, last->window, w, -1, m);
        addDifference(mask, w, last->window, 1, m);
    } else {
        m = momentsInside(mask, w);
    }
    if (last != nullptr) {
        *last = {w, m, true};
    }
    const std::int64_t n = m.count;
    const std::int64_t sx = m.sumX;
    const std::int64_t sy = m.sumY;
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
    WindowSums last;
    for (int it = 0; it < params_.maxIterations; ++it) {
        const cv::Point offset(cvRound(d.x), cvRound(d.y));
        cv::Point2f c;
        if (!windowCentroid(mask, offset, c, &last)) {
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
            const int support = robustMode(mask, prior, mode, out.iterations, round > 0);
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
                                      int& iterations, bool reusePaths)
{
    votes_.clear();
    paths_.resize(spots_.size());
    const cv::Rect area(0, 0, mask.cols, mask.rows);
    for (size_t i = 0; i < spots_.size(); ++i) {
        const int r = spotRadius_[i];
        cv::Point2f c = spots_[i] + prior;
        SpotPath& path = paths_[i];
        if (reusePaths) {
            // The windows depend only on the rounded centre: starting on the
            // path that settled before retraces its end, to the same centre.
            const cv::Point start(cvRound(c.x), cvRound(c.y));
            const auto end = path.centres.begin() + path.length;
            if (std::find(path.centres.begin(), end, start) != end) {
                votes_.push_back(path.settledAt - spots_[i]);
                continue;
            }
        } else {
            path.length = 0;
        }
        bool found = false;
        for (int it = 0; it < kSpotIterations; ++it) {  // per-spot MeanShift
            const cv::Point at(cvRound(c.x), cvRound(c.y));
            const cv::Rect w = cv::Rect(at.x - r, at.y - r, 2 * r + 1, 2 * r + 1) & area;
            // Tiny windows: a load a row (up to 16 px wide), far cheaper than cv::moments.
            const MaskMoments m = momentsInside(mask, w);
            const std::int64_t n = m.count;
            const std::int64_t sx = m.sumX;
            const std::int64_t sy = m.sumY;
            if (n == 0) {
                break;
            }
            const cv::Point2f next(static_cast<float>(sx) / static_cast<float>(n),
                                   static_cast<float>(sy) / static_cast<float>(n));
            found = true;
            path.centres[static_cast<size_t>(it)] = at;
            const bool settled = cvRound(next.x) == at.x && cvRound(next.y) == at.y;
            c = next;
            if (settled) {
                if (!reusePaths) {
                    path.length = it + 1;
                    path.settledAt = c;
                }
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
