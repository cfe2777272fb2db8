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
    C167Watchdog,   // the C167's watchdog tripped; needs a fresh command
    AgentStalled,   // the agent itself was not scheduled long enough for it to trip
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
    // A gap longer than this between two evaluations (the agent frozen or
    // starved) is a stop that needs a fresh command: the C167 zeroes its
    // motors 250 ms after the last packet, which comes every 1/send_rate_hz,
    // so a longer gap may have tripped it, and the held command must not
    // restart the rover when the agent runs again.
    int stallStopMs = 150;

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
// rover whose operator still holds "forward". Stops include a trip of the
// C167's own watchdog (telemetry) and a gap in the supervisor's own
// evaluations longer than stallStopMs (a frozen agent).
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
    // The C167's watchdog trip counter from its telemetry. A change (after the
    // first value seen) is a stop that needs a fresh command; returns true then.
    bool onC167WatchdogTrips(std::uint32_t trips);
    void shutdown();

    // Applies every rule at the clock's current time.
    DriveOutput evaluate();
    // Evaluations that found a gap above stallStopMs, and the last gap.
    std::uint64_t stalls() const { return stalls_; }
    std::int64_t lastStallMs() const { return lastStallMs_; }

private:
    std::vector<StopReason> blockingReasons(std::int64_t now, double speed) const;
    // Stops until a fresh command; `why` is shown while nothing else blocks.
    void hold(StopReason why);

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
    StopReason holdReason_ = StopReason::AwaitingCommand;
    std::optional<std::int64_t> lastEvaluateUs_;
    std::optional<std::uint32_t> c167Trips_;
    std::uint64_t stalls_ = 0;
    std::int64_t lastStallMs_ = 0;
};

}  // namespace activelight::agent
