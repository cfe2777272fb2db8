// TeleopController through the MainWindow: held keys drive at the fixed rate;
// release, focus loss and a dropped connection stop; the e-stop latches.
#include "activelight/console/teleop_controller.h"
#include "activelight/console/teleop_panel.h"
#include "console_fixture.h"

#include <QPushButton>

namespace activelight::console::test {
namespace {

using Teleop = ConsoleFixture;
using E = proto::Envelope;

// True when no drive command arrives for `ms` milliseconds.
bool drivesStayAt(TestAgent& agent, int count, int ms)
{
    QTest::qWait(ms);
    return agent.count(E::kDrive) == count;
}

TEST_F(Teleop, HeldKeySendsDrivesRepeatedlyAndReleaseStops)
{
    connectWindow();
    takeControl();
    QTest::keyPress(window_.get(), Qt::Key_Up);
    ASSERT_TRUE(QTest::qWaitFor([&] { return drives() >= 3; }, kWaitMs));
    const int soFar = drives();
    // Still held: more commands keep coming without any further key event.
    ASSERT_TRUE(QTest::qWaitFor([&] { return drives() >= soFar + 3; }, kWaitMs));
    const auto all = agent_->all(E::kDrive);
    for (std::size_t i = 1; i < all.size(); ++i) {
        EXPECT_GT(all[i].drive().sequence(), all[i - 1].drive().sequence());
    }
    EXPECT_GT(all.back().drive().speed_mps(), 0.0);
    EXPECT_DOUBLE_EQ(all.back().drive().steering_rad(), 0.0);
    EXPECT_TRUE(all.back().drive().deadman_held());

    const int stopsBefore = stops();
    QTest::keyRelease(window_.get(), Qt::Key_Up);
    ASSERT_TRUE(QTest::qWaitFor([&] { return stops() > stopsBefore; }, kWaitMs));
    EXPECT_FALSE(agent_->all(E::kStop).back().stop().estop());
    EXPECT_FALSE(window_->teleop()->isDriving());
    EXPECT_TRUE(drivesStayAt(*agent_, drives(), 4 * TeleopController::kDriveIntervalMs));
}

TEST_F(Teleop, SteeringKeysAndLimitsShapeTheCommand)
{
    connectWindow();
    takeControl();
    window_->teleop()->setSpeedLimit(0.3);
    window_->teleop()->setSteeringLimit(0.2);
    QTest::keyPress(window_.get(), Qt::Key_S);
    QTest::keyPress(window_.get(), Qt::Key_A);
    ASSERT_TRUE(QTest::qWaitFor([&] {
        const auto all = agent_->all(E::kDrive);
        return !all.empty() && all.back().drive().steering_rad() > 0;
    }, kWaitMs));
    const auto last = agent_->all(E::kDrive).back().drive();
    EXPECT_DOUBLE_EQ(last.speed_mps(), -0.3);
    EXPECT_DOUBLE_EQ(last.steering_rad(), 0.2);
    QTest::keyPress(window_.get(), Qt::Key_Space);  // stop while keys are still down
    EXPECT_FALSE(window_->teleop()->isDriving());
    // Drives sent before the Stop arrive before it (one TCP stream).
    ASSERT_TRUE(QTest::qWaitFor([&] { return stops() >= 1; }, kWaitMs));
    EXPECT_TRUE(drivesStayAt(*agent_, drives(), 4 * TeleopController::kDriveIntervalMs));
}

TEST_F(Teleop, HoldButtonsDriveWhilePressed)
{
    connectWindow();
    takeControl();
    QPushButton* forward = window_->teleopPanel()->holdButton(static_cast<int>(DriveInput::Forward));
    ASSERT_NE(forward, nullptr);
    QTest::mousePress(forward, Qt::LeftButton);
    ASSERT_TRUE(QTest::qWaitFor([&] { return drives() >= 3; }, kWaitMs));
    QTest::mouseRelease(forward, Qt::LeftButton);
    EXPECT_FALSE(window_->teleop()->isDriving());
    ASSERT_TRUE(QTest::qWaitFor([&] { return stops() >= 1; }, kWaitMs));
    EXPECT_TRUE(drivesStayAt(*agent_, drives(), 4 * TeleopController::kDriveIntervalMs));
}

TEST_F(Teleop, FocusLossStopsDriving)
{
    connectWindow();
    takeControl();
    QTest::keyPress(window_.get(), Qt::Key_W);
    ASSERT_TRUE(QTest::qWaitFor([&] { return drives() >= 2; }, kWaitMs));
    QEvent deactivate(QEvent::WindowDeactivate);
    QApplication::sendEvent(window_.get(), &deactivate);
    ASSERT_TRUE(QTest::qWaitFor([&] { return stops() >= 1; }, kWaitMs));
    EXPECT_FALSE(window_->teleop()->isDriving());
    EXPECT_TRUE(drivesStayAt(*agent_, drives(), 4 * TeleopController::kDriveIntervalMs));
}

TEST_F(Teleop, DroppedConnectionStopsAndAStuckKeyDoesNotResume)
{
    connectWindow();
    takeControl();
    QTest::keyPress(window_.get(), Qt::Key_Up);
    ASSERT_TRUE(QTest::qWaitFor([&] { return drives() >= 2; }, kWaitMs));
    agent_->dropClients();
    ASSERT_TRUE(QTest::qWaitFor([&] { return !window_->teleop()->isDriving(); }, kWaitMs));
    // The console reconnects; the key was never released, yet nothing drives.
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->connection()->isReady() && agent_->clientCount() == 1; }, kWaitMs));
    agent_->clearReceived();
    takeControl();
    EXPECT_TRUE(drivesStayAt(*agent_, 0, 4 * TeleopController::kDriveIntervalMs));
    QTest::keyRelease(window_.get(), Qt::Key_Up);
}

TEST_F(Teleop, EstopLatchesUntilReset)
{
    connectWindow();
    takeControl();
    QTest::mouseClick(window_->estopButton(), Qt::LeftButton);
    ASSERT_TRUE(QTest::qWaitFor([&] { return stops() >= 1; }, kWaitMs));
    EXPECT_TRUE(agent_->all(E::kStop).back().stop().estop());
    EXPECT_TRUE(window_->teleop()->isEstopLatched());
    EXPECT_TRUE(window_->estopButton()->text().contains(QStringLiteral("LATCHED")));
    EXPECT_TRUE(window_->resetEstopButton()->isEnabled());

    QTest::keyPress(window_.get(), Qt::Key_Up);
    EXPECT_TRUE(drivesStayAt(*agent_, 0, 4 * TeleopController::kDriveIntervalMs));
    QTest::keyRelease(window_.get(), Qt::Key_Up);

    QTest::mouseClick(window_->resetEstopButton(), Qt::LeftButton);
    ASSERT_TRUE(QTest::qWaitFor([&] { return agent_->count(E::kResetEstop) == 1; }, kWaitMs));
    EXPECT_FALSE(window_->teleop()->isEstopLatched());
    QTest::keyPress(window_.get(), Qt::Key_Up);
    EXPECT_TRUE(QTest::qWaitFor([&] { return drives() >= 1; }, kWaitMs));
    QTest::keyRelease(window_.get(), Qt::Key_Up);
}

TEST_F(Teleop, WatchingOnlyConsoleDoesNotDrive)
{
    connectWindow();
    QTest::keyPress(window_.get(), Qt::Key_Up);
    EXPECT_TRUE(drivesStayAt(*agent_, 0, 4 * TeleopController::kDriveIntervalMs));
    EXPECT_FALSE(window_->teleop()->isDriving());
    QTest::keyRelease(window_.get(), Qt::Key_Up);
}

TEST_F(Teleop, GamepadDrivesOnlyWithDeadmanHeld)
{
    connectWindow();
    takeControl();
    GamepadSample pad;
    pad.connected = true;
    pad.throttle = 0.5;
    pad.steering = -1.0;
    window_->teleop()->setGamepad(pad);
    EXPECT_TRUE(drivesStayAt(*agent_, 0, 3 * TeleopController::kDriveIntervalMs));
    pad.deadman = true;
    window_->teleop()->setGamepad(pad);
    ASSERT_TRUE(QTest::qWaitFor([&] { return drives() >= 2; }, kWaitMs));
    const auto d = agent_->all(E::kDrive).back().drive();
    EXPECT_DOUBLE_EQ(d.speed_mps(), 0.5 * window_->teleop()->speedLimit());
    EXPECT_DOUBLE_EQ(d.steering_rad(), -window_->teleop()->steeringLimit());
    pad.deadman = false;
    window_->teleop()->setGamepad(pad);
    EXPECT_FALSE(window_->teleop()->isDriving());
    ASSERT_TRUE(QTest::qWaitFor([&] { return stops() >= 1; }, kWaitMs));
    EXPECT_TRUE(drivesStayAt(*agent_, drives(), 4 * TeleopController::kDriveIntervalMs));
}

}  // namespace
}  // namespace activelight::console::test
