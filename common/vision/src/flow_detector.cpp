// The optical-flow detector (thesis 4.2.4): features of the laser spots
// (goodFeaturesToTrack on the flat-ground reference) are followed into each
// frame with pyramidal Lucas-Kanade flow; a spot whose flow departs from the
// expected flow field learned in calibration (after the vibration shift), a
// spot that vanishes, or a growth of the spots' fitted ellipse flags an obstacle.
#include "detectors.h"
#include "thesis_detector.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace activelight::vision {

namespace {

struct FlowParams {
    // rgb, not contrast: the contrast rule calibrates flow on daylight and
    // neon scenes too, but its speckle there makes LK features deviate on
    // clear ground (docs/results.md, "Segmentation for flow and template").
    SegmentationParams segment = [] {
        SegmentationParams s;
        s.method = "rgb";
        return s;
    }();
    detail::CommonParams common;
    int maxCorners = 400;         // flow.max_corners
    double quality = 0.05;        // flow.quality
    double minDistance = 0.7;     // flow.min_distance: spot spacings
    // The MeanShift shift seeds the flow, so a small window and one pyramid
    // level suffice; larger windows see the neighbouring spots of the
    // periodic lattice and lock onto them.
    double window = 0.7;          // flow.window: LK window, spot spacings
    int levels = 1;               // flow.levels: pyramid levels above the image
    double residualChange = 6.0;  // flow.residual_change: x calibration variation
    double minResidual = 0.3;     // flow.min_residual: spot spacings
    int minPoints = 3;            // flow.min_points: deviating or lost spots to flag
    double growthChange = 6.0;    // flow.growth_change: x calibration variation
    double minGrowth = 0.06;      // flow.min_growth: relative ellipse area change
};

const detail::ParamTable<FlowParams>& flowTable()
{
    static const detail::ParamTable<FlowParams> table = [] {
        using namespace detail;
        ParamTable<FlowParams> t;
        addSegmentationParams(t, [](FlowParams& p) -> auto& { return p.segment; });
        addCommonParams(t, [](FlowParams& p) -> auto& { return p.common; });
        const std::string g = "Detector";
        t.add(integer("flow.max_corners", g, "Features", 10, 5000, "",
                      "most features taken from the reference pattern"),
              [](FlowParams& p) -> auto& { return p.maxCorners; });
        t.add(number("flow.quality", g, "Feature quality", 0.001, 0.9, 0.005, "",
                     "goodFeaturesToTrack quality level"),
              [](FlowParams& p) -> auto& { return p.quality; });
        t.add(number("flow.min_distance", g, "Feature distance", 0.1, 3.0, 0.05, "spacings",
                     "least distance between features"),
              [](FlowParams& p) -> auto& { return p.minDistance; });
        t.add(number("flow.window", g, "LK window", 0.5, 4.0, 0.1, "spacings",
                     "Lucas-Kanade window size"),
              [](FlowParams& p) -> auto& { return p.window; });
        t.add(integer("flow.levels", g, "Pyramid levels", 0, 5, "",
                      "pyramid levels of the Lucas-Kanade flow"),
              [](FlowParams& p) -> auto& { return p.levels; });
        t.add(number("flow.residual_change", g, "Flow deviation", 1.0, 50.0, 0.5, "x calib",
                     "a feature deviates when its flow differs from the expected flow by this "
                     "many times the calibration variation"),
              [](FlowParams& p) -> auto& { return p.residualChange; });
        t.add(number("flow.min_residual", g, "Min deviation", 0.05, 3.0, 0.05, "spacings",
                     "smallest flow deviation that counts"),
              [](FlowParams& p) -> auto& { return p.minResidual; });
        t.add(integer("flow.min_points", g, "Min features", 1, 100, "",
                      "deviating or lost features beyond the calibration frames' own count that flag an obstacle"),
              [](FlowParams& p) -> auto& { return p.minPoints; });
        t.add(number("flow.growth_change", g, "Ellipse growth", 1.0, 50.0, 0.5, "x calib",
                     "flag when the fitted ellipse's area changes by this many times its "
                     "calibration variation"),
              [](FlowParams& p) -> auto& { return p.growthChange; });
        t.add(number("flow.min_growth", g, "Min growth", 0.005, 1.0, 0.005, "",
                     "smallest relative ellipse area change flagged"),
              [](FlowParams& p) -> auto& { return p.minGrowth; });
        return t;
    }();
    return table;
}

class FlowDetector final : public detail::ThesisDetector<FlowParams> {
public:
    std::string name() const override { return "flow"; }

protected:
    const detail::ParamTable<FlowParams>& table() const override { return flowTable(); }
    Status learn(std::span<const cv::Mat> frames) override;
    void decide(const cv::Mat& frame, cv::Point2f s, detail::Stopwatch& clock,
                Detection& d) override;

private:
    // LK flow of the reference features into the current mask; fills
    // tracked_ (positions), ok_ (tracked) and returns the ellipse area.
    double track(cv::Point2f shift);
    void smooth(cv::Mat& out) const;

    cv::Mat reference_;               // smoothed reference mask (ROI)
    std::vector<cv::Mat> refPyramid_;
    std::vector<cv::Mat> pyramid_;
    cv::Mat current_;
    std::vector<cv::Point2f> features_;  // reference features, ROI coordinates
    std::vector<cv::Point2f> expected_;  // expected flow per feature (besides the shift)
    std::vector<std::uint8_t> reliable_;  // tracked in every calibration frame
    std::vector<cv::Point2f> tracked_;
    std::vector<std::uint8_t> ok_;
    std::vector<float> err_;
    cv::Size window_{9, 9};
    double refArea_ = 1.0;
    double residualThr_ = 1.0;  // pixels
    double deviantThr_ = 1.0;   // deviating + lost features
    double growthThr_ = 1.0;
};

void FlowDetector::smooth(cv::Mat& out) const
{
    // Binary spots have no gradient inside: a light blur gives LK a slope.
    const double sigma = std::max(0.8, 0.12 * stage_.spotSpacing());
    cv::GaussianBlur(stage_.mask()(stage_.roi()), out, cv::Size(), sigma);
}

double FlowDetector::track(cv::Point2f shift)
{
    smooth(current_);
    cv::buildOpticalFlowPyramid(current_, pyramid_, window_, params_.levels);
    tracked_.resize(features_.size());
    for (size_t i = 0; i < features_.size(); ++i) {
        tracked_[i] = features_[i] + shift + expected_[i];  // MeanShift seeds the flow
    }
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.03);
    cv::calcOpticalFlowPyrLK(refPyramid_, pyramid_, features_, tracked_, ok_, err_, window_,
                             params_.levels, term, cv::OPTFLOW_USE_INITIAL_FLOW);
    std::vector<cv::Point2f> alive;
    alive.reserve(tracked_.size());
    for (size_t i = 0; i < tracked_.size(); ++i) {
        if (ok_[i] != 0) {
            alive.push_back(tracked_[i]);
        }
    }
    if (alive.size() < 5) {
        return 0.0;
    }
    const cv::RotatedRect e = cv::fitEllipse(alive);
    return static_cast<double>(e.size.area());
}

Status FlowDetector::learn(std::span<const cv::Mat> frames)
{
    const float spacing = std::max(2.0F, stage_.spotSpacing());
    const int w = std::max(5, static_cast<int>(std::lround(params_.window * spacing)) | 1);
    window_ = cv::Size(w, w);
    cv::GaussianBlur(stage_.referenceMask()(stage_.roi()), reference_, cv::Size(),
                     std::max(0.8, 0.12 * spacing));
    cv::goodFeaturesToTrack(reference_, features_, params_.maxCorners, params_.quality,
                            std::max(1.0, params_.minDistance * spacing));
    if (features_.size() < 5) {
        return Status::error("flow: found " + std::to_string(features_.size()) +
                             " features in the reference pattern (need 5)");
    }
    cv::buildOpticalFlowPyramid(reference_, refPyramid_, window_, params_.levels);
    expected_.assign(features_.size(), {0.0F, 0.0F});
    // Expected flow field: each feature's mean flow (beyond the vibration
    // shift) over the calibration frames; then its spread.
    std::vector<std::vector<cv::Point2f>> flows;
    std::vector<double> areas;
    std::vector<std::vector<std::uint8_t>> okSeen;
    for (const auto& f : frames) {
        stage_.segment(f);
        const cv::Point2f s = stage_.shift();
        areas.push_back(track(s));
        std::vector<cv::Point2f> flow(features_.size());
        for (size_t i = 0; i < features_.size(); ++i) {
            flow[i] = tracked_[i] - features_[i] - s;
        }
        okSeen.push_back(ok_);
        flows.push_back(std::move(flow));
    }
    reliable_.assign(features_.size(), 1);
    for (size_t i = 0; i < features_.size(); ++i) {
        cv::Point2f sum{0.0F, 0.0F};
        for (size_t k = 0; k < flows.size(); ++k) {
            sum += flows[k][i];
            reliable_[i] = reliable_[i] != 0 && okSeen[k][i] != 0 ? 1 : 0;
        }
        expected_[i] = sum / static_cast<float>(flows.size());
    }
    // Residual spread over reliable features, robustly (median and median
    // absolute deviation): a few noisy features must not widen the threshold.
    std::vector<double> residuals;
    for (const auto& flow : flows) {
        for (size_t i = 0; i < features_.size(); ++i) {
            if (reliable_[i] != 0) {
                residuals.push_back(cv::norm(flow[i] - expected_[i]));
            }
        }
    }
    if (residuals.empty()) {
        return Status::error("flow: no feature could be tracked through the calibration frames");
    }
    const auto median = [](std::vector<double> v) {
        std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
        return v[v.size() / 2];
    };
    const double med = median(residuals);
    std::vector<double> dev;
    for (double r : residuals) {
        dev.push_back(std::abs(r - med));
    }
    const double mad = 1.4826 * median(dev);
    residualThr_ = std::max(med + params_.residualChange * mad, params_.minResidual * spacing);
    // How many reliable features deviate on flat ground anyway (speckle, JPEG):
    // the count that flags an obstacle is relative to that.
    std::vector<double> deviating;
    for (const auto& flow : flows) {
        double n = 0.0;
        for (size_t i = 0; i < features_.size(); ++i) {
            n += reliable_[i] != 0 && cv::norm(flow[i] - expected_[i]) > residualThr_ ? 1.0 : 0.0;
        }
        deviating.push_back(n);
    }
    const auto ds = detail::statsOf(deviating);
    deviantThr_ = ds.mean + detail::relativeThreshold(params_.residualChange, ds, params_.minPoints);
    const auto as = detail::statsOf(areas);
    refArea_ = std::max(1.0, as.mean);
    std::vector<double> growth;
    for (double a : areas) {
        growth.push_back(std::abs(a / refArea_ - 1.0));
    }
    growthThr_ = detail::relativeThreshold(params_.growthChange, {0.0, detail::statsOf(growth).mean},
                                           params_.minGrowth);
    return Status::ok();
}

void FlowDetector::decide(const cv::Mat& frame, cv::Point2f s, detail::Stopwatch& clock,
                         Detection& d)
{
    const double area = track(s);
    clock.lap(d, "flow");
    int deviant = 0;
    cv::Rect region;
    const cv::Point origin = stage_.roi().tl();
    for (size_t i = 0; i < features_.size(); ++i) {
        const cv::Point2f residual = tracked_[i] - features_[i] - s - expected_[i];
        const bool lostNow = ok_[i] == 0;
        if (reliable_[i] == 0 || (!lostNow && cv::norm(residual) <= residualThr_)) {
            continue;
        }
        ++deviant;
        const cv::Point p(cvRound(features_[i].x + s.x), cvRound(features_[i].y + s.y));
        const cv::Rect mark(p + origin - cv::Point(2, 2), cv::Size(5, 5));
        region = region.empty() ? mark : (region | mark);
    }
    const double flowScore = deviant / deviantThr_;
    const double growth = area > 0.0 ? std::abs(area / refArea_ - 1.0) : 1.0;
    const double worst = std::max(flowScore, growth / growthThr_);
    settle(d, worst);
    if (d.obstacle) {
        const cv::Rect frameArea(0, 0, frame.cols, frame.rows);
        if (region.empty()) {
            region = stage_.patternBox() + cv::Point(cvRound(s.x), cvRound(s.y));
        }
        region &= frameArea;
        // Flow directions alias on the periodic lattice (a spot raised by
        // most of a row is tracked to the neighbour's place, as if lowered),
        // so where the region's laser went decides the kind.
        d.kind = detail::kindIn(stage_, region, s);
        d.regions.emplace_back(region);
        d.side = detail::sideOf(static_cast<float>(region.x) + 0.5F * static_cast<float>(region.width),
                                stage_.patternBox());
    }
    detail::setShiftedPatternPose(d, stage_.patternBox(), s);
}

}  // namespace

std::unique_ptr<Detector> createFlowDetector()
{
    return std::make_unique<FlowDetector>();
}

}  // namespace activelight::vision
