// Telemetry panel: rover state (speed, steering, heading, battery, ultrasonic
// ranges), camera / link / detector state (and how the detector calibrated:
// a degraded mode stands out as a warning), the console server's counters
// (sessions, failed logins, refused connections, rejected messages, TLS
// errors, skipped frames), and strip charts of fps, detection latency,
// capture-to-display latency and detector confidence.
#pragma once

#include <QWidget>

class QFormLayout;
class QLabel;

namespace activelight::proto {
class Status;
class RoverTelemetry;
}  // namespace activelight::proto

namespace activelight::console {

class PlotWidget;

class TelemetryPanel final : public QWidget {
    Q_OBJECT
public:
    explicit TelemetryPanel(QWidget* parent = nullptr);

    void applyStatus(const proto::Status& status);
    void applyTelemetry(const proto::RoverTelemetry& telemetry);
    // One displayed frame: detection latency and confidence, and the
    // capture-to-display latency when the clock offset is known (< 0: unknown).
    void addFrame(double detectMs, double confidence, double captureToDisplayMs);
    void addDisplayFps(double fps);
    void clear();

    PlotWidget* fpsPlot() const { return fps_; }
    PlotWidget* detectLatencyPlot() const { return detectLatency_; }
    PlotWidget* endToEndPlot() const { return endToEnd_; }
    PlotWidget* confidencePlot() const { return confidence_; }

private:
    QLabel* addRow(QFormLayout* form, const QString& name);
    void applyCalibration(const proto::Status& status);

    QLabel* speed_ = nullptr;
    QLabel* steering_ = nullptr;
    QLabel* heading_ = nullptr;
    QLabel* battery_ = nullptr;
    QLabel* odometry_ = nullptr;
    QLabel* ultrasonic_ = nullptr;
    QLabel* motors_ = nullptr;
    QLabel* camera_ = nullptr;
    QLabel* link_ = nullptr;
    QLabel* detector_ = nullptr;
    QLabel* calibration_ = nullptr;  // Status.calibration; objectName "detectorCalibration"
    QLabel* agent_ = nullptr;
    // Console server counters (Status.server).
    QLabel* sessions_ = nullptr;
    QLabel* logins_ = nullptr;
    QLabel* messages_ = nullptr;
    QLabel* tls_ = nullptr;
    QLabel* frames_ = nullptr;
    PlotWidget* fps_ = nullptr;
    PlotWidget* detectLatency_ = nullptr;
    PlotWidget* endToEnd_ = nullptr;
    PlotWidget* confidence_ = nullptr;
};

}  // namespace activelight::console
