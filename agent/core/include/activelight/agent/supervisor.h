// The safety supervisor: the only place that decides the drive output sent to
// the C167. Pure logic on an injected clock, so every rule is unit-tested.
#pragma once

#include "activelight/base/status.h"

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace activelight::agent {

// Monotonic time source in microseconds (steady clock in the agent, a fake in tests).
class Clock {
public:
    virtual ~Clock() = default;
    virtual std::int64_t nowUs() const = 0;
};

// The steady clock of the process.
class SteadyClock final : public Clock {
public:
    std::int64_t nowUs() const override;
};

// Why the output is zero; mirrors proto StopReason.
enum class StopReason {
    NoController,
    Deadman,
    CameraLost,
    LinkDown,
    Obstacle,
    Estop,
    OperatorStop,
    AwaitingCommand,
    DetectorNotReady,
    Shutdown,
};

const char* toString(StopReason reason);

struct SupervisorParams {
    int deadmanMs = 300;             // zero when the last drive command is older
    int cameraTimeoutMs = 500;       // zero when the last frame/detection is older
    double maxSpeedMps = 2.78;       // forward limit (10 km/h)
    double maxReverseMps = 1.0;      // reverse limit (positive number)
    double maxSteeringRad = 0.5;     // |steering| limit
    bool requireDetector = true;     // forward motion needs a calibrated, fresh detector
    double ultrasonicStopM = 0.3;    // an echo nearer than this blocks that direction; 0 = off

    Status validate() const;
};

struct DriveOutput {
    double speedMps = 0.0;
    double steeringRad = 0.0;
    double commandedSpeedMps = 0.0;
    double commandedSteeringRad = 0.0;
    std::vector<StopReason> reasons;  // empty when driving (or commanded zero)
    bool estopLatched = false;
    bool isZero() const { return speedMps == 0.0 && steeringRad == 0.0; }
};

// Rules (all must hold for a non-zero output):
//  - a console holds control and its last Drive is fresher than deadmanMs and
//    has the deadman held;
//  - a camera frame and a detection are fresher than cameraTimeoutMs;
//  - the MERLIN link is up;
//  - no obstacle is flagged in the direction of travel (the camera and the
//    front ultrasonics look forward; the rear ultrasonics guard reversing);
//  - no e-stop latched, no shutdown.
// After any stop the output stays zero until the operator re-arms: a Drive
// that is neutral (zero speed or deadman released) or reverses the direction
// that was stopped. That keeps a flickering detection from restarting a
// rover whose operator still holds "forward".
class Supervisor {
public:
    Supervisor(SupervisorParams params, const Clock& clock);

    const SupervisorParams& params() const { return params_; }
    void setParams(const SupervisorParams& params) { params_ = params; }

    void setController(bool present);
    void onDrive(double speedMps, double steeringRad, bool deadmanHeld);
    // estop = true latches until resetEstop().
    void onStop(bool estop);
    void resetEstop();
    // Camera frame arrival, in the clock's time base.
    void onFrame(std::int64_t arrivalUs);
    // Latest detection: ready = detector calibrated.
    void onDetection(bool ready, bool obstacle);
    void setLinkUp(bool up);
    // front-left, front-right, rear-left, rear-right; negative = no echo.
    void onUltrasonic(const std::array<double, 4>& rangesM);
    void shutdown();

    // Applies every rule at the clock's current time.
    DriveOutput evaluate();

private:
    std::vector<StopReason> blockingReasons(std::int64_t now, double speed) const;

    SupervisorParams params_;
    const Clock& clock_;

    bool controller_ = false;
    std::optional<std::int64_t> lastDriveUs_;
    double cmdSpeed_ = 0.0;
    double cmdSteering_ = 0.0;
    bool deadmanHeld_ = false;
    bool estop_ = false;
    bool operatorStop_ = false;
    bool shutdown_ = false;
    std::optional<std::int64_t> lastFrameUs_;
    std::optional<std::int64_t> lastDetectionUs_;
    bool detectorReady_ = false;
    bool obstacle_ = false;
    bool linkUp_ = false;
    std::array<double, 4> ultrasonic_{-1.0, -1.0, -1.0, -1.0};
    // Set by any stop; cleared by a re-arming Drive.
    bool awaiting_ = true;
    int stoppedSign_ = 0;  // sign of the command that was stopped
};

}  // namespace activelight::agent
