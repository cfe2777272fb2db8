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

// A counter that should stay zero on a healthy link: amber when it is not.
QString alarm(std::uint64_t n, const QString& text)
{
    return n == 0 ? text : QStringLiteral("<span style='color:#f0c040; font-weight:bold'>%1</span>").arg(text);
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
    calibration_ = addRow(systemForm, tr("Calibration"));
    calibration_->setObjectName(QStringLiteral("detectorCalibration"));
    agent_ = addRow(systemForm, tr("Process"));
    layout->addWidget(system);

    auto* server = new QGroupBox(tr("Console link"), this);
    auto* serverForm = new QFormLayout(server);
    sessions_ = addRow(serverForm, tr("Sessions"));
    logins_ = addRow(serverForm, tr("Logins"));
    messages_ = addRow(serverForm, tr("Messages"));
    tls_ = addRow(serverForm, tr("TLS"));
    frames_ = addRow(serverForm, tr("Frames"));
    sessions_->setObjectName(QStringLiteral("serverSessions"));
    logins_->setObjectName(QStringLiteral("serverLogins"));
    messages_->setObjectName(QStringLiteral("serverMessages"));
    tls_->setObjectName(QStringLiteral("serverTls"));
    frames_->setObjectName(QStringLiteral("serverFrames"));
    layout->addWidget(server);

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
    for (QLabel* l : {speed_, steering_, heading_, battery_, odometry_, ultrasonic_, motors_, camera_, link_, detector_,
                      calibration_, agent_, sessions_, logins_, messages_, tls_, frames_}) {
        l->setText(QStringLiteral("—"));
    }
    calibration_->setToolTip(QString());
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
    // Ready on a degraded calibration is not the green "ready" of the full
    // obstacle detection.
    const bool degraded = status.detector_ready() && status.has_calibration() && calibrationDegraded(status.calibration());
    const QString ready = !status.detector_ready() ? QStringLiteral("calibrating")
                          : degraded ? tr("ready, %1 only").arg(calibrationModeText(status.calibration()).toHtmlEscaped())
                                     : QStringLiteral("ready");
    detector_->setText(QStringLiteral("<b>%1</b> %2, %3 det/s, median %4 ms")
                           .arg(QString::fromStdString(status.detector()).toHtmlEscaped(),
                                stateColour(status.detector_ready() && !degraded ? proto::LINK_STATE_UP
                                                                                  : proto::LINK_STATE_CONNECTING,
                                            ready))
                           .arg(status.detect_fps(), 0, 'f', 1)
                           .arg(status.detect_latency_ms_median(), 0, 'f', 2));
    applyCalibration(status);
    agent_->setText(tr("CPU %1 %, RSS %2 MB, capture→send %3 ms, %4 rejected msgs")
                        .arg(status.cpu_percent(), 0, 'f', 1)
                        .arg(double(status.rss_bytes()) / (1024.0 * 1024.0), 0, 'f', 1)
                        .arg(status.capture_to_send_ms_median(), 0, 'f', 2)
                        .arg(status.messages_rejected()) +
                    (status.agent_stalls() > 0
                         ? QStringLiteral(", ") + alarm(status.agent_stalls(), tr("%1 stalls").arg(status.agent_stalls()))
                         : QString()));
    if (!status.has_server()) {
        return;  // an agent from before the counters: leave "—"
    }
    const proto::ServerCounters& s = status.server();
    sessions_->setText(tr("%1 open, %2 accepted, ").arg(s.connections_open()).arg(s.connections_accepted()) +
                       alarm(s.connections_refused(), tr("%1 refused (blocked address)").arg(s.connections_refused())));
    logins_->setText(alarm(s.auth_failures(), tr("%1 failed").arg(s.auth_failures())) + QStringLiteral(", ") +
                     alarm(s.login_timeouts(), tr("%1 timed out").arg(s.login_timeouts())) + QStringLiteral(", ") +
                     alarm(s.addresses_blocked(), tr("%1 addresses blocked now").arg(s.addresses_blocked())) +
                     tr(" (%1 blocks)").arg(s.address_blocks()));
    messages_->setText(alarm(s.messages_rejected(), tr("%1 rejected").arg(s.messages_rejected())) +
                       QStringLiteral(", ") +
                       alarm(s.config_sets_rate_limited(),
                             tr("%1 ConfigSets rate-limited").arg(s.config_sets_rate_limited())) +
                       QStringLiteral(", ") + alarm(s.drives_stale(), tr("%1 stale Drives").arg(s.drives_stale())));
    tls_->setText(alarm(s.tls_handshake_failures(), tr("%1 failed handshakes").arg(s.tls_handshake_failures())) +
                  QStringLiteral(", ") +
                  alarm(s.tls_session_errors(), tr("%1 session errors").arg(s.tls_session_errors())));
    frames_->setText(tr("%1 sent, %2 skipped (a console behind)").arg(s.bundles_sent()).arg(s.bundles_skipped()));
}

void TelemetryPanel::applyCalibration(const proto::Status& status)
{
    if (!status.has_calibration()) {
        // An agent from before the calibration modes.
        calibration_->setText(QStringLiteral("—"));
        calibration_->setToolTip(QString());
        return;
    }
    const proto::DetectorCalibration& c = status.calibration();
    const QString mode = calibrationModeText(c).toHtmlEscaped();
    const QString summary = QString::fromStdString(c.summary());
    calibration_->setToolTip(summary);
    QString dots;
    if (c.pattern_dots() > 0) {
        dots = tr(", %1 watched / %2 reliable of %3 dots").arg(c.valid_dots()).arg(c.reliable_dots()).arg(c.pattern_dots());
    }
    if (calibrationDegraded(c)) {
        // In the style of the console's other warnings, with what the mode
        // cannot see spelled out.
        calibration_->setText(
            QStringLiteral("<span style='color:#ff5050; font-weight:bold'>⚠ %1 — not the full obstacle detection</span>%2"
                           "<br><span style='color:#f0c040'>%3</span>")
                .arg(mode, dots, summary.toHtmlEscaped()));
        return;
    }
    if (c.mode() == "none" || c.mode().empty()) {
        calibration_->setText(mode.isEmpty() ? tr("not calibrated") : mode);
        return;
    }
    calibration_->setText(QStringLiteral("<span style='color:#50e070'>%1</span>%2").arg(mode, dots));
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
