// Obstacle warning state: raised by the first detection with an obstacle,
// held briefly after the last one so it cannot flicker away unseen, flashing
// at a fixed rate, with an audible alarm that the operator can mute.
#pragma once

#include <QElapsedTimer>
#include <QObject>
#include <QString>
#include <QTimer>

#include <string>

class QSoundEffect;

namespace activelight::proto {
class Detection;
}

namespace activelight::console {

class ObstacleAlert final : public QObject {
    Q_OBJECT
public:
    explicit ObstacleAlert(QObject* parent = nullptr);
    ~ObstacleAlert() override;

    // Call with every detection as soon as it is parsed (before any decoding).
    void onDetection(const proto::Detection& detection);
    // Clears the warning (e.g. connection lost: old detections mean nothing).
    void clear();

    bool isActive() const { return active_; }
    bool flashPhase() const { return flashPhase_; }
    // Banner text: kind, side and distance.
    QString message() const { return message_; }
    void setMuted(bool muted);
    bool isMuted() const { return muted_; }
    // True while the alarm sound is meant to be playing (active and not muted).
    bool alarmWanted() const { return active_ && !muted_; }
    // Keeps the warning this long after the last obstacle, milliseconds.
    void setHoldMs(int ms) { holdMs_ = ms; }

signals:
    void changed();  // active, message or flash phase changed

private:
    void updateSound();
    void expire();

    QTimer flashTimer_;
    QTimer holdTimer_;
    QSoundEffect* sound_ = nullptr;  // child
    bool active_ = false;
    bool flashPhase_ = false;
    bool muted_ = false;
    int holdMs_ = 1500;
    QString message_;
};

// Text for the banner, e.g. "POSITIVE obstacle (raised: rock, wall) — LEFT — 2.40 m
// ahead — height step (confidence 85 %)".
QString obstacleMessage(const proto::Detection& detection);
// The operator's words for a detection's rule ("step" -> "height step"); an
// unknown rule as sent.
QString obstacleRuleText(const std::string& rule);

}  // namespace activelight::console
