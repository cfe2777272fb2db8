// AuthFailureLimiter (see auth_limiter.h).
#include "activelight/agent/auth_limiter.h"

#include <algorithm>

namespace activelight::agent {

namespace {
constexpr int kMaxDoublings = 20;
}

bool AuthFailureLimiter::expired(const Entry& e, std::int64_t nowUs) const
{
    // Kept while blocked, and for one window after the last failure or block
    // end, so that the backoff grows for an address that keeps failing.
    const std::int64_t windowUs = std::int64_t{params_.windowMs} * 1000;
    return nowUs >= e.blockedUntilUs && nowUs - std::max(e.lastEventUs, e.blockedUntilUs) > windowUs;
}

std::int64_t AuthFailureLimiter::recordFailure(const std::string& address, std::int64_t nowUs)
{
    auto it = entries_.find(address);
    if (it != entries_.end() && expired(it->second, nowUs)) {
        entries_.erase(it);
        it = entries_.end();
    }
    if (it == entries_.end()) {
        if (entries_.size() >= params_.maxTracked) {
            prune(nowUs);
            if (entries_.size() >= params_.maxTracked) {
                evictOldest();
            }
        }
        it = entries_.emplace(address, Entry{}).first;
    }
    Entry& e = it->second;
    e.lastEventUs = nowUs;
    if (nowUs < e.blockedUntilUs) {
        return 0;  // already blocked (a session that was open before the block began)
    }
    const std::int64_t windowUs = std::int64_t{params_.windowMs} * 1000;
    if (e.failures == 0 || nowUs - e.windowStartUs > windowUs) {
        e.failures = 0;
        e.windowStartUs = nowUs;
    }
    if (++e.failures < params_.maxFailures) {
        return 0;
    }
    const int doublings = std::min(e.blocks, kMaxDoublings);
    const std::int64_t ms = std::min<std::int64_t>(std::int64_t{params_.blockMs} << doublings, params_.blockMaxMs);
    ++e.blocks;
    e.failures = 0;
    e.blockedUntilUs = nowUs + ms * 1000;
    return ms;
}

void AuthFailureLimiter::recordSuccess(const std::string& address) { entries_.erase(address); }

std::int64_t AuthFailureLimiter::blockedForMs(const std::string& address, std::int64_t nowUs) const
{
    const auto it = entries_.find(address);
    if (it == entries_.end() || nowUs >= it->second.blockedUntilUs) {
        return 0;
    }
    return (it->second.blockedUntilUs - nowUs + 999) / 1000;
}

void AuthFailureLimiter::prune(std::int64_t nowUs)
{
    for (auto it = entries_.begin(); it != entries_.end();) {
        it = expired(it->second, nowUs) ? entries_.erase(it) : std::next(it);
    }
}

void AuthFailureLimiter::evictOldest()
{
    // Forget the address whose last event is oldest: the table stays bounded
    // even against a source that spreads its failures over many addresses.
    auto victim = entries_.end();
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
        if (victim == entries_.end() || it->second.lastEventUs < victim->second.lastEventUs) {
            victim = it;
        }
    }
    if (victim != entries_.end()) {
        entries_.erase(victim);
    }
}

std::size_t AuthFailureLimiter::blockedAddresses(std::int64_t nowUs) const
{
    return static_cast<std::size_t>(std::count_if(entries_.begin(), entries_.end(),
                                                  [nowUs](const auto& kv) { return nowUs < kv.second.blockedUntilUs; }));
}

}  // namespace activelight::agent
