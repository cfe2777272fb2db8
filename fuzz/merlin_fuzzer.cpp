// Fuzz harness: the MERLIN serial packet parser (resynchronisation after
// garbage, bad lengths and CRC errors) and the drive/telemetry payload codecs.
//
// Input: the raw serial byte stream. It is parsed once in one piece and once
// in random splits (seeded from the input) with an inter-byte timeout
// (abandonPartial) at the end; both must yield the same packets and counters.
#include "fuzz_support.h"

#include "activelight/agent/merlin/protocol.h"

#include <cmath>
#include <string>
#include <vector>

namespace {

namespace merlin = activelight::agent::merlin;
using activelight::fuzz::SplitMix;

bool samePacket(const merlin::Packet& a, const merlin::Packet& b)
{
    return a.type == b.type && a.sequence == b.sequence && a.payload == b.payload;
}

bool sameStats(const merlin::ParserStats& a, const merlin::ParserStats& b)
{
    return a.packets == b.packets && a.garbageBytes == b.garbageBytes && a.crcErrors == b.crcErrors &&
           a.badLength == b.badLength && a.unknownType == b.unknownType;
}

void append(std::vector<merlin::Packet>& out, std::vector<merlin::Packet> more)
{
    for (auto& p : more) {
        out.push_back(std::move(p));
    }
}

// Decoding is a pure function of the wire bytes: re-encoding a decoded payload
// and decoding it again gives the same values (the codecs quantise once).
void checkPayloadCodecs(const merlin::Packet& packet)
{
    if (auto drive = merlin::decodeDrivePayload(packet.payload)) {
        ACTIVELIGHT_FUZZ_CHECK(packet.payload.size() == 4);
        ACTIVELIGHT_FUZZ_CHECK(std::isfinite(drive->speedMps) && std::isfinite(drive->steeringRad));
        const std::string wire = merlin::encodeDrivePayload(*drive);
        ACTIVELIGHT_FUZZ_CHECK(wire == packet.payload);
    }
    if (auto t = merlin::decodeTelemetryPayload(packet.payload)) {
        const std::string wire = merlin::encodeTelemetryPayload(*t);
        auto again = merlin::decodeTelemetryPayload(wire);
        ACTIVELIGHT_FUZZ_CHECK(again.has_value());
        ACTIVELIGHT_FUZZ_CHECK(again->wheelSpeedMps == t->wheelSpeedMps && again->steeringRad == t->steeringRad &&
                               again->odometryM == t->odometryM &&
                               again->headingRad == t->headingRad && again->batteryV == t->batteryV &&
                               again->ultrasonicM == t->ultrasonicM && again->motorsEnabled == t->motorsEnabled &&
                               again->watchdogActive == t->watchdogActive &&
                               again->watchdogTrips == t->watchdogTrips &&
                               again->lastRxSequence == t->lastRxSequence);
    }
}

// A returned packet is well-formed and re-encodes to bytes a fresh parser
// returns unchanged.
void checkPacket(const merlin::Packet& packet)
{
    ACTIVELIGHT_FUZZ_CHECK(packet.payload.size() <= merlin::kMaxPayload);
    ACTIVELIGHT_FUZZ_CHECK(std::string(merlin::toString(packet.type)) != "unknown");
    const std::string wire = merlin::encodePacket(packet.type, packet.sequence, packet.payload);
    ACTIVELIGHT_FUZZ_CHECK(wire.size() == merlin::kHeaderBytes + packet.payload.size() + merlin::kCrcBytes);
    merlin::PacketParser fresh;
    const auto again = fresh.feed(wire);
    ACTIVELIGHT_FUZZ_CHECK(again.size() == 1 && samePacket(again[0], packet));
    ACTIVELIGHT_FUZZ_CHECK(fresh.pendingBytes() == 0);
    checkPayloadCodecs(packet);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    const std::string_view stream(reinterpret_cast<const char*>(data), size);

    merlin::PacketParser whole;
    std::vector<merlin::Packet> wholePackets = whole.feed(stream);
    ACTIVELIGHT_FUZZ_CHECK(whole.pendingBytes() <= merlin::kMaxPacket);
    append(wholePackets, whole.abandonPartial());

    std::uint64_t seed = 0x5A5AA5A5ULL;
    for (std::size_t i = 0; i < size; ++i) {
        seed = (seed ^ data[i]) * 1099511628211ULL;
    }
    SplitMix rng(seed);
    merlin::PacketParser split;
    std::vector<merlin::Packet> splitPackets;
    std::size_t pos = 0;
    while (pos < stream.size()) {
        const std::size_t chunk = activelight::fuzz::nextChunk(rng, stream.size() - pos);
        append(splitPackets, split.feed(stream.substr(pos, chunk)));
        pos += chunk;
        // Memory stays bounded by one packet whatever arrives.
        ACTIVELIGHT_FUZZ_CHECK(split.pendingBytes() <= merlin::kMaxPacket);
    }
    append(splitPackets, split.abandonPartial());
    ACTIVELIGHT_FUZZ_CHECK(split.pendingBytes() <= merlin::kMaxPacket);

    ACTIVELIGHT_FUZZ_CHECK(wholePackets.size() == splitPackets.size());
    for (std::size_t i = 0; i < wholePackets.size(); ++i) {
        ACTIVELIGHT_FUZZ_CHECK(samePacket(wholePackets[i], splitPackets[i]));
        checkPacket(wholePackets[i]);
    }
    ACTIVELIGHT_FUZZ_CHECK(sameStats(whole.stats(), split.stats()));
    ACTIVELIGHT_FUZZ_CHECK(whole.stats().packets == wholePackets.size());
    return 0;
}
