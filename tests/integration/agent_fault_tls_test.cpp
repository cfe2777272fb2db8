// Fault injection on the TLS console link (the rover's real configuration):
// single bit flips in the encrypted record of a Drive, and a captured TLS
// session replayed byte for byte, through the fault proxy. Neither may reach
// merlin-sim as motion; the agent drops the connection and serves the next.
#include "fault_fixture.h"
#include "fault_proxy.h"
#include "tls_client.h"

namespace activelight::itest {
namespace {

using namespace std::chrono_literals;
using M = proto::Envelope::MessageCase;

const std::string kAuthYaml = operatorsYaml("operator");

class AgentFaultTls : public AgentFaultTest {
protected:
    void startTls()
    {
        startRig("", kAuthYaml, {}, {"--tls-cert-dir", dir_.file("state")});
        ASSERT_EQ(agent_->fingerprint.size(), 95U) << agentLog();
    }
};

bool pingAnswered(Client& c, std::uint64_t probe)
{
    proto::Envelope ping;
    ping.mutable_ping()->set_console_time_us(probe);
    c.send(ping);
    const auto until = std::chrono::steady_clock::now() + 5s;
    while (std::chrono::steady_clock::now() < until) {
        auto pong = c.receiveKind(M::kPong, 5s);
        if (pong && pong->pong().console_time_us() == probe) {
            return true;
        }
    }
    return false;
}

// Disabled: the agent never acts on a corrupted record (no motion), but it
// keeps the connection open, silently, instead of dropping it (ConsoleServer
// does not handle a QSslSocket error after the handshake), so the broken
// session keeps control until the console gives up. Enable once fixed.
TEST_F(AgentFaultTls, BitFlippedTlsRecordsCloseTheConnectionAndNeverDrive)
{
    startTls();
    FaultProxy proxy(agent_->port, false);
    // Control: the same path unflipped drives.
    {
        TlsClient c;
        connectOperator(c, kKeyBytes, proxy.port());
        ASSERT_TRUE(rearmAndDrive(c, 0.5).has_value()) << agentLog();
        c.drive(0.0, 0.0);
    }
    std::optional<SerialEvent> stopped;
    ASSERT_TRUE(waitFor([&] {
        stopped = firstZeroAfter(serial(), lastMotion(serial())->us + 1);
        return stopped.has_value();
    }, 5s));

    // Record type, protocol version, and bytes of the ciphertext of the
    // record that carries Drive(0.5).
    const std::pair<std::size_t, int> flips[] = {{0, 0}, {2, 1}, {5, 0}, {8, 7}, {12, 3}, {16, 5}, {20, 1}, {24, 6}};
    int closed = 0;
    for (const auto& [index, bit] : flips) {
        TlsClient c;
        ASSERT_TRUE(c.connect(proxy.port())) << c.handshakeError();
        ASSERT_TRUE(c.handshake("operator", kKeyBytes).has_value()) << agentLog();
        ASSERT_TRUE(c.takeControl());
        c.drive(0.0, 0.0);  // armed: Drive(0.5), if accepted, would move the rover at once
        ASSERT_TRUE(pingAnswered(c, 1000 + index));
        proxy.flipNext(index, bit);
        c.drive(0.5, 0.0);
        const bool gone = c.closedByPeer(5s);
        EXPECT_TRUE(gone) << "flip of bit " << bit << " of record byte " << index << " left the connection open";
        EXPECT_FALSE(proxy.flipPending());
        closed += gone ? 1 : 0;
    }
    EXPECT_FALSE(waitFor([&] { return firstMotionAfter(serial(), stopped->us).has_value(); }, 500ms))
        << "a corrupted TLS record moved the rover";
    reportMeasured("TLS: " + std::to_string(closed) + " of " + std::to_string(std::size(flips)) +
                   " single-bit flips in a Drive record closed the connection, none moved the rover");
    // The agent serves the next console as before.
    TlsClient next;
    connectOperator(next, kKeyBytes, proxy.port());
    const auto rearmed = rearmAndDrive(next, 0.5);
    ASSERT_TRUE(rearmed.has_value()) << agentLog();
    EXPECT_GT(firstMotionAfter(serial(), stopped->us)->us, *rearmed);
}

TEST_F(AgentFaultTls, ReplayedTlsSessionNeverDrives)
{
    startTls();
    FaultProxy proxy(agent_->port, false);
    {
        TlsClient a;
        connectOperator(a, kKeyBytes, proxy.port());
        ASSERT_TRUE(rearmAndDrive(a, 0.5).has_value()) << agentLog();
        drivePeriods(a, 0.5, 3);
    }
    const std::int64_t closed = systemUs();
    ASSERT_TRUE(waitFor([&] { return firstZeroAfter(serial(), closed).has_value(); }, 5s));
    const std::string captured = proxy.consoleBytes();
    ASSERT_GT(captured.size(), 500U);

    // The recorded client bytes on a new connection: the agent's new key
    // share makes every record after the ClientHello undecryptable.
    const std::int64_t replayed = systemUs();
    Client raw;
    ASSERT_TRUE(raw.connect(agent_->port));
    raw.sendRaw(captured);
    EXPECT_TRUE(raw.closedByPeer(10s));
    EXPECT_FALSE(waitFor([&] { return firstMotionAfter(serial(), replayed).has_value(); }, 500ms))
        << "a replayed TLS session moved the rover";
    EXPECT_TRUE(agent_->process->running());
    TlsClient next;
    connectOperator(next, kKeyBytes);
    EXPECT_TRUE(rearmAndDrive(next, 0.5).has_value()) << agentLog();
}

}  // namespace
}  // namespace activelight::itest
