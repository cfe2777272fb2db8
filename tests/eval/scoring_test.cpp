// scoreClip, distanceErrors, heightErrors and the latency, distance and height
// statistics on hand-made labels.
#include "activelight/eval/scoring.h"

#include <gtest/gtest.h>

#include <cmath>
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

// Labels as labels(), the obstacle frames `step` metres nearer each frame
// from `first` metres.
std::vector<media::LabelRow> approaching(const std::string& pattern, double first, double step)
{
    std::vector<media::LabelRow> rows = labels(pattern);
    double distance = first;
    for (media::LabelRow& row : rows) {
        if (row.obstacle) {
            row.distanceM = distance;
            distance -= step;
        }
    }
    return rows;
}

TEST(Scoring, FirstFlagCarriesTheLabelledDistanceAndTheEstimateError)
{
    // Obstacle frames 6..9 at 2.6, 2.4, 2.2, 2.0 m; first flag on frame 7.
    std::vector<FrameOutcome> frames = flags(".......xx.");
    frames[7].distanceM = 2.5;
    frames[8].distanceM = 2.2;
    auto result = scoreClip(approaching("......pppp", 2.6, 0.2), 2, frames);
    ASSERT_TRUE(result.hasValue()) << result.error();
    ASSERT_TRUE(result->firstDetectionDistanceM.has_value());
    EXPECT_NEAR(*result->firstDetectionDistanceM, 2.4, 1e-12);
    ASSERT_TRUE(result->firstDetectionDistanceErrorM.has_value());
    EXPECT_NEAR(*result->firstDetectionDistanceErrorM, 0.1, 1e-12);

    // A detector without distances: the labelled distance, no error.
    result = scoreClip(approaching("......pppp", 2.6, 0.2), 2, flags(".......xx."));
    ASSERT_TRUE(result.hasValue());
    EXPECT_TRUE(result->firstDetectionDistanceM.has_value());
    EXPECT_FALSE(result->firstDetectionDistanceErrorM.has_value());

    // No flag on an obstacle frame: neither.
    result = scoreClip(approaching("......pppp", 2.6, 0.2), 2, flags(".........."));
    ASSERT_TRUE(result.hasValue());
    EXPECT_FALSE(result->firstDetectionDistanceM.has_value());
    EXPECT_FALSE(result->firstDetectionDistanceErrorM.has_value());
}

TEST(Scoring, DistanceErrorsOnFlaggedObstacleFramesWithBothDistances)
{
    std::vector<FrameOutcome> frames = flags("xx.x..xxxx");
    for (FrameOutcome& frame : frames) {
        frame.distanceM = 2.0;  // also on calibration and clear frames: not counted
    }
    frames[9].distanceM.reset();  // flagged without a distance: not counted
    std::vector<media::LabelRow> truth = approaching("......pppp", 2.6, 0.2);
    auto errors = distanceErrors(truth, 2, frames);
    ASSERT_TRUE(errors.hasValue()) << errors.error();
    ASSERT_EQ(errors->size(), 3U);
    EXPECT_NEAR((*errors)[0], 0.6, 1e-12);
    EXPECT_NEAR((*errors)[1], 0.4, 1e-12);
    EXPECT_NEAR((*errors)[2], 0.2, 1e-12);
    // An obstacle frame whose label has no distance is not counted either.
    truth[6].distanceM.reset();
    errors = distanceErrors(truth, 2, frames);
    ASSERT_TRUE(errors.hasValue());
    EXPECT_EQ(errors->size(), 2U);
    EXPECT_FALSE(distanceErrors(truth, 2, flags("...")).hasValue());
}

TEST(Scoring, DistanceStatistics)
{
    std::vector<double> metres;
    for (int i = 20; i >= 1; --i) {
        metres.push_back(0.1 * i);
    }
    DistanceStats stats = summarizeDistances(metres);
    EXPECT_EQ(stats.samples, 20);
    EXPECT_DOUBLE_EQ(stats.minM, 0.1);
    EXPECT_NEAR(stats.medianM, 1.05, 1e-12);  // mean of 1.0 and 1.1
    EXPECT_DOUBLE_EQ(stats.p90M, 0.1 * 18);   // nearest rank 18 of 20
    EXPECT_DOUBLE_EQ(stats.maxM, 2.0);
    stats = summarizeDistances({});
    EXPECT_EQ(stats.samples, 0);
    EXPECT_DOUBLE_EQ(stats.medianM, 0.0);
}

// Metric dot heights on every frame: frame i's dots at 1.9, 2.0, 2.5, 3.0 and
// 3.1 m ahead read `base + i` millimetres, the last two of them (3.0, 3.1)
// `base - i`.
void addDots(std::vector<FrameOutcome>& frames, double base)
{
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const auto up = static_cast<float>(0.001 * (base + static_cast<double>(i)));
        const auto down = static_cast<float>(0.001 * (base - static_cast<double>(i)));
        frames[i].dotHeights = DotHeights::Metric;
        frames[i].foundDots = {{up, 1.9F}, {up, 2.0F}, {up, 2.5F}, {down, 3.0F}, {down, 3.1F}};
    }
}

TEST(Scoring, HeightErrorsOnClearFramesBeforeTheObstacleWithinTheBand)
{
    // Frames 0, 1 calibrate, 5 is the grace frame, 6.. obstacle, 9 clear
    // again after it: only frames 2, 3, 4 count, with the dots at 2.0, 2.5
    // and 3.0 m (the band's ends included).
    std::vector<media::LabelRow> truth = labels("......ppp.");
    std::vector<FrameOutcome> frames = flags("xx.x..xxxx");
    addDots(frames, 10.0);
    auto samples = heightErrors(truth, 2, frames, HeightBand{2.0, 3.0});
    ASSERT_TRUE(samples.hasValue()) << samples.error();
    EXPECT_EQ(samples->heights, DotHeights::Metric);
    EXPECT_EQ(samples->frames, 3);
    const std::vector<double> expected = {0.012, 0.012, 0.008, 0.013, 0.013, 0.007, 0.014, 0.014, 0.006};
    ASSERT_EQ(samples->errorsM.size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
        EXPECT_NEAR(samples->errorsM[i], expected[i], 1e-6) << i;
    }
    // A narrower band keeps only the dot 2.5 m ahead.
    samples = heightErrors(truth, 2, frames, HeightBand{2.2, 2.8});
    ASSERT_TRUE(samples.hasValue());
    EXPECT_EQ(samples->errorsM.size(), 3U);
    // An obstacle-free clip counts every frame after calibration.
    samples = heightErrors(labels(".........."), 2, frames, HeightBand{2.0, 3.0});
    ASSERT_TRUE(samples.hasValue());
    EXPECT_EQ(samples->frames, 8);
    EXPECT_EQ(samples->errorsM.size(), 24U);
    EXPECT_FALSE(heightErrors(truth, 2, flags("..."), HeightBand{}).hasValue());
}

TEST(Scoring, DotsWithoutAHeightCountOnlyInTheCoverage)
{
    // Frames 2, 3, 4 count; in each, the dot 2.5 m ahead carries no height
    // (missing, or matched without being vouched for) and one dot lies
    // beyond the band.
    const std::vector<media::LabelRow> truth = labels("......ppp.");
    std::vector<FrameOutcome> frames = flags("xx.x..xxxx");
    addDots(frames, 10.0);
    for (FrameOutcome& frame : frames) {
        for (DotHeight& dot : frame.foundDots) {
            if (std::abs(dot.aheadM - 2.5F) < 1e-3F) {
                dot.measured = false;
                dot.heightM = 5.0F;  // not read
            }
        }
        frame.foundDots.push_back({0.0F, 4.0F, false});
    }
    const auto samples = heightErrors(truth, 2, frames, HeightBand{2.0, 3.0});
    ASSERT_TRUE(samples.hasValue()) << samples.error();
    EXPECT_EQ(samples->errorsM.size(), 6U);
    EXPECT_EQ(samples->bandDots, 9);
    for (const double e : samples->errorsM) {
        EXPECT_LT(e, 1.0);
    }
    const HeightStats stats = summarizeHeights({&*samples});
    EXPECT_EQ(stats.samples, 6);
    EXPECT_EQ(stats.bandDots, 9);
    EXPECT_NEAR(stats.coverage, 6.0 / 9.0, 1e-12);
    // No measured dot: no figures, coverage 0.
    HeightSamples none;
    none.heights = DotHeights::Metric;
    none.bandDots = 4;
    EXPECT_DOUBLE_EQ(summarizeHeights({&none}).coverage, 0.0);
}

TEST(Scoring, KeepScoredDotsKeepsExactlyWhatTheHeightErrorsRead)
{
    const std::vector<media::LabelRow> truth = labels("......ppp.");
    std::vector<FrameOutcome> frames = flags("xx.x..xxxx");
    addDots(frames, 10.0);
    frames[3].dotHeights = DotHeights::Normalised;  // its dots are not metric: none kept
    const HeightBand band{2.0, 3.0};
    auto before = heightErrors(truth, 2, frames, band);
    ASSERT_TRUE(before.hasValue());
    ASSERT_TRUE(keepScoredDots(truth, 2, frames, band));
    // Calibration, the grace frame, the obstacle and what follows it hold
    // no dots any more; frames 2 and 4 the three inside the band.
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const std::size_t expected = i == 2 || i == 4 ? 3U : 0U;
        EXPECT_EQ(frames[i].foundDots.size(), expected) << i;
        for (const DotHeight& dot : frames[i].foundDots) {
            EXPECT_GE(dot.aheadM, 2.0F);
            EXPECT_LE(dot.aheadM, 3.0F);
        }
    }
    auto after = heightErrors(truth, 2, frames, band);
    ASSERT_TRUE(after.hasValue());
    EXPECT_EQ(after->heights, before->heights);
    EXPECT_EQ(after->frames, before->frames);
    EXPECT_EQ(after->errorsM, before->errorsM);
    // Nothing else of the frames changes.
    EXPECT_TRUE(frames[6].obstacle);
    EXPECT_FALSE(frames[2].obstacle);
    // An obstacle right after calibration leaves no frame to keep.
    std::vector<FrameOutcome> early = flags("..xx");
    addDots(early, 1.0);
    ASSERT_TRUE(keepScoredDots(labels("..pp"), 2, early, band));
    for (const FrameOutcome& frame : early) {
        EXPECT_TRUE(frame.foundDots.empty());
    }
    EXPECT_FALSE(keepScoredDots(truth, 2, early, band));  // counts differ
}

TEST(Scoring, HeightsThatAreNotMetricGiveNoErrors)
{
    std::vector<FrameOutcome> frames = flags("......");
    addDots(frames, 5.0);
    for (FrameOutcome& frame : frames) {
        frame.dotHeights = DotHeights::Normalised;
    }
    frames[4].dotHeights = DotHeights::None;  // not ready, say
    auto samples = heightErrors(labels("......"), 2, frames, HeightBand{});
    ASSERT_TRUE(samples.hasValue());
    EXPECT_EQ(samples->heights, DotHeights::Normalised);
    EXPECT_EQ(samples->frames, 0);
    EXPECT_TRUE(samples->errorsM.empty());
    samples = heightErrors(labels("......"), 2, flags("......"), HeightBand{});
    ASSERT_TRUE(samples.hasValue());
    EXPECT_EQ(samples->heights, DotHeights::None);
    EXPECT_STREQ(toString(DotHeights::Metric), "metric");
    EXPECT_STREQ(toString(DotHeights::Normalised), "normalised");
    EXPECT_STREQ(toString(DotHeights::None), "none");
}

TEST(Scoring, HeightStatisticsMergeClips)
{
    // 3, -4 and 0 cm in one clip, 12 cm (one wild dot) in another.
    HeightSamples a;
    a.heights = DotHeights::Metric;
    a.frames = 2;
    a.errorsM = {0.03, -0.04, 0.0};
    HeightSamples b;
    b.heights = DotHeights::Normalised;
    HeightSamples c;
    c.heights = DotHeights::Metric;
    c.frames = 1;
    c.errorsM = {0.12};
    const HeightStats stats = summarizeHeights({&a, &b, &c});
    EXPECT_EQ(stats.heights, DotHeights::Metric);
    EXPECT_EQ(stats.frames, 3);
    EXPECT_EQ(stats.samples, 4);
    EXPECT_NEAR(stats.rmsM, std::sqrt((0.0009 + 0.0016 + 0.0144) / 4.0), 1e-12);
    EXPECT_NEAR(stats.medianAbsM, 0.035, 1e-12);  // |e| 0, 0.03, 0.04, 0.12
    EXPECT_NEAR(stats.p95AbsM, 0.12, 1e-12);      // nearest rank 4 of 4
    EXPECT_NEAR(stats.biasM, 0.11 / 4.0, 1e-12);
    EXPECT_NEAR(stats.maxAbsM, 0.12, 1e-12);
    const HeightStats none = summarizeHeights({&b});
    EXPECT_EQ(none.heights, DotHeights::Normalised);
    EXPECT_EQ(none.samples, 0);
    EXPECT_DOUBLE_EQ(none.rmsM, 0.0);
    EXPECT_EQ(summarizeHeights({}).heights, DotHeights::None);
}

TEST(Scoring, HeightBandIsParsedAndChecked)
{
    auto band = parseHeightBand("2,3");
    ASSERT_TRUE(band.hasValue()) << band.error();
    EXPECT_DOUBLE_EQ(band->nearM, 2.0);
    EXPECT_DOUBLE_EQ(band->farM, 3.0);
    band = parseHeightBand("0,50");
    ASSERT_TRUE(band.hasValue()) << band.error();
    EXPECT_DOUBLE_EQ(band->farM, 50.0);
    ASSERT_TRUE(parseHeightBand("1.5,2.25").hasValue());
    for (const char* bad : {"3,2", "2,2", "-1,2", "0,50.5", "2", "2,", ",3", "2,3,4", "a,b", "2,3m", "nan,3", ""}) {
        band = parseHeightBand(bad);
        ASSERT_FALSE(band.hasValue()) << bad;
        EXPECT_NE(band.error().find("--height-band"), std::string::npos) << band.error();
        EXPECT_NE(band.error().find("0 <= NEAR < FAR <= 50"), std::string::npos) << band.error();
        EXPECT_NE(band.error().find(std::string("'") + bad + "'"), std::string::npos) << band.error();
    }
}

}  // namespace
}  // namespace activelight::eval
