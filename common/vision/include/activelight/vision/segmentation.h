// Laser-versus-background segmentation: five methods behind one interface,
// all configured by one validated, self-describing parameter set ("segment.*").
#pragma once

#include "activelight/base/status.h"
#include "activelight/vision/params.h"

#include <opencv2/core/mat.hpp>

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace activelight::vision {

// Every method's parameters. A detector embeds one of these and exposes it
// under the names given in the comments (its own defaults may differ).
struct SegmentationParams {
    std::string method = "hsv";  // segment.method: threshold|adaptive|rgb|hsv|backproject|contrast

    // threshold: red channel > level.
    bool thresholdAuto = true;   // segment.threshold.auto: learn level from reference frames
    int thresholdLevel = 200;    // segment.threshold.level, 0..255 (used when auto is off)
    int thresholdMargin = 10;    // segment.threshold.margin: added to the learned level

    // adaptive: red channel > local mean (block x block) + c.
    int adaptiveBlock = 15;      // segment.adaptive.block_size, odd, px
    double adaptiveC = 25.0;     // segment.adaptive.c, grey levels above the local mean

    // rgb dominance: red > u*blue and red > v*green and red >= minRed.
    double rgbU = 1.5;           // segment.rgb.u
    double rgbV = 1.5;           // segment.rgb.v
    int rgbMinRed = 100;         // segment.rgb.min_red

    // hsv: hue in [hueLow, hueHigh] (wrapping through 0 when hueLow > hueHigh,
    // OpenCV hue 0..179), saturation >= satMin, value >= valMin.
    int hueLow = 165;            // segment.hsv.hue_low
    int hueHigh = 12;            // segment.hsv.hue_high
    int satMin = 90;             // segment.hsv.sat_min
    int valMin = 110;            // segment.hsv.val_min

    // backproject: hue/saturation ratio histogram of laser pixels (found by the
    // hsv rule) over all pixels of the reference frames; probability >= threshold.
    int bpHueBins = 30;          // segment.backproject.hue_bins
    int bpSatBins = 8;           // segment.backproject.sat_bins
    int bpThreshold = 100;       // segment.backproject.threshold, 0..255

    // contrast: redness (red minus the brighter of green and blue) above the
    // lowest redness within block x block px (the ground nearby) by more than
    // the median plus k times the noise (median absolute deviation) of that
    // difference over the reference frames: follows the ambient light's
    // level and colour instead of fixed colour floors.
    int contrastBlock = 15;      // segment.contrast.block, odd, px
    double contrastK = 4.0;      // segment.contrast.k, x noise

    // Saturated laser cores look white or pale: pixels whose brightest channel
    // is >= whiteMin within whiteReach px of a laser pixel count as laser
    // (rgb, hsv, backproject).
    bool whiteCores = true;      // segment.white.enabled
    int whiteMin = 220;          // segment.white.min_level
    int whiteReach = 3;          // segment.white.reach, px
};

// "threshold", "adaptive", "rgb", "hsv", "backproject", "contrast".
std::vector<std::string> segmenterNames();

// The "segment.*" descriptors (defaults taken from `defaults`), the values of
// a parameter set, and validated all-or-nothing updates (keys outside
// "segment.*" are reported as unknown).
std::vector<ParamDescriptor> describeSegmentationParams(const SegmentationParams& defaults = {});
ParamValues segmentationValues(const SegmentationParams& params);
std::vector<ParamError> applySegmentationValues(SegmentationParams& params,
                                                const ParamValues& values);

class Segmenter {
public:
    virtual ~Segmenter() = default;
    Segmenter(const Segmenter&) = delete;
    Segmenter& operator=(const Segmenter&) = delete;

    virtual std::string name() const = 0;

    // Learns from obstacle-free BGR reference frames (auto threshold level,
    // colour histogram). Methods that learn nothing return ok.
    virtual Status learn(std::span<const cv::Mat> referenceFrames) = 0;

    // Writes 255 (laser) or 0 into `mask` for the pixels of `roi` (clipped to
    // the frame); `mask` is made 8UC1 of the frame size if it is not, and is
    // left untouched outside `roi`. Buffers are reused between calls.
    virtual void segment(const cv::Mat& frameBgr, cv::Rect roi, cv::Mat& mask) = 0;

    // HSV (OpenCV 8-bit ranges) of the last segmented ROI when the method
    // computed it, else empty; lets callers avoid a second conversion.
    virtual const cv::Mat& lastHsv() const = 0;

protected:
    Segmenter() = default;
};

// Creates the method named by params.method; error for an unknown name.
Expected<std::unique_ptr<Segmenter>> createSegmenter(const SegmentationParams& params);

// The background-subtracted view: the frame where the mask is set, black elsewhere.
cv::Mat backgroundSubtracted(const cv::Mat& frameBgr, const cv::Mat& mask);

}  // namespace activelight::vision
