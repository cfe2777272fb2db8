// Per-clip scoring (hit, grace frame, false alarms, distance at the first flag),
// latency and distance statistics.
#include "activelight/eval/scoring.h"

#include <algorithm>
#include <cmath>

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

}  // namespace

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

}  // namespace activelight::eval
