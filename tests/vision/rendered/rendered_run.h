// One detector run on a scene rendered by the simulator (activelight_sim), as
// the rendered-scene tests of the thesis detectors and of the lattice detector
// score it: calibrate on the first frames, then step the scene until the
// obstacle has been flagged or the frames run out, counting the clear frames
// seen before the obstacle and the alarms among them.
#pragma once

#include "activelight/sim/live_simulation.h"
#include "activelight/vision/detector.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <string>
#include <vector>

namespace activelight::vision::rendered {

struct RunOptions {
    int calibrationFrames = 10;
    int frames = 40;
    // Decode each frame from the camera's JPEG, as recorded clips are, rather
    // than using the renderer's image.
    bool throughJpeg = false;
    // Give the detector the simulator's rig calibration before calibrating.
    bool rigCalibration = false;
    // Detector settings applied before calibrating (none: the defaults).
    ParamValues params;
};

struct Outcome {
    bool calibrated = false;
    bool hit = false;
    int earlyAlarms = 0;
    int clearFrames = 0;
};

inline cv::Mat decoded(const sim::LiveSimulation::Frame& frame)
{
    const std::vector<uchar> bytes(frame.jpeg.begin(), frame.jpeg.end());
    return cv::imdecode(bytes, cv::IMREAD_COLOR);
}

inline Outcome run(const std::string& detectorName, const std::string& scenarioPath, const RunOptions& options)
{
    Outcome result;
    auto sim = sim::LiveSimulation::open(scenarioPath);
    EXPECT_TRUE(sim) << sim.error();
    if (!sim) {
        return result;
    }
    auto created = createDetector(detectorName);
    EXPECT_TRUE(created) << detectorName;
    if (!created) {
        return result;
    }
    auto& detector = *created;
    if (!options.params.empty()) {
        EXPECT_TRUE(detector->setParams(options.params).empty()) << scenarioPath;
    }
    if (options.rigCalibration) {
        EXPECT_TRUE(detector->setRigCalibration((*sim)->rig()).isOk());
    }
    const auto image = [&](const sim::LiveSimulation::Frame& frame) {
        return options.throughJpeg ? decoded(frame) : frame.bgr.clone();
    };
    const double dt = 1.0 / (*sim)->fps();
    std::vector<cv::Mat> calibration;
    for (int i = 0; i < options.calibrationFrames; ++i) {
        calibration.push_back(image((*sim)->step(i == 0 ? 0.0 : dt)));
    }
    const Status s = detector->calibrate(calibration);
    EXPECT_TRUE(s.isOk()) << scenarioPath << ": " << s.message();
    result.calibrated = s.isOk();
    bool seenObstacle = false;
    for (int i = 0; i < options.frames && result.calibrated && !result.hit; ++i) {
        const auto frame = (*sim)->step(dt);
        const bool flagged = detector->detect(image(frame)).obstacle;
        if (frame.truth.obstacle) {
            seenObstacle = true;
            result.hit = result.hit || flagged;
        } else if (!seenObstacle) {
            ++result.clearFrames;
            result.earlyAlarms += flagged ? 1 : 0;
        }
    }
    return result;
}

}  // namespace activelight::vision::rendered
