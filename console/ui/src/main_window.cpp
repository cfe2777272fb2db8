// MainWindow: layout and wiring of the console.
#include "activelight/console/main_window.h"

#include "activelight.pb.h"
#include "activelight/console/connection_dialog.h"
#include "activelight/console/frame_decoder.h"
#include "activelight/console/gamepad_input.h"
#include "activelight/console/obstacle_alert.h"
#include "activelight/console/recording_panel.h"
#include "activelight/console/stop_reasons.h"
#include "activelight/console/telemetry_panel.h"
#include "activelight/console/teleop_controller.h"
#include "activelight/console/teleop_panel.h"
#include "activelight/console/tuning_panel.h"
#include "activelight/console/video_view.h"

#include <QAbstractItemView>
#include <QAbstractSlider>
#include <QAbstractSpinBox>
#include <QApplication>
#include <QCheckBox>
#include <QCloseEvent>
#include <QComboBox>
#include <QDateTime>
#include <QHBoxLayout>
#include <QKeyEvent>
#include <QLabel>
#include <QLineEdit>
#include <QMessageBox>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QScrollArea>
#include <QSplitter>
#include <QStatusBar>
#include <QTabWidget>
#include <QTextEdit>
#include <QVBoxLayout>

#include <algorithm>
#include <vector>

namespace activelight::console {
namespace {

std::int64_t nowUs() { return QDateTime::currentMSecsSinceEpoch() * 1000; }

const char* const kOverlayKeys[5] = {"overlays/referenceDots", "overlays/detectedDots", "overlays/pose",
                                     "overlays/regions", "overlays/labels"};

// Widgets that need the keys themselves; drive keys are left to them.
bool isTextInput(const QWidget* w)
{
    return qobject_cast<const QLineEdit*>(w) || qobject_cast<const QAbstractSpinBox*>(w) ||
           qobject_cast<const QTextEdit*>(w) || qobject_cast<const QPlainTextEdit*>(w) ||
           qobject_cast<const QAbstractSlider*>(w) || qobject_cast<const QComboBox*>(w) ||
           qobject_cast<const QAbstractItemView*>(w);
}

}  // namespace

MainWindow::MainWindow(QSettings* settings, QWidget* parent) : QMainWindow(parent), settings_(settings)
{
    setWindowTitle(tr("ActiveLight console"));
    connection_ = new AgentConnection(this);
    connection_->setKnownAgentsSettings(settings_);
    decoder_ = new LatestFrameDecoder(this);
    alert_ = new ObstacleAlert(this);
    teleop_ = new TeleopController(connection_, this);
    gamepad_ = new GamepadInput(this);
    alert_->setMuted(settings_->value(QStringLiteral("alarm/muted"), false).toBool());

    telemetry_ = new TelemetryPanel;
    tuning_ = new TuningPanel(connection_, settings_);
    recording_ = new RecordingPanel(connection_);
    teleopPanel_ = new TeleopPanel(teleop_, gamepad_);

    auto* left = new QWidget;
    auto* leftLayout = new QVBoxLayout(left);
    leftLayout->addWidget(buildTopBar());
    banner_ = new QLabel;
    banner_->setAlignment(Qt::AlignCenter);
    banner_->setMinimumHeight(46);
    banner_->setWordWrap(true);
    leftLayout->addWidget(banner_);
    leftLayout->addWidget(buildViews(), 1);
    leftLayout->addWidget(buildOverlayBar());
    leftLayout->addWidget(teleopPanel_);

    tabs_ = new QTabWidget;
    auto* telemetryScroll = new QScrollArea;
    telemetryScroll->setWidgetResizable(true);
    telemetryScroll->setWidget(telemetry_);
    tabs_->addTab(telemetryScroll, tr("Telemetry"));
    tabs_->addTab(tuning_, tr("Tuning"));
    tabs_->addTab(recording_, tr("Recording"));
    tabs_->setMinimumWidth(360);

    auto* splitter = new QSplitter;
    splitter->addWidget(left);
    splitter->addWidget(tabs_);
    splitter->setStretchFactor(0, 3);
    splitter->setStretchFactor(1, 1);
    setCentralWidget(splitter);
    resize(1440, 900);
    splitter->setSizes({1000, 440});

    wireConnection();
    connect(alert_, &ObstacleAlert::changed, this, &MainWindow::refreshWarning);
    connect(decoder_, &LatestFrameDecoder::frameReady, this, &MainWindow::onFrameReady);
    connect(teleop_, &TeleopController::estopChanged, this, &MainWindow::refreshEstop);
    connect(teleop_, &TeleopController::refused, this, [this](const QString& why) { statusBar()->showMessage(why, 3000); });
    connect(tuning_, &TuningPanel::statusMessage, this, [this](const QString& m) { statusBar()->showMessage(m, 6000); });
    connect(gamepad_, &GamepadInput::sampled, teleop_, &TeleopController::setGamepad);
    connect(gamepad_, &GamepadInput::stopPressed, teleop_, &TeleopController::stop);
    connect(gamepad_, &GamepadInput::estopPressed, teleop_, &TeleopController::emergencyStop);
    connect(qApp, &QGuiApplication::applicationStateChanged, this, [this](Qt::ApplicationState s) {
        if (s != Qt::ApplicationActive) {
            teleop_->releaseAll();
        }
    });
    uiTimer_.setInterval(500);
    connect(&uiTimer_, &QTimer::timeout, this, &MainWindow::refreshConnectionBadge);
    uiTimer_.start();
    fpsTimer_.setInterval(1000);
    connect(&fpsTimer_, &QTimer::timeout, this, [this] {
        if (connection_->isReady()) {
            telemetry_->addDisplayFps(double(framesInSecond_));
        }
        framesInSecond_ = 0;
    });
    fpsTimer_.start();
    qApp->installEventFilter(this);
    refreshWarning();
    refreshConnectionBadge();
    refreshEstop();
    onSessionLost();
}

MainWindow::~MainWindow()
{
    qApp->removeEventFilter(this);
}

QWidget* MainWindow::buildTopBar()
{
    auto* bar = new QWidget;
    auto* row = new QHBoxLayout(bar);
    row->setContentsMargins(0, 0, 0, 0);
    connectionBadge_ = new QLabel;
    connectionBadge_->setTextFormat(Qt::RichText);
    QFont big = connectionBadge_->font();
    big.setPointSizeF(big.pointSizeF() * 1.15);
    connectionBadge_->setFont(big);
    auto* connectButton = new QPushButton(tr("Connect…"));
    connectButton->setFocusPolicy(Qt::NoFocus);
    connect(connectButton, &QPushButton::clicked, this, &MainWindow::showConnectDialog);
    controlLabel_ = new QLabel;
    controlLabel_->setTextFormat(Qt::RichText);
    takeControl_ = new QPushButton(tr("Take control"));
    takeControl_->setFocusPolicy(Qt::NoFocus);
    takeControl_->setMinimumHeight(36);
    connect(takeControl_, &QPushButton::clicked, this, [this] {
        if (youControl_) {
            teleop_->releaseAll();
            connection_->requestControl(false);
            return;
        }
        bool force = false;
        if (!controller_.isEmpty()) {
            force = QMessageBox::question(this, tr("Take over control"),
                                          tr("%1 controls the rover. Take control from them?").arg(controller_)) ==
                    QMessageBox::Yes;
            if (!force) {
                return;
            }
        }
        connection_->requestControl(true, force);
    });
    mute_ = new QCheckBox(tr("Mute alarm"));
    mute_->setFocusPolicy(Qt::NoFocus);
    mute_->setChecked(alert_->isMuted());
    connect(mute_, &QCheckBox::toggled, this, [this](bool on) {
        alert_->setMuted(on);
        settings_->setValue(QStringLiteral("alarm/muted"), on);
    });
    estop_ = new QPushButton(tr("E-STOP"));
    estop_->setObjectName(QStringLiteral("estop"));
    estop_->setFocusPolicy(Qt::NoFocus);
    estop_->setMinimumSize(150, 56);
    connect(estop_, &QPushButton::clicked, teleop_, &TeleopController::emergencyStop);
    resetEstop_ = new QPushButton(tr("Reset\ne-stop"));
    resetEstop_->setFocusPolicy(Qt::NoFocus);
    resetEstop_->setMinimumSize(70, 56);
    connect(resetEstop_, &QPushButton::clicked, this, [this] {
        if (teleop_->isEstopLatched()) {
            teleop_->resetEstop();
        } else {
            connection_->sendResetEstop();
        }
    });
    row->addWidget(connectionBadge_, 1);
    row->addWidget(connectButton);
    row->addSpacing(12);
    row->addWidget(controlLabel_);
    row->addWidget(takeControl_);
    row->addSpacing(12);
    row->addWidget(mute_);
    row->addSpacing(12);
    row->addWidget(estop_);
    row->addWidget(resetEstop_);
    return bar;
}

QWidget* MainWindow::buildViews()
{
    auto* box = new QWidget;
    auto* row = new QHBoxLayout(box);
    row->setContentsMargins(0, 0, 0, 0);
    live_ = new VideoView(tr("Live camera"));
    subtracted_ = new VideoView(tr("Background subtracted"));
    row->addWidget(live_, 1);
    row->addWidget(subtracted_, 1);
    return box;
}

QWidget* MainWindow::buildOverlayBar()
{
    auto* bar = new QWidget;
    auto* row = new QHBoxLayout(bar);
    row->setContentsMargins(0, 0, 0, 0);
    const QString names[5] = {tr("Reference dots"), tr("Detected dots"), tr("Pattern pose"), tr("Obstacle region"),
                              tr("Kind && distance")};
    for (int i = 0; i < 5; ++i) {
        overlayChecks_[i] = new QCheckBox(names[i]);
        overlayChecks_[i]->setFocusPolicy(Qt::NoFocus);
        overlayChecks_[i]->setChecked(settings_->value(QLatin1String(kOverlayKeys[i]), true).toBool());
        connect(overlayChecks_[i], &QCheckBox::toggled, this, [this, i](bool on) {
            settings_->setValue(QLatin1String(kOverlayKeys[i]), on);
            applyOverlayOptions();
        });
        row->addWidget(overlayChecks_[i]);
    }
    row->addStretch(1);
    frameInfo_ = new QLabel;
    row->addWidget(frameInfo_);
    applyOverlayOptions();
    return bar;
}

void MainWindow::applyOverlayOptions()
{
    OverlayOptions o;
    o.referenceDots = overlayChecks_[0]->isChecked();
    o.detectedDots = overlayChecks_[1]->isChecked();
    o.pose = overlayChecks_[2]->isChecked();
    o.regions = overlayChecks_[3]->isChecked();
    o.labels = overlayChecks_[4]->isChecked();
    live_->setOverlayOptions(o);
    subtracted_->setOverlayOptions(o);
}

void MainWindow::wireConnection()
{
    AgentConnection* c = connection_;
    connect(c, &AgentConnection::stateChanged, this, &MainWindow::refreshConnectionBadge);
    connect(c, &AgentConnection::sessionReady, this, [this] {
        decoder_->resetCounters();
        agentSkipped_ = 0;
        framesShown_ = 0;
        connection_->requestConfig();
        controlLabel_->setText(tr("<b style='color:#f0c040'>Watching</b>"));
        takeControl_->setEnabled(true);
        teleopPanel_->clearDriveState(tr("Waiting for the agent's status…"));
        live_->clearFrame(tr("Waiting for frames…"));
        subtracted_->clearFrame(tr("Waiting for frames…"));
        if (takeControlOnConnect_) {
            connection_->requestControl(true);
        }
        const QString rover = connection_->roverName();
        setWindowTitle(rover.isEmpty() ? tr("ActiveLight console") : tr("ActiveLight console — %1").arg(rover));
        refreshConnectionBadge();
    });
    connect(c, &AgentConnection::sessionLost, this, &MainWindow::onSessionLost);
    connect(c, &AgentConnection::errorOccurred, this, [this](const QString& m) {
        statusBar()->showMessage(m, 8000);
        if (connection_->certificateMismatch()) {
            showCertificateMismatch(m);
        }
    });
    connect(c, &AgentConnection::certificateConfirmationRequired, this, &MainWindow::askToTrustAgent);
    connect(c, &AgentConnection::agentCertificatePinned, this, [this](const QString& endpoint, const QString& fp) {
        // Trust on first use: the operator compares this with activelight-agent --print-fingerprint on the rover.
        statusBar()->showMessage(tr("First connection to %1: pinned its certificate, SHA-256 %2").arg(endpoint, fp), 30000);
    });
    connect(c, &AgentConnection::rejectReceived, this,
            [this](const QString& m) { statusBar()->showMessage(tr("Agent rejected a message: %1").arg(m), 8000); });
    connect(c, &AgentConnection::frameBundleReceived, this, &MainWindow::onFrameBundle);
    connect(c, &AgentConnection::controlStateReceived, this, &MainWindow::onControlState);
    connect(c, &AgentConnection::statusReceived, this, &MainWindow::onStatus);
    connect(c, &AgentConnection::telemetryReceived, telemetry_, &TelemetryPanel::applyTelemetry);
    connect(c, &AgentConnection::configStateReceived, tuning_, &TuningPanel::applyConfigState);
    connect(c, &AgentConnection::configResultReceived, tuning_, &TuningPanel::applyConfigResult);
    connect(c, &AgentConnection::recordStateReceived, recording_, &RecordingPanel::applyRecordState);
}

void MainWindow::askToTrustAgent(const QString& endpoint, const QString& fingerprint)
{
    // Trust on first use, as SSH asks for a new host key: nothing is sent to
    // the agent until the operator has compared the fingerprint.
    if (certificateDialog_ != nullptr) {
        certificateDialog_->close();
    }
    auto* box = new QMessageBox(QMessageBox::Question, tr("Unknown agent"),
                                tr("<p>This console has never connected to the agent at <b>%1</b>.</p>"
                                   "<p>Its certificate's SHA-256 fingerprint is:</p><pre>%2</pre>"
                                   "<p>Compare it with what <tt>activelight-agent --print-fingerprint</tt> "
                                   "prints on the rover (or the agent's log). Trust it only if they are the same: "
                                   "this console will remember it and refuse any other certificate at this "
                                   "address.</p>")
                                    .arg(endpoint.toHtmlEscaped(), fingerprint.toHtmlEscaped()),
                                QMessageBox::NoButton, this);
    box->setObjectName(QStringLiteral("agentFirstUseDialog"));
    box->setTextInteractionFlags(Qt::TextSelectableByMouse);
    QPushButton* trust = box->addButton(tr("Trust and connect"), QMessageBox::AcceptRole);
    trust->setObjectName(QStringLiteral("trustAgentButton"));
    QPushButton* cancel = box->addButton(tr("Do not connect"), QMessageBox::RejectRole);
    cancel->setObjectName(QStringLiteral("distrustAgentButton"));
    box->setDefaultButton(cancel);
    box->setEscapeButton(cancel);
    box->setAttribute(Qt::WA_DeleteOnClose);
    // Any way of closing it but the trust button (Escape, the window's close
    // button) means not trusted.
    connect(box, &QDialog::finished, this,
            [this, box, trust] { connection_->confirmCertificate(box->clickedButton() == trust); });
    certificateDialog_ = box;
    statusBar()->showMessage(tr("First connection to %1: confirm its certificate, SHA-256 %2").arg(endpoint, fingerprint));
    box->open();
}

void MainWindow::showCertificateMismatch(const QString& message)
{
    if (certificateDialog_ != nullptr) {
        certificateDialog_->close();
    }
    auto* box = new QMessageBox(QMessageBox::Critical, tr("Agent certificate changed"), message,
                                QMessageBox::Close, this);
    box->setObjectName(QStringLiteral("agentCertificateMismatchDialog"));
    box->setTextInteractionFlags(Qt::TextSelectableByMouse);
    box->setAttribute(Qt::WA_DeleteOnClose);
    certificateDialog_ = box;
    box->open();
}

void MainWindow::onFrameBundle(std::shared_ptr<const proto::FrameBundle> bundle)
{
    // The warning is raised from the detection at once, before any image is
    // decoded, so it can never lag behind the frame that caused it.
    alert_->onDetection(bundle->detection());
    agentSkipped_ += bundle->frames_skipped();
    decoder_->submit(std::move(bundle), nowUs());
}

void MainWindow::onFrameReady()
{
    std::optional<DecodedFrame> frame = decoder_->take();
    if (!frame || !connection_->isReady()) {
        return;
    }
    const proto::FrameBundle& b = *frame->bundle;
    const std::shared_ptr<const proto::Detection> detection(frame->bundle, &b.detection());
    const QSize source(static_cast<int>(b.width()), static_cast<int>(b.height()));
    live_->setFrame(frame->live, detection, source.isEmpty() ? frame->live.size() : source);
    subtracted_->setFrame(frame->subtracted, detection, source.isEmpty() ? frame->live.size() : source);
    ++framesShown_;
    ++framesInSecond_;
    lastFrameIndex_ = b.frame_index();
    lastLatencyMs_ = -1.0;
    const ClockOffsetEstimator& clock = connection_->clock();
    if (clock.hasEstimate() && b.capture_time_us() > 0) {
        lastLatencyMs_ = double(clock.toAgentClock(nowUs()) - static_cast<std::int64_t>(b.capture_time_us())) / 1000.0;
    }
    if (lastLatencyMs_ >= 0) {
        latencies_.push_back(lastLatencyMs_);
        if (latencies_.size() > 300) {
            latencies_.pop_front();
        }
    }
    telemetry_->addFrame(b.detection().detect_ms(), b.detection().confidence(), lastLatencyMs_);
    refreshFrameInfo();
}

std::uint64_t MainWindow::framesDropped() const { return agentSkipped_ + decoder_->dropped(); }

double MainWindow::captureToDisplayMedianMs() const
{
    if (latencies_.empty()) {
        return -1.0;
    }
    std::vector<double> sorted(latencies_.begin(), latencies_.end());
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    return sorted[sorted.size() / 2];
}

void MainWindow::refreshFrameInfo()
{
    QString text = tr("frame #%1   shown %2   dropped %3").arg(lastFrameIndex_).arg(framesShown_).arg(framesDropped());
    if (lastLatencyMs_ >= 0) {
        text += tr("   capture→display %1 ms").arg(lastLatencyMs_, 0, 'f', 1);
    }
    frameInfo_->setText(text);
}

void MainWindow::onControlState(const proto::ControlState& state)
{
    youControl_ = state.you_control();
    controller_ = youControl_ ? QString() : QString::fromStdString(state.controller());
    teleop_->setControlling(youControl_);
    tuning_->setControlling(youControl_);
    recording_->setControlling(youControl_);
    if (youControl_) {
        controlLabel_->setText(tr("<b style='color:#50e070'>You control</b> (%1 consoles)").arg(state.watchers()));
        takeControl_->setText(tr("Release control"));
    } else {
        controlLabel_->setText(controller_.isEmpty()
                                   ? tr("<b style='color:#f0c040'>Watching</b> — nobody controls")
                                   : tr("<b style='color:#f0c040'>Watching</b> — %1 controls").arg(controller_.toHtmlEscaped()));
        takeControl_->setText(controller_.isEmpty() ? tr("Take control") : tr("Take over"));
    }
}

void MainWindow::onStatus(const proto::Status& status)
{
    telemetry_->applyStatus(status);
    teleopPanel_->applyDriveState(status.drive());
    const bool degraded = status.detector_ready() && status.has_calibration() && calibrationDegraded(status.calibration());
    const QString warning =
        degraded ? tr("%1 calibration — not the full obstacle detection").arg(calibrationModeText(status.calibration()))
                 : QString();
    const QString summary = degraded ? QString::fromStdString(status.calibration().summary()) : QString();
    if (warning != calibrationWarning_ || summary != calibrationSummary_) {
        calibrationWarning_ = warning;
        calibrationSummary_ = summary;
        refreshWarning();
    }
    if (agentEstop_ != status.drive().estop_latched()) {
        agentEstop_ = status.drive().estop_latched();
        refreshEstop();
    }
}

void MainWindow::onSessionLost()
{
    youControl_ = false;
    controller_.clear();
    agentEstop_ = false;
    teleop_->setControlling(false);
    teleop_->releaseAll();
    alert_->clear();
    calibrationWarning_.clear();
    calibrationSummary_.clear();
    tuning_->clear();
    recording_->setControlling(false);
    telemetry_->clear();
    const QString why = connection_->state() == ConnectionState::Idle ? tr("Not connected") : tr("Connection lost");
    live_->clearFrame(why);
    subtracted_->clearFrame(why);
    teleopPanel_->clearDriveState(why);
    controlLabel_->setText(tr("<b>No session</b>"));
    takeControl_->setText(tr("Take control"));
    takeControl_->setEnabled(false);
    refreshEstop();
    refreshConnectionBadge();
}

void MainWindow::refreshWarning()
{
    const bool active = alert_->isActive();
    live_->setWarning(active, alert_->flashPhase());
    subtracted_->setWarning(active, alert_->flashPhase());
    if (active) {
        const bool on = alert_->flashPhase();
        banner_->setText(QStringLiteral("⚠  %1").arg(alert_->message()));
        banner_->setStyleSheet(QStringLiteral("font-size: 20px; font-weight: bold; border-radius: 4px; "
                                              "color: %1; background: %2;")
                                   .arg(on ? QStringLiteral("white") : QStringLiteral("#ffdddd"),
                                        on ? QStringLiteral("#d01818") : QStringLiteral("#6a0a0a")));
    } else if (connection_->isReady() && !calibrationWarning_.isEmpty()) {
        // No obstacle seen, but by a detector that sees less than usual: the
        // operator must not read it as "path clear".
        banner_->setText(QStringLiteral("⚠  %1 — no obstacle seen; %2")
                             .arg(calibrationWarning_, calibrationSummary_));
        banner_->setStyleSheet(QStringLiteral("font-size: 16px; font-weight: bold; color: #1a1200; background: #f0c040; "
                                              "border-radius: 4px;"));
    } else {
        banner_->setText(connection_->isReady() ? tr("Path clear — no obstacle detected") : tr("No detections"));
        banner_->setStyleSheet(QStringLiteral("font-size: 16px; color: #9fd8a8; background: #17331d; border-radius: 4px;"));
    }
    banner_->setToolTip(calibrationSummary_);
}

QString MainWindow::bannerText() const { return banner_->text(); }
bool MainWindow::bannerWarning() const { return alert_->isActive(); }

QString MainWindow::connectionText() const { return connectionBadge_->text(); }

void MainWindow::refreshConnectionBadge()
{
    const ConnectionState s = connection_->state();
    const ConnectionSettings& cs = connection_->settings();
    const QString where = QStringLiteral("%1:%2").arg(cs.host).arg(cs.port).toHtmlEscaped();
    QString text;
    switch (s) {
    case ConnectionState::Idle: text = tr("<b>● Not connected</b>"); break;
    case ConnectionState::Connecting:
    case ConnectionState::Handshaking:
        text = tr("<b style='color:#f0c040'>● %1</b> to %2…").arg(connectionStateName(s), where);
        break;
    case ConnectionState::Connected:
        text = tr("<b style='color:#50e070'>● Connected</b> to %1 %2 %3")
                   .arg(where, connection_->agentName().toHtmlEscaped(),
                        connection_->isEncrypted() ? tr("(TLS, pinned)")
                                                   : tr("<b style='color:#f0c040'>(plaintext)</b>"));
        connectionBadge_->setToolTip(connection_->isEncrypted()
                                         ? tr("Agent certificate SHA-256 %1").arg(connection_->agentFingerprint())
                                         : tr("Unencrypted development link (--insecure-plaintext)"));
        break;
    case ConnectionState::Reconnecting: {
        const qint64 lost = connection_->lostForMs();
        text = tr("<b style='color:#ff5050'>● Lost for %1 s</b> — reconnecting to %2 (attempt %3)")
                   .arg(lost < 0 ? 0 : lost / 1000)
                   .arg(where)
                   .arg(connection_->reconnectAttempt());
        break;
    }
    case ConnectionState::Failed:
        text = tr("<b style='color:#ff5050'>✖ Failed</b>: %1").arg(connection_->lastError().toHtmlEscaped());
        break;
    }
    connectionBadge_->setText(text);
    if (!alert_->isActive()) {
        refreshWarning();
    }
}

void MainWindow::refreshEstop()
{
    const bool latched = teleop_->isEstopLatched() || agentEstop_;
    estop_->setText(latched ? tr("E-STOP\nLATCHED") : tr("E-STOP"));
    estop_->setStyleSheet(latched ? QStringLiteral("QPushButton { background: #ffd400; color: #700000; font-size: 18px;"
                                                   " font-weight: bold; border: 4px solid #d00000; border-radius: 8px; }")
                                  : QStringLiteral("QPushButton { background: #d00000; color: white; font-size: 22px;"
                                                   " font-weight: bold; border: 4px solid #700000; border-radius: 8px; }"
                                                   "QPushButton:pressed { background: #900000; }"));
    resetEstop_->setEnabled(latched);
}

bool MainWindow::handleDriveKey(QKeyEvent* key, bool down)
{
    if (key->isAutoRepeat()) {
        return true;  // held keys repeat; the controller already knows they are down
    }
    switch (key->key()) {
    case Qt::Key_Up:
    case Qt::Key_W: teleop_->setKey(DriveInput::Forward, down); return true;
    case Qt::Key_Down:
    case Qt::Key_S: teleop_->setKey(DriveInput::Backward, down); return true;
    case Qt::Key_Left:
    case Qt::Key_A: teleop_->setKey(DriveInput::Left, down); return true;
    case Qt::Key_Right:
    case Qt::Key_D: teleop_->setKey(DriveInput::Right, down); return true;
    case Qt::Key_Space:
        if (down) {
            teleop_->stop();
        }
        return true;
    default: return false;
    }
}

bool MainWindow::eventFilter(QObject* watched, QEvent* event)
{
    const QEvent::Type type = event->type();
    if (type != QEvent::KeyPress && type != QEvent::KeyRelease) {
        return QMainWindow::eventFilter(watched, event);
    }
    auto* widget = qobject_cast<QWidget*>(watched);
    if (widget == nullptr || widget->window() != this) {
        return QMainWindow::eventFilter(watched, event);
    }
    auto* key = static_cast<QKeyEvent*>(event);
    if (key->key() == Qt::Key_Escape && type == QEvent::KeyPress) {
        teleop_->stop();  // Escape stops from anywhere, text fields included
        return true;
    }
    const QWidget* focus = QApplication::focusWidget();
    if (type == QEvent::KeyRelease) {
        // A release always counts, even if focus moved into a text field meanwhile.
        const bool handled = handleDriveKey(key, false);
        return handled && !(focus && isTextInput(focus));
    }
    if (focus != nullptr && isTextInput(focus)) {
        return QMainWindow::eventFilter(watched, event);
    }
    return handleDriveKey(key, true) || QMainWindow::eventFilter(watched, event);
}

bool MainWindow::event(QEvent* event)
{
    if (event->type() == QEvent::WindowDeactivate || event->type() == QEvent::FocusOut) {
        teleop_->releaseAll();  // focus loss: keys released elsewhere would never reach us
    }
    return QMainWindow::event(event);
}

void MainWindow::closeEvent(QCloseEvent* event)
{
    teleop_->stop();
    connection_->disconnectFromAgent();
    QMainWindow::closeEvent(event);
}

void MainWindow::connectToAgent(const ConnectionSettings& settings)
{
    connection_->connectToAgent(settings);
    refreshConnectionBadge();
}

void MainWindow::showConnectDialog()
{
    const QList<RecentAgent> recent = loadRecentAgents(*settings_);
    RecentAgent initial = recent.isEmpty() ? RecentAgent{QStringLiteral("127.0.0.1"), 7400, qEnvironmentVariable("USER"), {}}
                                           : recent.front();
    ConnectionDialog dialog(settings_, initial, this);
    if (dialog.exec() == QDialog::Accepted) {
        connectToAgent(dialog.connectionSettings());
    }
}

void MainWindow::showTab(int index)
{
    tabs_->setCurrentIndex(index);
}

bool MainWindow::saveScreenshot(const QString& path)
{
    return grab().save(path, "PNG");
}

}  // namespace activelight::console
