// LatestFrameDecoder: decodes off the GUI thread, keeps only the newest frame.
#include "activelight/console/frame_decoder.h"

#include "test_agent.h"

#include <QSignalSpy>
#include <QTest>

#include <gtest/gtest.h>

namespace activelight::console {
namespace {

TEST(LatestFrameDecoder, DecodesBothImages)
{
    LatestFrameDecoder decoder;
    QSignalSpy ready(&decoder, &LatestFrameDecoder::frameReady);
    decoder.submit(std::make_shared<const proto::FrameBundle>(test::makeBundle(3, false)), 42);
    ASSERT_TRUE(QTest::qWaitFor([&] { return ready.count() >= 1; }, 10000));
    auto frame = decoder.take();
    ASSERT_TRUE(frame.has_value());
    EXPECT_EQ(frame->live.size(), QSize(320, 240));
    EXPECT_EQ(frame->subtracted.size(), QSize(320, 240));
    EXPECT_EQ(frame->bundle->frame_index(), 3u);
    EXPECT_EQ(frame->receivedUs, 42);
    EXPECT_FALSE(decoder.take().has_value());
}

TEST(LatestFrameDecoder, KeepsOnlyTheNewestAndCountsTheRest)
{
    LatestFrameDecoder decoder;
    QSignalSpy ready(&decoder, &LatestFrameDecoder::frameReady);
    constexpr int kFrames = 20;
    for (int i = 1; i <= kFrames; ++i) {
        decoder.submit(std::make_shared<const proto::FrameBundle>(test::makeBundle(static_cast<std::uint64_t>(i), false)), i);
    }
    // Every frame is either waiting, decoded and waiting, or dropped; never queued.
    ASSERT_TRUE(QTest::qWaitFor([&] { return decoder.dropped() == kFrames - 1; }, 10000));
    auto frame = decoder.take();
    ASSERT_TRUE(frame.has_value());
    EXPECT_EQ(frame->bundle->frame_index(), static_cast<std::uint64_t>(kFrames));
}

TEST(LatestFrameDecoder, CountsUndecodableJpegs)
{
    LatestFrameDecoder decoder;
    proto::FrameBundle bundle = test::makeBundle(1, false);
    bundle.set_live_jpeg("definitely not a jpeg");
    QSignalSpy ready(&decoder, &LatestFrameDecoder::frameReady);
    decoder.submit(std::make_shared<const proto::FrameBundle>(bundle), 0);
    ASSERT_TRUE(QTest::qWaitFor([&] { return ready.count() >= 1; }, 10000));
    auto frame = decoder.take();
    ASSERT_TRUE(frame.has_value());
    EXPECT_TRUE(frame->live.isNull());
    EXPECT_FALSE(frame->subtracted.isNull());
    EXPECT_EQ(decoder.decodeErrors(), 1u);
}

}  // namespace
}  // namespace activelight::console
