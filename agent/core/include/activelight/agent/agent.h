// The agent: wires capture, pipeline, supervisor, MERLIN link, console server
// and recorder together in the Qt thread. The supervisor is evaluated on
// every event that can stop the rover, and by a timer: at 50 Hz while the
// drive output is non-zero, at the heartbeat period (20 Hz by default) while
// it is zero; its output goes to the C167 at merlin.send_rate_hz
// (immediately when it changes).
#pragma once

#include "activelight/agent/capture.h"
#include "activelight/agent/config.h"
#include "activelight/agent/console_server.h"
#include "activelight/agent/merlin/link.h"
#include "activelight/agent/pipeline.h"
#include "activelight/agent/recorder.h"
#include "activelight/agent/supervisor.h"

#include <QObject>
#include <QTimer>

#include <memory>

namespace activelight::agent {

class Agent : public QObject, public ServerHandler {
    Q_OBJECT
public:
    explicit Agent(AgentConfig config, QObject* parent = nullptr);
    ~Agent() override;

    // Opens the server, starts the threads and the link.
    Status start();
    // Zeroes the drive (sent and flushed to the C167), then stops everything.
    void shutdown();
    std::uint16_t serverPort() const { return server_ ? server_->port() : 0; }

    // ServerHandler
    void onControllerChanged(bool present, const std::string& operatorName) override;
    void onDrive(const proto::Drive& drive) override;
    void onStop(bool estop) override;
    void onResetEstop() override;
    proto::ConfigState configState() override;
    proto::ConfigResult applyConfig(const proto::ConfigSet& request) override;
    proto::RecordState startRecording(const std::string& name) override;
    proto::RecordState stopRecording() override;

signals:
    // A finite source (a file or clip with camera.loop off) ended and every
    // frame was processed.
    void sourceFinished();

private:
    void onPipelineResult();
    void onTelemetry(const merlin::Telemetry& telemetry);
    void tick();
    void evaluateAndSend(bool force);
    int tickPeriodMs(const DriveOutput& out) const;
    void sendStatus();
    proto::Status buildStatus();
    proto::RecordState recordState() const;
    void printDetection(const proto::FrameBundle& bundle) const;
    std::vector<vision::ParamDescriptor> agentDescriptors() const;

    AgentConfig config_;
    SteadyClock clock_;
    Supervisor supervisor_;
    MotionFeed motion_;
    LatestSlot<CapturedFrame> frames_;
    std::unique_ptr<CaptureThread> capture_;
    std::unique_ptr<Pipeline> pipeline_;
    std::unique_ptr<Recorder> recorder_;
    std::unique_ptr<merlin::MerlinLink> link_;
    std::unique_ptr<ConsoleServer> server_;
    QTimer tickTimer_;
    QTimer statusTimer_;
    DriveOutput lastOutput_;
    std::int64_t lastSendUs_ = 0;
    std::int64_t lastReasonStatusUs_ = 0;
    std::int64_t lastTelemetryBroadcastUs_ = 0;
    std::uint64_t configRevision_ = 1;
    CameraSettings camera_;
    bool shutDown_ = false;
    bool finishing_ = false;
    // CPU accounting between two status messages.
    double lastCpuS_ = 0.0;
    std::int64_t lastCpuWallUs_ = 0;
};

}  // namespace activelight::agent
