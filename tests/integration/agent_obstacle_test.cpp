// Integration: the agent's live simulated camera (sim://demo: the rover on a
// road at dusk, a box 6 m ahead) with the template detector while a console
// holds "forward": the rover drives while the pattern is clear and the drive
// is zero within one frame of the first obstacle detection, measured on the
// serial side.
//
// The rover in the live scene moves only as merlin-sim's wheels report, so
// it stands in front of a clear pattern until the detector is calibrated and
// the operator drives, however many frames that takes in this build (a clip
// played in real time would run on towards the box meanwhile); the box then
// comes into the pattern because the rover drives towards it.
#include "process_fixture.h"

#include <gtest/gtest.h>

#include <cstdio>

namespace activelight::itest {
namespace {

using namespace std::chrono_literals;

constexpr std::int64_t kObstacleSlackUs = 150'000;
// Bundles watched after the first obstacle detection while holding forward.
constexpr int kBundlesAfterTheStop = 20;

// The newest packet merlin-sim logged before `us` is a drive with non-zero speed.
bool movingAt(const std::vector<SerialEvent>& events, std::int64_t us)
{
    std::optional<SerialEvent> last;
    for (const auto& e : events) {
        if (e.us < us && e.type != "watchdog") {
            last = e;
        }
    }
    return last && last->type == "drive" && last->speed != 0.0;
}

TEST(AgentObstacle, ForwardDriveStopsWithinOneFrameOfTheDetection)
{
    TempDir dir;
    SerialRig rig(dir);
    // The stop path is under test, not a detector's accuracy: "template" sees
    // this approach clearly (clear pattern first, the box later).
    AgentProcess agent(dir, "sim://demo", rig.agentEnd, "camera: {fps: 10}\n", {"--detector", "template"});
    ASSERT_GT(agent.port, 0) << agent.process->stderrText();
    Client client;
    ASSERT_TRUE(client.connect(agent.port));
    ASSERT_TRUE(client.handshake().has_value());
    ASSERT_TRUE(client.takeControl());
    client.drive(0.0, 0.0);

    // The operator waits (neutral) until the detector is calibrated, then holds
    // forward. Until the first obstacle detection it re-arms (one neutral
    // command) whenever the Status says that only a fresh command is missing:
    // on a loaded or instrumented build the agent's stall check, deadman or
    // camera timeout can stop the rover before it reaches the box. After the
    // detection it holds forward and never re-arms. The deadline only ends a
    // run whose rover never reaches the box.
    std::optional<proto::FrameBundle> firstObstacleWhileMoving;
    int bundlesAfter = 0;
    bool ready = false;
    const auto until = std::chrono::steady_clock::now() + 90s;
    auto lastDrive = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < until && agent.process->running() &&
           bundlesAfter < kBundlesAfterTheStop) {
        if (std::chrono::steady_clock::now() - lastDrive >= 50ms) {
            client.drive(ready ? 0.5 : 0.0, 0.0);
            lastDrive = std::chrono::steady_clock::now();
        }
        auto env = client.receive(20ms);
        if (env && env->has_status() && ready && !firstObstacleWhileMoving &&
            onlyAwaitingCommand(env->status())) {
            client.drive(0.0, 0.0);
            lastDrive = std::chrono::steady_clock::now();
            continue;
        }
        if (!env || !env->has_frame_bundle()) {
            continue;
        }
        if (firstObstacleWhileMoving) {
            ++bundlesAfter;
            continue;
        }
        const proto::FrameBundle& bundle = env->frame_bundle();
        ready = ready || bundle.detection().ready();
        if (bundle.detection().obstacle() &&
            movingAt(readSerialLog(rig.simLog), static_cast<std::int64_t>(bundle.capture_time_us()))) {
            firstObstacleWhileMoving = bundle;
        }
    }
    const auto events = readSerialLog(rig.simLog);
    ASSERT_TRUE(ready) << "the detector never calibrated\n" << agent.process->stderrText();
    ASSERT_TRUE(lastMotion(events).has_value()) << "the rover never drove\n" << agent.process->stderrText();
    ASSERT_TRUE(firstObstacleWhileMoving.has_value())
        << "no obstacle detected in the approach to the box\n" << agent.process->stderrText();
    EXPECT_EQ(bundlesAfter, kBundlesAfterTheStop) << agent.process->stderrText();
    const auto& bundle = *firstObstacleWhileMoving;
    // The stop reaches the C167 before (or as) the bundle leaves for the console.
    const auto zero = firstZeroAfter(events, static_cast<std::int64_t>(bundle.capture_time_us()));
    ASSERT_TRUE(zero.has_value());
    EXPECT_LE(zero->us, static_cast<std::int64_t>(bundle.sent_time_us()) + kObstacleSlackUs);
    std::printf("[ measured ] obstacle in frame %llu: zero on the serial line %.1f ms after its capture, "
                "%.1f ms after the bundle was sent\n",
                static_cast<unsigned long long>(bundle.frame_index()),
                static_cast<double>(zero->us - static_cast<std::int64_t>(bundle.capture_time_us())) / 1000.0,
                static_cast<double>(zero->us - static_cast<std::int64_t>(bundle.sent_time_us())) / 1000.0);
    // Holding forward after the stop never moves the rover again.
    for (const auto& e : events) {
        if (e.us > zero->us) {
            EXPECT_EQ(e.speed, 0.0) << "drove on after the obstacle stop";
        }
    }
}

}  // namespace
}  // namespace activelight::itest
