// The agent's end of the MERLIN serial link: opens the configured serial
// device with Qt SerialPort, reconnects when it disappears, sends drive /
// stop / heartbeat packets and decodes the C167's telemetry. Lives in the Qt
// thread.
#pragma once

#include "activelight/agent/config.h"
#include "activelight/agent/merlin/protocol.h"

#include <QObject>
#include <QSerialPort>
#include <QTimer>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace activelight::agent::merlin {

enum class LinkState { Down, Connecting, Up };

class MerlinLink : public QObject {
    Q_OBJECT
public:
    MerlinLink(MerlinConfig config, const Clock& clock, QObject* parent = nullptr);
    ~MerlinLink() override;

    // Starts trying to open the device (no-op without a device).
    void start();
    // Sends one setpoint. Zero output goes as Stop the first time after motion
    // (so the C167 brakes at once), as Heartbeat afterwards.
    void sendOutput(double speedMps, double steeringRad);
    // Writes whatever is queued, waiting at most `timeoutMs` (shutdown path).
    void flush(int timeoutMs);

    // Up = device open and telemetry fresher than telemetry_timeout_ms.
    LinkState state() const;
    const std::string& lastError() const { return lastError_; }
    std::optional<Telemetry> lastTelemetry() const { return telemetry_; }
    const ParserStats& parserStats() const { return parser_.stats(); }
    std::uint64_t packetsSent() const { return packetsSent_; }
    std::uint64_t reconnects() const { return reconnects_; }

signals:
    void telemetryReceived(const activelight::agent::merlin::Telemetry& telemetry);
    void stateChanged();

private:
    void tryOpen();
    void onReadyRead();
    void onError(QSerialPort::SerialPortError error);
    void closePort(const std::string& why);
    void handle(const Packet& packet);

    MerlinConfig config_;
    const Clock& clock_;
    std::unique_ptr<QSerialPort> port_;
    QTimer reopenTimer_;
    QTimer interByteTimer_;  // a packet left incomplete this long was truncated
    PacketParser parser_;
    std::optional<Telemetry> telemetry_;
    std::int64_t lastTelemetryUs_ = 0;
    std::uint16_t txSequence_ = 0;
    bool lastWasMotion_ = true;
    std::uint64_t packetsSent_ = 0;
    std::uint64_t reconnects_ = 0;
    std::string lastError_;
    LinkState lastReported_ = LinkState::Down;
};

}  // namespace activelight::agent::merlin
