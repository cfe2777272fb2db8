// Per-clip scoring (hit, grace frame, false alarms) and latency statistics.
#include "activelight/eval/scoring.h"

#include <algorithm>
#include <cmath>

namespace activelight::eval {

Expected<ClipScore> scoreClip(const std::vector<media::LabelRow>& labels, int calibrationFrames,
                              const std::vector<FrameOutcome>& frames)
{
    if (labels.size() != frames.size()) {
        return Status::error("scoring needs one outcome per label row: " + std::to_string(frames.size()) +
                             " outcomes for " + std::to_string(labels.size()) + " rows");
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
    const std::size_t n = ms.size();
    stats.frames = static_cast<int>(n);
    stats.medianMs = n % 2 == 1 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]);
    const auto rank = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(n)));
    stats.p99Ms = ms[std::clamp<std::size_t>(rank, 1, n) - 1];
    stats.maxMs = ms.back();
    return stats;
}

}  // namespace activelight::eval
