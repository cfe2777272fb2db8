// The CamShift detector (thesis 4.2.5): red hue segmentation, contours for the
// initial window, CamShift on the laser-hue back-projection, and deformation
// = change of the pattern's size, centre, angle and mass against what the
// calibration frames showed. The same moment features are also measured over
// a grid of soft tiles of the pattern, so a local deformation (one box) is not
// averaged away by the 400 spots around it.
#include "camshift_detector.h"

#include "detectors.h"
#include "hsv_pixel.h"
#include "thesis_detector.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>

namespace activelight::vision {

namespace detail {

void SparseProbability::reset(cv::Size size)
{
    CV_Assert(size.width >= 0 && size.height >= 0 &&
              size.width < std::numeric_limits<std::uint16_t>::max());
    size_ = size;
    used_ = 0;
    blocksPerRow_ = static_cast<size_t>(size.width / 16 + 1);
    blocks_.resize(blocksPerRow_ * static_cast<size_t>(size.height));
    rowBegin_.clear();
    rowBegin_.reserve(static_cast<size_t>(size.height) + 1);
    rowBegin_.push_back(0);
}

void SparseProbability::reserve(size_t slots)
{
    if (slots <= xs_.size()) {
        return;
    }
    const size_t n = std::max(slots, 2 * xs_.size());
    xs_.resize(n);
    c0_.resize(n);
    c1_.resize(n);
    c2_.resize(n);
    c3_.resize(n);
}

SparseProbability::RowWriter::RowWriter(SparseProbability& image, size_t capacity)
    : image_(image), capacity_(capacity)
{
    CV_Assert(image.rows() < static_cast<size_t>(image.size_.height));
    // One slot more than the pixels: the row's sentinel; one more again for
    // the slot add() writes past the last kept pixel.
    image.reserve(image.used_ + capacity + 2);
    const size_t at = image.used_;
    at_ = at;
    blocks_ = image.blocks_.data() + image.rows() * image.blocksPerRow_;
    xs_ = image.xs_.data() + at;
    c0_ = image.c0_.data() + at;
    c1_ = image.c1_.data() + at;
    c2_ = image.c2_.data() + at;
    c3_ = image.c3_.data() + at;
}

void SparseProbability::RowWriter::finish()
{
    CV_Assert(n_ <= capacity_);
    // The sentinel: no column reaches it; its sums are the row's total.
    xs_[n_] = std::numeric_limits<std::uint16_t>::max();
    c0_[n_] = r0_;
    c1_[n_] = r1_;
    c2_[n_] = r2_;
    c3_[n_] = r3_;
    if (!marked_) {
        size_t i = 0;
        for (size_t b = 0; b < image_.blocksPerRow_; ++b) {
            while (static_cast<int>(xs_[i]) < static_cast<int>(16 * b)) {
                ++i;
            }
            blocks_[b] = static_cast<std::uint32_t>(at_ + i);
        }
    }
    image_.used_ += n_ + 1;
    image_.rowBegin_.push_back(static_cast<std::uint32_t>(image_.used_));
}

void SparseProbability::appendRow(std::span<const std::uint16_t> columns,
                                  std::span<const std::uint8_t> values)
{
    CV_Assert(columns.size() == values.size());
    RowWriter row(*this, columns.size());
    for (size_t i = 0; i < columns.size(); ++i) {
        row.add(columns[i], values[i]);
    }
    row.finish();
}

void SparseProbability::assign(const cv::Mat& prob)
{
    CV_Assert(prob.type() == CV_8UC1);
    reset(prob.size());
    std::vector<std::uint16_t> columns;
    std::vector<std::uint8_t> values;
    for (int y = 0; y < prob.rows; ++y) {
        const std::uint8_t* row = prob.ptr<std::uint8_t>(y);
        columns.clear();
        values.clear();
        for (int x = 0; x < prob.cols; ++x) {
            if (row[x] != 0) {
                columns.push_back(static_cast<std::uint16_t>(x));
                values.push_back(row[x]);
            }
        }
        appendRow(columns, values);
    }
}

SparseProbability::RowSums SparseProbability::rowSums(int y, int from, int to) const
{
    RowSums s;
    if (y < 0 || static_cast<size_t>(y) >= rows()) {
        return s;
    }
    from = std::max(from, 0);
    to = std::min(to, size_.width);
    const size_t begin = rowBegin_[static_cast<size_t>(y)];
    const size_t sentinel = rowBegin_[static_cast<size_t>(y) + 1] - 1;
    if (from >= to || begin == sentinel) {
        return s;
    }
    const size_t a = find(y, from);
    const size_t b = find(y, to);
    s.s0 = c0_[b] - c0_[a];
    s.s1 = c1_[b] - c1_[a];
    s.s2 = c2_[b] - c2_[a];
    s.s3 = c3_[b] - c3_[a];
    return s;
}

void SparseProbability::rowRuns(int y, std::span<const int> cuts, std::span<RowSums> out) const
{
    CV_Assert(!cuts.empty() && out.size() + 1 == cuts.size());
    std::fill(out.begin(), out.end(), RowSums{});
    if (y < 0 || static_cast<size_t>(y) >= rows()) {
        return;
    }
    const size_t begin = rowBegin_[static_cast<size_t>(y)];
    const size_t sentinel = rowBegin_[static_cast<size_t>(y) + 1] - 1;
    if (begin == sentinel) {
        return;
    }
    // One search for the first cut; the others follow by walking on (the
    // sentinel's column is above every cut).
    size_t a = find(y, std::clamp(cuts[0], 0, size_.width));
    for (size_t k = 0; k < out.size(); ++k) {
        size_t b = a;
        const int to = std::min(cuts[k + 1], size_.width);
        while (static_cast<int>(xs_[b]) < to) {
            ++b;
        }
        out[k] = {c0_[b] - c0_[a], c1_[b] - c1_[a], c2_[b] - c2_[a], c3_[b] - c3_[a]};
        a = b;
    }
}

WindowMoments SparseProbability::moments(cv::Rect r, bool second) const
{
    WindowMoments m;
    r &= cv::Rect(0, 0, size_.width, size_.height);
    if (r.empty()) {
        return m;
    }
    const std::int64_t x0 = r.x;
    for (int y = r.y; y < r.y + r.height; ++y) {
        const RowSums s = rowSums(y, r.x, r.x + r.width);
        if (s.s0 == 0) {
            continue;
        }
        // Column sums relative to the window's left edge.
        const std::int64_t s1 = s.s1 - x0 * s.s0;
        const std::int64_t dy = y - r.y;
        m.m00 += s.s0;
        m.m10 += s1;
        m.m01 += dy * s.s0;
        if (second) {
            m.m20 += s.s2 - 2 * x0 * s.s1 + x0 * x0 * s.s0;
            m.m11 += dy * s1;
            m.m02 += dy * dy * s.s0;
        }
    }
    return m;
}

namespace {

// OpenCV's 8-bit hue: (numerator * scale[diff] + half) >> 12, the numerator
// chosen by which channel is brightest (cv::cvtColor's integer tables).
constexpr int kHueShift = 12;

const std::array<int, 256>& hueScale()
{
    static const std::array<int, 256> table = [] {
        std::array<int, 256> t{};
        for (int i = 1; i < 256; ++i) {
            t[static_cast<size_t>(i)] =
                static_cast<int>(std::lround((180 << kHueShift) / (6.0 * i)));
        }
        return t;
    }();
    return table;
}

inline int hueOfNumerator(int numerator, int diff, const std::array<int, 256>& scale)
{
    const int h = (numerator * scale[static_cast<size_t>(diff)] + (1 << (kHueShift - 1))) >> kHueShift;
    return h + (h < 0 ? 180 : 0);
}

}  // namespace

void maskedHueBackProjection(const cv::Mat& bgr, const cv::Mat& mask,
                             const std::array<std::uint8_t, 180>& lut, SparseProbability& out)
{
    CV_Assert(bgr.type() == CV_8UC3 && mask.type() == CV_8UC1 && bgr.size() == mask.size());
    out.reset(bgr.size());
    const HsvPixel& hsv = HsvPixel::instance();
    const std::array<int, 256>& scale = hueScale();
    for (int y = 0; y < bgr.rows; ++y) {
        const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
        const std::uint8_t* px = bgr.ptr<std::uint8_t>(y);
        SparseProbability::RowWriter row(out, static_cast<size_t>(bgr.cols));
        int x = 0;
#if CV_SIMD128
        // Sixteen pixels at a time: chunks without laser (most) are skipped;
        // for the others the hue numerator and the channel spread are formed
        // sixteen at a time, the same arithmetic as HsvPixel::hue.
        alignas(16) std::array<std::int16_t, 16> numerator{};
        alignas(16) std::array<std::uint8_t, 16> spread{};
        for (; x + 16 <= bgr.cols; x += 16) {
            row.startBlock(x >> 4);
            const cv::v_uint8x16 on = cv::v_load(m + x) != cv::v_setzero_u8();
            int lanes = cv::v_signmask(on);
            if (lanes == 0) {
                continue;
            }
            cv::v_uint8x16 b;
            cv::v_uint8x16 g;
            cv::v_uint8x16 r;
            cv::v_load_deinterleave(px + 3 * x, b, g, r);
            const cv::v_uint8x16 hi = cv::v_max(cv::v_max(b, g), r);
            const cv::v_uint8x16 diff = hi - cv::v_min(cv::v_min(b, g), r);
            cv::v_store_aligned(spread.data(), diff);
            const cv::v_int8x16 isR = cv::v_reinterpret_as_s8(hi == r);
            const cv::v_int8x16 isG = cv::v_reinterpret_as_s8(hi == g);
            cv::v_uint16x8 bw[2];
            cv::v_uint16x8 gw[2];
            cv::v_uint16x8 rw[2];
            cv::v_uint16x8 dw[2];
            cv::v_int16x8 rm[2];
            cv::v_int16x8 gm[2];
            cv::v_expand(b, bw[0], bw[1]);
            cv::v_expand(g, gw[0], gw[1]);
            cv::v_expand(r, rw[0], rw[1]);
            cv::v_expand(diff, dw[0], dw[1]);
            cv::v_expand(isR, rm[0], rm[1]);  // sign-extended: 0 or -1
            cv::v_expand(isG, gm[0], gm[1]);
            for (int half = 0; half < 2; ++half) {
                const cv::v_int16x8 bs = cv::v_reinterpret_as_s16(bw[half]);
                const cv::v_int16x8 gs = cv::v_reinterpret_as_s16(gw[half]);
                const cv::v_int16x8 rs = cv::v_reinterpret_as_s16(rw[half]);
                const cv::v_int16x8 ds = cv::v_reinterpret_as_s16(dw[half]);
                const cv::v_int16x8 ifR = gs - bs;
                const cv::v_int16x8 ifG = bs - rs + ds + ds;
                const cv::v_int16x8 ifB = rs - gs + ds + ds + ds + ds;
                const cv::v_int16x8 num = cv::v_select(rm[half], ifR, cv::v_select(gm[half], ifG, ifB));
                cv::v_store_aligned(numerator.data() + 8 * half, num);
            }
            while (lanes != 0) {
                const int i = __builtin_ctz(static_cast<unsigned>(lanes));
                lanes &= lanes - 1;
                const int h = hueOfNumerator(numerator[static_cast<size_t>(i)],
                                             spread[static_cast<size_t>(i)], scale);
                row.add(x + i, lut[static_cast<size_t>(h)]);
            }
        }
        row.startBlock(x >> 4);  // the last block: the columns left, if any
#endif
        for (; x < bgr.cols; ++x) {
            if (m[x] != 0) {
                row.add(x, lut[static_cast<size_t>(hsv.hueOf(px + 3 * x))]);
            }
        }
        row.finish();
    }
}

int meanShift(const SparseProbability& prob, cv::Rect& window, const cv::TermCriteria& criteria)
{
    const cv::Size size = prob.size();
    window &= cv::Rect(0, 0, size.width, size.height);
    if (window.empty()) {
        return 0;
    }
    const double eps = (criteria.type & cv::TermCriteria::EPS) != 0
                           ? std::max(criteria.epsilon, 0.0) : 1.0;
    // OpenCV compares the squared whole-pixel move with round(eps^2).
    const int eps2 = cvRound(eps * eps);
    const int iterations = (criteria.type & cv::TermCriteria::COUNT) != 0
                               ? std::max(criteria.maxCount, 1) : 100;
    int i = 0;
    for (; i < iterations; ++i) {
        const WindowMoments m = prob.moments(window, false);
        if (m.m00 == 0) {
            break;
        }
        const double mass = static_cast<double>(m.m00);
        const int moveX = cvRound(static_cast<double>(m.m10) / mass - window.width * 0.5);
        const int moveY = cvRound(static_cast<double>(m.m01) / mass - window.height * 0.5);
        const int nx = std::clamp(window.x + moveX, 0, size.width - window.width);
        const int ny = std::clamp(window.y + moveY, 0, size.height - window.height);
        const int dx = nx - window.x;
        const int dy = ny - window.y;
        window.x = nx;
        window.y = ny;
        if (dx * dx + dy * dy < eps2) {
            break;
        }
    }
    return i;
}

cv::RotatedRect camShift(const SparseProbability& prob, cv::Rect& window,
                         const cv::TermCriteria& criteria)
{
    const cv::Size size = prob.size();
    meanShift(prob, window, criteria);
    if (window.empty()) {
        return {};
    }
    // The final moments come from the settled window grown by 10 px (on the
    // left and top only as far as the image goes; the width still grows by 20).
    constexpr int kGrow = 10;
    window.x = std::max(0, window.x - kGrow);
    window.y = std::max(0, window.y - kGrow);
    window.width = std::min(window.width + 2 * kGrow, size.width - window.x);
    window.height = std::min(window.height + 2 * kGrow, size.height - window.y);
    const WindowMoments m = prob.moments(window, true);
    if (m.m00 == 0) {
        return {};
    }
    const double inv = 1.0 / static_cast<double>(m.m00);
    const double cx = static_cast<double>(m.m10) * inv;
    const double cy = static_cast<double>(m.m01) * inv;
    const int xc = cvRound(cx + window.x);
    const int yc = cvRound(cy + window.y);
    // Central second moments and the principal axes of their ellipse.
    const double mu20 = static_cast<double>(m.m20) - static_cast<double>(m.m10) * cx;
    const double mu11 = static_cast<double>(m.m11) - static_cast<double>(m.m10) * cy;
    const double mu02 = static_cast<double>(m.m02) - static_cast<double>(m.m01) * cy;
    const double a = mu20 * inv;
    const double b = mu11 * inv;
    const double c = mu02 * inv;
    const double root = std::sqrt(4.0 * b * b + (a - c) * (a - c));
    double theta = std::atan2(2.0 * b, a - c + root);
    double cs = std::cos(theta);
    double sn = std::sin(theta);
    const double major = std::max(0.0, cs * cs * mu20 + 2.0 * cs * sn * mu11 + sn * sn * mu02);
    const double minor = std::max(0.0, sn * sn * mu20 - 2.0 * cs * sn * mu11 + cs * cs * mu02);
    double length = 4.0 * std::sqrt(major * inv);
    double width = 4.0 * std::sqrt(minor * inv);
    if (length < width) {
        std::swap(length, width);
        std::swap(cs, sn);
        theta = CV_PI * 0.5 - theta;
    }
    // The next window: the box's extent along x and y, plus 2 px.
    window.width = std::min(std::max(cvRound(std::abs(length * cs)), cvRound(std::abs(width * sn))) + 2,
                            (size.width - xc) * 2);
    window.height = std::min(std::max(cvRound(std::abs(length * sn)), cvRound(std::abs(width * cs))) + 2,
                             (size.height - yc) * 2);
    window.x = std::max(0, xc - window.width / 2);
    window.y = std::max(0, yc - window.height / 2);
    window.width = std::min(size.width - window.x, window.width);
    window.height = std::min(size.height - window.y, window.height);

    cv::RotatedRect box;
    box.size = cv::Size2f(static_cast<float>(width), static_cast<float>(length));
    float angle = static_cast<float>((CV_PI * 0.5 + theta) * 180.0 / CV_PI);
    while (angle < 0.0F) {
        angle += 360.0F;
    }
    while (angle >= 360.0F) {
        angle -= 360.0F;
    }
    if (angle >= 180.0F) {
        angle -= 180.0F;
    }
    box.angle = angle;
    box.center = cv::Point2f(static_cast<float>(window.x) + static_cast<float>(window.width) * 0.5F,
                             static_cast<float>(window.y) + static_cast<float>(window.height) * 0.5F);
    return box;
}

}  // namespace detail

namespace {

struct CamShiftParams {
    // Laser told from the ground by its redness against the local ambient
    // light, the margin learned from the calibration frames' noise: fixed
    // hsv floors fail under daylight and neon light (see docs/vision.md).
    SegmentationParams segment = [] {
        SegmentationParams s;
        s.method = "contrast";
        return s;
    }();
    // Two frames in a row: single-frame outliers of the moments (speckle, a
    // JPEG block over a tile) must not stop the rover.
    detail::CommonParams common = [] {
        detail::CommonParams c;
        c.persistence = 2;
        return c;
    }();
    int histBins = 16;           // camshift.hist_bins
    int tiles = 5;               // camshift.tiles: tiles x tiles windows besides the whole pattern
    int maxIterations = 10;      // camshift.max_iterations
    double sizeChange = 5.0;     // camshift.size_change: x calibration variation
    double minSizeChange = 0.05; // camshift.min_size_change: relative
    double centreChange = 5.0;   // camshift.centre_change
    double minCentreChange = 0.18;  // camshift.min_centre_change: spot spacings
    double angleChange = 5.0;    // camshift.angle_change
    double minAngleChange = 6.0; // camshift.min_angle_change: degrees
    double massChange = 5.0;     // camshift.mass_change
    double minMassChange = 0.2;  // camshift.min_mass_change: relative
};

const detail::ParamTable<CamShiftParams>& camShiftTable()
{
    static const detail::ParamTable<CamShiftParams> table = [] {
        using namespace detail;
        ParamTable<CamShiftParams> t;
        addSegmentationParams(t, [](CamShiftParams& p) -> auto& { return p.segment; });
        addCommonParams(t, [](CamShiftParams& p) -> auto& { return p.common; });
        const std::string g = "Detector";
        const auto k = [&](const char* n, const char* label, const char* what, auto field) {
            t.add(number(n, g, label, 1.0, 50.0, 0.5, "x calib",
                         std::string("flag when the ") + what +
                             " change exceeds this many times its variation over the "
                             "calibration frames"),
                  field);
        };
        t.add(integer("camshift.hist_bins", g, "Hue bins", 4, 180, "",
                      "bins of the laser hue histogram used for the back-projection"),
              [](CamShiftParams& p) -> auto& { return p.histBins; });
        t.add(integer("camshift.tiles", g, "Tiles", 1, 6, "per side",
                      "besides the whole pattern (CamShift), the same moment features are "
                      "measured over tiles x tiles soft tiles of it"),
              [](CamShiftParams& p) -> auto& { return p.tiles; });
        t.add(integer("camshift.max_iterations", g, "Iterations", 1, 50, "",
                      "MeanShift iterations per CamShift call"),
              [](CamShiftParams& p) -> auto& { return p.maxIterations; });
        k("camshift.size_change", "Size change", "size",
          [](CamShiftParams& p) -> auto& { return p.sizeChange; });
        t.add(number("camshift.min_size_change", g, "Min size change", 0.01, 1.0, 0.01, "",
                     "smallest relative size change flagged"),
              [](CamShiftParams& p) -> auto& { return p.minSizeChange; });
        k("camshift.centre_change", "Centre change", "centre",
          [](CamShiftParams& p) -> auto& { return p.centreChange; });
        t.add(number("camshift.min_centre_change", g, "Min centre change", 0.05, 5.0, 0.05,
                     "spacings", "smallest centre move flagged, in spot spacings"),
              [](CamShiftParams& p) -> auto& { return p.minCentreChange; });
        k("camshift.angle_change", "Angle change", "angle",
          [](CamShiftParams& p) -> auto& { return p.angleChange; });
        t.add(number("camshift.min_angle_change", g, "Min angle change", 0.5, 45.0, 0.5, "deg",
                     "smallest rotation flagged (elongated windows only)"),
              [](CamShiftParams& p) -> auto& { return p.minAngleChange; });
        k("camshift.mass_change", "Mass change", "laser mass",
          [](CamShiftParams& p) -> auto& { return p.massChange; });
        t.add(number("camshift.min_mass_change", g, "Min mass change", 0.01, 1.0, 0.01, "",
                     "smallest relative change of laser mass (zeroth moment) flagged"),
              [](CamShiftParams& p) -> auto& { return p.minMassChange; });
        return t;
    }();
    return table;
}

// Moment features of the laser probability in a window, centre relative to
// the window's reference centre with the vibration shift removed.
struct Features {
    cv::RotatedRect box;  // the whole pattern only: what CamShift reported
    double mass = 0.0;    // zeroth moment / 255, pixels
    cv::Point2d centre{0.0, 0.0};
    double sigmaX = 0.0;
    double sigmaY = 0.0;
    double angleDeg = 0.0;
    bool found = false;
};

Features fromMoments(double m00, double m10, double m01, double m20, double m02, double m11)
{
    Features f;
    if (m00 <= 1e-9) {
        return f;
    }
    f.mass = m00;
    f.centre = {m10 / m00, m01 / m00};
    const double a = std::max(0.0, m20 / m00 - f.centre.x * f.centre.x);
    const double c = std::max(0.0, m02 / m00 - f.centre.y * f.centre.y);
    const double b = m11 / m00 - f.centre.x * f.centre.y;
    f.sigmaX = std::sqrt(a);
    f.sigmaY = std::sqrt(c);
    f.angleDeg = 0.5 * std::atan2(2.0 * b, a - c) * 180.0 / CV_PI;
    f.found = true;
    return f;
}

struct Deviation {
    double centre = 0.0;  // spot spacings
    double size = 0.0;    // relative
    double angle = 0.0;   // degrees
    double mass = 0.0;    // relative
};

struct Thresholds {
    double centre = 1.0;
    double size = 1.0;
    double angle = 1.0;
    double mass = 1.0;
};

struct Model {
    Features mean;
    bool elongated = false;  // orientation is only defined for elongated windows
    bool sparse = false;     // too little laser in calibration: mass change only
    double massScale = 1.0;  // what relative mass changes are relative to
    Thresholds thr;
};

double angleDiff(double a, double b)
{
    const double d = std::fmod(std::abs(a - b), 180.0);
    return std::min(d, 180.0 - d);
}

// Soft (tent-weighted) tiles over the pattern: every pixel is shared by the
// neighbouring tiles, so a sub-pixel residual of the vibration shift or a
// spot on a tile border changes the features smoothly, not by whole spots.
class SoftTiles {
public:
    void configure(cv::Rect whole, int n)
    {
        whole_ = whole;
        n_ = n;
        tw_ = static_cast<double>(whole.width) / n;
        th_ = static_cast<double>(whole.height) / n;
        acc_.assign(static_cast<size_t>(n * n) * 6, 0.0);
        rowAcc_.assign(static_cast<size_t>(n) * 3, 0.0);
    }
    int count() const { return n_ * n_; }
    cv::Rect2d tile(int i) const
    {
        return {whole_.x + (i % n_) * tw_, whole_.y + static_cast<double>(i / n_) * th_, tw_, th_};
    }

    // Tent-weighted moments of every tile: the weights are separable, so
    // each row is first summed per tile column (moments in x) and then spread
    // over the two tile rows it touches. Between two neighbouring tile
    // centres both tents are linear in x, so a row's sums there follow from
    // its running sums of v x^k (k <= 3) at the two ends: a few operations
    // per row and tile column, not per pixel.
    void measure(const detail::SparseProbability& prob, cv::Point2f shift,
                 std::vector<Features>& out)
    {
        std::fill(acc_.begin(), acc_.end(), 0.0);
        const cv::Rect area(0, 0, prob.size().width, prob.size().height);
        const double ox = whole_.x + shift.x;  // pattern origin with the shift applied
        const double oy = whole_.y + shift.y;
        const cv::Rect span = cv::Rect(cvFloor(ox - tw_ / 2), cvFloor(oy - th_ / 2),
                                       cvCeil(whole_.width + tw_ + 1),
                                       cvCeil(whole_.height + th_ + 1)) & area;
        // Piece k (0..n) runs between the centres of tile columns k-1 and k
        // (the outer pieces from the grid's edge tents): columns cut_[k] up
        // to cut_[k + 1], pattern coordinates centre_[k] to centre_[k + 1].
        const size_t n = static_cast<size_t>(n_);
        cut_.resize(n + 2);
        centre_.resize(n + 2);
        runs_.resize(n + 1);
        for (size_t k = 0; k < n + 2; ++k) {
            centre_[k] = (static_cast<double>(k) - 0.5) * tw_;
            cut_[k] = std::clamp(cvCeil(ox + centre_[k]), span.x, span.x + span.width);
        }
        for (int y = span.y; y < span.y + span.height; ++y) {
            std::fill(rowAcc_.begin(), rowAcc_.end(), 0.0);
            bool any = false;
            prob.rowRuns(y, cut_, runs_);
            for (size_t k = 0; k + 1 < n + 2; ++k) {
                const detail::SparseProbability::RowSums& s = runs_[k];
                if (s.s0 == 0) {
                    continue;
                }
                any = true;
                // Sums of v px^j, px = x - ox.
                const double s0 = static_cast<double>(s.s0);
                const double s1 = static_cast<double>(s.s1);
                const double s2 = static_cast<double>(s.s2);
                const double p0 = s0;
                const double p1 = s1 - ox * s0;
                const double p2 = s2 - 2.0 * ox * s1 + ox * ox * s0;
                const double p3 = s.s3 - 3.0 * ox * s2 + 3.0 * ox * ox * s1 - ox * ox * ox * s0;
                const double lo = centre_[k];
                const double hi = centre_[k + 1];
                if (k >= 1) {  // tile column k-1: falling tent (hi - px) / tw
                    double* r = &rowAcc_[(k - 1) * 3];
                    r[0] += (hi * p0 - p1) / tw_;
                    r[1] += (hi * p1 - p2) / tw_;
                    r[2] += (hi * p2 - p3) / tw_;
                }
                if (k < n) {  // tile column k: rising tent (px - lo) / tw
                    double* r = &rowAcc_[k * 3];
                    r[0] += (p1 - lo * p0) / tw_;
                    r[1] += (p2 - lo * p1) / tw_;
                    r[2] += (p3 - lo * p2) / tw_;
                }
            }
            if (!any) {
                continue;
            }
            const double py = y - oy;
            const double gy = py / th_ - 0.5;
            const int j0 = cvFloor(gy);
            const double fy = gy - j0;
            for (int dj = 0; dj < 2; ++dj) {
                const int j = j0 + dj;
                if (j < 0 || j >= n_) {
                    continue;
                }
                const double wy = dj == 0 ? 1.0 - fy : fy;
                for (size_t i = 0; i < n; ++i) {
                    const double* r = &rowAcc_[i * 3];
                    double* a = &acc_[(static_cast<size_t>(j) * n + i) * 6];
                    a[0] += wy * r[0];
                    a[1] += wy * r[1];
                    a[2] += wy * py * r[0];
                    a[3] += wy * r[2];
                    a[4] += wy * py * py * r[0];
                    a[5] += wy * py * r[1];
                }
            }
        }
        out.resize(static_cast<size_t>(count()));
        for (int t = 0; t < count(); ++t) {
            out[static_cast<size_t>(t)] = centred(t);
        }
    }

private:
    // Tile t's features from its raw moments (pattern-origin coordinates,
    // weights x255): coordinates become relative to the tile's centre.
    Features centred(int t) const
    {
        const double* a = &acc_[static_cast<size_t>(t) * 6];
        const double cx = ((t % n_) + 0.5) * tw_;
        const double cy = ((t / n_) + 0.5) * th_;
        const double m00 = a[0];
        const double m10 = a[1] - cx * m00;
        const double m01 = a[2] - cy * m00;
        const double m20 = a[3] - 2.0 * cx * a[1] + cx * cx * m00;
        const double m02 = a[4] - 2.0 * cy * a[2] + cy * cy * m00;
        const double m11 = a[5] - cx * a[2] - cy * a[1] + cx * cy * m00;
        constexpr double k = 1.0 / 255.0;
        return fromMoments(k * m00, k * m10, k * m01, k * m20, k * m02, k * m11);
    }

    cv::Rect whole_;
    int n_ = 1;
    double tw_ = 1.0;
    double th_ = 1.0;
    std::vector<double> acc_;     // per tile: m00, m10, m01, m20, m02, m11 (origin-relative)
    std::vector<double> rowAcc_;  // per tile column, one row: sum w, w x, w x^2
    std::vector<int> cut_;        // first image column of each piece between tile centres
    std::vector<double> centre_;  // where each piece starts, pattern coordinates
    std::vector<detail::SparseProbability::RowSums> runs_;  // one row's sums per piece
};

class CamShiftDetector final : public detail::ThesisDetector<CamShiftParams> {
public:
    CamShiftDetector() = default;
    std::string name() const override { return "camshift"; }

protected:
    const detail::ParamTable<CamShiftParams>& table() const override { return camShiftTable(); }
    Status learn(std::span<const cv::Mat> frames) override;
    void decide(const cv::Mat& frame, cv::Point2f s, detail::Stopwatch& clock,
                Detection& d) override;

private:
    void probability(const cv::Mat& frame);
    // CamShift of the whole pattern from its reference window moved by `shift`.
    Features trackWhole(cv::Point2f shift);
    // All features of one frame: [0] the whole pattern, then the tiles.
    void measure(cv::Point2f shift, std::vector<Features>& out);
    Deviation deviation(const Model& m, const Features& f) const;
    double score(const Model& m, const Features& f) const;
    void learnModels(const std::vector<std::vector<Features>>& seen);
    Deviation medianSpread(const std::vector<Deviation>& spreads) const;
    // Whether a window deformed now touches one deformed in the last frame
    // (the same or a neighbouring tile; the whole pattern touches all).
    bool continuesLastFrame(const std::vector<std::uint8_t>& deformed) const;

    cv::Mat hist_;
    std::array<std::uint8_t, 180> hueLut_{};  // back-projection value per hue
    cv::Mat hsv_;  // calibration only
    detail::SparseProbability prob_;  // laser probability, ROI size: its non-zero pixels
    cv::Rect whole_;  // reference window of the pattern, ROI coordinates
    SoftTiles tiles_;
    std::vector<Model> models_;
    std::vector<Features> now_;
    std::vector<Features> tileScratch_;
    // Windows deformed in the previous frame ([0] the whole pattern), for
    // persistence: a run continues only where the deformation was.
    std::vector<std::uint8_t> lastDeformed_;
    std::vector<std::uint8_t> deformedNow_;
};

void CamShiftDetector::probability(const cv::Mat& frame)
{
    // Hue back-projection through a 180-entry table, computed only where the
    // segmentation found laser: neutral (grey, black) pixels have no
    // meaningful hue, and the mask screens them out, as the thesis does
    // before back-projection. No HSV image of the ROI is made, and only the
    // non-zero probabilities are kept, with their running row sums.
    const cv::Rect roi = stage_.roi();
    detail::maskedHueBackProjection(frame(roi), stage_.mask()(roi), hueLut_, prob_);
}

Features CamShiftDetector::trackWhole(cv::Point2f shift)
{
    const cv::Size size = prob_.size();
    const cv::Rect area(0, 0, size.width, size.height);
    cv::Rect w = (whole_ + cv::Point(cvRound(shift.x), cvRound(shift.y))) & area;
    if (w.area() < 4) {
        return {};
    }
    // MeanShift moves the window by whole pixels and stops when the squared
    // move is below round(eps^2): eps 1.5 (2) ends it once the window stays
    // or moves by one pixel (eps 0.5 would round to 0, which no move is
    // below, and run every iteration).
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                params_.maxIterations, 1.5);
    const cv::RotatedRect box = detail::camShift(prob_, w, term);
    w &= area;
    if (w.area() < 1) {
        return {};
    }
    const detail::WindowMoments m = prob_.moments(w, true);
    const auto scaled = [](std::int64_t v) { return static_cast<double>(v) / 255.0; };
    Features f = fromMoments(scaled(m.m00), scaled(m.m10), scaled(m.m01), scaled(m.m20),
                             scaled(m.m02), scaled(m.m11));
    if (f.found) {
        // Centre relative to the reference window's centre, shift removed.
        const cv::Point2d ref(whole_.x + whole_.width / 2.0 + shift.x,
                              whole_.y + whole_.height / 2.0 + shift.y);
        f.centre += cv::Point2d(w.x, w.y) - ref;
        f.box = box;
        f.angleDeg = box.angle;
    }
    return f;
}

void CamShiftDetector::measure(cv::Point2f shift, std::vector<Features>& out)
{
    out.clear();
    out.push_back(trackWhole(shift));
    if (tiles_.count() > 1) {
        tiles_.measure(prob_, shift, tileScratch_);
        out.insert(out.end(), tileScratch_.begin(), tileScratch_.end());
    }
}

Deviation CamShiftDetector::deviation(const Model& m, const Features& f) const
{
    Deviation d;
    d.mass = std::abs(f.mass - m.mean.mass) / m.massScale;
    if (!f.found || !m.mean.found || m.sparse) {
        return d;
    }
    const double spacing = std::max(1.0F, stage_.spotSpacing());
    d.centre = cv::norm(f.centre - m.mean.centre) / spacing;
    d.size = std::max(std::abs(f.sigmaX / std::max(1e-6, m.mean.sigmaX) - 1.0),
                      std::abs(f.sigmaY / std::max(1e-6, m.mean.sigmaY) - 1.0));
    d.angle = m.elongated ? angleDiff(f.angleDeg, m.mean.angleDeg) : 0.0;
    return d;
}

double CamShiftDetector::score(const Model& m, const Features& f) const
{
    const Deviation d = deviation(m, f);
    return std::max({d.centre / m.thr.centre, d.size / m.thr.size, d.angle / m.thr.angle,
                     d.mass / m.thr.mass});
}

void CamShiftDetector::learnModels(const std::vector<std::vector<Features>>& seen)
{
    const size_t windows = seen.front().size();
    models_.assign(windows, {});
    std::vector<double> tileMass;
    for (size_t i = 0; i < windows; ++i) {
        Model& m = models_[i];
        double c = 0.0;
        double s = 0.0;
        int found = 0;
        for (const auto& frame : seen) {
            const Features& f = frame[i];
            m.mean.mass += f.mass / static_cast<double>(seen.size());
            if (!f.found) {
                continue;
            }
            ++found;
            m.mean.centre += f.centre;
            m.mean.sigmaX += f.sigmaX;
            m.mean.sigmaY += f.sigmaY;
            c += std::cos(2.0 * f.angleDeg * CV_PI / 180.0);  // axial mean
            s += std::sin(2.0 * f.angleDeg * CV_PI / 180.0);
        }
        if (found > 0) {
            m.mean.centre *= 1.0 / found;
            m.mean.sigmaX /= found;
            m.mean.sigmaY /= found;
            m.mean.angleDeg = std::atan2(s, c) * 90.0 / CV_PI;
            m.mean.found = true;
            const double lo = std::min(m.mean.sigmaX, m.mean.sigmaY);
            const double hi = std::max(m.mean.sigmaX, m.mean.sigmaY);
            m.elongated = lo > 0.0 && hi / lo >= 1.3;
        }
        if (i > 0) {
            tileMass.push_back(m.mean.mass);
        }
    }
    double typical = models_[0].mean.mass;
    if (!tileMass.empty()) {
        std::nth_element(tileMass.begin(), tileMass.begin() + static_cast<long>(tileMass.size() / 2),
                         tileMass.end());
        typical = tileMass[tileMass.size() / 2];
    }
    std::vector<Deviation> spreads(windows);
    for (size_t i = 0; i < windows; ++i) {
        Model& m = models_[i];
        // Tiles at the pattern's corners hold few spots: their shape is noise,
        // only laser appearing or vanishing there counts.
        m.sparse = i > 0 && m.mean.mass < 0.4 * typical;
        m.massScale = std::max(m.mean.mass, 0.4 * (i == 0 ? m.mean.mass : typical));
        m.massScale = std::max(m.massScale, 1.0);
        // Mean absolute deviation over the calibration frames: their own variation.
        for (const auto& frame : seen) {
            const Deviation d = deviation(m, frame[i]);
            spreads[i].centre += d.centre / static_cast<double>(seen.size());
            spreads[i].size += d.size / static_cast<double>(seen.size());
            spreads[i].angle += d.angle / static_cast<double>(seen.size());
            spreads[i].mass += d.mass / static_cast<double>(seen.size());
        }
    }
    // A tile's own spread comes from a handful of frames and can be
    // accidentally small; every tile sees the same segmentation noise, so no
    // tile's spread is taken below the median tile's.
    const Deviation pooled = medianSpread(spreads);
    for (size_t i = 0; i < windows; ++i) {
        Model& m = models_[i];
        Deviation spread = spreads[i];
        if (i > 0) {
            spread.centre = std::max(spread.centre, pooled.centre);
            spread.size = std::max(spread.size, pooled.size);
            spread.angle = std::max(spread.angle, pooled.angle);
            spread.mass = std::max(spread.mass, pooled.mass);
        }
        m.thr.centre = std::max(params_.centreChange * spread.centre, params_.minCentreChange);
        m.thr.size = std::max(params_.sizeChange * spread.size, params_.minSizeChange);
        m.thr.angle = std::max(params_.angleChange * spread.angle, params_.minAngleChange);
        m.thr.mass = std::max(params_.massChange * spread.mass, params_.minMassChange);
    }
}

// Component-wise median of the tiles' spreads (the whole pattern, [0], and
// sparse corner tiles left out).
Deviation CamShiftDetector::medianSpread(const std::vector<Deviation>& spreads) const
{
    std::array<std::vector<double>, 4> v;
    for (size_t i = 1; i < spreads.size(); ++i) {
        if (models_[i].sparse) {
            continue;
        }
        v[0].push_back(spreads[i].centre);
        v[1].push_back(spreads[i].size);
        v[2].push_back(spreads[i].angle);
        v[3].push_back(spreads[i].mass);
    }
    std::array<double, 4> med{};
    for (size_t k = 0; k < v.size(); ++k) {
        if (v[k].empty()) {
            continue;
        }
        const auto mid = v[k].begin() + static_cast<long>(v[k].size() / 2);
        std::nth_element(v[k].begin(), mid, v[k].end());
        med[k] = *mid;
    }
    return {med[0], med[1], med[2], med[3]};
}

bool CamShiftDetector::continuesLastFrame(const std::vector<std::uint8_t>& deformed) const
{
    const auto any = [](const std::vector<std::uint8_t>& v) {
        return std::find(v.begin(), v.end(), std::uint8_t{1}) != v.end();
    };
    if (lastDeformed_.size() != deformed.size() || !any(lastDeformed_) || !any(deformed)) {
        return false;
    }
    if (deformed[0] != 0 || lastDeformed_[0] != 0) {
        return true;
    }
    const int n = params_.tiles;
    for (int t = 0; t < n * n; ++t) {
        if (deformed[static_cast<size_t>(t) + 1] == 0) {
            continue;
        }
        const int tx = t % n;
        const int ty = t / n;
        for (int y = std::max(0, ty - 1); y <= std::min(n - 1, ty + 1); ++y) {
            for (int x = std::max(0, tx - 1); x <= std::min(n - 1, tx + 1); ++x) {
                if (lastDeformed_[static_cast<size_t>(y * n + x) + 1] != 0) {
                    return true;
                }
            }
        }
    }
    return false;
}

Status CamShiftDetector::learn(std::span<const cv::Mat> frames)
{
    lastDeformed_.clear();
    // Laser hue histogram from the reference pattern's pixels.
    const cv::Rect roi = stage_.roi();
    if (roi.width >= std::numeric_limits<std::uint16_t>::max()) {
        return Status::error("camshift: the pattern's region is " + std::to_string(roi.width) +
                             " px wide; at most 65534 px are supported");
    }
    const int channel = 0;
    const std::array<float, 2> hueSpan{0.0F, 180.0F};
    const float* ranges = hueSpan.data();
    const int bins = params_.histBins;
    hist_.release();
    for (const auto& f : frames) {
        cv::cvtColor(f(roi), hsv_, cv::COLOR_BGR2HSV);
        cv::calcHist(&hsv_, 1, &channel, stage_.referenceMask()(roi), hist_, 1, &bins, &ranges,
                     true, !hist_.empty());
    }
    cv::normalize(hist_, hist_, 0, 255, cv::NORM_MINMAX);
    // What cv::calcBackProject would give each hue (uniform bins over 0..180).
    for (int h = 0; h < 180; ++h) {
        hueLut_[static_cast<size_t>(h)] = cv::saturate_cast<std::uint8_t>(hist_.at<float>(h * bins / 180));
    }

    // Initial window: the bounding box of the reference pattern's contours
    // (Suzuki-Abe border following, as in the thesis).
    std::vector<std::vector<cv::Point>> contours;
    cv::Mat ref = stage_.referenceMask()(roi).clone();
    cv::findContours(ref, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    whole_ = {};
    for (const auto& c : contours) {
        whole_ |= cv::boundingRect(c);
    }
    if (whole_.area() < 4) {
        return Status::error("camshift: no laser pattern contour in the reference frames");
    }
    tiles_.configure(whole_, params_.tiles);

    std::vector<std::vector<Features>> seen;
    for (const auto& f : frames) {
        stage_.segment(f);
        const cv::Point2f s = stage_.shift();
        probability(f);
        measure(s, now_);
        seen.push_back(now_);
    }
    learnModels(seen);
    if (!models_[0].mean.found) {
        return Status::error("camshift: CamShift found no pattern in the reference frames");
    }
    return Status::ok();
}

void CamShiftDetector::decide(const cv::Mat& frame, cv::Point2f s, detail::Stopwatch& clock,
                             Detection& d)
{
    probability(frame);
    measure(s, now_);
    clock.lap(d, "camshift");
    const cv::Point roiOrigin = stage_.roi().tl();
    double worst = 0.0;
    cv::Rect2d region;
    std::vector<std::uint8_t>& deformed = deformedNow_;
    deformed.assign(models_.size(), 0);
    for (size_t i = 0; i < models_.size(); ++i) {
        const double sc = score(models_[i], now_[i]);
        worst = std::max(worst, sc);
        deformed[i] = sc >= 1.0 ? 1 : 0;
        if (sc >= 1.0 && i > 0) {
            const cv::Rect2d t = tiles_.tile(static_cast<int>(i) - 1) + cv::Point2d(s.x, s.y);
            region = region.area() > 0.0 ? (region | t) : t;
        }
    }
    settle(d, worst, continuesLastFrame(deformed));
    std::swap(lastDeformed_, deformedNow_);
    const cv::Rect frameArea(0, 0, frame.cols, frame.rows);
    if (d.obstacle) {
        if (region.area() <= 0.0) {
            region = cv::Rect2d(whole_) + cv::Point2d(s.x, s.y);
        }
        const cv::Rect r = (cv::Rect(region) + roiOrigin) & frameArea;
        d.kind = detail::kindIn(stage_, r, s);
        d.regions.emplace_back(r);
        d.side = detail::sideOf(static_cast<float>(r.x) + 0.5F * static_cast<float>(r.width),
                                stage_.patternBox());
    }
    const Features& whole = now_[0];
    d.pose.center = whole.box.center + cv::Point2f(roiOrigin);
    d.pose.size = whole.box.size;
    d.pose.angleDeg = whole.box.angle;
    d.pose.shift = s;
}

}  // namespace

std::unique_ptr<Detector> createCamShiftDetector()
{
    return std::make_unique<CamShiftDetector>();
}

}  // namespace activelight::vision
