// TeleopController: fixed-rate drive commands with deadman semantics.
#include "activelight/console/teleop_controller.h"

#include "activelight/console/agent_connection.h"

#include <algorithm>
#include <cmath>

namespace activelight::console {
namespace {

constexpr std::size_t idx(DriveInput input) { return static_cast<std::size_t>(input); }

}  // namespace

TeleopController::TeleopController(AgentConnection* connection, QObject* parent)
    : QObject(parent), connection_(connection)
{
    timer_.setInterval(kDriveIntervalMs);
    timer_.setTimerType(Qt::PreciseTimer);
    connect(&timer_, &QTimer::timeout, this, &TeleopController::tick);
    connect(connection_, &AgentConnection::sessionLost, this, [this] {
        controlling_ = false;
        releaseAll();
    });
}

void TeleopController::setKey(DriveInput input, bool down)
{
    keys_[idx(input)] = down;
    reevaluate();
}

void TeleopController::setButton(DriveInput input, bool down)
{
    buttons_[idx(input)] = down;
    reevaluate();
}

void TeleopController::setGamepad(const GamepadSample& sample)
{
    pad_ = sample;
    reevaluate();
}

void TeleopController::releaseAll()
{
    keys_ = {};
    buttons_ = {};
    pad_.deadman = false;
    reevaluate();
}

void TeleopController::stop()
{
    releaseAll();
    connection_->sendStop(false);
}

void TeleopController::emergencyStop()
{
    // Sent even when not controlling: the agent decides whether to honour it,
    // and a stop that might be ignored is better than none.
    connection_->sendStop(true);
    const bool changed = !estop_;
    estop_ = true;
    releaseAll();
    if (changed) {
        emit estopChanged(true);
    }
}

void TeleopController::resetEstop()
{
    if (!estop_) {
        return;
    }
    connection_->sendResetEstop();
    estop_ = false;
    releaseAll();  // after a reset the rover waits for a fresh press
    emit estopChanged(false);
}

void TeleopController::setControlling(bool controlling)
{
    if (controlling_ == controlling) {
        return;
    }
    controlling_ = controlling;
    if (!controlling) {
        releaseAll();
    }
}

void TeleopController::setSpeedLimit(double mps)
{
    maxSpeed_ = std::max(0.0, mps);
    reevaluate();
}

void TeleopController::setSteeringLimit(double rad)
{
    maxSteering_ = std::max(0.0, rad);
    reevaluate();
}

void TeleopController::reevaluate()
{
    auto held = [this](DriveInput i) { return keys_[idx(i)] || buttons_[idx(i)]; };
    double throttle = (held(DriveInput::Forward) ? 1.0 : 0.0) - (held(DriveInput::Backward) ? 1.0 : 0.0);
    double steer = (held(DriveInput::Left) ? 1.0 : 0.0) - (held(DriveInput::Right) ? 1.0 : 0.0);
    bool active = std::any_of(keys_.begin(), keys_.end(), [](bool b) { return b; }) ||
                  std::any_of(buttons_.begin(), buttons_.end(), [](bool b) { return b; });
    if (!active && pad_.connected && pad_.deadman) {
        throttle = std::clamp(pad_.throttle, -1.0, 1.0);
        steer = std::clamp(pad_.steering, -1.0, 1.0);
        active = true;
    }
    if (active && (!controlling_ || estop_)) {
        emit refused(estop_ ? tr("E-stop is latched: reset it before driving")
                            : tr("Watching only: take control to drive"));
        keys_ = {};
        buttons_ = {};
        active = false;
    }
    const double speed = active ? throttle * maxSpeed_ : 0.0;
    const double steering = active ? steer * maxSteering_ : 0.0;
    const bool wasDriving = driving_;
    const bool changed = wasDriving != active || speed != speed_ || steering != steering_;
    driving_ = active;
    speed_ = speed;
    steering_ = steering;
    if (active && !wasDriving) {
        tick();  // the first command goes out at once, then at the fixed rate
        timer_.start();
    } else if (!active && wasDriving) {
        timer_.stop();
        connection_->sendStop(false);  // zero now instead of after the deadman timeout
    }
    if (changed) {
        emit requestChanged();
    }
}

void TeleopController::tick()
{
    if (!driving_) {
        timer_.stop();
        return;
    }
    connection_->sendDrive(speed_, steering_, true);
}

}  // namespace activelight::console
