// Console server: TLS, sessions, authentication, control arbitration, limits, backpressure.
#include "activelight/agent/console_server.h"

#include "activelight/agent/tls_identity.h"
#include "activelight/net/auth.h"
#include "activelight/net/framing.h"

#include <QCryptographicHash>
#include <QHostAddress>
#include <QSslCipher>
#include <QSslConfiguration>
#include <QSslKey>
#include <QSslServer>
#include <QSslSocket>
#include <QTcpSocket>
#include <spdlog/spdlog.h>

#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>

namespace activelight::agent {

namespace {

constexpr qint64 kSocketReadBufferBytes = 256 * 1024;
constexpr std::int64_t kPartialMessageTimeoutUs = 5'000'000;
constexpr int kHousekeepingMs = 250;

std::int64_t systemUs()
{
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}

std::string fmtRate(double perSecond)
{
    char text[32];
    std::snprintf(text, sizeof text, "%g", perSecond);
    return text;
}

std::int64_t steadyUs()
{
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

// TLS 1.3 suites, and for TLS 1.2 only forward-secret AEAD suites that an
// ECDSA certificate can serve.
QList<QSslCipher> strongCiphers()
{
    QList<QSslCipher> out;
    for (const QSslCipher& c : QSslConfiguration::supportedCiphers()) {
        const QString name = c.name();
        const bool tls13 = c.protocol() == QSsl::TlsV1_3;
        const bool tls12Aead = name.startsWith(QLatin1String("ECDHE-ECDSA-")) &&
                               (name.contains(QLatin1String("GCM")) || name.contains(QLatin1String("CHACHA20")));
        if (tls13 || tls12Aead) {
            out << c;
        }
    }
    return out;
}

// The key the failed-login limiter counts under: the IPv4 address (also when
// IPv4-mapped), and for IPv6 the /64 prefix, since one host holds a whole /64.
std::string sourceKey(const QHostAddress& address)
{
    bool v4 = false;
    const quint32 ip4 = address.toIPv4Address(&v4);
    if (v4) {
        return QHostAddress(ip4).toString().toStdString();
    }
    Q_IPV6ADDR ip6 = address.toIPv6Address();
    for (int i = 8; i < 16; ++i) {
        ip6[i] = 0;
    }
    return QHostAddress(ip6).toString().toStdString() + "/64";
}

// A listening socket that asks `admit` about every accepted descriptor before
// Qt wraps it: a refused one is closed at once, so a blocked address costs
// neither a TLS handshake nor a socket object.
template <class Base>
class GatedServer final : public Base {
public:
    explicit GatedServer(std::function<bool(const QHostAddress&)> admit) : admit_(std::move(admit)) {}

protected:
    void incomingConnection(qintptr descriptor) override
    {
        sockaddr_storage peer{};
        socklen_t length = sizeof peer;
        const int fd = static_cast<int>(descriptor);
        if (::getpeername(fd, reinterpret_cast<sockaddr*>(&peer), &length) == 0 &&
            !admit_(QHostAddress(reinterpret_cast<const sockaddr*>(&peer)))) {
            ::close(fd);
            return;
        }
        Base::incomingConnection(descriptor);
    }

private:
    std::function<bool(const QHostAddress&)> admit_;
};

}  // namespace

std::string authChallenge(const std::string& nonce, const std::string& certificateSha256)
{
    return nonce + certificateSha256;
}

struct ConsoleServer::Connection {
    explicit Connection(QTcpSocket* s)
        : socket(s), decoder(net::kConsoleToAgentMaxPayload), connectedUs(steadyUs())
    {
    }
    QTcpSocket* socket;
    net::FrameDecoder decoder;
    std::string nonce;
    std::string peer;
    std::string operatorName;
    bool helloDone = false;
    bool authenticated = false;
    bool closing = false;
    std::uint64_t rxSequence = 0;
    std::uint64_t txSequence = 0;
    std::uint64_t driveSequence = 0;
    std::uint32_t framesSkipped = 0;
    std::int64_t connectedUs = 0;
    std::string source;               // sourceKey() of the peer address
    std::int64_t partialSinceUs = 0;  // when the decoder started holding a partial frame
    double configTokens = 0.0;        // ConfigSet token bucket (server.config_set_*)
    std::int64_t configTokensUs = 0;  // when configTokens was last refilled
};

ConsoleServer::ConsoleServer(ServerConfig config, std::string roverName, ServerHandler& handler,
                             QObject* parent)
    : QObject(parent),
      config_(std::move(config)),
      roverName_(std::move(roverName)),
      handler_(handler),
      authLimiter_(config_.authLimit)
{
    auto gate = [this](const QHostAddress& address) { return admit(address); };
    if (config_.tls.enabled) {
        auto ssl = std::make_unique<GatedServer<QSslServer>>(gate);
        connect(ssl.get(), &QSslServer::errorOccurred, this,
                [this](QSslSocket* socket, QAbstractSocket::SocketError error) {
                    // QSslServer aborts a handshake that outlives its timeout without a
                    // specific error; the socket is already closed then.
                    const bool timedOut = error == QAbstractSocket::SocketTimeoutError ||
                                          error == QAbstractSocket::UnknownSocketError;
                    onTlsFailure(socket, timedOut ? QStringLiteral("no TLS handshake within %1 ms "
                                                                   "(server.tls.handshake_timeout_ms)")
                                                        .arg(config_.tls.handshakeTimeoutMs)
                                                  : socket->errorString());
                });
        connect(ssl.get(), &QSslServer::handshakeInterruptedOnError, this,
                [this](QSslSocket* socket, const QSslError& error) { onTlsFailure(socket, error.errorString()); });
        server_ = std::move(ssl);
    } else {
        server_ = std::make_unique<GatedServer<QTcpServer>>(gate);
    }
    // pendingConnectionAvailable: for QSslServer only after the TLS handshake.
    connect(server_.get(), &QTcpServer::pendingConnectionAvailable, this, &ConsoleServer::onNewConnection);
    connect(&housekeeping_, &QTimer::timeout, this, &ConsoleServer::checkStalledReads);
    housekeeping_.start(kHousekeepingMs);
}

ConsoleServer::~ConsoleServer()
{
    for (auto& [socket, c] : connections_) {
        socket->disconnect(this);
        socket->abort();
        socket->deleteLater();
    }
}

Status ConsoleServer::listen()
{
    QHostAddress address;
    if (config_.listenHost == "localhost") {
        address = QHostAddress::LocalHost;
    } else if (!address.setAddress(QString::fromStdString(config_.listenHost))) {
        return Status::error("server.listen: '" + config_.listenHost + "' is not an IP address");
    }
    if (config_.tls.enabled) {
        if (Status s = setUpTls(); !s) {
            return s;
        }
    } else {
        spdlog::warn("server: TLS is off (server.tls.enabled: false): the console link is plaintext, "
                     "for loopback development only");
    }
    // Pending includes connections still in the TLS handshake, so a flood of
    // half-open handshakes cannot hold more than this many sockets.
    server_->setMaxPendingConnections(config_.maxConnections);
    if (!server_->listen(address, config_.listenPort)) {
        return Status::error("cannot listen on " + config_.listenHost + ":" +
                             std::to_string(config_.listenPort) + ": " +
                             server_->errorString().toStdString());
    }
    return Status::ok();
}

Status ConsoleServer::setUpTls()
{
    const std::string dir = config_.tls.certDir.empty() ? defaultTlsStateDir() : config_.tls.certDir;
    auto id = loadOrCreateTlsIdentity(dir, "activelight-agent " + roverName_);
    if (!id) {
        return id.status();
    }
    const QSslCertificate cert(QByteArray::fromStdString(id->certificatePem), QSsl::Pem);
    const QSslKey key(QByteArray::fromStdString(id->privateKeyPem), QSsl::Ec, QSsl::Pem);
    if (cert.isNull() || key.isNull()) {
        return Status::error("server.tls.cert_dir '" + dir + "': Qt's TLS backend cannot load " + id->certPath +
                             " / " + id->keyPath);
    }
    if (!QSslSocket::supportsSsl()) {
        return Status::error("server.tls: no TLS backend (Qt's OpenSSL plugin) is available");
    }
    QSslConfiguration tls = QSslConfiguration::defaultConfiguration();
    tls.setLocalCertificate(cert);
    tls.setPrivateKey(key);
    tls.setProtocol(QSsl::TlsV1_2OrLater);
    tls.setCiphers(strongCiphers());
    tls.setPeerVerifyMode(QSslSocket::VerifyNone);  // consoles authenticate by HMAC, not certificates
    auto* ssl = static_cast<QSslServer*>(server_.get());
    ssl->setSslConfiguration(tls);
    ssl->setHandshakeTimeout(config_.tls.handshakeTimeoutMs);
    fingerprint_ = id->fingerprint;
    certificateSha256_ = QCryptographicHash::hash(QByteArray::fromStdString(id->certificateDer),
                                                  QCryptographicHash::Sha256)
                             .toStdString();
    spdlog::info("server: TLS certificate {} ({}, valid until {})", id->certPath,
                 id->generated ? "generated now" : "loaded", id->notAfter);
    spdlog::info("server: TLS certificate SHA-256 fingerprint {}", fingerprint_);
    return Status::ok();
}

void ConsoleServer::onTlsFailure(QTcpSocket* socket, const QString& what)
{
    // The socket never reached nextPendingConnection(): nobody else owns it,
    // so it is released here (deleteLater is harmless if QSslServer deletes it first).
    ++stats_.tlsHandshakeFailures;
    const QString peer = socket->peerAddress().isNull()
                             ? QStringLiteral("a console")
                             : QStringLiteral("%1:%2").arg(socket->peerAddress().toString()).arg(socket->peerPort());
    spdlog::warn("server: TLS handshake with {} failed: {}", peer.toStdString(), what.toStdString());
    socket->deleteLater();
}

std::uint16_t ConsoleServer::port() const { return server_->serverPort(); }

std::size_t ConsoleServer::blockedAddresses() const { return authLimiter_.blockedAddresses(steadyUs()); }

bool ConsoleServer::admit(const QHostAddress& address)
{
    const std::int64_t now = steadyUs();
    const std::int64_t blockedMs = authLimiter_.blockedForMs(sourceKey(address), now);
    if (blockedMs == 0) {
        return true;
    }
    ++stats_.connectionsRefused;
    ++refusalsUnlogged_;
    if (now - refusalLogUs_ >= 1'000'000) {
        spdlog::warn("server: refused {} connection(s) from blocked addresses (last {}, blocked for {} ms more "
                     "after failed logins)",
                     refusalsUnlogged_, address.toString().toStdString(), blockedMs);
        refusalLogUs_ = now;
        refusalsUnlogged_ = 0;
    }
    return false;
}

void ConsoleServer::onLoginFailed(Connection& c, const std::string& what)
{
    const std::int64_t blockMs = authLimiter_.recordFailure(c.source, steadyUs());
    if (blockMs == 0) {
        return;
    }
    ++stats_.addressBlocks;
    spdlog::warn("server: {} failed logins from {} within {} ms (last: {}): refusing its connections for {} ms "
                 "(server.auth_failures_max, server.auth_failure_window_ms, server.auth_block_ms)",
                 config_.authLimit.maxFailures, c.source, config_.authLimit.windowMs, what, blockMs);
    // Its other sessions still logging in are closed too: parallel connections
    // must not multiply the guesses.
    std::vector<Connection*> others;
    for (auto& [socket, other] : connections_) {
        if (other.get() != &c && !other->closing && !other->authenticated && other->source == c.source) {
            others.push_back(other.get());
        }
    }
    for (Connection* other : others) {
        closeConnection(*other, "its address is blocked after failed logins");
    }
}

void ConsoleServer::onNewConnection()
{
    while (QTcpSocket* socket = server_->nextPendingConnection()) {
        auto c = std::make_unique<Connection>(socket);
        c->peer = socket->peerAddress().toString().toStdString() + ":" +
                  std::to_string(socket->peerPort());
        c->source = sourceKey(socket->peerAddress());
        if (authLimiter_.blockedForMs(c->source, steadyUs()) > 0) {
            // Blocked while its TLS handshake ran: nothing is sent, not even Hello.
            ++stats_.connectionsRefused;
            spdlog::info("server: refused {}: its address is blocked after failed logins", c->peer);
            socket->abort();
            socket->deleteLater();
            continue;
        }
        socket->setReadBufferSize(kSocketReadBufferBytes);
        socket->setSocketOption(QAbstractSocket::LowDelayOption, 1);
        ++stats_.connectionsAccepted;
        Connection& ref = *c;
        connections_[socket] = std::move(c);
        connect(socket, &QTcpSocket::readyRead, this, [this, &ref] { onReadyRead(ref); });
        connect(socket, &QTcpSocket::disconnected, this, [this, socket] { onDisconnected(socket); });
        if (qobject_cast<QSslSocket*>(socket) != nullptr) {
            // After the handshake, any TLS error means a record failed its
            // integrity check (tampering or corruption on the path) or the
            // session is unusable: the session cannot be trusted any longer, so
            // it ends, and with it any control it held. A peer's orderly close
            // arrives as disconnected() and is not an error here.
            connect(socket, &QAbstractSocket::errorOccurred, this, [this, &ref](QAbstractSocket::SocketError error) {
                if (error == QAbstractSocket::RemoteHostClosedError || ref.closing) {
                    return;
                }
                ++stats_.tlsSessionErrors;
                spdlog::warn("server: TLS session with {} failed: {}", ref.peer,
                             ref.socket->errorString().toStdString());
                closeConnection(ref, "TLS session error");
            });
        }
        if (connections_.size() > static_cast<std::size_t>(config_.maxConnections)) {
            proto::Envelope env;
            env.mutable_hello_reject()->set_reason("too many connections");
            env.mutable_hello_reject()->set_supported_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
            send(ref, env);
            closeConnection(ref, "too many connections");
            continue;
        }
        ref.configTokens = config_.configSetBurst;
        ref.configTokensUs = ref.connectedUs;
        if (auto* ssl = qobject_cast<QSslSocket*>(socket)) {
            spdlog::info("server: console connected from {} ({}, {})", ref.peer,
                         ssl->sessionProtocol() == QSsl::TlsV1_3 ? "TLS 1.3" : "TLS 1.2",
                         ssl->sessionCipher().name().toStdString());
        } else {
            spdlog::info("server: console connected from {} (plaintext)", ref.peer);
        }
        ref.nonce = net::makeNonce();
        proto::Envelope env;
        proto::Hello* hello = env.mutable_hello();
        hello->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
        hello->set_peer_name("activelight-agent 0.1.0");
        hello->set_auth_required(config_.authRequired);
        hello->set_auth_nonce(ref.nonce);
        hello->set_rover_name(roverName_);
        send(ref, env);
    }
}

void ConsoleServer::onReadyRead(Connection& c)
{
    while (!c.closing && c.socket->bytesAvailable() > 0) {
        char buf[16 * 1024];
        const qint64 n = c.socket->read(buf, sizeof buf);
        if (n <= 0) {
            break;
        }
        if (Status s = c.decoder.feed(buf, static_cast<std::size_t>(n)); !s) {
            ++stats_.messagesRejected;
            closeConnection(c, "framing error: " + s.message());
            return;
        }
        while (!c.closing) {
            std::optional<std::string> payload = c.decoder.next();
            if (!payload) {
                break;
            }
            auto envelope = net::parseEnvelope(*payload);
            if (!envelope) {
                reject(c, "malformed message: " + envelope.error());
                continue;
            }
            dispatch(c, *envelope);
        }
    }
    if (!c.closing) {
        c.partialSinceUs = c.decoder.partialBytes() > 0 ? (c.partialSinceUs ? c.partialSinceUs : steadyUs()) : 0;
    }
}

void ConsoleServer::checkStalledReads()
{
    const std::int64_t now = steadyUs();
    std::vector<Connection*> stalled;
    std::vector<Connection*> loginTimedOut;
    for (auto& [socket, c] : connections_) {
        if (c->closing) {
            continue;
        }
        if (c->partialSinceUs != 0 && now - c->partialSinceUs > kPartialMessageTimeoutUs) {
            stalled.push_back(c.get());
        } else if (!c->authenticated && now - c->connectedUs > std::int64_t{config_.loginTimeoutMs} * 1000) {
            loginTimedOut.push_back(c.get());
        }
    }
    for (Connection* c : stalled) {
        closeConnection(*c, "no complete message within the timeout");
    }
    for (Connection* c : loginTimedOut) {
        if (c->closing) {
            continue;  // closed by onLoginFailed of another session from its address
        }
        ++stats_.loginTimeouts;
        reject(*c, "login timeout: not authenticated within " + std::to_string(config_.loginTimeoutMs) +
                       " ms (server.login_timeout_ms)");
        closeConnection(*c, "not authenticated within the login timeout");
        onLoginFailed(*c, "login timeout");
    }
    authLimiter_.prune(now);
}

bool ConsoleServer::allowConfigSet(Connection& c)
{
    const std::int64_t now = steadyUs();
    const double refill = static_cast<double>(now - c.configTokensUs) * 1e-6 * config_.configSetRatePerS;
    c.configTokens = std::min<double>(config_.configSetBurst, c.configTokens + refill);
    c.configTokensUs = now;
    if (c.configTokens < 1.0) {
        return false;
    }
    c.configTokens -= 1.0;
    return true;
}

void ConsoleServer::reject(Connection& c, const std::string& reason, bool log)
{
    ++stats_.messagesRejected;
    if (log) {
        spdlog::warn("server: rejected from {}: {}", c.peer, reason);
    }
    proto::Envelope env;
    env.mutable_reject()->set_reason(reason);
    env.mutable_reject()->set_rejected_total(stats_.messagesRejected);
    send(c, env);
}

void ConsoleServer::dispatch(Connection& c, const proto::Envelope& env)
{
    if (env.sequence() <= c.rxSequence && c.helloDone) {
        reject(c, "out-of-order envelope sequence " + std::to_string(env.sequence()) +
                      " (last " + std::to_string(c.rxSequence) + ")");
        return;
    }
    c.rxSequence = env.sequence();
    using M = proto::Envelope::MessageCase;
    const M kind = env.message_case();
    if (kind == M::kHello) {
        handleHello(c, env.hello());
        return;
    }
    if (!c.helloDone) {
        reject(c, "expected Hello first");
        return;
    }
    if (kind == M::kPing) {
        proto::Envelope reply;
        reply.mutable_pong()->set_console_time_us(env.ping().console_time_us());
        reply.mutable_pong()->set_agent_time_us(static_cast<std::uint64_t>(systemUs()));
        send(c, reply);
        return;
    }
    if (kind == M::kAuth) {
        handleAuth(c, env.auth());
        return;
    }
    if (!c.authenticated) {
        reject(c, "not authenticated");
        return;
    }
    const bool controls = controller_ == &c;
    switch (kind) {
        case M::kControlRequest:
            handleControl(c, env.control_request());
            return;
        case M::kDrive:
            handleDrive(c, env.drive());
            return;
        case M::kStop:
            // Any authenticated console may stop the rover; only the controller resets.
            handler_.onStop(env.stop().estop());
            return;
        case M::kConfigGet: {
            proto::Envelope reply;
            *reply.mutable_config_state() = handler_.configState();
            send(c, reply);
            return;
        }
        default:
            break;
    }
    if (kind == M::kResetEstop || kind == M::kConfigSet || kind == M::kRecordStart ||
        kind == M::kRecordStop) {
        if (!controls) {
            reject(c, "only the controlling console may send this (take control first)");
            return;
        }
        proto::Envelope reply;
        if (kind == M::kResetEstop) {
            handler_.onResetEstop();
            return;
        }
        if (kind == M::kConfigSet) {
            if (!allowConfigSet(c)) {
                ++stats_.configSetsRateLimited;
                reject(c, "ConfigSet rate limit: at most " + std::to_string(config_.configSetBurst) +
                              " at once and " + fmtRate(config_.configSetRatePerS) +
                              " per second per connection (server.config_set_rate_per_s, "
                              "server.config_set_burst); request " +
                              std::to_string(env.config_set().request_id()) + " ignored");
                return;
            }
            *reply.mutable_config_result() = handler_.applyConfig(env.config_set());
        } else if (kind == M::kRecordStart) {
            *reply.mutable_record_state() = handler_.startRecording(env.record_start().name());
        } else {
            *reply.mutable_record_state() = handler_.stopRecording();
        }
        send(c, reply);
        return;
    }
    reject(c, "message type " + std::to_string(static_cast<int>(kind)) +
                  " is not accepted from a console");
}

void ConsoleServer::handleHello(Connection& c, const proto::Hello& hello)
{
    if (c.helloDone) {
        reject(c, "duplicate Hello");
        return;
    }
    if (hello.protocol_version() != proto::PROTOCOL_VERSION_CURRENT) {
        ++stats_.messagesRejected;
        proto::Envelope env;
        env.mutable_hello_reject()->set_reason("unsupported protocol version " +
                                               std::to_string(hello.protocol_version()));
        env.mutable_hello_reject()->set_supported_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
        send(c, env);
        closeConnection(c, "protocol version mismatch");
        return;
    }
    c.helloDone = true;
    c.peer = hello.peer_name().substr(0, 64) + "@" + c.peer;
    if (!config_.authRequired) {
        c.authenticated = true;
        c.operatorName = hello.peer_name().empty() ? "operator" : hello.peer_name().substr(0, 64);
        sendControlStates();
    }
}

void ConsoleServer::handleAuth(Connection& c, const proto::Auth& auth)
{
    proto::Envelope reply;
    proto::AuthResult* result = reply.mutable_auth_result();
    if (c.authenticated) {
        result->set_ok(true);
        result->set_operator_name(c.operatorName);
        send(c, reply);
        return;
    }
    const auto op = std::find_if(config_.operators.begin(), config_.operators.end(),
                                 [&](const OperatorKey& k) { return k.name == auth.operator_name(); });
    // Same answer for unknown operator and wrong key: do not reveal which names exist.
    const bool ok = op != config_.operators.end() &&
                    net::verifyHmacResponse(op->key, authChallenge(c.nonce, certificateSha256_),
                                            auth.hmac_sha256());
    if (!ok) {
        ++stats_.messagesRejected;
        ++stats_.authFailures;
        result->set_ok(false);
        result->set_reason("authentication failed");
        send(c, reply);
        closeConnection(c, "authentication failed for operator '" + auth.operator_name().substr(0, 64) + "'");
        onLoginFailed(c, "authentication failed");
        return;
    }
    authLimiter_.recordSuccess(c.source);
    c.authenticated = true;
    c.operatorName = auth.operator_name();
    result->set_ok(true);
    result->set_operator_name(c.operatorName);
    send(c, reply);
    spdlog::info("server: operator '{}' authenticated from {}", c.operatorName, c.peer);
    sendControlStates();
}

void ConsoleServer::handleControl(Connection& c, const proto::ControlRequest& request)
{
    if (request.take()) {
        if (controller_ == nullptr || controller_ == &c || request.force()) {
            if (controller_ != nullptr && controller_ != &c) {
                spdlog::warn("server: '{}' took control from '{}'", c.operatorName, controller_->operatorName);
            }
            setController(&c);
        }
    } else if (controller_ == &c) {
        setController(nullptr);
    }
    sendControlStates();
}

void ConsoleServer::handleDrive(Connection& c, const proto::Drive& drive)
{
    if (controller_ != &c) {
        reject(c, "drive refused: this console does not hold control");
        return;
    }
    if (drive.sequence() <= c.driveSequence) {
        reject(c, "drive refused: sequence " + std::to_string(drive.sequence()) + " not after " +
                      std::to_string(c.driveSequence));
        return;
    }
    c.driveSequence = drive.sequence();
    // Freshness on the agent's clock: a Drive held back by the network (or
    // replayed later) must not count as the operator's current command; the
    // deadman alone only sees the gaps between arrivals, not their age.
    const std::int64_t maxAgeUs = std::int64_t{config_.driveMaxAgeMs} * 1000;
    const std::int64_t ageUs = systemUs() - static_cast<std::int64_t>(drive.sent_time_us());
    if (drive.sent_time_us() == 0 || ageUs > maxAgeUs || ageUs < -maxAgeUs) {
        ++stats_.drivesStale;
        const std::string why =
            drive.sent_time_us() == 0
                ? "drive refused: no sent_time_us (the console sends it once its clock offset is known)"
                : "drive refused: sent " + std::to_string(ageUs / 1000) + " ms " + (ageUs < 0 ? "ahead" : "ago") +
                      ", more than server.drive_max_age_ms " + std::to_string(config_.driveMaxAgeMs) +
                      " (network delay, or a clock offset estimate that is off)";
        const std::int64_t now = steadyUs();
        const bool log = now - staleLogUs_ >= 1'000'000;
        if (log) {
            staleLogUs_ = now;
            spdlog::warn("server: rejected from {}: {} ({} stale so far)", c.peer, why, stats_.drivesStale);
        }
        reject(c, why, false);
        return;
    }
    handler_.onDrive(drive);
}

void ConsoleServer::setController(Connection* c)
{
    if (controller_ == c) {
        return;
    }
    controller_ = c;
    if (c != nullptr) {
        c->driveSequence = 0;
    }
    handler_.onControllerChanged(c != nullptr, c != nullptr ? c->operatorName : std::string());
}

void ConsoleServer::sendControlStates()
{
    std::uint32_t total = 0;
    for (const auto& [socket, c] : connections_) {
        total += c->closing ? 0 : 1;
    }
    for (auto& [socket, c] : connections_) {
        if (!c->authenticated || c->closing) {
            continue;
        }
        proto::Envelope env;
        proto::ControlState* state = env.mutable_control_state();
        state->set_you_control(controller_ == c.get());
        state->set_controller(controller_ != nullptr ? controller_->operatorName : "");
        state->set_watchers(total);
        send(*c, env);
    }
}

void ConsoleServer::send(Connection& c, proto::Envelope& envelope)
{
    if (c.closing) {
        return;
    }
    envelope.set_sequence(++c.txSequence);
    std::string out;
    if (Status s = net::appendEnvelope(out, envelope, net::kAgentToConsoleMaxPayload); !s) {
        spdlog::error("server: cannot send to {}: {}", c.peer, s.message());
        return;
    }
    if (c.socket->bytesToWrite() > 4 * config_.sendBufferCapBytes) {
        closeConnection(c, "console does not read (send buffer full)");
        return;
    }
    c.socket->write(out.data(), static_cast<qint64>(out.size()));
}

void ConsoleServer::broadcastBundle(proto::FrameBundle bundle)
{
    const std::uint64_t captureUs = bundle.capture_time_us();
    proto::Envelope env;
    for (auto& [socket, c] : connections_) {
        if (!c->authenticated || c->closing) {
            continue;
        }
        if (socket->bytesToWrite() > config_.sendBufferCapBytes) {
            ++c->framesSkipped;
            ++stats_.bundlesSkipped;
            continue;
        }
        bundle.set_frames_skipped(c->framesSkipped);
        bundle.set_sent_time_us(static_cast<std::uint64_t>(systemUs()));
        env.mutable_frame_bundle()->Swap(&bundle);
        send(*c, env);
        env.mutable_frame_bundle()->Swap(&bundle);
        c->framesSkipped = 0;
        ++stats_.bundlesSent;
        socket->flush();
        if (sendLatencyMs_.size() < 1000) {
            sendLatencyMs_.push_back(static_cast<double>(systemUs() - static_cast<std::int64_t>(captureUs)) / 1000.0);
        }
    }
}

proto::ServerCounters ConsoleServer::counters() const
{
    proto::ServerCounters out;
    std::uint32_t open = 0;
    for (const auto& [socket, c] : connections_) {
        open += c->closing ? 0 : 1;
    }
    out.set_connections_open(open);
    out.set_connections_accepted(stats_.connectionsAccepted);
    out.set_connections_refused(stats_.connectionsRefused);
    out.set_addresses_blocked(static_cast<std::uint32_t>(blockedAddresses()));
    out.set_address_blocks(stats_.addressBlocks);
    out.set_auth_failures(stats_.authFailures);
    out.set_login_timeouts(stats_.loginTimeouts);
    out.set_messages_rejected(stats_.messagesRejected);
    out.set_config_sets_rate_limited(stats_.configSetsRateLimited);
    out.set_tls_handshake_failures(stats_.tlsHandshakeFailures);
    out.set_tls_session_errors(stats_.tlsSessionErrors);
    out.set_bundles_sent(stats_.bundlesSent);
    out.set_bundles_skipped(stats_.bundlesSkipped);
    out.set_drives_stale(stats_.drivesStale);
    return out;
}

double ConsoleServer::takeSendLatencyMedianMs()
{
    if (sendLatencyMs_.empty()) {
        return 0.0;
    }
    auto mid = sendLatencyMs_.begin() + static_cast<std::ptrdiff_t>(sendLatencyMs_.size() / 2);
    std::nth_element(sendLatencyMs_.begin(), mid, sendLatencyMs_.end());
    const double median = *mid;
    sendLatencyMs_.clear();
    return median;
}

void ConsoleServer::broadcastStatus(const proto::Status& status)
{
    for (auto& [socket, c] : connections_) {
        if (c->authenticated && !c->closing) {
            proto::Envelope env;
            *env.mutable_status() = status;
            env.mutable_status()->set_messages_rejected(stats_.messagesRejected);
            *env.mutable_status()->mutable_server() = counters();
            send(*c, env);
        }
    }
}

void ConsoleServer::broadcastTelemetry(const proto::RoverTelemetry& telemetry)
{
    for (auto& [socket, c] : connections_) {
        if (c->authenticated && !c->closing) {
            proto::Envelope env;
            *env.mutable_telemetry() = telemetry;
            send(*c, env);
        }
    }
}

void ConsoleServer::broadcastConfigState(const proto::ConfigState& state)
{
    for (auto& [socket, c] : connections_) {
        if (c->authenticated && !c->closing) {
            proto::Envelope env;
            *env.mutable_config_state() = state;
            send(*c, env);
        }
    }
}

void ConsoleServer::broadcastRecordState(const proto::RecordState& state)
{
    for (auto& [socket, c] : connections_) {
        if (c->authenticated && !c->closing) {
            proto::Envelope env;
            *env.mutable_record_state() = state;
            send(*c, env);
        }
    }
}

void ConsoleServer::closeConnection(Connection& c, const std::string& why)
{
    if (c.closing) {
        return;
    }
    spdlog::info("server: closing {}: {}", c.peer, why);
    c.closing = true;
    QTcpSocket* socket = c.socket;
    socket->disconnect(this);
    if (controller_ == &c) {
        setController(nullptr);
    }
    // Let queued replies (HelloReject, AuthResult, Reject) go out, then drop the socket.
    socket->flush();
    socket->disconnectFromHost();
    QMetaObject::invokeMethod(this, [this, socket] { onDisconnected(socket); }, Qt::QueuedConnection);
}

void ConsoleServer::onDisconnected(QTcpSocket* socket)
{
    auto it = connections_.find(socket);
    if (it == connections_.end()) {
        return;
    }
    const bool wasController = controller_ == it->second.get();
    if (!it->second->closing) {
        spdlog::info("server: console {} disconnected", it->second->peer);
    }
    socket->disconnect(this);
    connections_.erase(it);
    socket->deleteLater();
    if (wasController) {
        controller_ = nullptr;
        handler_.onControllerChanged(false, {});
    }
    sendControlStates();
}

}  // namespace activelight::agent
