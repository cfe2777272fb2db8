// Per-frame ground truth from the scene geometry (the labels.csv rule).
#pragma once

#include <optional>
#include <string>

namespace activelight::sim {

// Ground truth of one frame, from the scene geometry (never from the image);
// the same rule as labels.csv in the clip format.
struct GroundTruth {
    bool obstacle = false;
    std::string kind = "none";         // none | positive | negative
    std::optional<double> distanceM;   // rover front to nearest struck obstacle point, metres
};

// Threshold of the clip format: struck surface this far above/below the local ground.
constexpr double kObstacleThresholdM = 0.08;

}  // namespace activelight::sim
