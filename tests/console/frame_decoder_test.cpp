// LatestFrameDecoder: decodes off the GUI thread, keeps only the newest frame.
#include "activelight/console/frame_decoder.h"

#include "test_agent.h"

#include <QSignalSpy>
#include <QTest>

#include <optional>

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
    // The one left may still be waiting for the decoding thread.
    std::optional<DecodedFrame> frame;
    ASSERT_TRUE(QTest::qWaitFor([&] {
        frame = decoder.take();
        return frame.has_value();
    }, 10000));
    EXPECT_EQ(decoder.dropped(), kFrames - 1);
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

TEST(LatestFrameDecoder, RefusesJpegsAnnouncingHugeImages)
{
    // Patch the start-of-frame header of a small JPEG to announce 60000 x 60000.
    std::string jpeg = test::makeJpeg(16, 16, QColor(200, 0, 0));
    const auto sof = jpeg.find("\xFF\xC0");
    ASSERT_NE(sof, std::string::npos);
    for (std::size_t i : {sof + 5, sof + 7}) {
        jpeg[i] = static_cast<char>(0xEA);
        jpeg[i + 1] = static_cast<char>(0x60);
    }
    proto::FrameBundle bundle = test::makeBundle(1, false);
    bundle.set_live_jpeg(jpeg);
    LatestFrameDecoder decoder;
    QSignalSpy ready(&decoder, &LatestFrameDecoder::frameReady);
    decoder.submit(std::make_shared<const proto::FrameBundle>(bundle), 0);
    ASSERT_TRUE(QTest::qWaitFor([&] { return ready.count() >= 1; }, 10000));
    auto frame = decoder.take();
    ASSERT_TRUE(frame.has_value());
    EXPECT_TRUE(frame->live.isNull());
    EXPECT_EQ(decoder.decodeErrors(), 1u);
}

}  // namespace
}  // namespace activelight::console
