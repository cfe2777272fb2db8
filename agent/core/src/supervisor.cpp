// Safety supervisor rules (see supervisor.h).
#include "activelight/agent/supervisor.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

namespace activelight::agent {

namespace {

constexpr double kNeutralMps = 1e-3;

int signOf(double speed)
{
    if (speed > kNeutralMps) {
        return 1;
    }
    if (speed < -kNeutralMps) {
        return -1;
    }
    return 0;
}

bool echoBelow(double range, double limit) { return limit > 0.0 && range >= 0.0 && range < limit; }

}  // namespace

std::int64_t SteadyClock::nowUs() const
{
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

const char* toString(StopReason reason)
{
    switch (reason) {
        case StopReason::NoController:
            return "no_controller";
        case StopReason::Deadman:
            return "deadman";
        case StopReason::CameraLost:
            return "camera_lost";
        case StopReason::LinkDown:
            return "link_down";
        case StopReason::Obstacle:
            return "obstacle";
        case StopReason::Estop:
            return "estop";
        case StopReason::OperatorStop:
            return "operator_stop";
        case StopReason::AwaitingCommand:
            return "awaiting_command";
        case StopReason::DetectorNotReady:
            return "detector_not_ready";
        case StopReason::Shutdown:
            return "shutdown";
        case StopReason::C167Watchdog:
            return "c167_watchdog";
        case StopReason::AgentStalled:
            return "agent_stalled";
    }
    return "unknown";
}

Status SupervisorParams::validate() const
{
    if (deadmanMs < 50 || deadmanMs > 2000) {
        return Status::error("safety.deadman_ms must be in [50, 2000], got " +
                             std::to_string(deadmanMs));
    }
    if (cameraTimeoutMs < 50 || cameraTimeoutMs > 5000) {
        return Status::error("safety.camera_timeout_ms must be in [50, 5000], got " +
                             std::to_string(cameraTimeoutMs));
    }
    if (!(maxSpeedMps >= 0.0 && maxSpeedMps <= 5.0)) {
        return Status::error("safety.max_speed_mps must be in [0, 5], got " +
                             std::to_string(maxSpeedMps));
    }
    if (!(maxReverseMps >= 0.0 && maxReverseMps <= 5.0)) {
        return Status::error("safety.max_reverse_mps must be in [0, 5], got " +
                             std::to_string(maxReverseMps));
    }
    if (!(maxSteeringRad >= 0.0 && maxSteeringRad <= 1.0)) {
        return Status::error("safety.max_steering_rad must be in [0, 1], got " +
                             std::to_string(maxSteeringRad));
    }
    if (!(ultrasonicStopM >= 0.0 && ultrasonicStopM <= 5.0)) {
        return Status::error("safety.ultrasonic_stop_m must be in [0, 5], got " +
                             std::to_string(ultrasonicStopM));
    }
    if (stallStopMs < 40 || stallStopMs > 2000) {
        return Status::error("safety.stall_stop_ms must be in [40, 2000], got " + std::to_string(stallStopMs));
    }
    return Status::ok();
}

Supervisor::Supervisor(SupervisorParams params, const Clock& clock)
    : params_(params), clock_(clock)
{
}

void Supervisor::setController(bool present)
{
    if (controller_ != present) {
        // A new controller starts from a stopped, fresh state.
        lastDriveUs_.reset();
        cmdSpeed_ = 0.0;
        cmdSteering_ = 0.0;
        deadmanHeld_ = false;
    }
    controller_ = present;
}

void Supervisor::onDrive(double speedMps, double steeringRad, bool deadmanHeld)
{
    if (!std::isfinite(speedMps) || !std::isfinite(steeringRad)) {
        speedMps = 0.0;
        steeringRad = 0.0;
        deadmanHeld = false;
    }
    const std::int64_t now = clock_.nowUs();
    // A gap in the commands longer than the deadman is a stop even when no
    // evaluation ran during it (the agent was frozen, or held-back commands
    // arrive in one burst): the held command must not restart the rover.
    if (lastDriveUs_ && now - *lastDriveUs_ > static_cast<std::int64_t>(params_.deadmanMs) * 1000) {
        hold(StopReason::AwaitingCommand);
    }
    lastDriveUs_ = now;
    cmdSpeed_ = speedMps;
    cmdSteering_ = steeringRad;
    deadmanHeld_ = deadmanHeld;
    const int sign = deadmanHeld ? signOf(speedMps) : 0;
    if (awaiting_ && (sign == 0 || sign != stoppedSign_)) {
        awaiting_ = false;
        operatorStop_ = false;
        holdReason_ = StopReason::AwaitingCommand;
    }
}

void Supervisor::hold(StopReason why)
{
    if (awaiting_) {
        return;  // already stopped; the first cause is the one shown
    }
    awaiting_ = true;
    stoppedSign_ = deadmanHeld_ ? signOf(cmdSpeed_) : 0;
    holdReason_ = why;
}

bool Supervisor::onC167WatchdogTrips(std::uint32_t trips)
{
    const bool tripped = c167Trips_ && *c167Trips_ != trips;
    c167Trips_ = trips;
    if (tripped) {
        hold(StopReason::C167Watchdog);
    }
    return tripped;
}

void Supervisor::onStop(bool estop)
{
    if (estop) {
        estop_ = true;
    } else {
        operatorStop_ = true;
    }
    awaiting_ = true;
    holdReason_ = StopReason::AwaitingCommand;
    stoppedSign_ = deadmanHeld_ ? signOf(cmdSpeed_) : 0;
}

void Supervisor::resetEstop()
{
    estop_ = false;
    awaiting_ = true;
    holdReason_ = StopReason::AwaitingCommand;
    stoppedSign_ = deadmanHeld_ ? signOf(cmdSpeed_) : 0;
}

void Supervisor::onFrame(std::int64_t arrivalUs)
{
    if (!lastFrameUs_ || arrivalUs > *lastFrameUs_) {
        lastFrameUs_ = arrivalUs;
    }
}

void Supervisor::onDetection(bool ready, bool obstacle)
{
    lastDetectionUs_ = clock_.nowUs();
    detectorReady_ = ready;
    obstacle_ = ready && obstacle;
}

void Supervisor::setLinkUp(bool up) { linkUp_ = up; }

void Supervisor::onUltrasonic(const std::array<double, 4>& rangesM) { ultrasonic_ = rangesM; }

void Supervisor::shutdown() { shutdown_ = true; }

std::vector<StopReason> Supervisor::blockingReasons(std::int64_t now, double speed) const
{
    std::vector<StopReason> reasons;
    const auto fresh = [now](const std::optional<std::int64_t>& t, int ms) {
        return t && now - *t <= static_cast<std::int64_t>(ms) * 1000;
    };
    if (shutdown_) {
        reasons.push_back(StopReason::Shutdown);
    }
    if (estop_) {
        reasons.push_back(StopReason::Estop);
    }
    if (!controller_) {
        reasons.push_back(StopReason::NoController);
    } else if (lastDriveUs_ && (!deadmanHeld_ || !fresh(lastDriveUs_, params_.deadmanMs))) {
        reasons.push_back(StopReason::Deadman);
    }
    if (!fresh(lastFrameUs_, params_.cameraTimeoutMs)) {
        reasons.push_back(StopReason::CameraLost);
    }
    if (!linkUp_) {
        reasons.push_back(StopReason::LinkDown);
    }
    const int sign = signOf(speed);
    const bool detectorOk = detectorReady_ && fresh(lastDetectionUs_, params_.cameraTimeoutMs);
    if (sign > 0 && params_.requireDetector && !detectorOk) {
        reasons.push_back(StopReason::DetectorNotReady);
    }
    const bool frontEcho = echoBelow(ultrasonic_[0], params_.ultrasonicStopM) ||
                           echoBelow(ultrasonic_[1], params_.ultrasonicStopM);
    const bool rearEcho = echoBelow(ultrasonic_[2], params_.ultrasonicStopM) ||
                          echoBelow(ultrasonic_[3], params_.ultrasonicStopM);
    if ((sign > 0 && (obstacle_ || frontEcho)) || (sign < 0 && rearEcho)) {
        reasons.push_back(StopReason::Obstacle);
    }
    return reasons;
}

DriveOutput Supervisor::evaluate()
{
    const std::int64_t now = clock_.nowUs();
    // Checked before anything is computed, so that the first evaluation after
    // a freeze already sends zero rather than the command held before it.
    if (lastEvaluateUs_ && now - *lastEvaluateUs_ > static_cast<std::int64_t>(params_.stallStopMs) * 1000) {
        ++stalls_;
        lastStallMs_ = (now - *lastEvaluateUs_) / 1000;
        hold(StopReason::AgentStalled);
    }
    lastEvaluateUs_ = now;
    DriveOutput out;
    out.commandedSpeedMps = cmdSpeed_;
    out.commandedSteeringRad = cmdSteering_;
    out.estopLatched = estop_;
    out.reasons = blockingReasons(now, cmdSpeed_);
    if (!out.reasons.empty()) {
        hold(StopReason::AwaitingCommand);
    } else if (awaiting_) {
        out.reasons.push_back(operatorStop_ ? StopReason::OperatorStop : holdReason_);
    }
    if (!out.reasons.empty() || !lastDriveUs_) {
        return out;
    }
    out.speedMps = std::clamp(cmdSpeed_, -params_.maxReverseMps, params_.maxSpeedMps);
    out.steeringRad = std::clamp(cmdSteering_, -params_.maxSteeringRad, params_.maxSteeringRad);
    return out;
}

}  // namespace activelight::agent
