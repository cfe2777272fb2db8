// Tests of ConsoleServer on real loopback sockets: TLS sessions with the
// certificate-bound HMAC, gating before authentication, plaintext peers on a
// TLS port, login and handshake timeouts, the connection cap and the
// ConfigSet rate limit.
#include "activelight/agent/console_server.h"

#include "activelight/agent/tls_identity.h"
#include "activelight/net/auth.h"
#include "activelight/net/framing.h"

#include <QCoreApplication>
#include <QCryptographicHash>
#include <QHostAddress>
#include <QSslConfiguration>
#include <QSslSocket>
#include <QTcpSocket>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <thread>

namespace activelight::agent {
namespace {

using M = proto::Envelope::MessageCase;
const std::string kKey("\x00\x11\x22\x33\x44\x55\x66\x77\x88\x99\xaa\xbb\xcc\xdd\xee\xff", 16);

QCoreApplication& app()
{
    // One application object for the whole test program (Qt allows one).
    static int argc = 1;
    static char name[] = "agent_tests";
    static char* argv[] = {name, nullptr};
    static auto* instance = new QCoreApplication(argc, argv);
    return *instance;
}

bool spinUntil(const std::function<bool()>& pred, int timeoutMs = 5000)
{
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeoutMs);
    while (std::chrono::steady_clock::now() < until) {
        QCoreApplication::processEvents(QEventLoop::AllEvents, 10);
        if (pred()) {
            return true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return pred();
}

class RecordingHandler final : public ServerHandler {
public:
    void onControllerChanged(bool present, const std::string&) override { controller = present; }
    void onDrive(const proto::Drive& drive) override { drives.push_back(drive); }
    void onStop(bool) override { ++stops; }
    void onResetEstop() override {}
    proto::ConfigState configState() override { return {}; }
    proto::ConfigResult applyConfig(const proto::ConfigSet& request) override
    {
        ++configsApplied;
        proto::ConfigResult r;
        r.set_request_id(request.request_id());
        r.set_ok(true);
        return r;
    }
    proto::RecordState startRecording(const std::string&) override { return {}; }
    proto::RecordState stopRecording() override { return {}; }

    bool controller = false;
    std::vector<proto::Drive> drives;
    int stops = 0;
    int configsApplied = 0;
};

// A console over QSslSocket (or QTcpSocket for plaintext) with the real framing.
class Peer {
public:
    // Not copyable or movable: the socket's signal handler refers to this Peer.
    Peer(const Peer&) = delete;
    Peer& operator=(const Peer&) = delete;
    explicit Peer(bool tls) : tls_(tls)
    {
        if (tls) {
            auto* ssl = new QSslSocket;
            QSslConfiguration c = ssl->sslConfiguration();
            c.setPeerVerifyMode(QSslSocket::VerifyNone);
            c.setProtocol(QSsl::TlsV1_2OrLater);
            ssl->setSslConfiguration(c);
            // A server that rejects at once (connection cap) closes right after the
            // handshake, and a closed QSslSocket no longer reports isEncrypted():
            // remember that the handshake completed.
            QObject::connect(ssl, &QSslSocket::encrypted, [this] { handshakeDone_ = true; });
            socket_.reset(ssl);
        } else {
            socket_ = std::make_unique<QTcpSocket>();
        }
    }
    // Source address of the next connect (any 127.0.0.0/8 address works on loopback).
    void setSource(const QString& address) { source_ = address; }
    // Connects from a loopback source address other than 127.0.0.1.
    bool connectFrom(const QString& address, quint16 port)
    {
        setSource(address);
        return connect(port);
    }
    bool connect(quint16 port)
    {
        if (!source_.isEmpty() && !socket_->bind(QHostAddress(source_))) {
            return false;
        }
        if (auto* ssl = qobject_cast<QSslSocket*>(socket_.get())) {
            ssl->connectToHostEncrypted(QStringLiteral("127.0.0.1"), port);
            // Also ends when the server closes the connection without a handshake.
            spinUntil([this, ssl] {
                return handshakeDone_ || ssl->isEncrypted() || ssl->state() == QAbstractSocket::UnconnectedState;
            });
            return handshakeDone_ || ssl->isEncrypted();
        }
        socket_->connectToHost(QStringLiteral("127.0.0.1"), port);
        return spinUntil([this] { return socket_->state() == QAbstractSocket::ConnectedState; });
    }
    // SHA-256 of the agent certificate as this peer received it (raw bytes).
    std::string certificateSha256() const
    {
        auto* ssl = qobject_cast<QSslSocket*>(socket_.get());
        return ssl ? QCryptographicHash::hash(ssl->peerCertificate().toDer(), QCryptographicHash::Sha256).toStdString()
                   : std::string();
    }
    std::string fingerprint() const
    {
        auto* ssl = qobject_cast<QSslSocket*>(socket_.get());
        return ssl ? sha256Fingerprint(ssl->peerCertificate().toDer().toStdString()) : std::string();
    }
    QSsl::SslProtocol protocol() const
    {
        auto* ssl = qobject_cast<QSslSocket*>(socket_.get());
        return ssl ? ssl->sessionProtocol() : QSsl::UnknownProtocol;
    }
    void send(proto::Envelope env)
    {
        env.set_sequence(++sequence_);
        std::string out;
        ASSERT_TRUE(net::appendEnvelope(out, env, net::kConsoleToAgentMaxPayload));
        socket_->write(out.data(), static_cast<qint64>(out.size()));
    }
    void sendRaw(const std::string& bytes) { socket_->write(bytes.data(), static_cast<qint64>(bytes.size())); }
    std::optional<proto::Envelope> receive(M kind, int timeoutMs = 5000)
    {
        std::optional<proto::Envelope> found;
        spinUntil([&] {
            const QByteArray data = socket_->readAll();
            if (!data.isEmpty() && !decoder_.feed(data.constData(), static_cast<std::size_t>(data.size()))) {
                return true;
            }
            while (auto payload = decoder_.next()) {
                auto env = net::parseEnvelope(*payload);
                if (env && env->message_case() == kind) {
                    found = *env;
                    return true;
                }
            }
            return false;
        }, timeoutMs);
        return found;
    }
    bool closedByServer(int timeoutMs = 5000)
    {
        return spinUntil([this] {
            socket_->readAll();
            return socket_->state() == QAbstractSocket::UnconnectedState;
        }, timeoutMs);
    }
    // Hello exchange, then Auth over nonce + certificate hash unless `bind` is false.
    std::optional<proto::AuthResult> login(const std::string& name, const std::string& key, bool bind = true)
    {
        auto hello = receive(M::kHello);
        if (!hello) {
            return std::nullopt;
        }
        proto::Envelope mine;
        mine.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
        send(mine);
        proto::Envelope auth;
        auth.mutable_auth()->set_operator_name(name);
        const std::string binding = bind ? certificateSha256() : std::string();
        auth.mutable_auth()->set_hmac_sha256(
            net::hmacSha256(key, authChallenge(hello->hello().auth_nonce(), binding)));
        send(auth);
        auto result = receive(M::kAuthResult);
        return result ? std::optional(result->auth_result()) : std::nullopt;
    }
    // sentAgoMs: how long ago it was sent (agent clock); < 0 = in the future;
    // kUntimed = no sent_time_us.
    static constexpr std::int64_t kUntimed = std::numeric_limits<std::int64_t>::min();
    void drive(double speed, std::uint64_t seq, std::int64_t sentAgoMs = 0)
    {
        proto::Envelope env;
        env.mutable_drive()->set_speed_mps(speed);
        env.mutable_drive()->set_sequence(seq);
        env.mutable_drive()->set_deadman_held(true);
        if (sentAgoMs != kUntimed) {
            const auto now = std::chrono::duration_cast<std::chrono::microseconds>(
                                 std::chrono::system_clock::now().time_since_epoch())
                                 .count();
            env.mutable_drive()->set_sent_time_us(static_cast<std::uint64_t>(now - sentAgoMs * 1000));
        }
        send(env);
    }
    bool tls() const { return tls_; }

private:
    bool tls_;
    QString source_;
    bool handshakeDone_ = false;
    std::unique_ptr<QTcpSocket> socket_;
    net::FrameDecoder decoder_{net::kAgentToConsoleMaxPayload};
    std::uint64_t sequence_ = 0;
};

class ConsoleServerTest : public ::testing::Test {
protected:
    ConsoleServerTest()
    {
        app();
        char pattern[] = "/tmp/activelight-server-test-XXXXXX";
        dir_ = ::mkdtemp(pattern);
        config_.listenHost = "127.0.0.1";
        config_.listenPort = 0;
        config_.operators.push_back({"alice", kKey});
        config_.tls.certDir = dir_ + "/tls";
    }
    ~ConsoleServerTest() override
    {
        server_.reset();
        std::filesystem::remove_all(dir_);
    }
    void start()
    {
        server_ = std::make_unique<ConsoleServer>(config_, "test-rover", handler_);
        const Status s = server_->listen();
        ASSERT_TRUE(s) << s.message();
        ASSERT_GT(server_->port(), 0);
    }

    // Connects `peer`, logs in as alice and takes control.
    ::testing::AssertionResult connectAsController(Peer& peer)
    {
        if (!peer.connect(server_->port())) {
            return ::testing::AssertionFailure() << "could not connect";
        }
        const auto auth = peer.login("alice", kKey);
        if (!auth || !auth->ok()) {
            return ::testing::AssertionFailure() << "login failed: " << (auth ? auth->reason() : "no reply");
        }
        return takeControl(peer);
    }
    ::testing::AssertionResult takeControl(Peer& peer)
    {
        proto::Envelope take;
        take.mutable_control_request()->set_take(true);
        peer.send(take);
        if (!spinUntil([&] { return handler_.controller; })) {
            return ::testing::AssertionFailure() << "control was not granted";
        }
        return ::testing::AssertionSuccess();
    }

    std::string dir_;
    ServerConfig config_;
    RecordingHandler handler_;
    std::unique_ptr<ConsoleServer> server_;
};

TEST_F(ConsoleServerTest, TlsSessionAuthenticatesWithTheCertificateBoundHmac)
{
    start();
    EXPECT_TRUE(server_->tlsEnabled());
    Peer peer(true);
    ASSERT_TRUE(peer.connect(server_->port()));
    EXPECT_TRUE(peer.protocol() == QSsl::TlsV1_3 || peer.protocol() == QSsl::TlsV1_2);
    EXPECT_EQ(peer.fingerprint(), server_->fingerprint());
    EXPECT_EQ(server_->fingerprint().size(), 95U);
    auto result = peer.login("alice", kKey);
    ASSERT_TRUE(result.has_value());
    EXPECT_TRUE(result->ok()) << result->reason();
    ASSERT_TRUE(takeControl(peer));
    peer.drive(0.5, 1);
    ASSERT_TRUE(spinUntil([&] { return handler_.drives.size() == 1; }));
    EXPECT_DOUBLE_EQ(handler_.drives[0].speed_mps(), 0.5);
}

TEST_F(ConsoleServerTest, HmacOverTheNonceAloneIsRefusedOnTls)
{
    // A relay terminating TLS itself would make the console bind a different
    // certificate; an answer without the agent's certificate never logs in.
    start();
    Peer peer(true);
    ASSERT_TRUE(peer.connect(server_->port()));
    auto result = peer.login("alice", kKey, false);
    ASSERT_TRUE(result.has_value());
    EXPECT_FALSE(result->ok());
    EXPECT_TRUE(peer.closedByServer());
}

TEST_F(ConsoleServerTest, UnauthenticatedDriveNeverReachesTheHandler)
{
    start();
    Peer peer(true);
    ASSERT_TRUE(peer.connect(server_->port()));
    ASSERT_TRUE(peer.receive(M::kHello).has_value());
    proto::Envelope mine;
    mine.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
    peer.send(mine);
    for (std::uint64_t i = 1; i <= 3; ++i) {
        peer.drive(1.0, i);
    }
    proto::Envelope set;
    set.mutable_config_set()->set_request_id(1);
    peer.send(set);
    auto reject = peer.receive(M::kReject);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("not authenticated"), std::string::npos);
    spinUntil([] { return false; }, 200);
    EXPECT_TRUE(handler_.drives.empty());
    EXPECT_EQ(handler_.configsApplied, 0);
    EXPECT_GE(server_->stats().messagesRejected, 4U);
}

TEST_F(ConsoleServerTest, PlaintextPeerOnTheTlsPortIsDroppedAndTheServerGoesOn)
{
    start();
    Peer plain(false);
    ASSERT_TRUE(plain.connect(server_->port()));
    proto::Envelope hello;
    hello.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
    plain.send(hello);
    EXPECT_FALSE(plain.receive(M::kHello, 500).has_value());
    EXPECT_TRUE(plain.closedByServer());
    EXPECT_EQ(server_->connections(), 0U);
    Peer tls(true);
    ASSERT_TRUE(tls.connect(server_->port()));
    auto result = tls.login("alice", kKey);
    ASSERT_TRUE(result.has_value());
    EXPECT_TRUE(result->ok());
}

TEST_F(ConsoleServerTest, SilentTcpPeerIsDroppedAfterTheHandshakeTimeout)
{
    config_.tls.handshakeTimeoutMs = 500;
    start();
    Peer plain(false);
    ASSERT_TRUE(plain.connect(server_->port()));
    EXPECT_TRUE(plain.closedByServer(5000));
    EXPECT_EQ(server_->connections(), 0U);
}

TEST_F(ConsoleServerTest, LoginTimeoutClosesAPeerThatNeverAuthenticates)
{
    config_.loginTimeoutMs = 500;
    start();
    Peer peer(true);
    ASSERT_TRUE(peer.connect(server_->port()));
    ASSERT_TRUE(peer.receive(M::kHello).has_value());
    proto::Envelope mine;
    mine.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
    peer.send(mine);
    auto reject = peer.receive(M::kReject, 5000);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("server.login_timeout_ms"), std::string::npos) << reject->reject().reason();
    EXPECT_TRUE(peer.closedByServer());
    EXPECT_EQ(server_->stats().loginTimeouts, 1U);
    // An authenticated console is not affected by the login timeout.
    Peer good(true);
    ASSERT_TRUE(good.connect(server_->port()));
    ASSERT_TRUE(good.login("alice", kKey).value_or(proto::AuthResult{}).ok());
    EXPECT_FALSE(good.closedByServer(1200));
}

TEST_F(ConsoleServerTest, ConnectionsBeyondTheCapGetHelloReject)
{
    config_.maxConnections = 1;
    start();
    Peer first(true);
    ASSERT_TRUE(first.connect(server_->port()));
    ASSERT_TRUE(first.login("alice", kKey).value_or(proto::AuthResult{}).ok());
    Peer second(true);
    ASSERT_TRUE(second.connect(server_->port()));
    auto reject = second.receive(M::kHelloReject);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->hello_reject().reason().find("too many"), std::string::npos);
    EXPECT_TRUE(second.closedByServer());
    EXPECT_EQ(server_->connections(), 1U);
}

TEST_F(ConsoleServerTest, ConfigSetRateLimitRejectsTheExcessAndKeepsTheConnection)
{
    config_.configSetBurst = 3;
    config_.configSetRatePerS = 0.1;
    start();
    Peer peer(true);
    ASSERT_TRUE(connectAsController(peer));
    for (int i = 1; i <= 5; ++i) {
        proto::Envelope set;
        set.mutable_config_set()->set_request_id(static_cast<std::uint64_t>(i));
        peer.send(set);
    }
    auto reject = peer.receive(M::kReject);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("server.config_set_rate_per_s"), std::string::npos)
        << reject->reject().reason();
    ASSERT_TRUE(spinUntil([&] { return server_->stats().configSetsRateLimited == 2; }));
    EXPECT_EQ(handler_.configsApplied, 3);
    // Still connected and served.
    proto::Envelope ping;
    ping.mutable_ping()->set_console_time_us(7);
    peer.send(ping);
    auto pong = peer.receive(M::kPong);
    ASSERT_TRUE(pong.has_value());
    EXPECT_EQ(pong->pong().console_time_us(), 7U);
}

// A peer whose TCP connection is closed without a TLS handshake.
bool refusedBeforeHandshake(quint16 port, const QString& source)
{
    Peer peer(true);
    return !peer.connectFrom(source, port) && peer.closedByServer();
}

TEST_F(ConsoleServerTest, FailedLoginsBlockTheAddressBeforeTheTlsHandshake)
{
    config_.authLimit.maxFailures = 2;
    config_.authLimit.blockMs = 300;
    config_.authLimit.blockMaxMs = 300;
    start();
    const std::string wrongKey(16, '\x5a');
    for (const char* name : {"alice", "mallory"}) {  // wrong key, unknown operator: both count
        Peer guess(true);
        ASSERT_TRUE(guess.connectFrom(QStringLiteral("127.0.0.2"), server_->port()));
        auto result = guess.login(name, wrongKey);
        ASSERT_TRUE(result.has_value());
        EXPECT_FALSE(result->ok());
        EXPECT_TRUE(guess.closedByServer());
    }
    EXPECT_EQ(server_->stats().authFailures, 2U);
    EXPECT_EQ(server_->stats().addressBlocks, 1U);
    EXPECT_EQ(server_->blockedAddresses(), 1U);
    const std::uint64_t handshakeFailures = server_->stats().tlsHandshakeFailures;
    EXPECT_TRUE(refusedBeforeHandshake(server_->port(), QStringLiteral("127.0.0.2")));
    EXPECT_GE(server_->stats().connectionsRefused, 1U);
    // Closed before Qt saw a TLS byte: no handshake was attempted, so none failed.
    EXPECT_EQ(server_->stats().tlsHandshakeFailures, handshakeFailures);
    EXPECT_EQ(server_->connections(), 0U);
    // Another address is served meanwhile.
    Peer operatorPeer(true);
    ASSERT_TRUE(operatorPeer.connectFrom(QStringLiteral("127.0.0.1"), server_->port()));
    ASSERT_TRUE(operatorPeer.login("alice", kKey).value_or(proto::AuthResult{}).ok());
    // When the block is over the address may log in again.
    ASSERT_TRUE(spinUntil([&] { return server_->blockedAddresses() == 0; }));
    Peer later(true);
    ASSERT_TRUE(later.connectFrom(QStringLiteral("127.0.0.2"), server_->port()));
    EXPECT_TRUE(later.login("alice", kKey).value_or(proto::AuthResult{}).ok());
}

TEST_F(ConsoleServerTest, ABlockClosesOtherSessionsOfTheAddressStillLoggingIn)
{
    config_.authLimit.maxFailures = 1;
    config_.authLimit.blockMs = 60'000;
    start();
    Peer waiting(true);
    ASSERT_TRUE(waiting.connectFrom(QStringLiteral("127.0.0.3"), server_->port()));
    ASSERT_TRUE(waiting.receive(M::kHello).has_value());
    Peer loggedIn(true);
    ASSERT_TRUE(loggedIn.connectFrom(QStringLiteral("127.0.0.3"), server_->port()));
    ASSERT_TRUE(loggedIn.login("alice", kKey).value_or(proto::AuthResult{}).ok());
    Peer guess(true);
    ASSERT_TRUE(guess.connectFrom(QStringLiteral("127.0.0.3"), server_->port()));
    EXPECT_FALSE(guess.login("alice", std::string(16, '\x01')).value_or(proto::AuthResult{}).ok());
    EXPECT_TRUE(waiting.closedByServer());
    // An operator already logged in from that address keeps the session.
    EXPECT_FALSE(loggedIn.closedByServer(500));
    EXPECT_TRUE(refusedBeforeHandshake(server_->port(), QStringLiteral("127.0.0.3")));
}

TEST_F(ConsoleServerTest, LoginTimeoutsCountAsFailedLogins)
{
    config_.loginTimeoutMs = 500;
    config_.authLimit.maxFailures = 2;
    config_.authLimit.blockMs = 60'000;
    start();
    for (int i = 0; i < 2; ++i) {
        Peer idle(true);
        ASSERT_TRUE(idle.connectFrom(QStringLiteral("127.0.0.4"), server_->port()));
        EXPECT_TRUE(idle.closedByServer());
    }
    EXPECT_EQ(server_->stats().loginTimeouts, 2U);
    EXPECT_EQ(server_->stats().addressBlocks, 1U);
    EXPECT_TRUE(refusedBeforeHandshake(server_->port(), QStringLiteral("127.0.0.4")));
}

TEST_F(ConsoleServerTest, StatusCarriesTheServerCounters)
{
    config_.authLimit.maxFailures = 1;
    config_.authLimit.blockMs = 60'000;
    start();
    {
        Peer guess(true);
        ASSERT_TRUE(guess.connectFrom(QStringLiteral("127.0.0.5"), server_->port()));
        EXPECT_FALSE(guess.login("alice", std::string(16, '\x02')).value_or(proto::AuthResult{}).ok());
        EXPECT_TRUE(guess.closedByServer());
    }
    EXPECT_TRUE(refusedBeforeHandshake(server_->port(), QStringLiteral("127.0.0.5")));
    Peer plain(false);
    ASSERT_TRUE(plain.connect(server_->port()));
    plain.sendRaw("not a TLS ClientHello, not at all");
    EXPECT_TRUE(plain.closedByServer());
    Peer peer(true);
    ASSERT_TRUE(peer.connect(server_->port()));
    ASSERT_TRUE(peer.login("alice", kKey).value_or(proto::AuthResult{}).ok());
    proto::Envelope bogus;
    bogus.mutable_status();  // agent-only type from a console: rejected
    peer.send(bogus);
    ASSERT_TRUE(peer.receive(M::kReject).has_value());
    server_->broadcastStatus(proto::Status{});
    auto status = peer.receive(M::kStatus);
    ASSERT_TRUE(status.has_value());
    ASSERT_TRUE(status->status().has_server());
    const proto::ServerCounters& s = status->status().server();
    EXPECT_EQ(s.connections_open(), 1U);
    EXPECT_EQ(s.connections_accepted(), 2U);
    EXPECT_EQ(s.connections_refused(), 1U);
    EXPECT_EQ(s.addresses_blocked(), 1U);
    EXPECT_EQ(s.address_blocks(), 1U);
    EXPECT_EQ(s.auth_failures(), 1U);
    EXPECT_EQ(s.messages_rejected(), 2U);  // the failed Auth and the Status
    EXPECT_EQ(s.messages_rejected(), status->status().messages_rejected());
    EXPECT_EQ(s.tls_handshake_failures(), server_->stats().tlsHandshakeFailures);
    EXPECT_EQ(s.bundles_sent(), 0U);
}

TEST_F(ConsoleServerTest, StaleFutureAndUntimedDrivesAreRefusedAndFreshOnesApplied)
{
    config_.driveMaxAgeMs = 200;
    start();
    Peer peer(true);
    ASSERT_TRUE(connectAsController(peer));
    peer.drive(0.1, 1, 500);  // held back 500 ms by the network
    auto reject = peer.receive(M::kReject);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("ms ago, more than server.drive_max_age_ms 200"), std::string::npos)
        << reject->reject().reason();
    peer.drive(0.2, 2, -500);  // half a second in the future: the offset estimate is wrong
    reject = peer.receive(M::kReject);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("ms ahead"), std::string::npos) << reject->reject().reason();
    peer.drive(0.3, 3, Peer::kUntimed);
    reject = peer.receive(M::kReject);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("no sent_time_us"), std::string::npos) << reject->reject().reason();
    peer.drive(0.4, 4, 50);  // 50 ms old: fresh enough
    ASSERT_TRUE(spinUntil([&] { return handler_.drives.size() == 1; }));
    EXPECT_DOUBLE_EQ(handler_.drives[0].speed_mps(), 0.4);
    EXPECT_EQ(server_->stats().drivesStale, 3U);
    // A replay of the fresh one (same sequence, still fresh) is refused.
    peer.drive(0.5, 4, 0);
    reject = peer.receive(M::kReject);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("sequence 4 not after 4"), std::string::npos) << reject->reject().reason();
    EXPECT_EQ(handler_.drives.size(), 1U);
}

TEST_F(ConsoleServerTest, ManySuccessfulLoginsFromOneAddressAreNeverBlocked)
{
    config_.authLimit.maxFailures = 1;
    start();
    for (int i = 0; i < 20; ++i) {
        Peer peer(true);
        ASSERT_TRUE(peer.connect(server_->port())) << i;
        ASSERT_TRUE(peer.login("alice", kKey).value_or(proto::AuthResult{}).ok()) << i;
    }
    EXPECT_EQ(server_->stats().connectionsRefused, 0U);
    EXPECT_EQ(server_->blockedAddresses(), 0U);
}

TEST_F(ConsoleServerTest, PlaintextModeStillAuthenticatesOverTheNonce)
{
    config_.tls.enabled = false;
    start();
    EXPECT_FALSE(server_->tlsEnabled());
    EXPECT_TRUE(server_->fingerprint().empty());
    EXPECT_FALSE(std::filesystem::exists(config_.tls.certDir));
    Peer peer(false);
    ASSERT_TRUE(peer.connect(server_->port()));
    auto result = peer.login("alice", kKey);
    ASSERT_TRUE(result.has_value());
    EXPECT_TRUE(result->ok());
}

TEST_F(ConsoleServerTest, TheCertificateIsReusedByTheNextServer)
{
    start();
    const std::string first = server_->fingerprint();
    server_.reset();
    start();
    EXPECT_EQ(server_->fingerprint(), first);
}

}  // namespace
}  // namespace activelight::agent
