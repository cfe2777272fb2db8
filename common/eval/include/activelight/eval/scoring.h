// Scoring of detector output against labels.csv, as /work/shared/spec/clip-format.md
// defines it: per-clip detection attempts with the grace frame rule, false
// alarms on clear frames, and latency statistics.
#pragma once

#include "activelight/base/status.h"
#include "activelight/media/clip.h"

#include <optional>
#include <string>
#include <vector>

namespace activelight::eval {

// A detector's answer for one frame.
struct FrameOutcome {
    bool obstacle = false;
    std::string kind = "none";  // none | positive | negative
    double ms = 0.0;            // decoded image -> Detection, milliseconds
    // False when the detector was not calibrated (it answered "not ready"):
    // the frame counts as not flagged and is left out of latency figures.
    bool ready = true;
};

// How one detector did on one clip.
struct ClipScore {
    // The clip contains labelled obstacle frames after its calibration
    // frames: it is one detection attempt.
    bool attempt = false;
    // Flagged at least one obstacle frame and raised no false alarm before
    // the first one.
    bool hit = false;
    // A scored clear frame before the first obstacle frame was flagged.
    bool earlyFalseAlarm = false;
    int firstObstacleFrame = -1;  // first labelled obstacle frame, -1 when none
    int graceFrame = -1;          // the frame just before it, -1 when none
    int firstDetectionFrame = -1; // first flagged obstacle frame, -1 when none
    int obstacleFrames = 0;       // labelled 1 (after calibration)
    int detectedObstacleFrames = 0;
    // Frames labelled 0 that count for the false alarm rate: not calibration,
    // not the grace frame.
    int scoredClearFrames = 0;
    int falseAlarmFrames = 0;     // flagged among scoredClearFrames
    bool calibrated = true;       // the detector accepted the clip's calibration frames
};

// Scores one clip. Calibration frames (the first `calibrationFrames`) are
// clear frames by definition: never obstacle frames, never false alarms.
// Error when the outcome and label counts differ.
Expected<ClipScore> scoreClip(const std::vector<media::LabelRow>& labels, int calibrationFrames,
                              const std::vector<FrameOutcome>& frames);

struct LatencyStats {
    int frames = 0;
    double medianMs = 0.0;
    double p99Ms = 0.0;  // nearest-rank 99th percentile
    double maxMs = 0.0;
};

// Median (mean of the two middle values for an even count) and nearest-rank
// 99th percentile; all zero for no samples.
LatencyStats summarizeLatency(std::vector<double> ms);

}  // namespace activelight::eval
