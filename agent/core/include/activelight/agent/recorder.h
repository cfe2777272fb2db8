// Records the camera stream as a clip (clip-format.md: video.avi with the
// camera's own JPEGs, meta.json, labels.csv when the source knows the truth)
// plus detections.csv. Start/stop from the Qt thread, frames from the
// pipeline thread. A clip cut off by SIGKILL is readable up to its last second.
#pragma once

#include "activelight/agent/capture.h"
#include "activelight/base/status.h"
#include "activelight/media/clip.h"
#include "activelight.pb.h"

#include <cstdio>
#include <memory>
#include <mutex>
#include <string>

namespace activelight::agent {

struct RecorderStateInfo {
    bool recording = false;
    std::string clipName;
    std::string clipDir;
    double durationS = 0.0;
    std::uint64_t frames = 0;
    std::string error;
};

class Recorder {
public:
    Recorder(std::string rootDir, int calibrationFrames, std::string sourceDescription);
    ~Recorder();

    // `name` empty = timestamped; names may not contain path separators.
    // The clip opens with the first frame (its size decides meta.json).
    // `jpegQuality` and `colourLevel` are the camera's, for meta.json.
    Status start(const std::string& name, double fps, int jpegQuality = 70, int colourLevel = 100);
    Status stop();
    RecorderStateInfo state() const;
    bool recording() const
    {
        std::lock_guard lock(mutex_);
        return recording_;
    }

    // Pipeline thread: one camera frame (its JPEG) and its detection.
    void write(const CapturedFrame& frame, const std::string& jpeg, const proto::Detection& detection);

private:
    Status openLocked(int width, int height);
    void closeLocked();
    void failLocked(const std::string& error);

    std::string rootDir_;
    int calibrationFrames_;
    std::string sourceDescription_;
    mutable std::mutex mutex_;  // guards everything below
    bool recording_ = false;
    std::string name_;
    std::string dir_;
    double fps_ = 5.0;
    int jpegQuality_ = 70;
    int colourLevel_ = 100;
    std::unique_ptr<media::ClipWriter> writer_;
    std::FILE* detections_ = nullptr;
    std::FILE* labels_ = nullptr;  // written row by row: SIGKILL-safe, unlike ClipWriter::addLabel
    std::int64_t firstCaptureUs_ = 0;
    std::int64_t lastCaptureUs_ = 0;
    std::uint64_t frames_ = 0;
    std::string error_;
};

}  // namespace activelight::agent
