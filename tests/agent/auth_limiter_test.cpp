// AuthFailureLimiter: failed logins per source address, blocks, backoff,
// forgetting, and the bound on remembered addresses.
#include "activelight/agent/auth_limiter.h"

#include <gtest/gtest.h>

namespace activelight::agent {
namespace {

constexpr std::int64_t kMs = 1000;

AuthLimitParams params()
{
    AuthLimitParams p;
    p.maxFailures = 3;
    p.windowMs = 10'000;
    p.blockMs = 1'000;
    p.blockMaxMs = 3'000;
    return p;
}

TEST(AuthFailureLimiter, BlocksAfterTheLimitWithinTheWindow)
{
    AuthFailureLimiter limiter(params());
    EXPECT_EQ(limiter.recordFailure("10.0.0.9", 0), 0);
    EXPECT_EQ(limiter.recordFailure("10.0.0.9", 100 * kMs), 0);
    EXPECT_EQ(limiter.blockedForMs("10.0.0.9", 100 * kMs), 0);
    EXPECT_EQ(limiter.recordFailure("10.0.0.9", 200 * kMs), 1000);
    EXPECT_EQ(limiter.blockedForMs("10.0.0.9", 200 * kMs), 1000);
    EXPECT_EQ(limiter.blockedForMs("10.0.0.9", 1199 * kMs), 1);
    EXPECT_EQ(limiter.blockedForMs("10.0.0.9", 1200 * kMs), 0);
    EXPECT_EQ(limiter.blockedAddresses(500 * kMs), 1U);
}

TEST(AuthFailureLimiter, OtherAddressesAreNotAffected)
{
    AuthFailureLimiter limiter(params());
    for (int i = 0; i < 3; ++i) {
        limiter.recordFailure("10.0.0.9", i * kMs);
    }
    EXPECT_GT(limiter.blockedForMs("10.0.0.9", 5 * kMs), 0);
    EXPECT_EQ(limiter.blockedForMs("10.0.0.10", 5 * kMs), 0);
    EXPECT_EQ(limiter.blockedForMs("127.0.0.1", 5 * kMs), 0);
}

TEST(AuthFailureLimiter, FailuresSpreadBeyondTheWindowDoNotBlock)
{
    AuthFailureLimiter limiter(params());
    std::int64_t t = 0;
    // Two failures 6 s apart fit one 10 s window; the third starts a new one.
    for (int i = 0; i < 10; ++i, t += 6'000 * kMs) {
        EXPECT_EQ(limiter.recordFailure("10.0.0.9", t), 0) << i;
    }
    EXPECT_EQ(limiter.blockedForMs("10.0.0.9", t), 0);
}

TEST(AuthFailureLimiter, EachFurtherBlockDoublesUpToTheCap)
{
    AuthFailureLimiter limiter(params());
    std::int64_t t = 0;
    const auto block = [&] {
        std::int64_t ms = 0;
        for (int i = 0; i < 3; ++i) {
            ms = limiter.recordFailure("10.0.0.9", t);
            t += 10 * kMs;
        }
        t += ms * kMs;  // wait the block out
        return ms;
    };
    EXPECT_EQ(block(), 1000);
    EXPECT_EQ(block(), 2000);
    EXPECT_EQ(block(), 3000);  // 4000 capped at blockMaxMs
    EXPECT_EQ(block(), 3000);
}

TEST(AuthFailureLimiter, FailuresWhileBlockedNeitherExtendNorCount)
{
    AuthFailureLimiter limiter(params());
    for (int i = 0; i < 3; ++i) {
        limiter.recordFailure("10.0.0.9", i * kMs);
    }
    // A session opened before the block fails during it.
    EXPECT_EQ(limiter.recordFailure("10.0.0.9", 500 * kMs), 0);
    EXPECT_EQ(limiter.blockedForMs("10.0.0.9", 1002 * kMs), 0);
    // After the block one failure does not block again at once.
    EXPECT_EQ(limiter.recordFailure("10.0.0.9", 1100 * kMs), 0);
}

TEST(AuthFailureLimiter, SuccessForgetsFailuresAndBackoff)
{
    AuthFailureLimiter limiter(params());
    limiter.recordFailure("10.0.0.9", 0);
    limiter.recordFailure("10.0.0.9", kMs);
    limiter.recordSuccess("10.0.0.9");
    EXPECT_EQ(limiter.recordFailure("10.0.0.9", 2 * kMs), 0);
    EXPECT_EQ(limiter.recordFailure("10.0.0.9", 3 * kMs), 0);
    EXPECT_EQ(limiter.recordFailure("10.0.0.9", 4 * kMs), 1000);
    EXPECT_EQ(limiter.tracked(), 1U);
    limiter.recordSuccess("10.0.0.9");
    EXPECT_EQ(limiter.tracked(), 0U);
}

TEST(AuthFailureLimiter, QuietAddressesArePrunedAndTheBackoffStartsAgain)
{
    AuthFailureLimiter limiter(params());
    for (int i = 0; i < 3; ++i) {
        limiter.recordFailure("10.0.0.9", i * kMs);
    }
    limiter.recordFailure("10.0.0.10", 0);
    limiter.prune(500 * kMs);
    EXPECT_EQ(limiter.tracked(), 2U);
    // Block ends at 1002 ms; kept for a window (10 s) after it.
    limiter.prune(11'000 * kMs);
    EXPECT_EQ(limiter.tracked(), 1U);
    limiter.prune(11'003 * kMs);
    EXPECT_EQ(limiter.tracked(), 0U);
    std::int64_t ms = 0;
    for (int i = 0; i < 3; ++i) {
        ms = limiter.recordFailure("10.0.0.9", 20'000 * kMs + i);
    }
    EXPECT_EQ(ms, 1000);  // not doubled: the old block was forgotten
}

TEST(AuthFailureLimiter, RemembersABoundedNumberOfAddresses)
{
    AuthLimitParams p = params();
    p.maxTracked = 8;
    AuthFailureLimiter limiter(p);
    for (int i = 0; i < 100; ++i) {
        limiter.recordFailure("10.0.1." + std::to_string(i), i * kMs);
        EXPECT_LE(limiter.tracked(), 8U);
    }
    // The newest addresses are the ones remembered.
    limiter.recordFailure("10.0.1.99", 101 * kMs);
    EXPECT_EQ(limiter.recordFailure("10.0.1.99", 102 * kMs), 1000);
}

TEST(AuthFailureLimiter, ALimitOfOneBlocksAtTheFirstFailure)
{
    AuthLimitParams p = params();
    p.maxFailures = 1;
    AuthFailureLimiter limiter(p);
    EXPECT_EQ(limiter.recordFailure("::/64", 0), 1000);
    EXPECT_GT(limiter.blockedForMs("::/64", 1), 0);
}

}  // namespace
}  // namespace activelight::agent
