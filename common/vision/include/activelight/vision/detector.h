// The one interface every obstacle detector implements, and the factory that
// creates them by name ("lattice", "camshift", "flow", "boundary", "template").
#pragma once

#include "activelight/base/status.h"
#include "activelight/vision/detection.h"
#include "activelight/vision/params.h"

#include <opencv2/core/mat.hpp>

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace activelight::vision {

// Optional knowledge of the rig (the simulator writes it): lets the lattice
// detector measure heights in metres and distances from the rover front.
struct RigCalibration;

// How a detector calibrated, which decides what it can see.
enum class CalibrationMode {
    None,         // not calibrated
    Reference,    // a thesis detector's reference pattern from the calibration frames
    SpotLattice,  // lattice matched dot by dot, indexed from the spots found in the frames
    RigLattice,   // lattice matched dot by dot, the rig's pattern placed on the frames
    // Lattice on heavily block-coded frames (JPEG quality 1): a lost spot is
    // judged by the light of its 8x8 cell.
    BlockCoded,
    // Dots visible only in the mean of the calibration frames (daylight):
    // only light lost or gained by blocks of dots is seen; no heights,
    // distance or kind.
    WeakPattern,
};

// Wire and log name: "none", "reference", "spot_lattice", "rig_lattice",
// "block_coded", "weak_pattern".
std::string_view calibrationModeName(CalibrationMode mode);

// The modes that see less than the full obstacle detection (block_coded,
// weak_pattern): the operator must be told.
bool degradedCalibration(CalibrationMode mode);

struct CalibrationInfo {
    CalibrationMode mode = CalibrationMode::None;
    std::string summary;   // one line for the operator: what the mode can and cannot see
    int patternDots = 0;   // dots of the lattice's pattern (rows x cols), 0 for a thesis detector
    int validDots = 0;     // dots the calibration watches (lattice)
    int reliableDots = 0;  // of those, found in at least 90 % of the calibration frames (0 for a weak pattern)
};

class Detector {
public:
    virtual ~Detector() = default;
    Detector(const Detector&) = delete;
    Detector& operator=(const Detector&) = delete;

    // Registered name, e.g. "camshift".
    virtual std::string name() const = 0;

    // Learns the flat-ground reference from obstacle-free frames (BGR, 8UC3,
    // all the same size). Replaces any earlier calibration.
    virtual Status calibrate(std::span<const cv::Mat> referenceFrames) = 0;
    virtual bool calibrated() const = 0;

    // Runs on one BGR frame of the calibration size. Before calibration it
    // returns a Detection with ready = false. Fills detectMs and stages.
    virtual Detection detect(const cv::Mat& frameBgr) = 0;

    // The background-subtracted image of the last detect() (8UC1 or 8UC3):
    // what the console shows beside the live view. Frame size when maxWidth
    // is 0 or the frame is no wider; otherwise built directly at the size
    // reduceToWidth(frame, maxWidth) gives (each pixel the mean of a whole
    // block, within rounding of reducing the full-size image).
    virtual cv::Mat lastSegmented(int maxWidth = 0) const = 0;

    // Every tunable parameter, and the current values.
    virtual std::vector<ParamDescriptor> describeParams() const = 0;
    virtual ParamValues params() const = 0;
    // Validates all values first; applies none unless all are valid. Names
    // not given keep their value. Changes take effect on the next frame.
    virtual std::vector<ParamError> setParams(const ParamValues& values) = 0;

    // Gives the detector the rig geometry (metric heights and distances).
    // Detectors that cannot use it return an error and keep working without.
    // A calibrated detector applies the new rig to its calibration, or, where
    // the calibration does not carry over (the lattice's weak-pattern mode),
    // becomes uncalibrated and must be calibrated again.
    virtual Status setRigCalibration(const RigCalibration& rig);

    // What the current calibration is (mode None before calibration). The
    // default: Reference once calibrated, with the detector's name.
    virtual CalibrationInfo calibrationInfo() const;

protected:
    Detector() = default;
};

// The smallest whole factor that makes `width` pixels at most `maxWidth`
// wide; 1 when it is no wider or `maxWidth` is 0.
int reductionFactor(int width, int maxWidth);

// `image` reduced by reductionFactor(image.cols, maxWidth), each pixel the
// area average of its block (aspect kept, leftover edge pixels dropped);
// `image` itself when the factor is 1. The reduced pixels live in `buffer`.
cv::Mat reduceToWidth(const cv::Mat& image, int maxWidth, cv::Mat& buffer);

// Names of all registered detectors, default ("lattice") first.
std::vector<std::string> detectorNames();

// Creates the named detector with default parameters; error for an unknown name.
Expected<std::unique_ptr<Detector>> createDetector(const std::string& name);

}  // namespace activelight::vision
