// Fault injection on the rover side, with the real binaries: the agent
// frozen (SIGSTOP), the console process killed, the camera server killed
// and restarted, the serial device removed and re-created, garbage on the
// serial line. Every bound is measured on merlin-sim's timestamped log, and
// every test ends with the same agent process driving again after a fresh
// command.
#include "fault_fixture.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <random>
#include <sstream>
#include <thread>

namespace activelight::itest {
namespace {

using namespace std::chrono_literals;
using M = proto::Envelope::MessageCase;

// merlin-sim checks its watchdog at least every 5 ms; this allows for that
// and for merlin-sim waiting for a CPU on a loaded machine.
constexpr std::int64_t kWatchdogToleranceUs = 100'000;

using AgentFault = AgentFaultTest;

TEST_F(AgentFault, SigstoppedAgentIsStoppedByTheC167WatchdogAndResumesAtZero)
{
    startRig();
    Client op;
    connectOperator(op);
    ASSERT_TRUE(rearmAndDrive(op, 0.5)) << agentLog();
    ASSERT_TRUE(driveUntilMoving(op, 0.5, 10s)) << agentLog();

    const std::int64_t stopped = systemUs();
    agent_->process->signal(SIGSTOP);
    // The operator keeps holding forward; the frozen agent sends nothing.
    std::optional<SerialEvent> trip;
    ASSERT_TRUE(driveUntil(op, 0.5, [&](const auto&) {
        trip = firstOfType(serial(), "watchdog", stopped);
        return trip.has_value();
    }, 10s)) << "merlin-sim's watchdog never tripped";
    auto events = serial();
    const auto last = lastRxBefore(events, trip->us);
    ASSERT_TRUE(last.has_value());
    EXPECT_NE(last->speed, 0.0) << "the rover was not moving when the agent froze";
    // The C167 zeroes the motors by itself 250 ms after the agent's last packet.
    // merlin-sim stamps a packet's log line just after the time its watchdog
    // counts from, so allow the stamping's few microseconds.
    constexpr std::int64_t kLogStampUs = 1000;
    EXPECT_GE(trip->us - last->us, kC167WatchdogUs - kLogStampUs);
    EXPECT_LE(trip->us - last->us, kC167WatchdogUs + kWatchdogToleranceUs);
    EXPECT_LE(trip->us - stopped, kC167WatchdogUs + kSlackUs);
    reportMeasured("SIGSTOP: C167 watchdog " + ms(trip->us - last->us) + " after the last packet, " +
                   ms(trip->us - stopped) + " after SIGSTOP");
    // Frozen longer than the deadman but shorter than the camera timeout, so
    // only the gap in the drive commands tells the agent to stop.
    while (systemUs() < stopped + kDeadmanUs + 100'000) {
        drivePeriods(op, 0.5, 1);
    }

    const std::int64_t resumed = systemUs();
    agent_->process->signal(SIGCONT);
    // Back from the freeze the agent talks to the C167 again, but the buffered
    // and new forward commands must not restart the rover: the output stays
    // zero until the operator sends a fresh (neutral) command.
    ASSERT_TRUE(driveUntil(op, 0.5, [&](const std::optional<proto::Status>& st) {
        return st && onlyAwaitingCommand(*st) && st->merlin_link() == proto::LINK_STATE_UP &&
               firstOfType(serial(), "heartbeat", resumed).has_value();
    }, 15s)) << agentLog();
    drivePeriods(op, 0.5, 5);
    events = serial();
    // Counted from the watchdog's trip, not from SIGSTOP: a packet the agent
    // wrote just before the signal took effect can reach merlin-sim after
    // `stopped` was read, and is then the last one before the trip.
    EXPECT_FALSE(firstMotionAfter(events, trip->us).has_value()) << "drove on commands from before the freeze";
    EXPECT_TRUE(agent_->process->running());
    const auto rearmed = rearmAndDrive(op, 0.5);
    ASSERT_TRUE(rearmed.has_value()) << agentLog();
    EXPECT_GT(firstMotionAfter(serial(), trip->us)->us, *rearmed);
}

TEST_F(AgentFault, FreezeLongerThanTheC167WatchdogButShorterThanTheDeadmanDoesNotResume)
{
    // Frozen for 270 ms: the C167's watchdog (250 ms) trips, the agent's own
    // deadman (300 ms) never sees a gap that long between two Drives, since
    // the operator holds forward and the commands queue up in the socket.
    // Without its stall check the agent would, on waking, send the held
    // forward command again and the C167 would resume.
    startRig();
    Client op;
    connectOperator(op);
    ASSERT_TRUE(rearmAndDrive(op, 0.5)) << agentLog();
    drivePeriods(op, 0.5, 3);
    // The freeze must catch the rover moving: wait until the C167's newest
    // packet is a forward drive (re-armed if something stopped it meanwhile).
    ASSERT_TRUE(driveUntilMoving(op, 0.5, 10s)) << agentLog();

    constexpr std::int64_t kFreezeUs = 265'000;
    // The last Drive before the freeze goes out just before it, so that the
    // gap between Drives the agent sees stays below its 300 ms deadman.
    op.drive(0.5, 0.0);
    std::this_thread::sleep_for(5ms);
    const std::int64_t stopped = systemUs();
    agent_->process->signal(SIGSTOP);
    while (systemUs() < stopped + kFreezeUs) {
        op.drive(0.5, 0.0);
        std::this_thread::sleep_for(std::chrono::microseconds(
            std::clamp<std::int64_t>(stopped + kFreezeUs - systemUs(), 0, 50'000)));
    }
    agent_->process->signal(SIGCONT);
    const std::int64_t resumed = systemUs();
    // The operator goes on holding forward for a second.
    drivePeriods(op, 0.5, 10);
    auto events = serial();
    const auto trip = firstOfType(events, "watchdog", stopped);
    ASSERT_TRUE(trip.has_value()) << "merlin-sim's watchdog did not trip during the freeze";
    const auto lastBefore = lastRxBefore(events, trip->us);
    ASSERT_TRUE(lastBefore.has_value());
    EXPECT_NE(lastBefore->speed, 0.0) << "the rover was not moving when the agent froze";
    const auto firstAfter = std::find_if(events.begin(), events.end(),
                                         [&](const SerialEvent& e) { return e.us > trip->us && e.type != "watchdog"; });
    ASSERT_NE(firstAfter, events.end()) << "the agent sent nothing after the freeze";
    reportMeasured("freeze of " + ms(resumed - stopped) + " (SIGSTOP to SIGCONT): serial silent " +
                   ms(firstAfter->us - lastBefore->us) + ", C167 watchdog " + ms(trip->us - lastBefore->us) +
                   " after the last packet; first packet after it: " + firstAfter->type);
    EXPECT_FALSE(firstMotionAfter(events, trip->us).has_value())
        << "the held forward command restarted the rover after the C167's watchdog tripped\n"
        << agentLog();
    // The console is told it needs a fresh command (AGENT_STALLED, or
    // AWAITING_COMMAND when the agent had not read the last Drive before the
    // freeze and the deadman's gap check came first), and the stall was seen.
    std::optional<proto::Status> held;
    ASSERT_TRUE(driveUntil(op, 0.5, [&](const std::optional<proto::Status>& st) {
        held = st;
        return st && onlyAwaitingCommand(*st);
    }, 10s)) << agentLog();
    reportMeasured("after the freeze the Status says " +
                   proto::StopReason_Name(held->drive().stop_reasons(0)));
    EXPECT_NE(agentLog().find("was not scheduled for"), std::string::npos) << agentLog();
    EXPECT_GE(held->agent_stalls(), 1U);
    const auto rearmed = rearmAndDrive(op, 0.5);
    ASSERT_TRUE(rearmed.has_value()) << agentLog();
    EXPECT_GT(firstMotionAfter(serial(), trip->us)->us, *rearmed);
    EXPECT_TRUE(agent_->process->running());
}

TEST_F(AgentFault, KilledConsoleProcessZeroesTheDrive)
{
    startRig();
    Client watcher;
    ASSERT_TRUE(watcher.connect(agent_->port));
    ASSERT_TRUE(watcher.handshake("watcher").has_value());
    const std::vector<std::string> driverArgs{testDriverBinary(), "--port", std::to_string(agent_->port),
                                              "--speed", "0.5"};
    auto driver = std::make_unique<Process>("driver1", driverArgs, dir_.path());
    ASSERT_TRUE(waitFor([&] { return lastMotion(serial()).has_value() || !driver->running(); }, 20s))
        << driver->stderrText() << agentLog();
    ASSERT_TRUE(lastMotion(serial()).has_value()) << driver->stderrText();

    const std::int64_t killed = systemUs();
    driver->signal(SIGKILL);
    ASSERT_TRUE(driver->wait(5s).has_value());
    std::optional<SerialEvent> zero;
    ASSERT_TRUE(waitFor([&] {
        zero = firstZeroAfter(serial(), killed);
        return zero.has_value();
    }, 10s));
    // Bound: the deadman (300 ms); the agent normally sees the socket close first.
    EXPECT_LE(zero->us - killed, kDeadmanUs + kSlackUs);
    reportMeasured("console SIGKILL: zero drive " + ms(zero->us - killed) + " after the kill");
    // The agent noticed that the console is gone, not only that it fell silent.
    std::optional<proto::Envelope> st;
    ASSERT_TRUE(waitFor([&] {
        st = watcher.receiveKind(M::kStatus, 500ms);
        return st && hasReason(st->status(), proto::STOP_REASON_NO_CONTROLLER);
    }, 10s));
    std::this_thread::sleep_for(300ms);
    EXPECT_FALSE(firstMotionAfter(serial(), zero->us).has_value()) << "moved after its console died";

    // Another console takes over without restarting the agent.
    const std::int64_t second = systemUs();
    auto driver2 = std::make_unique<Process>("driver2", driverArgs, dir_.path());
    EXPECT_TRUE(waitFor([&] { return firstMotionAfter(serial(), second).has_value(); }, 20s))
        << driver2->stderrText();
    EXPECT_TRUE(agent_->process->running());
}

TEST_F(AgentFault, CameraServerRestartNeedsAFreshCommand)
{
    const int port = freeTcpPort();
    auto server = startCameraServer(dir_, port, "ffmpeg1");
    startRig(cameraServerUrl(port));
    Client op;
    connectOperator(op);
    ASSERT_TRUE(rearmAndDrive(op, 0.5)) << agentLog();

    server->signal(SIGKILL);
    server->wait(5s);
    const std::int64_t killed = systemUs();
    std::optional<SerialEvent> zero;
    ASSERT_TRUE(driveUntil(op, 0.5, [&](const auto&) {
        zero = firstZeroAfter(serial(), killed);
        return zero.has_value();
    }, 10s));
    // Bound: the camera timeout (500 ms) from the last frame, which arrived
    // before the kill.
    EXPECT_LE(zero->us - killed, kCameraTimeoutUs + kSlackUs);
    reportMeasured("camera SIGKILL: zero drive " + ms(zero->us - killed) + " after the kill");
    ASSERT_TRUE(driveUntil(op, 0.5, [&](const std::optional<proto::Status>& st) {
        return st && hasReason(*st, proto::STOP_REASON_CAMERA_LOST) &&
               st->camera().state() != proto::LINK_STATE_UP;
    }, 10s));
    drivePeriods(op, 0.5, 5);  // degraded for a while, forward held

    const std::int64_t restarted = systemUs();
    server = startCameraServer(dir_, port, "ffmpeg2");
    // Frames come back; the operator still holds forward and the only thing
    // keeping the rover still is the missing fresh command.
    std::int64_t firstBack = 0;
    ASSERT_TRUE(driveUntil(op, 0.5, [&](const std::optional<proto::Status>& st) {
        if (firstBack == 0 && static_cast<std::int64_t>(lastBundleCaptureUs_) > restarted) {
            firstBack = static_cast<std::int64_t>(lastBundleCaptureUs_);
        }
        return firstBack != 0 && st && onlyAwaitingCommand(*st);
    }, 20s)) << agentLog();
    // Frames are back within a few seconds (agent's capture stamp; the
    // reconnect backoff is at most 500 ms here).
    EXPECT_LE(firstBack - restarted, 5'000'000);
    reportMeasured("camera restart: first frame " + ms(firstBack - restarted) + " after the server restarted");
    drivePeriods(op, 0.5, 5);
    EXPECT_FALSE(firstMotionAfter(serial(), zero->us).has_value())
        << "drove while the camera was degraded or on the held command after it returned";
    const auto rearmed = rearmAndDrive(op, 0.5);
    ASSERT_TRUE(rearmed.has_value()) << agentLog();
    EXPECT_GT(firstMotionAfter(serial(), zero->us)->us, *rearmed);
}

TEST_F(AgentFault, SerialDeviceRemovedAndRecreatedWithoutRestart)
{
    startRig();
    Client op;
    connectOperator(op);
    ASSERT_TRUE(rearmAndDrive(op, 0.5)) << agentLog();

    // socat exits: both pty ends and their symlinks vanish, as an unplugged
    // USB serial adapter does.
    const std::int64_t removed = systemUs();
    rig_->socat->signal(SIGTERM);
    ASSERT_TRUE(rig_->socat->wait(5s).has_value());
    std::optional<SerialEvent> trip;
    ASSERT_TRUE(driveUntil(op, 0.5, [&](const std::optional<proto::Status>& st) {
        trip = firstOfType(serial(), "watchdog", removed);
        return trip && st && st->merlin_link() != proto::LINK_STATE_UP && hasReason(*st, proto::STOP_REASON_LINK_DOWN);
    }, 10s)) << agentLog();
    // Nothing reaches the C167 any more: its own watchdog zeroes the motors.
    EXPECT_LE(trip->us - removed, kC167WatchdogUs + kSlackUs);
    reportMeasured("serial device removed: C167 watchdog " + ms(trip->us - removed) + " after removal");
    drivePeriods(op, 0.5, 5);  // the operator keeps holding forward

    restartSocat();
    ASSERT_TRUE(driveUntil(op, 0.5, [&](const std::optional<proto::Status>& st) {
        return st && st->merlin_link() == proto::LINK_STATE_UP && onlyAwaitingCommand(*st);
    }, 20s)) << agentLog();
    drivePeriods(op, 0.5, 5);
    // From the trip on: a packet already in the pty when socat got the signal
    // may be logged after `removed`.
    EXPECT_FALSE(firstMotionAfter(serial(), trip->us).has_value()) << "drove on the held command after the link returned";
    const std::string log = readFile(rig_->simLog);
    EXPECT_NE(log.find(" closed device"), std::string::npos);
    const auto rearmed = rearmAndDrive(op, 0.5);
    ASSERT_TRUE(rearmed.has_value()) << agentLog();
    EXPECT_GT(firstMotionAfter(serial(), trip->us)->us, *rearmed);
    EXPECT_TRUE(agent_->process->running());
}

// Random bytes, then (by `kind`) the header of a packet that never
// completes (the worst case: it claims the maximum payload), a whole packet
// with a bad CRC, or nothing.
std::string garbageBurst(std::mt19937& rng, int kind)
{
    std::uniform_int_distribution<int> byte(0, 255);
    std::uniform_int_distribution<int> count(1, 40);
    std::string out;
    for (int i = count(rng); i > 0; --i) {
        out.push_back(static_cast<char>(byte(rng)));
    }
    if (kind % 3 == 0) {
        out += std::string("\xA5\x5A\x30\x01\x00", 5);  // sync, length 48, DRIVE, half a sequence
    } else if (kind % 3 == 1) {
        out += std::string("\xA5\x5A\x04\x01\x12\x34\x01\x00\x00\x00\xBE\xEF", 12);  // bad CRC
    }
    return out;
}

// Sequence numbers of the agent's packets as merlin-sim logged them in [fromUs, toUs].
std::vector<std::pair<std::int64_t, long>> loggedSequences(const std::string& log, std::int64_t fromUs, std::int64_t toUs)
{
    std::vector<std::pair<std::int64_t, long>> out;
    std::istringstream lines(log);
    std::string line;
    while (std::getline(lines, line)) {
        const auto seqPos = line.find(" seq=");
        if (line.find(" rx ") == std::string::npos || seqPos == std::string::npos) {
            continue;
        }
        const std::int64_t us = std::stoll(line);
        if (us >= fromUs && us <= toUs) {
            out.emplace_back(us, std::stol(line.substr(seqPos + 5)));
        }
    }
    return out;
}

TEST_F(AgentFault, SerialGarbageBurstsResyncAtTheNextPacket)
{
    startRig();
    Client op;
    connectOperator(op);
    ASSERT_TRUE(rearmAndDrive(op, 0.5)) << agentLog();
    // Bytes written into one pty end come out of the other, between the
    // agent's (or merlin-sim's) own packets.
    const int toSim = ::open(rig_->agentEnd.c_str(), O_WRONLY | O_NOCTTY | O_NONBLOCK);
    const int toAgent = ::open(dir_.file("c167-tty").c_str(), O_WRONLY | O_NOCTTY | O_NONBLOCK);
    ASSERT_GE(toSim, 0);
    ASSERT_GE(toAgent, 0);
    std::mt19937 rng(8);
    std::vector<std::int64_t> bursts;
    bool linkLeftUp = false;
    int period = 0;
    // A burst every half second, so that nothing but the agent's own packets
    // can complete a false header: while stopped (8-byte heartbeats) and
    // while driving (12-byte drives), a header claiming 48 bytes must not
    // swallow the packets behind it.
    const auto inject = [&](const std::optional<proto::Status>& st) {
        linkLeftUp = linkLeftUp || (st && st->merlin_link() != proto::LINK_STATE_UP);
        if (period++ % 5 != 0) {
            return false;
        }
        const int kind = static_cast<int>(bursts.size());
        const std::string a = garbageBurst(rng, kind);
        const std::string b = garbageBurst(rng, kind);
        bursts.push_back(systemUs());
        EXPECT_EQ(::write(toSim, a.data(), a.size()), static_cast<ssize_t>(a.size()));
        EXPECT_EQ(::write(toAgent, b.data(), b.size()), static_cast<ssize_t>(b.size()));
        return false;
    };
    const std::int64_t start = systemUs();
    op.drive(0.0, 0.0);
    drivePeriods(op, 0.0, 2);
    driveUntil(op, 0.0, [&](const auto& st) { return inject(st) || period >= 30; }, 30s);
    const std::int64_t drivingFrom = systemUs();
    driveUntil(op, 0.5, [&](const auto& st) { return inject(st) || period >= 60; }, 30s);
    drivePeriods(op, 0.5, 3);
    const std::int64_t end = systemUs();
    ::close(toSim);
    ::close(toAgent);

    const auto events = serial();
    EXPECT_FALSE(firstOfType(events, "watchdog", start).has_value()) << "garbage starved the C167's watchdog";
    EXPECT_FALSE(linkLeftUp) << "the agent lost the C167's telemetry in the garbage";
    EXPECT_TRUE(firstMotionAfter(events, drivingFrom).has_value());
    const std::string log = readFile(rig_->simLog);
    const auto sequences = loggedSequences(log, start, end);
    ASSERT_GT(sequences.size(), 40U);
    // No packet of the agent was lost: contiguous sequence numbers.
    for (std::size_t i = 1; i < sequences.size(); ++i) {
        EXPECT_EQ(sequences[i].second, (sequences[i - 1].second + 1) % 65536) << "packet lost after garbage";
    }
    // The next packet after each burst is taken without waiting for more
    // bytes: within a send period (50 ms) and the 20 ms inter-byte timeout.
    std::int64_t worst = 0;
    for (const std::int64_t b : bursts) {
        const auto next = std::find_if(sequences.begin(), sequences.end(), [&](const auto& s) { return s.first >= b; });
        ASSERT_NE(next, sequences.end());
        EXPECT_LE(next->first - b, 50'000 + 20'000 + kSlackUs) << "resync waited for later packets";
        worst = std::max(worst, next->first - b);
    }
    // merlin-sim counted what it threw away.
    const auto statsPos = log.rfind(" parser ");
    ASSERT_NE(statsPos, std::string::npos) << "merlin-sim logged no parser counters";
    const std::string stats = log.substr(statsPos, log.find('\n', statsPos) - statsPos);
    EXPECT_EQ(stats.find("garbage=0 "), std::string::npos) << stats;
    EXPECT_EQ(stats.find("crc_errors=0 "), std::string::npos) << stats;
    reportMeasured(std::to_string(bursts.size()) + " garbage bursts: next packet at most " + ms(worst) +
                   " after a burst, none lost; merlin-sim" + stats);
    // The agent still hears the C167 after the garbage.
    int telemetry = 0;
    EXPECT_TRUE(waitFor([&] {
        auto env = op.receive(200ms);
        telemetry += env && env->has_telemetry() ? 1 : 0;
        return telemetry >= 5;
    }, 10s));
    EXPECT_TRUE(agent_->process->running());
}

}  // namespace
}  // namespace activelight::itest
