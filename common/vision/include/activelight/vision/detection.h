// The result of running a detector on one frame: a plain value type that goes
// on the wire, into recordings and into activelight-eval.
#pragma once

#include <opencv2/core/types.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace activelight::vision {

enum class ObstacleKind { None, Positive, Negative };

// "none", "positive", "negative" (the eval CSV and labels.csv spelling).
const char* toString(ObstacleKind kind);
std::optional<ObstacleKind> obstacleKindFromString(const std::string& text);

// Pose of the laser pattern in the image.
struct PatternPose {
    cv::Point2f center{0.0F, 0.0F};  // pixels
    cv::Size2f size{0.0F, 0.0F};     // pixels
    float angleDeg = 0.0F;           // degrees, OpenCV RotatedRect convention
    cv::Point2f shift{0.0F, 0.0F};   // vibration shift against the reference, pixels
};

// Found: matched to a spot, its height a measurement. Missing: no spot.
// Interpolated: missing, its height estimated from consistent neighbours.
// Weak: matched to a peak that stands no clearer of the ground than the
// stray peaks the calibration frames showed near it, so it may be the
// ground's and not the dot's spot: its place is kept and its height is the
// value the hazard rules judged, but it is no measurement (lattice
// detector, `lattice.weak_match_rate`).
enum class DotState : std::uint8_t { Found, Missing, Interpolated, Weak };

// Per-dot data (lattice detector), row-major, rows * cols entries each.
struct DotGrid {
    int rows = 0;
    int cols = 0;
    bool metric = false;               // heights in metres, else normalised units
    std::vector<float> height;         // metres or normalised (a measurement where Found)
    std::vector<DotState> state;
    std::vector<cv::Point2f> reference;  // flat-ground position, pixels
    std::vector<cv::Point2f> measured;   // this frame's position, pixels (reference if missing)
    std::vector<std::uint8_t> hazard;    // 1 = dot is part of the obstacle
};

struct StageTiming {
    std::string stage;  // e.g. "segment", "match", "rules"
    double ms = 0.0;    // milliseconds
};

struct Detection {
    bool ready = true;            // false while the detector is not calibrated
    bool obstacle = false;
    ObstacleKind kind = ObstacleKind::None;
    float confidence = 0.0F;      // 0..1
    std::vector<cv::Rect2f> regions;  // obstacle regions, pixels
    std::optional<float> distanceM;   // rover front to nearest obstacle point, metres
    std::string side;             // "left", "center", "right"; empty when unknown
    // What flagged the obstacle, empty when none is flagged or the detector
    // does not say. Lattice: the hazard rule that fired first - "missing_near"
    // (near-row dots missing), "missing_cluster" (a cluster of dots missing),
    // "height" (dots off the ground plane), "step" (a height step between
    // neighbours), "range" (max-min height); "light_lost" / "light_gained" (a
    // weak pattern's group of dots lost light / gained it).
    std::string rule;
    PatternPose pose;
    DotGrid dots;                 // empty unless the detector measures dots
    std::vector<StageTiming> stages;
    double detectMs = 0.0;        // decoded image -> Detection, milliseconds
};

}  // namespace activelight::vision
