// TelemetryPanel: rover and agent state with strip charts.
#include "activelight/console/telemetry_panel.h"

#include "activelight.pb.h"
#include "activelight/console/plot_widget.h"
#include "activelight/console/stop_reasons.h"

#include <QFormLayout>
#include <QGroupBox>
#include <QLabel>
#include <QVBoxLayout>

#include <cmath>

namespace activelight::console {
namespace {

QString deg(double rad) { return QStringLiteral("%1°").arg(rad * 180.0 / M_PI, 0, 'f', 1); }

QString stateColour(int linkState, const QString& text)
{
    const char* colour = linkState == proto::LINK_STATE_UP ? "#50e070"
                         : linkState == proto::LINK_STATE_CONNECTING ? "#f0c040" : "#ff5050";
    return QStringLiteral("<span style='color:%1; font-weight:bold'>%2</span>").arg(QLatin1String(colour), text);
}

}  // namespace

TelemetryPanel::TelemetryPanel(QWidget* parent) : QWidget(parent)
{
    auto* layout = new QVBoxLayout(this);
    auto* rover = new QGroupBox(tr("Rover"), this);
    auto* roverForm = new QFormLayout(rover);
    speed_ = addRow(roverForm, tr("Speed"));
    steering_ = addRow(roverForm, tr("Steering"));
    heading_ = addRow(roverForm, tr("Heading"));
    battery_ = addRow(roverForm, tr("Battery"));
    odometry_ = addRow(roverForm, tr("Odometry"));
    ultrasonic_ = addRow(roverForm, tr("Ultrasonic FL / FR / RL / RR"));
    motors_ = addRow(roverForm, tr("Motors"));
    layout->addWidget(rover);

    auto* system = new QGroupBox(tr("Agent"), this);
    auto* systemForm = new QFormLayout(system);
    camera_ = addRow(systemForm, tr("Camera"));
    link_ = addRow(systemForm, tr("MERLIN link"));
    detector_ = addRow(systemForm, tr("Detector"));
    agent_ = addRow(systemForm, tr("Process"));
    layout->addWidget(system);

    fps_ = new PlotWidget(tr("Display fps"), tr("fps"), QColor(90, 200, 255), this);
    detectLatency_ = new PlotWidget(tr("Detection latency"), tr("ms"), QColor(255, 200, 60), this);
    endToEnd_ = new PlotWidget(tr("Capture→display"), tr("ms"), QColor(255, 110, 200), this);
    confidence_ = new PlotWidget(tr("Confidence"), QString(), QColor(120, 255, 120), this);
    for (PlotWidget* plot : {fps_, detectLatency_, endToEnd_, confidence_}) {
        layout->addWidget(plot);
    }
    layout->addStretch(1);
    clear();
}

QLabel* TelemetryPanel::addRow(QFormLayout* form, const QString& name)
{
    auto* value = new QLabel(QStringLiteral("—"), this);
    value->setTextFormat(Qt::RichText);
    value->setWordWrap(true);
    form->addRow(name, value);
    return value;
}

void TelemetryPanel::clear()
{
    for (QLabel* l : {speed_, steering_, heading_, battery_, odometry_, ultrasonic_, motors_, camera_, link_, detector_, agent_}) {
        l->setText(QStringLiteral("—"));
    }
}

void TelemetryPanel::applyStatus(const proto::Status& status)
{
    const auto& cam = status.camera();
    QString camera = stateColour(cam.state(), linkStateText(cam.state())) +
                     QStringLiteral(" %1×%2 @ %3 fps, %4 dropped")
                         .arg(cam.width()).arg(cam.height()).arg(cam.fps(), 0, 'f', 1).arg(cam.frames_dropped());
    if (cam.reconnects() > 0) {
        camera += tr(", %1 reconnects").arg(cam.reconnects());
    }
    if (!cam.last_error().empty() && cam.state() != proto::LINK_STATE_UP) {
        camera += QStringLiteral("<br>") + QString::fromStdString(cam.last_error()).toHtmlEscaped();
    }
    camera_->setText(camera);
    link_->setText(stateColour(status.merlin_link(), linkStateText(status.merlin_link())));
    const QString ready = status.detector_ready() ? QStringLiteral("ready") : QStringLiteral("calibrating");
    detector_->setText(QStringLiteral("<b>%1</b> %2, %3 det/s, median %4 ms")
                           .arg(QString::fromStdString(status.detector()).toHtmlEscaped(),
                                stateColour(status.detector_ready() ? proto::LINK_STATE_UP : proto::LINK_STATE_CONNECTING, ready))
                           .arg(status.detect_fps(), 0, 'f', 1)
                           .arg(status.detect_latency_ms_median(), 0, 'f', 2));
    agent_->setText(tr("CPU %1 %, RSS %2 MB, capture→send %3 ms, %4 rejected msgs")
                        .arg(status.cpu_percent(), 0, 'f', 1)
                        .arg(double(status.rss_bytes()) / (1024.0 * 1024.0), 0, 'f', 1)
                        .arg(status.capture_to_send_ms_median(), 0, 'f', 2)
                        .arg(status.messages_rejected()));
}

void TelemetryPanel::applyTelemetry(const proto::RoverTelemetry& t)
{
    speed_->setText(QStringLiteral("%1 m/s").arg(t.wheel_speed_mps(), 0, 'f', 2));
    steering_->setText(deg(t.steering_rad()));
    heading_->setText(deg(t.heading_rad()));
    battery_->setText(QStringLiteral("%1 V").arg(t.battery_v(), 0, 'f', 2));
    odometry_->setText(QStringLiteral("%1 m").arg(t.odometry_m(), 0, 'f', 2));
    QStringList ranges;
    for (double r : t.ultrasonic_m()) {
        ranges << (r > 0 ? QStringLiteral("%1 m").arg(r, 0, 'f', 2) : QStringLiteral("—"));
    }
    ultrasonic_->setText(ranges.isEmpty() ? QStringLiteral("—") : ranges.join(QStringLiteral(" / ")));
    motors_->setText((t.motors_enabled() ? tr("enabled") : tr("disabled")) +
                     tr(", %1 watchdog trips").arg(t.c167_watchdog_trips()));
}

void TelemetryPanel::addFrame(double detectMs, double confidence, double captureToDisplayMs)
{
    detectLatency_->addSample(detectMs);
    confidence_->addSample(confidence);
    if (captureToDisplayMs >= 0) {
        endToEnd_->addSample(captureToDisplayMs);
    }
}

void TelemetryPanel::addDisplayFps(double fps) { fps_->addSample(fps); }

}  // namespace activelight::console
