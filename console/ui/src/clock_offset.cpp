// Clock offset estimation from Ping/Pong samples.
#include "activelight/console/clock_offset.h"

namespace activelight::console {

void ClockOffsetEstimator::addSample(std::uint64_t sentUs, std::uint64_t agentUs,
                                     std::uint64_t receivedUs)
{
    if (receivedUs < sentUs) {
        return;
    }
    const auto rtt = static_cast<std::int64_t>(receivedUs - sentUs);
    const auto midpoint = static_cast<std::int64_t>(sentUs) + rtt / 2;
    samples_.push_back({static_cast<std::int64_t>(agentUs) - midpoint, rtt});
    while (samples_.size() > window_) {
        samples_.pop_front();
    }
}

const ClockOffsetEstimator::Sample* ClockOffsetEstimator::best() const
{
    const Sample* best = nullptr;
    for (const auto& s : samples_) {
        if (best == nullptr || s.rttUs < best->rttUs) {
            best = &s;
        }
    }
    return best;
}

std::int64_t ClockOffsetEstimator::offsetUs() const
{
    const Sample* s = best();
    return s ? s->offsetUs : 0;
}

std::int64_t ClockOffsetEstimator::roundTripUs() const
{
    const Sample* s = best();
    return s ? s->rttUs : 0;
}

}  // namespace activelight::console
