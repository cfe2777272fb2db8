// Replays clips through detectors: calibration on the first frames, every
// frame timed from decoded image to Detection, clips spread over threads.
#pragma once

#include "activelight/base/status.h"
#include "activelight/eval/report.h"
#include "activelight/vision/detector.h"
#include "activelight/vision/rig_calibration.h"

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace activelight::evaltool {

// Frames the runner keeps decoded for calibration; a clip asking for more is
// rejected (it would hold hundreds of megabytes per job).
inline constexpr int kMaxCalibrationFrames = 300;

// Makes a configured detector (profile applied) for a method name.
using DetectorFactory = std::function<Expected<std::unique_ptr<vision::Detector>>(const std::string& method)>;

struct RunOptions {
    std::vector<std::string> methods;
    DetectorFactory makeDetector;
    // Rig for every clip (--rig); without it CLIP/rig.json or CLIP/rig.yaml is
    // used when present.
    std::optional<vision::RigCalibration> rig;
    // The dots the height figures count (--height-band): the runner keeps only
    // those found dots once a clip is done.
    eval::HeightBand heightBand;
    int jobs = 1;
    bool progress = true;  // one line per finished clip on stderr
};

// Replays one clip through every method (each frame decoded once, given to
// each detector in turn). Errors name the clip file and the problem.
Expected<eval::ClipRun> runClip(const std::string& clipDir, const RunOptions& options);

struct ClipOutcome {
    std::string clipDir;
    std::optional<eval::ClipRun> run;  // set on success
    std::string error;                 // set on failure
};

// Runs every clip on `options.jobs` threads; results in input order.
std::vector<ClipOutcome> runClips(const std::vector<std::string>& clipDirs, const RunOptions& options);

}  // namespace activelight::evaltool
