// Motor, steering, odometry and watchdog model of the simulated C167.
#include "rover_model.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace activelight::merlin_sim {

namespace {

double approach(double value, double target, double maxStep)
{
    if (value < target) {
        return std::min(target, value + maxStep);
    }
    return std::max(target, value - maxStep);
}

}  // namespace

bool RoverModel::onPacket(const agent::merlin::Packet& packet, std::int64_t nowUs)
{
    using agent::merlin::PacketType;
    // After a watchdog trip any sequence is accepted: the agent may have restarted.
    if (haveSequence_ && !watchdogActive_ &&
        !agent::merlin::sequenceNewer(packet.sequence, lastSequence_)) {
        return false;
    }
    switch (packet.type) {
        case PacketType::Drive: {
            const auto command = agent::merlin::decodeDrivePayload(packet.payload);
            if (!command) {
                return false;
            }
            targetSpeed_ = std::clamp(command->speedMps, -params_.maxSpeedMps, params_.maxSpeedMps);
            targetSteering_ =
                std::clamp(command->steeringRad, -params_.maxSteeringRad, params_.maxSteeringRad);
            break;
        }
        case PacketType::Stop:
        case PacketType::Heartbeat:
            targetSpeed_ = 0.0;
            targetSteering_ = 0.0;
            break;
        case PacketType::Telemetry:
            return false;  // not ours
    }
    haveSequence_ = true;
    lastSequence_ = packet.sequence;
    lastValidUs_ = nowUs;
    watchdogActive_ = false;
    return true;
}

bool RoverModel::advance(std::int64_t nowUs)
{
    if (lastStepUs_ == 0) {
        lastStepUs_ = nowUs;
    }
    const double dt = std::max(0.0, static_cast<double>(nowUs - lastStepUs_) * 1e-6);
    lastStepUs_ = nowUs;
    bool tripped = false;
    if (!watchdogActive_ && nowUs - lastValidUs_ > static_cast<std::int64_t>(params_.watchdogMs) * 1000) {
        watchdogActive_ = true;
        ++watchdogTrips_;
        tripped = true;
    }
    if (watchdogActive_) {
        // The watchdog cuts motor power at once: the output is zero, the rover coasts to a halt.
        targetSpeed_ = 0.0;
        targetSteering_ = 0.0;
    }
    const bool slowing = std::abs(targetSpeed_) < std::abs(speed_) || targetSpeed_ * speed_ < 0.0;
    speed_ = approach(speed_, targetSpeed_, (slowing ? params_.decelMps2 : params_.accelMps2) * dt);
    steering_ = approach(steering_, targetSteering_, params_.steeringRateRadS * dt);
    odometry_ += speed_ * dt;
    heading_ += speed_ / params_.wheelbaseM * std::tan(steering_) * dt;
    heading_ = std::remainder(heading_, 2.0 * std::numbers::pi);
    // A slow drain under load: about 1 V per hour at full speed.
    battery_ = std::max(18.0, battery_ - std::abs(speed_) / params_.maxSpeedMps * dt / 3600.0);
    return tripped;
}

agent::merlin::Telemetry RoverModel::telemetry() const
{
    agent::merlin::Telemetry t;
    t.wheelSpeedMps = speed_;
    t.steeringRad = steering_;
    t.odometryM = odometry_;
    t.headingRad = heading_;
    t.batteryV = battery_;
    t.ultrasonicM = params_.ultrasonicM;
    t.motorsEnabled = !watchdogActive_ && targetSpeed_ != 0.0;
    t.watchdogActive = watchdogActive_;
    t.watchdogTrips = watchdogTrips_;
    t.lastRxSequence = lastSequence_;
    return t;
}

}  // namespace activelight::merlin_sim
