// Live simulated camera: the scenario renderer advanced step by step and driven
// by the rover's motion, for the agent's sim:// camera source.
#pragma once

#include "activelight/base/status.h"
#include "activelight/sim/ground_truth.h"
#include "activelight/vision/rig_calibration.h"

#include <opencv2/core/mat.hpp>

#include <memory>
#include <optional>
#include <string>

namespace activelight::sim {

class LiveSimulation {
public:
    // SCENARIO is a YAML file path or the name of a scenario found as
    // <name>.yaml in the directories of ACTIVELIGHT_SCENARIO_PATH (':'-separated),
    // else in resources/scenarios (e.g. "demo").
    static Expected<std::unique_ptr<LiveSimulation>> open(const std::string& scenario);
    virtual ~LiveSimulation() = default;

    virtual double fps() const = 0;
    virtual int width() const = 0;
    virtual int height() const = 0;

    // Rover motion used by following steps (m/s, rad, left positive). Until
    // called, the scenario's speed and steering are used.
    virtual void setMotion(double speedMps, double steeringRad) = 0;

    // Camera settings as an Axis 212 would accept them: 320x240, 640x480 or
    // 1024x768; fps 1-30; compression 0-100; colour level 0-100. The error
    // names the bad value; on error nothing changes.
    virtual Status setCamera(int width, int height, double fps, int compression,
                             int colourLevel) = 0;

    struct Frame {
        cv::Mat bgr;          // the rendered image (before JPEG compression)
        std::string jpeg;     // the same frame JPEG-encoded at the camera's compression
        double timeS = 0;     // simulated time since open(), seconds
        GroundTruth truth;
    };
    // Advances simulated time by dtS seconds (>= 0) and renders the frame at the new time.
    virtual Frame step(double dtS) = 0;

    // Calibration of the rig at the current camera resolution.
    virtual vision::RigCalibration rig() const = 0;
};

}  // namespace activelight::sim
