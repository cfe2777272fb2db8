// Client side of the agent protocol: one TLS (or loopback plaintext) session
// to activelight-agent with certificate pinning, framing, hello/auth
// handshake, clock-offset pings and automatic reconnect.
#pragma once

#include "activelight/console/clock_offset.h"
#include "activelight/console/known_agents.h"

#include <QByteArray>
#include <QElapsedTimer>
#include <QObject>
#include <QString>
#include <QTimer>

#include <cstdint>
#include <memory>
#include <vector>

class QSettings;
class QSslSocket;

namespace activelight::proto {
class Envelope;
class Hello;
class ControlState;
class Status;
class FrameBundle;
class RoverTelemetry;
class ConfigState;
class ConfigResult;
class RecordState;
class ParamValue;
}  // namespace activelight::proto

namespace activelight::net {
class FrameDecoder;
}

namespace activelight::console {

// Where and as whom to connect.
struct ConnectionSettings {
    QString host = QStringLiteral("127.0.0.1");
    quint16 port = 7400;
    QString operatorName;
    QByteArray key;  // operator key; empty when the agent needs none
    // TLS is the default. Plaintext only for an agent started with
    // --insecure-plaintext on the same machine (loopback).
    bool insecurePlaintext = false;
    // "AB:CD:..." expected agent certificate (--agent-fingerprint); empty =
    // the pin from the known agents, or trust on first use.
    QString expectedFingerprint;
    // What to do with an agent that has neither a pin nor an expected
    // fingerprint: ask the operator (certificateConfirmationRequired), pin it
    // without asking (--accept-new-agent, scripts), or refuse it.
    enum class FirstUse { Ask, Accept, Refuse };
    FirstUse firstUse = FirstUse::Ask;
};

enum class ConnectionState {
    Idle,          // not asked to connect
    Connecting,    // TCP connect / TLS handshake in progress (first attempt)
    Handshaking,   // transport up and agent verified, waiting for hello / auth result
    Connected,     // session ready: messages flow
    Reconnecting,  // connection lost; retrying with backoff
    Failed,        // refused for good (wrong protocol version, bad key, certificate mismatch)
};

QString connectionStateName(ConnectionState state);

// Owns the socket; lives on the GUI thread and never blocks (QSslSocket is
// fully asynchronous). On TLS the agent's certificate fingerprint is checked
// against --agent-fingerprint or the pin in KnownAgents before any byte is
// sent; a first-seen agent is, by default, held with nothing sent until the
// operator confirms its fingerprint (certificateConfirmationRequired ->
// confirmCertificate), then pinned (agentCertificatePinned); a changed
// certificate fails the session for good. Parsed messages go out as signals; frame bundles are
// shared pointers so a decoder thread can hold them without copying the JPEGs.
class AgentConnection final : public QObject {
    Q_OBJECT
public:
    explicit AgentConnection(QObject* parent = nullptr);
    ~AgentConnection() override;

    // Starts a session and keeps it up (reconnecting) until disconnectFromAgent().
    void connectToAgent(const ConnectionSettings& settings);
    void disconnectFromAgent();

    ConnectionState state() const { return state_; }
    bool isReady() const { return state_ == ConnectionState::Connected; }
    const ConnectionSettings& settings() const { return settings_; }
    // Milliseconds since the last session was lost; -1 while connected or idle.
    qint64 lostForMs() const;
    int reconnectAttempt() const { return attempt_; }
    QString lastError() const { return lastError_; }
    QString agentName() const { return agentName_; }
    QString roverName() const { return roverName_; }
    const ClockOffsetEstimator& clock() const { return clock_; }

    // Each returns false (and sends nothing) when the session is not ready.
    // sendDrive also before the agent's clock offset is known (first Pong):
    // each Drive carries its send time on the agent's clock.
    bool sendDrive(double speedMps, double steeringRad, bool deadmanHeld);
    bool sendStop(bool estop);
    bool sendResetEstop();
    bool requestControl(bool take, bool force = false);
    bool requestConfig();
    // Returns the request id (0 when not sent).
    std::uint64_t sendConfig(const std::vector<proto::ParamValue>& values);
    bool startRecording(const QString& clipName);
    bool stopRecording();
    std::uint64_t lastDriveSequence() const { return driveSequence_; }

    // Reconnect backoff bounds, milliseconds (tests shorten them).
    void setReconnectDelays(int firstMs, int maxMs);

    // Keep pins in these settings (group knownAgents); nullptr = in memory.
    void setKnownAgentsSettings(QSettings* settings) { known_ = KnownAgents(settings); }
    const KnownAgents& knownAgents() const { return known_; }
    // The verified agent certificate of the current session; empty on plaintext.
    QString agentFingerprint() const { return agentFingerprint_; }
    bool isEncrypted() const { return !certificateSha256_.isEmpty(); }
    // True when the last session failed because the certificate did not match its pin.
    bool certificateMismatch() const { return certificateMismatch_; }
    // The operator's answer to certificateConfirmationRequired(): true pins
    // the fingerprint and goes on (or lets the next attempt go on if the agent
    // gave up waiting); false fails the session for good. Ignored when no
    // confirmation is pending.
    void confirmCertificate(bool trusted);
    // The fingerprint waiting for the operator's confirmation; empty when none.
    QString pendingFingerprint() const { return pendingFingerprint_; }

signals:
    void stateChanged(activelight::console::ConnectionState state);
    // First TLS contact with host:port: its fingerprint was pinned (show it to the operator).
    void agentCertificatePinned(const QString& endpoint, const QString& fingerprint);
    // First TLS contact with host:port under FirstUse::Ask: nothing is sent
    // until confirmCertificate() (emitted once per pending fingerprint).
    void certificateConfirmationRequired(const QString& endpoint, const QString& fingerprint);
    void sessionReady();
    void sessionLost();  // emitted once when a ready session ends for any reason
    void errorOccurred(const QString& message);
    void controlStateReceived(const activelight::proto::ControlState& state);
    void statusReceived(const activelight::proto::Status& status);
    void frameBundleReceived(std::shared_ptr<const activelight::proto::FrameBundle> bundle);
    void telemetryReceived(const activelight::proto::RoverTelemetry& telemetry);
    void configStateReceived(const activelight::proto::ConfigState& state);
    void configResultReceived(const activelight::proto::ConfigResult& result);
    void recordStateReceived(const activelight::proto::RecordState& state);
    void rejectReceived(const QString& reason);
    void clockOffsetChanged();

private:
    void openSocket();
    void onConnected();
    void onEncrypted();
    void trustVerified(const QByteArray& digest);
    void onReadyRead();
    void onSocketClosed();
    void dispatch(proto::Envelope& envelope);
    void handleHello(const proto::Hello& hello);
    void becomeReady();
    void endSession(const QString& reason, bool retry);
    void scheduleReconnect();
    void setState(ConnectionState state);
    bool send(proto::Envelope& envelope, bool requireReady = true);
    void sendPing();

    ConnectionSettings settings_;
    ConnectionState state_ = ConnectionState::Idle;
    QSslSocket* socket_ = nullptr;  // child; recreated per attempt
    std::unique_ptr<net::FrameDecoder> decoder_;
    QTimer reconnectTimer_;
    QTimer handshakeTimer_;
    QTimer pingTimer_;
    QElapsedTimer lostTimer_;
    bool wanted_ = false;      // the user asked for a session
    bool wasReady_ = false;    // the current socket reached Connected
    bool authPending_ = false;
    int attempt_ = 0;
    int firstDelayMs_ = 500;
    int maxDelayMs_ = 5000;
    std::uint64_t sendSequence_ = 0;
    std::uint64_t driveSequence_ = 0;
    std::uint64_t configRequestId_ = 0;
    QString lastError_;
    KnownAgents known_;
    QString agentFingerprint_;
    QByteArray certificateSha256_;  // raw digest bound into the operator HMAC
    bool certificateMismatch_ = false;
    QString pendingFingerprint_;   // first use: waiting for confirmCertificate()
    QString pendingEndpoint_;
    QByteArray pendingDigest_;
    QString agentName_;
    QString roverName_;
    ClockOffsetEstimator clock_;
};

}  // namespace activelight::console
