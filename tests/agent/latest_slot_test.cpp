// Tests of the overwrite-only latest-value slot between threads.
#include "activelight/agent/latest_slot.h"

#include <gtest/gtest.h>

#include <thread>

namespace activelight::agent {
namespace {

using namespace std::chrono_literals;

TEST(LatestSlot, KeepsOnlyTheNewestAndCountsDrops)
{
    LatestSlot<int> slot;
    slot.put(1);
    slot.put(2);
    slot.put(3);
    EXPECT_EQ(slot.dropped(), 2U);
    EXPECT_EQ(slot.tryTake(), 3);
    EXPECT_FALSE(slot.tryTake().has_value());
}

TEST(LatestSlot, TakeTimesOutWhenEmpty)
{
    LatestSlot<int> slot;
    EXPECT_FALSE(slot.take(1ms).has_value());
}

TEST(LatestSlot, CloseWakesAWaiter)
{
    LatestSlot<int> slot;
    std::optional<int> got = 0;
    std::thread consumer([&] { got = slot.take(60s); });
    slot.close();
    consumer.join();
    EXPECT_FALSE(got.has_value());
    EXPECT_TRUE(slot.closed());
}

TEST(LatestSlot, ConsumerSeesIncreasingValuesOnly)
{
    LatestSlot<int> slot;
    constexpr int kCount = 20000;
    std::thread producer([&] {
        for (int i = 1; i <= kCount; ++i) {
            slot.put(i);
        }
        slot.close();
    });
    int last = 0;
    int taken = 0;
    while (true) {
        auto v = slot.take(1s);
        if (!v) {
            if (slot.closed()) {
                auto rest = slot.tryTake();
                if (!rest) {
                    break;
                }
                v = rest;
            } else {
                continue;
            }
        }
        EXPECT_GT(*v, last);
        last = *v;
        ++taken;
    }
    producer.join();
    EXPECT_EQ(last, kCount);
    EXPECT_EQ(static_cast<std::uint64_t>(taken) + slot.dropped(), static_cast<std::uint64_t>(kCount));
}

}  // namespace
}  // namespace activelight::agent
