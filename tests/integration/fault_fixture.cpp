// Implementation of the shared fault-test pieces.
#include "fault_fixture.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

namespace activelight::itest {

using namespace std::chrono_literals;
using M = proto::Envelope::MessageCase;

std::string faultConfig(const std::string& extraYaml)
{
    // camshift stays uncalibrated on the featureless test video, so detection
    // never stops the rover behind a fault's back.
    return R"(
detector:
  name: camshift
safety:
  require_detector: false
camera:
  reconnect_min_ms: 100
  reconnect_max_ms: 500
  read_timeout_ms: 1000
  open_timeout_ms: 1000
merlin:
  reconnect_ms: 200
)" + extraYaml;
}

std::string testDriverBinary() { return ACTIVELIGHT_TEST_DRIVER_BIN; }

std::unique_ptr<Process> startCameraServer(const TempDir& dir, int port, const std::string& name)
{
    return std::make_unique<Process>(
        name,
        std::vector<std::string>{"ffmpeg", "-nostdin", "-loglevel", "error", "-re", "-stream_loop", "-1", "-i",
                                 testVideo(), "-c", "copy", "-f", "mpjpeg", "-listen", "1", cameraServerUrl(port)},
        dir.path());
}

std::string cameraServerUrl(int port)
{
    return "http://127.0.0.1:" + std::to_string(port) + "/axis-cgi/mjpg/video.cgi";
}

std::optional<SerialEvent> firstMotionAfter(const std::vector<SerialEvent>& events, std::int64_t fromUs)
{
    for (const auto& e : events) {
        if (e.us >= fromUs && e.type == "drive" && e.speed != 0.0) {
            return e;
        }
    }
    return std::nullopt;
}

std::optional<SerialEvent> firstOfType(const std::vector<SerialEvent>& events, const std::string& type,
                                       std::int64_t fromUs)
{
    for (const auto& e : events) {
        if (e.us >= fromUs && e.type == type) {
            return e;
        }
    }
    return std::nullopt;
}

std::optional<SerialEvent> lastRxBefore(const std::vector<SerialEvent>& events, std::int64_t beforeUs)
{
    std::optional<SerialEvent> last;
    for (const auto& e : events) {
        if (e.us < beforeUs && e.type != "watchdog") {
            last = e;
        }
    }
    return last;
}

void reportMeasured(const std::string& text)
{
    std::printf("[ measured ] %s\n", text.c_str());
    std::fflush(stdout);
}

std::string ms(std::int64_t us)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f ms", static_cast<double>(us) / 1000.0);
    return buf;
}

bool hasReason(const proto::Status& status, proto::StopReason reason)
{
    for (int r : status.drive().stop_reasons()) {
        if (r == reason) {
            return true;
        }
    }
    return false;
}

void AgentFaultTest::SetUp() { ASSERT_FALSE(testVideo().empty()) << "ffmpeg could not make the test video"; }

void AgentFaultTest::startRig(const std::string& source, const std::string& extraYaml,
                              std::vector<std::string> simArgs, std::vector<std::string> agentArgs)
{
    rig_ = std::make_unique<SerialRig>(dir_, std::move(simArgs));
    agent_ = std::make_unique<AgentProcess>(dir_, source.empty() ? testVideo() : source, rig_->agentEnd,
                                            faultConfig(extraYaml), std::move(agentArgs));
    ASSERT_GT(agent_->port, 0) << agentLog();
}

void AgentFaultTest::connectOperator(Client& client, const std::string& key, int port)
{
    ASSERT_TRUE(client.connect(port != 0 ? port : agent_->port));
    ASSERT_TRUE(client.handshake("operator", key).has_value()) << agentLog();
    ASSERT_TRUE(client.takeControl());
    std::optional<proto::Envelope> last;
    ASSERT_TRUE(waitFor([&] {
        auto st = client.receiveKind(M::kStatus, 200ms);
        last = st ? st : last;
        return st && st->status().merlin_link() == proto::LINK_STATE_UP &&
               st->status().camera().state() == proto::LINK_STATE_UP;
    }, 20s)) << (last ? last->status().ShortDebugString() : std::string("no Status")) << "\nagent exit status "
             << agent_->process->wait(std::chrono::milliseconds(0)).value_or(-1) << "\n" << agentLog();
}

bool AgentFaultTest::driveUntil(Client& client, double speed,
                                const std::function<bool(const std::optional<proto::Status>&)>& done,
                                std::chrono::milliseconds timeout)
{
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
        client.drive(speed, 0.0);
        const auto periodEnd = std::chrono::steady_clock::now() + 100ms;
        std::optional<proto::Status> newest;
        while (std::chrono::steady_clock::now() < periodEnd) {
            auto env = client.receive(std::chrono::duration_cast<std::chrono::milliseconds>(
                periodEnd - std::chrono::steady_clock::now()));
            if (env && env->has_status()) {
                newest = env->status();
            } else if (env && env->has_frame_bundle()) {
                lastBundleCaptureUs_ = env->frame_bundle().capture_time_us();
            }
        }
        if (done(newest)) {
            return true;
        }
    }
    return false;
}

void AgentFaultTest::drivePeriods(Client& client, double speed, int periods)
{
    int left = periods;
    driveUntil(client, speed, [&](const std::optional<proto::Status>&) { return --left <= 0; }, 60s);
}

std::optional<std::int64_t> AgentFaultTest::rearmAndDrive(Client& client, double speed)
{
    const std::int64_t rearmUs = systemUs();
    client.drive(0.0, 0.0);
    const bool moved = driveUntil(client, speed, [&](const std::optional<proto::Status>&) {
        return firstMotionAfter(serial(), rearmUs).has_value();
    }, 10s);
    if (!moved) {
        return std::nullopt;
    }
    return rearmUs;
}

bool AgentFaultTest::driveUntilMoving(Client& client, double speed, std::chrono::milliseconds timeout)
{
    return driveUntil(client, speed, [&](const std::optional<proto::Status>& st) {
        if (st && onlyAwaitingCommand(*st)) {
            client.drive(0.0, 0.0);
            return false;
        }
        const auto events = serial();
        const auto it = std::find_if(events.rbegin(), events.rend(),
                                     [](const SerialEvent& e) { return e.type != "watchdog"; });
        return it != events.rend() && it->type == "drive" && it->speed != 0.0;
    }, timeout);
}

void AgentFaultTest::restartSocat()
{
    static int generation = 0;
    const std::string simEnd = dir_.file("c167-tty");
    rig_->socat = std::make_unique<Process>(
        "socat" + std::to_string(++generation),
        std::vector<std::string>{"socat", "pty,raw,echo=0,link=" + rig_->agentEnd, "pty,raw,echo=0,link=" + simEnd},
        dir_.path());
    waitFor([&] { return std::filesystem::exists(rig_->agentEnd) && std::filesystem::exists(simEnd); }, 10s);
}

}  // namespace activelight::itest
