// The five laser segmentation methods, their parameter table and factory.
#include "activelight/vision/segmentation.h"

#include "hsv_pixel.h"
#include "segmentation_params.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>

namespace activelight::vision {

namespace {

const detail::ParamTable<SegmentationParams>& segmentationTable()
{
    static const detail::ParamTable<SegmentationParams> table = [] {
        detail::ParamTable<SegmentationParams> t;
        detail::addSegmentationParams(t, [](SegmentationParams& p) -> SegmentationParams& {
            return p;
        });
        return t;
    }();
    return table;
}

cv::Rect clipped(cv::Rect roi, const cv::Size& size)
{
    return roi & cv::Rect(0, 0, size.width, size.height);
}

void ensureMask(cv::Mat& mask, const cv::Size& size)
{
    if (mask.size() != size || mask.type() != CV_8UC1) {
        mask.create(size, CV_8UC1);
        mask.setTo(0);
    }
}

// Shared by the colour methods: saturated cores look white or pale pink
// (brightest channel >= whiteMin, colour washed out); those within `reach` px
// of a laser-coloured pixel are laser too.
class WhiteCores {
public:
    void apply(const SegmentationParams& p, const cv::Mat& bgr, cv::Mat& mask)
    {
        if (!p.whiteCores) {
            return;
        }
        white_.create(bgr.size(), CV_8UC1);
        const int level = p.whiteMin;
        bool any = false;
        for (int y = 0; y < bgr.rows; ++y) {
            const std::uint8_t* px = bgr.ptr<std::uint8_t>(y);
            std::uint8_t* o = white_.ptr<std::uint8_t>(y);
            for (int x = 0; x < bgr.cols; ++x) {
                const int v = std::max({px[3 * x], px[3 * x + 1], px[3 * x + 2]});
                o[x] = v >= level ? 255 : 0;
                any = any || v >= level;
            }
        }
        if (any) {
            grow(p, mask);
        }
    }

    // For callers that found the white pixels themselves (into white()).
    cv::Mat& white(cv::Size size)
    {
        white_.create(size, CV_8UC1);
        return white_;
    }
    void grow(const SegmentationParams& p, cv::Mat& mask)
    {
        const int k = 2 * p.whiteReach + 1;
        cv::dilate(mask, near_, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)));
        cv::bitwise_and(white_, near_, white_);
        cv::bitwise_or(mask, white_, mask);
    }

private:
    cv::Mat white_;
    cv::Mat near_;
};

// Hue range with wrap-around through 0 (red sits on both ends of 0..179).
void hueRange(const SegmentationParams& p, const cv::Mat& hsv, cv::Mat& out, cv::Mat& scratch)
{
    const double s = p.satMin;
    const double v = p.valMin;
    if (p.hueLow <= p.hueHigh) {
        cv::inRange(hsv, cv::Scalar(p.hueLow, s, v), cv::Scalar(p.hueHigh, 255, 255), out);
        return;
    }
    cv::inRange(hsv, cv::Scalar(p.hueLow, s, v), cv::Scalar(179, 255, 255), out);
    cv::inRange(hsv, cv::Scalar(0, s, v), cv::Scalar(p.hueHigh, 255, 255), scratch);
    cv::bitwise_or(out, scratch, out);
}

class SegmenterBase : public Segmenter {
public:
    explicit SegmenterBase(SegmentationParams p) : params_(std::move(p)) {}
    std::string name() const override { return params_.method; }
    Status learn(std::span<const cv::Mat> /*referenceFrames*/) override { return Status::ok(); }
    const cv::Mat& lastHsv() const override { return hsv_; }

    void segment(const cv::Mat& frameBgr, cv::Rect roi, cv::Mat& mask) override
    {
        ensureMask(mask, frameBgr.size());
        const cv::Rect r = clipped(roi, frameBgr.size());
        if (r.empty() || frameBgr.type() != CV_8UC3) {
            return;
        }
        cv::Mat out = mask(r);
        segmentRoi(frameBgr(r), out);
    }

protected:
    virtual void segmentRoi(const cv::Mat& bgr, cv::Mat& out) = 0;

    SegmentationParams params_;
    cv::Mat hsv_;
    cv::Mat scratch_;
    WhiteCores white_;
};

class ThresholdSegmenter final : public SegmenterBase {
public:
    using SegmenterBase::SegmenterBase;

    Status learn(std::span<const cv::Mat> frames) override
    {
        if (!params_.thresholdAuto || frames.empty()) {
            return Status::ok();
        }
        // Otsu per frame, median over frames: robust to one odd frame.
        std::vector<double> levels;
        for (const auto& f : frames) {
            if (f.type() != CV_8UC3 || f.empty()) {
                return Status::error("threshold segmentation: reference frames must be BGR 8UC3");
            }
            cv::extractChannel(f, red_, 2);
            levels.push_back(cv::threshold(red_, scratch_, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU));
        }
        std::nth_element(levels.begin(), levels.begin() + static_cast<long>(levels.size() / 2),
                         levels.end());
        learned_ = std::clamp(levels[levels.size() / 2] + params_.thresholdMargin, 0.0, 254.0);
        return Status::ok();
    }

private:
    void segmentRoi(const cv::Mat& bgr, cv::Mat& out) override
    {
        const double level = params_.thresholdAuto && learned_ >= 0.0 ? learned_
                                                                       : params_.thresholdLevel;
        cv::extractChannel(bgr, red_, 2);
        cv::threshold(red_, out, level, 255, cv::THRESH_BINARY);
    }

    cv::Mat red_;
    double learned_ = -1.0;
};

class AdaptiveSegmenter final : public SegmenterBase {
public:
    using SegmenterBase::SegmenterBase;

private:
    void segmentRoi(const cv::Mat& bgr, cv::Mat& out) override
    {
        cv::extractChannel(bgr, red_, 2);
        cv::adaptiveThreshold(red_, out, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY,
                              params_.adaptiveBlock, -params_.adaptiveC);
    }

    cv::Mat red_;
};

class RgbSegmenter final : public SegmenterBase {
public:
    using SegmenterBase::SegmenterBase;

private:
    void segmentRoi(const cv::Mat& bgr, cv::Mat& out) override
    {
        // Fixed point (x256) keeps the inner loop integer and vectorisable.
        const int u = static_cast<int>(params_.rgbU * 256.0 + 0.5);
        const int v = static_cast<int>(params_.rgbV * 256.0 + 0.5);
        const int minRed = params_.rgbMinRed;
        for (int y = 0; y < bgr.rows; ++y) {
            const std::uint8_t* px = bgr.ptr<std::uint8_t>(y);
            std::uint8_t* o = out.ptr<std::uint8_t>(y);
            for (int x = 0; x < bgr.cols; ++x) {
                const int b = px[3 * x];
                const int g = px[3 * x + 1];
                const int r = px[3 * x + 2];
                const bool laser = r >= minRed && (r << 8) > u * b && (r << 8) > v * g;
                o[x] = laser ? 255 : 0;
            }
        }
        white_.apply(params_, bgr, out);
    }
};

class HsvSegmenter final : public SegmenterBase {
public:
    using SegmenterBase::SegmenterBase;

private:
    // One pass, no HSV image: most pixels fail the value floor before their
    // hue is computed. Same integer HSV as cv::cvtColor, so the same mask.
    void segmentRoi(const cv::Mat& bgr, cv::Mat& out) override
    {
        const detail::HsvPixel& hsv = detail::HsvPixel::instance();
        const SegmentationParams& p = params_;
        const bool wrap = p.hueLow > p.hueHigh;
        const int whiteLevel = p.whiteCores ? p.whiteMin : 256;
        cv::Mat& white = white_.white(bgr.size());
        bool anyWhite = false;
        for (int y = 0; y < bgr.rows; ++y) {
            const std::uint8_t* px = bgr.ptr<std::uint8_t>(y);
            std::uint8_t* o = out.ptr<std::uint8_t>(y);
            std::uint8_t* w = white.ptr<std::uint8_t>(y);
            for (int x = 0; x < bgr.cols; ++x, px += 3) {
                const int b = px[0];
                const int g = px[1];
                const int r = px[2];
                const int v = std::max({b, g, r});
                w[x] = v >= whiteLevel ? 255 : 0;
                anyWhite = anyWhite || v >= whiteLevel;
                bool laser = false;
                if (v >= p.valMin) {
                    const int diff = v - std::min({b, g, r});
                    if (hsv.saturation(v, diff) >= p.satMin) {
                        const int h = hsv.hue(b, g, r, v, diff);
                        laser = wrap ? (h >= p.hueLow || h <= p.hueHigh)
                                     : (h >= p.hueLow && h <= p.hueHigh);
                    }
                }
                o[x] = laser ? 255 : 0;
            }
        }
        if (anyWhite) {
            white_.grow(p, out);
        }
    }
};

class BackProjectSegmenter final : public SegmenterBase {
public:
    using SegmenterBase::SegmenterBase;

    Status learn(std::span<const cv::Mat> frames) override;

private:
    void segmentRoi(const cv::Mat& bgr, cv::Mat& out) override
    {
        cv::cvtColor(bgr, hsv_, cv::COLOR_BGR2HSV);
        if (ratio_.empty()) {
            hueRange(params_, hsv_, out, scratch_);  // nothing learned yet: the hsv rule
        } else {
            const std::array<int, 2> channels{0, 1};
            const std::array<float, 2> hueSpan{0.0F, 180.0F};
            const std::array<float, 2> satSpan{0.0F, 256.0F};
            std::array<const float*, 2> ranges{hueSpan.data(), satSpan.data()};
            cv::calcBackProject(&hsv_, 1, channels.data(), ratio_, prob_, ranges.data());
            cv::inRange(hsv_, cv::Scalar(0, 0, params_.valMin), cv::Scalar(179, 255, 255),
                        scratch_);
            cv::threshold(prob_, out, params_.bpThreshold - 1, 255, cv::THRESH_BINARY);
            cv::bitwise_and(out, scratch_, out);
        }
        white_.apply(params_, bgr, out);
    }

    cv::Mat ratio_;
    cv::Mat prob_;
};

Status BackProjectSegmenter::learn(std::span<const cv::Mat> frames)
{
    const std::array<int, 2> channels{0, 1};
    const std::array<int, 2> bins{params_.bpHueBins, params_.bpSatBins};
    const std::array<float, 2> hueSpan{0.0F, 180.0F};
    const std::array<float, 2> satSpan{0.0F, 256.0F};
    std::array<const float*, 2> ranges{hueSpan.data(), satSpan.data()};
    cv::Mat laserHist;
    cv::Mat allHist;
    cv::Mat seeds;
    cv::Mat bright;
    for (const auto& f : frames) {
        if (f.type() != CV_8UC3 || f.empty()) {
            return Status::error("backproject segmentation: reference frames must be BGR 8UC3");
        }
        cv::cvtColor(f, hsv_, cv::COLOR_BGR2HSV);
        hueRange(params_, hsv_, seeds, scratch_);
        cv::inRange(hsv_, cv::Scalar(0, 0, params_.valMin), cv::Scalar(179, 255, 255), bright);
        cv::calcHist(&hsv_, 1, channels.data(), seeds, laserHist, 2, bins.data(), ranges.data(),
                     true, !laserHist.empty());
        cv::calcHist(&hsv_, 1, channels.data(), bright, allHist, 2, bins.data(), ranges.data(),
                     true, !allHist.empty());
    }
    if (laserHist.empty() || cv::sum(laserHist)[0] <= 0.0) {
        ratio_.release();
        return Status::error(
            "backproject segmentation: no laser-coloured pixels in the reference frames "
            "(check segment.hsv.* ranges)");
    }
    // P(laser | hue, sat) = laser count / all count, scaled to 0..255.
    ratio_.create(laserHist.size(), CV_32F);
    for (int i = 0; i < laserHist.rows; ++i) {
        for (int j = 0; j < laserHist.cols; ++j) {
            const float all = allHist.at<float>(i, j);
            ratio_.at<float>(i, j) = all > 0.0F ? 255.0F * laserHist.at<float>(i, j) / all : 0.0F;
        }
    }
    return Status::ok();
}

// Laser light added to the ground raises red above green and blue more than
// the ground's own colour does nearby, whatever the ambient light: the
// redness is compared with the ground's nearby (its lowest redness over the
// window, which the spots between the gaps do not raise, so the result does
// not depend on how dense the pattern is there), and the margin is a
// multiple of the noise the reference frames show (robust: median and
// median absolute deviation over all their pixels, mostly ground).
class ContrastSegmenter final : public SegmenterBase {
public:
    using SegmenterBase::SegmenterBase;

    Status learn(std::span<const cv::Mat> frames) override
    {
        std::array<double, 512> hist{};  // score + 256
        double total = 0.0;
        for (const auto& f : frames) {
            if (f.type() != CV_8UC3 || f.empty()) {
                return Status::error("contrast segmentation: reference frames must be BGR 8UC3");
            }
            score(f);
            for (int y = 0; y < score_.rows; ++y) {
                const std::int16_t* row = score_.ptr<std::int16_t>(y);
                for (int x = 0; x < score_.cols; ++x) {
                    const int bin = std::clamp(row[x] + 256, 0, 511);
                    hist[static_cast<size_t>(bin)] += 1.0;
                }
            }
            total += static_cast<double>(score_.total());
        }
        if (total <= 0.0) {
            return Status::ok();
        }
        const auto quantile = [&](const std::array<double, 512>& h, double q) {
            double seen = 0.0;
            for (size_t i = 0; i < h.size(); ++i) {
                seen += h[i];
                if (seen >= q * total) {
                    return static_cast<double>(i);
                }
            }
            return static_cast<double>(h.size() - 1);
        };
        const double median = quantile(hist, 0.5);
        std::array<double, 512> dev{};
        for (size_t i = 0; i < hist.size(); ++i) {
            const auto d = static_cast<size_t>(std::abs(static_cast<double>(i) - median));
            dev[std::min<size_t>(d, 511)] += hist[i];
        }
        // At least one grey level of noise: JPEG can flatten the ground
        // completely, and a zero spread would make every speck laser.
        const double sigma = std::max(1.0, 1.4826 * quantile(dev, 0.5));
        level_ = (median - 256.0) + params_.contrastK * sigma;
        learned_ = true;
        return Status::ok();
    }

private:
    void segmentRoi(const cv::Mat& bgr, cv::Mat& out) override
    {
        const bool anyWhite = score(bgr, params_.whiteCores ? &white_.white(bgr.size()) : nullptr);
        // Before learning: assume two grey levels of noise around zero.
        const double level = learned_ ? level_ : 2.0 * params_.contrastK;
        cv::compare(score_, level, out, cv::CMP_GT);
        if (anyWhite) {
            white_.grow(params_, out);
        }
    }

    // Redness minus the ground's redness nearby (16-bit, the image's size);
    // with `white`, also marks saturated pixels there (true when any).
    bool score(const cv::Mat& bgr, cv::Mat* white = nullptr)
    {
        red_.create(bgr.size(), CV_16S);
        // The 8-bit redness is padded to whole SIMD steps (below).
        const int padded = (bgr.cols + 15) / 16 * 16;
        red8_.create(bgr.rows, padded, CV_8U);
        const int whiteLevel = params_.whiteMin;
        int anyWhite = 0;
        for (int y = 0; y < bgr.rows; ++y) {
            const std::uint8_t* px = bgr.ptr<std::uint8_t>(y);
            std::int16_t* o = red_.ptr<std::int16_t>(y);
            std::uint8_t* o8 = red8_.ptr<std::uint8_t>(y);
            std::uint8_t* w = white != nullptr ? white->ptr<std::uint8_t>(y) : nullptr;
            int x = 0;
#if CV_SIMD128
            // 16 pixels at a time, the same arithmetic as the scalar loop below.
            const cv::v_uint8x16 level = cv::v_setall_u8(static_cast<std::uint8_t>(whiteLevel));
            cv::v_uint8x16 seen = cv::v_setzero_u8();
            for (; x + 16 <= bgr.cols; x += 16, px += 48) {
                cv::v_uint8x16 b;
                cv::v_uint8x16 g;
                cv::v_uint8x16 r;
                cv::v_load_deinterleave(px, b, g, r);
                const cv::v_uint8x16 gb = cv::v_max(g, b);
                cv::v_uint16x8 rLo;
                cv::v_uint16x8 rHi;
                cv::v_uint16x8 gbLo;
                cv::v_uint16x8 gbHi;
                cv::v_expand(r, rLo, rHi);
                cv::v_expand(gb, gbLo, gbHi);
                cv::v_store(o + x, cv::v_reinterpret_as_s16(rLo) - cv::v_reinterpret_as_s16(gbLo));
                cv::v_store(o + x + 8, cv::v_reinterpret_as_s16(rHi) - cv::v_reinterpret_as_s16(gbHi));
                // 128 + redness, saturated to 0..255 (u8 arithmetic saturates).
                cv::v_store(o8 + x, (cv::v_setall_u8(128) + (r - gb)) - (gb - r));
                if (w != nullptr) {
                    const cv::v_uint8x16 on = cv::v_max(gb, r) >= level;
                    cv::v_store(w + x, on);
                    seen = seen | on;
                }
            }
            anyWhite |= cv::v_check_any(seen) ? 255 : 0;
#endif
            for (; x < bgr.cols; ++x, px += 3) {
                const int gb = std::max(px[0], px[1]);
                o[x] = static_cast<std::int16_t>(px[2] - gb);
                o8[x] = static_cast<std::uint8_t>(std::clamp(px[2] - gb + 128, 0, 255));
                if (w != nullptr) {
                    const int on = std::max<int>(gb, px[2]) >= whiteLevel ? 255 : 0;
                    w[x] = static_cast<std::uint8_t>(on);
                    anyWhite |= on;
                }
            }
        }
        // The opening on the redness clamped to -128..127 (8 bits: twice the
        // pixels per SIMD step of 16). Min and max commute with clamping, so
        // the result is the 16-bit opening clamped: exact wherever it is
        // inside the range. Ground that red, green or blue (an ambient
        // beyond the range somewhere) takes the 16-bit opening.
        //
        // OpenCV's morphology takes twice the time on an image whose width is
        // no multiple of 16 (its leftover columns go one by one), so the
        // 8-bit image is padded to one with copies of its last column, which
        // is what its replicated border holds: the erosion is the same on
        // the real columns. The dilation must see the erosion's last real
        // column replicated, not the erosion of the padding, so that is
        // copied over the padding first: the opening is the same too.
        const int k = params_.contrastBlock;
        const cv::Mat rect = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k));
        const int w = bgr.cols;
        for (int y = 0; y < red8_.rows && w < padded; ++y) {
            std::uint8_t* row = red8_.ptr<std::uint8_t>(y);
            std::memset(row + w, row[w - 1], static_cast<size_t>(padded - w));
        }
        cv::erode(red8_, eroded8_, rect, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
        for (int y = 0; y < eroded8_.rows && w < padded; ++y) {
            std::uint8_t* row = eroded8_.ptr<std::uint8_t>(y);
            std::memset(row + w, row[w - 1], static_cast<size_t>(padded - w));
        }
        cv::dilate(eroded8_, ambient8_, rect, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
        if (!subtractAmbient8()) {
            cv::morphologyEx(red_, ambient_, cv::MORPH_OPEN, rect, cv::Point(-1, -1), 1,
                             cv::BORDER_REPLICATE);
            cv::subtract(red_, ambient_, score_);
        }
        return anyWhite != 0;
    }

    // score_ = red_ - (ambient8_ - 128); false (score_ unfinished) when the
    // 8-bit ambient reached its range's ends somewhere, where it may be clamped.
    bool subtractAmbient8()
    {
        score_.create(red_.size(), CV_16S);
        int clamped = 0;
        for (int y = 0; y < red_.rows; ++y) {
            const std::int16_t* r = red_.ptr<std::int16_t>(y);
            const std::uint8_t* a = ambient8_.ptr<std::uint8_t>(y);
            std::int16_t* o = score_.ptr<std::int16_t>(y);
            int x = 0;
#if CV_SIMD128
            cv::v_uint8x16 ends = cv::v_setzero_u8();
            const cv::v_uint8x16 top = cv::v_setall_u8(255);
            const cv::v_int16x8 bias = cv::v_setall_s16(128);
            for (; x + 16 <= red_.cols; x += 16) {
                const cv::v_uint8x16 amb = cv::v_load(a + x);
                ends = ends | (amb == cv::v_setzero_u8()) | (amb == top);
                cv::v_uint16x8 lo;
                cv::v_uint16x8 hi;
                cv::v_expand(amb, lo, hi);
                cv::v_store(o + x, cv::v_load(r + x) - (cv::v_reinterpret_as_s16(lo) - bias));
                cv::v_store(o + x + 8, cv::v_load(r + x + 8) - (cv::v_reinterpret_as_s16(hi) - bias));
            }
            clamped |= cv::v_check_any(ends) ? 1 : 0;
#endif
            for (; x < red_.cols; ++x) {
                clamped |= a[x] == 0 || a[x] == 255 ? 1 : 0;
                o[x] = static_cast<std::int16_t>(r[x] - (a[x] - 128));
            }
        }
        return clamped == 0;
    }

    cv::Mat red_;
    cv::Mat red8_;      // 128 + redness, clamped to 0..255 (padded to whole SIMD steps)
    cv::Mat eroded8_;   // its erosion
    cv::Mat ambient8_;  // its opening
    cv::Mat ambient_;
    cv::Mat score_;
    double level_ = 0.0;
    bool learned_ = false;
};

}  // namespace

std::vector<std::string> segmenterNames()
{
    return {"threshold", "adaptive", "rgb", "hsv", "backproject", "contrast"};
}

std::vector<ParamDescriptor> describeSegmentationParams(const SegmentationParams& defaults)
{
    auto descriptors = segmentationTable().describe();
    const auto values = segmentationValues(defaults);
    for (auto& d : descriptors) {
        d.defaultValue = values.at(d.name);
    }
    return descriptors;
}

ParamValues segmentationValues(const SegmentationParams& params)
{
    return segmentationTable().values(params);
}

std::vector<ParamError> applySegmentationValues(SegmentationParams& params,
                                                const ParamValues& values)
{
    return segmentationTable().apply(params, values);
}

Expected<std::unique_ptr<Segmenter>> createSegmenter(const SegmentationParams& params)
{
    const std::string& m = params.method;
    std::unique_ptr<Segmenter> s;
    if (m == "threshold") {
        s = std::make_unique<ThresholdSegmenter>(params);
    } else if (m == "adaptive") {
        s = std::make_unique<AdaptiveSegmenter>(params);
    } else if (m == "rgb") {
        s = std::make_unique<RgbSegmenter>(params);
    } else if (m == "hsv") {
        s = std::make_unique<HsvSegmenter>(params);
    } else if (m == "backproject") {
        s = std::make_unique<BackProjectSegmenter>(params);
    } else if (m == "contrast") {
        s = std::make_unique<ContrastSegmenter>(params);
    } else {
        return Status::error("unknown segmentation method '" + m +
                             "' (known: threshold, adaptive, rgb, hsv, backproject, contrast)");
    }
    return s;
}

cv::Mat backgroundSubtracted(const cv::Mat& frameBgr, const cv::Mat& mask)
{
    cv::Mat out(frameBgr.size(), frameBgr.type(), cv::Scalar::all(0));
    if (mask.size() == frameBgr.size()) {
        frameBgr.copyTo(out, mask);
    }
    return out;
}

}  // namespace activelight::vision
