// AgentConnection: asynchronous TLS session to activelight-agent, with pinning.
#include "activelight/console/agent_connection.h"

#include "activelight.pb.h"
#include "activelight/net/auth.h"
#include "activelight/net/framing.h"

#include <QCryptographicHash>
#include <QDateTime>
#include <QHostAddress>
#include <QSslConfiguration>
#include <QSslSocket>

#include <algorithm>

namespace activelight::console {
namespace {

constexpr int kHandshakeTimeoutMs = 5000;
constexpr int kPingIntervalMs = 2000;
constexpr qint64 kReadChunkBytes = 256 * 1024;
// Console -> agent messages are tiny; a backlog this large means the agent
// stopped reading and every command in it would arrive stale.
constexpr qint64 kMaxWriteBacklogBytes = 1024 * 1024;

std::uint64_t nowUs()
{
    return static_cast<std::uint64_t>(QDateTime::currentMSecsSinceEpoch()) * 1000u;
}

}  // namespace

QString connectionStateName(ConnectionState state)
{
    switch (state) {
    case ConnectionState::Idle: return QStringLiteral("Not connected");
    case ConnectionState::Connecting: return QStringLiteral("Connecting");
    case ConnectionState::Handshaking: return QStringLiteral("Handshaking");
    case ConnectionState::Connected: return QStringLiteral("Connected");
    case ConnectionState::Reconnecting: return QStringLiteral("Reconnecting");
    case ConnectionState::Failed: return QStringLiteral("Failed");
    }
    return QStringLiteral("Unknown");
}

AgentConnection::AgentConnection(QObject* parent) : QObject(parent)
{
    reconnectTimer_.setSingleShot(true);
    connect(&reconnectTimer_, &QTimer::timeout, this, &AgentConnection::openSocket);
    handshakeTimer_.setSingleShot(true);
    connect(&handshakeTimer_, &QTimer::timeout, this, [this] {
        endSession(QStringLiteral("no answer from %1:%2 within %3 s")
                       .arg(settings_.host)
                       .arg(settings_.port)
                       .arg(kHandshakeTimeoutMs / 1000),
                   true);
    });
    pingTimer_.setInterval(kPingIntervalMs);
    connect(&pingTimer_, &QTimer::timeout, this, &AgentConnection::sendPing);
}

AgentConnection::~AgentConnection() = default;

void AgentConnection::setReconnectDelays(int firstMs, int maxMs)
{
    firstDelayMs_ = std::max(1, firstMs);
    maxDelayMs_ = std::max(firstDelayMs_, maxMs);
}

void AgentConnection::connectToAgent(const ConnectionSettings& settings)
{
    disconnectFromAgent();
    settings_ = settings;
    certificateMismatch_ = false;
    const QHostAddress address(settings.host);
    if (settings.insecurePlaintext && settings.host != QLatin1String("localhost") && !address.isLoopback()) {
        // Same rule as the agent's server.tls.enabled: plaintext never leaves the machine.
        lastError_ = QStringLiteral("--insecure-plaintext is only allowed for an agent on this machine "
                                    "(127.0.0.1, ::1, localhost), not %1")
                         .arg(settings.host);
        setState(ConnectionState::Failed);
        emit errorOccurred(lastError_);
        return;
    }
    wanted_ = true;
    attempt_ = 0;
    lostTimer_.invalidate();
    setState(ConnectionState::Connecting);
    openSocket();
}

void AgentConnection::disconnectFromAgent()
{
    wanted_ = false;
    pendingFingerprint_.clear();  // an open first-use question no longer applies
    pendingEndpoint_.clear();
    pendingDigest_.clear();
    reconnectTimer_.stop();
    if (socket_ != nullptr) {
        endSession(QString(), false);
    }
    lostTimer_.invalidate();
    setState(ConnectionState::Idle);
}

qint64 AgentConnection::lostForMs() const
{
    if (state_ == ConnectionState::Connected || !lostTimer_.isValid()) {
        return -1;
    }
    return lostTimer_.elapsed();
}

void AgentConnection::setState(ConnectionState state)
{
    if (state_ == state) {
        return;
    }
    state_ = state;
    emit stateChanged(state);
}

void AgentConnection::openSocket()
{
    if (!wanted_) {
        return;
    }
    ++attempt_;
    socket_ = new QSslSocket(this);
    socket_->setSocketOption(QAbstractSocket::LowDelayOption, 1);
    agentFingerprint_.clear();
    certificateSha256_.clear();
    decoder_ = std::make_unique<net::FrameDecoder>(net::kAgentToConsoleMaxPayload);
    sendSequence_ = 0;
    driveSequence_ = 0;
    wasReady_ = false;
    authPending_ = false;
    connect(socket_, &QSslSocket::readyRead, this, &AgentConnection::onReadyRead);
    connect(socket_, &QSslSocket::disconnected, this, &AgentConnection::onSocketClosed);
    connect(socket_, &QSslSocket::errorOccurred, this, [this](QAbstractSocket::SocketError error) {
        if (socket_ == nullptr) {
            return;
        }
        const bool tlsFailure = error == QAbstractSocket::SslHandshakeFailedError ||
                                error == QAbstractSocket::SslInternalError ||
                                error == QAbstractSocket::SslInvalidUserDataError;
        endSession(tlsFailure ? QStringLiteral("TLS handshake with %1:%2 failed (%3); is the agent "
                                               "running with --insecure-plaintext?")
                                    .arg(settings_.host)
                                    .arg(settings_.port)
                                    .arg(socket_->errorString())
                              : socket_->errorString(),
                   true);
    });
    handshakeTimer_.start(kHandshakeTimeoutMs);
    if (settings_.insecurePlaintext) {
        connect(socket_, &QSslSocket::connected, this, &AgentConnection::onConnected);
        socket_->connectToHost(settings_.host, settings_.port);
        return;
    }
    QSslConfiguration tls = socket_->sslConfiguration();
    tls.setProtocol(QSsl::TlsV1_2OrLater);
    // The agent's certificate is self-signed: no CA vouches for it. The pinned
    // fingerprint, compared in onEncrypted() before any byte is sent, is what
    // authenticates the agent, so chain and host-name checks are not made.
    tls.setPeerVerifyMode(QSslSocket::QueryPeer);
    socket_->setSslConfiguration(tls);
    connect(socket_, &QSslSocket::sslErrors, this, [this](const QList<QSslError>&) {
        if (socket_ != nullptr) {
            socket_->ignoreSslErrors();
        }
    });
    connect(socket_, &QSslSocket::encrypted, this, &AgentConnection::onEncrypted);
    socket_->connectToHostEncrypted(settings_.host, settings_.port);
}

void AgentConnection::onEncrypted()
{
    const QByteArray der = socket_->peerCertificate().toDer();
    if (der.isEmpty()) {
        wanted_ = false;
        endSession(QStringLiteral("the agent at %1:%2 presented no certificate").arg(settings_.host).arg(settings_.port),
                   false);
        return;
    }
    const QByteArray digest = QCryptographicHash::hash(der, QCryptographicHash::Sha256);
    const QString seen = formatFingerprint(digest);
    const QString endpoint = KnownAgents::endpoint(settings_.host, settings_.port);
    const QString pinned = known_.fingerprint(settings_.host, settings_.port);
    const bool fromOption = !settings_.expectedFingerprint.isEmpty();
    const QString expected = fromOption ? settings_.expectedFingerprint : pinned;
    if (!expected.isEmpty() && expected != seen) {
        certificateMismatch_ = true;
        wanted_ = false;
        endSession(fromOption
                       ? QStringLiteral("SECURITY: the agent at %1 presented certificate SHA-256 %2, not the "
                                        "expected %3 (--agent-fingerprint). Not connecting.")
                             .arg(endpoint, seen, expected)
                       : QStringLiteral("SECURITY: the agent at %1 presented certificate SHA-256 %2, but %3 was "
                                        "pinned on first use. Someone may be intercepting the link, or the agent's "
                                        "certificate was replaced. Not connecting. If it was replaced on purpose, "
                                        "check the new fingerprint on the rover (activelight-agent "
                                        "--print-fingerprint) and run activelight-console --forget-agent %1, or "
                                        "connect once with --agent-fingerprint NEW.")
                             .arg(endpoint, seen, expected),
                   false);
        return;
    }
    if (fromOption && pinned != seen) {
        // A replacement the operator confirmed with --agent-fingerprint.
        known_.pin(settings_.host, settings_.port, seen);
    }
    if (expected.isEmpty()) {
        // First use: neither a pin nor an expected fingerprint.
        switch (settings_.firstUse) {
        case ConnectionSettings::FirstUse::Accept:
            known_.pin(settings_.host, settings_.port, seen);
            emit agentCertificatePinned(endpoint, seen);
            break;
        case ConnectionSettings::FirstUse::Refuse:
            wanted_ = false;
            endSession(QStringLiteral("the agent at %1 is not known: its certificate SHA-256 %2 is not pinned. "
                                      "Compare it with activelight-agent --print-fingerprint on the rover and "
                                      "connect with --agent-fingerprint %2. Not connecting.")
                           .arg(endpoint, seen),
                       false);
            return;
        case ConnectionSettings::FirstUse::Ask: {
            // Hold the verified-but-untrusted session: nothing is read or
            // sent until the operator answers (the agent may give up waiting;
            // the answer then applies to the next attempt).
            handshakeTimer_.stop();
            const bool alreadyAsked = pendingFingerprint_ == seen && pendingEndpoint_ == endpoint;
            pendingFingerprint_ = seen;
            pendingEndpoint_ = endpoint;
            pendingDigest_ = digest;
            if (!alreadyAsked) {
                emit certificateConfirmationRequired(endpoint, seen);
            }
            return;
        }
        }
    }
    trustVerified(digest);
}

void AgentConnection::trustVerified(const QByteArray& digest)
{
    agentFingerprint_ = formatFingerprint(digest);
    certificateSha256_ = digest;
    onConnected();
    if (socket_ != nullptr && socket_->bytesAvailable() > 0) {
        onReadyRead();  // records that arrived with the end of the handshake
    }
}

void AgentConnection::confirmCertificate(bool trusted)
{
    if (pendingFingerprint_.isEmpty()) {
        return;
    }
    const QString fingerprint = pendingFingerprint_;
    const QString endpoint = pendingEndpoint_;
    const QByteArray digest = pendingDigest_;
    pendingFingerprint_.clear();
    pendingEndpoint_.clear();
    pendingDigest_.clear();
    if (endpoint != KnownAgents::endpoint(settings_.host, settings_.port)) {
        return;  // the console was pointed elsewhere meanwhile
    }
    if (!trusted) {
        wanted_ = false;
        endSession(QStringLiteral("the operator did not trust the certificate of the agent at %1 (SHA-256 %2). "
                                  "Not connecting.")
                       .arg(endpoint, fingerprint),
                   false);
        return;
    }
    known_.pin(settings_.host, settings_.port, fingerprint);
    emit agentCertificatePinned(endpoint, fingerprint);
    const bool held = socket_ != nullptr && socket_->isEncrypted() && certificateSha256_.isEmpty() &&
                      formatFingerprint(QCryptographicHash::hash(socket_->peerCertificate().toDer(),
                                                                 QCryptographicHash::Sha256)) == fingerprint;
    if (held) {
        handshakeTimer_.start(kHandshakeTimeoutMs);
        trustVerified(digest);
    } else if (wanted_ && socket_ == nullptr && !reconnectTimer_.isActive()) {
        scheduleReconnect();
    }
}

void AgentConnection::onConnected()
{
    if (state_ != ConnectionState::Reconnecting) {
        setState(ConnectionState::Handshaking);
    }
    proto::Envelope envelope;
    auto* hello = envelope.mutable_hello();
    hello->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
    hello->set_peer_name("activelight-console " ACTIVELIGHT_CONSOLE_VERSION);
    send(envelope, false);
}

void AgentConnection::onReadyRead()
{
    // Nothing is read from an agent whose certificate is not yet checked.
    if (socket_ == nullptr || (!settings_.insecurePlaintext && certificateSha256_.isEmpty())) {
        return;
    }
    // The socket may be replaced while dispatching (endSession), so hold it.
    QSslSocket* socket = socket_;
    while (socket != nullptr && socket == socket_ && socket->bytesAvailable() > 0) {
        const QByteArray chunk = socket->read(kReadChunkBytes);
        if (Status fed = decoder_->feed(chunk.constData(), static_cast<std::size_t>(chunk.size())); !fed) {
            endSession(QStringLiteral("protocol error from agent: %1").arg(QString::fromStdString(fed.message())), true);
            return;
        }
        while (socket == socket_) {
            std::optional<std::string> payload = decoder_->next();
            if (!payload) {
                break;
            }
            Expected<proto::Envelope> envelope = net::parseEnvelope(*payload);
            if (!envelope) {
                endSession(QStringLiteral("malformed message from agent: %1")
                               .arg(QString::fromStdString(envelope.error())),
                           true);
                return;
            }
            dispatch(envelope.value());
        }
    }
}

void AgentConnection::handleHello(const proto::Hello& hello)
{
    agentName_ = QString::fromStdString(hello.peer_name());
    roverName_ = QString::fromStdString(hello.rover_name());
    if (hello.protocol_version() != proto::PROTOCOL_VERSION_CURRENT) {
        lastError_ = QStringLiteral("agent speaks protocol version %1, this console %2")
                         .arg(hello.protocol_version())
                         .arg(int(proto::PROTOCOL_VERSION_CURRENT));
        wanted_ = false;
        endSession(lastError_, false);
        return;
    }
    if (!hello.auth_required()) {
        becomeReady();
        return;
    }
    if (settings_.key.isEmpty()) {
        wanted_ = false;
        endSession(QStringLiteral("the agent requires an operator key; none was given"), false);
        return;
    }
    proto::Envelope envelope;
    auto* auth = envelope.mutable_auth();
    auth->set_operator_name(settings_.operatorName.toStdString());
    // On TLS the answer covers the certificate this console verified as well
    // (the agent's authChallenge): a relay holding another certificate cannot
    // pass it on to the real agent.
    auth->set_hmac_sha256(net::hmacSha256(std::string_view(settings_.key.constData(), settings_.key.size()),
                                          hello.auth_nonce() + certificateSha256_.toStdString()));
    authPending_ = true;
    send(envelope, false);
}

void AgentConnection::becomeReady()
{
    handshakeTimer_.stop();
    authPending_ = false;
    wasReady_ = true;
    attempt_ = 0;
    lostTimer_.invalidate();
    setState(ConnectionState::Connected);
    sendPing();
    pingTimer_.start();
    emit sessionReady();
}

void AgentConnection::onSocketClosed()
{
    if (socket_ != nullptr) {
        endSession(QStringLiteral("the agent closed the connection"), true);
    }
}

void AgentConnection::endSession(const QString& reason, bool retry)
{
    handshakeTimer_.stop();
    pingTimer_.stop();
    if (socket_ != nullptr) {
        QSslSocket* old = socket_;
        socket_ = nullptr;
        old->disconnect(this);
        old->abort();
        old->deleteLater();
    }
    decoder_.reset();
    clock_.reset();
    const bool lost = wasReady_;
    wasReady_ = false;
    if (!reason.isEmpty()) {
        lastError_ = reason;
        emit errorOccurred(reason);
    }
    if (lost) {
        lostTimer_.start();
        emit sessionLost();
    }
    if (retry && wanted_) {
        if (!lostTimer_.isValid()) {
            lostTimer_.start();
        }
        setState(ConnectionState::Reconnecting);
        scheduleReconnect();
    } else if (!reason.isEmpty()) {
        setState(ConnectionState::Failed);
    }
}

void AgentConnection::scheduleReconnect()
{
    const int shift = std::min(attempt_, 10);
    const int delay = std::min(maxDelayMs_, firstDelayMs_ * (1 << std::max(0, shift - 1)));
    reconnectTimer_.start(delay);
}

bool AgentConnection::send(proto::Envelope& envelope, bool requireReady)
{
    if (socket_ == nullptr || (requireReady && state_ != ConnectionState::Connected)) {
        return false;
    }
    envelope.set_sequence(++sendSequence_);
    std::string frame;
    if (Status appended = net::appendEnvelope(frame, envelope, net::kConsoleToAgentMaxPayload); !appended) {
        emit errorOccurred(QStringLiteral("message not sent: %1").arg(QString::fromStdString(appended.message())));
        return false;
    }
    if (socket_->bytesToWrite() > kMaxWriteBacklogBytes) {
        endSession(QStringLiteral("the agent stopped reading commands"), true);
        return false;
    }
    socket_->write(frame.data(), static_cast<qint64>(frame.size()));
    return true;
}

void AgentConnection::sendPing()
{
    proto::Envelope envelope;
    envelope.mutable_ping()->set_console_time_us(nowUs());
    send(envelope);
}

void AgentConnection::dispatch(proto::Envelope& envelope)
{
    using E = proto::Envelope;
    const bool ready = state_ == ConnectionState::Connected;
    switch (envelope.message_case()) {
    case E::kHello:
        handleHello(envelope.hello());
        return;
    case E::kHelloReject:
        wanted_ = false;
        endSession(QStringLiteral("agent refused this console: %1")
                       .arg(QString::fromStdString(envelope.hello_reject().reason())),
                   false);
        return;
    case E::kAuthResult:
        if (envelope.auth_result().ok()) {
            becomeReady();
        } else {
            wanted_ = false;
            const QString reason = QString::fromStdString(envelope.auth_result().reason());
            endSession(QStringLiteral("the agent refused operator '%1' (%2)")
                           .arg(settings_.operatorName, reason.isEmpty() ? QStringLiteral("authentication failed") : reason),
                       false);
        }
        return;
    case E::kPing: {
        proto::Envelope pong;
        pong.mutable_pong()->set_console_time_us(envelope.ping().console_time_us());
        pong.mutable_pong()->set_agent_time_us(nowUs());
        send(pong, false);
        return;
    }
    case E::kPong:
        clock_.addSample(envelope.pong().console_time_us(), envelope.pong().agent_time_us(), nowUs());
        emit clockOffsetChanged();
        return;
    case E::kReject:
        emit rejectReceived(QString::fromStdString(envelope.reject().reason()));
        return;
    default:
        break;
    }
    if (!ready) {
        return;  // session messages before the handshake completed are ignored
    }
    switch (envelope.message_case()) {
    case E::kControlState: emit controlStateReceived(envelope.control_state()); break;
    case E::kStatus: emit statusReceived(envelope.status()); break;
    case E::kFrameBundle:
        emit frameBundleReceived(
            std::make_shared<const proto::FrameBundle>(std::move(*envelope.mutable_frame_bundle())));
        break;
    case E::kTelemetry: emit telemetryReceived(envelope.telemetry()); break;
    case E::kConfigState: emit configStateReceived(envelope.config_state()); break;
    case E::kConfigResult: emit configResultReceived(envelope.config_result()); break;
    case E::kRecordState: emit recordStateReceived(envelope.record_state()); break;
    default: break;  // console -> agent messages echoed back are meaningless here
    }
}

bool AgentConnection::sendDrive(double speedMps, double steeringRad, bool deadmanHeld)
{
    // The agent judges a Drive's age on its own clock: without an offset
    // estimate (before the first Pong) the send time is unknown, so nothing is
    // sent (the agent would refuse it; its deadman keeps the rover stopped).
    if (!clock_.hasEstimate()) {
        return false;
    }
    proto::Envelope envelope;
    auto* drive = envelope.mutable_drive();
    drive->set_speed_mps(speedMps);
    drive->set_steering_rad(steeringRad);
    drive->set_sequence(driveSequence_ + 1);
    drive->set_deadman_held(deadmanHeld);
    drive->set_sent_time_us(static_cast<std::uint64_t>(clock_.toAgentClock(static_cast<std::int64_t>(nowUs()))));
    if (!send(envelope)) {
        return false;
    }
    ++driveSequence_;
    return true;
}

bool AgentConnection::sendStop(bool estop)
{
    proto::Envelope envelope;
    envelope.mutable_stop()->set_estop(estop);
    return send(envelope);
}

bool AgentConnection::sendResetEstop()
{
    proto::Envelope envelope;
    envelope.mutable_reset_estop();
    return send(envelope);
}

bool AgentConnection::requestControl(bool take, bool force)
{
    proto::Envelope envelope;
    envelope.mutable_control_request()->set_take(take);
    envelope.mutable_control_request()->set_force(force);
    return send(envelope);
}

bool AgentConnection::requestConfig()
{
    proto::Envelope envelope;
    envelope.mutable_config_get();
    return send(envelope);
}

std::uint64_t AgentConnection::sendConfig(const std::vector<proto::ParamValue>& values)
{
    proto::Envelope envelope;
    auto* set = envelope.mutable_config_set();
    set->set_request_id(configRequestId_ + 1);
    for (const auto& value : values) {
        *set->add_values() = value;
    }
    if (!send(envelope)) {
        return 0;
    }
    return ++configRequestId_;
}

bool AgentConnection::startRecording(const QString& clipName)
{
    proto::Envelope envelope;
    envelope.mutable_record_start()->set_name(clipName.toStdString());
    return send(envelope);
}

bool AgentConnection::stopRecording()
{
    proto::Envelope envelope;
    envelope.mutable_record_stop();
    return send(envelope);
}

}  // namespace activelight::console
