// FrameDecoder and appendFrame: splits at every byte, limits, malformed headers.
#include "activelight/net/framing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

namespace activelight::net {
namespace {

std::string header(std::uint32_t length)
{
    std::string h(4, '\0');
    h[0] = static_cast<char>(length >> 24U);
    h[1] = static_cast<char>((length >> 16U) & 0xFFU);
    h[2] = static_cast<char>((length >> 8U) & 0xFFU);
    h[3] = static_cast<char>(length & 0xFFU);
    return h;
}

std::vector<std::string> drain(FrameDecoder& decoder)
{
    std::vector<std::string> out;
    while (auto payload = decoder.next()) {
        out.push_back(*payload);
    }
    return out;
}

std::vector<std::string> samplePayloads()
{
    std::string binary;
    for (int i = 0; i < 300; ++i) {
        binary.push_back(static_cast<char>(i % 256));
    }
    return {"a", "hello", binary, std::string(1, '\0'), "last message"};
}

TEST(FrameDecoder, AppendFrameWritesBigEndianLengthThenPayload)
{
    std::string out = "x";
    ASSERT_TRUE(appendFrame(out, std::string(258, 'p'), 1024).isOk());
    ASSERT_EQ(out.size(), 1U + 4U + 258U);
    EXPECT_EQ(out.substr(1, 4), header(258));
    EXPECT_EQ(out.substr(5), std::string(258, 'p'));
}

TEST(FrameDecoder, AppendFrameRejectsEmptyAndOversizePayloads)
{
    std::string out;
    EXPECT_FALSE(appendFrame(out, "", 16).isOk());
    const Status oversize = appendFrame(out, std::string(17, 'x'), 16);
    EXPECT_FALSE(oversize.isOk());
    EXPECT_NE(oversize.message().find("16"), std::string::npos) << oversize.message();
    EXPECT_TRUE(out.empty());
    EXPECT_TRUE(appendFrame(out, std::string(16, 'x'), 16).isOk());
}

TEST(FrameDecoder, DecodesStreamSplitAtEverySinglePoint)
{
    const auto payloads = samplePayloads();
    std::string stream;
    for (const auto& p : payloads) {
        ASSERT_TRUE(appendFrame(stream, p, 1024).isOk());
    }
    for (std::size_t split = 0; split <= stream.size(); ++split) {
        FrameDecoder decoder(1024);
        ASSERT_TRUE(decoder.feed(std::string_view(stream).substr(0, split)).isOk());
        ASSERT_TRUE(decoder.feed(std::string_view(stream).substr(split)).isOk());
        EXPECT_EQ(drain(decoder), payloads) << "split at " << split;
        EXPECT_EQ(decoder.partialBytes(), 0U);
    }
}

TEST(FrameDecoder, DecodesStreamFedOneByteAtATime)
{
    const auto payloads = samplePayloads();
    std::string stream;
    for (const auto& p : payloads) {
        ASSERT_TRUE(appendFrame(stream, p, 1024).isOk());
    }
    FrameDecoder decoder(1024);
    std::vector<std::string> got;
    for (const char c : stream) {
        ASSERT_TRUE(decoder.feed(&c, 1).isOk());
        for (auto& p : drain(decoder)) {
            got.push_back(std::move(p));
        }
    }
    EXPECT_EQ(got, payloads);
}

TEST(FrameDecoder, DecodesManyMessagesFromOneRead)
{
    std::string stream;
    std::vector<std::string> payloads;
    for (int i = 0; i < 1000; ++i) {
        payloads.push_back("message " + std::to_string(i));
        ASSERT_TRUE(appendFrame(stream, payloads.back(), 64).isOk());
    }
    FrameDecoder decoder(64);
    ASSERT_TRUE(decoder.feed(stream).isOk());
    EXPECT_EQ(decoder.pendingFrames(), 1000U);
    EXPECT_EQ(drain(decoder), payloads);
    EXPECT_EQ(decoder.pendingFrames(), 0U);
}

TEST(FrameDecoder, RejectsOversizeHeaderBeforeThePayloadArrives)
{
    FrameDecoder decoder(kConsoleToAgentMaxPayload);
    const Status status = decoder.feed(header(kConsoleToAgentMaxPayload + 1));
    ASSERT_FALSE(status.isOk());
    EXPECT_NE(status.message().find("exceeds"), std::string::npos) << status.message();
    EXPECT_TRUE(decoder.failed());
    // Nothing was buffered for the announced payload.
    EXPECT_EQ(decoder.partialBytes(), 0U);
    EXPECT_FALSE(decoder.feed("more").isOk());
    EXPECT_FALSE(decoder.next().has_value());
}

TEST(FrameDecoder, RejectsHugeLengthFromAllOnesHeader)
{
    FrameDecoder decoder(kAgentToConsoleMaxPayload);
    EXPECT_FALSE(decoder.feed(std::string(4, '\xFF')).isOk());
    EXPECT_TRUE(decoder.failed());
    EXPECT_EQ(decoder.partialBytes(), 0U);
}

TEST(FrameDecoder, AcceptsPayloadExactlyAtTheLimit)
{
    std::string stream;
    ASSERT_TRUE(appendFrame(stream, std::string(100, 'z'), 100).isOk());
    FrameDecoder decoder(100);
    ASSERT_TRUE(decoder.feed(stream).isOk());
    EXPECT_EQ(decoder.next(), std::string(100, 'z'));
}

TEST(FrameDecoder, RejectsZeroLengthFrame)
{
    FrameDecoder decoder(1024);
    std::string stream;
    ASSERT_TRUE(appendFrame(stream, "ok", 1024).isOk());
    stream += header(0);
    const Status status = decoder.feed(stream);
    ASSERT_FALSE(status.isOk());
    EXPECT_NE(status.message().find("empty"), std::string::npos) << status.message();
    // The complete frame before the bad header is still delivered.
    EXPECT_EQ(decoder.next(), std::string("ok"));
    EXPECT_TRUE(decoder.failed());
}

TEST(FrameDecoder, RejectsGarbageAsOversizeHeader)
{
    FrameDecoder decoder(kConsoleToAgentMaxPayload);
    // ASCII text read as a length is far beyond 64 KiB.
    EXPECT_FALSE(decoder.feed("GET / HTTP/1.1\r\nHost: rover\r\n\r\n").isOk());
    EXPECT_TRUE(decoder.failed());
    EXPECT_EQ(decoder.pendingFrames(), 0U);
}

TEST(FrameDecoder, ReportsTruncatedFrameAsPartialBytes)
{
    std::string stream;
    ASSERT_TRUE(appendFrame(stream, "0123456789", 1024).isOk());
    FrameDecoder decoder(1024);
    ASSERT_TRUE(decoder.feed(stream.substr(0, 2)).isOk());
    EXPECT_EQ(decoder.partialBytes(), 2U);
    ASSERT_TRUE(decoder.feed(stream.substr(2, 7)).isOk());
    EXPECT_EQ(decoder.partialBytes(), 9U);
    EXPECT_EQ(decoder.pendingFrames(), 0U);
    EXPECT_FALSE(decoder.next().has_value());
    ASSERT_TRUE(decoder.feed(stream.substr(9)).isOk());
    EXPECT_EQ(decoder.partialBytes(), 0U);
    EXPECT_EQ(decoder.next(), std::string("0123456789"));
}

TEST(FrameDecoder, FeedOfNothingIsHarmless)
{
    FrameDecoder decoder(16);
    EXPECT_TRUE(decoder.feed(nullptr, 0).isOk());
    EXPECT_EQ(decoder.partialBytes(), 0U);
    EXPECT_FALSE(decoder.failed());
}

TEST(FrameDecoder, HeaderAloneAllocatesNothingLikeTheAnnouncedPayload)
{
    // A 4-byte header announcing the largest payload must not make the
    // decoder hold megabytes before those bytes arrive.
    FrameDecoder decoder(kAgentToConsoleMaxPayload);
    ASSERT_TRUE(decoder.feed(header(kAgentToConsoleMaxPayload)).isOk());
    EXPECT_EQ(decoder.partialBytes(), 4U);
    EXPECT_LE(decoder.partialCapacity(), 64U);
    ASSERT_TRUE(decoder.feed("abc").isOk());
    EXPECT_EQ(decoder.partialBytes(), 7U);
    EXPECT_LE(decoder.partialCapacity(), 2U * 4096U);
}

TEST(FrameDecoder, PayloadBufferGrowsWithTheBytesThatArrive)
{
    const std::size_t size = kAgentToConsoleMaxPayload - 12345;
    std::string payload(size, '\0');
    for (std::size_t i = 0; i < size; ++i) {
        payload[i] = static_cast<char>((i * 131U) >> 3U);
    }
    std::string stream;
    ASSERT_TRUE(appendFrame(stream, payload, kAgentToConsoleMaxPayload).isOk());

    FrameDecoder decoder(kAgentToConsoleMaxPayload);
    std::size_t pos = 0;
    while (pos < stream.size()) {
        const std::size_t chunk = std::min<std::size_t>(99991, stream.size() - pos);
        ASSERT_TRUE(decoder.feed(std::string_view(stream).substr(pos, chunk)).isOk());
        pos += chunk;
        if (pos < stream.size()) {
            const std::size_t held = decoder.partialBytes() - kFrameHeaderBytes;
            ASSERT_EQ(held, pos - kFrameHeaderBytes);
            // At most twice what arrived (or the first 4 KiB), never beyond the frame.
            EXPECT_LE(decoder.partialCapacity(), std::max<std::size_t>(2 * held, 2 * 4096U)) << "after " << pos;
            EXPECT_LE(decoder.partialCapacity(), size + 64U) << "after " << pos;
        }
    }
    auto frame = decoder.next();
    ASSERT_TRUE(frame.has_value());
    EXPECT_TRUE(*frame == payload);
    // The delivered frame does not carry a doubled buffer.
    EXPECT_LE(frame->capacity(), size + 64U);
    EXPECT_EQ(decoder.partialBytes(), 0U);
}

TEST(FrameDecoder, SmallFrameAllocatesOnlyItsLength)
{
    std::string stream;
    ASSERT_TRUE(appendFrame(stream, std::string(40, 'q'), 1024).isOk());
    FrameDecoder decoder(1024);
    ASSERT_TRUE(decoder.feed(stream.substr(0, 10)).isOk());
    // The first allocation is bounded by the announced length.
    EXPECT_LE(decoder.partialCapacity(), 64U);
    ASSERT_TRUE(decoder.feed(stream.substr(10)).isOk());
    EXPECT_EQ(decoder.next(), std::string(40, 'q'));
}

}  // namespace
}  // namespace activelight::net
