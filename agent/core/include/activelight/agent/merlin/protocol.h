// The MERLIN serial packet protocol between the agent and the rover's C167
// (docs/merlin-protocol.md): encoder, payload codecs and an incremental parser
// that resynchronises after garbage, truncation and CRC errors.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace activelight::agent::merlin {

inline constexpr std::uint8_t kSync0 = 0xA5;
inline constexpr std::uint8_t kSync1 = 0x5A;
// sync(2) + length(1) + type(1) + sequence(2)
inline constexpr std::size_t kHeaderBytes = 6;
inline constexpr std::size_t kCrcBytes = 2;
inline constexpr std::size_t kMaxPayload = 48;
inline constexpr std::size_t kMaxPacket = kHeaderBytes + kMaxPayload + kCrcBytes;

enum class PacketType : std::uint8_t {
    Drive = 0x01,      // agent -> C167: speed + steering setpoint
    Stop = 0x02,       // agent -> C167: zero the motors now
    Heartbeat = 0x03,  // agent -> C167: alive, keep current (zero) output
    Telemetry = 0x81,  // C167 -> agent
};

const char* toString(PacketType type);

// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no xorout).
std::uint16_t crc16CcittFalse(const std::uint8_t* data, std::size_t size);

// Player position2d car command: speed along the rover's x axis and the
// front-wheel steering angle.
struct DriveCommand {
    double speedMps = 0.0;     // signed, forward positive, m/s (wire: int16 mm/s)
    double steeringRad = 0.0;  // left positive, rad (wire: int16 mrad)
};

inline constexpr std::size_t kUltrasonicCount = 4;
inline constexpr double kNoEcho = -1.0;

struct Telemetry {
    double wheelSpeedMps = 0.0;   // wire: int16 mm/s
    double steeringRad = 0.0;     // wire: int16 mrad
    double odometryM = 0.0;       // wire: int32 mm, signed distance travelled
    double headingRad = 0.0;      // gyro, CCW positive, (-pi, pi]; wire: int16 mrad
    double batteryV = 0.0;        // wire: uint16 mV
    // front-left, front-right, rear-left, rear-right; metres; kNoEcho when
    // nothing echoes (wire: uint16 mm, 0xFFFF = no echo)
    std::array<double, kUltrasonicCount> ultrasonicM{kNoEcho, kNoEcho, kNoEcho, kNoEcho};
    bool motorsEnabled = false;   // flags bit 0
    bool watchdogActive = false;  // flags bit 1: motors held at zero by the watchdog
    std::uint16_t watchdogTrips = 0;
    std::uint16_t lastRxSequence = 0;  // sequence of the last valid packet received
};

struct Packet {
    PacketType type = PacketType::Heartbeat;
    std::uint16_t sequence = 0;
    std::string payload;  // raw payload bytes (<= kMaxPayload)
};

// Builds one wire packet. The payload must be at most kMaxPayload bytes.
std::string encodePacket(PacketType type, std::uint16_t sequence, std::string_view payload);

std::string encodeDrivePayload(const DriveCommand& command);
std::string encodeTelemetryPayload(const Telemetry& telemetry);
// nullopt when the payload has the wrong size.
std::optional<DriveCommand> decodeDrivePayload(std::string_view payload);
std::optional<Telemetry> decodeTelemetryPayload(std::string_view payload);

// Convenience: full packets.
std::string encodeDrive(std::uint16_t sequence, const DriveCommand& command);
std::string encodeStop(std::uint16_t sequence);
std::string encodeHeartbeat(std::uint16_t sequence);
std::string encodeTelemetry(std::uint16_t sequence, const Telemetry& telemetry);

// True when `seq` is newer than `last` in 16-bit serial-number arithmetic.
bool sequenceNewer(std::uint16_t seq, std::uint16_t last);

// Counters of what the parser had to throw away.
struct ParserStats {
    std::uint64_t packets = 0;        // valid packets returned
    std::uint64_t garbageBytes = 0;   // bytes skipped while hunting for sync
    std::uint64_t crcErrors = 0;      // complete frames with a bad CRC
    std::uint64_t badLength = 0;      // headers announcing > kMaxPayload
    std::uint64_t unknownType = 0;    // valid CRC, unknown packet type
};

// Incremental parser: feed it bytes split anywhere; it returns each valid
// packet once. After a bad CRC or length it drops the first sync byte and
// rescans, so a valid packet following garbage is always found. Memory is
// bounded by kMaxPacket.
class PacketParser {
public:
    // Appends received bytes and returns the packets they completed.
    std::vector<Packet> feed(std::string_view bytes);
    const ParserStats& stats() const { return stats_; }
    // Bytes held of a packet not yet complete.
    std::size_t pendingBytes() const { return buffer_.size(); }
    void reset() { buffer_.clear(); }
    // Called when the line has been quiet while a packet was incomplete (an
    // inter-byte timeout): the held packet was truncated, so rescan its bytes
    // for a complete packet behind its header. Returns what that finds.
    std::vector<Packet> abandonPartial();

private:
    // Tries to take one packet from the front of buffer_. Returns false when
    // more bytes are needed.
    bool extractOne(std::vector<Packet>& out);
    void dropFront(std::size_t count);

    std::string buffer_;
    ParserStats stats_;
};

}  // namespace activelight::agent::merlin
