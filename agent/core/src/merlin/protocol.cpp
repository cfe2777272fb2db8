// MERLIN packet encoding, payload codecs and the resynchronising parser.
#include "activelight/agent/merlin/protocol.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace activelight::agent::merlin {

namespace {

constexpr std::size_t kDrivePayloadBytes = 4;
constexpr std::size_t kTelemetryPayloadBytes = 25;
constexpr std::uint16_t kNoEchoWire = 0xFFFF;

// Rounds and clamps a physical value to a signed fixed-point wire integer.
template <typename Int>
Int toFixed(double value, double scale)
{
    const double scaled = std::round(value * scale);
    if (!std::isfinite(scaled)) {
        return 0;
    }
    const double lo = static_cast<double>(std::numeric_limits<Int>::min());
    const double hi = static_cast<double>(std::numeric_limits<Int>::max());
    return static_cast<Int>(std::clamp(scaled, lo, hi));
}

void putU8(std::string& out, std::uint8_t v) { out.push_back(static_cast<char>(v)); }
void putU16(std::string& out, std::uint16_t v)
{
    putU8(out, static_cast<std::uint8_t>(v >> 8));
    putU8(out, static_cast<std::uint8_t>(v & 0xFF));
}
void putU32(std::string& out, std::uint32_t v)
{
    putU16(out, static_cast<std::uint16_t>(v >> 16));
    putU16(out, static_cast<std::uint16_t>(v & 0xFFFF));
}

// Big-endian reader over a payload whose size was checked beforehand.
class Reader {
public:
    explicit Reader(std::string_view data) : data_(data) {}
    std::uint8_t u8() { return static_cast<std::uint8_t>(data_[pos_++]); }
    std::uint16_t u16()
    {
        const std::uint16_t hi = u8();
        return static_cast<std::uint16_t>((hi << 8) | u8());
    }
    std::uint32_t u32()
    {
        const std::uint32_t hi = u16();
        return (hi << 16) | u16();
    }
    std::int16_t s16() { return static_cast<std::int16_t>(u16()); }
    std::int32_t s32() { return static_cast<std::int32_t>(u32()); }

private:
    std::string_view data_;
    std::size_t pos_ = 0;
};

bool knownType(std::uint8_t type)
{
    switch (static_cast<PacketType>(type)) {
        case PacketType::Drive:
        case PacketType::Stop:
        case PacketType::Heartbeat:
        case PacketType::Telemetry:
            return true;
    }
    return false;
}

}  // namespace

const char* toString(PacketType type)
{
    switch (type) {
        case PacketType::Drive:
            return "drive";
        case PacketType::Stop:
            return "stop";
        case PacketType::Heartbeat:
            return "heartbeat";
        case PacketType::Telemetry:
            return "telemetry";
    }
    return "unknown";
}

std::uint16_t crc16CcittFalse(const std::uint8_t* data, std::size_t size)
{
    std::uint16_t crc = 0xFFFF;
    for (std::size_t i = 0; i < size; ++i) {
        crc ^= static_cast<std::uint16_t>(data[i] << 8);
        for (int bit = 0; bit < 8; ++bit) {
            crc = (crc & 0x8000) != 0 ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021)
                                      : static_cast<std::uint16_t>(crc << 1);
        }
    }
    return crc;
}

std::string encodePacket(PacketType type, std::uint16_t sequence, std::string_view payload)
{
    const std::size_t size = std::min(payload.size(), kMaxPayload);
    std::string out;
    out.reserve(kHeaderBytes + size + kCrcBytes);
    putU8(out, kSync0);
    putU8(out, kSync1);
    putU8(out, static_cast<std::uint8_t>(size));
    putU8(out, static_cast<std::uint8_t>(type));
    putU16(out, sequence);
    out.append(payload.substr(0, size));
    // The CRC covers everything after the sync bytes.
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(out.data());
    putU16(out, crc16CcittFalse(bytes + 2, out.size() - 2));
    return out;
}

std::string encodeDrivePayload(const DriveCommand& command)
{
    std::string out;
    putU16(out, static_cast<std::uint16_t>(toFixed<std::int16_t>(command.speedMps, 1000.0)));
    putU16(out, static_cast<std::uint16_t>(toFixed<std::int16_t>(command.steeringRad, 1000.0)));
    return out;
}

std::optional<DriveCommand> decodeDrivePayload(std::string_view payload)
{
    if (payload.size() != kDrivePayloadBytes) {
        return std::nullopt;
    }
    Reader reader(payload);
    DriveCommand command;
    command.speedMps = reader.s16() / 1000.0;
    command.steeringRad = reader.s16() / 1000.0;
    return command;
}

std::string encodeTelemetryPayload(const Telemetry& t)
{
    std::string out;
    putU16(out, static_cast<std::uint16_t>(toFixed<std::int16_t>(t.wheelSpeedMps, 1000.0)));
    putU16(out, static_cast<std::uint16_t>(toFixed<std::int16_t>(t.steeringRad, 1000.0)));
    putU32(out, static_cast<std::uint32_t>(toFixed<std::int32_t>(t.odometryM, 1000.0)));
    putU16(out, static_cast<std::uint16_t>(toFixed<std::int16_t>(t.headingRad, 1000.0)));
    putU16(out, toFixed<std::uint16_t>(t.batteryV, 1000.0));
    for (double range : t.ultrasonicM) {
        putU16(out, range < 0.0 ? kNoEchoWire
                                : std::min<std::uint16_t>(toFixed<std::uint16_t>(range, 1000.0),
                                                          kNoEchoWire - 1));
    }
    putU8(out, static_cast<std::uint8_t>((t.motorsEnabled ? 1 : 0) | (t.watchdogActive ? 2 : 0)));
    putU16(out, t.watchdogTrips);
    putU16(out, t.lastRxSequence);
    return out;
}

std::optional<Telemetry> decodeTelemetryPayload(std::string_view payload)
{
    if (payload.size() != kTelemetryPayloadBytes) {
        return std::nullopt;
    }
    Reader r(payload);
    Telemetry t;
    t.wheelSpeedMps = r.s16() / 1000.0;
    t.steeringRad = r.s16() / 1000.0;
    t.odometryM = r.s32() / 1000.0;
    t.headingRad = r.s16() / 1000.0;
    t.batteryV = r.u16() / 1000.0;
    for (double& range : t.ultrasonicM) {
        const std::uint16_t mm = r.u16();
        range = mm == kNoEchoWire ? kNoEcho : mm / 1000.0;
    }
    const std::uint8_t flags = r.u8();
    t.motorsEnabled = (flags & 1) != 0;
    t.watchdogActive = (flags & 2) != 0;
    t.watchdogTrips = r.u16();
    t.lastRxSequence = r.u16();
    return t;
}

std::string encodeDrive(std::uint16_t sequence, const DriveCommand& command)
{
    return encodePacket(PacketType::Drive, sequence, encodeDrivePayload(command));
}
std::string encodeStop(std::uint16_t sequence) { return encodePacket(PacketType::Stop, sequence, {}); }
std::string encodeHeartbeat(std::uint16_t sequence)
{
    return encodePacket(PacketType::Heartbeat, sequence, {});
}
std::string encodeTelemetry(std::uint16_t sequence, const Telemetry& telemetry)
{
    return encodePacket(PacketType::Telemetry, sequence, encodeTelemetryPayload(telemetry));
}

bool sequenceNewer(std::uint16_t seq, std::uint16_t last)
{
    const auto diff = static_cast<std::uint16_t>(seq - last);
    return diff != 0 && diff < 0x8000;
}

std::vector<Packet> PacketParser::feed(std::string_view bytes)
{
    std::vector<Packet> out;
    for (char byte : bytes) {
        buffer_.push_back(byte);
        // Only the bytes of one packet are ever held: extract as soon as possible.
        while (extractOne(out)) {
        }
    }
    return out;
}

std::vector<Packet> PacketParser::abandonPartial()
{
    std::vector<Packet> out;
    std::string held;
    held.swap(buffer_);
    if (!held.empty()) {
        ++stats_.garbageBytes;
        for (std::size_t i = 1; i < held.size(); ++i) {
            buffer_.push_back(held[i]);
            while (extractOne(out)) {
            }
        }
    }
    return out;
}

void PacketParser::dropFront(std::size_t count) { buffer_.erase(0, std::min(count, buffer_.size())); }

bool PacketParser::extractOne(std::vector<Packet>& out)
{
    const auto at = [this](std::size_t i) { return static_cast<std::uint8_t>(buffer_[i]); };
    // Hunt for the two sync bytes.
    while (!buffer_.empty() && at(0) != kSync0) {
        dropFront(1);
        ++stats_.garbageBytes;
    }
    if (buffer_.size() < 2) {
        return false;
    }
    if (at(1) != kSync1) {
        dropFront(1);
        ++stats_.garbageBytes;
        return true;
    }
    if (buffer_.size() < 3) {
        return false;
    }
    const std::size_t length = at(2);
    if (length > kMaxPayload) {
        dropFront(1);
        ++stats_.badLength;
        return true;
    }
    const std::size_t total = kHeaderBytes + length + kCrcBytes;
    if (buffer_.size() < total) {
        return false;
    }
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(buffer_.data());
    const std::uint16_t expected = crc16CcittFalse(bytes + 2, total - 2 - kCrcBytes);
    const auto received = static_cast<std::uint16_t>((at(total - 2) << 8) | at(total - 1));
    if (expected != received) {
        // Maybe the sync bytes were garbage: rescan from the next byte.
        dropFront(1);
        ++stats_.crcErrors;
        return true;
    }
    if (!knownType(at(3))) {
        ++stats_.unknownType;
    } else {
        Packet packet;
        packet.type = static_cast<PacketType>(at(3));
        packet.sequence = static_cast<std::uint16_t>((at(4) << 8) | at(5));
        packet.payload = buffer_.substr(kHeaderBytes, length);
        out.push_back(std::move(packet));
        ++stats_.packets;
    }
    dropFront(total);
    return true;
}

}  // namespace activelight::agent::merlin
