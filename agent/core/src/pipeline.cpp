// The detection pipeline thread.
#include "activelight/agent/pipeline.h"

#include "activelight/agent/recorder.h"
#include "activelight/media/clip.h"
#include "capture_sources.h"

#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <malloc.h>

#include <algorithm>
#include <chrono>

namespace activelight::agent {

namespace {

double msSince(std::int64_t startUs) { return static_cast<double>(steadyNowUs() - startUs) / 1000.0; }

double median(std::vector<double> values)
{
    if (values.empty()) {
        return 0.0;
    }
    auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
    std::nth_element(values.begin(), mid, values.end());
    return *mid;
}

}  // namespace

cv::Mat reduceToWidth(const cv::Mat& image, int maxWidth, cv::Mat& buffer)
{
    return vision::reduceToWidth(image, maxWidth, buffer);
}

Pipeline::Pipeline(DetectorConfig config, LatestSlot<CapturedFrame>& frames, std::function<void()> notify)
    : config_(std::move(config)), frames_(frames), notify_(std::move(notify))
{
}

Pipeline::~Pipeline() { stop(); }

void Pipeline::start()
{
    vision::ParamValues initial;
    auto probe = vision::createDetector(config_.name);
    if (probe) {
        const auto descriptors = (*probe)->describeParams();
        for (const auto& [name, text] : config_.params) {
            const auto d = std::find_if(descriptors.begin(), descriptors.end(),
                                        [&](const vision::ParamDescriptor& x) { return x.name == name; });
            if (d == descriptors.end()) {
                spdlog::error("pipeline: detector.params.{}: no such parameter of '{}'", name, config_.name);
                continue;
            }
            if (auto v = parseParamText(*d, text)) {
                initial[name] = *v;
            } else {
                spdlog::error("pipeline: {}", v.error());
            }
        }
    }
    createDetectorNamed(config_.name, initial);
    thread_ = std::thread([this] { run(); });
}

void Pipeline::stop()
{
    stop_ = true;
    if (thread_.joinable()) {
        thread_.join();
    }
}

PipelineSnapshot Pipeline::snapshot() const
{
    std::lock_guard lock(mutex_);
    return snapshot_;
}

void Pipeline::request(const std::string& detectorName, const vision::ParamValues& params)
{
    std::lock_guard lock(mutex_);
    if (!detectorName.empty()) {
        pendingDetector_ = detectorName;
        pendingParams_.clear();
    }
    for (const auto& [name, value] : params) {
        pendingParams_[name] = value;
    }
}

void Pipeline::recalibrate()
{
    std::lock_guard lock(mutex_);
    pendingRecalibrate_ = true;
}

void Pipeline::setRecorder(Recorder* recorder)
{
    std::lock_guard lock(mutex_);
    recorder_ = recorder;
}

bool Pipeline::recorderActive() const
{
    std::lock_guard lock(mutex_);
    return recorder_ != nullptr && recorder_->recording();
}

void Pipeline::createDetectorNamed(const std::string& name, const vision::ParamValues& params)
{
    auto created = vision::createDetector(name);
    std::string error;
    detectorName_ = name;
    if (!created) {
        detector_.reset();
        error = created.error();
        spdlog::error("pipeline: {}", error);
    } else {
        detector_ = std::move(*created);
        if (const auto errors = detector_->setParams(params); !errors.empty()) {
            error = errors.front().name + ": " + errors.front().message;
        }
        if (!config_.rigCalibration.empty()) {
            auto rig = vision::loadRigCalibration(config_.rigCalibration);
            if (!rig) {
                error = rig.error();
            } else if (Status s = detector_->setRigCalibration(*rig); !s) {
                spdlog::info("pipeline: {}", s.message());
            }
        }
        rigApplied_.reset();
        spdlog::info("pipeline: detector '{}' active", name);
    }
    calibration_.clear();
    needCalibration_ = true;
    calibratedSize_ = {};
    calibrationInfo_ = {};
    std::lock_guard lock(mutex_);
    snapshot_.detector = name;
    snapshot_.error = error;
    snapshot_.ready = false;
    snapshot_.calibration = {};
    snapshot_.descriptors = detector_ ? detector_->describeParams() : std::vector<vision::ParamDescriptor>{};
    snapshot_.values = detector_ ? detector_->params() : vision::ParamValues{};
}

void Pipeline::applyRequests()
{
    std::optional<std::string> name;
    vision::ParamValues params;
    bool recalibrate = false;
    {
        std::lock_guard lock(mutex_);
        name.swap(pendingDetector_);
        params.swap(pendingParams_);
        recalibrate = pendingRecalibrate_;
        pendingRecalibrate_ = false;
    }
    if (name) {
        createDetectorNamed(*name, params);
        return;
    }
    if (detector_ && !params.empty()) {
        const auto errors = detector_->setParams(params);
        std::lock_guard lock(mutex_);
        snapshot_.values = detector_->params();
        snapshot_.error = errors.empty() ? std::string() : errors.front().name + ": " + errors.front().message;
    }
    if (recalibrate) {
        calibration_.clear();
        needCalibration_ = true;
    }
}

void Pipeline::calibrateNow()
{
    if (Status s = detector_->calibrate(calibration_); !s) {
        std::lock_guard lock(mutex_);
        snapshot_.error = "calibration failed: " + s.message();
        spdlog::warn("pipeline: {} (retrying with the next frames)", snapshot_.error);
    } else {
        needCalibration_ = false;
        calibratedSize_ = calibration_.front().size();
        spdlog::info("pipeline: '{}' calibrated from {} frames", detectorName_, calibration_.size());
        noteCalibration("calibrated as");
        std::lock_guard lock(mutex_);
        snapshot_.error.clear();
    }
    calibration_.clear();
    calibration_.shrink_to_fit();
    // The calibration frames were the largest allocation (10 full images,
    // 9 MB at 640x480). glibc keeps freed memory of a thread's arena resident
    // unless it lies at the top of the heap; give the pages back now.
    malloc_trim(0);
}

void Pipeline::noteCalibration(const char* why)
{
    calibrationInfo_ = detector_ ? detector_->calibrationInfo() : vision::CalibrationInfo{};
    const std::string_view mode = vision::calibrationModeName(calibrationInfo_.mode);
    if (vision::degradedCalibration(calibrationInfo_.mode)) {
        spdlog::warn("pipeline: '{}' {} {}, NOT the full obstacle detection: {}", detectorName_, why, mode,
                     calibrationInfo_.summary);
    } else {
        spdlog::info("pipeline: '{}' {} {}: {}", detectorName_, why, mode, calibrationInfo_.summary);
    }
}

void Pipeline::run()
{
    while (!stop_) {
        // No polling: a frame or the slot's close() (the agent's shutdown, before
        // stop()) wakes the thread; the timeout only bounds a stop() without it.
        auto frame = frames_.take(std::chrono::seconds(1));
        if (!frame) {
            continue;
        }
        applyRequests();
        process(*frame);
        ++processed_;
        publishSnapshot();
        if (!notifyPending_.exchange(true)) {
            notify_();
        }
    }
}

void Pipeline::publishSnapshot()
{
    const std::int64_t now = steadyNowUs();
    const auto recent = std::count_if(detectTimesUs_.begin(), detectTimesUs_.end(),
                                      [now](std::int64_t t) { return now - t <= 2'000'000; });
    std::lock_guard lock(mutex_);
    snapshot_.ready = detector_ && detector_->calibrated() && frameSize_ == calibratedSize_;
    snapshot_.calibration = snapshot_.ready ? calibrationInfo_ : vision::CalibrationInfo{};
    snapshot_.detectFps = static_cast<double>(recent) / 2.0;
    snapshot_.detectMedianMs = median(detectMs_);
}

void Pipeline::process(CapturedFrame& frame)
{
    PipelineResult result;
    proto::FrameBundle& bundle = result.bundle;
    proto::FrameTimings* timings = bundle.mutable_timings();
    const std::int64_t pickedUs = steadyNowUs();
    timings->set_capture_ms(static_cast<double>(pickedUs - frame.arrivalSteadyUs) / 1000.0);

    if (frame.bgr.empty()) {
        auto decoded = media::decodeJpeg(frame.jpeg);
        if (!decoded) {
            spdlog::warn("pipeline: frame {}: {}", frame.index, decoded.error());
            return;
        }
        frame.bgr = std::move(*decoded);
    }
    timings->set_decode_ms(msSince(pickedUs));
    double encodeMs = 0.0;
    const bool watched = watched_.load();
    const bool recording = recorderActive();
    if (frame.jpeg.empty() && (watched || recording)) {
        const std::int64_t t = steadyNowUs();
        auto jpeg = media::encodeJpeg(frame.bgr, 80);
        frame.jpeg = jpeg ? std::move(*jpeg) : std::string();
        encodeMs += msSince(t);
    }
    if (frame.bgr.size() != frameSize_) {
        frameSize_ = frame.bgr.size();
        calibration_.clear();
        needCalibration_ = true;
    }
    if (detector_ && frame.rig && frame.rig != rigApplied_ && frame.rig->width == frame.bgr.cols) {
        rigApplied_ = frame.rig;
        const bool wasCalibrated = detector_->calibrated();
        const bool applied = static_cast<bool>(detector_->setRigCalibration(*frame.rig));
        if (wasCalibrated && !detector_->calibrated()) {
            // The detector's calibration does not carry over to the new rig
            // (the lattice's weak-pattern mode): calibrate again.
            calibration_.clear();
            needCalibration_ = true;
        } else if (wasCalibrated && applied) {
            // The calibration carried over, now with the new rig (metric).
            noteCalibration("keeps its calibration with the new rig, as");
        }
    }

    const std::int64_t detectStart = steadyNowUs();
    vision::Detection detection;
    detection.ready = false;
    if (detector_) {
        if (needCalibration_) {
            calibration_.push_back(frame.bgr.clone());
            if (calibration_.size() >= static_cast<std::size_t>(config_.calibrationFrames)) {
                calibrateNow();
            }
        }
        // A detector only sees frames of the size it was calibrated at.
        if (detector_->calibrated() && frame.bgr.size() == calibratedSize_) {
            detection = detector_->detect(frame.bgr);
        }
    }
    timings->set_detect_ms(msSince(detectStart));
    detectTimesUs_.push_back(steadyNowUs());
    detectMs_.push_back(timings->detect_ms());
    if (detectMs_.size() > 100) {
        detectMs_.erase(detectMs_.begin(), detectMs_.begin() + 50);
        detectTimesUs_.erase(detectTimesUs_.begin(), detectTimesUs_.begin() + 50);
    }

    const std::int64_t encodeStart = steadyNowUs();
    if (detector_ && watched) {
        // Built at the reduced size by the detector itself.
        const cv::Mat view = detector_->lastSegmented(config_.segmentedMaxWidth);
        if (!view.empty()) {
            if (auto jpeg = media::encodeJpeg(view, config_.segmentedJpegQuality)) {
                bundle.set_subtracted_jpeg(std::move(*jpeg));
            }
        }
    }
    timings->set_encode_ms(encodeMs + msSince(encodeStart));

    bundle.set_frame_index(frame.index);
    bundle.set_capture_time_us(static_cast<std::uint64_t>(frame.captureUs));
    bundle.set_width(static_cast<std::uint32_t>(frame.bgr.cols));
    bundle.set_height(static_cast<std::uint32_t>(frame.bgr.rows));
    *bundle.mutable_detection() = toProto(detection, frame.index, detectorName_);
    {
        std::lock_guard lock(mutex_);
        if (recorder_ != nullptr && recording) {
            recorder_->write(frame, frame.jpeg, bundle.detection());
        }
    }
    bundle.set_live_jpeg(std::move(frame.jpeg));
    result.arrivalSteadyUs = frame.arrivalSteadyUs;
    if (lossless_) {
        while (!stop_ && !results_.waitEmpty(std::chrono::milliseconds(100))) {
        }
    }
    results_.put(std::move(result));
}

}  // namespace activelight::agent
