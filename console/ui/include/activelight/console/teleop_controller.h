// Teleoperation logic: merges keyboard, on-screen buttons and gamepad into one
// requested drive, sends it at a fixed rate while an input is held (so the
// agent's deadman sees fresh commands), and stops on release, focus loss, a
// dropped session or the e-stop, which latches until reset.
#pragma once

#include <QObject>
#include <QTimer>

#include <array>

namespace activelight::console {

class AgentConnection;

enum class DriveInput { Forward = 0, Backward, Left, Right };

// One gamepad sample: axes in [-1, 1] (forward and left positive).
struct GamepadSample {
    bool connected = false;
    bool deadman = false;  // deadman button held
    double throttle = 0.0;
    double steering = 0.0;
};

class TeleopController final : public QObject {
    Q_OBJECT
public:
    static constexpr int kDriveIntervalMs = 100;  // 10 Hz, well inside the agent's 300 ms deadman

    explicit TeleopController(AgentConnection* connection, QObject* parent = nullptr);

    void setKey(DriveInput input, bool down);
    void setButton(DriveInput input, bool down);
    void setGamepad(const GamepadSample& sample);
    // Releases every held input and stops (focus loss, session lost).
    void releaseAll();
    // Operator stop (space bar, Stop button): releases inputs, sends Stop.
    void stop();
    void emergencyStop();
    void resetEstop();
    // Only a controlling console drives; losing control releases everything.
    void setControlling(bool controlling);

    void setSpeedLimit(double mps);
    void setSteeringLimit(double rad);
    double speedLimit() const { return maxSpeed_; }
    double steeringLimit() const { return maxSteering_; }

    bool isDriving() const { return driving_; }
    bool isEstopLatched() const { return estop_; }
    bool isControlling() const { return controlling_; }
    double requestedSpeed() const { return speed_; }
    double requestedSteering() const { return steering_; }

signals:
    void requestChanged();   // requested speed/steering or driving changed
    void estopChanged(bool latched);
    void refused(const QString& why);  // an input was ignored (not controlling, e-stop)

private:
    void reevaluate();
    void tick();

    AgentConnection* connection_;
    QTimer timer_;
    std::array<bool, 4> keys_{};
    std::array<bool, 4> buttons_{};
    GamepadSample pad_;
    bool controlling_ = false;
    bool estop_ = false;
    bool driving_ = false;
    double speed_ = 0.0;
    double steering_ = 0.0;
    double maxSpeed_ = 0.5;      // m/s; the thesis' teleop speeds are walking pace
    double maxSteering_ = 0.35;  // rad, about 20 degrees
};

}  // namespace activelight::console
