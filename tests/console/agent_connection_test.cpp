// AgentConnection: handshake, HMAC authentication, reconnect after the agent
// restarts, protocol errors, clock offset from Ping/Pong.
#include "activelight/console/agent_connection.h"
#include "activelight/net/framing.h"
#include "console_fixture.h"
#include "test_agent.h"

#include <QDateTime>
#include <QSettings>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QTest>

#include <gtest/gtest.h>

namespace activelight::console::test {
namespace {

TEST(AgentConnection, ReachesConnectedAndSendsHello)
{
    TestAgent agent;
    ASSERT_TRUE(agent.listen());
    AgentConnection c;
    QSignalSpy ready(&c, &AgentConnection::sessionReady);
    c.connectToAgent(agent.connectionSettings());
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.isReady(); }, kWaitMs));
    EXPECT_EQ(ready.count(), 1);
    EXPECT_EQ(c.roverName(), QStringLiteral("test-rover"));
    ASSERT_TRUE(QTest::qWaitFor([&] { return agent.count(proto::Envelope::kHello) == 1; }, kWaitMs));
    const auto hello = agent.all(proto::Envelope::kHello).front();
    EXPECT_EQ(hello.hello().protocol_version(), static_cast<unsigned>(proto::PROTOCOL_VERSION_CURRENT));
    EXPECT_EQ(hello.sequence(), 1u);
}

TEST(AgentConnection, AuthenticatesWithTheOperatorKey)
{
    TestAgent agent;
    agent.authRequired = true;
    agent.key = "correct horse battery staple";
    ASSERT_TRUE(agent.listen());
    AgentConnection c;
    c.connectToAgent(agent.connectionSettings());
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.isReady(); }, kWaitMs));
    ASSERT_EQ(agent.count(proto::Envelope::kAuth), 1);
    EXPECT_EQ(agent.all(proto::Envelope::kAuth).front().auth().operator_name(), "ada");
}

TEST(AgentConnection, WrongKeyFailsWithoutRetrying)
{
    TestAgent agent;
    agent.authRequired = true;
    agent.key = "right";
    ASSERT_TRUE(agent.listen());
    AgentConnection c;
    c.setReconnectDelays(20, 50);
    ConnectionSettings wrong = agent.connectionSettings();
    wrong.key = QByteArray("wrong");
    c.connectToAgent(wrong);
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.state() == ConnectionState::Failed; }, kWaitMs));
    EXPECT_TRUE(c.lastError().contains(QStringLiteral("refused operator 'ada'"))) << c.lastError().toStdString();
    QTest::qWait(200);
    EXPECT_EQ(agent.count(proto::Envelope::kAuth), 1);  // no retry with a bad key
}

TEST(AgentConnection, MissingKeyIsReportedWhenAuthIsRequired)
{
    TestAgent agent;
    agent.authRequired = true;
    agent.key = "k";
    ASSERT_TRUE(agent.listen());
    AgentConnection c;
    ConnectionSettings keyless = agent.connectionSettings();
    keyless.key.clear();
    c.connectToAgent(keyless);
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.state() == ConnectionState::Failed; }, kWaitMs));
    EXPECT_TRUE(c.lastError().contains(QStringLiteral("operator key")));
}

TEST(AgentConnection, ReconnectsAfterTheAgentRestarts)
{
    TestAgent agent;
    ASSERT_TRUE(agent.listen());
    const quint16 port = agent.port();
    AgentConnection c;
    c.setReconnectDelays(50, 200);
    QSignalSpy lost(&c, &AgentConnection::sessionLost);
    c.connectToAgent(agent.connectionSettings());
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.isReady(); }, kWaitMs));
    agent.shutDown();
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.state() == ConnectionState::Reconnecting; }, kWaitMs));
    EXPECT_EQ(lost.count(), 1);
    EXPECT_GE(c.lostForMs(), 0);
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.reconnectAttempt() >= 2; }, kWaitMs));  // retries while down
    ASSERT_TRUE(agent.listen(port));
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.isReady(); }, kWaitMs));
    EXPECT_EQ(c.lostForMs(), -1);
}

TEST(AgentConnection, OversizeFrameFromAgentEndsTheSession)
{
    TestAgent agent;
    ASSERT_TRUE(agent.listen());
    AgentConnection c;
    c.setReconnectDelays(5000, 5000);
    c.connectToAgent(agent.connectionSettings());
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.isReady(); }, kWaitMs));
    const quint32 tooBig = static_cast<quint32>(net::kAgentToConsoleMaxPayload + 1);
    const char header[4] = {char(tooBig >> 24), char(tooBig >> 16), char(tooBig >> 8), char(tooBig)};
    agent.sendRaw(QByteArray(header, 4));
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.state() == ConnectionState::Reconnecting; }, kWaitMs));
    EXPECT_TRUE(c.lastError().contains(QStringLiteral("protocol error")));
}

TEST(AgentConnection, PongsGiveTheAgentClockOffset)
{
    TestAgent agent;
    agent.clockSkewUs = 5'000'000;
    ASSERT_TRUE(agent.listen());
    AgentConnection c;
    c.connectToAgent(agent.connectionSettings());
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.clock().hasEstimate(); }, kWaitMs));
    // Loopback round trips are short; the estimate is within half of one.
    EXPECT_NEAR(double(c.clock().offsetUs()), 5e6, double(c.clock().roundTripUs()) / 2 + 3000);  // + clock granularity (ms)
}

TEST(AgentConnection, DrivesCarryTheirSendTimeOnTheAgentsClock)
{
    TestAgent agent;
    agent.clockSkewUs = 5'000'000;  // the agent's clock runs 5 s ahead
    ASSERT_TRUE(agent.listen());
    AgentConnection c;
    c.connectToAgent(agent.connectionSettings());
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.clock().hasEstimate(); }, kWaitMs));
    const auto consoleUs = QDateTime::currentMSecsSinceEpoch() * 1000;
    ASSERT_TRUE(c.sendDrive(0.3, 0.0, true));
    ASSERT_TRUE(QTest::qWaitFor([&] { return agent.count(proto::Envelope::kDrive) == 1; }, kWaitMs));
    const proto::Drive drive = agent.all(proto::Envelope::kDrive).front().drive();
    // On the agent's clock: the console's plus the estimated offset (within
    // half a loopback round trip and the millisecond clock granularity).
    EXPECT_NEAR(double(drive.sent_time_us()), double(consoleUs + 5'000'000), 50'000);
    EXPECT_EQ(drive.sequence(), 1U);
}

TEST(AgentConnection, NoDriveIsSentBeforeTheAgentsClockIsKnown)
{
    TestAgent agent;
    ASSERT_TRUE(agent.listen());
    AgentConnection c;
    c.connectToAgent(agent.connectionSettings());
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.isReady(); }, kWaitMs));
    // Ready, but the first Pong may still be on its way: Drive only with an estimate.
    EXPECT_EQ(c.sendDrive(0.3, 0.0, true), c.clock().hasEstimate());
    c.disconnectFromAgent();
    EXPECT_FALSE(c.clock().hasEstimate());
    EXPECT_FALSE(c.sendDrive(0.3, 0.0, true));
}

TEST(AgentConnection, NothingIsSentBeforeTheSessionIsReady)
{
    AgentConnection c;
    EXPECT_FALSE(c.sendDrive(0.1, 0.0, true));
    EXPECT_FALSE(c.sendStop(true));
    EXPECT_EQ(c.sendConfig({}), 0u);
}

// ---- TLS and certificate pinning against a QSslServer TestAgent ----------

class AgentConnectionTls : public ::testing::Test {
protected:
    void SetUp() override
    {
        ASSERT_TRUE(dir_.isValid());
        settings_ = std::make_unique<QSettings>(dir_.filePath(QStringLiteral("console.ini")), QSettings::IniFormat);
        ASSERT_FALSE(testIdentity(0).fingerprint.isEmpty()) << "the openssl tool could not make a certificate";
        agent_.authRequired = true;
        agent_.key = "operator key 0123456789";
        ASSERT_TRUE(agent_.listenTls(testIdentity(0)));
        c_.setKnownAgentsSettings(settings_.get());
        c_.setReconnectDelays(20, 50);
    }
    QTemporaryDir dir_;
    std::unique_ptr<QSettings> settings_;
    TestAgent agent_;
    AgentConnection c_;
};

TEST_F(AgentConnectionTls, FirstUseAsksAndSendsNothingUntilTheOperatorTrustsTheFingerprint)
{
    QSignalSpy asked(&c_, &AgentConnection::certificateConfirmationRequired);
    QSignalSpy pinned(&c_, &AgentConnection::agentCertificatePinned);
    c_.connectToAgent(agent_.connectionSettings());  // FirstUse::Ask is the default
    ASSERT_TRUE(QTest::qWaitFor([&] { return asked.count() == 1; }, kWaitMs)) << c_.lastError().toStdString();
    EXPECT_EQ(asked.front().at(0).toString(), QStringLiteral("127.0.0.1:%1").arg(agent_.port()));
    EXPECT_EQ(asked.front().at(1).toString(), testIdentity(0).fingerprint);
    EXPECT_EQ(c_.pendingFingerprint(), testIdentity(0).fingerprint);
    QTest::qWait(300);
    EXPECT_FALSE(c_.isReady());
    EXPECT_EQ(agent_.count(proto::Envelope::kHello), 0);  // nothing sent while asking
    EXPECT_TRUE(KnownAgents(settings_.get()).fingerprint(QStringLiteral("127.0.0.1"), agent_.port()).isEmpty());
    EXPECT_EQ(pinned.count(), 0);
    c_.confirmCertificate(true);
    ASSERT_TRUE(QTest::qWaitFor([&] { return c_.isReady(); }, kWaitMs)) << c_.lastError().toStdString();
    EXPECT_EQ(pinned.count(), 1);
    EXPECT_EQ(asked.count(), 1);
    EXPECT_TRUE(c_.pendingFingerprint().isEmpty());
    EXPECT_EQ(KnownAgents(settings_.get()).fingerprint(QStringLiteral("127.0.0.1"), agent_.port()),
              testIdentity(0).fingerprint);
    EXPECT_EQ(agent_.count(proto::Envelope::kAuth), 1);
}

TEST_F(AgentConnectionTls, FirstUseNotTrustedFailsForGoodAndPinsNothing)
{
    QSignalSpy asked(&c_, &AgentConnection::certificateConfirmationRequired);
    c_.connectToAgent(agent_.connectionSettings());
    ASSERT_TRUE(QTest::qWaitFor([&] { return asked.count() == 1; }, kWaitMs));
    c_.confirmCertificate(false);
    EXPECT_EQ(c_.state(), ConnectionState::Failed);
    EXPECT_TRUE(c_.lastError().contains(testIdentity(0).fingerprint)) << c_.lastError().toStdString();
    QTest::qWait(300);
    EXPECT_EQ(asked.count(), 1);  // no retry asks again
    EXPECT_EQ(agent_.count(proto::Envelope::kHello), 0);
    EXPECT_TRUE(KnownAgents(settings_.get()).fingerprint(QStringLiteral("127.0.0.1"), agent_.port()).isEmpty());
    c_.confirmCertificate(true);  // a late answer changes nothing
    EXPECT_EQ(c_.state(), ConnectionState::Failed);
    EXPECT_TRUE(KnownAgents(settings_.get()).fingerprint(QStringLiteral("127.0.0.1"), agent_.port()).isEmpty());
}

TEST_F(AgentConnectionTls, TrustGivenAfterTheAgentDroppedTheHeldSessionAppliesToTheNextAttempt)
{
    QSignalSpy asked(&c_, &AgentConnection::certificateConfirmationRequired);
    c_.connectToAgent(agent_.connectionSettings());
    ASSERT_TRUE(QTest::qWaitFor([&] { return asked.count() == 1; }, kWaitMs));
    // The agent gives up on the silent console (its login timeout closes it).
    ASSERT_TRUE(QTest::qWaitFor([&] { return agent_.clientCount() == 1; }, kWaitMs));
    agent_.dropClients();
    ASSERT_TRUE(QTest::qWaitFor([&] { return c_.reconnectAttempt() >= 2; }, kWaitMs));
    QTest::qWait(300);
    EXPECT_EQ(asked.count(), 1);  // the reconnect is held again without asking twice
    c_.confirmCertificate(true);
    ASSERT_TRUE(QTest::qWaitFor([&] { return c_.isReady(); }, kWaitMs)) << c_.lastError().toStdString();
    EXPECT_EQ(agent_.count(proto::Envelope::kAuth), 1);
}

TEST_F(AgentConnectionTls, FirstUseRefusedWithoutAPinNamesTheFingerprint)
{
    ConnectionSettings s = agent_.connectionSettings();
    s.firstUse = ConnectionSettings::FirstUse::Refuse;
    c_.connectToAgent(s);
    ASSERT_TRUE(QTest::qWaitFor([&] { return c_.state() == ConnectionState::Failed; }, kWaitMs));
    EXPECT_TRUE(c_.lastError().contains(testIdentity(0).fingerprint)) << c_.lastError().toStdString();
    EXPECT_TRUE(c_.lastError().contains(QStringLiteral("--agent-fingerprint"))) << c_.lastError().toStdString();
    EXPECT_EQ(agent_.count(proto::Envelope::kHello), 0);
}

TEST_F(AgentConnectionTls, FirstUseAcceptPinsTheFingerprintAndAuthenticatesOverTls)
{
    QSignalSpy pinned(&c_, &AgentConnection::agentCertificatePinned);
    QSignalSpy asked(&c_, &AgentConnection::certificateConfirmationRequired);
    ConnectionSettings s = agent_.connectionSettings();
    s.firstUse = ConnectionSettings::FirstUse::Accept;  // --accept-new-agent
    c_.connectToAgent(s);
    EXPECT_EQ(asked.count(), 0);
    ASSERT_TRUE(QTest::qWaitFor([&] { return c_.isReady(); }, kWaitMs)) << c_.lastError().toStdString();
    EXPECT_TRUE(c_.isEncrypted());
    EXPECT_EQ(c_.agentFingerprint(), testIdentity(0).fingerprint);
    ASSERT_EQ(pinned.count(), 1);
    EXPECT_EQ(pinned.front().at(0).toString(), QStringLiteral("127.0.0.1:%1").arg(agent_.port()));
    EXPECT_EQ(pinned.front().at(1).toString(), testIdentity(0).fingerprint);
    // Stored in the settings file: a new store (next console start) knows it.
    settings_->sync();
    QSettings reread(dir_.filePath(QStringLiteral("console.ini")), QSettings::IniFormat);
    EXPECT_EQ(KnownAgents(&reread).fingerprint(QStringLiteral("127.0.0.1"), agent_.port()), testIdentity(0).fingerprint);
    // The agent accepted the HMAC over nonce + certificate hash.
    EXPECT_EQ(agent_.count(proto::Envelope::kAuth), 1);
}

TEST_F(AgentConnectionTls, SecondConnectionToAPinnedAgentDoesNotPinAgain)
{
    KnownAgents(settings_.get()).pin(QStringLiteral("127.0.0.1"), agent_.port(), testIdentity(0).fingerprint);
    QSignalSpy pinned(&c_, &AgentConnection::agentCertificatePinned);
    c_.connectToAgent(agent_.connectionSettings());
    ASSERT_TRUE(QTest::qWaitFor([&] { return c_.isReady(); }, kWaitMs)) << c_.lastError().toStdString();
    EXPECT_EQ(pinned.count(), 0);
}

TEST_F(AgentConnectionTls, ChangedCertificateIsRefusedForGoodBeforeAnythingIsSent)
{
    // Pinned on first use of another agent at this address.
    ASSERT_FALSE(testIdentity(1).fingerprint.isEmpty());
    ASSERT_NE(testIdentity(1).fingerprint, testIdentity(0).fingerprint);
    KnownAgents(settings_.get()).pin(QStringLiteral("127.0.0.1"), agent_.port(), testIdentity(1).fingerprint);
    c_.connectToAgent(agent_.connectionSettings());
    ASSERT_TRUE(QTest::qWaitFor([&] { return c_.state() == ConnectionState::Failed; }, kWaitMs));
    EXPECT_TRUE(c_.certificateMismatch());
    EXPECT_TRUE(c_.lastError().contains(QStringLiteral("SECURITY"))) << c_.lastError().toStdString();
    EXPECT_TRUE(c_.lastError().contains(testIdentity(0).fingerprint)) << c_.lastError().toStdString();
    EXPECT_TRUE(c_.lastError().contains(QStringLiteral("--forget-agent"))) << c_.lastError().toStdString();
    QTest::qWait(300);
    EXPECT_EQ(agent_.count(proto::Envelope::kHello), 0);  // not even Hello: no retry either
    EXPECT_EQ(agent_.count(proto::Envelope::kAuth), 0);
    // The pin is kept: the operator decides.
    EXPECT_EQ(KnownAgents(settings_.get()).fingerprint(QStringLiteral("127.0.0.1"), agent_.port()),
              testIdentity(1).fingerprint);
}

TEST_F(AgentConnectionTls, ForgettingThePinAcceptsTheNewCertificate)
{
    KnownAgents(settings_.get()).pin(QStringLiteral("127.0.0.1"), agent_.port(), testIdentity(1).fingerprint);
    EXPECT_TRUE(KnownAgents(settings_.get()).forget(QStringLiteral("127.0.0.1"), agent_.port()));
    ConnectionSettings s = agent_.connectionSettings();
    s.firstUse = ConnectionSettings::FirstUse::Accept;
    c_.connectToAgent(s);
    ASSERT_TRUE(QTest::qWaitFor([&] { return c_.isReady(); }, kWaitMs)) << c_.lastError().toStdString();
    EXPECT_EQ(KnownAgents(settings_.get()).fingerprint(QStringLiteral("127.0.0.1"), agent_.port()),
              testIdentity(0).fingerprint);
}

TEST_F(AgentConnectionTls, ExpectedFingerprintOverridesAndReplacesThePin)
{
    KnownAgents(settings_.get()).pin(QStringLiteral("127.0.0.1"), agent_.port(), testIdentity(1).fingerprint);
    ConnectionSettings s = agent_.connectionSettings();
    s.expectedFingerprint = testIdentity(0).fingerprint;
    c_.connectToAgent(s);
    ASSERT_TRUE(QTest::qWaitFor([&] { return c_.isReady(); }, kWaitMs)) << c_.lastError().toStdString();
    EXPECT_EQ(KnownAgents(settings_.get()).fingerprint(QStringLiteral("127.0.0.1"), agent_.port()),
              testIdentity(0).fingerprint);
}

TEST_F(AgentConnectionTls, WrongExpectedFingerprintIsRefused)
{
    ConnectionSettings s = agent_.connectionSettings();
    s.expectedFingerprint = testIdentity(1).fingerprint;
    c_.connectToAgent(s);
    ASSERT_TRUE(QTest::qWaitFor([&] { return c_.state() == ConnectionState::Failed; }, kWaitMs));
    EXPECT_TRUE(c_.certificateMismatch());
    EXPECT_TRUE(c_.lastError().contains(QStringLiteral("--agent-fingerprint"))) << c_.lastError().toStdString();
    EXPECT_TRUE(KnownAgents(settings_.get()).fingerprint(QStringLiteral("127.0.0.1"), agent_.port()).isEmpty());
}

TEST_F(AgentConnectionTls, TlsConsoleOnAPlaintextAgentFailsWithAClearError)
{
    TestAgent plain;
    ASSERT_TRUE(plain.listen());
    ConnectionSettings s = agent_.connectionSettings();
    s.port = plain.port();
    c_.connectToAgent(s);
    ASSERT_TRUE(QTest::qWaitFor([&] { return !c_.lastError().isEmpty(); }, kWaitMs));
    EXPECT_FALSE(c_.isReady());
    EXPECT_TRUE(c_.lastError().contains(QStringLiteral("TLS")) || c_.lastError().contains(QStringLiteral("closed")))
        << c_.lastError().toStdString();
    EXPECT_EQ(plain.count(proto::Envelope::kHello), 0);
}

TEST_F(AgentConnectionTls, PlaintextIsRefusedForANonLoopbackHost)
{
    ConnectionSettings s = agent_.connectionSettings();
    s.host = QStringLiteral("192.0.2.10");  // never contacted: refused before any socket exists
    s.insecurePlaintext = true;
    c_.connectToAgent(s);
    EXPECT_EQ(c_.state(), ConnectionState::Failed);
    EXPECT_TRUE(c_.lastError().contains(QStringLiteral("--insecure-plaintext"))) << c_.lastError().toStdString();
}

}  // namespace
}  // namespace activelight::console::test
