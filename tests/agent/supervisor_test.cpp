// Tests of the safety supervisor's rules on a fake clock.
#include "activelight/agent/supervisor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace activelight::agent {
namespace {

class FakeClock final : public Clock {
public:
    std::int64_t nowUs() const override { return now_; }
    void advanceMs(int ms) { now_ += static_cast<std::int64_t>(ms) * 1000; }

private:
    std::int64_t now_ = 1'000'000;
};

bool has(const DriveOutput& out, StopReason reason)
{
    return std::find(out.reasons.begin(), out.reasons.end(), reason) != out.reasons.end();
}

// A supervisor with every condition healthy and a controlling console.
class SupervisorFixture : public ::testing::Test {
protected:
    SupervisorFixture() : sup_(SupervisorParams{}, clock_)
    {
        sup_.setController(true);
        sup_.setLinkUp(true);
        freshFrame();
    }
    void freshFrame()
    {
        sup_.onFrame(clock_.nowUs());
        sup_.onDetection(true, false);
    }
    DriveOutput driveForward(double speed = 1.0)
    {
        sup_.onDrive(speed, 0.1, true);
        return sup_.evaluate();
    }
    // `ms` of the agent running normally: an evaluation every 20 ms (its tick)
    // with fresh frames, but no drive command.
    DriveOutput runFor(int ms)
    {
        DriveOutput out;
        for (int t = 0; t < ms; t += 20) {
            clock_.advanceMs(std::min(20, ms - t));
            freshFrame();
            out = sup_.evaluate();
        }
        return out;
    }

    FakeClock clock_;
    Supervisor sup_;
};

TEST_F(SupervisorFixture, DrivesWhenEverythingHolds)
{
    const auto out = driveForward(1.0);
    EXPECT_DOUBLE_EQ(out.speedMps, 1.0);
    EXPECT_DOUBLE_EQ(out.steeringRad, 0.1);
    EXPECT_TRUE(out.reasons.empty());
}

TEST_F(SupervisorFixture, LimitsSpeedAndSteering)
{
    sup_.onDrive(100.0, -3.0, true);
    auto out = sup_.evaluate();
    EXPECT_DOUBLE_EQ(out.speedMps, SupervisorParams{}.maxSpeedMps);
    EXPECT_DOUBLE_EQ(out.steeringRad, -SupervisorParams{}.maxSteeringRad);
    sup_.onDrive(-100.0, 0.0, true);
    out = sup_.evaluate();
    EXPECT_DOUBLE_EQ(out.speedMps, -SupervisorParams{}.maxReverseMps);
}

TEST_F(SupervisorFixture, DeadmanZeroesAfterTimeout)
{
    driveForward();
    EXPECT_FALSE(runFor(300).isZero());
    const auto out = runFor(20);
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::Deadman));
    EXPECT_EQ(sup_.stalls(), 0U);
}

TEST_F(SupervisorFixture, AFreezeShorterThanTheDeadmanButLongerThanStallStopNeedsAFreshCommand)
{
    // Frozen 270 ms: the C167's watchdog (250 ms) tripped, the deadman (300
    // ms) did not. The operator held forward throughout; the commands that
    // queued up arrive in a burst when the agent runs again.
    driveForward();
    runFor(100);
    driveForward();
    clock_.advanceMs(270);
    freshFrame();
    auto out = sup_.evaluate();  // first evaluation after the freeze
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::AgentStalled));
    EXPECT_EQ(sup_.stalls(), 1U);
    EXPECT_EQ(sup_.lastStallMs(), 270);
    for (int i = 0; i < 10; ++i) {
        out = driveForward();
        EXPECT_TRUE(out.isZero()) << i;
        out = runFor(20);
    }
    EXPECT_TRUE(has(out, StopReason::AgentStalled));
    sup_.onDrive(0.0, 0.0, true);  // a fresh (neutral) command re-arms
    EXPECT_DOUBLE_EQ(driveForward().speedMps, 1.0);
}

TEST_F(SupervisorFixture, HeldCommandsDeliveredBeforeTheFirstEvaluationAfterAFreezeDoNotDrive)
{
    driveForward();
    clock_.advanceMs(260);
    freshFrame();
    // The queued commands are read before any timer fires.
    sup_.onDrive(1.0, 0.1, true);
    sup_.onDrive(1.0, 0.1, true);
    auto out = sup_.evaluate();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::AgentStalled));
    EXPECT_TRUE(driveForward().isZero());
}

TEST_F(SupervisorFixture, AGapJustBelowStallStopKeepsDriving)
{
    driveForward();
    const int stall = SupervisorParams{}.stallStopMs;
    clock_.advanceMs(stall);
    freshFrame();
    EXPECT_FALSE(driveForward().isZero());
    EXPECT_EQ(sup_.stalls(), 0U);
    clock_.advanceMs(stall + 1);
    freshFrame();
    EXPECT_TRUE(driveForward().isZero());
    EXPECT_EQ(sup_.stalls(), 1U);
}

TEST_F(SupervisorFixture, AStallWhileStoppedIsCountedAndStillNeedsAFreshCommand)
{
    sup_.onStop(false);
    EXPECT_TRUE(sup_.evaluate().isZero());
    clock_.advanceMs(500);
    freshFrame();
    auto out = driveForward();
    EXPECT_TRUE(out.isZero());
    EXPECT_EQ(sup_.stalls(), 1U);
    sup_.onDrive(0.0, 0.0, true);
    EXPECT_DOUBLE_EQ(driveForward().speedMps, 1.0);
}

TEST_F(SupervisorFixture, AC167WatchdogTripNeedsAFreshCommand)
{
    EXPECT_FALSE(sup_.onC167WatchdogTrips(7));  // the first value is the baseline
    EXPECT_FALSE(driveForward().isZero());
    EXPECT_FALSE(sup_.onC167WatchdogTrips(7));
    EXPECT_FALSE(driveForward().isZero());
    EXPECT_TRUE(sup_.onC167WatchdogTrips(8));
    auto out = sup_.evaluate();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::C167Watchdog));
    out = driveForward();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::C167Watchdog));
    sup_.onDrive(0.0, 0.0, true);
    EXPECT_DOUBLE_EQ(driveForward().speedMps, 1.0);
    // A restarted C167 counts from zero again: also a change.
    EXPECT_TRUE(sup_.onC167WatchdogTrips(0));
    EXPECT_TRUE(driveForward().isZero());
}

TEST_F(SupervisorFixture, TheFirstCauseOfAStopIsTheOneShown)
{
    EXPECT_FALSE(sup_.onC167WatchdogTrips(1));
    driveForward();
    sup_.onDetection(true, true);
    EXPECT_TRUE(sup_.evaluate().isZero());
    sup_.onDetection(true, false);
    EXPECT_TRUE(sup_.onC167WatchdogTrips(2));
    const auto out = driveForward();
    EXPECT_TRUE(has(out, StopReason::AwaitingCommand));
    EXPECT_FALSE(has(out, StopReason::C167Watchdog));
}

TEST_F(SupervisorFixture, DeadmanGapNeedsAFreshCommandEvenUnobserved)
{
    // No evaluation during the gap (a frozen agent): the next forward command
    // alone does not restart the rover; a neutral one re-arms it.
    driveForward();
    clock_.advanceMs(400);
    freshFrame();
    auto out = driveForward();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::AwaitingCommand));
    sup_.onDrive(0.0, 0.0, true);
    EXPECT_FALSE(driveForward().isZero());
}

TEST_F(SupervisorFixture, DeadmanReleasedIsZero)
{
    sup_.onDrive(1.0, 0.0, false);
    const auto out = sup_.evaluate();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::Deadman));
}

TEST_F(SupervisorFixture, CameraLossZeroes)
{
    driveForward();
    for (int i = 0; i < 6; ++i) {
        clock_.advanceMs(100);
        sup_.onDrive(1.0, 0.0, true);
    }
    const auto out = sup_.evaluate();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::CameraLost));
}

TEST_F(SupervisorFixture, LinkDownZeroes)
{
    driveForward();
    sup_.setLinkUp(false);
    const auto out = sup_.evaluate();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::LinkDown));
}

TEST_F(SupervisorFixture, ObstacleStopsForwardButAllowsReversing)
{
    driveForward();
    sup_.onDetection(true, true);
    auto out = sup_.evaluate();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::Obstacle));
    sup_.onDrive(-0.5, 0.0, true);
    out = sup_.evaluate();
    EXPECT_DOUBLE_EQ(out.speedMps, -0.5);
}

TEST_F(SupervisorFixture, StaysStoppedUntilReArmedAfterObstacleClears)
{
    driveForward();
    sup_.onDetection(true, true);
    EXPECT_TRUE(sup_.evaluate().isZero());
    // The detection clears but the operator still holds forward: stay stopped.
    sup_.onDetection(true, false);
    auto out = driveForward();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::AwaitingCommand));
    // A neutral command re-arms; the next forward command drives.
    sup_.onDrive(0.0, 0.0, true);
    EXPECT_TRUE(sup_.evaluate().isZero());
    out = driveForward();
    EXPECT_DOUBLE_EQ(out.speedMps, 1.0);
}

TEST_F(SupervisorFixture, EstopLatchesUntilReset)
{
    driveForward();
    sup_.onStop(true);
    auto out = sup_.evaluate();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(out.estopLatched);
    sup_.onDrive(0.0, 0.0, true);
    out = driveForward();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::Estop));
    sup_.resetEstop();
    EXPECT_TRUE(driveForward().isZero());  // reset alone does not start the rover
    sup_.onDrive(0.0, 0.0, true);
    EXPECT_DOUBLE_EQ(driveForward().speedMps, 1.0);
}

TEST_F(SupervisorFixture, OperatorStopNeedsAFreshCommand)
{
    driveForward();
    sup_.onStop(false);
    auto out = driveForward();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::OperatorStop));
    sup_.onDrive(0.0, 0.0, false);
    EXPECT_DOUBLE_EQ(driveForward().speedMps, 1.0);
}

TEST_F(SupervisorFixture, ControllerLossZeroesAndForgetsTheCommand)
{
    driveForward();
    sup_.setController(false);
    auto out = sup_.evaluate();
    EXPECT_TRUE(has(out, StopReason::NoController));
    sup_.setController(true);
    out = sup_.evaluate();
    EXPECT_TRUE(out.isZero());
}

TEST_F(SupervisorFixture, DetectorNotReadyBlocksForwardOnly)
{
    sup_.onDetection(false, false);
    auto out = driveForward();
    EXPECT_TRUE(has(out, StopReason::DetectorNotReady));
    sup_.onDrive(-0.3, 0.0, true);
    out = sup_.evaluate();
    EXPECT_DOUBLE_EQ(out.speedMps, -0.3);
}

TEST_F(SupervisorFixture, UltrasonicGuardsTheirDirection)
{
    sup_.onUltrasonic({-1.0, -1.0, 0.1, -1.0});
    sup_.onDrive(-0.5, 0.0, true);
    auto out = sup_.evaluate();
    EXPECT_TRUE(has(out, StopReason::Obstacle));
    sup_.onDrive(0.5, 0.0, true);  // opposite direction re-arms and is clear
    out = sup_.evaluate();
    EXPECT_DOUBLE_EQ(out.speedMps, 0.5);
}

TEST_F(SupervisorFixture, ShutdownIsFinal)
{
    driveForward();
    sup_.shutdown();
    sup_.onDrive(0.0, 0.0, true);
    const auto out = driveForward();
    EXPECT_TRUE(out.isZero());
    EXPECT_TRUE(has(out, StopReason::Shutdown));
}

TEST_F(SupervisorFixture, NonFiniteCommandIsNeutral)
{
    sup_.onDrive(std::nan(""), 0.0, true);
    EXPECT_TRUE(sup_.evaluate().isZero());
}

TEST(SupervisorParams, ValidateNamesTheKey)
{
    SupervisorParams p;
    p.deadmanMs = 10;
    EXPECT_NE(p.validate().message().find("safety.deadman_ms"), std::string::npos);
    p = SupervisorParams{};
    p.stallStopMs = 10;
    EXPECT_NE(p.validate().message().find("safety.stall_stop_ms must be in [40, 2000], got 10"), std::string::npos);
    EXPECT_TRUE(SupervisorParams{}.validate().isOk());
}

}  // namespace
}  // namespace activelight::agent
