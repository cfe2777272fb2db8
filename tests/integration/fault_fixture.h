// Shared pieces of the agent fault-injection tests: the rig (socat pty pair,
// merlin-sim, agent), an operator that drives at 10 Hz while watching the
// agent's Status, and queries on merlin-sim's timestamped log.
#pragma once

#include "process_fixture.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace activelight::itest {

// Scheduling, pty and loopback allowance on a loaded machine, added to each
// bound (the same allowance as the other agent integration tests).
inline constexpr std::int64_t kSlackUs = 150'000;
// The agent's deadman, camera and C167 watchdog bounds under test (defaults).
inline constexpr std::int64_t kDeadmanUs = 300'000;
inline constexpr std::int64_t kCameraTimeoutUs = 500'000;
inline constexpr std::int64_t kC167WatchdogUs = 250'000;
// The oldest Drive the agent acts on (server.drive_max_age_ms, default).
inline constexpr std::int64_t kDriveMaxAgeUs = 200'000;

// Detection is not under test here: forward motion without a calibrated
// detector, fast camera and serial reconnects.
std::string faultConfig(const std::string& extraYaml = "");

std::string testDriverBinary();

// ffmpeg's own HTTP server streaming the test video as multipart MJPEG on
// 127.0.0.1:port, as an Axis 212 does; and the URL the agent opens.
std::unique_ptr<Process> startCameraServer(const TempDir& dir, int port, const std::string& name);
std::string cameraServerUrl(int port);

// First logged drive with non-zero speed at or after `fromUs`.
std::optional<SerialEvent> firstMotionAfter(const std::vector<SerialEvent>& events, std::int64_t fromUs);
// First event of `type` ("watchdog", "drive", ...) at or after `fromUs`.
std::optional<SerialEvent> firstOfType(const std::vector<SerialEvent>& events, const std::string& type,
                                       std::int64_t fromUs);
// Last packet from the agent (any rx line) before `beforeUs`.
std::optional<SerialEvent> lastRxBefore(const std::vector<SerialEvent>& events, std::int64_t beforeUs);

// One "[ measured ] ..." line on stdout: the figures docs/agent.md quotes.
void reportMeasured(const std::string& text);
std::string ms(std::int64_t us);

bool hasReason(const proto::Status& status, proto::StopReason reason);

class AgentFaultTest : public ::testing::Test {
protected:
    void SetUp() override;

    // socat pty pair + merlin-sim, then the agent on `source` (the test video
    // when empty) with faultConfig(extraYaml).
    void startRig(const std::string& source = "", const std::string& extraYaml = "",
                  std::vector<std::string> simArgs = {}, std::vector<std::string> agentArgs = {});
    // Hello (+ Auth), take control, then wait until link and camera are up.
    // `port` 0 = the agent's own port (else e.g. a proxy in front of it).
    void connectOperator(Client& client, const std::string& key = "", int port = 0);

    // Drive(speed) at 10 Hz, reading what comes back; after each period
    // `done` gets the newest Status of that period (if any). Returns once it
    // holds, false after `timeout`.
    bool driveUntil(Client& client, double speed, const std::function<bool(const std::optional<proto::Status>&)>& done,
                    std::chrono::milliseconds timeout);
    // Drive(speed) at 10 Hz for `periods` periods.
    void drivePeriods(Client& client, double speed, int periods);
    // Neutral (re-arms the supervisor), then forward until merlin-sim logs
    // motion after the neutral was sent; returns when the neutral was sent.
    std::optional<std::int64_t> rearmAndDrive(Client& client, double speed);
    // Holds `speed` until the rover is moving on it: the newest packet
    // merlin-sim logged is a drive with non-zero speed. When a Status says
    // that only a fresh command is missing (on a loaded or instrumented build
    // the agent's stall check or deadman may have stopped it), sends one
    // neutral command first, as an operator would. False after `timeout`.
    bool driveUntilMoving(Client& client, double speed, std::chrono::milliseconds timeout);

    // Newest bundle seen by driveUntil (agent clock, 0 before the first).
    std::uint64_t lastBundleCaptureUs_ = 0;

    std::vector<SerialEvent> serial() const { return readSerialLog(rig_->simLog); }
    void restartSocat();
    std::string agentLog() const { return agent_->process->stderrText(); }

    TempDir dir_;
    std::unique_ptr<SerialRig> rig_;
    std::unique_ptr<AgentProcess> agent_;
};

}  // namespace activelight::itest
