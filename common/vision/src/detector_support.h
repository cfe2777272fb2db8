// Internal: what the thesis' four detectors share — the segmentation stage
// with its ROI, the flat-ground reference mask, MeanShift vibration
// compensation, stage timing and the finishing of a Detection.
#pragma once

#include "activelight/vision/detection.h"
#include "activelight/vision/pattern_shift.h"
#include "activelight/vision/segmentation.h"
#include "param_table.h"
#include "segmentation_params.h"

#include <opencv2/core/mat.hpp>

#include <chrono>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace activelight::vision::detail {

// Parameters every detector has besides segmentation.
struct CommonParams {
    bool meanshift = true;         // vibration.meanshift
    bool robustShift = true;       // vibration.robust
    double maxShift = 0.12;        // vibration.max_shift, fraction of the pattern's larger side
    double roiMargin = 0.15;       // detector.roi_margin, fraction of the pattern's size
    int persistence = 1;           // detector.persistence, frames in a row before flagging
    std::string positiveDirection = "up";  // detector.positive_direction: where raised spots move
};

template <typename P, typename Access>
void addCommonParams(ParamTable<P>& t, Access common)
{
    t.add(flag("vibration.meanshift", "Vibration", "MeanShift compensation",
               "estimate the whole pattern's shift (rig vibration) and cancel it before "
               "comparing with the reference"),
          [common](P& p) -> auto& { return common(p).meanshift; });
    t.add(flag("vibration.robust", "Vibration", "Robust shift",
               "refine the shift by the mode of the spots' displacements, so an obstacle "
               "does not drag it"),
          [common](P& p) -> auto& { return common(p).robustShift; });
    t.add(number("vibration.max_shift", "Vibration", "Largest shift", 0.01, 0.5, 0.01,
                 "of pattern", "largest vibration shift searched, as a fraction of the "
                 "pattern's larger side"),
          [common](P& p) -> auto& { return common(p).maxShift; });
    t.add(number("detector.roi_margin", "Detector", "ROI margin", 0.0, 1.0, 0.05, "of pattern",
                 "the image region processed: the reference pattern grown by this fraction "
                 "of its size on every side"),
          [common](P& p) -> auto& { return common(p).roiMargin; });
    t.add(integer("detector.persistence", "Detector", "Persistence", 1, 10, "frames",
                  "frames in a row that must show the deformation before it is flagged"),
          [common](P& p) -> auto& { return common(p).persistence; });
    t.add(choice("detector.positive_direction", "Detector", "Raised spots move",
                 {"up", "down"},
                 "image direction in which spots on a raised obstacle move (rig geometry: "
                 "up when the laser is below the camera)"),
          [common](P& p) -> auto& { return common(p).positiveDirection; });
}

class Stopwatch {
public:
    Stopwatch() : start_(Clock::now()), lap_(start_) {}
    // Milliseconds since the previous lap (or start), recorded as `stage`.
    void lap(Detection& d, const char* stage)
    {
        const auto now = Clock::now();
        d.stages.push_back({stage, std::chrono::duration<double, std::milli>(now - lap_).count()});
        lap_ = now;
    }
    double totalMs() const
    {
        return std::chrono::duration<double, std::milli>(Clock::now() - start_).count();
    }

private:
    using Clock = std::chrono::steady_clock;
    Clock::time_point start_;
    Clock::time_point lap_;
};

// Segments frames inside the pattern's ROI, keeps the flat-ground reference
// and estimates the vibration shift.
class PatternStage {
public:
    // (Re)creates the segmenter; keeps the calibration unless the method
    // changed, in which case calibrate() must run again.
    Status configure(const SegmentationParams& seg, const CommonParams& common);

    // Learns segmenter, reference mask (spots present in at least half of
    // the frames), pattern box and ROI. Frames: BGR 8UC3, same size.
    Status calibrate(std::span<const cv::Mat> frames);
    bool calibrated() const { return calibrated_; }

    // Segments `frame` inside the ROI into mask() (zero outside the ROI).
    void segment(const cv::Mat& frame);
    // Vibration shift of mask() against the reference (zero when off or not found).
    cv::Point2f shift();

    const cv::Mat& mask() const { return mask_; }
    const cv::Mat& referenceMask() const { return reference_; }
    cv::Rect patternBox() const { return box_; }
    cv::Rect roi() const { return roi_; }
    cv::Size frameSize() const { return frameSize_; }
    const Segmenter& segmenter() const { return *segmenter_; }
    const std::vector<cv::Point2f>& referenceSpots() const { return shifter_.referenceSpots(); }
    // Median distance between neighbouring reference spots, pixels.
    float spotSpacing() const { return spacing_; }
    const CommonParams& common() const { return common_; }

private:
    void updateShiftParams();

    SegmentationParams seg_;
    CommonParams common_;
    std::unique_ptr<Segmenter> segmenter_;
    PatternShiftEstimator shifter_;
    cv::Mat mask_;
    cv::Mat reference_;
    cv::Rect box_;
    cv::Rect roi_;
    cv::Size frameSize_;
    float spacing_ = 0.0F;
    bool calibrated_ = false;
};

// Validates calibration input: non-empty, 8UC3, one size, at least `minFrames`.
Status checkFrames(std::span<const cv::Mat> frames, size_t minFrames, const std::string& who);

// Grows r by fraction f of its size on every side, clipped to `size`.
cv::Rect grow(cv::Rect r, double f, cv::Size size);

// "left", "center" or "right": where x lies across the pattern box.
std::string sideOf(float x, cv::Rect pattern);

// The pattern pose of a detector that tracks the reference pattern's box:
// the box moved by the estimated vibration shift.
void setShiftedPatternPose(Detection& d, cv::Rect box, cv::Point2f shift);

// Counts consecutive deformed frames; true once `needed` are reached. A
// deformed frame that does not `continue` the run (its deformation lies
// elsewhere than the previous frame's) starts a new run.
class Persistence {
public:
    bool update(bool deformed, int needed, bool continues = true)
    {
        run_ = deformed ? (continues ? run_ + 1 : 1) : 0;
        return run_ >= needed;
    }
    void reset() { run_ = 0; }

private:
    int run_ = 0;
};

// Sample mean and standard deviation.
struct Stats {
    double mean = 0.0;
    double stddev = 0.0;
};
Stats statsOf(std::span<const double> values);

// The deformation threshold: k standard deviations of what calibration saw,
// never below `floor` (calibration frames can be nearly identical).
inline double relativeThreshold(double k, const Stats& s, double floor)
{
    return std::max(k * s.stddev, floor);
}

// How the laser inside a region differs from the shifted reference: its
// mass and centre now and in the reference.
struct Disparity {
    double mass = 0.0;           // laser pixels now
    double referenceMass = 0.0;  // laser pixels in the reference
    cv::Point2f centre{0.0F, 0.0F};
    cv::Point2f referenceCentre{0.0F, 0.0F};  // in frame coordinates (shift applied)
};
Disparity disparityIn(const cv::Mat& mask, const cv::Mat& reference, cv::Point2f shift,
                      cv::Rect region);

// The kind of the obstacle in `region` (frame coordinates): the region is
// grown by a spot spacing first so spots that moved out of it still count.
ObstacleKind kindIn(const PatternStage& stage, cv::Rect region, cv::Point2f shift);

// Spots that moved (by at least minMovePx) the way raised ground moves them
// are positive, the other way negative; unmoved laser that vanished is
// negative (trench, precipice), else positive.
ObstacleKind kindOf(const Disparity& d, bool positiveUp, float minMovePx);

}  // namespace activelight::vision::detail
