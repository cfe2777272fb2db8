// Per-clip scoring (hit, grace frame, false alarms, distance at the first flag),
// latency, distance and dot height statistics.
#include "activelight/eval/scoring.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>

namespace activelight::eval {

namespace {

Status checkCounts(const std::vector<media::LabelRow>& labels, const std::vector<FrameOutcome>& frames)
{
    if (labels.size() != frames.size()) {
        return Status::error("scoring needs one outcome per label row: " + std::to_string(frames.size()) +
                             " outcomes for " + std::to_string(labels.size()) + " rows");
    }
    return Status::ok();
}

// Nearest-rank percentile of sorted, non-empty samples.
double nearestRank(const std::vector<double>& sorted, double fraction)
{
    const std::size_t n = sorted.size();
    const auto rank = static_cast<std::size_t>(std::ceil(fraction * static_cast<double>(n)));
    return sorted[std::clamp<std::size_t>(rank, 1, n) - 1];
}

double median(const std::vector<double>& sorted)
{
    const std::size_t n = sorted.size();
    return n % 2 == 1 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
}

// A number that fills all of `text` (no sign-only, no trailing characters).
std::optional<double> wholeNumber(const std::string& text)
{
    if (text.empty()) {
        return std::nullopt;
    }
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (end != text.c_str() + text.size() || !std::isfinite(value)) {
        return std::nullopt;
    }
    return value;
}

}  // namespace

const char* toString(DotHeights heights)
{
    switch (heights) {
    case DotHeights::Normalised:
        return "normalised";
    case DotHeights::Metric:
        return "metric";
    case DotHeights::None:
        break;
    }
    return "none";
}

Expected<ClipScore> scoreClip(const std::vector<media::LabelRow>& labels, int calibrationFrames,
                              const std::vector<FrameOutcome>& frames)
{
    if (Status counts = checkCounts(labels, frames); !counts) {
        return counts;
    }
    const int count = static_cast<int>(labels.size());
    const int calibration = std::clamp(calibrationFrames, 0, count);
    ClipScore score;
    for (int i = calibration; i < count; ++i) {
        if (labels[static_cast<std::size_t>(i)].obstacle) {
            score.firstObstacleFrame = i;
            break;
        }
    }
    score.attempt = score.firstObstacleFrame >= 0;
    score.graceFrame = score.firstObstacleFrame > 0 ? score.firstObstacleFrame - 1 : -1;
    for (int i = calibration; i < count; ++i) {
        const auto index = static_cast<std::size_t>(i);
        const bool flagged = frames[index].obstacle;
        if (labels[index].obstacle) {
            ++score.obstacleFrames;
            if (flagged) {
                ++score.detectedObstacleFrames;
                if (score.firstDetectionFrame < 0) {
                    score.firstDetectionFrame = i;
                    score.firstDetectionDistanceM = labels[index].distanceM;
                    if (labels[index].distanceM && frames[index].distanceM) {
                        score.firstDetectionDistanceErrorM =
                            std::abs(*frames[index].distanceM - *labels[index].distanceM);
                    }
                }
            }
            continue;
        }
        if (i == score.graceFrame) {
            continue;  // may show the obstacle's foot: neither hit nor false alarm
        }
        ++score.scoredClearFrames;
        if (flagged) {
            ++score.falseAlarmFrames;
            if (score.attempt && i < score.firstObstacleFrame) {
                score.earlyFalseAlarm = true;
            }
        }
    }
    score.hit = score.attempt && score.detectedObstacleFrames > 0 && !score.earlyFalseAlarm;
    return score;
}

LatencyStats summarizeLatency(std::vector<double> ms)
{
    LatencyStats stats;
    if (ms.empty()) {
        return stats;
    }
    std::sort(ms.begin(), ms.end());
    stats.frames = static_cast<int>(ms.size());
    stats.medianMs = median(ms);
    stats.p99Ms = nearestRank(ms, 0.99);
    stats.maxMs = ms.back();
    return stats;
}

DistanceStats summarizeDistances(std::vector<double> metres)
{
    DistanceStats stats;
    if (metres.empty()) {
        return stats;
    }
    std::sort(metres.begin(), metres.end());
    stats.samples = static_cast<int>(metres.size());
    stats.minM = metres.front();
    stats.medianM = median(metres);
    stats.p90M = nearestRank(metres, 0.90);
    stats.maxM = metres.back();
    return stats;
}

Expected<std::vector<double>> distanceErrors(const std::vector<media::LabelRow>& labels, int calibrationFrames,
                                             const std::vector<FrameOutcome>& frames)
{
    if (Status counts = checkCounts(labels, frames); !counts) {
        return counts;
    }
    std::vector<double> errors;
    const int count = static_cast<int>(labels.size());
    for (int i = std::clamp(calibrationFrames, 0, count); i < count; ++i) {
        const media::LabelRow& label = labels[static_cast<std::size_t>(i)];
        const FrameOutcome& frame = frames[static_cast<std::size_t>(i)];
        if (label.obstacle && label.distanceM && frame.obstacle && frame.distanceM) {
            errors.push_back(std::abs(*frame.distanceM - *label.distanceM));
        }
    }
    return errors;
}

Expected<HeightBand> parseHeightBand(const std::string& text)
{
    char range[128];
    std::snprintf(range, sizeof range, "NEAR,FAR in metres ahead of the rover front with 0 <= NEAR < FAR <= %g",
                  kMaxHeightBandM);
    const std::size_t comma = text.find(',');
    const auto nearM = comma == std::string::npos ? std::nullopt : wholeNumber(text.substr(0, comma));
    const auto farM = comma == std::string::npos ? std::nullopt : wholeNumber(text.substr(comma + 1));
    if (!nearM || !farM || *nearM < 0.0 || *nearM >= *farM || *farM > kMaxHeightBandM) {
        return Status::error("--height-band must be " + std::string(range) + ", got '" + text + "'");
    }
    return HeightBand{*nearM, *farM};
}

namespace {

// The frames heightErrors reads, [begin, end): after calibration, up to the
// grace frame of the first obstacle.
struct HeightFrames {
    int begin = 0;
    int end = 0;
};

HeightFrames heightFrames(const std::vector<media::LabelRow>& labels, int calibrationFrames)
{
    const int count = static_cast<int>(labels.size());
    HeightFrames run{std::clamp(calibrationFrames, 0, count), count};
    for (int i = run.begin; i < count; ++i) {
        if (labels[static_cast<std::size_t>(i)].obstacle) {
            run.end = std::max(run.begin, i - 1);
            break;
        }
    }
    return run;
}

bool inBand(const DotHeight& dot, const HeightBand& band)
{
    return dot.aheadM >= band.nearM && dot.aheadM <= band.farM;
}

}  // namespace

Expected<HeightSamples> heightErrors(const std::vector<media::LabelRow>& labels, int calibrationFrames,
                                     const std::vector<FrameOutcome>& frames, const HeightBand& band)
{
    if (Status counts = checkCounts(labels, frames); !counts) {
        return counts;
    }
    const HeightFrames run = heightFrames(labels, calibrationFrames);
    HeightSamples samples;
    for (int i = run.begin; i < run.end; ++i) {
        const FrameOutcome& frame = frames[static_cast<std::size_t>(i)];
        samples.heights = std::max(samples.heights, frame.dotHeights);
        if (frame.dotHeights != DotHeights::Metric) {
            continue;
        }
        ++samples.frames;
        for (const DotHeight& dot : frame.foundDots) {
            if (!inBand(dot, band)) {
                continue;
            }
            ++samples.bandDots;
            if (dot.measured) {
                samples.errorsM.push_back(dot.heightM);  // truth: the ground plane, 0 m
            }
        }
    }
    return samples;
}

Status keepScoredDots(const std::vector<media::LabelRow>& labels, int calibrationFrames,
                      std::vector<FrameOutcome>& frames, const HeightBand& band)
{
    if (Status counts = checkCounts(labels, frames); !counts) {
        return counts;
    }
    const HeightFrames run = heightFrames(labels, calibrationFrames);
    for (int i = 0; i < static_cast<int>(frames.size()); ++i) {
        std::vector<DotHeight>& dots = frames[static_cast<std::size_t>(i)].foundDots;
        if (i < run.begin || i >= run.end || frames[static_cast<std::size_t>(i)].dotHeights != DotHeights::Metric) {
            std::vector<DotHeight>().swap(dots);
            continue;
        }
        std::erase_if(dots, [&](const DotHeight& dot) { return !inBand(dot, band); });
        dots.shrink_to_fit();
    }
    return Status::ok();
}

HeightStats summarizeHeights(const std::vector<const HeightSamples*>& clips)
{
    HeightStats stats;
    std::vector<double> magnitudes;
    double sum = 0.0;
    double squares = 0.0;
    for (const HeightSamples* clip : clips) {
        stats.heights = std::max(stats.heights, clip->heights);
        stats.frames += clip->frames;
        stats.bandDots += clip->bandDots;
        for (const double error : clip->errorsM) {
            sum += error;
            squares += error * error;
            magnitudes.push_back(std::abs(error));
        }
    }
    if (magnitudes.empty()) {
        return stats;
    }
    stats.coverage = stats.bandDots > 0 ? static_cast<double>(magnitudes.size()) / static_cast<double>(stats.bandDots)
                                        : 0.0;
    // Millions of dots per group: order statistics by selection, not a sort.
    const std::size_t count = magnitudes.size();
    const auto at = [&](std::size_t rank) {
        std::nth_element(magnitudes.begin(), magnitudes.begin() + static_cast<std::ptrdiff_t>(rank), magnitudes.end());
        return magnitudes[rank];
    };
    const auto n = static_cast<double>(count);
    stats.samples = static_cast<int>(count);
    stats.rmsM = std::sqrt(squares / n);
    stats.medianAbsM = count % 2 == 1 ? at(count / 2) : 0.5 * (at(count / 2 - 1) + at(count / 2));
    const auto rank95 = static_cast<std::size_t>(std::ceil(0.95 * n));
    stats.p95AbsM = at(std::clamp<std::size_t>(rank95, 1, count) - 1);
    stats.maxAbsM = *std::max_element(magnitudes.begin(), magnitudes.end());
    stats.biasM = sum / n;
    return stats;
}

}  // namespace activelight::eval
