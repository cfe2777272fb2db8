// Integration: the real ffmpeg serving MJPEG over HTTP -> agent -> test
// console; camera loss and recovery; recording survives SIGKILL.
#include "process_fixture.h"

#include "activelight/media/clip.h"

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <thread>

namespace activelight::itest {
namespace {

using namespace std::chrono_literals;
using M = proto::Envelope::MessageCase;

constexpr std::int64_t kSlackUs = 150'000;

const char* kConfig = R"(
safety:
  require_detector: false
camera:
  reconnect_min_ms: 100
  reconnect_max_ms: 500
  read_timeout_ms: 1000
  open_timeout_ms: 1000
)";

// ffmpeg's own HTTP server streaming the test video as multipart MJPEG, as an Axis 212 does.
std::unique_ptr<Process> startMjpegServer(const TempDir& dir, int port, const std::string& name)
{
    return std::make_unique<Process>(
        name,
        std::vector<std::string>{"ffmpeg", "-nostdin", "-loglevel", "error", "-re", "-stream_loop", "-1", "-i",
                                 testVideo(), "-c", "copy", "-f", "mpjpeg", "-listen", "1",
                                 "http://127.0.0.1:" + std::to_string(port) + "/axis-cgi/mjpg/video.cgi"},
        dir.path());
}

std::string cameraUrl(int port)
{
    return "http://127.0.0.1:" + std::to_string(port) + "/axis-cgi/mjpg/video.cgi";
}

int countBundles(Client& client, int wanted, std::chrono::milliseconds timeout, std::uint64_t* lastCaptureUs = nullptr)
{
    int bundles = 0;
    waitFor([&] {
        auto env = client.receive(100ms);
        if (env && env->has_frame_bundle()) {
            ++bundles;
            EXPECT_FALSE(env->frame_bundle().live_jpeg().empty());
            EXPECT_EQ(env->frame_bundle().width(), 320U);
            EXPECT_EQ(env->frame_bundle().height(), 240U);
            if (lastCaptureUs != nullptr) {
                *lastCaptureUs = env->frame_bundle().capture_time_us();
            }
        }
        return bundles >= wanted;
    }, timeout);
    return bundles;
}

TEST(AgentCamera, HttpMjpegBundlesReachTheConsole)
{
    ASSERT_FALSE(testVideo().empty());
    TempDir dir;
    const int port = freeTcpPort();
    auto server = startMjpegServer(dir, port, "ffmpeg");
    AgentProcess agent(dir, cameraUrl(port), "", kConfig);
    ASSERT_GT(agent.port, 0) << agent.process->stderrText();
    Client client;
    ASSERT_TRUE(client.connect(agent.port));
    ASSERT_TRUE(client.handshake().has_value());
    EXPECT_GE(countBundles(client, 10, 20s), 10) << agent.process->stderrText();
    auto st = client.receiveKind(M::kStatus, 3s);
    ASSERT_TRUE(st.has_value());
    EXPECT_EQ(st->status().camera().state(), proto::LINK_STATE_UP);
    // The VAPIX query an Axis 212 needs is added from the camera settings.
    EXPECT_EQ(st->status().camera().source(),
              cameraUrl(port) + "?resolution=320x240&fps=5&compression=30&color=1&colorlevel=100");
}

TEST(AgentCamera, CameraLossZeroesDriveAndFramesReturnAfterRestart)
{
    ASSERT_FALSE(testVideo().empty());
    TempDir dir;
    SerialRig rig(dir);
    const int port = freeTcpPort();
    auto server = startMjpegServer(dir, port, "ffmpeg1");
    AgentProcess agent(dir, cameraUrl(port), rig.agentEnd, kConfig);
    ASSERT_GT(agent.port, 0) << agent.process->stderrText();
    Client client;
    ASSERT_TRUE(client.connect(agent.port));
    ASSERT_TRUE(client.handshake().has_value());
    ASSERT_TRUE(client.takeControl());
    ASSERT_GE(countBundles(client, 3, 20s), 3);
    client.drive(0.0, 0.0);
    for (int i = 0; i < 5; ++i) {
        client.drive(0.5, 0.0);
        client.receive(100ms);
    }
    ASSERT_TRUE(lastMotion(readSerialLog(rig.simLog)).has_value()) << agent.process->stderrText();

    // The camera dies; the operator keeps driving.
    server->signal(SIGKILL);
    server->wait(5s);
    const std::int64_t killed = systemUs();
    // Keep driving until the zero is in the C167's log (generous deadline on
    // a loaded machine); the bound is checked on the log's timestamps.
    std::optional<SerialEvent> zero;
    for (int i = 0; i < 50 && !zero; ++i) {
        client.drive(0.5, 0.0);
        client.receive(100ms);
        if (i >= 9) {
            zero = firstZeroAfter(readSerialLog(rig.simLog), killed);
        }
    }
    ASSERT_TRUE(zero.has_value());
    // Bound: 500 ms from the last frame (at most one frame period before the kill).
    EXPECT_LE(zero->us - killed, 500'000 + kSlackUs);

    server = startMjpegServer(dir, port, "ffmpeg2");
    const std::int64_t restarted = systemUs();
    std::uint64_t captureUs = 0;
    EXPECT_GE(countBundles(client, 1, 10s, &captureUs), 1);
    EXPECT_LE(static_cast<std::int64_t>(captureUs) - restarted, 3'000'000);
}

TEST(AgentCamera, RecordingIsReadableAfterSigkill)
{
    ASSERT_FALSE(testVideo().empty());
    TempDir dir;
    AgentProcess agent(dir, testVideo(), "", kConfig, {"--record-dir", dir.file("rec")});
    ASSERT_GT(agent.port, 0) << agent.process->stderrText();
    Client client;
    ASSERT_TRUE(client.connect(agent.port));
    ASSERT_TRUE(client.handshake().has_value());
    ASSERT_TRUE(client.takeControl());
    proto::Envelope start;
    start.mutable_record_start()->set_name("clip1");
    client.send(start);
    auto state = client.receiveKind(M::kRecordState, 5s);
    ASSERT_TRUE(state.has_value());
    EXPECT_TRUE(state->record_state().recording()) << state->record_state().error();
    countBundles(client, 30, 20s);
    agent.process->signal(SIGKILL);
    agent.process->wait(5s);
    const std::string clipDir = dir.file("rec/clip1");
    auto reader = media::ClipReader::open(clipDir);
    ASSERT_TRUE(reader) << reader.error();
    int frames = 0;
    std::string jpeg;
    while (true) {
        auto got = (*reader)->nextJpeg(jpeg);
        if (!got || !*got) {
            break;
        }
        ++frames;
    }
    // 10 fps for >= 3 s: everything but the last second is there.
    EXPECT_GE(frames, 10);
    const std::string csv = readFile(clipDir + "/detections.csv");
    EXPECT_EQ(csv.rfind("frame,t_s,capture_time_us,detector", 0), 0U);
    EXPECT_GE(std::count(csv.begin(), csv.end(), '\n'), frames);
}

}  // namespace
}  // namespace activelight::itest
