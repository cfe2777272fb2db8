// Rover motion (kinematic bicycle model) and the rig's vibration: pitch, roll,
// yaw and bounce jitter correlated over time, growing with speed and roughness.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>

namespace activelight::sim {

// Pose of the rover frame's origin (ground below the front-edge centre) in the world.
struct RoverPose {
    double x = 0.0;    // metres
    double y = 0.0;    // metres
    double yaw = 0.0;  // radians, left positive
};

constexpr double kWheelbaseM = 0.6;

// Integrates speed (m/s, negative reverses) and front-wheel steering (rad, left positive).
void advancePose(RoverPose& pose, double speedMps, double steeringRad, double dtS);

class Vibration {
public:
    // scale: the scenario's vibration factor; roughnessM: the surface's.
    Vibration(std::uint32_t seed, double scale, double roughnessM);
    // Advances the jitter by dtS >= 0 at the given speed (Ornstein-Uhlenbeck
    // processes discretised exactly, then smoothed, so frame rate barely matters).
    void advance(double dtS, double speedMps);
    // Pitch standard deviation (radians) at a speed, for docs and tests.
    double pitchSigma(double speedMps) const;

    double pitch() const { return out_[0]; }   // radians, nose down positive
    double roll() const { return out_[1]; }    // radians
    double yaw() const { return out_[2]; }     // radians
    double bounce() const { return out_[3]; }  // metres

private:
    cv::RNG rng_;
    double scale_;
    double roughness_;
    double state_[4] = {0, 0, 0, 0};
    double out_[4] = {0, 0, 0, 0};
};

}  // namespace activelight::sim
