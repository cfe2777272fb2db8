// Teleop widgets: press-and-hold drive buttons, speed and steering limits, the
// requested drive beside the agent's actual output, and the stop reasons.
#pragma once

#include <QWidget>

class QLabel;
class QPushButton;
class QSlider;

namespace activelight::proto {
class DriveState;
}

namespace activelight::console {

class TeleopController;
class GamepadInput;

class TeleopPanel final : public QWidget {
    Q_OBJECT
public:
    TeleopPanel(TeleopController* teleop, GamepadInput* gamepad, QWidget* parent = nullptr);

    void applyDriveState(const proto::DriveState& drive);
    void clearDriveState(const QString& why);
    QPushButton* holdButton(int direction) const;  // DriveInput as int
    QString stopReasonsText() const;

private:
    void refreshRequested();

    TeleopController* teleop_;
    GamepadInput* gamepad_;
    QPushButton* buttons_[4] = {};
    QSlider* speedLimit_ = nullptr;
    QSlider* steerLimit_ = nullptr;
    QLabel* speedLimitLabel_ = nullptr;
    QLabel* steerLimitLabel_ = nullptr;
    QLabel* requested_ = nullptr;
    QLabel* actual_ = nullptr;
    QLabel* reasons_ = nullptr;
    QLabel* gamepadLabel_ = nullptr;
};

}  // namespace activelight::console
