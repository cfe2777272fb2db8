// Internal: the clip-folder and sim:// frame sources (the FFmpeg source lives in capture.cpp).
#pragma once

#include "activelight/agent/capture.h"

#include <cstdint>

namespace activelight::agent {

Expected<std::unique_ptr<FrameSource>> createClipSource(const CameraConfig& config);
Expected<std::unique_ptr<FrameSource>> createSimSource(const CameraConfig& config,
                                                       const MotionFeed* motion);

std::int64_t steadyNowUs();
std::int64_t systemNowUs();

}  // namespace activelight::agent
