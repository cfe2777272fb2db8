// appendEnvelope/parseEnvelope: round trips through the decoder and parse errors.
#include "activelight/net/framing.h"

#include <gtest/gtest.h>

#include <string>

namespace activelight::net {
namespace {

proto::Envelope pingEnvelope(std::uint64_t sequence)
{
    proto::Envelope envelope;
    envelope.set_sequence(sequence);
    envelope.mutable_ping()->set_console_time_us(1234567890123ULL + sequence);
    return envelope;
}

TEST(Envelope, RoundTripsThroughFramingAtEverySplit)
{
    std::string stream;
    ASSERT_TRUE(appendEnvelope(stream, pingEnvelope(1), kConsoleToAgentMaxPayload).isOk());
    proto::Envelope bundle;
    bundle.set_sequence(2);
    bundle.mutable_frame_bundle()->set_live_jpeg(std::string(5000, '\x7F'));
    bundle.mutable_frame_bundle()->set_width(320);
    ASSERT_TRUE(appendEnvelope(stream, bundle, kAgentToConsoleMaxPayload).isOk());
    for (std::size_t split = 0; split <= stream.size(); split += 7) {
        FrameDecoder decoder(kAgentToConsoleMaxPayload);
        ASSERT_TRUE(decoder.feed(std::string_view(stream).substr(0, split)).isOk());
        ASSERT_TRUE(decoder.feed(std::string_view(stream).substr(split)).isOk());
        auto first = parseEnvelope(decoder.next().value_or(""));
        auto second = parseEnvelope(decoder.next().value_or(""));
        ASSERT_TRUE(first.hasValue()) << first.error();
        ASSERT_TRUE(second.hasValue()) << second.error();
        EXPECT_EQ(first->ping().console_time_us(), 1234567890124ULL);
        EXPECT_EQ(second->sequence(), 2U);
        EXPECT_EQ(second->frame_bundle().live_jpeg().size(), 5000U);
        EXPECT_EQ(second->frame_bundle().width(), 320U);
    }
}

TEST(Envelope, AppendRejectsEnvelopeOverTheDirectionLimit)
{
    proto::Envelope bundle;
    bundle.mutable_frame_bundle()->set_live_jpeg(std::string(kConsoleToAgentMaxPayload, 'j'));
    std::string out;
    const Status status = appendEnvelope(out, bundle, kConsoleToAgentMaxPayload);
    EXPECT_FALSE(status.isOk());
    EXPECT_TRUE(out.empty());
}

TEST(Envelope, AppendRejectsEmptyEnvelope)
{
    std::string out;
    EXPECT_FALSE(appendEnvelope(out, proto::Envelope(), 1024).isOk());
    EXPECT_TRUE(out.empty());
}

TEST(Envelope, ParseRejectsEmptyPayload)
{
    const auto parsed = parseEnvelope("");
    ASSERT_FALSE(parsed.hasValue());
    EXPECT_NE(parsed.error().find("empty"), std::string::npos) << parsed.error();
}

TEST(Envelope, ParseRejectsEnvelopeWithoutMessage)
{
    proto::Envelope envelope;
    envelope.set_sequence(9);
    const auto parsed = parseEnvelope(envelope.SerializeAsString());
    ASSERT_FALSE(parsed.hasValue());
    EXPECT_NE(parsed.error().find("oneof"), std::string::npos) << parsed.error();
}

TEST(Envelope, ParseRejectsTruncatedPayload)
{
    proto::Envelope envelope;
    envelope.mutable_auth()->set_operator_name("operator");
    envelope.mutable_auth()->set_hmac_sha256(std::string(32, 'h'));
    const std::string bytes = envelope.SerializeAsString();
    // The whole message is one length-delimited field (Auth), so every cut
    // lands inside it.
    for (std::size_t cut = 1; cut < bytes.size(); ++cut) {
        EXPECT_FALSE(parseEnvelope(std::string_view(bytes).substr(0, cut)).hasValue()) << "cut at " << cut;
    }
    EXPECT_TRUE(parseEnvelope(bytes).hasValue());
}

TEST(Envelope, ParseRejectsGarbage)
{
    // Field 1 declared length-delimited with a length past the end.
    EXPECT_FALSE(parseEnvelope(std::string("\x0A\xFF\xFF\xFF\x0F", 5)).hasValue());
    // Invalid wire type 7.
    EXPECT_FALSE(parseEnvelope(std::string("\x0F\x01", 2)).hasValue());
    // An unterminated varint.
    EXPECT_FALSE(parseEnvelope(std::string("\x08\xFF\xFF\xFF\xFF\xFF\xFF\xFF\xFF\xFF\xFF", 11)).hasValue());
    EXPECT_FALSE(parseEnvelope("plain text is not an envelope").hasValue());
}

std::string nestedUnknownGroups(int depth)
{
    // Unknown field 1000 as `depth` nested groups around a valid ping.
    const std::string start = "\xC3\x3E";  // (1000 << 3) | 3 as varint
    const std::string end = "\xC4\x3E";    // (1000 << 3) | 4
    std::string bytes;
    for (int i = 0; i < depth; ++i) {
        bytes += start;
    }
    for (int i = 0; i < depth; ++i) {
        bytes += end;
    }
    return bytes + pingEnvelope(3).SerializeAsString();
}

TEST(Envelope, ParseStopsAtTheRecursionLimit)
{
    EXPECT_TRUE(parseEnvelope(nestedUnknownGroups(kEnvelopeRecursionLimit / 2)).hasValue());
    EXPECT_FALSE(parseEnvelope(nestedUnknownGroups(kEnvelopeRecursionLimit * 4)).hasValue());
}

}  // namespace
}  // namespace activelight::net
