// The console's main window: connection bar, obstacle banner, live and
// background-subtracted views, teleop, and tabs for telemetry, tuning and
// recording. It wires the AgentConnection to the widgets; widgets never talk
// to the socket except through the connection object.
#pragma once

#include "activelight/console/agent_connection.h"

#include <QMainWindow>
#include <QMessageBox>
#include <QPointer>
#include <QSettings>
#include <QTimer>

#include <cstdint>
#include <deque>
#include <memory>

class QCheckBox;
class QLabel;
class QPushButton;
class QTabWidget;

namespace activelight::proto {
class ControlState;
class FrameBundle;
class Status;
}  // namespace activelight::proto

namespace activelight::console {

class GamepadInput;
class LatestFrameDecoder;
class ObstacleAlert;
class RecordingPanel;
class TelemetryPanel;
class TeleopController;
class TeleopPanel;
class TuningPanel;
class VideoView;

class MainWindow final : public QMainWindow {
    Q_OBJECT
public:
    // settings: persistent state (recent agents, overlays, mute, last tuning); not owned.
    explicit MainWindow(QSettings* settings, QWidget* parent = nullptr);
    ~MainWindow() override;

    void connectToAgent(const ConnectionSettings& settings);
    // Asks for control each time a session becomes ready (scripted runs).
    void setTakeControlOnConnect(bool on) { takeControlOnConnect_ = on; }
    // Shows the connect dialog; connects when accepted.
    void showConnectDialog();
    bool saveScreenshot(const QString& path);
    // 0 telemetry, 1 tuning, 2 recording.
    void showTab(int index);

    // Parts, for tests and the application.
    AgentConnection* connection() const { return connection_; }
    TeleopController* teleop() const { return teleop_; }
    ObstacleAlert* alert() const { return alert_; }
    VideoView* liveView() const { return live_; }
    VideoView* subtractedView() const { return subtracted_; }
    TuningPanel* tuningPanel() const { return tuning_; }
    TelemetryPanel* telemetryPanel() const { return telemetry_; }
    TeleopPanel* teleopPanel() const { return teleopPanel_; }
    RecordingPanel* recordingPanel() const { return recording_; }
    LatestFrameDecoder* frameDecoder() const { return decoder_; }
    QPushButton* estopButton() const { return estop_; }
    QPushButton* resetEstopButton() const { return resetEstop_; }
    QPushButton* controlButton() const { return takeControl_; }
    // The open "trust this agent?" question (first use), or the open
    // certificate-mismatch refusal; nullptr when none is shown.
    QMessageBox* certificateDialog() const { return certificateDialog_; }
    QString connectionText() const;
    QString bannerText() const;
    bool bannerWarning() const;
    // The banner's warning that the detector runs on a degraded calibration
    // (weak pattern, block-coded frames), "" when it does not.
    QString calibrationWarning() const { return calibrationWarning_; }
    std::uint64_t framesShown() const { return framesShown_; }
    std::uint64_t framesDropped() const;
    // Median capture-to-display latency over the last 300 frames, ms; -1 if unknown.
    double captureToDisplayMedianMs() const;

protected:
    bool eventFilter(QObject* watched, QEvent* event) override;
    bool event(QEvent* event) override;
    void closeEvent(QCloseEvent* event) override;

private:
    QWidget* buildTopBar();
    QWidget* buildViews();
    QWidget* buildOverlayBar();
    void wireConnection();
    void onFrameBundle(std::shared_ptr<const proto::FrameBundle> bundle);
    void onFrameReady();
    void onControlState(const proto::ControlState& state);
    void onStatus(const proto::Status& status);
    void onSessionLost();
    void askToTrustAgent(const QString& endpoint, const QString& fingerprint);
    void showCertificateMismatch(const QString& message);
    void refreshWarning();
    void refreshConnectionBadge();
    void refreshEstop();
    void refreshFrameInfo();
    void applyOverlayOptions();
    bool handleDriveKey(QKeyEvent* key, bool down);

    QSettings* settings_;
    QPointer<QMessageBox> certificateDialog_;
    AgentConnection* connection_ = nullptr;
    LatestFrameDecoder* decoder_ = nullptr;
    ObstacleAlert* alert_ = nullptr;
    TeleopController* teleop_ = nullptr;
    GamepadInput* gamepad_ = nullptr;
    VideoView* live_ = nullptr;
    VideoView* subtracted_ = nullptr;
    TuningPanel* tuning_ = nullptr;
    TelemetryPanel* telemetry_ = nullptr;
    TeleopPanel* teleopPanel_ = nullptr;
    RecordingPanel* recording_ = nullptr;
    QTabWidget* tabs_ = nullptr;
    QLabel* connectionBadge_ = nullptr;
    QLabel* controlLabel_ = nullptr;
    QLabel* banner_ = nullptr;
    QString calibrationWarning_;  // Status.calibration when degraded, else ""
    QString calibrationSummary_;
    QLabel* frameInfo_ = nullptr;
    QPushButton* takeControl_ = nullptr;
    QPushButton* estop_ = nullptr;
    QPushButton* resetEstop_ = nullptr;
    QCheckBox* mute_ = nullptr;
    QCheckBox* overlayChecks_[5] = {};
    QTimer uiTimer_;   // connection badge ("lost for N s")
    QTimer fpsTimer_;  // display fps once a second
    bool youControl_ = false;
    bool takeControlOnConnect_ = false;
    QString controller_;
    bool agentEstop_ = false;
    std::uint64_t framesShown_ = 0;
    std::uint64_t framesInSecond_ = 0;
    std::uint64_t agentSkipped_ = 0;
    std::uint64_t lastFrameIndex_ = 0;
    double lastLatencyMs_ = -1.0;
    std::deque<double> latencies_;  // last 300 capture-to-display latencies, ms
};

}  // namespace activelight::console
