// ObstacleAlert: a detection raises the warning at once, with kind, side and
// distance in the banner; it ends after the hold time; mute stops the alarm.
#include "activelight/console/obstacle_alert.h"
#include "activelight/console/video_view.h"
#include "console_fixture.h"

#include <QCoreApplication>
#include <QDir>

namespace activelight::console::test {
namespace {

using ObstacleAlertTest = ConsoleFixture;

TEST_F(ObstacleAlertTest, DetectionRaisesWarningWithinTheSameFrame)
{
    connectWindow();
    window_->alert()->setHoldMs(300);
    bool activeWhenBundleArrived = false;
    // Connected after the window's own slot, so it runs right after it.
    QObject::connect(window_->connection(), &AgentConnection::frameBundleReceived, window_.get(),
                     [&](std::shared_ptr<const proto::FrameBundle> b) {
                         if (b->detection().obstacle()) {
                             activeWhenBundleArrived = window_->alert()->isActive();
                         }
                     });
    agent_->sendBundle(makeBundle(1, false));
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->framesShown() >= 1; }, kWaitMs));
    EXPECT_FALSE(window_->bannerWarning());

    agent_->sendBundle(makeBundle(2, true));
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->bannerWarning(); }, kWaitMs));
    EXPECT_TRUE(activeWhenBundleArrived);
    EXPECT_TRUE(window_->bannerText().contains(QStringLiteral("POSITIVE")));
    EXPECT_TRUE(window_->bannerText().contains(QStringLiteral("LEFT")));
    EXPECT_TRUE(window_->bannerText().contains(QStringLiteral("2.40 m")));
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->liveView()->lastOverlayStats().regions == 1; }, kWaitMs));
    EXPECT_EQ(window_->liveView()->lastOverlayStats().hazardDots, 3);
    EXPECT_TRUE(window_->alert()->alarmWanted());
    // Kept beside the test binary (in the build tree, wherever the test is
    // run from) for a look at the warning layout.
    EXPECT_TRUE(window_->saveScreenshot(
        QDir(QCoreApplication::applicationDirPath()).filePath(QStringLiteral("console-warning-offscreen.png"))));

    // Clear frames: the warning ends after the hold time.
    agent_->sendBundle(makeBundle(3, false));
    ASSERT_TRUE(QTest::qWaitFor([&] { return !window_->bannerWarning(); }, kWaitMs));
    EXPECT_FALSE(window_->alert()->alarmWanted());
}

TEST_F(ObstacleAlertTest, WarningFlashesAndMuteSilencesTheAlarm)
{
    connectWindow();
    window_->alert()->setHoldMs(60000);
    agent_->sendBundle(makeBundle(1, true));
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->bannerWarning(); }, kWaitMs));
    const bool phase = window_->alert()->flashPhase();
    EXPECT_TRUE(QTest::qWaitFor([&] { return window_->alert()->flashPhase() != phase; }, kWaitMs));
    window_->alert()->setMuted(true);
    EXPECT_FALSE(window_->alert()->alarmWanted());
    EXPECT_TRUE(window_->bannerWarning());  // muting silences, it does not hide
}

TEST(ObstacleMessage, NamesKindSideAndDistance)
{
    proto::Detection d;
    d.set_obstacle(true);
    d.set_kind(proto::OBSTACLE_KIND_NEGATIVE);
    d.set_side("right");
    d.set_has_distance(true);
    d.set_distance_m(1.25f);
    const QString text = obstacleMessage(d);
    EXPECT_TRUE(text.contains(QStringLiteral("NEGATIVE")));
    EXPECT_TRUE(text.contains(QStringLiteral("RIGHT")));
    EXPECT_TRUE(text.contains(QStringLiteral("1.25 m")));
    EXPECT_FALSE(text.contains(QStringLiteral("step")));  // no rule sent: none shown
    d.set_rule("step");
    EXPECT_TRUE(obstacleMessage(d).contains(QStringLiteral("height step")));
    d.set_rule("missing_near");
    EXPECT_TRUE(obstacleMessage(d).contains(QStringLiteral("near dots missing")));
    d.set_rule("some_future_rule");  // from a newer agent: shown as sent
    EXPECT_TRUE(obstacleMessage(d).contains(QStringLiteral("some_future_rule")));
}

}  // namespace
}  // namespace activelight::console::test
