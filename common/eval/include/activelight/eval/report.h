// The Chapter 5 tables: detection ratio and false alarm rate grouped by the
// scenario (shape, type, placement, compression, colour level, frame rate,
// resolution, speed, lighting, surface) and latency by resolution, frame rate
// and compression, for one or several methods side by side; beside them how far
// ahead obstacles are first flagged, the error of the detectors' distance
// estimates and of their per-dot ground heights; text and JSON.
#pragma once

#include "activelight/base/status.h"
#include "activelight/eval/scoring.h"
#include "activelight/media/clip.h"

#include <map>
#include <string>
#include <vector>

namespace activelight::eval {

// One clip replayed through every method of the run.
struct ClipRun {
    std::string name;  // clipName() of the folder
    std::string path;
    media::ClipMeta meta;
    std::vector<media::LabelRow> labels;
    std::vector<std::vector<FrameOutcome>> outcomes;  // one per method, in the report's method order
    // Per method (same order, or empty): why calibration failed, "" when it
    // succeeded. A method that could not calibrate flags nothing on the clip.
    std::vector<std::string> calibrationErrors;
    // Per method (same order, or empty): how the detector calibrated
    // (vision::calibrationModeName: "spot_lattice", "weak_pattern", ...;
    // "none" when it could not).
    std::vector<std::string> calibrationModes;
};

// Detection counts of one method over a group of clips.
struct GroupCell {
    int attempts = 0;
    int hits = 0;
    int scoredClearFrames = 0;
    int falseAlarmFrames = 0;
    int calibrationFailures = 0;  // clips the method could not calibrate on
    double detectionRatio() const { return attempts > 0 ? static_cast<double>(hits) / attempts : 0.0; }
    double falseAlarmRate() const
    {
        return scoredClearFrames > 0 ? static_cast<double>(falseAlarmFrames) / scoredClearFrames : 0.0;
    }
};

struct GroupRow {
    std::string value;  // the group, e.g. "box" or "sand positive"
    int clips = 0;
    std::vector<GroupCell> methods;
};

struct DetectionTable {
    std::string key;     // "shape", "type", ...
    std::string title;   // with the thesis table it reproduces
    std::vector<GroupRow> rows;
};

struct LatencyRow {
    std::string value;  // "320x240", "5 fps", ...
    int clips = 0;
    std::vector<LatencyStats> methods;
};

struct LatencyTable {
    std::string key;
    std::string title;
    std::vector<LatencyRow> rows;
};

struct DistanceRow {
    std::string value;
    int clips = 0;
    std::vector<DistanceStats> methods;
};

struct DistanceTable {
    std::string key;
    std::string title;
    std::vector<DistanceRow> rows;
};

// Height errors of one surface x lighting group (HeightSamples, merged).
struct HeightRow {
    std::string value;  // "indoor dark", ...
    int clips = 0;
    // The group's surface is one of ReportOptions::reliefSurfaces: its
    // figures include the ground's real relief.
    bool relief = false;
    std::vector<HeightStats> methods;
};

struct ReportOptions {
    HeightBand heightBand;
    // Scenario surfaces whose ground has relief that the clips do not carry
    // (activelight-sim's grass, mud_rock and sand: 3-11 mm RMS about the
    // ground plane at the dots, docs/eval.md): their height rows are marked
    // as including it and left out of the figure without relief.
    std::vector<std::string> reliefSurfaces = {"grass", "mud_rock", "sand"};
};

struct Report {
    std::vector<std::string> methods;
    ReportOptions options;
    GroupRow overall;                          // every clip
    std::vector<LatencyStats> overallLatency;  // per method, every frame
    // Per method: the labels' distance at the first flagged obstacle frame of
    // every hit, |estimate - label| on every flagged obstacle frame the
    // detector gave a distance for, and that error on the first flagged
    // obstacle frame of every hit alone.
    std::vector<DistanceStats> overallFlagDistance;
    std::vector<DistanceStats> overallDistanceError;
    std::vector<DistanceStats> overallFirstFlagError;
    std::vector<DistanceTable> flagDistance;    // by rover speed
    std::vector<DistanceTable> firstFlagError;  // by obstacle type
    std::vector<DistanceTable> distanceError;   // by obstacle type
    std::vector<DetectionTable> detection;
    std::vector<LatencyTable> latency;
    // Per method: the dots' height errors on clear frames (heightErrors) over
    // every clip, over the clips whose surface is not a relief surface, and
    // by scenario surface and lighting.
    std::vector<HeightStats> overallHeight;
    std::vector<HeightStats> heightWithoutRelief;
    std::vector<HeightRow> height;
    // scores[clip][method], clips in input order; heights[clip][method] alike.
    std::vector<std::vector<ClipScore>> scores;
    std::vector<std::vector<HeightStats>> heights;
    // Per method: clips per calibration mode (ClipRun::calibrationModes;
    // clips without one are not counted).
    std::vector<std::map<std::string, int>> calibrationModes;
};

// Scores every clip and builds the tables. A clip whose scenario lists the
// thesis tables it belongs to ("tables": ["5", "table7", "shape", ...]) is
// counted only in those tables; a clip without the list counts in all.
Expected<Report> buildReport(const std::vector<std::string>& methods, const std::vector<ClipRun>& runs,
                             const ReportOptions& options = {});

// The tables as aligned text, methods side by side.
std::string formatReport(const Report& report);

// The report and per-clip scores as JSON (pretty-printed).
std::string reportJson(const Report& report, const std::vector<ClipRun>& runs);

}  // namespace activelight::eval
