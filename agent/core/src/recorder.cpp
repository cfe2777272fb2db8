// Clip recording with a detections file, flushed so a killed agent leaves a
// readable clip.
#include "activelight/agent/recorder.h"

#include <spdlog/spdlog.h>

#include <cerrno>
#include <chrono>
#include <cstring>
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

Status Recorder::start(const std::string& name, double fps, int jpegQuality, int colourLevel)
{
    if (jpegQuality < 1 || jpegQuality > 100 || colourLevel < 0 || colourLevel > 100) {
        return Status::error("recording: JPEG quality " + std::to_string(jpegQuality) + " (1-100) or colour level " +
                             std::to_string(colourLevel) + " (0-100) out of range");
    }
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
    // Created now so that an unwritable recorder.dir is reported to the
    // operator at once, not after the first frame.
    if (std::filesystem::create_directories(dir, ec); ec) {
        return Status::error("cannot create clip folder '" + dir + "' (recorder.dir '" + rootDir_ +
                             "'): " + ec.message());
    }
    recording_ = true;
    name_ = clip;
    dir_ = dir;
    fps_ = fps > 0.0 ? fps : 5.0;
    jpegQuality_ = jpegQuality;
    colourLevel_ = colourLevel;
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
    meta.jpegQuality = jpegQuality_;
    meta.colourLevel = colourLevel_;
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
        return Status::error("cannot create " + dir_ + "/detections.csv: " + std::strerror(errno));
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
            failLocked(s.message());
            return;
        }
        firstCaptureUs_ = frame.captureUs;
        if (frame.truthKnown) {
            labels_ = std::fopen((std::filesystem::path(dir_) / "labels.csv").c_str(), "w");
            if (labels_ == nullptr || std::fputs("frame,t_s,obstacle,kind,distance_m\n", labels_) < 0) {
                failLocked("cannot create " + dir_ + "/labels.csv: " + std::strerror(errno));
                return;
            }
        }
    }
    if (Status s = writer_->writeJpeg(jpeg); !s) {
        failLocked(s.message());
        return;
    }
    const double tS = static_cast<double>(frame.captureUs - firstCaptureUs_) * 1e-6;
    std::fprintf(detections_, "%llu,%.3f,%lld,%s,%d,%d,%s,%.3f,%s,%s,%.3f\n",
                 static_cast<unsigned long long>(frames_), tS,
                 static_cast<long long>(frame.captureUs), d.detector().c_str(), d.ready() ? 1 : 0,
                 d.obstacle() ? 1 : 0, kindName(d.kind()), static_cast<double>(d.confidence()),
                 d.has_distance() ? std::to_string(d.distance_m()).c_str() : "", d.side().c_str(),
                 d.detect_ms());
    if (std::fflush(detections_) != 0 || std::ferror(detections_) != 0) {
        failLocked("writing " + dir_ + "/detections.csv: " + std::strerror(errno));
        return;
    }
    if (labels_ != nullptr) {
        // Clip time follows the constant frame rate of video.avi.
        std::fprintf(labels_, "%llu,%.3f,%d,%s,%s\n", static_cast<unsigned long long>(frames_),
                     static_cast<double>(frames_) / fps_, frame.truthObstacle ? 1 : 0,
                     frame.truthObstacle ? frame.truthKind.c_str() : "none",
                     frame.truthObstacle && frame.truthDistanceM
                         ? std::to_string(*frame.truthDistanceM).c_str()
                         : "");
        if (std::fflush(labels_) != 0 || std::ferror(labels_) != 0) {
            failLocked("writing " + dir_ + "/labels.csv: " + std::strerror(errno));
            return;
        }
    }
    lastCaptureUs_ = frame.captureUs;
    ++frames_;
}

void Recorder::failLocked(const std::string& error)
{
    // The recording ends; the agent (capture, detection, drive) carries on.
    error_ = error;
    spdlog::error("recorder: {}; recording stopped", error_);
    closeLocked();
}

void Recorder::closeLocked()
{
    if (writer_) {
        if (Status s = writer_->close(); !s && error_.empty()) {
            error_ = s.message();
        }
        writer_.reset();
    }
    if (detections_ != nullptr) {
        if (std::fclose(detections_) != 0 && error_.empty()) {
            error_ = "closing " + dir_ + "/detections.csv: " + std::strerror(errno);
        }
        detections_ = nullptr;
    }
    if (labels_ != nullptr) {
        if (std::fclose(labels_) != 0 && error_.empty()) {
            error_ = "closing " + dir_ + "/labels.csv: " + std::strerror(errno);
        }
        labels_ = nullptr;
    }
    if (recording_ && frames_ == 0) {
        // Nothing arrived: do not leave an empty folder that looks like a clip.
        std::error_code ec;
        std::filesystem::remove(dir_, ec);  // only removes an empty folder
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
        return Status::error(error_.empty() ? std::string("not recording")
                                            : "not recording (the last recording stopped: " + error_ + ")");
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
