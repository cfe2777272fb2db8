// Integration: the real agent + socat pty + activelight-merlin-sim. Every stop
// rule is measured on the serial side (merlin-sim's timestamped log).
#include "process_fixture.h"

#include <gtest/gtest.h>

#include <csignal>
#include <thread>

namespace activelight::itest {
namespace {

using namespace std::chrono_literals;
using M = proto::Envelope::MessageCase;

// Scheduling and transport allowance on a loaded machine, added to each bound.
constexpr std::int64_t kSlackUs = 150'000;

// Detection is not what these tests are about: forward motion is allowed
// without a calibrated detector.
const char* kConfig = R"(
safety:
  require_detector: false
  ultrasonic_stop_m: 0.3
camera:
  reconnect_min_ms: 100
  reconnect_max_ms: 500
)";

class AgentSafety : public ::testing::Test {
protected:
    void SetUp() override
    {
        ASSERT_FALSE(testVideo().empty()) << "ffmpeg could not make the test video";
    }

    void startAll(std::vector<std::string> simArgs = {}, const std::string& source = "")
    {
        rig_ = std::make_unique<SerialRig>(dir_, simArgs);
        agent_ = std::make_unique<AgentProcess>(dir_, source.empty() ? testVideo() : source, rig_->agentEnd, kConfig);
        ASSERT_GT(agent_->port, 0) << agent_->process->stderrText();
        ASSERT_TRUE(client_.connect(agent_->port));
        ASSERT_TRUE(client_.handshake().has_value());
        ASSERT_TRUE(client_.takeControl());
        // Link up and frames flowing: a Status without LINK_DOWN / CAMERA_LOST.
        ASSERT_TRUE(waitFor([&] {
            auto st = client_.receiveKind(M::kStatus, 200ms);
            return st && st->status().merlin_link() == proto::LINK_STATE_UP &&
                   st->status().camera().state() == proto::LINK_STATE_UP;
        }, 15s)) << agent_->process->stderrText();
    }

    // Drives at 10 Hz for `duration` and returns once the serial side shows motion.
    void driveFor(std::chrono::milliseconds duration, double speed = 0.5)
    {
        client_.drive(0.0, 0.0);  // neutral arms the supervisor
        const auto until = std::chrono::steady_clock::now() + duration;
        while (std::chrono::steady_clock::now() < until) {
            client_.drive(speed, 0.0);
            client_.receive(100ms);
        }
    }

    bool sawMotion() const { return lastMotion(readSerialLog(rig_->simLog)).has_value(); }

    TempDir dir_;
    std::unique_ptr<SerialRig> rig_;
    std::unique_ptr<AgentProcess> agent_;
    Client client_;
};

TEST_F(AgentSafety, DriveCommandsArriveAndTelemetryReturns)
{
    startAll();
    driveFor(600ms, 0.7);
    const auto motion = lastMotion(readSerialLog(rig_->simLog));
    ASSERT_TRUE(motion.has_value());
    EXPECT_NEAR(motion->speed, 0.7, 1e-3);
    auto telemetry = client_.receiveKind(M::kTelemetry, 5s);
    ASSERT_TRUE(telemetry.has_value());
    EXPECT_GT(telemetry->telemetry().battery_v(), 10.0);
    EXPECT_EQ(telemetry->telemetry().ultrasonic_m_size(), 4);
}

TEST_F(AgentSafety, DeadmanZeroesWithin300ms)
{
    startAll();
    driveFor(500ms);
    const std::int64_t lastSent = systemUs();
    ASSERT_TRUE(sawMotion());
    std::this_thread::sleep_for(800ms);
    const auto zero = firstZeroAfter(readSerialLog(rig_->simLog), lastSent);
    ASSERT_TRUE(zero.has_value());
    EXPECT_LE(zero->us - lastSent, 300'000 + kSlackUs);
}

TEST_F(AgentSafety, EstopZeroesAndLatchesUntilReset)
{
    startAll();
    driveFor(400ms);
    proto::Envelope stop;
    stop.mutable_stop()->set_estop(true);
    const std::int64_t sent = systemUs();
    client_.send(stop);
    // Keep commanding forward: the latch must hold.
    for (int i = 0; i < 5; ++i) {
        client_.drive(0.5, 0.0);
        client_.receive(100ms);
    }
    const auto events = readSerialLog(rig_->simLog);
    const auto zero = firstZeroAfter(events, sent);
    ASSERT_TRUE(zero.has_value());
    EXPECT_LE(zero->us - sent, kSlackUs);
    for (const auto& e : events) {
        if (e.us > zero->us) {
            EXPECT_EQ(e.speed, 0.0) << "moved while e-stop latched";
        }
    }
    auto st = client_.receiveKind(M::kStatus, 3s);
    ASSERT_TRUE(st.has_value());
    EXPECT_TRUE(st->status().drive().estop_latched());
    proto::Envelope reset;
    reset.mutable_reset_estop();
    client_.send(reset);
    const std::int64_t afterReset = systemUs();
    driveFor(400ms);
    const auto motion = lastMotion(readSerialLog(rig_->simLog));
    ASSERT_TRUE(motion.has_value());
    EXPECT_GT(motion->us, afterReset);
}

TEST_F(AgentSafety, LinkLossZeroesWithinTelemetryTimeout)
{
    startAll();
    driveFor(400ms);
    // The C167's transmit line goes quiet; it still hears the agent.
    rig_->sim->signal(SIGUSR1);
    const std::int64_t muted = systemUs();
    // Keep asking to drive until the zero shows up in the C167's log (or a
    // generous deadline passes on a loaded machine); the bound is checked on
    // the log's timestamps, not on how long this loop ran.
    std::optional<SerialEvent> zero;
    for (int i = 0; i < 50 && !zero; ++i) {
        client_.drive(0.5, 0.0);
        client_.receive(100ms);
        if (i >= 9) {
            zero = firstZeroAfter(readSerialLog(rig_->simLog), muted);
        }
    }
    ASSERT_TRUE(zero.has_value());
    EXPECT_LE(zero->us - muted, 500'000 + kSlackUs);
    // The loop above reads one message per period, so Statuses built before
    // the zero can still be queued: take the first one the agent built after
    // merlin-sim logged the zero (both stamps are the system clock). By then
    // the agent had written the zero, so it had seen the link go down.
    std::optional<proto::Envelope> st;
    ASSERT_TRUE(waitFor([&] {
        st = client_.receiveKind(M::kStatus, 1s);
        return st && static_cast<std::int64_t>(st->status().agent_time_us()) >= zero->us;
    }, 10s));
    EXPECT_NE(st->status().merlin_link(), proto::LINK_STATE_UP);
    bool linkDown = false;
    for (int r : st->status().drive().stop_reasons()) {
        linkDown = linkDown || r == proto::STOP_REASON_LINK_DOWN;
    }
    EXPECT_TRUE(linkDown) << st->status().ShortDebugString();
}

TEST_F(AgentSafety, UltrasonicObstacleStopsForwardButNotReverse)
{
    startAll({"--ultrasonic", "0.2", "-1", "-1", "-1"});
    driveFor(500ms, 0.5);
    EXPECT_FALSE(sawMotion()) << "drove forward towards a 0.2 m echo";
    auto st = client_.receiveKind(M::kStatus, 3s);
    ASSERT_TRUE(st.has_value());
    bool obstacle = false;
    for (int r : st->status().drive().stop_reasons()) {
        obstacle = obstacle || r == proto::STOP_REASON_OBSTACLE;
    }
    EXPECT_TRUE(obstacle);
    driveFor(500ms, -0.4);
    const auto motion = lastMotion(readSerialLog(rig_->simLog));
    ASSERT_TRUE(motion.has_value());
    EXPECT_NEAR(motion->speed, -0.4, 1e-3);
}

TEST_F(AgentSafety, GarbageOnTheSerialLineIsSurvived)
{
    startAll({"--noise"});
    int telemetry = 0;
    waitFor([&] {
        auto env = client_.receive(200ms);
        telemetry += env && env->has_telemetry() ? 1 : 0;
        return telemetry >= 10;
    }, 10s);
    EXPECT_GE(telemetry, 10);
    driveFor(400ms);
    EXPECT_TRUE(sawMotion());
}

TEST_F(AgentSafety, SecondConsoleCannotDrive)
{
    startAll();
    Client other;
    ASSERT_TRUE(other.connect(agent_->port));
    ASSERT_TRUE(other.handshake("intruder").has_value());
    EXPECT_FALSE(other.takeControl(false));
    for (int i = 0; i < 5; ++i) {
        other.drive(0.9, 0.0);
        client_.drive(0.0, 0.0);
        std::this_thread::sleep_for(100ms);
    }
    auto reject = other.receiveKind(M::kReject, 3s);
    ASSERT_TRUE(reject.has_value());
    EXPECT_NE(reject->reject().reason().find("control"), std::string::npos);
    for (const auto& e : readSerialLog(rig_->simLog)) {
        EXPECT_NE(e.speed, 0.9) << "a watching console drove the rover";
    }
}

TEST_F(AgentSafety, SigtermZeroesTheDrive)
{
    startAll();
    driveFor(400ms);
    ASSERT_TRUE(sawMotion());
    // Keep commanding while the agent shuts down.
    client_.drive(0.5, 0.0);
    const std::int64_t term = systemUs();
    agent_->process->signal(SIGTERM);
    const auto code = agent_->process->wait(10s);
    ASSERT_TRUE(code.has_value());
    EXPECT_EQ(*code, 0);
    std::this_thread::sleep_for(100ms);
    const auto events = readSerialLog(rig_->simLog);
    ASSERT_FALSE(events.empty());
    // The agent's last word to the C167 is a zero command (not the watchdog).
    const SerialEvent* lastRx = nullptr;
    for (const auto& e : events) {
        if (e.type != "watchdog") {
            lastRx = &e;
        }
    }
    ASSERT_NE(lastRx, nullptr);
    EXPECT_EQ(lastRx->speed, 0.0);
    EXPECT_GE(lastRx->us, term - 100'000);
}

}  // namespace
}  // namespace activelight::itest
