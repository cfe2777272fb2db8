// The console server: TLS over TCP (QSslServer, self-signed certificate the
// consoles pin) or loopback-only plaintext, with the length-prefixed Envelope
// framing of common/net. Hello with protocol version and nonce, HMAC operator
// authentication bound to the certificate, login timeout, one controlling
// console at a time, watchers, per-console frame skipping under backpressure,
// a ConfigSet rate limit, Reject for bad messages. Lives in the Qt thread;
// what the messages mean is decided by the ServerHandler.
#pragma once

#include "activelight/agent/auth_limiter.h"
#include "activelight/agent/config.h"
#include "activelight.pb.h"

#include <QObject>
#include <QTcpServer>
#include <QTimer>

#include <cstdint>
#include <map>
#include <memory>
#include <string>

class QHostAddress;
class QTcpSocket;

namespace activelight::agent {

// What the agent does with accepted console requests (implemented by Agent).
class ServerHandler {
public:
    virtual ~ServerHandler() = default;
    virtual void onControllerChanged(bool present, const std::string& operatorName) = 0;
    virtual void onDrive(const proto::Drive& drive) = 0;
    virtual void onStop(bool estop) = 0;
    virtual void onResetEstop() = 0;
    virtual proto::ConfigState configState() = 0;
    virtual proto::ConfigResult applyConfig(const proto::ConfigSet& request) = 0;
    virtual proto::RecordState startRecording(const std::string& name) = 0;
    virtual proto::RecordState stopRecording() = 0;
};

struct ServerStats {
    std::uint64_t connectionsAccepted = 0;
    std::uint64_t messagesRejected = 0;
    std::uint64_t bundlesSent = 0;
    std::uint64_t bundlesSkipped = 0;
    std::uint64_t loginTimeouts = 0;          // closed: not authenticated in server.login_timeout_ms
    std::uint64_t configSetsRateLimited = 0;  // ConfigSets refused by server.config_set_rate_per_s
    std::uint64_t tlsHandshakeFailures = 0;   // not TLS, bad handshake or handshake timeout
    std::uint64_t tlsSessionErrors = 0;       // closed: a corrupted, forged or unreadable TLS record
    std::uint64_t authFailures = 0;           // wrong key or unknown operator (login timeouts not included)
    std::uint64_t connectionsRefused = 0;     // from an address blocked after failed logins
    std::uint64_t addressBlocks = 0;          // blocks started (server.auth_failures_max reached)
    std::uint64_t drivesStale = 0;            // Drives older than server.drive_max_age_ms, or untimed
};

// The bytes the operator's HMAC covers: the Hello nonce, followed on a TLS
// session by the SHA-256 of the agent certificate (DER) the console saw. A
// relay with its own certificate thus cannot reuse the console's answer.
std::string authChallenge(const std::string& nonce, const std::string& certificateSha256);

class ConsoleServer : public QObject {
    Q_OBJECT
public:
    ConsoleServer(ServerConfig config, std::string roverName, ServerHandler& handler,
                  QObject* parent = nullptr);
    ~ConsoleServer() override;

    // Loads or creates the TLS identity (server.tls) and listens.
    Status listen();
    std::uint16_t port() const;
    bool tlsEnabled() const { return config_.tls.enabled; }
    // "AB:CD:..." SHA-256 of the agent certificate; empty in plaintext mode.
    const std::string& fingerprint() const { return fingerprint_; }

    // Sends to every authenticated console; frames are skipped for a console
    // whose socket holds more than send_buffer_cap_bytes unsent.
    void broadcastBundle(proto::FrameBundle bundle);
    void broadcastStatus(const proto::Status& status);
    void broadcastTelemetry(const proto::RoverTelemetry& telemetry);
    void broadcastConfigState(const proto::ConfigState& state);
    void broadcastRecordState(const proto::RecordState& state);

    bool hasController() const { return controller_ != nullptr; }
    std::size_t connections() const { return connections_.size(); }
    const ServerStats& stats() const { return stats_; }
    // Source addresses currently refused after failed logins.
    std::size_t blockedAddresses() const;
    // stats() and the current sessions, as sent in every Status.
    proto::ServerCounters counters() const;
    // Capture stamp -> bundle written to a socket, for the status median (ms).
    double takeSendLatencyMedianMs();

private:
    struct Connection;

    Status setUpTls();
    void onNewConnection();
    void onTlsFailure(QTcpSocket* socket, const QString& what);
    bool allowConfigSet(Connection& c);
    void onReadyRead(Connection& c);
    void onDisconnected(QTcpSocket* socket);
    void dispatch(Connection& c, const proto::Envelope& envelope);
    void handleHello(Connection& c, const proto::Hello& hello);
    void handleAuth(Connection& c, const proto::Auth& auth);
    void handleControl(Connection& c, const proto::ControlRequest& request);
    void handleDrive(Connection& c, const proto::Drive& drive);
    // `log` false: counted and answered, but the caller logs (rate-limited).
    void reject(Connection& c, const std::string& reason, bool log = true);
    void send(Connection& c, proto::Envelope& envelope);
    void sendControlStates();
    void setController(Connection* c);
    void closeConnection(Connection& c, const std::string& why);
    void checkStalledReads();
    // Gate of the listening socket: false refuses a connection from `address`
    // before any byte of it is read (before the TLS handshake).
    bool admit(const QHostAddress& address);
    void onLoginFailed(Connection& c, const std::string& what);

    ServerConfig config_;
    std::string roverName_;
    ServerHandler& handler_;
    std::unique_ptr<QTcpServer> server_;  // a QSslServer unless server.tls.enabled is false
    QTimer housekeeping_;
    std::map<QTcpSocket*, std::unique_ptr<Connection>> connections_;
    Connection* controller_ = nullptr;
    ServerStats stats_;
    AuthFailureLimiter authLimiter_;
    std::int64_t refusalLogUs_ = 0;      // last "refused" log line (at most one per second)
    std::uint64_t refusalsUnlogged_ = 0;
    std::int64_t staleLogUs_ = 0;        // last "stale drive" log line (at most one per second)
    std::vector<double> sendLatencyMs_;
    std::string fingerprint_;
    std::string certificateSha256_;  // raw 32 bytes, for authChallenge
};

}  // namespace activelight::agent
