// Clip recording with a detections file, flushed so a killed agent leaves a
// readable clip.
#include "activelight/agent/recorder.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <ctime>
#include <filesystem>

namespace activelight::agent {

namespace {

std::string timestampName()
{
    const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm tm{};
    gmtime_r(&now, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &tm);
    return std::string("rec-") + buf;
}

const char* kindName(proto::ObstacleKind kind)
{
    switch (kind) {
        case proto::OBSTACLE_KIND_POSITIVE:
            return "positive";
        case proto::OBSTACLE_KIND_NEGATIVE:
            return "negative";
        default:
            return "none";
    }
}

// Escapes JSON string content (quotes, backslashes, control characters).
std::string jsonEscape(const std::string& text)
{
    std::string out;
    for (char c : text) {
        if (c == '"' || c == '\\') {
            out += '\\';
            out += c;
        } else if (static_cast<unsigned char>(c) < 0x20) {
            out += ' ';
        } else {
            out += c;
        }
    }
    return out;
}

}  // namespace

Recorder::Recorder(std::string rootDir, int calibrationFrames, std::string sourceDescription)
    : rootDir_(std::move(rootDir)), calibrationFrames_(calibrationFrames),
      sourceDescription_(std::move(sourceDescription))
{
}

Recorder::~Recorder()
{
    std::lock_guard lock(mutex_);
    closeLocked();
}

Status Recorder::start(const std::string& name, double fps)
{
    if (name.find('/') != std::string::npos || name.find('\\') != std::string::npos ||
        name == "." || name == ".." || name.size() > 128) {
        return Status::error("clip name '" + name + "' must be a plain folder name (no '/', at most 128 characters)");
    }
    std::lock_guard lock(mutex_);
    if (recording_) {
        return Status::error("already recording '" + name_ + "'");
    }
    const std::string clip = name.empty() ? timestampName() : name;
    const std::string dir = (std::filesystem::path(rootDir_) / clip).string();
    std::error_code ec;
    if (std::filesystem::exists(dir, ec)) {
        return Status::error("clip folder '" + dir + "' exists already");
    }
    recording_ = true;
    name_ = clip;
    dir_ = dir;
    fps_ = fps > 0.0 ? fps : 5.0;
    frames_ = 0;
    firstCaptureUs_ = 0;
    error_.clear();
    spdlog::info("recorder: recording to {}", dir_);
    return Status::ok();
}

Status Recorder::openLocked(int width, int height)
{
    media::ClipMeta meta;
    meta.fps = fps_;
    meta.width = width;
    meta.height = height;
    meta.calibrationFrames = calibrationFrames_;
    meta.extraJson = "{\"recorded_by\": \"activelight-agent\", \"source\": \"" +
                     jsonEscape(sourceDescription_) + "\"}";
    auto writer = media::ClipWriter::create(dir_, meta);
    if (!writer) {
        return writer.status();
    }
    writer_ = std::move(*writer);
    detections_ = std::fopen((std::filesystem::path(dir_) / "detections.csv").c_str(), "w");
    if (detections_ == nullptr) {
        return Status::error("cannot create " + dir_ + "/detections.csv");
    }
    std::fputs("frame,t_s,capture_time_us,detector,ready,obstacle,kind,confidence,distance_m,side,"
               "detect_ms\n", detections_);
    return Status::ok();
}

void Recorder::write(const CapturedFrame& frame, const std::string& jpeg, const proto::Detection& d)
{
    std::lock_guard lock(mutex_);
    if (!recording_ || jpeg.empty()) {
        return;
    }
    if (!writer_) {
        if (Status s = openLocked(frame.width, frame.height); !s) {
            error_ = s.message();
            spdlog::error("recorder: {}", error_);
            closeLocked();
            return;
        }
        firstCaptureUs_ = frame.captureUs;
        if (frame.truthKnown) {
            labels_ = std::fopen((std::filesystem::path(dir_) / "labels.csv").c_str(), "w");
            if (labels_ != nullptr) {
                std::fputs("frame,t_s,obstacle,kind,distance_m\n", labels_);
            }
        }
    }
    if (Status s = writer_->writeJpeg(jpeg); !s) {
        error_ = s.message();
        spdlog::error("recorder: {}", error_);
        closeLocked();
        return;
    }
    const double tS = static_cast<double>(frame.captureUs - firstCaptureUs_) * 1e-6;
    std::fprintf(detections_, "%llu,%.3f,%lld,%s,%d,%d,%s,%.3f,%s,%s,%.3f\n",
                 static_cast<unsigned long long>(frames_), tS,
                 static_cast<long long>(frame.captureUs), d.detector().c_str(), d.ready() ? 1 : 0,
                 d.obstacle() ? 1 : 0, kindName(d.kind()), static_cast<double>(d.confidence()),
                 d.has_distance() ? std::to_string(d.distance_m()).c_str() : "", d.side().c_str(),
                 d.detect_ms());
    std::fflush(detections_);
    if (labels_ != nullptr) {
        // Clip time follows the constant frame rate of video.avi.
        std::fprintf(labels_, "%llu,%.3f,%d,%s,%s\n", static_cast<unsigned long long>(frames_),
                     static_cast<double>(frames_) / fps_, frame.truthObstacle ? 1 : 0,
                     frame.truthObstacle ? frame.truthKind.c_str() : "none",
                     frame.truthObstacle && frame.truthDistanceM
                         ? std::to_string(*frame.truthDistanceM).c_str()
                         : "");
        std::fflush(labels_);
    }
    lastCaptureUs_ = frame.captureUs;
    ++frames_;
}

void Recorder::closeLocked()
{
    if (writer_) {
        if (Status s = writer_->close(); !s) {
            error_ = s.message();
        }
        writer_.reset();
    }
    if (detections_ != nullptr) {
        std::fclose(detections_);
        detections_ = nullptr;
    }
    if (labels_ != nullptr) {
        std::fclose(labels_);
        labels_ = nullptr;
    }
    if (recording_) {
        spdlog::info("recorder: stopped {} after {} frames", dir_, frames_);
    }
    recording_ = false;
}

Status Recorder::stop()
{
    std::lock_guard lock(mutex_);
    if (!recording_) {
        return Status::error("not recording");
    }
    closeLocked();
    return error_.empty() ? Status::ok() : Status::error(error_);
}

RecorderStateInfo Recorder::state() const
{
    std::lock_guard lock(mutex_);
    RecorderStateInfo info;
    info.recording = recording_;
    info.clipName = name_;
    info.clipDir = dir_;
    info.frames = frames_;
    info.error = error_;
    info.durationS = frames_ > 0 ? static_cast<double>(lastCaptureUs_ - firstCaptureUs_) * 1e-6 : 0.0;
    return info;
}

}  // namespace activelight::agent
