// The shared segmentation/reference/vibration stage of the thesis' detectors.
#include "detector_support.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace activelight::vision::detail {

namespace {

// OpenCV creates the operator behind cv::Mat::zeros/ones/eye on first use
// behind an unsynchronised double-checked pointer (CV_SINGLETON_LAZY_INIT in
// matrix_expressions.cpp), so two threads calibrating detectors at once (eval
// with several jobs) could read it half-published. Building it during static
// initialisation, before any thread starts, publishes it to every thread.
[[maybe_unused]] const bool kOpenCvMatInitializerBuilt = [] {
    const cv::Mat warm = cv::Mat::zeros(1, 1, CV_8UC1);
    return !warm.empty();
}();

}  // namespace

Status checkFrames(std::span<const cv::Mat> frames, size_t minFrames, const std::string& who)
{
    if (frames.size() < minFrames) {
        return Status::error(who + ": calibration needs at least " + std::to_string(minFrames) +
                             " reference frame(s), got " + std::to_string(frames.size()));
    }
    for (size_t i = 0; i < frames.size(); ++i) {
        const auto& f = frames[i];
        if (f.empty() || f.type() != CV_8UC3) {
            return Status::error(who + ": reference frame " + std::to_string(i) +
                                 " is not a BGR 8UC3 image");
        }
        if (f.size() != frames[0].size()) {
            return Status::error(who + ": reference frame " + std::to_string(i) +
                                 " differs in size from frame 0");
        }
    }
    return Status::ok();
}

cv::Rect grow(cv::Rect r, double f, cv::Size size)
{
    const int dx = static_cast<int>(std::lround(r.width * f));
    const int dy = static_cast<int>(std::lround(r.height * f));
    return cv::Rect(r.x - dx, r.y - dy, r.width + 2 * dx, r.height + 2 * dy) &
           cv::Rect(0, 0, size.width, size.height);
}

void setShiftedPatternPose(Detection& d, cv::Rect box, cv::Point2f shift)
{
    d.pose.center = cv::Point2f(static_cast<float>(box.x) + 0.5F * static_cast<float>(box.width),
                                static_cast<float>(box.y) + 0.5F * static_cast<float>(box.height)) +
                    shift;
    d.pose.size = cv::Size2f(box.size());
    d.pose.shift = shift;
}

std::string sideOf(float x, cv::Rect pattern)
{
    if (pattern.width <= 0) {
        return {};
    }
    const float t = (x - static_cast<float>(pattern.x)) / static_cast<float>(pattern.width);
    if (t < 1.0F / 3.0F) {
        return "left";
    }
    return t > 2.0F / 3.0F ? "right" : "center";
}

Stats statsOf(std::span<const double> values)
{
    Stats s;
    if (values.empty()) {
        return s;
    }
    for (double v : values) {
        s.mean += v;
    }
    s.mean /= static_cast<double>(values.size());
    if (values.size() > 1) {
        double sq = 0.0;
        for (double v : values) {
            sq += (v - s.mean) * (v - s.mean);
        }
        s.stddev = std::sqrt(sq / static_cast<double>(values.size() - 1));
    }
    return s;
}

Disparity disparityIn(const cv::Mat& mask, const cv::Mat& reference, cv::Point2f shift,
                      cv::Rect region)
{
    Disparity d;
    const cv::Point s(cvRound(shift.x), cvRound(shift.y));
    const cv::Rect frameArea(0, 0, mask.cols, mask.rows);
    // The frame region and its reference counterpart, both inside the image.
    const cv::Rect r = region & frameArea & (frameArea + s);
    if (r.empty()) {
        return d;
    }
    // Binary moments of the region (cv::moments(m(rect), true)'s m00, m10 and
    // m01, exact integers counted directly: cv::moments thresholds a copy
    // of every tile first).
    const auto centre = [&](const cv::Mat& m, cv::Rect rect, double& mass, cv::Point2f& c) {
        const MaskMoments mo = maskMoments(m, rect);
        mass = static_cast<double>(mo.count);
        if (mo.count > 0) {
            const double m10 = static_cast<double>(mo.sumX - rect.x * mo.count);
            const double m01 = static_cast<double>(mo.sumY - rect.y * mo.count);
            c = {static_cast<float>(m10 / mass) + static_cast<float>(r.x),
                 static_cast<float>(m01 / mass) + static_cast<float>(r.y)};
        }
    };
    centre(mask, r, d.mass, d.centre);
    centre(reference, r - s, d.referenceMass, d.referenceCentre);
    // The reference was placed at the rounded shift: add back the fraction.
    d.referenceCentre += shift - cv::Point2f(s);
    return d;
}

ObstacleKind kindIn(const PatternStage& stage, cv::Rect region, cv::Point2f shift)
{
    const int pad = std::max(1, static_cast<int>(std::lround(stage.spotSpacing())));
    const cv::Rect grown(region.x - pad, region.y - pad, region.width + 2 * pad,
                         region.height + 2 * pad);
    return kindOf(disparityIn(stage.mask(), stage.referenceMask(), shift, grown),
                  stage.common().positiveDirection == "up", 0.1F * stage.spotSpacing());
}

ObstacleKind kindOf(const Disparity& d, bool positiveUp, float minMovePx)
{
    const float dy = d.centre.y - d.referenceCentre.y;
    const float towardPositive = positiveUp ? -dy : dy;
    if (d.mass > 0.0 && std::abs(towardPositive) >= minMovePx) {
        return towardPositive > 0.0F ? ObstacleKind::Positive : ObstacleKind::Negative;
    }
    return d.mass < 0.8 * d.referenceMass ? ObstacleKind::Negative : ObstacleKind::Positive;
}

Status PatternStage::configure(const SegmentationParams& seg, const CommonParams& common)
{
    auto created = createSegmenter(seg);
    if (!created) {
        return created.status();
    }
    segmenter_ = std::move(*created);
    seg_ = seg;
    common_ = common;
    calibrated_ = false;
    return Status::ok();
}

void PatternStage::updateShiftParams()
{
    PatternShiftParams p;
    p.maxShiftPx = std::max(2, static_cast<int>(std::lround(
                                   common_.maxShift * std::max(box_.width, box_.height))));
    p.robust = common_.robustShift;
    // The vote kernel must stay well inside the gap between spots.
    p.bandwidthPx = std::clamp(0.25F * spacing_, 0.75F, 3.0F);
    shifter_.setParams(p);
}

Status PatternStage::calibrate(std::span<const cv::Mat> frames)
{
    calibrated_ = false;
    if (auto s = segmenter_->learn(frames); !s) {
        return s;
    }
    frameSize_ = frames[0].size();
    mask_ = cv::Mat::zeros(frameSize_, CV_8UC1);
    cv::Mat votes = cv::Mat::zeros(frameSize_, CV_8UC1);
    const cv::Rect all(0, 0, frameSize_.width, frameSize_.height);
    for (const auto& f : frames) {
        segmenter_->segment(f, all, mask_);
        cv::add(votes, mask_ / 255, votes);
    }
    cv::compare(votes, static_cast<double>(frames.size()) / 2.0, reference_, cv::CMP_GT);
    // From now on only the ROI is segmented: nothing of the last reference
    // frame may stay outside it.
    mask_.setTo(0);
    auto spots = separatedSpotCentres(reference_, all);
    if (spots.size() < 4) {
        return Status::error("found " + std::to_string(spots.size()) +
                             " laser spot(s) in the reference frames (need at least 4): check "
                             "the segmentation method and its parameters");
    }
    std::vector<float> nearest;
    for (const auto& a : spots) {
        float best = 1e9F;
        for (const auto& b : spots) {
            const float d = static_cast<float>(cv::norm(a - b));
            if (d > 0.0F) {
                best = std::min(best, d);
            }
        }
        nearest.push_back(best);
    }
    std::nth_element(nearest.begin(), nearest.begin() + static_cast<long>(nearest.size() / 2),
                     nearest.end());
    spacing_ = nearest[nearest.size() / 2];
    const cv::Rect centres = cv::boundingRect(spots);
    const int pad = std::max(2, static_cast<int>(std::lround(spacing_ / 2.0F)));
    box_ = cv::Rect(centres.x - pad, centres.y - pad, centres.width + 2 * pad,
                    centres.height + 2 * pad) & all;
    roi_ = grow(box_, common_.roiMargin, frameSize_);
    updateShiftParams();
    if (auto s = shifter_.setReference(reference_, box_); !s) {
        return s;
    }
    calibrated_ = true;
    return Status::ok();
}

void PatternStage::segment(const cv::Mat& frame)
{
    if (mask_.size() != frame.size()) {
        mask_ = cv::Mat::zeros(frame.size(), CV_8UC1);
    }
    const cv::Rect r = calibrated_ ? roi_ : cv::Rect(0, 0, frame.cols, frame.rows);
    segmenter_->segment(frame, r, mask_);
}

cv::Point2f PatternStage::shift()
{
    if (!common_.meanshift || !calibrated_) {
        return {0.0F, 0.0F};
    }
    const PatternShift s = shifter_.estimate(mask_);
    return s.valid ? s.shift : cv::Point2f{0.0F, 0.0F};
}

}  // namespace activelight::vision::detail
