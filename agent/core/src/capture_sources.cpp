// Clip folders (clip-format.md) and the live simulator as camera sources.
#include "capture_sources.h"

#include "activelight/media/clip.h"

#ifdef ACTIVELIGHT_AGENT_HAVE_SIM
#include "activelight/sim/live_simulation.h"
#endif

#include <nlohmann/json.hpp>

#include <atomic>
#include <filesystem>
#include <chrono>

namespace activelight::agent {

bool Waker::sleepUntil(std::int64_t dueUs)
{
    const std::chrono::steady_clock::time_point due{std::chrono::microseconds(dueUs)};
    std::unique_lock lock(mutex_);
    return !cv_.wait_until(lock, due, [this] { return interrupted_; });
}

void Waker::interrupt()
{
    {
        std::lock_guard lock(mutex_);
        interrupted_ = true;
    }
    cv_.notify_all();
}

void Waker::reset()
{
    std::lock_guard lock(mutex_);
    interrupted_ = false;
}

namespace {

// A clip folder played at its meta.json frame rate (or as fast as possible).
class ClipSource final : public FrameSource {
public:
    explicit ClipSource(const CameraConfig& config) : config_(config) {}

    std::string describe() const override { return config_.source; }
    Status applySettings(const CameraSettings&) override
    {
        return Status::error("camera settings cannot be changed for a recorded clip");
    }
    void interrupt() override { waker_.interrupt(); }
    bool supportsSettings() const override { return false; }

    Status open() override
    {
        waker_.reset();
        auto reader = media::ClipReader::open(config_.source);
        if (!reader) {
            return reader.status();
        }
        reader_ = std::move(*reader);
        loadRig();
        periodUs_ = static_cast<std::int64_t>(1e6 / reader_->meta().fps);
        nextDueUs_ = steadyNowUs();
        return Status::ok();
    }

    Expected<bool> read(CapturedFrame& frame) override
    {
        if (!reader_) {
            return Status::error("clip not open");
        }
        auto got = reader_->nextJpeg(frame.jpeg);
        if (got && !*got && config_.loop) {
            if (Status s = open(); !s) {
                return s;
            }
            got = reader_->nextJpeg(frame.jpeg);
        }
        if (!got || !*got) {
            return got;
        }
        frame.width = reader_->meta().width;
        frame.height = reader_->meta().height;
        frame.rig = rig_;
        const int index = reader_->position() - 1;
        if (const auto* labels = reader_->labels(); labels != nullptr && index >= 0 &&
                                                     index < static_cast<int>(labels->size())) {
            frame.truthKnown = true;
            const media::LabelRow& row = (*labels)[static_cast<std::size_t>(index)];
            frame.truthObstacle = row.obstacle;
            frame.truthKind = row.kind;
            frame.truthDistanceM = row.distanceM;
        }
        if (!config_.asFastAsPossible) {
            waker_.sleepUntil(nextDueUs_);
            nextDueUs_ = std::max(nextDueUs_ + periodUs_, steadyNowUs() - periodUs_);
        }
        return true;
    }

    void close() override { reader_.reset(); }

private:
    // Clips written by activelight-sim name their rig file in meta.json.
    void loadRig()
    {
        if (rig_) {
            return;
        }
        const auto extra = nlohmann::json::parse(reader_->meta().extraJson, nullptr, false);
        if (extra.is_object() && extra.contains("rig_calibration") && extra["rig_calibration"].is_string()) {
            const auto path = std::filesystem::path(config_.source) / extra["rig_calibration"].get<std::string>();
            if (auto rig = vision::loadRigCalibration(path.string())) {
                rig_ = std::make_shared<const vision::RigCalibration>(std::move(*rig));
            }
        }
    }

    std::shared_ptr<const vision::RigCalibration> rig_;
    CameraConfig config_;
    std::unique_ptr<media::ClipReader> reader_;
    Waker waker_;
    std::int64_t periodUs_ = 200000;
    std::int64_t nextDueUs_ = 0;
};

#ifdef ACTIVELIGHT_AGENT_HAVE_SIM
// The live renderer, advanced in real time; the rover moves as the C167 reports.
class SimSource final : public FrameSource {
public:
    SimSource(const CameraConfig& config, const MotionFeed* motion)
        : config_(config), motion_(motion), scenario_(config.source.substr(6))
    {
        settings_ = {config.width, config.height, config.fps, config.compression, config.colourLevel};
        if (const auto query = scenario_.find('?'); query != std::string::npos) {
            scripted_ = scenario_.substr(query + 1) == kScriptedQuery;
            scenario_.resize(query);
        }
    }

    // "sim://NAME?motion=scripted": the rover follows the scenario's own
    // speed and steering instead of the C167's wheel reports.
    static constexpr const char* kScriptedQuery = "motion=scripted";

    static bool queryValid(const std::string& source)
    {
        const auto query = source.find('?');
        return query == std::string::npos || source.substr(query + 1) == kScriptedQuery;
    }

    std::string describe() const override { return config_.source; }
    void interrupt() override { waker_.interrupt(); }
    bool supportsSettings() const override { return true; }

    Status applySettings(const CameraSettings& settings) override
    {
        if (sim_) {
            if (Status s = sim_->setCamera(settings.width, settings.height, settings.fps,
                                           settings.compression, settings.colourLevel);
                !s) {
                return s;
            }
            rig_ = std::make_shared<const vision::RigCalibration>(sim_->rig());
        }
        settings_ = settings;
        return Status::ok();
    }

    Status open() override
    {
        waker_.reset();
        if (!sim_) {
            auto sim = sim::LiveSimulation::open(scenario_);
            if (!sim) {
                return Status::error("sim://" + scenario_ + ": " + sim.error());
            }
            sim_ = std::move(*sim);
            if (Status s = sim_->setCamera(settings_.width, settings_.height, settings_.fps,
                                           settings_.compression, settings_.colourLevel);
                !s) {
                return Status::error("sim://" + scenario_ + ": " + s.message());
            }
            rig_ = std::make_shared<const vision::RigCalibration>(sim_->rig());
        }
        lastStepUs_ = 0;
        nextDueUs_ = steadyNowUs();
        return Status::ok();
    }

    Expected<bool> read(CapturedFrame& frame) override
    {
        waker_.sleepUntil(nextDueUs_);
        const std::int64_t now = steadyNowUs();
        const std::int64_t period = static_cast<std::int64_t>(1e6 / sim_->fps());
        nextDueUs_ = std::max(nextDueUs_ + period, now - period);
        // Without a link the rover stands still; otherwise it moves as the wheels report.
        if (!scripted_) {
            const auto [speed, steering] = motion_ != nullptr ? motion_->get() : std::pair{0.0, 0.0};
            sim_->setMotion(speed, steering);
        }
        const double dt = lastStepUs_ == 0 ? 0.0 : static_cast<double>(now - lastStepUs_) * 1e-6;
        lastStepUs_ = now;
        sim::LiveSimulation::Frame rendered = sim_->step(std::min(dt, 1.0));
        frame.jpeg = std::move(rendered.jpeg);
        // A copy of its own for the pipeline thread: the renderer reuses its
        // output buffer once its reference count drops back to one, and
        // OpenCV 4.6 decrements that count inside libopencv_core
        // (cv::Mat::release is not inline), where ThreadSanitizer cannot see
        // the release ordering the pipeline's reads before the renderer's
        // next writes. The buffer now never leaves this thread.
        frame.bgr = rendered.bgr.clone();
        frame.width = rendered.bgr.cols;
        frame.height = rendered.bgr.rows;
        frame.truthKnown = true;
        frame.truthObstacle = rendered.truth.obstacle;
        frame.truthKind = rendered.truth.kind;
        frame.truthDistanceM = rendered.truth.distanceM;
        frame.rig = rig_;
        return true;
    }

    void close() override {}

private:
    CameraConfig config_;
    const MotionFeed* motion_;
    std::string scenario_;
    bool scripted_ = false;
    CameraSettings settings_;
    std::unique_ptr<sim::LiveSimulation> sim_;
    std::shared_ptr<const vision::RigCalibration> rig_;
    Waker waker_;
    std::int64_t lastStepUs_ = 0;
    std::int64_t nextDueUs_ = 0;
};
#endif

}  // namespace

Expected<std::unique_ptr<FrameSource>> createClipSource(const CameraConfig& config)
{
    if (!media::isClipDir(config.source)) {
        return Status::error("camera.source '" + config.source +
                             "' is a folder but not a clip (needs video.avi and meta.json)");
    }
    return std::unique_ptr<FrameSource>(std::make_unique<ClipSource>(config));
}

Expected<std::unique_ptr<FrameSource>> createSimSource(const CameraConfig& config,
                                                       const MotionFeed* motion)
{
#ifdef ACTIVELIGHT_AGENT_HAVE_SIM
    if (config.source.size() <= 6) {
        return Status::error("camera.source 'sim://' needs a scenario name, e.g. sim://demo");
    }
    if (!SimSource::queryValid(config.source)) {
        return Status::error("camera.source '" + config.source +
                             "': the only sim:// option is '?motion=scripted'");
    }
    return std::unique_ptr<FrameSource>(std::make_unique<SimSource>(config, motion));
#else
    (void)motion;
    return Status::error("camera.source '" + config.source +
                         "': this build has no simulator (activelight_sim)");
#endif
}

}  // namespace activelight::agent
