// Fuzz harness: the length-prefixed frame decoder and the Envelope parser, for
// both directions' payload limits, with the stream fed in random split sizes.
//
// Input: byte 0 selects the direction (bit 0: 0 = console->agent limit,
// 1 = agent->console limit) and seeds the split sizes; the rest is the TCP
// byte stream. Each complete frame and the stream itself go through
// parseEnvelope.
#include "fuzz_support.h"

#include "activelight/net/framing.h"

#include <google/protobuf/stubs/logging.h>

#include <algorithm>
#include <string>
#include <vector>

namespace {

using activelight::fuzz::SplitMix;
namespace net = activelight::net;

struct Decoded {
    std::vector<std::string> frames;
    bool failed = false;
};

// Collects every frame the decoder yields; checks the memory bounds each step:
// bytes held never exceed a frame, and the buffer follows the bytes that
// arrived (at most twice them, or the first 4 KiB), not the announced length.
void drain(net::FrameDecoder& decoder, Decoded& out)
{
    ACTIVELIGHT_FUZZ_CHECK(decoder.partialBytes() <= net::kFrameHeaderBytes + decoder.maxPayload());
    ACTIVELIGHT_FUZZ_CHECK(decoder.partialCapacity() <= std::max<std::size_t>(2 * decoder.partialBytes(), 2 * 4096));
    while (auto frame = decoder.next()) {
        ACTIVELIGHT_FUZZ_CHECK(!frame->empty() && frame->size() <= decoder.maxPayload());
        out.frames.push_back(std::move(*frame));
    }
}

Decoded decodeWhole(std::string_view stream, std::size_t limit)
{
    net::FrameDecoder decoder(limit);
    Decoded out;
    out.failed = !decoder.feed(stream);
    ACTIVELIGHT_FUZZ_CHECK(out.failed == decoder.failed());
    drain(decoder, out);
    return out;
}

Decoded decodeSplit(std::string_view stream, std::size_t limit, SplitMix& rng)
{
    net::FrameDecoder decoder(limit);
    Decoded out;
    std::size_t pos = 0;
    while (pos < stream.size()) {
        const std::size_t chunk = activelight::fuzz::nextChunk(rng, stream.size() - pos);
        const bool ok = static_cast<bool>(decoder.feed(stream.substr(pos, chunk)));
        pos += chunk;
        if (!ok) {
            out.failed = true;
            // A failed decoder must stay failed and accept nothing more.
            ACTIVELIGHT_FUZZ_CHECK(decoder.failed());
            ACTIVELIGHT_FUZZ_CHECK(!decoder.feed(std::string_view("\0\0\0\1x", 5)));
            break;
        }
        drain(decoder, out);
    }
    drain(decoder, out);
    return out;
}

// A payload that parses must serialise back into one that parses again and
// still carries a message.
void checkEnvelope(std::string_view payload)
{
    auto envelope = net::parseEnvelope(payload);
    if (!envelope) {
        ACTIVELIGHT_FUZZ_CHECK(!envelope.error().empty());
        return;
    }
    ACTIVELIGHT_FUZZ_CHECK(envelope->message_case() != activelight::proto::Envelope::MESSAGE_NOT_SET);
    std::string framed;
    if (net::appendEnvelope(framed, *envelope, net::kAgentToConsoleMaxPayload)) {
        net::FrameDecoder decoder(net::kAgentToConsoleMaxPayload);
        ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(decoder.feed(framed)));
        auto again = decoder.next();
        ACTIVELIGHT_FUZZ_CHECK(again.has_value() && !decoder.next());
        auto reparsed = net::parseEnvelope(*again);
        ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(reparsed));
        ACTIVELIGHT_FUZZ_CHECK(reparsed->message_case() == envelope->message_case());
    }
}

void quietProtobufLogging()
{
    // Invalid UTF-8 in string fields makes protobuf log each time; that is
    // expected here and only slows the fuzzer down.
    static const bool once = [] {
        google::protobuf::SetLogHandler([](google::protobuf::LogLevel, const char*, int, const std::string&) {});
        return true;
    }();
    (void)once;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    if (size < 1) {
        return 0;
    }
    quietProtobufLogging();
    const std::size_t limit = (data[0] & 1U) != 0 ? net::kAgentToConsoleMaxPayload : net::kConsoleToAgentMaxPayload;
    const std::string_view stream(reinterpret_cast<const char*>(data + 1), size - 1);

    // Seed the splits from the whole input so every input has its own split pattern.
    std::uint64_t seed = 1469598103934665603ULL;
    for (std::size_t i = 0; i < size; ++i) {
        seed = (seed ^ data[i]) * 1099511628211ULL;
    }
    SplitMix rng(seed);

    const Decoded whole = decodeWhole(stream, limit);
    const Decoded split = decodeSplit(stream, limit, rng);
    // Frame boundaries must not depend on how the bytes arrived.
    ACTIVELIGHT_FUZZ_CHECK(whole.failed == split.failed);
    ACTIVELIGHT_FUZZ_CHECK(whole.frames == split.frames);

    for (const std::string& frame : whole.frames) {
        checkEnvelope(frame);
    }
    if (!stream.empty()) {
        checkEnvelope(stream);
    }
    return 0;
}
