// Writing simulated clips (video.avi, labels.csv, meta.json, plus rig.json and
// scenario.yaml) and the parallel matrix run behind `activelight-sim`.
#pragma once

#include "activelight/base/status.h"
#include "activelight/sim/scenario.h"

#include <functional>
#include <string>
#include <vector>

namespace activelight::sim {

struct ClipStats {
    int frames = 0;
    int obstacleFrames = 0;
    double renderMs = 0.0;  // total render time, milliseconds
    double encodeMs = 0.0;  // total JPEG encode time, milliseconds
};

// Renders one scenario into the clip folder `dir` (created). Fails if an
// obstacle is struck during the calibration frames.
Status renderClip(const Scenario& scenario, const std::string& dir, ClipStats* stats = nullptr);

// Renders every scenario into root/<folderName> on `threads` threads.
// `progress` is called (from worker threads, serialised) after each clip.
Status renderMany(const std::vector<Scenario>& scenarios, const std::string& root, int threads,
                  const std::function<void(const Scenario&, const ClipStats&)>& progress);

}  // namespace activelight::sim
