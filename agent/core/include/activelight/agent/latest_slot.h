// A one-element mailbox between two threads: the producer overwrites, the
// consumer always takes the newest value. Frames are dropped, never queued.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <utility>

namespace activelight::agent {

template <typename T>
class LatestSlot {
public:
    // Stores `value`, replacing (and counting as dropped) one not yet taken.
    void put(T value)
    {
        {
            std::lock_guard lock(mutex_);
            if (value_) {
                ++dropped_;
            }
            value_ = std::move(value);
            ++puts_;
        }
        ready_.notify_one();
    }

    // Waits up to `timeout` for a value; nullopt on timeout or after close().
    template <typename Rep, typename Period>
    std::optional<T> take(std::chrono::duration<Rep, Period> timeout)
    {
        std::unique_lock lock(mutex_);
        ready_.wait_for(lock, timeout, [this] { return value_.has_value() || closed_; });
        return takeLocked();
    }

    // Waits up to `timeout` until the consumer took the value (or close()).
    template <typename Rep, typename Period>
    bool waitEmpty(std::chrono::duration<Rep, Period> timeout)
    {
        std::unique_lock lock(mutex_);
        return taken_.wait_for(lock, timeout, [this] { return !value_.has_value() || closed_; });
    }

    // The value if one is waiting, without blocking.
    std::optional<T> tryTake()
    {
        std::lock_guard lock(mutex_);
        return takeLocked();
    }

    // Wakes every waiter; take() returns nullopt from now on when empty.
    void close()
    {
        {
            std::lock_guard lock(mutex_);
            closed_ = true;
        }
        ready_.notify_all();
        taken_.notify_all();
    }

    bool closed() const
    {
        std::lock_guard lock(mutex_);
        return closed_;
    }
    // Values overwritten before the consumer took them.
    std::uint64_t dropped() const
    {
        std::lock_guard lock(mutex_);
        return dropped_;
    }
    std::uint64_t puts() const
    {
        std::lock_guard lock(mutex_);
        return puts_;
    }

private:
    std::optional<T> takeLocked()
    {
        std::optional<T> out = std::move(value_);
        value_.reset();
        taken_.notify_all();
        return out;
    }

    mutable std::mutex mutex_;  // guards value_, closed_, dropped_, puts_
    std::condition_variable ready_;  // a value arrived, or closed
    std::condition_variable taken_;  // the value was taken, or closed
    std::optional<T> value_;
    bool closed_ = false;
    std::uint64_t dropped_ = 0;
    std::uint64_t puts_ = 0;
};

}  // namespace activelight::agent
