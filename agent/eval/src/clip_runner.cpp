// Clip replay: calibration, timed detection per frame, parallel over clips.
#include "clip_runner.h"

#include "activelight/eval/frames_csv.h"
#include "activelight/media/clip.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <mutex>
#include <thread>

namespace activelight::evaltool {

namespace {

namespace fs = std::filesystem;

struct MethodState {
    std::string method;
    std::unique_ptr<vision::Detector> detector;
    std::vector<eval::FrameOutcome> frames;
    std::string calibrationError;
    std::string calibrationMode;  // vision::calibrationModeName after calibration
};

// The rig for a clip: --rig, else the file meta.json's "rig_calibration"
// names (activelight-sim writes it), else CLIP/rig.json or CLIP/rig.yaml.
Expected<std::optional<vision::RigCalibration>> clipRig(const media::ClipReader& reader, const RunOptions& options)
{
    if (options.rig) {
        return options.rig;
    }
    std::vector<std::string> candidates;
    const auto extra = nlohmann::json::parse(reader.meta().extraJson, nullptr, false);
    if (extra.is_object() && extra.contains("rig_calibration") && extra["rig_calibration"].is_string()) {
        const fs::path named = extra["rig_calibration"].get<std::string>();
        candidates.push_back((named.is_absolute() ? named : fs::path(reader.dir()) / named).string());
    }
    candidates.push_back((fs::path(reader.dir()) / "rig.json").string());
    candidates.push_back((fs::path(reader.dir()) / "rig.yaml").string());
    for (const std::string& path : candidates) {
        std::error_code ec;
        if (fs::is_regular_file(path, ec)) {
            auto rig = vision::loadRigCalibration(path);
            if (!rig) {
                return rig.status();
            }
            return std::optional<vision::RigCalibration>(*rig);
        }
    }
    return std::optional<vision::RigCalibration>();
}

Expected<std::vector<MethodState>> makeDetectors(const std::optional<vision::RigCalibration>& rig,
                                                 const RunOptions& options)
{
    std::vector<MethodState> states;
    for (const std::string& method : options.methods) {
        auto detector = options.makeDetector(method);
        if (!detector) {
            return Status::error(method + ": " + detector.error());
        }
        if (rig) {
            // Detectors without metric geometry decline the rig and work
            // without it; that is not an error for scoring.
            (void)(*detector)->setRigCalibration(*rig);
        }
        states.push_back({method, std::move(*detector), {}, {}, {}});
    }
    return states;
}

constexpr float kNoDistance = std::numeric_limits<float>::quiet_NaN();

// Forward (rover-frame x) distance where a ray from `origin` along `direction`
// meets the ground plane z = 0; NaN when it does not descend.
float groundAhead(const cv::Vec3d& origin, const cv::Vec3d& direction)
{
    if (!(direction[2] < 0.0) || !(origin[2] > 0.0)) {
        return kNoDistance;
    }
    return static_cast<float>(origin[0] + direction[0] * (origin[2] / -direction[2]));
}

// The camera ray (rover frame) through an image point, undoing the rig's
// radial distortion (fixed-point iteration on the normalised coordinates).
cv::Vec3d cameraRay(const vision::RigCalibration& rig, const cv::Point2f& pixel)
{
    const double xd = (pixel.x - rig.cx) / rig.fx;
    const double yd = (pixel.y - rig.cy) / rig.fy;
    double x = xd;
    double y = yd;
    for (int i = 0; i < 20; ++i) {
        const double r2 = x * x + y * y;
        const double scale = 1.0 + rig.k1 * r2 + rig.k2 * r2 * r2;
        x = xd / scale;
        y = yd / scale;
    }
    return rig.roverFromCamera * cv::Vec3d(x, y, 1.0);
}

// Each dot's flat-ground distance ahead of the rover front: where its beam
// meets the ground when the grid is the rig's beam grid (row 0 nearest, as
// both number them), else the ground point seen at its flat-ground
// (reference) pixel of a `frameSize` image (the rig's intrinsics scaled to
// it). NaN where neither meets the ground.
std::vector<float> dotsAhead(const vision::DotGrid& dots, const vision::RigCalibration& rig, cv::Size frameSize)
{
    const auto n = static_cast<std::size_t>(dots.rows) * static_cast<std::size_t>(dots.cols);
    std::vector<float> ahead(n, kNoDistance);
    if (dots.rows == rig.rows && dots.cols == rig.cols && rig.beamDirections.size() == n) {
        for (std::size_t i = 0; i < n; ++i) {
            ahead[i] = groundAhead(rig.laserOrigin, rig.beamDirections[i]);
        }
        return ahead;
    }
    const float sx = frameSize.width > 0 ? static_cast<float>(rig.width) / static_cast<float>(frameSize.width) : 1.0F;
    const float sy =
        frameSize.height > 0 ? static_cast<float>(rig.height) / static_cast<float>(frameSize.height) : 1.0F;
    for (std::size_t i = 0; i < n && i < dots.reference.size(); ++i) {
        const cv::Point2f pixel(dots.reference[i].x * sx, dots.reference[i].y * sy);
        ahead[i] = groundAhead(rig.cameraPosition, cameraRay(rig, pixel));
    }
    return ahead;
}

// The detection's dot heights as scoring reads them.
void keepDotHeights(const vision::Detection& detection, const vision::RigCalibration* rig, cv::Size frameSize,
                    eval::FrameOutcome& outcome)
{
    const vision::DotGrid& dots = detection.dots;
    const auto n = static_cast<std::size_t>(std::max(dots.rows, 0)) * static_cast<std::size_t>(std::max(dots.cols, 0));
    if (!detection.ready || n == 0 || dots.height.size() != n || dots.state.size() != n) {
        return;
    }
    if (!dots.metric) {
        outcome.dotHeights = eval::DotHeights::Normalised;
        return;
    }
    outcome.dotHeights = eval::DotHeights::Metric;
    if (rig == nullptr) {
        return;  // no geometry to place the dots ahead of the rover
    }
    const std::vector<float> ahead = dotsAhead(dots, *rig, frameSize);
    // Kept until the clip ends (runClip then keeps the ones the height
    // figures count): no spare capacity.
    // Every dot ahead counts for the coverage; only the found ones (their
    // own spot, vouched for) carry a height.
    outcome.foundDots.reserve(static_cast<std::size_t>(
        std::count_if(ahead.begin(), ahead.end(), [](float a) { return std::isfinite(a); })));
    for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(ahead[i])) {
            continue;
        }
        const bool measured = dots.state[i] == vision::DotState::Found && std::isfinite(dots.height[i]);
        outcome.foundDots.push_back({measured ? dots.height[i] : 0.0F, ahead[i], measured});
    }
}

eval::FrameOutcome timedDetect(vision::Detector& detector, const cv::Mat& frame, const vision::RigCalibration* rig)
{
    const auto start = std::chrono::steady_clock::now();
    const vision::Detection detection = detector.detect(frame);
    const auto end = std::chrono::steady_clock::now();
    eval::FrameOutcome outcome;
    outcome.ready = detection.ready;
    outcome.obstacle = detection.ready && detection.obstacle;
    outcome.kind = outcome.obstacle ? vision::toString(detection.kind) : "none";
    outcome.ms = std::chrono::duration<double, std::milli>(end - start).count();
    if (outcome.obstacle && detection.distanceM) {
        outcome.distanceM = *detection.distanceM;
    }
    keepDotHeights(detection, rig, frame.size(), outcome);
    return outcome;
}

Status checkClip(const media::ClipReader& reader)
{
    const std::string labelsPath = (fs::path(reader.dir()) / "labels.csv").string();
    if (reader.labels() == nullptr) {
        return Status::error(labelsPath + ": file not found (scoring needs the clip's ground truth)");
    }
    const int calibration = reader.meta().calibrationFrames;
    const auto frames = static_cast<int>(reader.labels()->size());
    if (calibration < 1 || calibration > kMaxCalibrationFrames) {
        return Status::error((fs::path(reader.dir()) / "meta.json").string() + ": calibration_frames is " +
                             std::to_string(calibration) + ", activelight-eval needs 1 to " +
                             std::to_string(kMaxCalibrationFrames));
    }
    if (calibration >= frames) {
        return Status::error(labelsPath + ": " + std::to_string(frames) + " frames leave none after the " +
                             std::to_string(calibration) + " calibration frames");
    }
    return Status::ok();
}

}  // namespace

Expected<eval::ClipRun> runClip(const std::string& clipDir, const RunOptions& options)
{
    auto opened = media::ClipReader::open(clipDir);
    if (!opened) {
        return opened.status();
    }
    media::ClipReader& reader = **opened;
    if (Status status = checkClip(reader); !status) {
        return status;
    }
    auto rig = clipRig(reader, options);
    if (!rig) {
        return Status::error(reader.dir() + ": " + rig.error());
    }
    const vision::RigCalibration* clipGeometry = *rig ? &**rig : nullptr;
    auto states = makeDetectors(*rig, options);
    if (!states) {
        return Status::error(reader.dir() + ": " + states.error());
    }
    const int calibrationCount = reader.meta().calibrationFrames;
    std::vector<cv::Mat> calibration;
    cv::Mat frame;
    while (static_cast<int>(calibration.size()) < calibrationCount) {
        auto more = reader.next(frame);
        if (!more) {
            return more.status();
        }
        if (!*more) {
            return Status::error(reader.dir() + ": the video ends inside the calibration frames");
        }
        calibration.push_back(frame.clone());
    }
    for (MethodState& state : *states) {
        // A detector that cannot calibrate stays on the clip and answers
        // "not ready": that scores as no detection rather than hiding the
        // clip from its figures.
        if (Status status = state.detector->calibrate(calibration); !status) {
            state.calibrationError = status.message();
        }
        state.calibrationMode = std::string(vision::calibrationModeName(state.detector->calibrationInfo().mode));
    }
    for (const cv::Mat& reference : calibration) {
        for (MethodState& state : *states) {
            state.frames.push_back(timedDetect(*state.detector, reference, clipGeometry));
        }
    }
    calibration.clear();
    while (true) {
        auto more = reader.next(frame);
        if (!more) {
            return more.status();
        }
        if (!*more) {
            break;
        }
        for (MethodState& state : *states) {
            state.frames.push_back(timedDetect(*state.detector, frame, clipGeometry));
        }
    }
    eval::ClipRun run;
    run.name = eval::clipName(reader.dir());
    run.path = reader.dir();
    run.meta = reader.meta();
    run.labels = *reader.labels();
    for (MethodState& state : *states) {
        if (Status kept = eval::keepScoredDots(run.labels, run.meta.calibrationFrames, state.frames, options.heightBand);
            !kept) {
            return Status::error(reader.dir() + ": " + kept.message());
        }
        run.outcomes.push_back(std::move(state.frames));
        run.calibrationErrors.push_back(std::move(state.calibrationError));
        run.calibrationModes.push_back(std::move(state.calibrationMode));
    }
    return run;
}

std::vector<ClipOutcome> runClips(const std::vector<std::string>& clipDirs, const RunOptions& options)
{
    std::vector<ClipOutcome> outcomes(clipDirs.size());
    std::atomic<std::size_t> nextClip{0};
    std::atomic<std::size_t> finished{0};
    std::mutex progressMutex;  // guards stderr progress lines only
    // Each worker claims clip indices from nextClip and writes only those
    // slots of `outcomes`, so the results need no lock.
    const auto worker = [&]() {
        for (std::size_t i = nextClip++; i < clipDirs.size(); i = nextClip++) {
            ClipOutcome& outcome = outcomes[i];
            outcome.clipDir = clipDirs[i];
            auto run = runClip(clipDirs[i], options);
            if (run) {
                outcome.run = std::move(*run);
            } else {
                outcome.error = run.error();
            }
            const std::size_t done = ++finished;
            if (options.progress) {
                const std::lock_guard<std::mutex> lock(progressMutex);
                // How each method calibrated, e.g. "(lattice weak_pattern, camshift reference)".
                std::string modes;
                for (std::size_t m = 0; outcome.run && m < outcome.run->calibrationModes.size(); ++m) {
                    modes += (modes.empty() ? " (" : ", ") + options.methods[m] + " " + outcome.run->calibrationModes[m];
                }
                modes += modes.empty() ? "" : ")";
                std::fprintf(stderr, "[%zu/%zu] %s %s%s\n", done, clipDirs.size(), clipDirs[i].c_str(),
                             outcome.run ? "done" : "FAILED", modes.c_str());
            }
        }
    };
    const std::size_t threads = std::clamp<std::size_t>(static_cast<std::size_t>(std::max(options.jobs, 1)), 1,
                                                        std::max<std::size_t>(clipDirs.size(), 1));
    std::vector<std::thread> pool;
    for (std::size_t t = 1; t < threads; ++t) {
        pool.emplace_back(worker);
    }
    worker();
    for (std::thread& thread : pool) {
        thread.join();
    }
    return outcomes;
}

}  // namespace activelight::evaltool
