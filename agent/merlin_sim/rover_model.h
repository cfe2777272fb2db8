// The C167 side of the MERLIN rover as activelight-merlin-sim models it:
// motor and steering servo with rate limits, odometry, gyro heading, battery,
// ultrasonic ranges and the controller's own watchdog.
#pragma once

#include "activelight/agent/merlin/protocol.h"

#include <array>
#include <cstdint>

namespace activelight::merlin_sim {

struct RoverModelParams {
    double maxSpeedMps = 2.78;       // motor limit (10 km/h)
    double accelMps2 = 1.0;          // speeding up
    double decelMps2 = 3.0;          // slowing down and braking
    double maxSteeringRad = 0.5;     // servo end stops
    double steeringRateRadS = 1.5;   // servo slew rate
    double wheelbaseM = 0.5;         // for the heading rate
    int watchdogMs = 250;            // motors zeroed this long after the last valid packet
    double batteryV = 24.0;          // full battery
    std::array<double, 4> ultrasonicM{-1.0, -1.0, -1.0, -1.0};
};

class RoverModel {
public:
    explicit RoverModel(RoverModelParams params) : params_(params), battery_(params.batteryV) {}

    // A valid packet from the agent at time nowUs (monotonic microseconds).
    // Returns false when it was ignored as stale (sequence not newer).
    bool onPacket(const agent::merlin::Packet& packet, std::int64_t nowUs);
    // Advances the physics to nowUs; returns true when the watchdog tripped in this step.
    bool advance(std::int64_t nowUs);

    agent::merlin::Telemetry telemetry() const;
    double speedMps() const { return speed_; }
    double targetSpeedMps() const { return targetSpeed_; }
    bool watchdogActive() const { return watchdogActive_; }

private:
    RoverModelParams params_;
    std::int64_t lastValidUs_ = 0;
    std::int64_t lastStepUs_ = 0;
    bool haveSequence_ = false;
    std::uint16_t lastSequence_ = 0;
    bool watchdogActive_ = true;
    std::uint16_t watchdogTrips_ = 0;
    double targetSpeed_ = 0.0;
    double targetSteering_ = 0.0;
    double speed_ = 0.0;
    double steering_ = 0.0;
    double odometry_ = 0.0;
    double heading_ = 0.0;
    double battery_ = 24.0;
};

}  // namespace activelight::merlin_sim
