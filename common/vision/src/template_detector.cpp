// The template-matching detector (thesis 4.2.2): the segmented frame is
// matched (cv::matchTemplate, selectable measure) against the flat-ground
// reference pattern; a drop of the match score, or a cell of the aligned
// difference image beyond what calibration saw, flags and locates the obstacle.
// Over a search window of few offsets the measure is computed directly at
// each offset (template_match.h) instead of by matchTemplate's DFT.
#include "detectors.h"
#include "template_match.h"
#include "thesis_detector.h"

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace activelight::vision {

namespace detail {

namespace {

constexpr int kMatchLanes = 16;  // pixels per SIMD step of the cross-correlation
// Largest result for which the direct computation is used (measured, see
// docs/vision.md: below it, fewer instructions than matchTemplate's DFT).
constexpr int kDirectMatchMaxPositions = 256;

int paddedWidth(int width)
{
    return (width + kMatchLanes - 1) / kMatchLanes * kMatchLanes;
}

// Sum over the template's rows of the products of a template row and the
// image row below it, from image column x0: exact. The template is the
// matcher's layout (template_match.h): with SIMD, per 16 columns the 8 even
// then the 8 odd pixels as 16-bit values, so one 16-byte load of the image
// is split into its even and odd pixels by a mask and a shift and each half
// meets its template half in one multiply-add; without, the plain 8-bit
// rows. Rows are a multiple of 16 pixels; the image rows hold at least
// x0 + that many readable bytes.
std::uint64_t crossAt(const cv::Mat& templ, const cv::Mat& image, int x0, int y0)
{
    const int rows = templ.rows;
    std::uint64_t total = 0;
#if CV_SIMD128
    const int width = templ.cols;  // 16-bit values: one per pixel
    // One step adds at most 4 x 255 x 255 to a 32-bit lane, and the four
    // lanes are summed in 32 bits: flush before 2^32 / (4 x 260100) = 4128
    // steps.
    constexpr int kFlushSteps = 4096;
    const cv::v_uint16x8 lowByte = cv::v_setall_u16(0x00FF);
    cv::v_uint32x4 acc = cv::v_setzero_u32();
    int steps = 0;
    for (int r = 0; r < rows; ++r) {
        const std::int16_t* t = templ.ptr<std::int16_t>(r);
        const std::uint8_t* p = image.ptr<std::uint8_t>(y0 + r) + x0;
        for (int x = 0; x < width;) {
            const int end = std::min(width, x + (kFlushSteps - steps) * kMatchLanes);
            steps += (end - x) / kMatchLanes;
            for (; x < end; x += kMatchLanes) {
                const cv::v_uint16x8 px = cv::v_reinterpret_as_u16(cv::v_load(p + x));
                const cv::v_int16x8 even = cv::v_reinterpret_as_s16(px & lowByte);
                const cv::v_int16x8 odd = cv::v_reinterpret_as_s16(px >> 8);
                // Each pair sum is at most 2 x 255 x 255: positive in 32 bits.
                acc += cv::v_reinterpret_as_u32(cv::v_dotprod(even, cv::v_load(t + x)) +
                                                cv::v_dotprod(odd, cv::v_load(t + x + 8)));
            }
            if (steps == kFlushSteps) {
                total += cv::v_reduce_sum(acc);
                acc = cv::v_setzero_u32();
                steps = 0;
            }
        }
    }
    total += cv::v_reduce_sum(acc);
#else
    const int width = templ.cols;
    for (int r = 0; r < rows; ++r) {
        const std::uint8_t* t = templ.ptr<std::uint8_t>(r);
        const std::uint8_t* p = image.ptr<std::uint8_t>(y0 + r) + x0;
        std::uint64_t row = 0;
        for (int x = 0; x < width; ++x) {
            row += static_cast<std::uint64_t>(t[x]) * p[x];
        }
        total += row;
    }
#endif
    return total;
}

}  // namespace

void DirectTemplateMatcher::setTemplate(const cv::Mat& templ8)
{
    CV_Assert(templ8.type() == CV_8UC1 && !templ8.empty());
    size_ = templ8.size();
    const int width = paddedWidth(size_.width);
#if CV_SIMD128
    // Per 16 columns: the even pixels, then the odd ones, 16 bits each.
    templ_ = cv::Mat::zeros(size_.height, width, CV_16SC1);
    for (int r = 0; r < size_.height; ++r) {
        const std::uint8_t* t = templ8.ptr<std::uint8_t>(r);
        std::int16_t* out = templ_.ptr<std::int16_t>(r);
        for (int x = 0; x < size_.width; ++x) {
            const int base = x / kMatchLanes * kMatchLanes;
            const int lane = x % kMatchLanes;
            out[base + (lane % 2) * (kMatchLanes / 2) + lane / 2] = t[x];
        }
    }
#else
    templ_ = cv::Mat::zeros(size_.height, width, CV_8UC1);
    templ8.copyTo(templ_(cv::Rect(cv::Point(), size_)));
#endif
    sumT_ = 0;
    sumT2_ = 0;
    for (int r = 0; r < templ8.rows; ++r) {
        const std::uint8_t* t = templ8.ptr<std::uint8_t>(r);
        for (int x = 0; x < templ8.cols; ++x) {
            sumT_ += t[x];
            sumT2_ += static_cast<std::int64_t>(t[x]) * t[x];
        }
    }
}

void DirectTemplateMatcher::match(const cv::Mat& image8, int method, cv::Mat& result)
{
    CV_Assert(image8.type() == CV_8UC1 && !templ_.empty());
    CV_Assert(image8.cols >= size_.width && image8.rows >= size_.height);
    CV_Assert(method == cv::TM_SQDIFF_NORMED || method == cv::TM_CCORR_NORMED ||
              method == cv::TM_CCOEFF_NORMED);
    const cv::Size out(image8.cols - size_.width + 1, image8.rows - size_.height + 1);
    result.create(out, CV_32F);
    const auto n = static_cast<std::int64_t>(size_.area());
    const bool ccoeff = method == cv::TM_CCOEFF_NORMED;
    const bool sq = method == cv::TM_SQDIFF_NORMED;
    // The template's spread times n (exact); a constant template matches
    // everything equally well under ccoeff_normed (matchTemplate: all 1).
    const std::int64_t templVarN = n * sumT2_ - sumT_ * sumT_;
    if (ccoeff && templVarN == 0) {
        result.setTo(cv::Scalar::all(1.0));
        return;
    }
    const double nd = static_cast<double>(n);
    const double templNorm = std::sqrt(ccoeff ? static_cast<double>(templVarN) / nd
                                              : static_cast<double>(sumT2_));

    // The template's reads run up to 15 columns past the image: zeros there.
    const int padded = templ_.cols - size_.width + image8.cols;
    if (image_.rows != image8.rows || image_.cols != padded) {
        image_.create(image8.rows, padded, CV_8UC1);
    }
    image_.setTo(cv::Scalar::all(0));
    image8.copyTo(image_(cv::Rect(0, 0, image8.cols, image8.rows)));
    cv::integral(image8, sum_, sqsum_, CV_32S, CV_64F);

    for (int y = 0; y < out.height; ++y) {
        float* row = result.ptr<float>(y);
        const int* s0 = sum_.ptr<int>(y);
        const int* s1 = sum_.ptr<int>(y + size_.height);
        const double* q0 = sqsum_.ptr<double>(y);
        const double* q1 = sqsum_.ptr<double>(y + size_.height);
        for (int x = 0; x < out.width; ++x) {
            const int xe = x + size_.width;
            const std::int64_t sumI = static_cast<std::int64_t>(s1[xe]) - s1[x] - s0[xe] + s0[x];
            // Sums of squares below 2^53: exact in double.
            const auto sumI2 = static_cast<std::int64_t>(q1[xe] - q1[x] - q0[xe] + q0[x]);
            const auto cross = static_cast<std::int64_t>(crossAt(templ_, image_, x, y));
            double num = 0.0;
            double wnd = 0.0;  // the window's energy (about its mean for ccoeff)
            if (ccoeff) {
                num = static_cast<double>(n * cross - sumI * sumT_) / nd;
                wnd = static_cast<double>(n * sumI2 - sumI * sumI) / nd;
            } else {
                num = sq ? static_cast<double>(std::max<std::int64_t>(sumI2 - 2 * cross + sumT2_, 0))
                         : static_cast<double>(cross);
                wnd = static_cast<double>(sumI2);
            }
            // matchTemplate's normalisation, with its rules for a window or
            // template without energy and for rounding just past +-1.
            const double t = std::sqrt(std::max(wnd, 0.0)) * templNorm;
            if (std::abs(num) < t) {
                num /= t;
            } else if (std::abs(num) < t * 1.125) {
                num = num > 0.0 ? 1.0 : -1.0;
            } else {
                num = sq ? 1.0 : 0.0;
            }
            row[x] = static_cast<float>(num);
        }
    }
}

bool DirectTemplateMatcher::cheaperThanDft(cv::Size image, cv::Size templ)
{
    const int positions = (image.width - templ.width + 1) * (image.height - templ.height + 1);
    return positions > 0 && positions <= kDirectMatchMaxPositions;
}

}  // namespace detail

namespace {

struct TemplateParams {
    SegmentationParams segment = [] {
        SegmentationParams s;
        s.method = "rgb";
        return s;
    }();
    detail::CommonParams common;
    std::string measure = "ccoeff_normed";  // template.measure
    double blur = 0.3;           // template.blur: Gaussian sigma, spot spacings
    double search = 0.35;        // template.search: search radius, spot spacings
    double scoreChange = 6.0;    // template.score_change: x calibration variation
    double minScoreDrop = 0.08;  // template.min_score_drop
    int cells = 8;               // template.cells: disparity grid per side
    double cellChange = 6.0;     // template.cell_change: x calibration variation
    double minCellChange = 0.25; // template.min_cell_change: of the cell's reference laser
};

const detail::ParamTable<TemplateParams>& templateTable()
{
    static const detail::ParamTable<TemplateParams> table = [] {
        using namespace detail;
        ParamTable<TemplateParams> t;
        addSegmentationParams(t, [](TemplateParams& p) -> auto& { return p.segment; });
        addCommonParams(t, [](TemplateParams& p) -> auto& { return p.common; });
        const std::string g = "Detector";
        t.add(choice("template.measure", g, "Match measure",
                     {"sqdiff_normed", "ccorr_normed", "ccoeff_normed"},
                     "cv::matchTemplate correlation measure"),
              [](TemplateParams& p) -> auto& { return p.measure; });
        t.add(number("template.blur", g, "Blur", 0.0, 1.0, 0.05, "spacings",
                     "Gaussian blur of masks before matching, in spot spacings"),
              [](TemplateParams& p) -> auto& { return p.blur; });
        t.add(number("template.search", g, "Search radius", 0.0, 2.0, 0.05, "spacings",
                     "how far around the expected position the template is matched"),
              [](TemplateParams& p) -> auto& { return p.search; });
        t.add(number("template.score_change", g, "Score drop", 1.0, 50.0, 0.5, "x calib",
                     "flag when the match score drops by this many times its calibration "
                     "variation"),
              [](TemplateParams& p) -> auto& { return p.scoreChange; });
        t.add(number("template.min_score_drop", g, "Min score drop", 0.005, 1.0, 0.005, "",
                     "smallest match score drop flagged"),
              [](TemplateParams& p) -> auto& { return p.minScoreDrop; });
        t.add(integer("template.cells", g, "Cells", 1, 16, "per side",
                      "grid over the pattern in which disparity is located"),
              [](TemplateParams& p) -> auto& { return p.cells; });
        t.add(number("template.cell_change", g, "Cell disparity", 1.0, 50.0, 0.5, "x calib",
                     "flag a cell whose disparity exceeds this many times its calibration "
                     "variation"),
              [](TemplateParams& p) -> auto& { return p.cellChange; });
        t.add(number("template.min_cell_change", g, "Min cell disparity", 0.05, 2.0, 0.05, "",
                     "smallest cell disparity flagged, relative to the cell's laser"),
              [](TemplateParams& p) -> auto& { return p.minCellChange; });
        return t;
    }();
    return table;
}

class TemplateDetector final : public detail::ThesisDetector<TemplateParams> {
public:
    std::string name() const override { return "template"; }

protected:
    const detail::ParamTable<TemplateParams>& table() const override { return templateTable(); }
    Status learn(std::span<const cv::Mat> frames) override;
    void decide(const cv::Mat& frame, cv::Point2f s, detail::Stopwatch& clock,
                Detection& d) override;

private:
    struct Match {
        double score = 0.0;    // higher is better for every measure
        cv::Point2f offset;    // template position minus reference position, sub-pixel
        bool inside = false;   // the matched pattern lies inside the image
    };
    Match match(cv::Point2f shift);
    // Per-cell disparity of the aligned frame, relative to the cell's laser.
    void cellDisparity(const Match& m);
    int method() const;

    cv::Mat templ8_;     // blurred reference pattern (patternBox), 8-bit for matching
    cv::Mat templ_;      // the same, float, for the difference image
    detail::DirectTemplateMatcher direct_;
    cv::Mat blurred_;    // blurred frame mask (search area)
    cv::Rect search_;    // where blurred_ lies in the frame
    cv::Mat aligned_;
    cv::Mat result_;
    cv::Mat diff_;
    cv::Mat cellRef_;    // mean reference laser per cell
    cv::Mat cellNow_;    // disparity per cell, relative
    cv::Mat cellThr_;    // per-cell threshold
    int searchPx_ = 0;
    double sigma_ = 0.0;
    double scoreRef_ = 0.0;
    double scoreThr_ = 0.0;
};

int TemplateDetector::method() const
{
    if (params_.measure == "sqdiff_normed") {
        return cv::TM_SQDIFF_NORMED;
    }
    return params_.measure == "ccorr_normed" ? cv::TM_CCORR_NORMED : cv::TM_CCOEFF_NORMED;
}

TemplateDetector::Match TemplateDetector::match(cv::Point2f shift)
{
    const cv::Rect box = stage_.patternBox();
    const cv::Point s(cvRound(shift.x), cvRound(shift.y));
    const cv::Rect frameArea(0, 0, stage_.frameSize().width, stage_.frameSize().height);
    cv::Rect search(box.x + s.x - searchPx_, box.y + s.y - searchPx_,
                    box.width + 2 * searchPx_, box.height + 2 * searchPx_);
    search &= frameArea;
    Match m;
    m.score = method() == cv::TM_SQDIFF_NORMED ? -1.0 : 0.0;
    if (search.width < templ8_.cols || search.height < templ8_.rows) {
        return m;  // the pattern left the image
    }
    if (sigma_ > 0.0) {
        cv::GaussianBlur(stage_.mask()(search), blurred_, cv::Size(), sigma_);
    } else {
        stage_.mask()(search).copyTo(blurred_);
    }
    if (detail::DirectTemplateMatcher::cheaperThanDft(blurred_.size(), templ8_.size())) {
        direct_.match(blurred_, method(), result_);
    } else {
        cv::matchTemplate(blurred_, templ8_, result_, method());
    }
    double minV = 0.0;
    double maxV = 0.0;
    cv::Point minL;
    cv::Point maxL;
    cv::minMaxLoc(result_, &minV, &maxV, &minL, &maxL);
    const bool sq = method() == cv::TM_SQDIFF_NORMED;
    const cv::Point best = sq ? minL : maxL;
    m.score = sq ? -minV : maxV;
    // Sub-pixel peak: a parabola through the best score and its neighbours.
    const auto refine = [&](float a, float b, float c) {
        const float den = a - 2.0F * b + c;
        return std::abs(den) > 1e-9F ? std::clamp(0.5F * (a - c) / den, -0.5F, 0.5F) : 0.0F;
    };
    cv::Point2f sub(0.0F, 0.0F);
    const auto at = [&](int x, int y) { return result_.at<float>(y, x) * (sq ? -1.0F : 1.0F); };
    if (best.x > 0 && best.x + 1 < result_.cols) {
        sub.x = refine(at(best.x - 1, best.y), at(best.x, best.y), at(best.x + 1, best.y));
    }
    if (best.y > 0 && best.y + 1 < result_.rows) {
        sub.y = refine(at(best.x, best.y - 1), at(best.x, best.y), at(best.x, best.y + 1));
    }
    search_ = search;
    m.offset = cv::Point2f(search.tl() + best - box.tl()) + sub;
    m.inside = true;
    return m;
}

void TemplateDetector::cellDisparity(const Match& m)
{
    if (!m.inside) {
        cellNow_ = cv::Mat(cellRef_.size(), CV_32F, cv::Scalar(1.0));
        return;
    }
    // The blurred frame resampled at the sub-pixel match position.
    const cv::Rect box = stage_.patternBox();
    const cv::Point2f centre(static_cast<float>(box.x - search_.x) + m.offset.x + 0.5F * static_cast<float>(box.width - 1),
                             static_cast<float>(box.y - search_.y) + m.offset.y + 0.5F * static_cast<float>(box.height - 1));
    cv::getRectSubPix(blurred_, box.size(), centre, aligned_, CV_32F);
    cv::absdiff(aligned_, templ_, diff_);
    cv::resize(diff_, cellNow_, cellRef_.size(), 0, 0, cv::INTER_AREA);
    cv::divide(cellNow_, cellRef_, cellNow_);
}

Status TemplateDetector::learn(std::span<const cv::Mat> frames)
{
    const cv::Rect box = stage_.patternBox();
    const float spacing = std::max(2.0F, stage_.spotSpacing());
    sigma_ = params_.blur * spacing;
    searchPx_ = static_cast<int>(std::lround(params_.search * spacing));
    if (sigma_ > 0.0) {
        cv::GaussianBlur(stage_.referenceMask()(box), templ8_, cv::Size(), sigma_);
    } else {
        templ8_ = stage_.referenceMask()(box).clone();
    }
    templ8_.convertTo(templ_, CV_32F);
    direct_.setTemplate(templ8_);
    // Mean laser per cell, with a floor so empty cells are not divided by zero:
    // a cell with no reference laser measures new laser against the average cell.
    const int n = std::min({params_.cells, box.width, box.height});
    cv::resize(templ_, cellRef_, cv::Size(n, n), 0, 0, cv::INTER_AREA);
    cellRef_.convertTo(cellRef_, CV_32F);
    const double avg = std::max(1.0, cv::mean(cellRef_)[0]);
    cv::max(cellRef_, avg * 0.5, cellRef_);

    std::vector<double> scores;
    std::vector<cv::Mat> cells;
    for (const auto& f : frames) {
        stage_.segment(f);
        const Match m = match(stage_.shift());
        scores.push_back(m.score);
        cellDisparity(m);
        cells.push_back(cellNow_.clone());
    }
    const auto st = detail::statsOf(scores);
    scoreRef_ = st.mean;
    std::vector<double> drops;
    for (double sc : scores) {
        drops.push_back(std::max(0.0, scoreRef_ - sc));
    }
    scoreThr_ = detail::relativeThreshold(params_.scoreChange, {0.0, detail::statsOf(drops).mean},
                                          params_.minScoreDrop);
    // Per cell: mean disparity seen in calibration (JPEG noise, speckle) plus
    // k times its spread.
    cv::Mat mean = cv::Mat::zeros(cellRef_.size(), CV_32F);
    for (const auto& c : cells) {
        mean += c;
    }
    mean /= static_cast<double>(cells.size());
    cv::Mat spread = cv::Mat::zeros(cellRef_.size(), CV_32F);
    for (const auto& c : cells) {
        cv::Mat dev;
        cv::absdiff(c, mean, dev);
        spread += dev;
    }
    spread /= static_cast<double>(cells.size());
    cellThr_ = mean + cv::max(spread * params_.cellChange, params_.minCellChange);
    return Status::ok();
}

void TemplateDetector::decide(const cv::Mat& frame, cv::Point2f s, detail::Stopwatch& clock,
                             Detection& d)
{
    const Match m = match(s);
    clock.lap(d, "match");
    cellDisparity(m);
    const cv::Rect box = stage_.patternBox();
    const double drop = std::max(0.0, scoreRef_ - m.score);
    double worst = drop / scoreThr_;
    cv::Rect region;
    const int n = cellRef_.rows;
    for (int y = 0; y < n; ++y) {
        for (int x = 0; x < cellRef_.cols; ++x) {
            const double sc = cellNow_.at<float>(y, x) / cellThr_.at<float>(y, x);
            worst = std::max(worst, sc);
            if (sc >= 1.0) {
                region |= cv::Rect(box.x + cvRound(m.offset.x) + box.width * x / cellRef_.cols,
                                   box.y + cvRound(m.offset.y) + box.height * y / n,
                                   box.width / cellRef_.cols + 1, box.height / n + 1);
            }
        }
    }
    clock.lap(d, "locate");
    settle(d, worst);
    const cv::Rect frameArea(0, 0, frame.cols, frame.rows);
    if (d.obstacle) {
        if (region.empty()) {
            region = box + cv::Point(cvRound(m.offset.x), cvRound(m.offset.y));
        }
        region &= frameArea;
        d.kind = detail::kindIn(stage_, region, m.offset);
        d.regions.emplace_back(region);
        d.side = detail::sideOf(static_cast<float>(region.x) + 0.5F * region.width, box);
    }
    detail::setShiftedPatternPose(d, box, m.offset);
}

}  // namespace

std::unique_ptr<Detector> createTemplateDetector()
{
    return std::make_unique<TemplateDetector>();
}

}  // namespace activelight::vision
