// AgentConnection: handshake, HMAC authentication, reconnect after the agent
// restarts, protocol errors, clock offset from Ping/Pong.
#include "activelight/console/agent_connection.h"
#include "activelight/net/framing.h"
#include "test_agent.h"

#include <QSignalSpy>
#include <QTest>

#include <gtest/gtest.h>

namespace activelight::console::test {
namespace {

constexpr int kWaitMs = 10000;

ConnectionSettings to(const TestAgent& agent, QByteArray key = {})
{
    ConnectionSettings s;
    s.host = QStringLiteral("127.0.0.1");
    s.port = agent.port();
    s.operatorName = QStringLiteral("ada");
    s.key = std::move(key);
    return s;
}

TEST(AgentConnection, ReachesConnectedAndSendsHello)
{
    TestAgent agent;
    ASSERT_TRUE(agent.listen());
    AgentConnection c;
    QSignalSpy ready(&c, &AgentConnection::sessionReady);
    c.connectToAgent(to(agent));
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
    c.connectToAgent(to(agent, QByteArray("correct horse battery staple")));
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
    c.connectToAgent(to(agent, QByteArray("wrong")));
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
    c.connectToAgent(to(agent));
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
    c.connectToAgent(to(agent));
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
    c.connectToAgent(to(agent));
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
    c.connectToAgent(to(agent));
    ASSERT_TRUE(QTest::qWaitFor([&] { return c.clock().hasEstimate(); }, kWaitMs));
    // Loopback round trips are short; the estimate is within half of one.
    EXPECT_NEAR(double(c.clock().offsetUs()), 5e6, double(c.clock().roundTripUs()) / 2 + 3000);  // + clock granularity (ms)
}

TEST(AgentConnection, NothingIsSentBeforeTheSessionIsReady)
{
    AgentConnection c;
    EXPECT_FALSE(c.sendDrive(0.1, 0.0, true));
    EXPECT_FALSE(c.sendStop(true));
    EXPECT_EQ(c.sendConfig({}), 0u);
}

}  // namespace
}  // namespace activelight::console::test
