// Failed-login limiter per source address: after `maxFailures` failed logins
// (wrong key, unknown operator, login timeout) within `windowMs` from one
// address, connections from it are refused for a block period that doubles
// with each further block (capped) until the address logs in successfully or
// stays quiet for a window after its block. Pure logic on injected time
// (microseconds, steady clock), so every rule is unit-tested; the console
// server consults it before the TLS handshake.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>

namespace activelight::agent {

struct AuthLimitParams {
    int maxFailures = 5;            // server.auth_failures_max
    int windowMs = 60'000;          // server.auth_failure_window_ms
    int blockMs = 30'000;           // server.auth_block_ms: first block
    int blockMaxMs = 900'000;       // server.auth_block_max_ms: cap of the doubling
    std::size_t maxTracked = 4096;  // addresses remembered at once (oldest forgotten first)
};

class AuthFailureLimiter {
public:
    explicit AuthFailureLimiter(AuthLimitParams params = {}) : params_(params) {}

    // A failed login from `address`. Returns the block length in ms when this
    // failure starts a block, else 0.
    std::int64_t recordFailure(const std::string& address, std::int64_t nowUs);
    // A successful login: the address's failures and backoff are forgotten.
    void recordSuccess(const std::string& address);
    // Milliseconds of block left for `address` (0 = admitted).
    std::int64_t blockedForMs(const std::string& address, std::int64_t nowUs) const;
    // Forgets addresses whose failures and block have expired.
    void prune(std::int64_t nowUs);

    std::size_t tracked() const { return entries_.size(); }
    std::size_t blockedAddresses(std::int64_t nowUs) const;
    const AuthLimitParams& params() const { return params_; }

private:
    struct Entry {
        int failures = 0;               // failures in the current window
        std::int64_t windowStartUs = 0; // first failure of the window
        std::int64_t blockedUntilUs = 0;
        int blocks = 0;                 // consecutive blocks (backoff exponent)
        std::int64_t lastEventUs = 0;
    };
    bool expired(const Entry& e, std::int64_t nowUs) const;
    void evictOldest();

    AuthLimitParams params_;
    std::map<std::string, Entry> entries_;
};

}  // namespace activelight::agent
