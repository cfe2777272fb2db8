// Integration: the real agent's TLS console link — certificate generated and
// reused, TLS 1.2+ sessions with the certificate-bound HMAC, unauthenticated
// Drive never reaching the C167 (merlin-sim log), plaintext clients on the
// TLS port, login timeout, ConfigSet rate limit and the plaintext flag's
// loopback rule.
#include "process_fixture.h"
#include "tls_client.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <thread>

namespace activelight::itest {
namespace {

using namespace std::chrono_literals;
using M = proto::Envelope::MessageCase;


// Forward motion without a calibrated detector: detection is not under test.
std::string authConfig(const std::string& serverExtra = "")
{
    return "safety:\n  require_detector: false\n" + operatorsYaml("alice") + serverExtra;
}

class AgentTls : public ::testing::Test {
protected:
    void start(const std::string& yaml, const std::string& serial = "")
    {
        ASSERT_FALSE(testVideo().empty());
        agent_ = std::make_unique<AgentProcess>(dir_, testVideo(), serial, yaml,
                                                std::vector<std::string>{"--tls-cert-dir", certDir()});
        ASSERT_GT(agent_->port, 0) << agent_->process->stderrText();
        ASSERT_EQ(agent_->fingerprint.size(), 95U) << agent_->process->stderrText();
    }
    std::string certDir() const { return dir_.file("state"); }
    bool pingAnswered(Client& c)
    {
        proto::Envelope ping;
        ping.mutable_ping()->set_console_time_us(42);
        c.send(ping);
        auto pong = c.receiveKind(M::kPong, 5s);
        return pong && pong->pong().console_time_us() == 42;
    }

    TempDir dir_;
    std::unique_ptr<AgentProcess> agent_;
};

TEST_F(AgentTls, AuthenticatedTlsConsoleDrivesTheRover)
{
    SerialRig rig(dir_);
    start(authConfig(), rig.agentEnd);
    TlsClient client;
    ASSERT_TRUE(client.connect(agent_->port)) << client.handshakeError();
    EXPECT_TRUE(client.protocol() == "TLSv1.3" || client.protocol() == "TLSv1.2") << client.protocol();
    EXPECT_EQ(client.fingerprint(), agent_->fingerprint);
    ASSERT_TRUE(client.handshake("alice", kKeyBytes).has_value());
    ASSERT_TRUE(client.takeControl());
    ASSERT_TRUE(waitFor([&] {
        auto st = client.receiveKind(M::kStatus, 200ms);
        return st && st->status().merlin_link() == proto::LINK_STATE_UP &&
               st->status().camera().state() == proto::LINK_STATE_UP;
    }, 15s)) << agent_->process->stderrText();
    client.drive(0.0, 0.0);  // neutral arms the supervisor
    const bool moved = waitFor([&] {
        client.drive(0.5, 0.0);
        client.receive(50ms);
        return lastMotion(readSerialLog(rig.simLog)).has_value();
    }, 10s);
    EXPECT_TRUE(moved) << readFile(rig.simLog).substr(0, 2000) << agent_->process->stderrText();
}

TEST_F(AgentTls, UnauthenticatedTlsPeerCannotDrive)
{
    SerialRig rig(dir_);
    start(authConfig(), rig.agentEnd);
    TlsClient client;
    ASSERT_TRUE(client.connect(agent_->port)) << client.handshakeError();
    ASSERT_TRUE(client.receiveKind(M::kHello, 5s).has_value());
    proto::Envelope hello;
    hello.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
    client.send(hello);
    proto::Envelope take;
    take.mutable_control_request()->set_take(true);
    client.send(take);
    client.drive(0.0, 0.0);
    int rejects = 0;
    for (int i = 0; i < 20; ++i) {
        client.drive(0.5, 0.0);
        auto r = client.receiveKind(M::kReject, 1s);
        if (r && r->reject().reason().find("not authenticated") != std::string::npos) {
            ++rejects;
        }
    }
    // One Reject each for the ControlRequest and the 21 Drives; 20 read here.
    EXPECT_EQ(rejects, 20);
    // Long enough for a leaked drive to be relayed at merlin.send_rate_hz.
    std::this_thread::sleep_for(500ms);
    EXPECT_FALSE(lastMotion(readSerialLog(rig.simLog)).has_value()) << readFile(rig.simLog).substr(0, 2000);
    EXPECT_TRUE(agent_->process->running());
}

TEST_F(AgentTls, HmacWithoutTheCertificateBindingIsRefused)
{
    start(authConfig());
    TlsClient client;
    client.setBindChannel(false);
    ASSERT_TRUE(client.connect(agent_->port)) << client.handshakeError();
    EXPECT_FALSE(client.handshake("alice", kKeyBytes).has_value());
    EXPECT_TRUE(client.closedByPeer(5s));
}

TEST_F(AgentTls, PlaintextClientOnTheTlsPortFailsCleanlyAndTheAgentGoesOn)
{
    start(authConfig());
    Client plain;
    ASSERT_TRUE(plain.connect(agent_->port));
    proto::Envelope hello;
    hello.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
    plain.send(hello);
    EXPECT_FALSE(plain.receiveKind(M::kHello, 1s).has_value());
    EXPECT_TRUE(plain.closedByPeer(10s));
    ASSERT_TRUE(agent_->process->running());
    TlsClient client;
    ASSERT_TRUE(client.connect(agent_->port)) << client.handshakeError();
    EXPECT_TRUE(client.handshake("alice", kKeyBytes).has_value());
    EXPECT_TRUE(pingAnswered(client));
}

TEST_F(AgentTls, CertificateIsGeneratedOnceAndReused)
{
    start(authConfig());
    const std::string first = agent_->fingerprint;
    struct stat st {};
    ASSERT_EQ(::stat((certDir() + "/agent-key.pem").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600U);
    EXPECT_NE(agent_->process->stderrText().find("generated now"), std::string::npos);
    agent_->process->stop();
    start(authConfig());
    EXPECT_EQ(agent_->fingerprint, first);
    EXPECT_NE(agent_->process->stderrText().find("(loaded,"), std::string::npos) << agent_->process->stderrText();
    // --print-fingerprint prints the same, for pre-pinning consoles.
    Process print("print", {agentBinary(), "--tls-cert-dir", certDir(), "--print-fingerprint"}, dir_.path());
    ASSERT_EQ(print.wait(20s).value_or(-1), 0) << print.stderrText();
    EXPECT_EQ(print.stdoutText(), first + "\n");
}

TEST_F(AgentTls, LoginTimeoutClosesAnIdleTlsPeer)
{
    start(authConfig("  login_timeout_ms: 600\n"));
    TlsClient idle;
    ASSERT_TRUE(idle.connect(agent_->port)) << idle.handshakeError();
    ASSERT_TRUE(idle.receiveKind(M::kHello, 5s).has_value());
    auto reject = idle.receiveKind(M::kReject, 5s);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("login timeout"), std::string::npos) << reject->reject().reason();
    EXPECT_TRUE(idle.closedByPeer(5s));
    TlsClient good;
    ASSERT_TRUE(good.connect(agent_->port));
    ASSERT_TRUE(good.handshake("alice", kKeyBytes).has_value());
    std::this_thread::sleep_for(1s);
    EXPECT_TRUE(pingAnswered(good));
}

TEST_F(AgentTls, FailedLoginsFromOneAddressAreRefusedBeforeTheHandshake)
{
    SerialRig rig(dir_);
    start(authConfig("  auth_failures_max: 3\n  auth_block_ms: 2000\n  auth_block_max_ms: 2000\n"), rig.agentEnd);
    const std::string wrongKey(16, '\x33');
    for (int i = 0; i < 3; ++i) {
        TlsClient guess;
        guess.setSourceAddress("127.0.0.2");
        ASSERT_TRUE(guess.connect(agent_->port)) << guess.handshakeError();
        EXPECT_FALSE(guess.handshake(i == 1 ? "nobody" : "alice", wrongKey).has_value());
        EXPECT_TRUE(guess.closedByPeer(5s));
    }
    // The fourth connection is accepted by the kernel and closed at once: no TLS.
    TlsClient blocked;
    blocked.setSourceAddress("127.0.0.2");
    EXPECT_FALSE(blocked.connect(agent_->port, 2s));
    EXPECT_TRUE(waitFor([&] { return agent_->process->stderrText().find("refused 1 connection") != std::string::npos; },
                        5s))
        << agent_->process->stderrText();
    EXPECT_NE(agent_->process->stderrText().find("3 failed logins from 127.0.0.2"), std::string::npos)
        << agent_->process->stderrText();
    // The operator at another address logs in and drives meanwhile.
    TlsClient op;
    ASSERT_TRUE(op.connect(agent_->port)) << op.handshakeError();
    ASSERT_TRUE(op.handshake("alice", kKeyBytes).has_value());
    ASSERT_TRUE(op.takeControl());
    ASSERT_TRUE(waitFor([&] {
        auto st = op.receiveKind(M::kStatus, 200ms);
        return st && st->status().merlin_link() == proto::LINK_STATE_UP &&
               st->status().camera().state() == proto::LINK_STATE_UP;
    }, 15s)) << agent_->process->stderrText();
    // The counters reach every console in the 1 Hz Status.
    std::optional<proto::Envelope> counted;
    EXPECT_TRUE(waitFor([&] {
        counted = op.receiveKind(M::kStatus, 1500ms);
        return counted && counted->status().server().connections_refused() >= 1;
    }, 10s)) << agent_->process->stderrText();
    if (counted) {
        EXPECT_EQ(counted->status().server().auth_failures(), 3U);
        EXPECT_EQ(counted->status().server().address_blocks(), 1U);
        EXPECT_EQ(counted->status().server().connections_open(), 1U);
    }
    op.drive(0.0, 0.0);
    EXPECT_TRUE(waitFor([&] {
        op.drive(0.3, 0.0);
        op.receive(50ms);
        return lastMotion(readSerialLog(rig.simLog)).has_value();
    }, 10s)) << agent_->process->stderrText();
    // After the block the address is served again.
    EXPECT_TRUE(waitFor([&] {
        TlsClient again;
        again.setSourceAddress("127.0.0.2");
        return again.connect(agent_->port, 1s) && again.handshake("alice", kKeyBytes).has_value();
    }, 15s)) << agent_->process->stderrText();
    EXPECT_TRUE(agent_->process->running());
}

TEST_F(AgentTls, ConfigSetRateLimitRejectsTheExcessAndTheConnectionSurvives)
{
    start(authConfig("  config_set_burst: 2\n  config_set_rate_per_s: 0.1\n"));
    TlsClient client;
    ASSERT_TRUE(client.connect(agent_->port)) << client.handshakeError();
    ASSERT_TRUE(client.handshake("alice", kKeyBytes).has_value());
    ASSERT_TRUE(client.takeControl());
    for (int i = 1; i <= 4; ++i) {
        proto::Envelope set;
        set.mutable_config_set()->set_request_id(static_cast<std::uint64_t>(i));
        auto* v = set.mutable_config_set()->add_values();
        v->set_name("agent.recalibrate");
        v->set_bool_value(true);
        client.send(set);
    }
    int results = 0;
    int limited = 0;
    std::uint64_t lastTotal = 0;
    while (results + limited < 4) {
        auto env = client.receive(5s);
        ASSERT_TRUE(env.has_value()) << results << " results, " << limited << " rate-limited";
        if (env->message_case() == M::kConfigResult) {
            EXPECT_TRUE(env->config_result().ok());
            ++results;
        } else if (env->message_case() == M::kReject) {
            EXPECT_NE(env->reject().reason().find("server.config_set_rate_per_s"), std::string::npos)
                << env->reject().reason();
            lastTotal = env->reject().rejected_total();
            ++limited;
        }
    }
    EXPECT_EQ(results, 2);
    EXPECT_EQ(limited, 2);
    EXPECT_GE(lastTotal, 2U);
    EXPECT_TRUE(pingAnswered(client));
}

TEST(AgentTlsConfig, PlaintextRefusedOnANonLoopbackAddressNamingTheKey)
{
    TempDir dir;
    Process agent("agent", {agentBinary(), "--listen", "0.0.0.0:0", "--insecure-plaintext", "--source", "sim://demo",
                            "--tls-cert-dir", dir.file("state")},
                  dir.path());
    const auto code = agent.wait(20s);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 2);
    EXPECT_NE(agent.stderrText().find("server.tls.enabled"), std::string::npos) << agent.stderrText();
    EXPECT_NE(agent.stderrText().find("loopback"), std::string::npos) << agent.stderrText();
}

TEST(AgentTlsConfig, BadHandshakeTimeoutNamesKeyAndRange)
{
    TempDir dir;
    std::ofstream(dir.file("bad.yaml")) << "server:\n  tls:\n    handshake_timeout_ms: 10\n";
    Process agent("agent", {agentBinary(), "--config", dir.file("bad.yaml"), "--no-auth"}, dir.path());
    const auto code = agent.wait(20s);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 2);
    EXPECT_NE(agent.stderrText().find("server.tls.handshake_timeout_ms must be an integer in [500, 60000]"),
              std::string::npos)
        << agent.stderrText();
}

}  // namespace
}  // namespace activelight::itest
