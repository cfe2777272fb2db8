// VideoView inside the MainWindow: bundles from a loopback agent render into
// both views with their overlays.
#include "activelight/console/frame_decoder.h"
#include "activelight/console/video_view.h"
#include "console_fixture.h"

namespace activelight::console::test {
namespace {

using VideoView = ConsoleFixture;

TEST_F(VideoView, BundlesRenderIntoBothViewsWithOverlays)
{
    connectWindow();
    agent_->sendBundle(makeBundle(7, false));
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->liveView()->hasImage() && window_->subtractedView()->hasImage(); }, kWaitMs));
    EXPECT_EQ(window_->liveView()->imageSize(), QSize(320, 240));
    EXPECT_EQ(window_->subtractedView()->imageSize(), QSize(320, 240));
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->liveView()->lastOverlayStats().detectedDots == 9; }, kWaitMs));
    const OverlayStats& stats = window_->liveView()->lastOverlayStats();
    EXPECT_EQ(stats.referenceDots, 9);
    EXPECT_TRUE(stats.pose);
    EXPECT_EQ(stats.regions, 0);
    EXPECT_EQ(window_->framesShown(), 1u);

    // The image itself is drawn: the live view shows the grey frame, the
    // subtracted view its dark one, away from any overlay.
    const QImage live = window_->liveView()->grab().toImage();
    const QRect r = window_->liveView()->imageRect();
    const QColor liveColour = live.pixelColor(r.left() + r.width() / 8, r.bottom() - r.height() / 8);
    EXPECT_NEAR(liveColour.red(), 120, 12);
    const QImage sub = window_->subtractedView()->grab().toImage();
    const QRect rs = window_->subtractedView()->imageRect();
    EXPECT_LT(sub.pixelColor(rs.left() + rs.width() / 8, rs.bottom() - rs.height() / 8).red(), 30);
    // Aspect ratio kept.
    EXPECT_NEAR(double(r.width()) / r.height(), 320.0 / 240.0, 0.02);
}

TEST_F(VideoView, OverlaysCanBeSwitchedOff)
{
    connectWindow();
    OverlayOptions none{false, false, false, false, false};
    window_->liveView()->setOverlayOptions(none);
    agent_->sendBundle(makeBundle(1, true));
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->liveView()->hasImage(); }, kWaitMs));
    window_->liveView()->grab();  // forces a paint
    const OverlayStats& stats = window_->liveView()->lastOverlayStats();
    EXPECT_EQ(stats.referenceDots, 0);
    EXPECT_EQ(stats.detectedDots, 0);
    EXPECT_EQ(stats.regions, 0);
    EXPECT_FALSE(stats.pose);
    EXPECT_FALSE(stats.label);
}

TEST_F(VideoView, FramesAreCountedAndLostSessionClearsTheViews)
{
    connectWindow();
    for (int i = 1; i <= 5; ++i) {
        agent_->sendBundle(makeBundle(static_cast<std::uint64_t>(i), false));
    }
    ASSERT_TRUE(QTest::qWaitFor([&] { return window_->framesShown() >= 1 && window_->framesShown() + window_->framesDropped() == 5; }, kWaitMs));
    agent_->dropClients();
    ASSERT_TRUE(QTest::qWaitFor([&] { return !window_->liveView()->hasImage(); }, kWaitMs));
    EXPECT_FALSE(window_->subtractedView()->hasImage());
}

}  // namespace
}  // namespace activelight::console::test
