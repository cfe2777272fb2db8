// The CamShift detector (thesis 4.2.5): red hue segmentation, contours for the
// initial windows, CamShift on the laser-hue back-projection, and deformation
// = change of the pattern's (and each tile's) size, centre, angle and mass
// against what the calibration frames showed.
#include "detectors.h"
#include "thesis_detector.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <array>
#include <cmath>

namespace activelight::vision {

namespace {

using detail::Stats;

struct CamShiftParams {
    SegmentationParams segment;  // hsv by default
    detail::CommonParams common;
    int histBins = 16;           // camshift.hist_bins
    int tiles = 3;               // camshift.tiles: tiles x tiles windows besides the whole pattern
    int maxIterations = 10;      // camshift.max_iterations
    double sizeChange = 5.0;     // camshift.size_change: x calibration variation
    double minSizeChange = 0.08; // camshift.min_size_change: relative
    double centreChange = 5.0;   // camshift.centre_change
    double minCentreChange = 0.4;  // camshift.min_centre_change: spot spacings
    double angleChange = 5.0;    // camshift.angle_change
    double minAngleChange = 6.0; // camshift.min_angle_change: degrees
    double massChange = 5.0;     // camshift.mass_change
    double minMassChange = 0.25; // camshift.min_mass_change: relative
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
                      "besides the whole pattern, CamShift tracks tiles x tiles parts of it"),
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

// What CamShift found in one window, from the moments of its final window.
struct WindowPose {
    cv::RotatedRect box;
    cv::Point2f centre{0.0F, 0.0F};
    double sigmaX = 0.0;
    double sigmaY = 0.0;
    double mass = 0.0;
    bool found = false;
};

// Deviations of a pose from the reference window's mean pose.
struct Deviation {
    double centre = 0.0;  // spot spacings
    double size = 0.0;    // relative
    double angle = 0.0;   // degrees
    double mass = 0.0;    // relative
};

struct WindowModel {
    cv::Rect window;  // ROI coordinates, reference position
    WindowPose mean;
    bool elongated = false;
    double centreThr = 0.0;
    double sizeThr = 0.0;
    double angleThr = 0.0;
    double massThr = 0.0;
};

double angleDiff(float a, float b)
{
    double d = std::fmod(std::abs(static_cast<double>(a) - b), 180.0);
    return std::min(d, 180.0 - d);
}

class CamShiftDetector final : public detail::ThesisDetector<CamShiftParams> {
public:
    CamShiftDetector() = default;
    std::string name() const override { return "camshift"; }
    Detection detect(const cv::Mat& frame) override;

protected:
    const detail::ParamTable<CamShiftParams>& table() const override { return camShiftTable(); }
    Status learn(std::span<const cv::Mat> frames) override;

private:
    void probability(const cv::Mat& frame);
    WindowPose track(cv::Rect start) const;
    Deviation deviation(const WindowModel& m, const WindowPose& p, cv::Point2f shift) const;
    double score(const WindowModel& m, const Deviation& d) const;

    cv::Mat hist_;
    cv::Mat hsv_;
    cv::Mat prob_;   // laser probability, ROI size
    std::vector<WindowModel> models_;
    std::vector<WindowPose> poses_;
};

void CamShiftDetector::probability(const cv::Mat& frame)
{
    const cv::Rect roi = stage_.roi();
    const cv::Mat& segHsv = stage_.segmenter().lastHsv();
    const cv::Mat* hsv = &segHsv;
    if (segHsv.size() != roi.size()) {
        cv::cvtColor(frame(roi), hsv_, cv::COLOR_BGR2HSV);
        hsv = &hsv_;
    }
    const int channel = 0;
    const std::array<float, 2> hueSpan{0.0F, 180.0F};
    const float* ranges = hueSpan.data();
    cv::calcBackProject(hsv, 1, &channel, hist_, prob_, &ranges);
    // Neutral (grey, black) pixels have no meaningful hue: the segmentation
    // mask screens them out, as the thesis does before back-projection.
    cv::bitwise_and(prob_, stage_.mask()(roi), prob_);
}

WindowPose CamShiftDetector::track(cv::Rect start) const
{
    WindowPose pose;
    cv::Rect w = start & cv::Rect(0, 0, prob_.cols, prob_.rows);
    if (w.area() < 4) {
        return pose;
    }
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                params_.maxIterations, 0.5);
    pose.box = cv::CamShift(prob_, w, term);
    w &= cv::Rect(0, 0, prob_.cols, prob_.rows);
    if (w.area() < 1) {
        return pose;
    }
    const cv::Moments m = cv::moments(prob_(w), false);
    if (m.m00 <= 0.0) {
        return pose;
    }
    pose.mass = m.m00 / 255.0;
    pose.centre = {static_cast<float>(m.m10 / m.m00 + w.x), static_cast<float>(m.m01 / m.m00 + w.y)};
    pose.sigmaX = std::sqrt(std::max(0.0, m.mu20 / m.m00));
    pose.sigmaY = std::sqrt(std::max(0.0, m.mu02 / m.m00));
    pose.found = true;
    return pose;
}

Deviation CamShiftDetector::deviation(const WindowModel& m, const WindowPose& p,
                                      cv::Point2f shift) const
{
    Deviation d;
    if (!p.found) {
        d.mass = 1.0;
        return d;
    }
    const float spacing = std::max(1.0F, stage_.spotSpacing());
    d.centre = cv::norm(p.centre - (m.mean.centre + shift)) / spacing;
    d.size = std::max(std::abs(p.sigmaX / std::max(1e-6, m.mean.sigmaX) - 1.0),
                      std::abs(p.sigmaY / std::max(1e-6, m.mean.sigmaY) - 1.0));
    d.angle = m.elongated ? angleDiff(p.box.angle, m.mean.box.angle) : 0.0;
    d.mass = std::abs(p.mass / std::max(1e-6, m.mean.mass) - 1.0);
    return d;
}

double CamShiftDetector::score(const WindowModel& m, const Deviation& d) const
{
    return std::max({d.centre / m.centreThr, d.size / m.sizeThr, d.angle / m.angleThr,
                     d.mass / m.massThr});
}

Status CamShiftDetector::learn(std::span<const cv::Mat> frames)
{
    // Laser hue histogram from the reference pattern's pixels.
    const cv::Rect roi = stage_.roi();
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

    // Initial windows: the bounding box of the reference contours (the whole
    // pattern), and its tiles.
    std::vector<std::vector<cv::Point>> contours;
    cv::Mat ref = stage_.referenceMask()(roi).clone();
    cv::findContours(ref, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::Rect whole;
    for (const auto& c : contours) {
        whole |= cv::boundingRect(c);
    }
    models_.clear();
    models_.push_back({whole, {}, false, 0, 0, 0, 0});
    const int n = params_.tiles;
    for (int ty = 0; n > 1 && ty < n; ++ty) {
        for (int tx = 0; tx < n; ++tx) {
            const int x0 = whole.x + whole.width * tx / n;
            const int x1 = whole.x + whole.width * (tx + 1) / n;
            const int y0 = whole.y + whole.height * ty / n;
            const int y1 = whole.y + whole.height * (ty + 1) / n;
            models_.push_back({cv::Rect(x0, y0, x1 - x0, y1 - y0), {}, false, 0, 0, 0, 0});
        }
    }

    // Track every window on every calibration frame; the mean pose is the
    // reference and the spread sets the thresholds.
    std::vector<std::vector<WindowPose>> seen(models_.size());
    std::vector<cv::Point2f> shifts;
    for (const auto& f : frames) {
        stage_.segment(f);
        const cv::Point2f s = stage_.shift();
        shifts.push_back(s);
        probability(f);
        for (size_t i = 0; i < models_.size(); ++i) {
            const cv::Rect start = models_[i].window + cv::Point(cvRound(s.x), cvRound(s.y));
            seen[i].push_back(track(start));
        }
    }
    for (size_t i = 0; i < models_.size(); ++i) {
        auto& m = models_[i];
        WindowPose mean;
        double cosSum = 0.0;
        double sinSum = 0.0;
        int found = 0;
        for (size_t k = 0; k < seen[i].size(); ++k) {
            const auto& p = seen[i][k];
            if (!p.found) {
                continue;
            }
            ++found;
            mean.centre += p.centre - shifts[k];
            mean.sigmaX += p.sigmaX;
            mean.sigmaY += p.sigmaY;
            mean.mass += p.mass;
            mean.box.size += p.box.size;
            const double a = 2.0 * p.box.angle * CV_PI / 180.0;  // axial mean
            cosSum += std::cos(a);
            sinSum += std::sin(a);
        }
        if (found == 0) {
            continue;  // an empty tile: any laser appearing there shows as mass change
        }
        const float inv = 1.0F / static_cast<float>(found);
        mean.centre *= inv;
        mean.sigmaX *= inv;
        mean.sigmaY *= inv;
        mean.mass *= inv;
        mean.box.size = {mean.box.size.width * inv, mean.box.size.height * inv};
        mean.box.angle = static_cast<float>(std::atan2(sinSum, cosSum) * 90.0 / CV_PI);
        mean.found = true;
        m.mean = mean;
        const float lo = std::min(mean.box.size.width, mean.box.size.height);
        const float hi = std::max(mean.box.size.width, mean.box.size.height);
        m.elongated = lo > 0.0F && hi / lo >= 1.3F;
        std::vector<double> dc;
        std::vector<double> ds;
        std::vector<double> da;
        std::vector<double> dm;
        m.centreThr = m.sizeThr = m.angleThr = m.massThr = 1.0;
        for (size_t k = 0; k < seen[i].size(); ++k) {
            const Deviation d = deviation(m, seen[i][k], shifts[k]);
            dc.push_back(d.centre);
            ds.push_back(d.size);
            da.push_back(d.angle);
            dm.push_back(d.mass);
        }
        // Mean absolute deviation from the reference pose: the calibration's
        // own variation (deviations are already >= 0).
        const auto rms = [](const std::vector<double>& v) {
            return Stats{0.0, detail::statsOf(v).mean};
        };
        m.centreThr = detail::relativeThreshold(params_.centreChange, rms(dc), params_.minCentreChange);
        m.sizeThr = detail::relativeThreshold(params_.sizeChange, rms(ds), params_.minSizeChange);
        m.angleThr = detail::relativeThreshold(params_.angleChange, rms(da), params_.minAngleChange);
        m.massThr = detail::relativeThreshold(params_.massChange, rms(dm), params_.minMassChange);
    }
    if (!models_[0].mean.found) {
        return Status::error("camshift: CamShift found no pattern in the reference frames");
    }
    poses_.resize(models_.size());
    return Status::ok();
}

Detection CamShiftDetector::detect(const cv::Mat& frame)
{
    detail::Stopwatch clock;
    if (!usable(frame)) {
        return notReady(frame);
    }
    Detection d;
    stage_.segment(frame);
    clock.lap(d, "segment");
    const cv::Point2f s = stage_.shift();
    clock.lap(d, "shift");
    probability(frame);
    double worst = 0.0;
    cv::Rect region;
    const cv::Point offset(cvRound(s.x), cvRound(s.y));
    for (size_t i = 0; i < models_.size(); ++i) {
        const auto& m = models_[i];
        poses_[i] = track(m.window + offset);
        double sc = 0.0;
        if (m.mean.found) {
            sc = score(m, deviation(m, poses_[i], s));
        } else if (poses_[i].found) {
            sc = poses_[i].mass / std::max(1.0, params_.minMassChange * models_[0].mean.mass /
                                                      static_cast<double>(models_.size()));
        }
        worst = std::max(worst, sc);
        if (sc >= 1.0 && i > 0) {
            region |= (m.window + offset) | poses_[i].box.boundingRect();
        }
    }
    clock.lap(d, "camshift");
    const cv::Point roiOrigin = stage_.roi().tl();
    if (worst >= 1.0 && region.empty()) {
        region = models_[0].window + offset;
    }
    const bool deformed = worst >= 1.0;
    d.obstacle = persistence_.update(deformed, params_.common.persistence);
    d.confidence = static_cast<float>(deformed ? std::min(1.0, 0.5 + 0.25 * (worst - 1.0))
                                               : 0.5 * worst);
    if (d.obstacle) {
        const cv::Rect frameRegion = (region + roiOrigin) & cv::Rect(0, 0, frame.cols, frame.rows);
        const auto disparity = detail::disparityIn(stage_.mask(), stage_.referenceMask(), s,
                                                   frameRegion);
        d.kind = detail::kindOf(disparity, params_.common.positiveDirection == "up");
        d.regions.emplace_back(frameRegion);
        d.side = detail::sideOf(static_cast<float>(frameRegion.x) + 0.5F * frameRegion.width,
                                stage_.patternBox());
    }
    const auto& whole = poses_[0];
    d.pose.center = whole.box.center + cv::Point2f(roiOrigin);
    d.pose.size = whole.box.size;
    d.pose.angleDeg = whole.box.angle;
    d.pose.shift = s;
    clock.lap(d, "decide");
    d.detectMs = clock.totalMs();
    return d;
}

}  // namespace

std::unique_ptr<Detector> createCamShiftDetector()
{
    return std::make_unique<CamShiftDetector>();
}

}  // namespace activelight::vision
