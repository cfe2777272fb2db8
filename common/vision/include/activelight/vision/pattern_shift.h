// MeanShift estimation of the whole laser pattern's shift against its
// flat-ground reference: the rig vibrates, so every detector first cancels
// the common shift before it compares a frame with the reference.
#pragma once

#include "activelight/base/status.h"

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace activelight::vision {

struct PatternShiftParams {
    int maxShiftPx = 16;       // largest shift searched for, pixels
    int maxIterations = 12;    // per MeanShift stage
    // Robust stage: every reference spot runs its own MeanShift in a small
    // window and votes for its displacement; the mode of the votes is the
    // pattern's shift, so spots moved by an obstacle do not drag the estimate
    // (the centroid stage alone would).
    bool robust = true;
    float bandwidthPx = 1.5F;  // MeanShift kernel radius in displacement space
};

struct PatternShift {
    cv::Point2f shift{0.0F, 0.0F};  // pattern position minus reference, pixels (+x right, +y down)
    int iterations = 0;             // MeanShift iterations used, both stages
    int votes = 0;                  // spots supporting the mode (robust stage), else 0
    bool valid = false;             // false without a reference or without laser pixels
};

// The non-zero pixels of an 8UC1 mask inside a rectangle: their number and
// the sums of their columns and rows (image coordinates), exact integers.
// cv::moments(mask(r), true) gives the same m00, and m10, m01 once its
// origin (r's corner) is moved back: m10 = sumX - r.x * count.
struct MaskMoments {
    std::int64_t count = 0;
    std::int64_t sumX = 0;
    std::int64_t sumY = 0;
};
// r is clipped to the mask; the mask must be 8UC1 (empty result otherwise).
MaskMoments maskMoments(const cv::Mat& mask, cv::Rect r);

class PatternShiftEstimator {
public:
    explicit PatternShiftEstimator(PatternShiftParams params = {});

    // referenceMask: 8UC1 laser mask of the flat-ground pattern (frame size);
    // window: the region holding the pattern (clipped to the frame).
    Status setReference(const cv::Mat& referenceMask, cv::Rect window);
    bool hasReference() const { return !window_.empty(); }
    void setParams(const PatternShiftParams& params) { params_ = params; }
    const PatternShiftParams& params() const { return params_; }

    // Shift of the pattern in `mask` (8UC1, frame size) against the reference.
    PatternShift estimate(const cv::Mat& mask);

    // Reference spot centres (pixels), as found in the reference mask.
    const std::vector<cv::Point2f>& referenceSpots() const { return spots_; }

private:
    // The window's sums of the last centroid computed, for the next one.
    struct WindowSums {
        cv::Rect window;
        MaskMoments moments;
        bool valid = false;
    };
    bool windowCentroid(const cv::Mat& mask, cv::Point offset, cv::Point2f& centroid,
                        WindowSums* last = nullptr) const;
    // Votes of every reference spot for a shift near `prior`, then their mode;
    // returns the number of votes supporting the mode. With `reusePaths`, a
    // spot that starts on the path it settled along in the previous call (on
    // the same mask) votes as it did then.
    int robustMode(const cv::Mat& mask, cv::Point2f prior, cv::Point2f& mode, int& iterations,
                   bool reusePaths);

    static constexpr int kSpotIterations = 5;  // per-spot MeanShift iterations
    // A spot's MeanShift path: the rounded window centres it visited, when it
    // settled (length 0 otherwise), and where.
    struct SpotPath {
        std::array<cv::Point, kSpotIterations> centres{};
        int length = 0;
        cv::Point2f settledAt{0.0F, 0.0F};
    };

    PatternShiftParams params_;
    cv::Rect window_;
    cv::Size frameSize_;
    cv::Point2f referenceCentroid_{0.0F, 0.0F};
    std::vector<cv::Point2f> spots_;
    std::vector<int> spotRadius_;  // per-spot MeanShift window half-size, pixels
    // Scratch reused between frames.
    cv::Mat labels_;
    cv::Mat stats_;
    cv::Mat centroids_;
    std::vector<cv::Point2f> votes_;
    std::vector<SpotPath> paths_;
    std::vector<float> xs_;
    std::vector<float> ys_;
};

// Centres of the connected laser spots of an 8UC1 mask inside roi, pixels;
// spots smaller than minArea pixels are ignored. Scratch mats are reused.
std::vector<cv::Point2f> spotCentres(const cv::Mat& mask, cv::Rect roi, int minArea,
                                     cv::Mat& labels, cv::Mat& stats, cv::Mat& centroids);

// Spot centres of a reference mask, where the dense far rows' spots may touch:
// spots are the peaks of the smoothed mask, so touching spots stay apart.
std::vector<cv::Point2f> separatedSpotCentres(const cv::Mat& mask, cv::Rect roi);

}  // namespace activelight::vision
