// TeleopPanel: hold-to-drive buttons, limits, requested vs actual drive.
#include "activelight/console/teleop_panel.h"

#include "activelight.pb.h"
#include "activelight/console/gamepad_input.h"
#include "activelight/console/stop_reasons.h"
#include "activelight/console/teleop_controller.h"

#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSlider>
#include <QVBoxLayout>

#include <cmath>

namespace activelight::console {
namespace {

double toDeg(double rad) { return rad * 180.0 / M_PI; }

QString driveText(double speed, double steeringRad)
{
    return QStringLiteral("%1 m/s, %2°").arg(speed, 5, 'f', 2).arg(toDeg(steeringRad), 5, 'f', 1);
}

}  // namespace

TeleopPanel::TeleopPanel(TeleopController* teleop, GamepadInput* gamepad, QWidget* parent)
    : QWidget(parent), teleop_(teleop), gamepad_(gamepad)
{
    auto* layout = new QHBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);

    auto* pad = new QGroupBox(tr("Drive (hold)"), this);
    auto* grid = new QGridLayout(pad);
    const struct {
        DriveInput input;
        const char* text;
        int row, col;
    } spec[] = {{DriveInput::Forward, "▲  W", 0, 1}, {DriveInput::Left, "◀  A", 1, 0},
                {DriveInput::Right, "D  ▶", 1, 2}, {DriveInput::Backward, "▼  S", 2, 1}};
    for (const auto& s : spec) {
        auto* b = new QPushButton(QString::fromUtf8(s.text), pad);
        b->setMinimumSize(64, 40);
        b->setFocusPolicy(Qt::NoFocus);  // keys keep going to the drive handler
        const DriveInput input = s.input;
        connect(b, &QPushButton::pressed, teleop_, [this, input] { teleop_->setButton(input, true); });
        connect(b, &QPushButton::released, teleop_, [this, input] { teleop_->setButton(input, false); });
        grid->addWidget(b, s.row, s.col);
        buttons_[static_cast<int>(input)] = b;
    }
    auto* stop = new QPushButton(tr("STOP\n(space)"), pad);
    stop->setFocusPolicy(Qt::NoFocus);
    stop->setMinimumSize(64, 40);
    connect(stop, &QPushButton::clicked, teleop_, &TeleopController::stop);
    grid->addWidget(stop, 1, 1);
    layout->addWidget(pad);

    auto* limits = new QGroupBox(tr("Limits"), this);
    auto* lg = new QGridLayout(limits);
    speedLimit_ = new QSlider(Qt::Horizontal, limits);
    speedLimit_->setRange(5, 300);  // cm/s; the autonomous top speed is 10 km/h = 278 cm/s
    speedLimit_->setValue(static_cast<int>(std::lround(teleop_->speedLimit() * 100)));
    steerLimit_ = new QSlider(Qt::Horizontal, limits);
    steerLimit_->setRange(1, 35);  // degrees
    steerLimit_->setValue(static_cast<int>(std::lround(toDeg(teleop_->steeringLimit()))));
    speedLimitLabel_ = new QLabel(limits);
    steerLimitLabel_ = new QLabel(limits);
    for (QSlider* s : {speedLimit_, steerLimit_}) {
        s->setFocusPolicy(Qt::NoFocus);
    }
    lg->addWidget(new QLabel(tr("Speed"), limits), 0, 0);
    lg->addWidget(speedLimit_, 0, 1);
    lg->addWidget(speedLimitLabel_, 0, 2);
    lg->addWidget(new QLabel(tr("Steering"), limits), 1, 0);
    lg->addWidget(steerLimit_, 1, 1);
    lg->addWidget(steerLimitLabel_, 1, 2);
    gamepadLabel_ = new QLabel(gamepad_ ? gamepad_->statusText() : tr("No gamepad"), limits);
    lg->addWidget(gamepadLabel_, 2, 0, 1, 3);
    auto syncLimits = [this] {
        teleop_->setSpeedLimit(speedLimit_->value() / 100.0);
        teleop_->setSteeringLimit(steerLimit_->value() * M_PI / 180.0);
        speedLimitLabel_->setText(QStringLiteral("%1 m/s").arg(speedLimit_->value() / 100.0, 0, 'f', 2));
        steerLimitLabel_->setText(QStringLiteral("%1°").arg(steerLimit_->value()));
    };
    connect(speedLimit_, &QSlider::valueChanged, this, syncLimits);
    connect(steerLimit_, &QSlider::valueChanged, this, syncLimits);
    syncLimits();
    layout->addWidget(limits, 1);

    auto* state = new QGroupBox(tr("Requested  vs  actual"), this);
    auto* sg = new QGridLayout(state);
    requested_ = new QLabel(state);
    actual_ = new QLabel(state);
    reasons_ = new QLabel(state);
    reasons_->setWordWrap(true);
    reasons_->setTextFormat(Qt::RichText);
    QFont mono = requested_->font();
    mono.setFamily(QStringLiteral("monospace"));
    mono.setBold(true);
    requested_->setFont(mono);
    actual_->setFont(mono);
    sg->addWidget(new QLabel(tr("Requested"), state), 0, 0);
    sg->addWidget(requested_, 0, 1);
    sg->addWidget(new QLabel(tr("Rover output"), state), 1, 0);
    sg->addWidget(actual_, 1, 1);
    sg->addWidget(reasons_, 2, 0, 1, 2);
    sg->setColumnStretch(1, 1);
    layout->addWidget(state, 2);

    connect(teleop_, &TeleopController::requestChanged, this, &TeleopPanel::refreshRequested);
    if (gamepad_ != nullptr) {
        connect(gamepad_, &GamepadInput::connectionChanged, this,
                [this] { gamepadLabel_->setText(gamepad_->statusText()); });
    }
    refreshRequested();
    clearDriveState(tr("No agent status yet"));
}

QPushButton* TeleopPanel::holdButton(int direction) const
{
    return direction >= 0 && direction < 4 ? buttons_[direction] : nullptr;
}

QString TeleopPanel::stopReasonsText() const { return reasons_->text(); }

void TeleopPanel::refreshRequested()
{
    requested_->setText(teleop_->isDriving() ? driveText(teleop_->requestedSpeed(), teleop_->requestedSteering())
                                             : tr("stopped"));
}

void TeleopPanel::applyDriveState(const proto::DriveState& drive)
{
    actual_->setText(driveText(drive.output_speed_mps(), drive.output_steering_rad()) +
                     tr("   (agent saw %1)").arg(driveText(drive.commanded_speed_mps(), drive.commanded_steering_rad())));
    QStringList reasons = stopReasonTexts(drive);
    for (QString& r : reasons) {
        r = r.toHtmlEscaped();
    }
    if (reasons.isEmpty()) {
        reasons_->setText(tr("<span style='color:#50e070'><b>Driving permitted</b></span>"));
    } else {
        reasons_->setText(QStringLiteral("<span style='color:#ffb040'><b>%1</b></span>")
                              .arg(reasons.join(QStringLiteral("<br>"))));
    }
}

void TeleopPanel::clearDriveState(const QString& why)
{
    actual_->setText(QStringLiteral("—"));
    reasons_->setText(why.toHtmlEscaped());
}

}  // namespace activelight::console
