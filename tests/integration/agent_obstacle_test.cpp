// Integration: a clip rendered by activelight-sim (the rover approaching a
// box) played by the agent with the lattice detector while a console holds
// "forward": the rover drives while the pattern is clear and the drive is
// zero within one frame of the first obstacle detection, measured on the
// serial side.
#include "process_fixture.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

namespace activelight::itest {
namespace {

using namespace std::chrono_literals;
using M = proto::Envelope::MessageCase;

constexpr std::int64_t kSlackUs = 150'000;

TEST(AgentObstacle, ForwardDriveStopsWithinOneFrameOfTheDetection)
{
    TempDir dir;
    // The demo scene with the box close enough to reach the pattern in a few seconds.
    std::ofstream(dir.file("scene.yaml")) << readFile(std::string(ACTIVELIGHT_SOURCE_DIR) +
                                                      "/resources/scenarios/demo.yaml")
                                          << "duration_s: 6\n";
    const std::string render = std::string(ACTIVELIGHT_SIM_BIN) + " render " + dir.file("scene.yaml") + " " +
                               dir.file("clip") + " > " + dir.file("render.log") + " 2>&1";
    ASSERT_EQ(std::system(render.c_str()), 0) << readFile(dir.file("render.log"));

    SerialRig rig(dir);
    // The stop path is under test, not a detector's accuracy: "template" sees
    // this approach clearly (clear pattern first, the box later).
    AgentProcess agent(dir, dir.file("clip"), rig.agentEnd, "camera: {loop: false}\n", {"--detector", "template"});
    ASSERT_GT(agent.port, 0) << agent.process->stderrText();
    Client client;
    ASSERT_TRUE(client.connect(agent.port));
    ASSERT_TRUE(client.handshake().has_value());
    ASSERT_TRUE(client.takeControl());
    client.drive(0.0, 0.0);

    // The operator waits (neutral) until the detector is calibrated, then holds
    // forward for the rest of the clip and never re-arms.
    std::optional<proto::FrameBundle> firstObstacleWhileMoving;
    bool moving = false;
    bool ready = false;
    const auto until = std::chrono::steady_clock::now() + 20s;
    auto lastDrive = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < until && agent.process->running()) {
        if (std::chrono::steady_clock::now() - lastDrive >= 50ms) {
            client.drive(ready ? 0.5 : 0.0, 0.0);
            lastDrive = std::chrono::steady_clock::now();
        }
        auto env = client.receive(20ms);
        if (!env || !env->has_frame_bundle()) {
            continue;
        }
        ready = ready || env->frame_bundle().detection().ready();
        moving = moving || lastMotion(readSerialLog(rig.simLog)).has_value();
        if (moving && env->frame_bundle().detection().obstacle() && !firstObstacleWhileMoving) {
            firstObstacleWhileMoving = env->frame_bundle();
        }
    }
    const auto events = readSerialLog(rig.simLog);
    ASSERT_TRUE(lastMotion(events).has_value()) << "the rover never drove: the detector never saw a clear pattern";
    ASSERT_TRUE(firstObstacleWhileMoving.has_value())
        << "no obstacle detected in the approach to the box\n" << agent.process->stderrText();
    const auto& bundle = *firstObstacleWhileMoving;
    // The stop reaches the C167 before (or as) the bundle leaves for the console.
    const auto zero = firstZeroAfter(events, static_cast<std::int64_t>(bundle.capture_time_us()));
    ASSERT_TRUE(zero.has_value());
    EXPECT_LE(zero->us, static_cast<std::int64_t>(bundle.sent_time_us()) + kSlackUs);
    // Holding forward after the stop never moves the rover again.
    for (const auto& e : events) {
        if (e.us > zero->us) {
            EXPECT_EQ(e.speed, 0.0) << "drove on after the obstacle stop";
        }
    }
}

}  // namespace
}  // namespace activelight::itest
