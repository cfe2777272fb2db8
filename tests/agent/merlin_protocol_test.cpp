// Tests of the MERLIN packet encoder and the resynchronising parser.
#include "activelight/agent/merlin/protocol.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace activelight::agent::merlin {
namespace {

Telemetry sampleTelemetry()
{
    Telemetry t;
    t.wheelSpeedMps = -1.234;
    t.steeringRad = 0.321;
    t.odometryM = 1234.567;
    t.headingRad = -2.5;
    t.batteryV = 23.456;
    t.ultrasonicM = {0.5, kNoEcho, 3.25, 0.0};
    t.motorsEnabled = true;
    t.watchdogActive = false;
    t.watchdogTrips = 7;
    t.lastRxSequence = 65530;
    return t;
}

TEST(PacketParser, Crc16MatchesCcittFalseCheckValue)
{
    const std::string check = "123456789";
    EXPECT_EQ(crc16CcittFalse(reinterpret_cast<const std::uint8_t*>(check.data()), check.size()),
              0x29B1);
}

TEST(PacketParser, DriveRoundTrip)
{
    PacketParser parser;
    const auto packets = parser.feed(encodeDrive(42, {1.5, -0.25}));
    ASSERT_EQ(packets.size(), 1U);
    EXPECT_EQ(packets[0].type, PacketType::Drive);
    EXPECT_EQ(packets[0].sequence, 42);
    const auto cmd = decodeDrivePayload(packets[0].payload);
    ASSERT_TRUE(cmd.has_value());
    EXPECT_DOUBLE_EQ(cmd->speedMps, 1.5);
    EXPECT_DOUBLE_EQ(cmd->steeringRad, -0.25);
}

TEST(PacketParser, TelemetryRoundTrip)
{
    PacketParser parser;
    const auto packets = parser.feed(encodeTelemetry(9, sampleTelemetry()));
    ASSERT_EQ(packets.size(), 1U);
    const auto t = decodeTelemetryPayload(packets[0].payload);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(t->wheelSpeedMps, -1.234, 1e-9);
    EXPECT_NEAR(t->steeringRad, 0.321, 1e-9);
    EXPECT_NEAR(t->odometryM, 1234.567, 1e-9);
    EXPECT_NEAR(t->headingRad, -2.5, 1e-9);
    EXPECT_NEAR(t->batteryV, 23.456, 1e-9);
    EXPECT_NEAR(t->ultrasonicM[0], 0.5, 1e-9);
    EXPECT_EQ(t->ultrasonicM[1], kNoEcho);
    EXPECT_NEAR(t->ultrasonicM[2], 3.25, 1e-9);
    EXPECT_TRUE(t->motorsEnabled);
    EXPECT_FALSE(t->watchdogActive);
    EXPECT_EQ(t->watchdogTrips, 7);
    EXPECT_EQ(t->lastRxSequence, 65530);
}

TEST(PacketParser, ClampsOutOfRangeValues)
{
    const auto cmd = decodeDrivePayload(encodeDrivePayload({1e9, -1e9}));
    ASSERT_TRUE(cmd.has_value());
    EXPECT_DOUBLE_EQ(cmd->speedMps, 32.767);
    EXPECT_DOUBLE_EQ(cmd->steeringRad, -32.768);
    const auto nan = decodeDrivePayload(encodeDrivePayload({std::nan(""), 0.0}));
    EXPECT_DOUBLE_EQ(nan->speedMps, 0.0);
}

TEST(PacketParser, SplitAtEveryByte)
{
    const std::string stream = encodeDrive(1, {0.5, 0.1}) + encodeStop(2) + encodeHeartbeat(3) +
                               encodeTelemetry(4, sampleTelemetry());
    for (std::size_t split = 0; split <= stream.size(); ++split) {
        PacketParser parser;
        auto a = parser.feed(std::string_view(stream).substr(0, split));
        auto b = parser.feed(std::string_view(stream).substr(split));
        a.insert(a.end(), b.begin(), b.end());
        ASSERT_EQ(a.size(), 4U) << "split at " << split;
        for (std::size_t i = 0; i < a.size(); ++i) {
            EXPECT_EQ(a[i].sequence, i + 1);
        }
        EXPECT_EQ(parser.pendingBytes(), 0U);
    }
}

TEST(PacketParser, ResynchronisesAfterGarbage)
{
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int trial = 0; trial < 200; ++trial) {
        std::string garbage;
        for (int i = 0; i < 1 + trial % 60; ++i) {
            garbage.push_back(static_cast<char>(byte(rng)));
        }
        PacketParser parser;
        // Garbage may itself look like the start of a packet; the valid packets after
        // it must be found regardless.
        const std::string stream = garbage + encodeDrive(10, {1.0, 0.0}) + encodeDrive(11, {2.0, 0.0});
        const auto packets = parser.feed(stream);
        ASSERT_GE(packets.size(), 2U);
        EXPECT_EQ(packets[packets.size() - 2].sequence, 10);
        EXPECT_EQ(packets.back().sequence, 11);
    }
}

TEST(PacketParser, TruncatedPacketDoesNotHideTheNextOne)
{
    const std::string full = encodeTelemetry(5, sampleTelemetry());
    PacketParser parser;
    // The truncated header claims more bytes: the stop is found once the line
    // delivers enough bytes to prove the CRC wrong ...
    auto packets = parser.feed(full.substr(0, full.size() / 2) + encodeStop(6));
    EXPECT_TRUE(packets.empty());
    const auto more = parser.feed(encodeHeartbeat(7) + encodeHeartbeat(8) + encodeHeartbeat(9));
    packets.insert(packets.end(), more.begin(), more.end());
    ASSERT_EQ(packets.size(), 4U);
    EXPECT_EQ(packets[0].type, PacketType::Stop);
    EXPECT_EQ(packets[0].sequence, 6);
    EXPECT_EQ(packets.back().sequence, 9);
    EXPECT_GE(parser.stats().crcErrors, 1U);
}

TEST(PacketParser, InterByteTimeoutRecoversAPacketBehindATruncatedOne)
{
    const std::string full = encodeTelemetry(5, sampleTelemetry());
    PacketParser parser;
    EXPECT_TRUE(parser.feed(full.substr(0, 10) + encodeStop(6)).empty());
    // ... or at once when the line goes quiet.
    const auto packets = parser.abandonPartial();
    ASSERT_EQ(packets.size(), 1U);
    EXPECT_EQ(packets[0].sequence, 6);
    EXPECT_EQ(parser.pendingBytes(), 0U);
}

TEST(PacketParser, RejectsBadCrcAndBadLength)
{
    std::string bad = encodeDrive(1, {1.0, 0.0});
    bad[7] = static_cast<char>(bad[7] ^ 0x40);
    std::string tooLong = encodeStop(2);
    tooLong[2] = static_cast<char>(kMaxPayload + 1);
    PacketParser parser;
    const auto packets = parser.feed(bad + tooLong + encodeHeartbeat(3));
    ASSERT_EQ(packets.size(), 1U);
    EXPECT_EQ(packets[0].sequence, 3);
    EXPECT_EQ(parser.stats().crcErrors, 1U);
    EXPECT_EQ(parser.stats().badLength, 1U);
}

TEST(PacketParser, MemoryStaysBoundedOnEndlessGarbage)
{
    PacketParser parser;
    std::string junk(100000, static_cast<char>(kSync0));
    for (std::size_t i = 1; i < junk.size(); i += 2) {
        junk[i] = static_cast<char>(kSync1);
    }
    EXPECT_TRUE(parser.feed(junk).empty());
    EXPECT_LE(parser.pendingBytes(), kMaxPacket);
}

TEST(PacketParser, WrongPayloadSizeIsNotDecoded)
{
    EXPECT_FALSE(decodeDrivePayload("abc").has_value());
    EXPECT_FALSE(decodeTelemetryPayload(std::string(24, '\0')).has_value());
}

TEST(PacketParser, SequenceNewerWraps)
{
    EXPECT_TRUE(sequenceNewer(1, 0));
    EXPECT_TRUE(sequenceNewer(0, 65535));
    EXPECT_FALSE(sequenceNewer(5, 5));
    EXPECT_FALSE(sequenceNewer(4, 5));
}

}  // namespace
}  // namespace activelight::agent::merlin
