// scoreClip and summarizeLatency on hand-made labels.
#include "activelight/eval/scoring.h"

#include <gtest/gtest.h>

#include <string>

namespace activelight::eval {
namespace {

// Labels from a string: '.' clear, 'p' positive, 'n' negative.
std::vector<media::LabelRow> labels(const std::string& pattern)
{
    std::vector<media::LabelRow> rows;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
        media::LabelRow row;
        row.frame = static_cast<int>(i);
        row.tS = 0.2 * static_cast<double>(i);
        row.obstacle = pattern[i] != '.';
        row.kind = pattern[i] == 'p' ? "positive" : pattern[i] == 'n' ? "negative" : "none";
        rows.push_back(row);
    }
    return rows;
}

// Outcomes from a string: '.' clear, 'x' flagged.
std::vector<FrameOutcome> flags(const std::string& pattern)
{
    std::vector<FrameOutcome> frames;
    for (const char c : pattern) {
        FrameOutcome frame;
        frame.obstacle = c == 'x';
        frame.kind = frame.obstacle ? "positive" : "none";
        frame.ms = 1.0;
        frames.push_back(frame);
    }
    return frames;
}

ClipScore score(const std::string& truth, const std::string& flagged, int calibration = 2)
{
    auto result = scoreClip(labels(truth), calibration, flags(flagged));
    EXPECT_TRUE(result.hasValue()) << result.error();
    return result.hasValue() ? *result : ClipScore{};
}

TEST(Scoring, FlagOnAnObstacleFrameIsAHit)
{
    const ClipScore s = score("......pppp", ".......x..");
    EXPECT_TRUE(s.attempt);
    EXPECT_TRUE(s.hit);
    EXPECT_EQ(s.firstObstacleFrame, 6);
    EXPECT_EQ(s.graceFrame, 5);
    EXPECT_EQ(s.firstDetectionFrame, 7);
    EXPECT_EQ(s.obstacleFrames, 4);
    EXPECT_EQ(s.detectedObstacleFrames, 1);
    // Frames 2, 3, 4 are scored clear: 0, 1 calibrate, 5 is the grace frame.
    EXPECT_EQ(s.scoredClearFrames, 3);
    EXPECT_EQ(s.falseAlarmFrames, 0);
}

TEST(Scoring, NoFlagOnObstacleFramesIsAMiss)
{
    const ClipScore s = score("......pppp", "..........");
    EXPECT_TRUE(s.attempt);
    EXPECT_FALSE(s.hit);
    EXPECT_EQ(s.firstDetectionFrame, -1);
}

TEST(Scoring, FalseAlarmBeforeTheFirstObstacleMakesAMiss)
{
    const ClipScore s = score("......pppp", "...x..xxxx");
    EXPECT_TRUE(s.attempt);
    EXPECT_TRUE(s.earlyFalseAlarm);
    EXPECT_FALSE(s.hit);
    EXPECT_EQ(s.falseAlarmFrames, 1);
    EXPECT_EQ(s.detectedObstacleFrames, 4);
}

TEST(Scoring, GraceFrameIsNeitherHitNorFalseAlarm)
{
    // Only the grace frame flagged: no hit, no false alarm.
    ClipScore s = score("......pppp", ".....x....");
    EXPECT_FALSE(s.hit);
    EXPECT_FALSE(s.earlyFalseAlarm);
    EXPECT_EQ(s.falseAlarmFrames, 0);
    // Grace frame and an obstacle frame flagged: a hit.
    s = score("......pppp", ".....x..x.");
    EXPECT_TRUE(s.hit);
    EXPECT_EQ(s.falseAlarmFrames, 0);
}

TEST(Scoring, CalibrationFramesAreNeverScored)
{
    // Flags and even obstacle labels in the calibration frames do not count.
    const ClipScore s = score("pp....pppp", "xx....x...");
    EXPECT_TRUE(s.hit);
    EXPECT_EQ(s.firstObstacleFrame, 6);
    EXPECT_EQ(s.falseAlarmFrames, 0);
    EXPECT_EQ(s.scoredClearFrames, 3);
}

TEST(Scoring, ClearClipIsNoAttemptButCountsFalseAlarms)
{
    const ClipScore s = score("..........", "..x..x....");
    EXPECT_FALSE(s.attempt);
    EXPECT_FALSE(s.hit);
    EXPECT_FALSE(s.earlyFalseAlarm);
    EXPECT_EQ(s.graceFrame, -1);
    EXPECT_EQ(s.scoredClearFrames, 8);
    EXPECT_EQ(s.falseAlarmFrames, 2);
}

TEST(Scoring, FlagsAfterTheObstacleAreFalseAlarmsButKeepTheHit)
{
    const ClipScore s = score("....pp....", "....x...x.");
    EXPECT_TRUE(s.hit);
    EXPECT_EQ(s.falseAlarmFrames, 1);
    EXPECT_EQ(s.scoredClearFrames, 5);  // 2, 6, 7, 8, 9 (3 is grace)
}

TEST(Scoring, ObstacleRightAfterCalibrationHasGraceInCalibration)
{
    const ClipScore s = score("..pppp", "..x...");
    EXPECT_TRUE(s.hit);
    EXPECT_EQ(s.graceFrame, 1);
    EXPECT_EQ(s.scoredClearFrames, 0);
}

TEST(Scoring, NegativeObstaclesScoreTheSameWay)
{
    EXPECT_TRUE(score("....nnn", ".....x.").hit);
}

TEST(Scoring, CountMismatchIsAnError)
{
    EXPECT_FALSE(scoreClip(labels("...."), 1, flags("...")).hasValue());
}

TEST(Scoring, LatencyMedianAndP99)
{
    std::vector<double> ms;
    for (int i = 100; i >= 1; --i) {
        ms.push_back(static_cast<double>(i));
    }
    LatencyStats stats = summarizeLatency(ms);
    EXPECT_EQ(stats.frames, 100);
    EXPECT_DOUBLE_EQ(stats.medianMs, 50.5);
    EXPECT_DOUBLE_EQ(stats.p99Ms, 99.0);
    EXPECT_DOUBLE_EQ(stats.maxMs, 100.0);
    stats = summarizeLatency({3.0, 1.0, 2.0});
    EXPECT_DOUBLE_EQ(stats.medianMs, 2.0);
    EXPECT_DOUBLE_EQ(stats.p99Ms, 3.0);
    stats = summarizeLatency({});
    EXPECT_EQ(stats.frames, 0);
    EXPECT_DOUBLE_EQ(stats.p99Ms, 0.0);
}

}  // namespace
}  // namespace activelight::eval
