// Internal: the clip-folder and sim:// frame sources (the FFmpeg source lives in capture.cpp).
#pragma once

#include "activelight/agent/capture.h"

#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace activelight::agent {

Expected<std::unique_ptr<FrameSource>> createClipSource(const CameraConfig& config);
Expected<std::unique_ptr<FrameSource>> createSimSource(const CameraConfig& config,
                                                       const MotionFeed* motion);

std::int64_t steadyNowUs();
std::int64_t systemNowUs();

// A sleep another thread can cut short, without waking up to poll a flag
// (an idle agent should not spend its CPU on timers).
class Waker {
public:
    // Sleeps until `dueUs` on the steady clock; false when interrupted.
    bool sleepUntil(std::int64_t dueUs);
    void interrupt();
    void reset();

private:
    std::mutex mutex_;  // guards interrupted_
    std::condition_variable cv_;
    bool interrupted_ = false;
};

}  // namespace activelight::agent
