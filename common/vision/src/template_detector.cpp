// The template-matching detector (thesis 4.2.2): the segmented frame is
// matched (cv::matchTemplate, selectable measure) against the flat-ground
// reference pattern; a drop of the match score, or a cell of the aligned
// difference image beyond what calibration saw, flags and locates the obstacle.
#include "detectors.h"
#include "thesis_detector.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace activelight::vision {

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
    cv::matchTemplate(blurred_, templ8_, result_, method());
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
