// Camera capture: frame sources (Axis MJPEG over HTTP, video files, clip
// folders, V4L2 devices, sim://) behind one interface, and the capture thread
// that reconnects with capped backoff and hands each frame, stamped on
// arrival, to the latest-frame slot.
#pragma once

#include "activelight/agent/config.h"
#include "activelight/agent/latest_slot.h"
#include "activelight/vision/rig_calibration.h"

#include <opencv2/core/mat.hpp>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace activelight::agent {

struct CapturedFrame {
    std::uint64_t index = 0;        // counts frames since the agent started
    std::int64_t captureUs = 0;     // system clock at arrival, Unix epoch, microseconds
    std::int64_t arrivalSteadyUs = 0;  // steady clock at arrival (supervisor time base)
    std::string jpeg;               // the camera's JPEG (empty if the source is not MJPEG)
    cv::Mat bgr;                    // decoded image if the source already has it
    int width = 0;
    int height = 0;
    // Ground truth, when the source knows it (sim://, labelled clips).
    bool truthKnown = false;
    bool truthObstacle = false;
    std::string truthKind = "none";
    std::optional<double> truthDistanceM;
    // The rig geometry, when the source knows it (sim://); shared, not copied.
    std::shared_ptr<const vision::RigCalibration> rig;
};

// Camera settings that can be changed while running (where the source allows).
struct CameraSettings {
    int width = 320;
    int height = 240;
    double fps = 5.0;
    int compression = 30;
    int colourLevel = 100;
};

// The rover's motion as reported by the C167, for sources that simulate it.
class MotionFeed {
public:
    void set(double speedMps, double steeringRad)
    {
        std::lock_guard lock(mutex_);
        speed_ = speedMps;
        steering_ = steeringRad;
    }
    std::pair<double, double> get() const
    {
        std::lock_guard lock(mutex_);
        return {speed_, steering_};
    }

private:
    mutable std::mutex mutex_;  // guards speed_, steering_
    double speed_ = 0.0;
    double steering_ = 0.0;
};

class FrameSource {
public:
    virtual ~FrameSource() = default;
    // Connects / opens; bounded by the configured open timeout.
    virtual Status open() = 0;
    // Blocks until the next frame (bounded by the read timeout). Returns false
    // at the end of a finite source.
    virtual Expected<bool> read(CapturedFrame& frame) = 0;
    virtual void close() = 0;
    // The source without credentials, for logs and status.
    virtual std::string describe() const = 0;
    // Applies camera settings; error when the source cannot change them.
    // Takes effect at the next open() for network cameras.
    virtual Status applySettings(const CameraSettings& settings) = 0;
    // Makes a blocking open()/read() return soon (from another thread).
    virtual void interrupt() = 0;
    // Whether applySettings() can succeed at all (network cameras, sim).
    virtual bool supportsSettings() const = 0;

protected:
    FrameSource() = default;
};

// Chooses the source type from camera.source: "sim://NAME", a clip folder,
// "/dev/video*", else a URL or file for FFmpeg. `motion` may be null.
Expected<std::unique_ptr<FrameSource>> createFrameSource(const CameraConfig& config,
                                                         const MotionFeed* motion);

// How an FFmpeg-backed source (HTTP MJPEG, video file, V4L2) is opened: the
// demuxer ("mpjpeg", "video4linux2", empty = probe) and its options, in order.
struct FfmpegInput {
    std::string format;
    std::vector<std::pair<std::string, std::string>> options;
};
FfmpegInput ffmpegInput(const CameraConfig& config, const CameraSettings& settings);

// Removes "user:password@" from a URL.
std::string redactCredentials(const std::string& url);

// The VAPIX query for an Axis MJPEG URL ("...video.cgi?resolution=WxH&fps=..").
std::string withVapixQuery(const std::string& url, const CameraSettings& settings);

struct CaptureStats {
    std::atomic<std::uint64_t> framesReceived{0};
    std::atomic<std::uint32_t> reconnects{0};
    std::atomic<std::uint32_t> openAttempts{0};  // every open(), failed or not
    std::atomic<bool> connected{false};
    std::atomic<int> width{0};
    std::atomic<int> height{0};
    std::atomic<std::int64_t> lastFrameSteadyUs{0};
};

// Owns the source and its thread; frames go into `slot`.
class CaptureThread {
public:
    CaptureThread(CameraConfig config, std::unique_ptr<FrameSource> source,
                  LatestSlot<CapturedFrame>& slot);
    ~CaptureThread();

    void start();
    void stop();
    // Applies settings on the capture thread before its next frame.
    Status applySettings(const CameraSettings& settings);

    const CaptureStats& stats() const { return stats_; }
    std::string lastError() const;
    std::string describe() const { return description_; }
    bool supportsSettings() const { return source_->supportsSettings(); }
    bool finished() const { return finished_.load(); }
    double measuredFps() const;

private:
    void run();
    void sleepInterruptible(int ms);
    void setError(const std::string& error);
    bool settingsPending() const;

    CameraConfig config_;
    std::unique_ptr<FrameSource> source_;
    LatestSlot<CapturedFrame>& slot_;
    std::string description_;
    std::thread thread_;
    std::atomic<bool> stop_{false};
    std::atomic<bool> finished_{false};
    CaptureStats stats_;
    mutable std::mutex mutex_;  // guards lastError_, pendingSettings_, fpsWindow_; stop_ is set under it
    std::condition_variable wake_;  // backoff sleep: notified by stop() and applySettings()
    std::string lastError_;
    std::optional<CameraSettings> pendingSettings_;
    std::vector<std::int64_t> fpsWindow_;
    std::uint64_t nextIndex_ = 0;
};

}  // namespace activelight::agent
