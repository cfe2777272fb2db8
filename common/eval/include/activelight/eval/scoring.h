// Scoring of detector output against labels.csv, as /work/shared/spec/clip-format.md
// defines it: per-clip detection attempts with the grace frame rule, false
// alarms on clear frames, latency statistics, how far ahead obstacles are
// flagged and how well their distance is estimated, and how well detectors
// that measure every laser dot measure the clear ground's height.
#pragma once

#include "activelight/base/status.h"
#include "activelight/media/clip.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace activelight::eval {

// What a frame's answer says about the heights of the laser dots.
enum class DotHeights : std::uint8_t {
    None,        // no per-dot height grid (the detector does not measure dots, or was not ready)
    Normalised,  // a grid whose heights are not in metres (no rig calibration)
    Metric,      // heights in metres
};

// "none", "normalised", "metric" (the JSON spelling).
const char* toString(DotHeights heights);

// One dot of the detector's grid, as the height scoring reads it.
struct DotHeight {
    float heightM = 0.0F;  // the detector's height of the struck ground over the ground plane, metres
    float aheadM = 0.0F;   // the dot's beam on flat ground: distance ahead of the rover front, metres
    // The detector measured the dot's height (found on its spot); false for
    // a dot it did not measure (missing, interpolated, or matched without
    // vouching for it), which counts only in the coverage.
    bool measured = true;
};

// A detector's answer for one frame.
struct FrameOutcome {
    bool obstacle = false;
    std::string kind = "none";  // none | positive | negative
    double ms = 0.0;            // decoded image -> Detection, milliseconds
    // False when the detector was not calibrated (it answered "not ready"):
    // the frame counts as not flagged and is left out of latency figures.
    bool ready = true;
    // The detector's distance from the rover front to the obstacle, metres,
    // when it flagged one and measured it (detectors with a rig calibration).
    std::optional<double> distanceM;
    DotHeights dotHeights = DotHeights::None;
    // Metric only: every dot of the grid whose distance ahead is known,
    // measured or not.
    std::vector<DotHeight> foundDots;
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
    // labels.csv's distance_m of firstDetectionFrame: how far ahead of the
    // rover front the obstacle was when it was first flagged.
    std::optional<double> firstDetectionDistanceM;
    // |estimate - label| on firstDetectionFrame, when the detector measured
    // the distance there (the distance it would stop the rover by).
    std::optional<double> firstDetectionDistanceErrorM;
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

// Distances in metres: how far ahead obstacles were first flagged, or the
// error of the detector's distance estimates.
struct DistanceStats {
    int samples = 0;
    double minM = 0.0;
    double medianM = 0.0;  // mean of the two middle values for an even count
    double p90M = 0.0;     // nearest-rank 90th percentile
    double maxM = 0.0;
};

// All zero for no samples.
DistanceStats summarizeDistances(std::vector<double> metres);

// |estimate - label| for every frame after calibration that is labelled an
// obstacle with a distance_m and that the detector flagged with a distance.
// Error when the outcome and label counts differ.
Expected<std::vector<double>> distanceErrors(const std::vector<media::LabelRow>& labels, int calibrationFrames,
                                             const std::vector<FrameOutcome>& frames);

// The distances ahead of the rover front (metres, both included) whose dots
// the height figures count.
struct HeightBand {
    double nearM = 2.0;
    double farM = 3.0;
};
inline constexpr double kMaxHeightBandM = 50.0;

// "NEAR,FAR" in metres with 0 <= NEAR < FAR <= 50; the error names the
// --height-band option and that range.
Expected<HeightBand> parseHeightBand(const std::string& text);

// Height errors of one clip: on its clear frames before any obstacle (after
// the calibration frames, before the grace frame; frames labelled 0 after an
// obstacle run are left out, as the obstacle may still stand in the pattern
// below the 0.08 m threshold), every found dot within the band, its height
// minus the truth. The truth is the ground plane (0 m): a clear frame's
// labels say no more than that the struck ground lies within 0.08 m of it,
// so relief of rough ground counts as error.
struct HeightSamples {
    DotHeights heights = DotHeights::None;  // the most any of those frames gave (metric > normalised > none)
    int frames = 0;                         // those frames with metric heights
    std::vector<double> errorsM;            // metric frames only, the measured dots
    long bandDots = 0;                      // the grid's dots in the band on those frames, measured or not
};
// Error when the outcome and label counts differ.
Expected<HeightSamples> heightErrors(const std::vector<media::LabelRow>& labels, int calibrationFrames,
                                     const std::vector<FrameOutcome>& frames, const HeightBand& band);

// Drops every found dot heightErrors(labels, calibrationFrames, frames, band)
// does not read: the dots of frames outside its clear run and the dots
// outside the band. The height samples stay the same; a clip's frames then
// hold a few dots each instead of every found dot, so a long evaluation does
// not keep them all until its report. Error when the counts differ.
Status keepScoredDots(const std::vector<media::LabelRow>& labels, int calibrationFrames,
                      std::vector<FrameOutcome>& frames, const HeightBand& band);

struct HeightStats {
    DotHeights heights = DotHeights::None;
    int frames = 0;
    int samples = 0;
    double rmsM = 0.0;
    double medianAbsM = 0.0;  // median |error| (mean of the two middle values for an even count)
    double p95AbsM = 0.0;     // nearest-rank 95th percentile of |error|
    double biasM = 0.0;       // mean error (negative: read low)
    double maxAbsM = 0.0;
    long bandDots = 0;      // the grid's dots in the band, measured or not
    double coverage = 0.0;  // samples / bandDots: the share of them that carry a height (0 without any)
};

// The samples of one or several clips merged (heights: the most any gave);
// figures all zero without samples.
HeightStats summarizeHeights(const std::vector<const HeightSamples*>& clips);

}  // namespace activelight::eval
