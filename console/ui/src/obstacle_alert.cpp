// ObstacleAlert: warning state, flashing and the audible alarm.
#include "activelight/console/obstacle_alert.h"

#include "activelight.pb.h"
#include "activelight/console/video_view.h"

#include <QSoundEffect>
#include <QUrl>

#include <utility>

namespace activelight::console {

QString obstacleRuleText(const std::string& rule)
{
    static const std::pair<const char*, const char*> kWords[] = {
        {"missing_near", "near dots missing"}, {"missing_cluster", "dots missing"},
        {"height", "dots off the ground"},     {"step", "height step"},
        {"range", "height spread"},            {"light_lost", "pattern light lost"},
        {"light_gained", "pattern light gained"},
    };
    for (const auto& [name, words] : kWords) {
        if (rule == name) {
            return QString::fromLatin1(words);
        }
    }
    return QString::fromStdString(rule);  // a rule this console does not know: as sent
}

QString obstacleMessage(const proto::Detection& detection)
{
    QString text = obstacleKindName(detection.kind());
    if (!detection.side().empty()) {
        text += QStringLiteral("  —  %1").arg(QString::fromStdString(detection.side()).toUpper());
    }
    if (detection.has_distance()) {
        text += QStringLiteral("  —  %1 m ahead").arg(detection.distance_m(), 0, 'f', 2);
    }
    if (!detection.rule().empty()) {
        text += QStringLiteral("  —  %1").arg(obstacleRuleText(detection.rule()));
    }
    text += QStringLiteral("  (confidence %1 %)").arg(qRound(detection.confidence() * 100.0f));
    return text;
}

ObstacleAlert::ObstacleAlert(QObject* parent) : QObject(parent)
{
    flashTimer_.setInterval(250);
    connect(&flashTimer_, &QTimer::timeout, this, [this] {
        flashPhase_ = !flashPhase_;
        emit changed();
    });
    holdTimer_.setSingleShot(true);
    connect(&holdTimer_, &QTimer::timeout, this, &ObstacleAlert::expire);
    sound_ = new QSoundEffect(this);
    sound_->setSource(QUrl(QStringLiteral("qrc:/activelight/sounds/obstacle_alarm.wav")));
    sound_->setLoopCount(QSoundEffect::Infinite);
    sound_->setVolume(0.8f);
}

ObstacleAlert::~ObstacleAlert() = default;

void ObstacleAlert::onDetection(const proto::Detection& detection)
{
    if (!detection.obstacle()) {
        return;  // the hold timer ends the warning
    }
    holdTimer_.start(holdMs_);
    const QString message = obstacleMessage(detection);
    const bool wasActive = active_;
    if (wasActive && message == message_) {
        return;
    }
    message_ = message;
    if (!wasActive) {
        active_ = true;
        flashPhase_ = true;  // visible in the very first frame
        flashTimer_.start();
        updateSound();
    }
    emit changed();
}

void ObstacleAlert::expire()
{
    if (!active_) {
        return;
    }
    active_ = false;
    flashPhase_ = false;
    flashTimer_.stop();
    updateSound();
    emit changed();
}

void ObstacleAlert::clear()
{
    holdTimer_.stop();
    expire();
}

void ObstacleAlert::setMuted(bool muted)
{
    if (muted_ == muted) {
        return;
    }
    muted_ = muted;
    updateSound();
    emit changed();
}

void ObstacleAlert::updateSound()
{
    if (alarmWanted()) {
        if (!sound_->isPlaying()) {
            sound_->play();
        }
    } else {
        sound_->stop();
    }
}

}  // namespace activelight::console
