// Estimates the agent's clock offset from Ping/Pong round trips, so that the
// capture-to-display latency can be computed across two machines' clocks.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

namespace activelight::console {

// NTP-style estimate: offset = agent_time - (send + rtt / 2), keeping the
// sample with the smallest round trip among the most recent ones (queueing
// delay only ever adds to the RTT, so the fastest round trip is the most
// trustworthy).
class ClockOffsetEstimator {
public:
    explicit ClockOffsetEstimator(std::size_t window = 8) : window_(window) {}

    // sentUs/receivedUs: console clock, agentUs: agent clock, all microseconds.
    // Samples with receivedUs < sentUs are ignored (clock stepped).
    void addSample(std::uint64_t sentUs, std::uint64_t agentUs, std::uint64_t receivedUs);
    void reset() { samples_.clear(); }

    bool hasEstimate() const { return !samples_.empty(); }
    // agent clock minus console clock, microseconds.
    std::int64_t offsetUs() const;
    // Round trip of the sample used, microseconds.
    std::int64_t roundTripUs() const;
    // Converts a console-clock instant into the agent's clock.
    std::int64_t toAgentClock(std::int64_t consoleUs) const { return consoleUs + offsetUs(); }

private:
    struct Sample {
        std::int64_t offsetUs;
        std::int64_t rttUs;
    };
    const Sample* best() const;

    std::size_t window_;
    std::deque<Sample> samples_;
};

}  // namespace activelight::console
