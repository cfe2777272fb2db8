// The detection pipeline thread: takes the newest captured frame, decodes it,
// calibrates and runs the selected detector, encodes the segmented image and
// builds a FrameBundle with timings. Results go to a latest-value slot; the
// Qt thread is poked at most once per pending result.
#pragma once

#include "activelight/agent/capture.h"
#include "activelight/agent/config.h"
#include "activelight/agent/latest_slot.h"
#include "activelight/vision/detector.h"
#include "activelight.pb.h"

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace activelight::agent {

class Recorder;

struct PipelineResult {
    proto::FrameBundle bundle;
    std::int64_t arrivalSteadyUs = 0;
};

// What the Qt thread may read about the pipeline.
struct PipelineSnapshot {
    std::string detector;                          // active detector name
    std::vector<vision::ParamDescriptor> descriptors;
    vision::ParamValues values;
    bool ready = false;                            // calibrated
    vision::CalibrationInfo calibration;           // how it calibrated (mode None before)
    std::string error;                             // detector creation / calibration problem
    double detectFps = 0.0;
    double detectMedianMs = 0.0;
};

class Pipeline {
public:
    // `notify` is called from the pipeline thread when a result is waiting and
    // the previous notification was consumed (see consumeNotification()).
    Pipeline(DetectorConfig config, LatestSlot<CapturedFrame>& frames, std::function<void()> notify);
    ~Pipeline();

    void start();
    void stop();

    LatestSlot<PipelineResult>& results() { return results_; }
    // The Qt thread calls this before taking the result, re-arming notify.
    void consumeNotification() { notifyPending_ = false; }

    PipelineSnapshot snapshot() const;
    // Switches detector (validated by the caller) and/or sets its params; applied
    // before the next frame. An empty name keeps the detector.
    void request(const std::string& detectorName, const vision::ParamValues& params);
    void recalibrate();
    // The recorder the pipeline feeds (null = none); owned by the caller.
    void setRecorder(Recorder* recorder);
    // Offline runs (--as-fast-as-possible): wait for the consumer instead of
    // overwriting an untaken result. Call before start().
    void setLossless(bool lossless) { lossless_ = lossless; }
    // Whether any console is connected. Without one the segmented image is
    // not computed or encoded (and a raw source's frame is encoded only for a
    // recording).
    void setWatched(bool watched) { watched_ = watched; }
    std::uint64_t framesProcessed() const { return processed_.load(); }

private:
    void run();
    void applyRequests();
    void createDetectorNamed(const std::string& name, const vision::ParamValues& params);
    void process(CapturedFrame& frame);
    void publishSnapshot();
    void calibrateNow();
    // Takes the detector's calibration info and logs it (warning for a
    // degraded mode).
    void noteCalibration(const char* why);
    bool recorderActive() const;

    DetectorConfig config_;
    LatestSlot<CapturedFrame>& frames_;
    std::function<void()> notify_;
    LatestSlot<PipelineResult> results_;
    std::atomic<bool> notifyPending_{false};
    std::atomic<bool> stop_{false};
    std::atomic<bool> watched_{true};
    bool lossless_ = false;
    std::atomic<std::uint64_t> processed_{0};
    std::thread thread_;

    // Pipeline-thread state.
    std::unique_ptr<vision::Detector> detector_;
    std::string detectorName_;
    std::vector<cv::Mat> calibration_;
    cv::Size frameSize_;
    cv::Size calibratedSize_;
    bool needCalibration_ = true;
    vision::CalibrationInfo calibrationInfo_;  // of the last calibration (or rig change)
    std::shared_ptr<const vision::RigCalibration> rigApplied_;
    std::vector<std::int64_t> detectTimesUs_;
    std::vector<double> detectMs_;

    mutable std::mutex mutex_;  // guards snapshot_, pending*, recorder_
    PipelineSnapshot snapshot_;
    std::optional<std::string> pendingDetector_;
    vision::ParamValues pendingParams_;
    bool pendingRecalibrate_ = false;
    Recorder* recorder_ = nullptr;
};

// Detection -> wire message (adapter; no vision types on the wire).
proto::Detection toProto(const vision::Detection& detection, std::uint64_t frameIndex,
                         const std::string& detectorName);
// vision::ParamDescriptor/value <-> proto.
proto::ParamDescriptor toProto(const vision::ParamDescriptor& descriptor);
proto::ParamValue toProto(const std::string& name, const vision::ParamValue& value);
std::optional<vision::ParamValue> fromProto(const proto::ParamValue& value);
// `image` reduced by the smallest whole factor that makes it at most
// `maxWidth` pixels wide (area average, aspect kept); unchanged when it is no
// wider or `maxWidth` is 0. The reduced pixels live in `buffer`.
cv::Mat reduceToWidth(const cv::Mat& image, int maxWidth, cv::Mat& buffer);
// Parses a config-file text value for a descriptor's type.
Expected<vision::ParamValue> parseParamText(const vision::ParamDescriptor& descriptor,
                                            const std::string& text);

}  // namespace activelight::agent
