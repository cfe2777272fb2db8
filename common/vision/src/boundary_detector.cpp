// The boundary-masking detector (thesis 4.2.3): an outer ring around the
// flat-ground pattern is watched for laser spots appearing (positive
// obstacle: spots climb out of the pattern), and the spots of the inner
// region for spots missing (negative obstacle: trench, precipice).
#include "detectors.h"
#include "thesis_detector.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace activelight::vision {

namespace {

struct BoundaryParams {
    SegmentationParams segment = [] {
        SegmentationParams s;
        s.method = "threshold";  // the thesis' global threshold on the red channel
        return s;
    }();
    detail::CommonParams common;
    double ringGap = 0.6;        // boundary.ring_gap: spot spacings between pattern and ring
    double ringWidth = 1.5;      // boundary.ring_width: spot spacings
    double appearChange = 6.0;   // boundary.appear_change: x calibration variation
    double minAppear = 1.0;      // boundary.min_appear: spots' worth of laser in the ring
    double innerMargin = 0.5;    // boundary.inner_margin: spot spacings inside the pattern edge
    double missingFraction = 0.35;  // boundary.missing_fraction
    double missingChange = 6.0;  // boundary.missing_change: x calibration variation
    int minMissing = 3;          // boundary.min_missing: spots
};

const detail::ParamTable<BoundaryParams>& boundaryTable()
{
    static const detail::ParamTable<BoundaryParams> table = [] {
        using namespace detail;
        ParamTable<BoundaryParams> t;
        addSegmentationParams(t, [](BoundaryParams& p) -> auto& { return p.segment; });
        addCommonParams(t, [](BoundaryParams& p) -> auto& { return p.common; });
        const std::string g = "Detector";
        t.add(number("boundary.ring_gap", g, "Ring gap", 0.0, 5.0, 0.1, "spacings",
                     "distance from the pattern's edge to the outer ring"),
              [](BoundaryParams& p) -> auto& { return p.ringGap; });
        t.add(number("boundary.ring_width", g, "Ring width", 0.2, 10.0, 0.1, "spacings",
                     "width of the outer ring watched for appearing spots"),
              [](BoundaryParams& p) -> auto& { return p.ringWidth; });
        t.add(number("boundary.appear_change", g, "Appearing laser", 1.0, 50.0, 0.5, "x calib",
                     "flag when the ring's laser exceeds its calibration mean by this many "
                     "times its calibration variation"),
              [](BoundaryParams& p) -> auto& { return p.appearChange; });
        t.add(number("boundary.min_appear", g, "Min appearing", 0.1, 20.0, 0.1, "spots",
                     "least laser in the ring flagged, in spots' worth of pixels"),
              [](BoundaryParams& p) -> auto& { return p.minAppear; });
        t.add(number("boundary.inner_margin", g, "Inner margin", 0.0, 5.0, 0.1, "spacings",
                     "the inner region is the pattern shrunk by this much"),
              [](BoundaryParams& p) -> auto& { return p.innerMargin; });
        t.add(number("boundary.missing_fraction", g, "Missing below", 0.05, 0.95, 0.05, "",
                     "a spot is missing when its place holds less than this fraction of its "
                     "calibration laser"),
              [](BoundaryParams& p) -> auto& { return p.missingFraction; });
        t.add(number("boundary.missing_change", g, "Missing spots", 1.0, 50.0, 0.5, "x calib",
                     "flag when missing spots exceed the calibration mean by this many times "
                     "its variation"),
              [](BoundaryParams& p) -> auto& { return p.missingChange; });
        t.add(integer("boundary.min_missing", g, "Min missing", 1, 100, "spots",
                      "fewest missing inner spots flagged"),
              [](BoundaryParams& p) -> auto& { return p.minMissing; });
        return t;
    }();
    return table;
}

class BoundaryDetector final : public detail::ThesisDetector<BoundaryParams> {
public:
    std::string name() const override { return "boundary"; }

protected:
    const detail::ParamTable<BoundaryParams>& table() const override { return boundaryTable(); }
    Status learn(std::span<const cv::Mat> frames) override;
    void decide(const cv::Mat& frame, cv::Point2f s, detail::Stopwatch& clock,
                Detection& d) override;

private:
    // Laser pixels in the ring (shifted with the pattern); lit: their box.
    double ringLaser(cv::Point2f shift, cv::Rect* lit);
    // Inner spots holding less than missingFraction of their laser.
    int missingSpots(cv::Point2f shift, cv::Rect* where);
    int spotLaser(size_t i, cv::Point2f shift) const;

    cv::Mat ring_;        // ring mask, ringBox_ size
    cv::Rect ringBox_;    // frame coordinates
    cv::Mat hits_;
    std::vector<cv::Point2f> inner_;   // inner reference spots
    std::vector<int> radius_;          // their footprint half-size, px
    std::vector<double> expected_;     // their mean laser over calibration, px
    double spotArea_ = 1.0;
    double ringThr_ = 1.0;
    double missingThr_ = 1.0;
};

int BoundaryDetector::spotLaser(size_t i, cv::Point2f shift) const
{
    const cv::Mat& mask = stage_.mask();
    const int r = radius_[i];
    const cv::Point c(cvRound(inner_[i].x + shift.x), cvRound(inner_[i].y + shift.y));
    const cv::Rect w = cv::Rect(c.x - r, c.y - r, 2 * r + 1, 2 * r + 1) &
                       cv::Rect(0, 0, mask.cols, mask.rows);
    int n = 0;
    for (int y = w.y; y < w.y + w.height; ++y) {
        const std::uint8_t* row = mask.ptr<std::uint8_t>(y);
        for (int x = w.x; x < w.x + w.width; ++x) {
            n += row[x] != 0 ? 1 : 0;
        }
    }
    return n;
}

double BoundaryDetector::ringLaser(cv::Point2f shift, cv::Rect* lit)
{
    const cv::Point s(cvRound(shift.x), cvRound(shift.y));
    const cv::Rect frameArea(0, 0, stage_.frameSize().width, stage_.frameSize().height);
    const cv::Rect moved = (ringBox_ + s) & frameArea;
    if (moved.empty()) {
        return 0.0;
    }
    cv::bitwise_and(stage_.mask()(moved), ring_(moved - s - ringBox_.tl()), hits_);
    const int n = cv::countNonZero(hits_);
    if (lit != nullptr && n > 0) {
        *lit = cv::boundingRect(hits_) + moved.tl();
    }
    return n;
}

int BoundaryDetector::missingSpots(cv::Point2f shift, cv::Rect* where)
{
    int missing = 0;
    cv::Rect box;
    for (size_t i = 0; i < inner_.size(); ++i) {
        if (spotLaser(i, shift) < params_.missingFraction * expected_[i]) {
            ++missing;
            const int r = radius_[i];
            const cv::Rect spot(cvRound(inner_[i].x + shift.x) - r, cvRound(inner_[i].y + shift.y) - r,
                                2 * r + 1, 2 * r + 1);
            box = box.empty() ? spot : (box | spot);
        }
    }
    if (where != nullptr) {
        *where = box;
    }
    return missing;
}

Status BoundaryDetector::learn(std::span<const cv::Mat> frames)
{
    const float spacing = std::max(2.0F, stage_.spotSpacing());
    const auto& spots = stage_.referenceSpots();
    std::vector<cv::Point> pts;
    for (const auto& p : spots) {
        pts.emplace_back(cvRound(p.x), cvRound(p.y));
    }
    std::vector<cv::Point> hull;
    cv::convexHull(pts, hull);
    const cv::Size size = stage_.frameSize();
    cv::Mat hullMask = cv::Mat::zeros(size, CV_8UC1);
    cv::fillConvexPoly(hullMask, hull, cv::Scalar(255));
    const auto disk = [](double px) {
        const int r = std::max(0, static_cast<int>(std::lround(px)));
        return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1));
    };
    // The ring: between gap and gap + width outside the pattern's hull (the
    // hull is grown by half a spacing first: it runs through spot centres).
    cv::Mat inner;
    cv::Mat outer;
    cv::dilate(hullMask, inner, disk(spacing * (0.5 + params_.ringGap)));
    cv::dilate(hullMask, outer, disk(spacing * (0.5 + params_.ringGap + params_.ringWidth)));
    cv::Mat ring = outer & ~inner;
    ringBox_ = cv::boundingRect(ring);
    ring_ = ring(ringBox_).clone();
    // Inner region spots and their footprints.
    cv::Mat core;
    cv::erode(hullMask, core, disk(spacing * params_.innerMargin));
    inner_.clear();
    radius_.clear();
    for (const auto& p : spots) {
        if (core.at<std::uint8_t>(cvRound(p.y), cvRound(p.x)) != 0) {
            inner_.push_back(p);
            radius_.push_back(std::max(1, static_cast<int>(0.4F * spacing)));
        }
    }
    expected_.assign(inner_.size(), 0.0);
    std::vector<cv::Point2f> shifts;
    for (const auto& f : frames) {
        stage_.segment(f);
        shifts.push_back(stage_.shift());
        for (size_t i = 0; i < inner_.size(); ++i) {
            expected_[i] += spotLaser(i, shifts.back()) / static_cast<double>(frames.size());
        }
    }
    spotArea_ = std::max(1.0, static_cast<double>(cv::countNonZero(stage_.referenceMask())) /
                                  std::max<size_t>(1, spots.size()));
    std::vector<double> ringCounts;
    std::vector<double> missingCounts;
    for (size_t k = 0; k < frames.size(); ++k) {
        stage_.segment(frames[k]);
        ringCounts.push_back(ringLaser(shifts[k], nullptr));
        missingCounts.push_back(missingSpots(shifts[k], nullptr));
    }
    const auto rs = detail::statsOf(ringCounts);
    const auto ms = detail::statsOf(missingCounts);
    ringThr_ = rs.mean + detail::relativeThreshold(params_.appearChange, rs,
                                                   params_.minAppear * spotArea_);
    missingThr_ = ms.mean + detail::relativeThreshold(params_.missingChange, ms, params_.minMissing);
    return Status::ok();
}

void BoundaryDetector::decide(const cv::Mat& frame, cv::Point2f s, detail::Stopwatch& clock,
                             Detection& d)
{
    cv::Rect lit;
    const double ring = ringLaser(s, &lit);
    clock.lap(d, "outer");
    cv::Rect gap;
    const int missing = missingSpots(s, &gap);
    clock.lap(d, "inner");
    const double positive = ring / ringThr_;
    const double negative = missing / missingThr_;
    const double worst = std::max(positive, negative);
    settle(d, worst);
    if (d.obstacle) {
        // Spots entering the outer ring mean a raised obstacle, as in the
        // thesis. Spots gone from their inner places are a trench unless they
        // only moved the way raised ground moves them (a box inside the pattern).
        const bool up = positive >= 1.0;
        const cv::Rect r = (up ? lit : gap) & cv::Rect(0, 0, frame.cols, frame.rows);
        d.kind = up ? ObstacleKind::Positive : detail::kindIn(stage_, r, s);
        d.regions.emplace_back(r);
        d.side = detail::sideOf(static_cast<float>(r.x) + 0.5F * static_cast<float>(r.width),
                                stage_.patternBox());
    }
    detail::setShiftedPatternPose(d, stage_.patternBox(), s);
}

}  // namespace

std::unique_ptr<Detector> createBoundaryDetector()
{
    return std::make_unique<BoundaryDetector>();
}

}  // namespace activelight::vision
