// Gamepad input through SDL2's GameController API (Qt 6 has no gamepad
// module), polled from a QTimer on the GUI thread. Works, reporting
// "no gamepad", when none is attached or SDL cannot open its joystick layer.
#pragma once

#include "activelight/console/teleop_controller.h"

#include <QObject>
#include <QString>
#include <QTimer>

namespace activelight::console {

// Mapping: left stick vertical = throttle, right stick horizontal = steering,
// right shoulder (RB/R1) = deadman (nothing moves unless it is held),
// B/circle = stop, Back/Select = e-stop.
class GamepadInput final : public QObject {
    Q_OBJECT
public:
    explicit GamepadInput(QObject* parent = nullptr);
    ~GamepadInput() override;

    bool isAvailable() const { return sdlReady_; }  // SDL's controller layer is up
    bool isConnected() const { return controller_ != nullptr; }
    QString deviceName() const { return name_; }
    QString statusText() const;
    // Fraction of an axis's travel ignored around the centre.
    void setDeadZone(double fraction) { deadZone_ = fraction; }

signals:
    void sampled(const activelight::console::GamepadSample& sample);
    void stopPressed();
    void estopPressed();
    void connectionChanged(bool connected, const QString& name);

private:
    void poll();
    void openFirst();
    void closeController();
    double axis(int sdlAxis) const;

    QTimer timer_;
    void* controller_ = nullptr;  // SDL_GameController*, kept opaque to spare SDL headers
    int instanceId_ = -1;
    bool sdlReady_ = false;
    bool stopWasDown_ = false;
    bool estopWasDown_ = false;
    double deadZone_ = 0.12;
    QString name_;
    QString initError_;
};

}  // namespace activelight::console
