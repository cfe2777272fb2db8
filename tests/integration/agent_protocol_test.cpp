// Integration: the agent's console protocol against bad clients — malformed,
// oversize, out-of-order and unauthenticated messages, failed auth, config
// validation — and bad config files.
#include "process_fixture.h"

#include "activelight/net/framing.h"

#include <gtest/gtest.h>

#include <fstream>

namespace activelight::itest {
namespace {

using namespace std::chrono_literals;
using M = proto::Envelope::MessageCase;

const std::string kAuthConfig = operatorsYaml("alice");

class AgentProtocol : public ::testing::Test {
protected:
    void start(const std::string& config = "")
    {
        ASSERT_FALSE(testVideo().empty());
        agent_ = std::make_unique<AgentProcess>(dir_, testVideo(), "", config);
        ASSERT_GT(agent_->port, 0) << agent_->process->stderrText();
        ASSERT_TRUE(client_.connect(agent_->port));
    }
    bool pingAnswered()
    {
        proto::Envelope ping;
        ping.mutable_ping()->set_console_time_us(42);
        client_.send(ping);
        auto pong = client_.receiveKind(M::kPong, 5s);
        return pong && pong->pong().console_time_us() == 42;
    }

    TempDir dir_;
    std::unique_ptr<AgentProcess> agent_;
    Client client_;
};

TEST_F(AgentProtocol, MalformedPayloadIsRejectedAndTheConnectionSurvives)
{
    start();
    ASSERT_TRUE(client_.handshake().has_value());
    std::string frame;
    ASSERT_TRUE(net::appendFrame(frame, std::string("\xff\xff\xff\xff garbage", 12), net::kConsoleToAgentMaxPayload));
    client_.sendRaw(frame);
    auto reject = client_.receiveKind(M::kReject, 5s);
    ASSERT_TRUE(reject.has_value());
    EXPECT_GE(reject->reject().rejected_total(), 1U);
    EXPECT_TRUE(pingAnswered());
}

TEST_F(AgentProtocol, OversizeFrameClosesTheConnection)
{
    start();
    ASSERT_TRUE(client_.handshake().has_value());
    const std::uint32_t len = static_cast<std::uint32_t>(net::kConsoleToAgentMaxPayload + 1);
    const char header[4] = {static_cast<char>(len >> 24), static_cast<char>(len >> 16), static_cast<char>(len >> 8),
                            static_cast<char>(len)};
    client_.sendRaw(std::string(header, 4) + std::string(1000, 'x'));
    EXPECT_TRUE(client_.closedByPeer(5s));
    // The agent itself is fine.
    Client again;
    ASSERT_TRUE(again.connect(agent_->port));
    EXPECT_TRUE(again.handshake().has_value());
}

TEST_F(AgentProtocol, OutOfOrderMessagesAreRejected)
{
    start();
    ASSERT_TRUE(client_.receiveKind(M::kHello, 5s).has_value());
    // Before the console's Hello.
    proto::Envelope control;
    control.mutable_control_request()->set_take(true);
    client_.send(control);
    auto reject = client_.receiveKind(M::kReject, 5s);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("Hello"), std::string::npos);
    proto::Envelope hello;
    hello.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
    client_.send(hello);
    // A sequence number going backwards.
    client_.setSequence(1);
    proto::Envelope ping;
    ping.mutable_ping();
    client_.send(ping);
    reject = client_.receiveKind(M::kReject, 5s);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("sequence"), std::string::npos);
    client_.setSequence(100);
    EXPECT_TRUE(pingAnswered());
}

TEST_F(AgentProtocol, AgentOnlyMessageFromConsoleIsRejected)
{
    start();
    ASSERT_TRUE(client_.handshake().has_value());
    proto::Envelope bogus;
    bogus.mutable_frame_bundle()->set_frame_index(1);
    client_.send(bogus);
    EXPECT_TRUE(client_.receiveKind(M::kReject, 5s).has_value());
    EXPECT_TRUE(pingAnswered());
}

TEST_F(AgentProtocol, WrongProtocolVersionGetsHelloReject)
{
    start();
    ASSERT_TRUE(client_.receiveKind(M::kHello, 5s).has_value());
    proto::Envelope hello;
    hello.mutable_hello()->set_protocol_version(99);
    client_.send(hello);
    auto reject = client_.receiveKind(M::kHelloReject, 5s);
    ASSERT_TRUE(reject.has_value());
    EXPECT_EQ(reject->hello_reject().supported_protocol_version(), 1U);
    EXPECT_TRUE(client_.closedByPeer(5s));
}

TEST_F(AgentProtocol, NothingButHelloAndAuthBeforeAuthentication)
{
    start(kAuthConfig);
    auto hello = client_.receiveKind(M::kHello, 5s);
    ASSERT_TRUE(hello.has_value());
    EXPECT_TRUE(hello->hello().auth_required());
    EXPECT_EQ(hello->hello().auth_nonce().size(), 32U);
    proto::Envelope mine;
    mine.mutable_hello()->set_protocol_version(proto::PROTOCOL_VERSION_CURRENT);
    client_.send(mine);
    client_.drive(1.0, 0.0);
    auto reject = client_.receiveKind(M::kReject, 5s);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("authenticated"), std::string::npos);
    // Wrong key: refused and disconnected.
    proto::Envelope auth;
    auth.mutable_auth()->set_operator_name("alice");
    auth.mutable_auth()->set_hmac_sha256(std::string(32, 'x'));
    client_.send(auth);
    auto result = client_.receiveKind(M::kAuthResult, 5s);
    ASSERT_TRUE(result.has_value());
    EXPECT_FALSE(result->auth_result().ok());
    EXPECT_TRUE(client_.closedByPeer(5s));
}

TEST_F(AgentProtocol, CorrectHmacAuthenticates)
{
    start(kAuthConfig);
    ASSERT_TRUE(client_.handshake("alice", kKeyBytes).has_value());
    EXPECT_TRUE(client_.takeControl());
    EXPECT_TRUE(client_.receiveKind(M::kFrameBundle, 10s).has_value());
}

TEST_F(AgentProtocol, ConfigSetIsValidatedAndAtomic)
{
    start();
    ASSERT_TRUE(client_.handshake().has_value());
    ASSERT_TRUE(client_.takeControl());
    proto::Envelope get;
    get.mutable_config_get();
    client_.send(get);
    auto state = client_.receiveKind(M::kConfigState, 5s);
    ASSERT_TRUE(state.has_value());
    bool hasDetector = false;
    for (const auto& d : state->config_state().descriptors()) {
        if (d.name() == "agent.detector") {
            hasDetector = true;
            EXPECT_EQ(d.type(), proto::PARAM_TYPE_ENUM);
            EXPECT_GE(d.choices_size(), 1);
        }
    }
    EXPECT_TRUE(hasDetector);
    const std::uint64_t revision = state->config_state().revision();

    proto::Envelope set;
    set.mutable_config_set()->set_request_id(7);
    auto* good = set.mutable_config_set()->add_values();
    good->set_name("agent.recalibrate");
    good->set_bool_value(true);
    auto* bad = set.mutable_config_set()->add_values();
    bad->set_name("agent.detector");
    bad->set_string_value("no-such-detector");
    auto* unknown = set.mutable_config_set()->add_values();
    unknown->set_name("does.not.exist");
    unknown->set_double_value(1.0);
    client_.send(set);
    auto result = client_.receiveKind(M::kConfigResult, 5s);
    ASSERT_TRUE(result.has_value());
    EXPECT_EQ(result->config_result().request_id(), 7U);
    EXPECT_FALSE(result->config_result().ok());
    EXPECT_EQ(result->config_result().revision(), revision);
    std::set<std::string> names;
    for (const auto& e : result->config_result().errors()) {
        names.insert(e.name());
        EXPECT_FALSE(e.message().empty());
    }
    EXPECT_TRUE(names.count("agent.detector"));
    EXPECT_TRUE(names.count("does.not.exist"));
    EXPECT_FALSE(names.count("agent.recalibrate"));

    proto::Envelope ok;
    ok.mutable_config_set()->set_request_id(8);
    auto* v = ok.mutable_config_set()->add_values();
    v->set_name("agent.recalibrate");
    v->set_bool_value(true);
    client_.send(ok);
    result = client_.receiveKind(M::kConfigResult, 5s);
    ASSERT_TRUE(result.has_value());
    EXPECT_TRUE(result->config_result().ok());
    EXPECT_EQ(result->config_result().revision(), revision + 1);
}

TEST_F(AgentProtocol, ConfigSetFromAWatcherIsRejected)
{
    start();
    ASSERT_TRUE(client_.handshake().has_value());
    proto::Envelope set;
    set.mutable_config_set()->set_request_id(1);
    client_.send(set);
    auto reject = client_.receiveKind(M::kReject, 5s);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("control"), std::string::npos);
}

// The 1 Hz Status says how the detector calibrated: "none" before, the
// lattice's mode once it is ready on the live simulated camera (a clear
// pattern at dusk: matched dot by dot, not degraded), and a thesis
// detector's reference after switching to it.
TEST(AgentStatus, CarriesHowTheDetectorCalibrated)
{
    TempDir dir;
    AgentProcess agent(dir, "sim://demo", "", "");
    ASSERT_GT(agent.port, 0) << agent.process->stderrText();
    Client client;
    ASSERT_TRUE(client.connect(agent.port));
    ASSERT_TRUE(client.handshake().has_value());
    ASSERT_TRUE(client.takeControl());
    // The Status of a ready detector, the Status messages before it checked.
    const auto readyStatus = [&](const std::string& detector) {
        std::optional<proto::Status> ready;
        waitFor([&] {
            auto env = client.receiveKind(M::kStatus, 2s);
            if (!env) {
                return false;
            }
            const proto::Status& st = env->status();
            EXPECT_TRUE(st.has_calibration());
            if (st.detector() == detector && st.detector_ready()) {
                ready = st;
                return true;
            }
            if (!st.detector_ready()) {
                EXPECT_EQ(st.calibration().mode(), "none") << st.calibration().ShortDebugString();
                EXPECT_FALSE(st.calibration().degraded());
            }
            return false;
        }, 60s);
        return ready;
    };
    auto lattice = readyStatus("lattice");
    ASSERT_TRUE(lattice.has_value()) << agent.process->stderrText();
    const proto::DetectorCalibration& c = lattice->calibration();
    EXPECT_TRUE(c.mode() == "spot_lattice" || c.mode() == "rig_lattice") << c.ShortDebugString();
    EXPECT_FALSE(c.degraded());
    EXPECT_EQ(c.pattern_dots(), 400U);
    EXPECT_GT(c.valid_dots(), 200U);
    EXPECT_LE(c.reliable_dots(), c.valid_dots());
    EXPECT_NE(c.summary().find("dot by dot"), std::string::npos) << c.summary();
    // Logged once, with the mode.
    EXPECT_NE(agent.process->stderrText().find("calibrated as " + c.mode()), std::string::npos)
        << agent.process->stderrText();

    proto::Envelope set;
    set.mutable_config_set()->set_request_id(1);
    auto* v = set.mutable_config_set()->add_values();
    v->set_name("agent.detector");
    v->set_string_value("camshift");
    client.send(set);
    auto result = client.receiveKind(M::kConfigResult, 5s);
    ASSERT_TRUE(result.has_value());
    ASSERT_TRUE(result->config_result().ok());
    auto camshift = readyStatus("camshift");
    ASSERT_TRUE(camshift.has_value()) << agent.process->stderrText();
    EXPECT_EQ(camshift->calibration().mode(), "reference");
    EXPECT_EQ(camshift->calibration().pattern_dots(), 0U);
}

TEST(AgentConfigFile, InvalidConfigNamesKeyAndExits)
{
    TempDir dir;
    std::ofstream(dir.file("bad.yaml")) << "safety:\n  deadman_ms: 9999\n";
    Process agent("agent", {agentBinary(), "--config", dir.file("bad.yaml"), "--no-auth"}, dir.path());
    const auto code = agent.wait(20s);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 2);
    EXPECT_NE(agent.stderrText().find("safety.deadman_ms must be an integer in [50, 2000]"), std::string::npos)
        << agent.stderrText();
}

TEST(AgentConfigFile, NoAuthRefusedOnANonLoopbackAddress)
{
    TempDir dir;
    Process agent("agent", {agentBinary(), "--listen", "0.0.0.0:0", "--no-auth", "--source", "sim://demo"}, dir.path());
    const auto code = agent.wait(20s);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 2);
    EXPECT_NE(agent.stderrText().find("loopback"), std::string::npos) << agent.stderrText();
}

}  // namespace
}  // namespace activelight::itest
